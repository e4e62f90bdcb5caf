//! `rr_actuator`: the hydraulic servo actuator FMU — the FMI binding of the `actuator` library (fmus/actuator):
//! value references, variable declarations, the `fmi_export::Model` implementation and `export_fmu!`. The
//! orchestrator, tests and tools that need the model natively link `actuator` and never a second set of `fmi2*`
//! symbols (docs/fmi-export.md, "one FMU per link").
use ::actuator::actuator as model;
pub use ::actuator::*;
use fmi_export::{DefaultExperiment, Io, Log, Model, ModelError, ModelInfo, Resources, StepOutcome, Var};

/// Value references (docs/ports.md).
pub mod vr {
    pub const TIME: u32 = 0;
    pub const CMD: u32 = 1;
    pub const ROD_X: u32 = 2;
    pub const ROD_V: u32 = 3;
    pub const F: u32 = 10;
    pub const K: u32 = 11;
    pub const C: u32 = 12;
    pub const X_MEAS: u32 = 13;
    pub const DP: u32 = 14;
    pub const XV: u32 = 15;
    pub const P1: u32 = 16;
    pub const P2: u32 = 17;
    /// Integer output: alarm bits.
    pub const ALARM: u32 = 18;
    /// Rod velocity F, K, C refer to.
    pub const V_MEAS: u32 = 19;
    /// Integer parameter.
    pub const CONTROL: u32 = ::actuator::params::VR_CONTROL;
    pub const V_MAX: u32 = 200;
    pub const F_MAX: u32 = 201;
    pub const K_H: u32 = 202;
    pub const KV: u32 = 203;
}

/// Bits of the `alarm` output.
pub mod alarm {
    /// |F| > F_limit
    pub const FORCE: i32 = 1;
    /// |x_meas| > x_limit
    pub const TRAVEL: i32 = 2;
    /// The rod is on an end stop (beyond ±stroke).
    pub const END_STOP: i32 = 4;
}

/// The FMU model: the ODE state plus the actuator built from the parameters at initialisation.
pub struct RrActuator {
    act: Option<Actuator>,
    state: State,
}

fn read_params(io: &Io) -> Result<Params, String> {
    let c = io.integer(vr::CONTROL);
    let control = Mode::from_i32(c)
        .ok_or_else(|| format!("parameter 'control' = {c}: must be 0 (open loop), 1 (displacement) or 2 (force)"))?;
    let mut p = Class::Vertical.params();
    p.control = control;
    for d in PARAMS {
        (d.set)(&mut p, io.real(d.vr));
    }
    Ok(p)
}

/// The inputs `(cmd, rod.x, rod.v)`, refused when not finite (the layer already refuses them at fmi2SetReal;
/// this guards every other path into a step).
fn inputs(io: &Io) -> Result<(f64, f64, f64), String> {
    let (r, y, v) = (io.real(vr::CMD), io.real(vr::ROD_X), io.real(vr::ROD_V));
    for (name, x) in [("cmd", r), ("rod.x", y), ("rod.v", v)] {
        if !x.is_finite() {
            return Err(format!("input '{name}' = {x} is not finite"));
        }
    }
    Ok((r, y, v))
}

/// The actuator in `act`, built from the parameters on first use. By reference: `Actuator` is ~100 doubles,
/// and copying it out per step cost three `memcpy`s (~230 instructions, a tenth of the model's step).
fn actuator<'a>(act: &'a mut Option<Actuator>, io: &Io) -> Result<&'a Actuator, ModelError> {
    if act.is_none() {
        *act = Some(Actuator::new(read_params(io)?)?);
    }
    act.as_ref().ok_or_else(|| ModelError("actuator not built".into()))
}

/// Writes the outputs at rod position y, velocity v; logs a warning for each alarm bit that rises.
fn publish(a: &Actuator, state: &State, io: &mut Io, t: f64, y: f64, v: f64, log: &mut dyn Log) {
    let o = a.outputs(state, y, v);
    let mut bits = 0;
    if o.force.abs() > a.p.f_limit {
        bits |= alarm::FORCE;
    }
    if y.abs() > a.p.x_limit {
        bits |= alarm::TRAVEL;
    }
    if o.stop_engaged {
        bits |= alarm::END_STOP;
    }
    let risen = bits & !io.integer(vr::ALARM);
    if risen != 0 {
        let mut what = Vec::new();
        if risen & alarm::FORCE != 0 {
            what.push(format!("force limit: |F| = {:.0} N > F_limit = {:.0} N", o.force.abs(), a.p.f_limit));
        }
        if risen & alarm::TRAVEL != 0 {
            what.push(format!("travel limit: |x| = {:.5} m > x_limit = {:.5} m", y.abs(), a.p.x_limit));
        }
        if risen & alarm::END_STOP != 0 {
            what.push(format!("end stop: |x| = {:.5} m beyond stroke {:.5} m", y.abs(), a.p.stroke));
        }
        log.log("logStatusWarning", &format!("actuator alarm at t = {t} s: {}", what.join("; ")));
    }
    io.set_real(vr::F, o.force);
    io.set_real(vr::K, o.k);
    io.set_real(vr::C, o.c);
    io.set_real(vr::X_MEAS, y);
    io.set_real(vr::V_MEAS, v);
    io.set_real(vr::DP, o.p1 - o.p2);
    io.set_real(vr::XV, state.xv);
    io.set_real(vr::P1, o.p1);
    io.set_real(vr::P2, o.p2);
    io.set_integer(vr::ALARM, bits);
}

impl Model for RrActuator {
    const INFO: ModelInfo = ModelInfo {
        identifier: "rr_actuator",
        name: "rr_actuator",
        description: "RailRig hydraulic servo actuator: servo valve, two-chamber cylinder, inner-loop controller; F, K, C on the rod",
        author: "RailRig",
        version: env!("CARGO_PKG_VERSION"),
        variable_step: true,
        input_derivative_order: 2,
        max_output_derivative_order: 0,
        needs_resources: false,
        default_experiment: Some(DefaultExperiment { start_time: 0.0, stop_time: 1.0, tolerance: None, step_size: Some(2.5e-4) }),
        log_categories: &[],
    };

    /// Every output is computed in `step` (at the end of the step, from that step's inputs) and none on
    /// `fmi2SetReal`: no output depends directly on an input (`no_feedthrough`), so a Gauss-Seidel master can
    /// open a loop through this FMU (docs/ports.md, "Output dependencies").
    fn variables(_res: &Resources) -> Result<Vec<Var>, ModelError> {
        let d = Class::Vertical.params();
        let mut v = vec![
            Var::time(vr::TIME),
            Var::real("cmd", vr::CMD).input(0.0).describe(
                "Command: rod position [m] (control=1), force on the attached body [N] (control=2), spool command [-] (control=0)",
            ),
            Var::real("rod.x", vr::ROD_X).input(0.0).unit("m").describe("Position of the attached point along the actuator axis (extension positive)"),
            Var::real("rod.v", vr::ROD_V).input(0.0).unit("m/s").describe("Velocity of the attached point along the actuator axis"),
            Var::real("F", vr::F).output().no_feedthrough().unit("N").describe("Force on the attached body along the axis"),
            Var::real("K", vr::K).output().no_feedthrough().unit("N/m").describe("Present stiffness seen from the rod, -dF/d(rod.x) (oil column + end stop)"),
            Var::real("C", vr::C).output().no_feedthrough().unit("N.s/m").describe("Present damping seen from the rod, -dF/d(rod.v) (friction + end stop)"),
            Var::real("x_meas", vr::X_MEAS).output().no_feedthrough().unit("m").describe("Measured rod position (LVDT): the position F, K, C refer to"),
            Var::real("v_meas", vr::V_MEAS).output().no_feedthrough().unit("m/s").describe("Rod velocity F, K, C refer to (end of the step's extrapolation of rod.v)"),
            Var::real("dp", vr::DP).output().no_feedthrough().unit("Pa").describe("Differential pressure p1 - p2"),
            Var::real("xv", vr::XV).output().no_feedthrough().unit("1").describe("Spool position (1 = fully open toward extension)"),
            Var::real("p1", vr::P1).output().no_feedthrough().unit("Pa").describe("Pressure of chamber 1 (extends the rod)"),
            Var::real("p2", vr::P2).output().no_feedthrough().unit("Pa").describe("Pressure of chamber 2 (retracts the rod)"),
            Var::integer("alarm", vr::ALARM).output().no_feedthrough().discrete().describe("Alarm bits: 1 force limit, 2 travel limit, 4 end stop"),
            Var::integer("control", vr::CONTROL)
                .parameter(d.control as i32)
                .min(0.0)
                .max(2.0)
                .describe("0 open loop (cmd = spool command), 1 displacement control, 2 force control"),
        ];
        for p in PARAMS {
            v.push(
                Var::real(p.name, p.vr).parameter((p.get)(&d)).unit(p.unit).min(0.0).max(p.max).describe(p.description),
            );
        }
        v.push(
            Var::real("v_max", vr::V_MAX)
                .calculated_parameter()
                .unit("m/s")
                .describe("No-load rod speed at full spool opening"),
        );
        v.push(
            Var::real("F_max", vr::F_MAX)
                .calculated_parameter()
                .unit("N")
                .describe("Largest hydraulic force (p_s - p_t)*A"),
        );
        v.push(
            Var::real("k_h", vr::K_H).calculated_parameter().unit("N/m").describe("Oil-column stiffness at mid-stroke"),
        );
        v.push(
            Var::real("Kv", vr::KV)
                .calculated_parameter()
                .unit("m3/(s.Pa0.5)")
                .describe("Flow coefficient per metering edge"),
        );
        Ok(v)
    }

    fn new(_res: &Resources, _io: &Io) -> Result<Self, ModelError> {
        Ok(RrActuator { act: None, state: State::default() })
    }

    fn initialize(&mut self, io: &mut Io, log: &mut dyn Log) -> Result<(), ModelError> {
        self.act = None;
        let (r, y, v) = inputs(io)?;
        let a = actuator(&mut self.act, io)?;
        let state = a.equilibrium(y, r);
        io.set_real(vr::V_MAX, a.v_max());
        io.set_real(vr::F_MAX, a.f_max());
        io.set_real(vr::K_H, a.cyl.oil_stiffness(0.0));
        io.set_real(vr::KV, a.valve.kv);
        io.set_integer(vr::ALARM, 0);
        let t = io.time();
        publish(a, &state, io, t, y, v, log);
        self.state = state;
        Ok(())
    }

    fn step(&mut self, io: &mut Io, h: f64, log: &mut dyn Log) -> Result<StepOutcome, ModelError> {
        let (r, y, v) = inputs(io)?;
        let a = actuator(&mut self.act, io)?;
        // Acceleration over the step from whichever derivative the host set (both mean the same).
        let dv = io.input_derivative(vr::ROD_V, 1);
        let acc = if dv != 0.0 { dv } else { io.input_derivative(vr::ROD_X, 2) };
        let inp = StepInputs { y, v, a: acc, r, rdot: io.input_derivative(vr::CMD, 1) };
        let next = a.advance(&self.state, &inp, h);
        if !next.to_array().iter().all(|x| x.is_finite()) {
            return Err(ModelError(format!(
                "state became non-finite over the step from t = {} (h = {h} s, h_int = {} s)",
                io.time(),
                a.p.h_int
            )));
        }
        let end = inp.at(h);
        let t = io.time() + h;
        publish(a, &next, io, t, end.y, end.v, log);
        self.state = next;
        Ok(StepOutcome::Done)
    }

    fn save(&self, out: &mut Vec<u8>) {
        for x in self.state.to_array() {
            out.extend_from_slice(&x.to_le_bytes());
        }
    }

    fn load(&mut self, bytes: &[u8]) -> Result<(), ModelError> {
        if bytes.len() != 8 * model::N {
            return Err(ModelError(format!("rr_actuator state is {} bytes, got {}", 8 * model::N, bytes.len())));
        }
        let mut a = [0.0; model::N];
        for (i, c) in bytes.chunks_exact(8).enumerate() {
            a[i] = f64::from_le_bytes(c.try_into().expect("8 bytes"));
        }
        self.state = State::from_array(&a);
        // Parameters are in the layer's Io, restored with it: rebuild the actuator from them at the next step.
        self.act = None;
        Ok(())
    }
}

fmi_export::export_fmu!(RrActuator);
