//! The assembled virtual rig (docs/rig.md): the flexible car body, the two dummy bolsters with
//! five actuators each and the coupler actuator, connected as the FMUs' port contracts say (docs/ports.md), with
//! parameter bindings that put the whole rig in static equilibrium at t = 0, and seven open drive inputs
//! `u1..u7` (the drive channels of docs/design.md: the TWR drives, then the coupler force).
//!
//! Format-neutral: [`build`] returns a [`SystemStructure`]; `ssp::write_ssp` writes it, [`cosim::execution`]
//! runs it. The equilibrium is solved with the FMUs' own model libraries and checked by an initial exchange of
//! the assembled FMUs (`rest`).
mod case;
mod modes;
mod player;
pub mod reference;
mod rest;
mod twr;

pub(crate) use case::RigCase;
pub use modes::{rig_modes, FreeMode, RigMode, RigModes};
pub use player::{Drive, PLAYER};
pub(crate) use rest::RestState;
pub use twr::{TwrTarget, TWR};

use actuator::Class;
use cosim::coupling::InputApprox;
use cosim::execution::AlgorithmChoice;
use cosim::system::{Connection, ConnectorKind, Endpoint, Linear, StartValue, SystemConnector, SystemStructure};
use std::path::{Path, PathBuf};

/// Component names. One bolster per end; its actuators are `<end>_<slot>`.
pub const CARBODY: &str = "car";
pub const BOLSTERS: [&str; 2] = ["bol_a", "bol_b"];
pub(crate) const COUPLER: &str = "cpl";
/// The five actuator slots of a bolster (docs/ports.md rr_bolster), with their class.
pub(crate) const SLOTS: [(&str, Class); 5] = [
    ("zl", Class::Vertical),
    ("zr", Class::Vertical),
    ("y", Class::Lateral),
    ("xl", Class::Longitudinal),
    ("xr", Class::Longitudinal),
];
/// The drive inputs in the channel order of docs/design.md, "Drive channels" (system connector, actuator
/// component).
pub const DRIVES: [(&str, &str); 7] =
    [("u1", "a_zl"), ("u2", "a_zr"), ("u3", "a_y"), ("u4", "b_zl"), ("u5", "b_zr"), ("u6", "b_y"), ("u7", COUPLER)];

/// Body motion ports the bolster reads, per end (`body.<port>` ← carbody `<e>.<port>`).
pub(crate) const BODY_MOTION: [&str; 20] = [
    "cp1.z", "cp1.vz", "cp2.z", "cp2.vz", "cp3.z", "cp3.vz", "cp4.z", "cp4.vz", "cp.x", "cp.y", "cp.vx", "cp.vy",
    "sbl.z", "sbl.vz", "sbl.x", "sbl.vx", "sbr.z", "sbr.vz", "sbr.x", "sbr.vx",
];
/// Contact forces on the body, per end (carbody `<e>.<port>` ← bolster `<port>`).
pub const BODY_FORCES: [&str; 10] =
    ["cp1.Fz", "cp2.Fz", "cp3.Fz", "cp4.Fz", "cp.Fx", "cp.Fy", "sbl.Fz", "sbl.Fx", "sbr.Fz", "sbr.Fx"];
/// The bolster output that feeds the car body's force input `f`: the body's `cp.Fy` takes the bolster's total
/// lateral force (`body.Fy` = plate + both side bearings: they share the plate's x and contact plane, so the
/// sum acts on the same line), every other input the bolster output of the same name.
pub(crate) fn bolster_source(f: &str) -> &str {
    if f == "cp.Fy" {
        "body.Fy"
    } else {
        f
    }
}
/// The vertical contact forces of one end (their sum carries that end's weight share).
pub(crate) const VERTICAL_FORCES: [&str; 6] = ["cp1.Fz", "cp2.Fz", "cp3.Fz", "cp4.Fz", "sbl.Fz", "sbr.Fz"];

/// The DefaultExperiment's stop time of the rig without a drive [s].
pub(crate) const DEFAULT_STOP: f64 = 1.0;

/// Car body load case: which modal file the car body FMU carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LoadCase {
    Loaded,
    Empty,
}

impl LoadCase {
    pub fn name(self) -> &'static str {
        match self {
            LoadCase::Loaded => "loaded",
            LoadCase::Empty => "empty",
        }
    }
    pub(crate) fn parse(s: &str) -> Result<LoadCase, String> {
        match s {
            "loaded" => Ok(LoadCase::Loaded),
            "empty" => Ok(LoadCase::Empty),
            _ => Err(format!("load = '{s}': must be \"loaded\" or \"empty\"")),
        }
    }
}

/// The packaged FMUs the rig is built from.
#[derive(Debug, Clone)]
pub struct Fmus {
    pub(crate) actuator: PathBuf,
    pub(crate) bolster: PathBuf,
    /// The car body FMU carrying the modal file of the load case.
    pub carbody: PathBuf,
}

impl Fmus {
    /// `rr_actuator.fmu`, `rr_bolster.fmu`, `rr_carbody.fmu` in one folder (what `railrig package` writes).
    pub fn in_dir(dir: &Path) -> Fmus {
        Fmus {
            actuator: dir.join("rr_actuator.fmu"),
            bolster: dir.join("rr_bolster.fmu"),
            carbody: dir.join("rr_carbody.fmu"),
        }
    }
    /// Each file exists, or an error naming the missing one.
    pub fn check(&self) -> Result<(), String> {
        for p in [&self.actuator, &self.bolster, &self.carbody] {
            if !p.is_file() {
                return Err(format!("{}: no such FMU (run `railrig package`, or pass --fmus DIR)", p.display()));
            }
        }
        Ok(())
    }
}

/// The rig's settings (the case file's `[rig]` table, docs/case.md).
#[derive(Debug, Clone, PartialEq)]
pub struct RigSettings {
    /// Radial center-plate clearance of both bolsters \[m\] (1 mm after the fix, 2 mm as built).
    pub gap: f64,
    pub load: LoadCase,
    /// Communication step \[s\].
    pub step: f64,
    /// Master algorithm the rig is run with (the SSP carries the step; `railrig simulate` takes the algorithm
    /// as `--algorithm`, see docs/rig.md).
    pub algorithm: AlgorithmChoice,
    /// Factors on the car body's elastic stiffness and modal damping (1, 1: the body as packaged; a
    /// uniform modulus change, `carbody::ModalFile::perturbed`), for a rig whose body differs from the one
    /// another rig or the line vehicle was made with.
    pub body_stiffness: f64,
    pub body_damping: f64,
}

impl Default for RigSettings {
    fn default() -> Self {
        // Gauss-Seidel at 0.125 ms: the measured stable choice (docs/rig.md "Stable communication steps"): Jacobi
        // needs 0.0625 ms for the body–bolster rims, and at 0.25 ms the coupler link limit-cycles
        RigSettings {
            gap: 1e-3,
            load: LoadCase::Loaded,
            step: 1.25e-4,
            algorithm: AlgorithmChoice::GaussSeidel(InputApprox::Linear),
            body_stiffness: 1.0,
            body_damping: 1.0,
        }
    }
}

/// The free parameters of the rest state: the car body's contact height and each bolster's height. Everything
/// else follows from them and the FMUs' defaults (see [`rest`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Heights {
    /// Car body `rest.z`: where its vertical contact points rest [m].
    pub(crate) body_z: f64,
    /// Bolster heights (A, B) [m]: the air-spring pressure is chosen so each bolster rests there.
    pub(crate) bolster_z: [f64; 2],
    /// Static load on each bolster [N] (the car body's `weight.a`, `weight.b`).
    pub(crate) load: [f64; 2],
    /// Each bolster's side-bearing shim `sb.shim` [m] (set by the rest solve: installed state on the assembled car).
    pub(crate) sb_shim: [f64; 2],
}

/// A built rig: the system and the rest state it starts in.
#[derive(Debug, Clone)]
pub struct Rig {
    pub system: SystemStructure,
    pub rest: RestState,
    pub settings: RigSettings,
}

impl Rig {
    /// The system without the drive inputs `u1..u7` (the commands stay at their rest bindings): for masters
    /// that cannot read SSP system-level connectors (libcosim refuses the archive with them, docs/rig.md).
    pub fn without_drive_inputs(&self) -> SystemStructure {
        let mut s = self.system.clone();
        s.connectors.clear();
        s.connections.retain(|c| c.start.component.is_some());
        s
    }
}

fn end_prefix(e: usize) -> &'static str {
    ["a", "b"][e]
}

/// The air-spring gauge pressure that makes a bolster with the default mass, air-spring stiffness and area rest
/// at height `z` under `load` (rr_bolster: z = (2·p·A − load − m·g)/(2·k)).
pub(crate) fn air_pressure(load: f64, z: f64) -> f64 {
    let p = bolster::params::Params::default();
    (2.0 * p.air_k * z + load + p.m * bolster::params::G) / (2.0 * p.air_a)
}

/// The assembled system for given rest heights: components, parameter bindings, every connection, the drive
/// inputs. `start` (optional) gives start values for connected inputs (`component.input` → value), so a master
/// without an iterated initial exchange starts at the same point.
pub(crate) fn assemble(fmus: &Fmus, s: &RigSettings, h: &Heights, start: &[(String, f64)]) -> SystemStructure {
    let mut sys = SystemStructure {
        name: "railrig_rig".into(),
        step_size: Some(s.step),
        start_time: Some(0.0),
        // tools that need a stop time (OMSimulator) get one; a played drive sets its own end
        stop_time: Some(DEFAULT_STOP),
        // the algorithm the rig is stable with travels with it (docs/master.md, "Master annotation")
        algorithm: Some(s.algorithm.name().as_str().to_string()),
        input_approximation: Some(s.algorithm.inputs().as_str().to_string()),
        ..Default::default()
    };
    sys.add_component(CARBODY, &fmus.carbody).real("rest.z", h.body_z);
    for e in 0..2 {
        let (ep, bn) = (end_prefix(e), BOLSTERS[e]);
        let b = sys.add_component(bn, &fmus.bolster);
        b.set("end", StartValue::String(ep.to_uppercase()))
            .real("load", h.load[e])
            .real("air.p", air_pressure(h.load[e], h.bolster_z[e]))
            .real("cp.clearance", s.gap)
            .real("sb.shim", h.sb_shim[e]);
        for (slot, class) in SLOTS {
            let name = format!("{ep}_{slot}");
            let c = sys.add_component(&name, &fmus.actuator);
            for (p, v) in class.values() {
                if p == "control" {
                    c.set(p, StartValue::Integer(v as i32));
                } else {
                    c.real(p, v);
                }
            }
            // commands at the attachments' rest positions: vertical ones at the bolster height, the rest at 0
            let rest_cmd = if class == Class::Vertical { h.bolster_z[e] } else { 0.0 };
            c.real("cmd", rest_cmd);
            sys.connect(&format!("{bn}.act.{slot}.x"), &format!("{name}.rod.x"));
            sys.connect(&format!("{bn}.act.{slot}.v"), &format!("{name}.rod.v"));
            for p in ["F", "K", "C", "x_meas", "v_meas"] {
                sys.connect(&format!("{name}.{p}"), &format!("{bn}.act.{slot}.{p}"));
            }
        }
        for m in BODY_MOTION {
            sys.connect(&format!("{CARBODY}.{ep}.{m}"), &format!("{bn}.body.{m}"));
        }
        for f in BODY_FORCES {
            sys.connect(&format!("{bn}.{}", bolster_source(f)), &format!("{CARBODY}.{ep}.{f}"));
        }
    }
    // the coupler actuator plays the coupler force on the coupler head, which reaches the body through the car
    // body's draft gear; its axis is the body's +x, so a positive force pulls the body toward A (tension). The
    // head is massless and balanced inside the car body's step against the actuator's linearised force
    // (stiffness-augmented, as the bolster's actuator links)
    let c = sys.add_component(COUPLER, &fmus.actuator);
    for (p, v) in Class::Coupler.values() {
        if p == "control" {
            c.set(p, StartValue::Integer(v as i32));
        } else {
            c.real(p, v);
        }
    }
    c.real("cmd", 0.0);
    sys.connect(&format!("{CARBODY}.coupler.x"), &format!("{COUPLER}.rod.x"));
    sys.connect(&format!("{CARBODY}.coupler.v"), &format!("{COUPLER}.rod.v"));
    for p in ["F", "K", "C", "x_meas", "v_meas"] {
        sys.connect(&format!("{COUPLER}.{p}"), &format!("{CARBODY}.coupler.{p}"));
    }
    // drive inputs: a drive value is the displacement from the rest command (vertical: + bolster height)
    for (u, comp) in DRIVES {
        let offset = match comp {
            "a_zl" | "a_zr" => h.bolster_z[0],
            "b_zl" | "b_zr" => h.bolster_z[1],
            _ => 0.0,
        };
        sys.connectors.push(SystemConnector { name: u.into(), kind: ConnectorKind::Input });
        let transform = (offset != 0.0).then_some(Linear { factor: 1.0, offset });
        sys.connections.push(Connection { start: Endpoint::system(u), end: Endpoint::new(comp, "cmd"), transform });
    }
    for (name, v) in start {
        let ep = sys.resolve_endpoint(name);
        if let Some(c) = ep.component.as_deref().and_then(|c| sys.component_mut(c)) {
            c.real(&ep.variable, *v);
        }
    }
    sys
}

/// Builds the rig: finds the rest state (`rest::solve`) and assembles the system with it, start values
/// included. `progress` hears about each equilibrium iteration.
pub fn build(fmus: &Fmus, s: &RigSettings, progress: &mut dyn FnMut(&str)) -> Result<Rig, RigError> {
    fmus.check().map_err(RigError::Setup)?;
    if !(s.gap.is_finite() && s.gap >= 0.0) {
        return Err(RigError::Setup(format!("gap = {} m: must be a clearance >= 0", s.gap)));
    }
    if !(s.step.is_finite() && s.step > 0.0) {
        return Err(RigError::Setup(format!("step = {} s: must be > 0", s.step)));
    }
    let rest = rest::solve(fmus, s, progress)?;
    let system = assemble(fmus, s, &rest.heights, &rest.start_values);
    Ok(Rig { system, rest, settings: s.clone() })
}

/// The FMUs with the settings' body factors applied: a car body FMU whose modal file is the packaged one
/// perturbed ([`RigSettings::body_stiffness`], `body_damping`), written into `dir`; `fmus` itself when both
/// factors are 1.
pub fn with_body_factors(fmus: &Fmus, s: &RigSettings, dir: &Path) -> Result<Fmus, RigError> {
    if s.body_stiffness == 1.0 && s.body_damping == 1.0 {
        return Ok(fmus.clone());
    }
    let file = rest::modal_file(&fmus.carbody)?
        .perturbed(s.body_stiffness, s.body_damping)
        .map_err(|e| RigError::Setup(format!("car body: {e}")))?;
    let bytes = file.to_json().map_err(|e| RigError::Setup(format!("car body modal file: {e}")))?.into_bytes();
    let keep = |r: &str| r != "modal.json";
    let packaged = crate::package::repackage_with_resources(&fmus.carbody, &keep, &[("modal.json".into(), bytes)], dir)
        .map_err(|e| RigError::Setup(format!("car body with the perturbed modal file: {e:#}")))?;
    Ok(Fmus { carbody: packaged.path, ..fmus.clone() })
}

#[derive(Debug, thiserror::Error)]
pub enum RigError {
    #[error("{0}")]
    Setup(String),
    #[error(transparent)]
    Master(#[from] cosim::error::MasterError),
    #[error("the rig's rest state did not converge: {0}")]
    Rest(String),
}
