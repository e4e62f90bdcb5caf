//! RailRig orchestrator library.
pub mod package;
// The co-simulation master (issue 5): import → system → execution(algorithm, coupling) → observers.
pub mod algorithm;
pub mod coupling;
pub mod error;
pub mod execution;
pub mod import;
pub mod observer;
pub mod slave;
pub mod ssp;
pub mod system;
pub mod time;
// TWR on a co-simulated system (issue 9): noise → FRF → drive iteration through the master.
pub mod twr;
// The one case-file schema (every command's tables).
pub mod case;
// The assembled virtual rig: car body, bolsters, actuators, at rest, with the drive inputs (docs/rig.md).
pub mod rig;
// The actuator class presets (Table 1) for the rig, compiled from rr_actuator's three dependency-free source
// files instead of linking the rr_actuator crate, whose fmi2* symbols would then be in every binary that links
// railrig (docs/fmi-export.md rule 1). They name each other `crate::controller`, `crate::params`. To go when the
// actuator model is a plain library like `bolster`.
#[allow(dead_code)]
#[path = "../../fmus/actuator/src/controller.rs"]
mod controller;
#[allow(dead_code)]
#[path = "../../fmus/actuator/src/params.rs"]
mod params;
#[path = "../../fmus/actuator/src/presets.rs"]
pub mod actuator_presets;
