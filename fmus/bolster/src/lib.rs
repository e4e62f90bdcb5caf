//! `bolster`: the model of one dummy bolster of the virtual rig with its center plate and side bearings.
//!
//! A rigid bolster (x, y, z, roll, yaw; `dynamics`) floats on two preloaded air springs that carry the static
//! load and is driven by five actuators through stiffness-augmented coupling. The car body rests on it through
//! four unilateral center-plate rim springs, a bowl rim with radial free play (the center disc gap), and two
//! constant-contact side bearings (`laws`). Parameters: `params::TABLE`. The stiff contacts are integrated here,
//! with the light body they act on (docs/design.md, "Coupling"), by sub-stepped velocity Verlet. Ports: docs/ports.md;
//! physics and numerics: docs/bolster.md.
pub mod dynamics;
pub mod laws;
pub mod params;
