//! `rr_bolster`: the dummy bolster FMU. The model is the `bolster` library (fmus/bolster); this crate only
//! exports it, so tests and tools that need the model natively link `bolster` and never a second set of
//! `fmi2*` symbols (docs/fmi-export.md, "one FMU per link").
pub use bolster::*;

fmi_export::export_fmu!(bolster::Bolster);
