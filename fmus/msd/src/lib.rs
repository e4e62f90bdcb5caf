//! `rr_msd`: the test FMU. A damped mass–spring–damper
//!
//! ```text
//! m·x'' + c·x' + k·x = F(t) − m·g·[gravity]
//! ```
//! driven by the force input `F`. Over each communication step the input is `F + Ḟ·τ` (Ḟ from
//! fmi2SetRealInputDerivatives, else 0), and the step is the exact solution of the linear ODE for that affine
//! force ([`response`]), so the FMU reproduces the analytic solution for piecewise-linear forcing at any step
//! size. It exercises every capability of the export layer: variable step, get/set and serialized FMU state
//! (with model-side state), input derivatives (order 1), output derivatives (order 2), Integer/Boolean/String
//! variables, a tunable parameter, parameters read from `resources/parameters.txt`, and model-requested
//! warnings (`|x|` within 10 % of `x_max` → fmi2Warning with a `logStatusWarning` message) and termination
//! (`|x| > x_max` → fmi2Discard).
use fmi_export::{
    DefaultExperiment, DependencyKind::Fixed, Io, Known, Log, Model, ModelError, ModelInfo, Resources, StepOutcome, Var,
};
use std::path::PathBuf;

/// Value references (also listed in docs/ports.md).
pub mod vr {
    pub const TIME: u32 = 0;
    pub const F: u32 = 1;
    pub const M: u32 = 2;
    pub const K: u32 = 3;
    pub const C: u32 = 4;
    pub const X0: u32 = 5;
    pub const V0: u32 = 6;
    pub const X_MAX: u32 = 7;
    pub const X: u32 = 8;
    pub const V: u32 = 9;
    pub const A: u32 = 10;
    /// Integer
    pub const STEPS: u32 = 11;
    /// Boolean
    pub const GRAVITY: u32 = 12;
    /// String
    pub const LABEL: u32 = 13;
}

pub const G: f64 = 9.80665;

/// Declared range `[min, max]` of each real parameter (the FMI `min`/`max`), checked again at initialisation.
/// `m`, `k` and `x_max` must moreover be > 0 (exactly 0 is refused there with a message naming them: the
/// response divides by m and by ω² = k/m). The ceilings are generous for a test FMU: a 1000 t mass, 1e12 N/m,
/// 1e9 N·s/m; positions and velocities within ±1e6 (m, m/s), where the analytic response stays finite.
pub const RANGES: [(&str, f64, f64); 6] =
    [("m", 0.0, 1e6), ("k", 0.0, 1e12), ("c", 0.0, 1e9), ("x0", -1e6, 1e6), ("v0", -1e6, 1e6), ("x_max", 0.0, 1e6)];

fn range(name: &str) -> (f64, f64) {
    let r = RANGES.iter().find(|r| r.0 == name).expect("a declared range");
    (r.1, r.2)
}

/// `var` with the declared range of `name` from [`RANGES`].
fn ranged(var: Var, name: &str) -> Var {
    let (lo, hi) = range(name);
    var.min(lo).max(hi)
}

/// Above this fraction of `x_max` each step (and the initialisation) warns.
pub const WARN_FRACTION: f64 = 0.9;

/// Test hook of the test FMU: a step with this label panics, so tests can prove that the layer turns a model
/// panic into fmi2Fatal instead of unwinding into (and aborting) the host.
pub const PANIC_LABEL: &str = "!panic";

/// The crate's resources folder (what `railrig package` copies into the FMU's `resources/`); for in-process use.
pub fn resources_dir() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/resources"))
}

/// Physical parameters of the oscillator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Params {
    pub m: f64,
    pub k: f64,
    pub c: f64,
}

/// Exact solution of `m x'' + c x' + k x = f0 + f1·τ` from `(x0, v0)` after time `t` (any damping);
/// the one implementation lives in `sdof::affine`.
pub fn response(p: &Params, x0: f64, v0: f64, f0: f64, f1: f64, t: f64) -> (f64, f64) {
    sdof::affine(p.m, p.c, p.k, x0, v0, f0, f1, t)
}

/// Reads `name = value` lines (`#` comments) of `parameters.txt`.
pub fn read_parameters(text: &str) -> Result<Vec<(String, f64)>, String> {
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let (k, v) =
            line.split_once('=').ok_or_else(|| format!("parameters.txt line {}: expected 'name = value'", i + 1))?;
        let x: f64 =
            v.trim().parse().map_err(|_| format!("parameters.txt line {}: '{}' is not a number", i + 1, v.trim()))?;
        if !x.is_finite() {
            return Err(format!("parameters.txt line {}: {x} is not finite", i + 1));
        }
        out.push((k.trim().to_string(), x));
    }
    Ok(out)
}

/// Default parameters from the resources (`m, k, c, x0, v0`).
pub fn defaults(res: &Resources) -> Result<[f64; 5], ModelError> {
    let list = read_parameters(&res.read_to_string("parameters.txt")?)?;
    let get = |n: &str| {
        list.iter()
            .find(|(k, _)| k == n)
            .map(|(_, v)| *v)
            .ok_or_else(|| ModelError(format!("parameters.txt lacks '{n}'")))
    };
    Ok([get("m")?, get("k")?, get("c")?, get("x0")?, get("v0")?])
}

pub struct Msd {
    /// Force at the end of the last step (what `a` was computed with) and its rate over that step.
    f_end: f64,
    f_rate: f64,
}

impl Msd {
    fn params(io: &Io) -> Params {
        Params { m: io.real(vr::M), k: io.real(vr::K), c: io.real(vr::C) }
    }
    fn extra_force(io: &Io) -> f64 {
        if io.boolean(vr::GRAVITY) {
            -io.real(vr::M) * G
        } else {
            0.0
        }
    }
    /// `WARN_FRACTION·x_max < |x| <= x_max`: still valid, but close to where the FMU stops (fmi2Warning).
    fn warn_near_limit(io: &Io, log: &mut dyn Log) {
        let (x, x_max) = (io.real(vr::X), io.real(vr::X_MAX));
        if x.abs() > WARN_FRACTION * x_max && x.abs() <= x_max {
            log.warning(&format!("{}: |x| = {} m is within 10 % of x_max = {x_max} m", io.string(vr::LABEL), x.abs()));
        }
    }
    fn accel(io: &Io, f: f64) -> f64 {
        let p = Self::params(io);
        (f + Self::extra_force(io) - p.c * io.real(vr::V) - p.k * io.real(vr::X)) / p.m
    }
}

impl Model for Msd {
    const INFO: ModelInfo = ModelInfo {
        identifier: "rr_msd",
        name: "rr_msd",
        description: "RailRig test FMU: damped mass-spring-damper with a force input and an analytic solution",
        author: "RailRig",
        version: env!("CARGO_PKG_VERSION"),
        variable_step: true,
        input_derivative_order: 1,
        max_output_derivative_order: 2,
        needs_resources: true,
        default_experiment: Some(DefaultExperiment {
            start_time: 0.0,
            stop_time: 2.0,
            tolerance: None,
            step_size: Some(1e-3),
        }),
        log_categories: &[("logModel", "One line per step: label, time, x, v")],
    };

    fn variables(res: &Resources) -> Result<Vec<Var>, ModelError> {
        let [m, k, c, x0, v0] = defaults(res)?;
        Ok(vec![
            Var::time(vr::TIME),
            Var::real("F", vr::F).input(0.0).unit("N").describe("Force on the mass along x"),
            ranged(Var::real("m", vr::M).parameter(m).unit("kg"), "m").describe("Mass"),
            ranged(Var::real("k", vr::K).parameter(k).unit("N/m"), "k").describe("Spring stiffness"),
            ranged(Var::real("c", vr::C).parameter(c).tunable().unit("N.s/m"), "c").describe("Damping (tunable between steps)"),
            ranged(Var::real("x0", vr::X0).parameter(x0).unit("m"), "x0").describe("Initial position"),
            ranged(Var::real("v0", vr::V0).parameter(v0).unit("m/s"), "v0").describe("Initial velocity"),
            ranged(Var::real("x_max", vr::X_MAX).parameter(1e3).unit("m"), "x_max").describe("The FMU warns (fmi2Warning) when |x| exceeds 90 % of this and ends the simulation (fmi2Discard) above it"),
            // x, v are states: a new F shows in them only after a step. a = (F − c·v − k·x)/m − g·[gravity] takes
            // F with the factor 1/m, m fixed after initialization.
            Var::real("x", vr::X).output().unit("m").describe("Position").no_feedthrough().initial_depends_on(&[vr::X0]),
            Var::real("v", vr::V).output().unit("m/s").describe("Velocity").no_feedthrough().initial_depends_on(&[vr::V0]),
            Var::real("a", vr::A)
                .output()
                .unit("m/s2")
                .describe("Acceleration (direct feedthrough of F)")
                .depends_on_as(&[(vr::F, Fixed)])
                .initial_depends_on(&[Known::real(vr::F), Known::real(vr::M), Known::real(vr::K), Known::real(vr::C)])
                .initial_depends_on(&[Known::real(vr::X0), Known::real(vr::V0), Known::boolean(vr::GRAVITY)]),
            Var::integer("steps", vr::STEPS)
                .output()
                .discrete()
                .describe("Number of completed communication steps")
                .no_feedthrough()
                .no_initial_dependencies(),
            Var::boolean("gravity", vr::GRAVITY).parameter(false).describe("Add the weight -m*g to F"),
            Var::string("label", vr::LABEL).parameter("msd").describe("Name used in this instance's log lines ('!panic': the next step panics, a test hook)"),
        ])
    }

    fn new(_res: &Resources, _io: &Io) -> Result<Self, ModelError> {
        Ok(Msd { f_end: 0.0, f_rate: 0.0 })
    }

    fn initialize(&mut self, io: &mut Io, log: &mut dyn Log) -> Result<(), ModelError> {
        for (name, r) in
            [("m", vr::M), ("k", vr::K), ("c", vr::C), ("x0", vr::X0), ("v0", vr::V0), ("x_max", vr::X_MAX)]
        {
            let ((lo, hi), x) = (range(name), io.real(r));
            if !(lo..=hi).contains(&x) {
                return Err(ModelError(format!("parameter '{name}' = {x} outside [{lo:e}, {hi:e}]")));
            }
        }
        let p = Self::params(io);
        if !(p.m > 0.0 && p.k > 0.0 && p.c >= 0.0) {
            return Err(ModelError(format!("need m > 0, k > 0, c >= 0 (m={}, k={}, c={})", p.m, p.k, p.c)));
        }
        if !(io.real(vr::X_MAX) > 0.0) {
            return Err(ModelError("x_max must be > 0".into()));
        }
        io.set_real(vr::X, io.real(vr::X0));
        io.set_real(vr::V, io.real(vr::V0));
        io.set_integer(vr::STEPS, 0);
        self.f_end = io.real(vr::F);
        self.f_rate = io.input_derivative(vr::F, 1);
        let a = Self::accel(io, self.f_end);
        io.set_real(vr::A, a);
        Self::warn_near_limit(io, log);
        Ok(())
    }

    fn step(&mut self, io: &mut Io, h: f64, log: &mut dyn Log) -> Result<StepOutcome, ModelError> {
        if io.string(vr::LABEL) == PANIC_LABEL {
            panic!("rr_msd: panic requested by label '{PANIC_LABEL}'");
        }
        let p = Self::params(io);
        if !(p.c >= 0.0) {
            return Err(ModelError(format!("c = {} must be >= 0", p.c)));
        }
        let f0 = io.real(vr::F);
        let f1 = io.input_derivative(vr::F, 1);
        let (x, v) = response(&p, io.real(vr::X), io.real(vr::V), f0 + Self::extra_force(io), f1, h);
        io.set_real(vr::X, x);
        io.set_real(vr::V, v);
        io.set_integer(vr::STEPS, io.integer(vr::STEPS).saturating_add(1));
        self.f_end = f0 + f1 * h;
        self.f_rate = f1;
        let a = Self::accel(io, self.f_end);
        io.set_real(vr::A, a);
        if log.enabled("logModel") {
            log.log("logModel", &format!("{}: t={} x={x} v={v}", io.string(vr::LABEL), io.time() + h));
        }
        if x.abs() > io.real(vr::X_MAX) {
            return Ok(StepOutcome::Terminate(format!("|x| = {} exceeds x_max = {}", x.abs(), io.real(vr::X_MAX))));
        }
        Self::warn_near_limit(io, log);
        Ok(StepOutcome::Done)
    }

    /// x' = v, x'' = a; v' = a, v'' = a'; a' = (Ḟ − c a − k v)/m, a'' = (−c a' − k a)/m (F̈ = 0 for affine input).
    fn output_derivative(&self, io: &Io, which: u32, order: u32) -> Option<f64> {
        let p = Self::params(io);
        let a = io.real(vr::A);
        let ad = (self.f_rate - p.c * a - p.k * io.real(vr::V)) / p.m;
        let add = (-p.c * ad - p.k * a) / p.m;
        match (which, order) {
            (vr::X, 1) => Some(io.real(vr::V)),
            (vr::X, 2) | (vr::V, 1) => Some(a),
            (vr::V, 2) | (vr::A, 1) => Some(ad),
            (vr::A, 2) => Some(add),
            _ => None,
        }
    }

    fn save(&self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.f_end.to_le_bytes());
        out.extend_from_slice(&self.f_rate.to_le_bytes());
    }

    fn load(&mut self, bytes: &[u8]) -> Result<(), ModelError> {
        if bytes.len() != 16 {
            return Err(ModelError(format!("rr_msd model state is 16 bytes, got {}", bytes.len())));
        }
        self.f_end = f64::from_le_bytes(bytes[..8].try_into().unwrap());
        self.f_rate = f64::from_le_bytes(bytes[8..].try_into().unwrap());
        Ok(())
    }
}

fmi_export::export_fmu!(Msd);

#[cfg(test)]
mod tests;
