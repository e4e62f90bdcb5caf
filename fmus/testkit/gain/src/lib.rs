//! `rr_gain`: master test FMU. `y = k·u + b`, direct feedthrough, no state: the trivial FMU of the overhead
//! benchmark (one multiply per step) and, in a ring, the algebraic loop of the abuse tests. Optional
//! `fail_at`: a step ending after that time returns fmi2Error (tests of mid-run failures).
use fmi_export::{
    DefaultExperiment, DependencyKind::Fixed, Io, Log, Model, ModelError, ModelInfo, Resources, StepOutcome, Var,
};

pub mod vr {
    pub const TIME: u32 = 0;
    pub const U: u32 = 1;
    pub const K: u32 = 2;
    pub const B: u32 = 3;
    pub const FAIL_AT: u32 = 4;
    pub const Y: u32 = 5;
}

pub struct Gain;

impl Model for Gain {
    const INFO: ModelInfo = ModelInfo {
        identifier: "rr_gain",
        name: "rr_gain",
        description: "RailRig master test FMU: y = k*u + b (feedthrough, stateless)",
        author: "RailRig",
        version: env!("CARGO_PKG_VERSION"),
        variable_step: true,
        input_derivative_order: 0,
        max_output_derivative_order: 0,
        needs_resources: false,
        default_experiment: Some(DefaultExperiment {
            start_time: 0.0,
            stop_time: 1.0,
            tolerance: None,
            step_size: Some(1e-3),
        }),
        log_categories: &[],
    };

    fn variables(_res: &Resources) -> Result<Vec<Var>, ModelError> {
        Ok(vec![
            Var::time(vr::TIME),
            Var::real("u", vr::U).input(0.0).describe("Input"),
            Var::real("k", vr::K).parameter(1.0).min(-1e150).max(1e150).describe("Gain"),
            Var::real("b", vr::B).parameter(0.0).min(-1e150).max(1e150).describe("Offset"),
            // Any finite time is admissible (a host may start at a negative time); the default, the largest finite
            // double, never fails.
            Var::real("fail_at", vr::FAIL_AT)
                .parameter(f64::MAX)
                .unit("s")
                .min(-f64::MAX)
                .max(f64::MAX)
                .describe("A step ending after this time fails"),
            // y = k·u + b: u enters with the fixed factor k (a ring of gains stays an algebraic loop).
            Var::real("y", vr::Y)
                .output()
                .describe("Output k*u + b")
                .depends_on_as(&[(vr::U, Fixed)])
                .initial_depends_on(&[vr::U, vr::K, vr::B]),
        ])
    }

    fn new(_res: &Resources, _io: &Io) -> Result<Self, ModelError> {
        Ok(Gain)
    }

    fn initialize(&mut self, io: &mut Io, _log: &mut dyn Log) -> Result<(), ModelError> {
        io.set_real(vr::Y, io.real(vr::K) * io.real(vr::U) + io.real(vr::B));
        Ok(())
    }

    fn step(&mut self, io: &mut Io, h: f64, _log: &mut dyn Log) -> Result<StepOutcome, ModelError> {
        if io.time() + h > io.real(vr::FAIL_AT) {
            return Err(ModelError(format!("rr_gain: asked to fail after t = {}", io.real(vr::FAIL_AT))));
        }
        io.set_real(vr::Y, io.real(vr::K) * io.real(vr::U) + io.real(vr::B));
        Ok(StepOutcome::Done)
    }
}

fmi_export::export_fmu!(Gain);
