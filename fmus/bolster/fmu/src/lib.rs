//! `rr_bolster`: the dummy bolster FMU — the FMI binding of the `bolster` library (fmus/bolster): value
//! references, variable declarations, the `fmi_export::Model` implementation and `export_fmu!`. Tests and tools
//! that need the model natively link `bolster` and never a second set of `fmi2*` symbols (docs/fmi-export.md,
//! "one FMU per link").
pub use bolster::{dynamics, laws, params};

use dynamics::{BolsterInputs, Contacts, Friction};
use fmi_export::modeldesc::Initial;
use fmi_export::{DefaultExperiment, Io, Log, Model, ModelError, ModelInfo, Resources, StepOutcome, Var};
use params::{Params, Rest, TABLE};

/// Value references. Reals: parameters from `PARAM0` (in `params::TABLE` order), inputs from `IN0`, outputs from
/// `OUT0`, calculated parameters from `CALC0` (in the order of the name lists below).
pub mod vr {
    pub const TIME: u32 = 0;
    pub const PARAM0: u32 = 1;
    pub const IN0: u32 = 100;
    pub const OUT0: u32 = 200;
    pub const CALC0: u32 = 300;
    /// String parameter `end`.
    pub const END: u32 = 1;
    /// Integer output `substeps`.
    pub const SUBSTEPS: u32 = 1;

    pub const fn param(i: usize) -> u32 {
        PARAM0 + i as u32
    }
    pub const fn input(i: usize) -> u32 {
        IN0 + i as u32
    }
    pub const fn output(i: usize) -> u32 {
        OUT0 + i as u32
    }
}

/// Input indices (value reference = `vr::IN0` + index).
pub mod input {
    /// `act.<a>.F`, `.K`, `.C` for actuator a (dynamics::ZL..XR) are at 3a, 3a+1, 3a+2.
    pub const fn act_f(a: usize) -> usize {
        3 * a
    }
    pub const fn act_k(a: usize) -> usize {
        3 * a + 1
    }
    pub const fn act_c(a: usize) -> usize {
        3 * a + 2
    }
    /// `body.cp<i+1>.z` (i = 0..4); `.vz` is the next one.
    pub const fn cp_z(i: usize) -> usize {
        15 + 2 * i
    }
    pub const CP_X: usize = 23;
    pub const CP_Y: usize = 24;
    pub const CP_VX: usize = 25;
    pub const CP_VY: usize = 26;
    /// `body.sbl.z, vz, x, vx` (j = 0), `body.sbr.*` (j = 1).
    pub const fn sb(j: usize) -> usize {
        27 + 4 * j
    }
    /// `act.<a>.x_meas` (the actuator's rod position its F, K, C refer to); `.v_meas` is the next one.
    pub const fn act_xm(a: usize) -> usize {
        35 + 2 * a
    }
}

pub const INPUTS: [(&str, &str, &str); 45] = [
    ("act.zl.F", "N", "Left vertical actuator force on the bolster, +z"),
    ("act.zl.K", "N/m", "Left vertical actuator stiffness seen from the rod (>= 0)"),
    ("act.zl.C", "N.s/m", "Left vertical actuator damping seen from the rod (>= 0)"),
    ("act.zr.F", "N", "Right vertical actuator force on the bolster, +z"),
    ("act.zr.K", "N/m", "Right vertical actuator stiffness (>= 0)"),
    ("act.zr.C", "N.s/m", "Right vertical actuator damping (>= 0)"),
    ("act.y.F", "N", "Lateral actuator force on the bolster, +y"),
    ("act.y.K", "N/m", "Lateral actuator stiffness (>= 0)"),
    ("act.y.C", "N.s/m", "Lateral actuator damping (>= 0)"),
    ("act.xl.F", "N", "Left longitudinal actuator force on the bolster, +x"),
    ("act.xl.K", "N/m", "Left longitudinal actuator stiffness (>= 0)"),
    ("act.xl.C", "N.s/m", "Left longitudinal actuator damping (>= 0)"),
    ("act.xr.F", "N", "Right longitudinal actuator force on the bolster, +x"),
    ("act.xr.K", "N/m", "Right longitudinal actuator stiffness (>= 0)"),
    ("act.xr.C", "N.s/m", "Right longitudinal actuator damping (>= 0)"),
    ("body.cp1.z", "m", "Car body upper plate at rim point 1 (+x), vertical position"),
    ("body.cp1.vz", "m/s", "... its vertical velocity"),
    ("body.cp2.z", "m", "Car body upper plate at rim point 2 (+y), vertical position"),
    ("body.cp2.vz", "m/s", "... its vertical velocity"),
    ("body.cp3.z", "m", "Car body upper plate at rim point 3 (-x), vertical position"),
    ("body.cp3.vz", "m/s", "... its vertical velocity"),
    ("body.cp4.z", "m", "Car body upper plate at rim point 4 (-y), vertical position"),
    ("body.cp4.vz", "m/s", "... its vertical velocity"),
    ("body.cp.x", "m", "Car body upper plate center, longitudinal position"),
    ("body.cp.y", "m", "Car body upper plate center, lateral position"),
    ("body.cp.vx", "m/s", "... longitudinal velocity"),
    ("body.cp.vy", "m/s", "... lateral velocity"),
    ("body.sbl.z", "m", "Car body at the left side bearing (+y), vertical position"),
    ("body.sbl.vz", "m/s", "... vertical velocity"),
    ("body.sbl.x", "m", "... longitudinal position"),
    ("body.sbl.vx", "m/s", "... longitudinal velocity"),
    ("body.sbr.z", "m", "Car body at the right side bearing (-y), vertical position"),
    ("body.sbr.vz", "m/s", "... vertical velocity"),
    ("body.sbr.x", "m", "... longitudinal position"),
    ("body.sbr.vx", "m/s", "... longitudinal velocity"),
    ("act.zl.x_meas", "m", "Left vertical actuator: rod position its F, K, C refer to (its x_meas)"),
    ("act.zl.v_meas", "m/s", "Left vertical actuator: rod velocity its F, K, C refer to (its v_meas)"),
    ("act.zr.x_meas", "m", "Right vertical actuator: x_meas"),
    ("act.zr.v_meas", "m/s", "Right vertical actuator: v_meas"),
    ("act.y.x_meas", "m", "Lateral actuator: x_meas"),
    ("act.y.v_meas", "m/s", "Lateral actuator: v_meas"),
    ("act.xl.x_meas", "m", "Left longitudinal actuator: x_meas"),
    ("act.xl.v_meas", "m/s", "Left longitudinal actuator: v_meas"),
    ("act.xr.x_meas", "m", "Right longitudinal actuator: x_meas"),
    ("act.xr.v_meas", "m/s", "Right longitudinal actuator: v_meas"),
];

/// Output indices (value reference = `vr::OUT0` + index).
pub mod output {
    /// `act.<a>.x` at 2a, `.v` at 2a+1.
    pub const fn act_x(a: usize) -> usize {
        2 * a
    }
    pub const fn cp_fz(i: usize) -> usize {
        10 + i
    }
    pub const CP_FX: usize = 14;
    pub const CP_FY: usize = 15;
    /// `sbl.Fz, sbl.Fx` (j = 0), `sbr.*` (j = 1).
    pub const fn sb_fz(j: usize) -> usize {
        16 + 2 * j
    }
    pub const ACC_ZL: usize = 20;
    pub const ACC_ZR: usize = 21;
    pub const ACC_Y: usize = 22;
    pub const fn cp_gap(i: usize) -> usize {
        23 + i
    }
    pub const RADIAL_GAP: usize = 27;
    /// `bolster.x, y, z, phi, psi` (dynamics::X..PSI).
    pub const fn pose(k: usize) -> usize {
        28 + k
    }
    pub const SBL_D: usize = 33;
    pub const SBR_D: usize = 34;
    pub const AIR_FZ: usize = 35;
    pub const ENERGY: usize = 36;
    /// `sbl.Fy` (j = 0), `sbr.Fy` (j = 1).
    pub const fn sb_fy(j: usize) -> usize {
        37 + j
    }
    pub const FRICTION_WORK: usize = 39;
    pub const SBL_TRAVEL: usize = 40;
    pub const SBR_TRAVEL: usize = 41;
    pub const BODY_FY: usize = 42;
}

pub const OUTPUTS: [(&str, &str, &str); 43] = [
    ("act.zl.x", "m", "Left vertical actuator attachment, vertical position"),
    ("act.zl.v", "m/s", "... velocity"),
    ("act.zr.x", "m", "Right vertical actuator attachment, vertical position"),
    ("act.zr.v", "m/s", "... velocity"),
    ("act.y.x", "m", "Lateral actuator attachment, lateral position"),
    ("act.y.v", "m/s", "... velocity"),
    ("act.xl.x", "m", "Left longitudinal actuator attachment, longitudinal position"),
    ("act.xl.v", "m/s", "... velocity"),
    ("act.xr.x", "m", "Right longitudinal actuator attachment, longitudinal position"),
    ("act.xr.v", "m/s", "... velocity"),
    ("cp1.Fz", "N", "Center-plate rim point 1 (+x): vertical force on the car body (>= 0)"),
    ("cp2.Fz", "N", "Rim point 2 (+y): vertical force on the car body"),
    ("cp3.Fz", "N", "Rim point 3 (-x): vertical force on the car body"),
    ("cp4.Fz", "N", "Rim point 4 (-y): vertical force on the car body"),
    ("cp.Fx", "N", "Bowl rim: longitudinal force on the car body"),
    ("cp.Fy", "N", "Bowl rim: lateral force on the car body"),
    ("sbl.Fz", "N", "Left side bearing: vertical force on the car body (>= 0)"),
    ("sbl.Fx", "N", "Left side bearing: longitudinal force on the car body"),
    ("sbr.Fz", "N", "Right side bearing: vertical force on the car body (>= 0)"),
    ("sbr.Fx", "N", "Right side bearing: longitudinal force on the car body"),
    ("acc.zl", "m/s2", "Bolster vertical acceleration at +acc.z.y (B1 on end A, B4 on end B)"),
    ("acc.zr", "m/s2", "Bolster vertical acceleration at -acc.z.y (B2 / B5)"),
    ("acc.y", "m/s2", "Bolster lateral acceleration at the center plate (B3 / B6)"),
    ("cp1.gap", "m", "Rim point 1 vertical gap (> 0 lifted, < 0 compressed)"),
    ("cp2.gap", "m", "Rim point 2 vertical gap"),
    ("cp3.gap", "m", "Rim point 3 vertical gap"),
    ("cp4.gap", "m", "Rim point 4 vertical gap"),
    ("cp.radial_gap", "m", "Free play left in the bowl: clearance - radial offset (< 0: rim compressed)"),
    ("bolster.x", "m", "Diagnostic: bolster plate center longitudinal displacement"),
    ("bolster.y", "m", "Diagnostic: lateral displacement"),
    ("bolster.z", "m", "Diagnostic: vertical displacement"),
    ("bolster.phi", "rad", "Diagnostic: roll angle (about +x)"),
    ("bolster.psi", "rad", "Diagnostic: yaw angle (about +z)"),
    ("sbl.d", "m", "Diagnostic: left side bearing compression"),
    ("sbr.d", "m", "Diagnostic: right side bearing compression"),
    ("air.Fz", "N", "Diagnostic: total vertical air spring force on the bolster"),
    ("energy", "J", "Diagnostic: bolster mechanical energy with the body held, friction springs included (+ friction.work: conserved without damping)"),
    ("sbl.Fy", "N", "Left side bearing: lateral force on the car body (shear spring in series with friction)"),
    ("sbr.Fy", "N", "Right side bearing: lateral force on the car body"),
    ("friction.work", "J", "Diagnostic: energy dissipated by the plate-face and side-bearing friction since initialisation"),
    ("sbl.travel", "m", "Diagnostic: left side bearing travel left to the roller stop (sb.d_knee - sbl.d)"),
    ("sbr.travel", "m", "Diagnostic: right side bearing travel left to the roller stop"),
    ("body.Fy", "N", "Total lateral force on the car body: cp.Fy + sbl.Fy + sbr.Fy (the side bearings sit on the plate's x and contact plane, so the sum acts on the same line as cp.Fy)"),
];

pub const CALCULATED: [(&str, &str, &str); 8] = [
    ("rest.z", "m", "Static equilibrium: bolster height"),
    ("rest.seat", "m", "Static equilibrium: center-plate rim compression"),
    ("rest.body.z", "m", "Static equilibrium: height of all car body contact points (cp1..4, sbl, sbr)"),
    ("rest.body.F", "N", "Static equilibrium: sum of the vertical forces on the body (= load)"),
    ("x_center", "m", "Bolster center x: +truck_center on end A, -truck_center on end B"),
    (
        "sb.d_knee",
        "m",
        "Side bearing compression (from its free length) at which the rollers touch: rest.sb.d + sb.travel",
    ),
    ("rest.sb.d", "m", "Side bearing compression in the installed state at rest (carries sb.preload)"),
    ("sb.d0", "m", "Side bearing compression at the nominal geometry (bolster and body points at 0)"),
];
pub const TRUCK_CENTER: f64 = 4.605;

/// Start value of each input: zero except the body heights and the vertical actuators' `x_meas`, which start
/// where the default parameters put the body and the bolster at rest, so a run with default parameters and zero
/// drives is at rest from t = 0.
pub fn input_start(i: usize, rest: &Rest) -> f64 {
    let is_body_z = (0..4).any(|k| i == input::cp_z(k)) || i == input::sb(0) || i == input::sb(1);
    if is_body_z {
        rest.body_z
    } else if i == input::act_xm(dynamics::ZL) || i == input::act_xm(dynamics::ZR) {
        rest.z
    } else {
        0.0
    }
}

pub struct Bolster {
    p: Params,
    q: [f64; 5],
    v: [f64; 5],
    fr: Friction,
}

fn params_from(io: &Io) -> Result<Params, ModelError> {
    let mut v = [0.0; params::N];
    for (i, x) in v.iter_mut().enumerate() {
        *x = io.real(vr::param(i));
    }
    Params::from_values(&v).map_err(ModelError)
}

/// The inputs as a [`BolsterInputs`]; refuses non-finite values and negative actuator K or C, naming the input.
pub fn drive_from(io: &Io) -> Result<BolsterInputs, ModelError> {
    let mut u = [0.0; INPUTS.len()];
    for (i, x) in u.iter_mut().enumerate() {
        *x = io.real(vr::input(i));
        if !x.is_finite() {
            return Err(ModelError(format!("input '{}' = {x} is not finite", INPUTS[i].0)));
        }
    }
    for a in 0..5 {
        for i in [input::act_k(a), input::act_c(a)] {
            if u[i] < 0.0 {
                return Err(ModelError(format!("input '{}' = {} must be >= 0", INPUTS[i].0, u[i])));
            }
        }
    }
    let mut d = BolsterInputs::default();
    for a in 0..5 {
        d.f[a] = u[input::act_f(a)];
        d.k[a] = u[input::act_k(a)];
        d.c[a] = u[input::act_c(a)];
        d.xk[a] = u[input::act_xm(a)];
        d.vk[a] = u[input::act_xm(a) + 1];
    }
    for i in 0..4 {
        d.cp_z[i] = u[input::cp_z(i)];
        d.cp_vz[i] = u[input::cp_z(i) + 1];
    }
    d.cp_xy = [u[input::CP_X], u[input::CP_Y]];
    d.cp_vxy = [u[input::CP_VX], u[input::CP_VY]];
    for j in 0..2 {
        let b = input::sb(j);
        d.sb_z[j] = u[b];
        d.sb_vz[j] = u[b + 1];
        d.sb_x[j] = u[b + 2];
        d.sb_vx[j] = u[b + 3];
    }
    Ok(d)
}

impl Bolster {
    pub fn params(&self) -> &Params {
        &self.p
    }
    pub fn state(&self) -> ([f64; 5], [f64; 5]) {
        (self.q, self.v)
    }
    pub fn friction(&self) -> &Friction {
        &self.fr
    }

    fn write_outputs(&self, io: &mut Io, d: &BolsterInputs, qf: &[f64; 5], c: &Contacts, tau: f64) {
        let p = &self.p;
        let (xa, va) = dynamics::attachments(p, &self.q, &self.v);
        for a in 0..5 {
            io.set_real(vr::output(output::act_x(a)), xa[a]);
            io.set_real(vr::output(output::act_x(a) + 1), va[a]);
        }
        for i in 0..4 {
            io.set_real(vr::output(output::cp_fz(i)), c.cp_fz[i]);
            io.set_real(vr::output(output::cp_gap(i)), c.cp_gap[i]);
        }
        io.set_real(vr::output(output::CP_FX), c.cp_fx);
        io.set_real(vr::output(output::CP_FY), c.cp_fy);
        io.set_real(vr::output(output::BODY_FY), c.cp_fy + c.sb_fy[0] + c.sb_fy[1]);
        for j in 0..2 {
            io.set_real(vr::output(output::sb_fz(j)), c.sb_fz[j]);
            io.set_real(vr::output(output::sb_fz(j) + 1), c.sb_fx[j]);
            io.set_real(vr::output(output::sb_fy(j)), c.sb_fy[j]);
        }
        let dk = p.sb_d_knee();
        io.set_real(vr::output(output::SBL_TRAVEL), dk - c.sb_d[0]);
        io.set_real(vr::output(output::SBR_TRAVEL), dk - c.sb_d[1]);
        io.set_real(vr::output(output::FRICTION_WORK), self.fr.work);
        let im = dynamics::inv_mass(p);
        let acc: [f64; 5] = std::array::from_fn(|i| qf[i] * im[i]);
        io.set_real(vr::output(output::ACC_ZL), acc[dynamics::Z] + acc[dynamics::PHI] * p.acc_y);
        io.set_real(vr::output(output::ACC_ZR), acc[dynamics::Z] - acc[dynamics::PHI] * p.acc_y);
        io.set_real(vr::output(output::ACC_Y), acc[dynamics::Y]);
        io.set_real(vr::output(output::RADIAL_GAP), c.radial_gap);
        for k in 0..5 {
            io.set_real(vr::output(output::pose(k)), self.q[k]);
        }
        io.set_real(vr::output(output::SBL_D), c.sb_d[0]);
        io.set_real(vr::output(output::SBR_D), c.sb_d[1]);
        io.set_real(vr::output(output::AIR_FZ), c.air_fz);
        io.set_real(vr::output(output::ENERGY), dynamics::energy(p, d, &self.q, &self.v, tau, &self.fr));
    }
}

impl Model for Bolster {
    const INFO: ModelInfo = ModelInfo {
        identifier: "rr_bolster",
        name: "rr_bolster",
        description: "RailRig dummy bolster: rigid bolster on air springs and actuators, center plate with radial clearance, side bearings",
        author: "RailRig",
        version: env!("CARGO_PKG_VERSION"),
        variable_step: true,
        input_derivative_order: 0,
        max_output_derivative_order: 0,
        needs_resources: false,
        default_experiment: Some(DefaultExperiment { start_time: 0.0, stop_time: 1.0, tolerance: None, step_size: Some(2.5e-4) }),
        log_categories: &[("logModel", "Per step: sub-steps, radial gap, side bearing compressions")],
    };

    /// Every output is computed in `step` (at the end of the step, from that step's inputs) and none on
    /// `fmi2SetReal`: no output depends directly on an input (`no_feedthrough`; docs/ports.md, "Output
    /// dependencies").
    fn variables(_res: &Resources) -> Result<Vec<Var>, ModelError> {
        let rest = Params::default().rest();
        let mut v = vec![Var::time(vr::TIME)];
        for (i, d) in TABLE.iter().enumerate() {
            let (lo, hi) = d.rule.bounds();
            v.push(Var::real(d.name, vr::param(i)).parameter(d.default).unit(d.unit).min(lo).max(hi).describe(d.desc));
        }
        v.push(
            Var::string("end", vr::END)
                .parameter("A")
                .describe("Rig end: A (x = +truck_center) or B (x = -truck_center)"),
        );
        for (i, (n, u, d)) in INPUTS.iter().enumerate() {
            v.push(Var::real(n, vr::input(i)).input(input_start(i, &rest)).unit(u).describe(d));
        }
        for (i, (n, u, d)) in OUTPUTS.iter().enumerate() {
            v.push(Var::real(n, vr::output(i)).output().no_feedthrough().unit(u).describe(d));
        }
        for (i, (n, u, d)) in CALCULATED.iter().enumerate() {
            v.push(Var::real(n, vr::CALC0 + i as u32).calculated_parameter().unit(u).describe(d));
        }
        v.push(
            Var::integer("substeps", vr::SUBSTEPS)
                .output()
                .no_feedthrough()
                .discrete()
                .initial(Initial::Exact)
                .start(0)
                .describe("Diagnostic: internal sub-steps of the last communication step"),
        );
        Ok(v)
    }

    fn new(_res: &Resources, _io: &Io) -> Result<Self, ModelError> {
        Ok(Bolster { p: Params::default(), q: [0.0; 5], v: [0.0; 5], fr: Friction::default() })
    }

    fn initialize(&mut self, io: &mut Io, _log: &mut dyn Log) -> Result<(), ModelError> {
        self.p = params_from(io)?;
        let x_center = match io.string(vr::END) {
            "A" | "a" => TRUCK_CENTER,
            "B" | "b" => -TRUCK_CENTER,
            other => return Err(ModelError(format!("parameter 'end' = '{other}': must be 'A' or 'B'"))),
        };
        let rest = self.p.rest();
        self.q = [0.0, 0.0, rest.z, 0.0, 0.0];
        self.v = [0.0; 5];
        let body_f = 4.0 * self.p.rim(rest.seat) + 2.0 * self.p.sb(self.p.sb_rest_d());
        let calc =
            [rest.z, rest.seat, rest.body_z, body_f, x_center, self.p.sb_d_knee(), self.p.sb_rest_d(), self.p.sb_d0()];
        for (i, x) in calc.into_iter().enumerate() {
            io.set_real(vr::CALC0 + i as u32, x);
        }
        let d = drive_from(io)?;
        self.fr = Friction::anchored(&self.p, &d, &self.q, 0.0);
        let (qf, c) = dynamics::eval(&self.p, &d, &self.q, &self.v, 0.0);
        self.write_outputs(io, &d, &qf, &c, 0.0);
        io.set_integer(vr::SUBSTEPS, 0);
        Ok(())
    }

    fn step(&mut self, io: &mut Io, h: f64, log: &mut dyn Log) -> Result<StepOutcome, ModelError> {
        let d = drive_from(io)?;
        let n = dynamics::substeps(&self.p, &d, h).map_err(ModelError)?;
        let (mut q, mut v, mut fr) = (self.q, self.v, self.fr);
        let (qf, c) = dynamics::advance(&self.p, &d, &mut q, &mut v, &mut fr, h, n);
        if !q.iter().chain(v.iter()).chain(fr.to_values().iter()).all(|x| x.is_finite()) {
            return Err(ModelError(format!(
                "bolster state became non-finite at t = {} (q = {q:?}, v = {v:?})",
                io.time() + h
            )));
        }
        self.q = q;
        self.v = v;
        self.fr = fr;
        self.write_outputs(io, &d, &qf, &c, h);
        io.set_integer(vr::SUBSTEPS, n as i32);
        if log.enabled("logModel") {
            log.log(
                "logModel",
                &format!(
                    "t={} substeps={n} radial_gap={} sb.d=({}, {})",
                    io.time() + h,
                    c.radial_gap,
                    c.sb_d[0],
                    c.sb_d[1]
                ),
            );
        }
        Ok(StepOutcome::Done)
    }

    /// Pose, velocity, the friction state and the validated parameters (so a state restored into any instance
    /// steps the same).
    fn save(&self, out: &mut Vec<u8>) {
        for x in self.q.iter().chain(self.v.iter()).chain(self.fr.to_values().iter()).chain(self.p.to_values().iter()) {
            out.extend_from_slice(&x.to_le_bytes());
        }
    }

    fn load(&mut self, bytes: &[u8]) -> Result<(), ModelError> {
        const F0: usize = 10;
        const P0: usize = F0 + Friction::LEN;
        const LEN: usize = 8 * (P0 + params::N);
        if bytes.len() != LEN {
            return Err(ModelError(format!("rr_bolster model state is {LEN} bytes, got {}", bytes.len())));
        }
        let x: Vec<f64> = bytes.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().unwrap())).collect();
        let mut pv = [0.0; params::N];
        pv.copy_from_slice(&x[P0..]);
        self.p = Params::from_values(&pv).map_err(ModelError)?;
        let mut fv = [0.0; Friction::LEN];
        fv.copy_from_slice(&x[F0..P0]);
        self.fr = Friction::from_values(&fv);
        self.q.copy_from_slice(&x[..5]);
        self.v.copy_from_slice(&x[5..10]);
        Ok(())
    }
}

fmi_export::export_fmu!(Bolster);
