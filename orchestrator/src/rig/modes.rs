//! The rig-supported modes (docs/rig.md, "Rig-supported modes"): the assembled rig linearised about its rest
//! state in the FMUs' own model code, and the eigenvalues of that linear system.
//!
//! State: the car body's system modal coordinates and velocities (`carbody::dynamics`, load bar included),
//! each bolster's five coordinates and velocities (`bolster::dynamics`), and the eight ODE states of each of
//! the ten bolster actuators (`actuator::Actuator`, valve, cylinder and controller). The state derivative is
//! evaluated exactly as the FMUs' models define it, with the tangential contacts held at their rest anchor (plates
//! and side bearings stuck: friction acts as its pre-sliding stiffness) and every contact in its rest state;
//! the Jacobian is taken by central differences. Omitted: the coupler path (its actuator is in force control
//! at 0 N, so the coupler head carries no force at small motion). Gravity enters as the constant it is. The car body's quasi-static modes (above 1 kHz) are kept dynamic: below 30 Hz they act as the same
//! local compliance (their dynamic amplification there is below 1e-3).
use super::{air_pressure, Fmus, Rig, RigError, BODY_FORCES, BODY_MOTION, SLOTS};
use actuator::actuator::{Actuator, ActuatorInputs, State as ActState, N as ACT_N};
use bolster::dynamics::{self as bd, BolsterInputs, Friction};
use faer::Mat;

/// One mode of the linearised rig.
#[derive(Debug, Clone, serde::Serialize)]
pub struct RigMode {
    /// Damped natural frequency |λ|/2π \[Hz\] and damping ratio −Re λ/|λ|.
    pub frequency_hz: f64,
    pub damping: f64,
    /// Acceleration amplitude at each measuring point (`points` order), normalised to the largest, signed by
    /// its phase relative to the largest (in phase +, in anti-phase −).
    pub shape: Vec<f64>,
    /// The car body's free-free (file) mode carrying the largest share of the body's kinetic energy in this
    /// mode, and that share; `None` when the bolsters carry more than half of the mode's kinetic energy.
    pub body_mode: Option<usize>,
    pub body_share: f64,
    /// Share of the kinetic energy in the two bolsters.
    pub bolster_share: f64,
}

/// A free-free mode of the car body (modal file).
#[derive(Debug, Clone, serde::Serialize)]
pub struct FreeMode {
    pub index: usize,
    pub frequency_hz: f64,
    pub rigid: bool,
    /// Displacement at each measuring point per unit modal coordinate, normalised to the largest.
    pub shape: Vec<f64>,
}

#[derive(Debug, Clone, serde::Serialize)]
pub struct RigModes {
    /// Measuring points (the car body's acceleration outputs `acc.<point>`).
    pub points: Vec<String>,
    /// Rig modes below `max_hz`, ascending.
    pub modes: Vec<RigMode>,
    /// Free-free modes of the car body below `max_hz` (the rigid ones first).
    pub free_free: Vec<FreeMode>,
    /// Largest acceleration of the model at the rest point (car body modal accelerations, bolster coordinates;
    /// m/s², rad/s²): the rest point is an equilibrium of the model code up to this.
    pub rest_acceleration: f64,
    /// States of the linear model.
    pub n_states: usize,
    /// Eigenvalues [Re, Im] (1/s, rad/s) with a growth rate above 1e-3 1/s, largest first: empty when the rest
    /// state is stable.
    pub growing: Vec<[f64; 2]>,
}

/// The rig's state derivative in the model code, about the rest state.
struct Model {
    body: carbody::dynamics::Body,
    /// The weight's modal force (constant; it only matters for the rest residual).
    f_grav: Vec<f64>,
    n: usize,
    n_inputs: usize,
    force_ix: [[usize; 10]; 2],
    motion_ix: [[usize; 20]; 2],
    params: [bolster::params::Params; 2],
    friction: [Friction; 2],
    actuators: Vec<Actuator>,
    cmd: Vec<f64>,
}

const BOL: usize = 10;
/// Modes below 0.05 Hz are not listed: the supported rig has none, the linear model's free states (controller
/// integrators decoupled from the motion) sit at λ ≈ 0.
const MIN_OMEGA: f64 = 2.0 * std::f64::consts::PI * 0.05;
/// Growth rates below this (1/s) are the eigen solver's rounding about λ = 0.
const GROWTH_FLOOR: f64 = 1e-3;

impl Model {
    fn n_states(&self) -> usize {
        2 * self.n + 2 * BOL + 10 * ACT_N
    }

    fn body_motion(&mut self, x: &[f64]) -> Result<[[f64; 20]; 2], RigError> {
        let n = self.n;
        self.body.set_state(&x[..n], &x[n..2 * n], &vec![0.0; n]).map_err(RigError::Setup)?;
        Ok(std::array::from_fn(|e| std::array::from_fn(|k| self.body.motion(self.motion_ix[e][k]))))
    }

    fn inputs(m: &[f64; 20]) -> BolsterInputs {
        BolsterInputs {
            cp_z: [m[0], m[2], m[4], m[6]],
            cp_vz: [m[1], m[3], m[5], m[7]],
            cp_xy: [m[8], m[9]],
            cp_vxy: [m[10], m[11]],
            sb_z: [m[12], m[16]],
            sb_vz: [m[13], m[17]],
            sb_x: [m[14], m[18]],
            sb_vx: [m[15], m[19]],
            ..Default::default()
        }
    }

    /// ẋ at x.
    fn derivative(&mut self, x: &[f64]) -> Result<Vec<f64>, RigError> {
        let n = self.n;
        let motion = self.body_motion(x)?;
        let mut dx = vec![0.0; x.len()];
        let mut u = vec![0.0; self.n_inputs];
        for e in 0..2 {
            let o = 2 * n + BOL * e;
            let q: [f64; 5] = std::array::from_fn(|i| x[o + i]);
            let v: [f64; 5] = std::array::from_fn(|i| x[o + 5 + i]);
            let p = &self.params[e];
            let mut d = Self::inputs(&motion[e]);
            let (ya, va) = bd::attachments(p, &q, &v);
            for a in 0..5 {
                let k = 2 * n + 2 * BOL + ACT_N * (5 * e + a);
                let s = ActState::from_array(&std::array::from_fn(|i| x[k + i]));
                let act = &self.actuators[5 * e + a];
                // the actuator's force at this rod motion, no stiffness augmentation (continuous time)
                d.f[a] = act.outputs(&s, ya[a], va[a]).force;
                let ds = act.derivative(&s, &ActuatorInputs { y: ya[a], v: va[a], r: self.cmd[5 * e + a] });
                dx[k..k + ACT_N].copy_from_slice(&ds.to_array());
            }
            let (f, c) = bd::eval_with(p, &d, &q, &v, 0.0, &self.friction[e]);
            let im = bd::inv_mass(p);
            for i in 0..5 {
                dx[o + i] = v[i];
                dx[o + 5 + i] = f[i] * im[i];
            }
            // BODY_FORCES order; the body's cp.Fy carries the bolster's total lateral force (`rig::bolster_source`)
            let fy = c.cp_fy + c.sb_fy[0] + c.sb_fy[1];
            let forces = [
                c.cp_fz[0], c.cp_fz[1], c.cp_fz[2], c.cp_fz[3], c.cp_fx, fy, c.sb_fz[0], c.sb_fx[0], c.sb_fz[1],
                c.sb_fx[1],
            ];
            for k in 0..10 {
                u[self.force_ix[e][k]] = forces[k];
            }
        }
        let sys = self.body.sys.clone();
        for j in 0..n {
            let f: f64 = self.f_grav[j] + (0..self.n_inputs).map(|k| sys.input_row(k)[j] * u[k]).sum::<f64>();
            dx[j] = x[n + j];
            dx[n + j] = f - sys.c[j] * x[n + j] - sys.omega2[j] * x[j];
        }
        Ok(dx)
    }
}

/// Builds the model and its rest state from the built rig.
fn model(fmus: &Fmus, rig: &Rig) -> Result<(Model, Vec<f64>, carbody::ModalFile), RigError> {
    let file = super::rest::modal_file(&fmus.carbody)?;
    let settings = carbody::dynamics::Settings { rest_z: rig.rest.body_z, ..Default::default() };
    let sys = carbody::dynamics::System::new(&file, &settings)
        .map_err(|e| RigError::Setup(format!("car body modal file: {e}")))?;
    let (n, n_inputs) = (sys.n, sys.n_inputs);
    let fnames: Vec<String> = carbody::ports::force_ports().into_iter().map(|p| p.name).collect();
    let mnames: Vec<String> = carbody::ports::motion_ports().into_iter().map(|p| p.name).collect();
    let find = |v: &[String], s: &str| {
        v.iter().position(|x| x == s).ok_or_else(|| RigError::Setup(format!("car body has no port {s}")))
    };
    let mut force_ix = [[0; 10]; 2];
    let mut motion_ix = [[0; 20]; 2];
    let start = |name: &str| {
        rig.rest
            .start_values
            .iter()
            .find(|(k, _)| k == name)
            .map(|x| x.1)
            .ok_or_else(|| RigError::Setup(format!("the rest state has no start value {name}")))
    };
    let mut u = vec![0.0; n_inputs];
    for (e, ep) in ["a", "b"].iter().enumerate() {
        for (k, f) in BODY_FORCES.iter().enumerate() {
            force_ix[e][k] = find(&fnames, &format!("{ep}.{f}"))?;
            u[force_ix[e][k]] = start(&format!("car.{ep}.{f}"))?;
        }
        for (k, m) in BODY_MOTION.iter().enumerate() {
            motion_ix[e][k] = find(&mnames, &format!("{ep}.{m}"))?;
        }
    }
    let mut body = carbody::dynamics::Body::new(std::sync::Arc::new(sys));
    body.rest(&u).map_err(|m| RigError::Rest(format!("car body: {m}")))?;
    let (p0, _) = body.state();
    let f_grav: Vec<f64> = (0..n)
        .map(|j| body.modal_forces()[j] - (0..n_inputs).map(|k| body.sys.input_row(k)[j] * u[k]).sum::<f64>())
        .collect();
    let mut x = vec![0.0; 2 * n + 2 * BOL + 10 * ACT_N];
    x[..n].copy_from_slice(p0);
    let bp = bolster::params::Params::default();
    let params = [0, 1].map(|e| bolster::params::Params {
        load: rig.rest.load[e],
        cp_clear: rig.settings.gap,
        air_p: air_pressure(rig.rest.load[e], rig.rest.bolster_z[e]),
        sb_shim: rig.rest.sb_shim[e],
        ..bp
    });
    let mut m = Model {
        body,
        f_grav,
        n,
        n_inputs,
        force_ix,
        motion_ix,
        params,
        friction: [Friction::default(); 2],
        actuators: Vec::new(),
        cmd: Vec::new(),
    };
    let motion = m.body_motion(&x)?;
    for e in 0..2 {
        let p = &m.params[e];
        let q = [0.0, 0.0, p.rest().z, 0.0, 0.0];
        x[2 * n + BOL * e..2 * n + BOL * e + 5].copy_from_slice(&q);
        m.friction[e] = Friction::anchored(p, &Model::inputs(&motion[e]), &q, 0.0);
        let (ya, _) = bd::attachments(p, &q, &[0.0; 5]);
        for (a, (_, class)) in SLOTS.iter().enumerate() {
            let act = Actuator::new(class.params()).map_err(|e| RigError::Setup(format!("actuator: {e}")))?;
            let cmd = if *class == actuator::Class::Vertical { rig.rest.bolster_z[e] } else { 0.0 };
            let s = act.equilibrium(ya[a], cmd);
            let k = 2 * n + 2 * BOL + ACT_N * (5 * e + a);
            x[k..k + ACT_N].copy_from_slice(&s.to_array());
            m.actuators.push(act);
            m.cmd.push(cmd);
        }
    }
    Ok((m, x, file))
}

/// Perturbation size per state: 1e-9 of the state's scale (modal coordinates √kg·m, metres, pascals).
fn delta(i: usize, x: &[f64], n: usize) -> f64 {
    let scale = if i < 2 * n + 2 * BOL { 1e-3 } else { x[i].abs().max(1e-3) };
    1e-7 * scale
}

/// Linearises the rig about its rest state and returns its modes below `max_hz` beside the car body's
/// free-free modes below `max_hz`.
pub fn rig_modes(fmus: &Fmus, rig: &Rig, max_hz: f64) -> Result<RigModes, RigError> {
    let (mut m, x0, file) = model(fmus, rig)?;
    let n = m.n;
    let ns = m.n_states();
    let f0 = m.derivative(&x0)?;
    // accelerations at the rest point: body modal (m/s² per √kg scale) and bolster coordinates
    let rest_acceleration = (n..2 * n)
        .chain((0..2).flat_map(|e| 2 * n + BOL * e + 5..2 * n + BOL * e + BOL))
        .map(|i| f0[i].abs())
        .fold(0.0, f64::max);
    let mut a = Mat::<f64>::zeros(ns, ns);
    let mut x = x0.clone();
    for j in 0..ns {
        let h = delta(j, &x0, n);
        x[j] = x0[j] + h;
        let fp = m.derivative(&x)?;
        x[j] = x0[j] - h;
        let fm = m.derivative(&x)?;
        x[j] = x0[j];
        for i in 0..ns {
            a[(i, j)] = (fp[i] - fm[i]) / (2.0 * h);
        }
    }
    let eig = a.eigen().map_err(|e| RigError::Setup(format!("eigen solution of the linearised rig: {e:?}")))?;
    let (s, vecs) = (eig.S(), eig.U());
    // measuring points: acceleration rows per modal acceleration (f = e_j, p = ṗ = 0 gives p̈ = e_j)
    let acc = carbody::ports::acc_ports(&file);
    let points: Vec<String> = acc.iter().map(|p| p.point.clone()).collect();
    let mut acc_rows = vec![vec![0.0; n]; acc.len()];
    for j in 0..n {
        let mut f = vec![0.0; n];
        f[j] = 1.0;
        m.body.set_state(&vec![0.0; n], &vec![0.0; n], &f).map_err(RigError::Setup)?;
        for (r, row) in acc_rows.iter_mut().enumerate() {
            row[j] = m.body.acc(r);
        }
    }
    let sys = m.body.sys.clone();
    let mut modes = Vec::new();
    let mut growing = Vec::new();
    for k in 0..ns {
        let l = s[k];
        let w = (l.re * l.re + l.im * l.im).sqrt();
        if l.re > GROWTH_FLOOR {
            growing.push([l.re, l.im]);
            if std::env::var_os("RIG_MODES_DEBUG").is_some() {
                let c = |i: usize| vecs[(i, k)].re.hypot(vecs[(i, k)].im);
                let bol: Vec<String> = (0..2 * BOL).map(|i| format!("{:.2e}", c(2 * n + i))).collect();
                let act: Vec<String> = (0..10).map(|a| format!("{:.2e}", c(2 * n + 2 * BOL + ACT_N * a + 2))).collect();
                eprintln!("growing {l:?}: bolster q,v {bol:?}; actuator psi1 {act:?}");
            }
        }
        // oscillatory modes only (real eigenvalues: the controllers' filters and integrators, and the states the
        // linear model leaves free at zero)
        if l.im <= 0.0 || w < MIN_OMEGA || w / (2.0 * std::f64::consts::PI) > max_hz {
            continue;
        }
        // kinetic energy shares from the velocity part of the eigenvector
        let vel = |i: usize| {
            let c = vecs[(i, k)];
            c.re * c.re + c.im * c.im
        };
        let body_v: Vec<f64> = (0..n).map(|j| vel(n + j)).collect();
        let bol: f64 = (0..2)
            .flat_map(|e| {
                let p = &m.params[e];
                let mass = [p.m, p.m, p.m, p.i_roll, p.i_yaw];
                (0..5).map(move |i| (2 * n + BOL * e + 5 + i, mass[i]))
            })
            .map(|(i, mass)| mass * vel(i))
            .sum();
        // file-basis velocities q̇ = V ṗ (complex)
        let mut file_e = vec![0.0; n];
        for (i, fe) in file_e.iter_mut().enumerate() {
            let (mut re, mut im) = (0.0, 0.0);
            for j in 0..n {
                let c = vecs[(n + j, k)];
                re += sys.v[i * n + j] * c.re;
                im += sys.v[i * n + j] * c.im;
            }
            *fe = re * re + im * im;
        }
        let body: f64 = body_v.iter().sum();
        let total = body + bol;
        let (best, best_e) = file_e.iter().enumerate().fold((0, 0.0), |b, (i, &e)| if e > b.1 { (i, e) } else { b });
        // acceleration at the measuring points: rows · p̈, p̈ = λ ṗ
        let amp: Vec<(f64, f64)> = acc_rows
            .iter()
            .map(|row| {
                let (mut re, mut im) = (0.0, 0.0);
                for j in 0..n {
                    let c = vecs[(n + j, k)];
                    re += row[j] * (l.re * c.re - l.im * c.im);
                    im += row[j] * (l.re * c.im + l.im * c.re);
                }
                (re, im)
            })
            .collect();
        let big = amp.iter().fold((0.0_f64, 0.0_f64), |b, a| if a.0.hypot(a.1) > b.0.hypot(b.1) { *a } else { b });
        let bm = big.0.hypot(big.1).max(f64::MIN_POSITIVE);
        let shape = amp.iter().map(|a| (a.0 * big.0 + a.1 * big.1) / (bm * bm)).collect();
        modes.push(RigMode {
            frequency_hz: w / (2.0 * std::f64::consts::PI),
            damping: -l.re / w,
            shape,
            body_mode: (bol < 0.5 * total).then_some(best),
            body_share: if body > 0.0 { best_e / file_e.iter().sum::<f64>().max(f64::MIN_POSITIVE) } else { 0.0 },
            bolster_share: bol / total.max(f64::MIN_POSITIVE),
        });
    }
    modes.sort_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz));
    let free_free = file
        .modes
        .iter()
        .enumerate()
        .filter(|(_, md)| md.frequency_hz <= max_hz)
        .map(|(i, md)| {
            let sh: Vec<f64> = acc
                .iter()
                .map(|ap| file.points.iter().find(|p| p.name == ap.point).map_or(0.0, |p| p.shape[ap.dir][i]))
                .collect();
            let big = sh.iter().fold(0.0, |b: f64, x| if x.abs() > b.abs() { *x } else { b });
            FreeMode {
                index: i,
                frequency_hz: md.frequency_hz,
                rigid: md.kind == carbody::modal_file::ModeKind::Rigid,
                shape: sh.iter().map(|x| if big != 0.0 { x / big } else { 0.0 }).collect(),
            }
        })
        .collect();
    growing.sort_by(|a, b| b[0].total_cmp(&a[0]));
    Ok(RigModes { points, modes, free_free, rest_acceleration, n_states: ns, growing })
}
