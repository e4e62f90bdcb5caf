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
// Fatigue test evaluation (equivalent mileage, test time, life, alarms) and target/response comparison (docs/fatigue.md).
pub mod fatigue;
// Self-contained HTML reports with inline SVG plots (docs/report.md).
pub mod report;
