//! `rr_linplant`: the linear MIMO test plant as an FMU. The model is the `linplant` library
//! (fmus/testkit/linplant); this crate only exports it, so tests and tools that need the model natively link
//! `linplant` and never a second set of `fmi2*` symbols (docs/fmi-export.md, "one FMU per link").
pub use linplant::*;

fmi_export::export_fmu!(linplant::LinPlant);
