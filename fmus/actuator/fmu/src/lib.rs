//! `rr_actuator`: the hydraulic servo actuator FMU. The model is the `actuator` library (fmus/actuator); this
//! crate only exports it, so the orchestrator, tests and tools that need the model natively link `actuator`
//! and never a second set of `fmi2*` symbols (docs/fmi-export.md, "one FMU per link"). `::actuator` is the
//! crate: the glob also brings in its module `actuator`.
pub use ::actuator::*;

fmi_export::export_fmu!(::actuator::RrActuator);
