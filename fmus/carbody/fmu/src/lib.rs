//! `rr_carbody`: the flexible C70E car body FMU. The model is `carbody::dynamics` (modal body on the
//! load bar, exact held-input integration); this crate only declares the variables — generated from the modal
//! file in `resources/modal.json`, so the data is the one source of the measuring points and gauges — and maps
//! them to the model. Ports: docs/ports.md; model: docs/carbody.md.
mod cache;

use carbody::draft_gear::{ActuatorLink, CouplerHead, DraftGearLaw, RANGES as DG_RANGES};
use carbody::dynamics::{parse_overrides, range, Body, Settings, DEFAULT_REST_Z};
use carbody::ports::{acc_ports, force_ports, motion_ports, signature, ENDS};
use carbody::ModalFile;
use fmi_export::{DefaultExperiment, Io, Log, Model, ModelError, ModelInfo, Resources, StepOutcome, Var};
use std::path::PathBuf;
use std::sync::Arc;

/// The modal file inside the FMU's `resources/`.
pub const MODAL_RESOURCE: &str = "modal.json";

/// Value references (per base type).
pub mod vr {
    pub const TIME: u32 = 0;
    pub const G: u32 = 1;
    pub const LOAD_BAR_K: u32 = 2;
    pub const LOAD_BAR_C: u32 = 3;
    pub const REST_Z: u32 = 4;
    pub const DAMPING_BAND: u32 = 5;
    pub const DAMPING_ABOVE: u32 = 6;
    /// Draft gear law (`carbody::draft_gear::DraftGearLaw`), in field order.
    pub const DG_TRAVEL: u32 = 7;
    pub const DG_F_SOLID: u32 = 8;
    pub const DG_K0: u32 = 9;
    pub const DG_PRELOAD: u32 = 10;
    pub const DG_UNLOADING: u32 = 11;
    pub const DG_K_LOCK: u32 = 12;
    pub const DG_K_SOLID: u32 = 13;
    pub const QUASI_STATIC_ABOVE: u32 = 14;
    /// Force inputs from here, in `carbody::ports::force_ports` order.
    pub const IN0: u32 = 100;
    /// Motion outputs from here, in `carbody::ports::motion_ports` order.
    pub const OUT0: u32 = 200;
    /// The coupler actuator's slopes and reference motion (stiffness-augmented coupling, docs/ports.md).
    pub const COUPLER_K: u32 = 121;
    pub const COUPLER_C: u32 = 122;
    pub const COUPLER_X_MEAS: u32 = 123;
    pub const COUPLER_V_MEAS: u32 = 124;
    /// Draft gear travel (head − body coupler point) and its force on the body.
    pub const DG_D: u32 = 242;
    pub const DG_F: u32 = 243;
    pub const LOAD_BAR_F: u32 = 250;
    pub const MASS: u32 = 300;
    pub const WEIGHT_A: u32 = 301;
    pub const WEIGHT_B: u32 = 302;
    pub const REST_SPREAD: u32 = 303;
    pub const REST_IMBALANCE: u32 = 304;
    /// `acc.<point>` from here, in modal-file order (room for 300 measuring axes).
    pub const ACC0: u32 = 400;
    /// `stress.<gauge>` from here, in modal-file order. Kept compact (below 4 × the variable count + 1024) so
    /// the export layer's value-reference lookup is a dense array index, not a binary search: with 1000/2000
    /// the ~75 accesses per step cost more than the modal step itself.
    pub const STRESS0: u32 = 700;
    /// String parameters.
    pub const MODAL_FILE: u32 = 1;
    pub const DAMPING_OVERRIDES: u32 = 2;
    /// Integer calculated parameter: number of modes.
    pub const MODES: u32 = 1;
}

/// Static weight share of each end (A, B), N: moment balance of m·g about the two center plates.
pub fn weight_split(file: &ModalFile, g: f64) -> [f64; 2] {
    let end_x = |e: &str| {
        let xs: Vec<f64> = (1..=4)
            .filter_map(|i| file.points.iter().find(|p| p.name == format!("{e}.cp{i}")))
            .map(|p| p.position[0])
            .collect();
        xs.iter().sum::<f64>() / xs.len().max(1) as f64
    };
    let (xa, xb) = (end_x("a"), end_x("b"));
    let w = file.rigid_body.mass * g;
    let wa = if (xa - xb).abs() > 0.0 { w * (file.rigid_body.center_of_gravity[0] - xb) / (xa - xb) } else { 0.5 * w };
    [wa, w - wa]
}

/// Start value of each force input: each end's weight share on its four rim points, nothing elsewhere.
fn input_starts(file: &ModalFile) -> Vec<f64> {
    let w = weight_split(file, Settings::default().g);
    force_ports()
        .iter()
        .map(|p| match ENDS.iter().position(|e| p.point.starts_with(&format!("{e}.cp")) && p.dir == 2) {
            Some(e) => w[e] / 4.0,
            None => 0.0,
        })
        .collect()
}

fn resource_path(res: &Resources) -> Result<PathBuf, ModelError> {
    res.path(MODAL_RESOURCE).map_err(ModelError)
}

fn settings_from(io: &Io) -> Result<Settings, ModelError> {
    Ok(Settings {
        g: io.real(vr::G),
        load_bar_k: io.real(vr::LOAD_BAR_K),
        load_bar_c: io.real(vr::LOAD_BAR_C),
        rest_z: io.real(vr::REST_Z),
        band_hz: io.real(vr::DAMPING_BAND),
        zeta_above: io.real(vr::DAMPING_ABOVE),
        quasi_static_hz: io.real(vr::QUASI_STATIC_ABOVE),
        overrides: parse_overrides(io.string(vr::DAMPING_OVERRIDES))
            .map_err(|e| ModelError(format!("parameter 'damping.overrides': {e}")))?,
    })
}

fn draft_gear_from(io: &Io) -> Result<DraftGearLaw, ModelError> {
    let law = DraftGearLaw {
        travel: io.real(vr::DG_TRAVEL),
        force_solid: io.real(vr::DG_F_SOLID),
        k0: io.real(vr::DG_K0),
        preload: io.real(vr::DG_PRELOAD),
        unloading: io.real(vr::DG_UNLOADING),
        k_lock: io.real(vr::DG_K_LOCK),
        k_solid: io.real(vr::DG_K_SOLID),
    };
    law.validate().map_err(ModelError)?;
    Ok(law)
}

pub struct CarBody {
    resource: PathBuf,
    /// The file in use (resources or `modal.file`) and its path.
    path: PathBuf,
    file: Arc<ModalFile>,
    body: Body,
    u: Vec<f64>,
    input_names: Vec<String>,
    /// The draft gear and the coupler head the actuator's rod is attached to.
    law: DraftGearLaw,
    head: CouplerHead,
    /// Index of `coupler.F` among the force inputs; of `coupler.x`, `coupler.v` among the motion outputs.
    coupler_in: usize,
    coupler_out: [usize; 2],
    actuator: ActuatorLink,
}

impl CarBody {
    /// Loads the file named by `modal.file` (or the resource) and builds the system for the parameters in `io`.
    fn load(resource: PathBuf, io: &Io) -> Result<CarBody, ModelError> {
        let own = cache::file(&resource)?;
        let param = io.string(vr::MODAL_FILE);
        let (path, file) = if param.is_empty() {
            (resource.clone(), own)
        } else {
            let p = PathBuf::from(param);
            let f = cache::file(&p)?;
            if signature(&f) != signature(&own) {
                return Err(ModelError(format!(
                    "parameter 'modal.file' = '{param}': its measuring points/gauges differ from the packaged file's ({:?} vs {:?}); package an FMU for it with `railrig package --modal FILE`",
                    signature(&f).1,
                    signature(&own).1
                )));
            }
            (p, f)
        };
        let settings = settings_from(io)?;
        let sys = cache::system(&path, &file, &settings)?;
        let n_in = sys.n_inputs;
        let names: Vec<String> = force_ports().into_iter().map(|p| p.name).collect();
        let coupler_in = names.iter().position(|n| n == "coupler.F").expect("coupler.F is a force port");
        let motion: Vec<String> = motion_ports().into_iter().map(|p| p.name).collect();
        let at = |n: &str| motion.iter().position(|m| m == n).expect("coupler motion port");
        Ok(CarBody {
            resource,
            path,
            file,
            body: Body::new(sys),
            u: vec![0.0; n_in],
            input_names: names,
            law: draft_gear_from(io)?,
            head: CouplerHead::default(),
            coupler_in,
            coupler_out: [at("coupler.x"), at("coupler.v")],
            actuator: ActuatorLink::default(),
        })
    }

    pub fn body(&self) -> &Body {
        &self.body
    }

    fn read_inputs(&mut self, io: &Io) -> Result<(), ModelError> {
        for (k, u) in self.u.iter_mut().enumerate() {
            *u = io.real(vr::IN0 + k as u32);
            if !u.is_finite() {
                return Err(ModelError(format!(
                    "input '{}' (value reference {}) = {} is not finite",
                    self.input_names[k],
                    vr::IN0 + k as u32,
                    *u
                )));
            }
        }
        let a = ActuatorLink {
            f: self.u[self.coupler_in],
            k: io.real(vr::COUPLER_K),
            c: io.real(vr::COUPLER_C),
            x_meas: io.real(vr::COUPLER_X_MEAS),
            v_meas: io.real(vr::COUPLER_V_MEAS),
        };
        for (name, x, nonneg) in [
            ("coupler.K", a.k, true),
            ("coupler.C", a.c, true),
            ("coupler.x_meas", a.x_meas, false),
            ("coupler.v_meas", a.v_meas, false),
        ] {
            if !x.is_finite() || (nonneg && x < 0.0) {
                return Err(ModelError(format!(
                    "input '{name}' = {x} must be finite{}",
                    if nonneg { " and >= 0" } else { "" }
                )));
            }
        }
        self.actuator = a;
        Ok(())
    }

    fn write_outputs(&self, io: &mut Io) {
        let b = &self.body;
        for i in 0..b.sys.n_motion() {
            io.set_real(vr::OUT0 + i as u32, b.motion(i));
        }
        io.set_real(vr::OUT0 + self.coupler_out[0] as u32, self.head.x);
        io.set_real(vr::OUT0 + self.coupler_out[1] as u32, self.head.v);
        io.set_real(vr::DG_D, self.head.gear.s);
        io.set_real(vr::DG_F, self.head.gear.force);
        io.set_real(vr::LOAD_BAR_F, b.load_bar_force());
        for a in 0..b.sys.n_acc() {
            io.set_real(vr::ACC0 + a as u32, b.acc(a));
        }
        for g in 0..b.sys.n_gauges() {
            io.set_real(vr::STRESS0 + g as u32, b.stress(g));
        }
    }
}

impl Model for CarBody {
    const INFO: ModelInfo = ModelInfo {
        identifier: "rr_carbody",
        name: "rr_carbody",
        description: "RailRig flexible car body: modal body (modes from resources/modal.json) on the B-end load bar, exact integration for held contact forces, accelerations at the measuring points, gauge stresses",
        author: "RailRig",
        version: env!("CARGO_PKG_VERSION"),
        variable_step: true,
        input_derivative_order: 0,
        max_output_derivative_order: 0,
        needs_resources: true,
        default_experiment: Some(DefaultExperiment { start_time: 0.0, stop_time: 1.0, tolerance: None, step_size: Some(2.5e-4) }),
        log_categories: &[("logModel", "Initialization: modal file, modes, static equilibrium")],
    };

    fn variables(res: &Resources) -> Result<Vec<Var>, ModelError> {
        let path = resource_path(res)?;
        let file = cache::file(&path)?;
        let d = Settings::default();
        // An inconsistent file fails here with its reason (its start values would otherwise only show up as a
        // GUID mismatch).
        cache::system(&path, &file, &d)?;
        let mut v = vec![
            Var::time(vr::TIME),
            Var::real("g", vr::G).parameter(d.g).unit("m/s2").min(range("g").0).max(range("g").1).describe("Gravitational acceleration (weight included: forces are total forces)"),
            Var::real("load_bar.k", vr::LOAD_BAR_K).parameter(d.load_bar_k).unit("N/m").min(range("load_bar.k").0).max(range("load_bar.k").1).describe("Longitudinal load bar holding the B end: stiffness to ground along x at the load_bar point (0: free)"),
            Var::real("load_bar.c", vr::LOAD_BAR_C).parameter(d.load_bar_c).unit("N.s/m").min(range("load_bar.c").0).max(range("load_bar.c").1).describe("Load bar damping"),
            Var::real("rest.z", vr::REST_Z).parameter(DEFAULT_REST_Z).unit("m").min(range("rest.z").0).max(range("rest.z").1).describe("Height the contact points rest at (bind to the bolsters' rest.body.z; default: rr_bolster's for its defaults)"),
            Var::real("damping.band", vr::DAMPING_BAND).parameter(d.band_hz).unit("Hz").min(range("damping.band").0).max(range("damping.band").1).describe("Top of the test band: modes above it get damping.above, modes below keep the modal file's ratio"),
            Var::real("damping.above", vr::DAMPING_ABOVE).parameter(d.zeta_above).min(range("damping.above").0).max(range("damping.above").1).describe("Modal damping ratio above the test band (paper: 1 %)"),
            Var::real("modes.quasi_static_above", vr::QUASI_STATIC_ABOVE).parameter(d.quasi_static_hz).unit("Hz").min(range("modes.quasi_static_above").0).max(range("modes.quasi_static_above").1).describe("Supported-body modes above this frequency follow the held force statically (the contact points' local flexibility; a co-simulation step cannot carry their dynamics)"),
        ];
        let dg = DraftGearLaw::default();
        for (r, name, x, unit, desc) in [
            (vr::DG_TRAVEL, "draft_gear.travel", dg.travel, "m", "Draft gear travel to solid"),
            (vr::DG_F_SOLID, "draft_gear.F_solid", dg.force_solid, "N", "Draft gear loading-branch force at solid"),
            (
                vr::DG_K0,
                "draft_gear.k0",
                dg.k0,
                "N/m",
                "Draft gear loading-branch stiffness at zero travel (rises with travel)",
            ),
            (vr::DG_PRELOAD, "draft_gear.preload", dg.preload, "N", "Draft gear preload: force to start it moving"),
            (
                vr::DG_UNLOADING,
                "draft_gear.unloading",
                dg.unloading,
                "",
                "Draft gear unloading force / loading force at the same travel",
            ),
            (
                vr::DG_K_LOCK,
                "draft_gear.k_lock",
                dg.k_lock,
                "N/m",
                "Stiffness of the friction-locked gear (transition between the branches)",
            ),
            (vr::DG_K_SOLID, "draft_gear.k_solid", dg.k_solid, "N/m", "Stiffness beyond solid"),
        ] {
            let (_, lo, hi) =
                DG_RANGES.iter().find(|d| d.0 == name).copied().expect("a range per draft gear parameter");
            let mut var = Var::real(name, r).parameter(x).min(lo).max(hi).describe(desc);
            if !unit.is_empty() {
                var = var.unit(unit);
            }
            v.push(var);
        }
        v.extend([
            Var::string("modal.file", vr::MODAL_FILE).parameter("").describe(
                "Path of another modal file with the same measuring points and gauges (empty: resources/modal.json)",
            ),
            Var::string("damping.overrides", vr::DAMPING_OVERRIDES)
                .parameter("")
                .describe("Per-mode damping ratios 'mode:ratio, ...' (file mode index), overriding the rest"),
        ]);
        for (k, (p, start)) in force_ports().iter().zip(input_starts(&file)).enumerate() {
            v.push(Var::real(&p.name, vr::IN0 + k as u32).input(start).unit("N").describe(&p.description));
        }
        for (i, p) in motion_ports().iter().enumerate() {
            // From the state integrated over the last step with the inputs held: no direct feedthrough (what lets
            // a Gauss-Seidel master open the bolster–body loop here). At initialization they do depend on the
            // inputs (static equilibrium), which the undeclared initial dependencies say.
            v.push(
                Var::real(&p.name, vr::OUT0 + i as u32)
                    .output()
                    .no_feedthrough()
                    .unit(if p.velocity { "m/s" } else { "m" })
                    .describe(&p.description),
            );
        }
        for (r, name, unit, desc) in [
            (vr::COUPLER_K, "coupler.K", "N/m", "Coupler actuator stiffness seen from its rod (>= 0; 0: plain force)"),
            (vr::COUPLER_C, "coupler.C", "N.s/m", "Coupler actuator damping seen from its rod (>= 0)"),
            (
                vr::COUPLER_X_MEAS,
                "coupler.x_meas",
                "m",
                "The coupler actuator's x_meas: rod position its F, K, C refer to",
            ),
            (vr::COUPLER_V_MEAS, "coupler.v_meas", "m/s", "The coupler actuator's v_meas"),
        ] {
            v.push(Var::real(name, r).input(0.0).unit(unit).describe(desc));
        }
        v.push(
            Var::real("draft_gear.d", vr::DG_D)
                .output()
                .no_feedthrough()
                .unit("m")
                .describe("Draft gear travel: coupler head minus the body's coupler point along x (> 0 draft)"),
        );
        v.push(
            Var::real("draft_gear.F", vr::DG_F)
                .output()
                .no_feedthrough()
                .unit("N")
                .describe("Draft gear force on the car body along x (what coupler.F delivers through the gear)"),
        );
        v.push(
            Var::real("load_bar.F", vr::LOAD_BAR_F)
                .output()
                .no_feedthrough()
                .unit("N")
                .describe("Force of the load bar on the car body along x"),
        );
        for (a, p) in acc_ports(&file).iter().enumerate() {
            // p̈ = f − C ṗ − Λ p, evaluated at the end of the step with the force held over it: a force set
            // after the step changes it only at the next step, so no direct feedthrough.
            v.push(Var::real(&p.name, vr::ACC0 + a as u32).output().no_feedthrough().unit("m/s2").describe(&format!(
                "Acceleration at measuring point {} along {}",
                p.point,
                carbody::ports::AXES[p.dir]
            )));
        }
        for (g, ga) in file.gauges.iter().enumerate() {
            v.push(
                Var::real(&format!("stress.{}", ga.name), vr::STRESS0 + g as u32)
                    .output()
                    .no_feedthrough()
                    .unit("MPa")
                    .describe(&format!("Gauge {}: {} (calibration factor applied)", ga.name, ga.description)),
            );
        }
        for (r, name, unit, desc) in [
            (vr::MASS, "mass", "kg", "Total mass of the body (modal file)"),
            (vr::WEIGHT_A, "weight.a", "N", "Static vertical load on the A-end bolster (bind to its load)"),
            (vr::WEIGHT_B, "weight.b", "N", "Static vertical load on the B-end bolster"),
            (vr::REST_SPREAD, "rest.spread", "m", "Static equilibrium: largest deviation of a vertical contact point from rest.z (elastic sag differences)"),
            (vr::REST_IMBALANCE, "rest.imbalance", "", "Static equilibrium: unbalanced rigid-body force of the start inputs and the weight, relative to the weight (0: at rest)"),
        ] {
            let mut var = Var::real(name, r).calculated_parameter().describe(desc);
            if !unit.is_empty() {
                var = var.unit(unit);
            }
            v.push(var);
        }
        v.push(
            Var::integer("modes", vr::MODES)
                .calculated_parameter()
                .describe("Number of modes integrated (rigid, elastic, attachment)"),
        );
        Ok(v)
    }

    fn new(res: &Resources, io: &Io) -> Result<Self, ModelError> {
        CarBody::load(resource_path(res)?, io)
    }

    fn initialize(&mut self, io: &mut Io, log: &mut dyn Log) -> Result<(), ModelError> {
        let settings = settings_from(io)?;
        let path = if io.string(vr::MODAL_FILE).is_empty() {
            self.resource.clone()
        } else {
            PathBuf::from(io.string(vr::MODAL_FILE))
        };
        if settings != self.body.sys.settings || path != self.path {
            *self = CarBody::load(self.resource.clone(), io)?;
        }
        self.law = draft_gear_from(io)?;
        self.read_inputs(io)?;
        let rest = self.body.rest(&self.u).map_err(ModelError)?;
        self.head = CouplerHead::at_rest(&self.law, self.body.motion(self.coupler_out[0]), self.u[self.coupler_in]);
        let w = weight_split(&self.file, settings.g);
        io.set_real(vr::MASS, self.file.rigid_body.mass);
        io.set_real(vr::WEIGHT_A, w[0]);
        io.set_real(vr::WEIGHT_B, w[1]);
        io.set_real(vr::REST_SPREAD, rest.spread);
        io.set_real(vr::REST_IMBALANCE, rest.imbalance);
        io.set_integer(vr::MODES, self.body.sys.n as i32);
        self.write_outputs(io);
        if rest.imbalance > 1e-9 && log.enabled("logStatusWarning") {
            log.log(
                "logStatusWarning",
                &format!(
                    "start forces and weight do not balance (relative imbalance {:.3e}): the body starts accelerating",
                    rest.imbalance
                ),
            );
        }
        if log.enabled("logModel") {
            let s = &self.body.sys;
            let n_rigid = s.rigid.iter().filter(|&&r| r).count();
            log.log(
                "logModel",
                &format!(
                    "{}: {} modes ({n_rigid} rigid with the load bar), rest spread {:.3e} m, imbalance {:.3e}",
                    self.path.display(),
                    s.n,
                    rest.spread,
                    rest.imbalance
                ),
            );
        }
        Ok(())
    }

    fn step(&mut self, io: &mut Io, h: f64, _log: &mut dyn Log) -> Result<StepOutcome, ModelError> {
        self.read_inputs(io)?;
        // The head balances the actuator against the gear at the end of the step, the body's coupler point
        // extrapolated there; the gear's force is what the body receives over the step.
        let x_body = self.body.motion(self.coupler_out[0]) + h * self.body.motion(self.coupler_out[1]);
        self.head = self.head.balance(&self.law, &self.actuator, x_body, h);
        self.u[self.coupler_in] = self.head.gear.force;
        self.body.step(&self.u, h);
        if !self.body.is_finite() {
            return Err(ModelError(format!("car body state became non-finite at t = {}", io.time() + h)));
        }
        self.write_outputs(io);
        Ok(StepOutcome::Done)
    }

    /// Modal coordinates, velocities and the held modal force of the last step (for the accelerations), then
    /// the coupler head (x, v) and the draft gear's history (travel, force).
    fn save(&self, out: &mut Vec<u8>) {
        let (p, v) = self.body.state();
        out.extend_from_slice(&(p.len() as u32).to_le_bytes());
        let head = [self.head.x, self.head.v, self.head.gear.s, self.head.gear.force];
        for x in p.iter().chain(v).chain(self.body.modal_forces()).chain(&head) {
            out.extend_from_slice(&x.to_le_bytes());
        }
    }

    fn load(&mut self, bytes: &[u8]) -> Result<(), ModelError> {
        let n = self.body.sys.n;
        let len = 4 + 24 * n + 32;
        if bytes.len() != len || u32::from_le_bytes(bytes[..4].try_into().unwrap_or([0; 4])) as usize != n {
            return Err(ModelError(format!("rr_carbody model state must hold 3 × {n} modal values and 4 coupler values ({len} bytes), got {} bytes", bytes.len())));
        }
        let x: Vec<f64> =
            bytes[4..].chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes"))).collect();
        self.body.set_state(&x[..n], &x[n..2 * n], &x[2 * n..3 * n]).map_err(ModelError)?;
        let hd = &x[3 * n..];
        self.head =
            CouplerHead { x: hd[0], v: hd[1], gear: carbody::draft_gear::DraftGearState { s: hd[2], force: hd[3] } };
        Ok(())
    }
}

fmi_export::export_fmu!(CarBody);
