//! `actuator`: the model of one hydraulic servo actuator of the rig (library, no FMI code), exported as the
//! FMI 2.0 co-simulation FMU `rr_actuator` by fmus/actuator/fmu (its variables, `fmi_export::Model` binding and
//! `export_fmu!`); the rig assembly and the native tests link this crate.
//!
//! Servo valve (second-order spool, orifice flow with a smoothed square root), double-ended cylinder (two
//! chambers, bulk modulus, stroke-dependent volumes, cross-port leakage, smoothed Coulomb + viscous friction,
//! end stops) and the inner-loop controller (displacement PID with velocity feed-forward and Δp stabilisation,
//! force control, or open loop). The rod follows the attached body (`rod.x`, `rod.v`); `F` is the force on that
//! body, `K`/`C` its present stiffness and damping seen from the rod for the stiffness-augmented coupling
//! (docs/design.md, "Coupling"). Equations and parameters: docs/actuator.md; ports: docs/ports.md.
//!
//! Over a communication step the rod moves as `rod.x + rod.v·τ + a·τ²/2` (a = der(rod.v) or der(rod.x, 2) when
//! the host sets it) and the command as `cmd + der(cmd)·τ`; the state is advanced by RK4 at the largest step
//! ≤ `h_int` that divides the communication step, and the outputs are evaluated at the end of the step (at
//! `x_meas`, the rod position the step ended at).
pub mod actuator;
pub mod controller;
pub mod cylinder;
pub mod params;
pub mod presets;
pub mod valve;

pub use actuator::{Actuator, ActuatorInputs, Outputs, State, StepInputs};
pub use controller::Mode;
pub use params::{Params, PARAMS};
pub use presets::Class;
