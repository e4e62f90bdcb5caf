//! The rig's static equilibrium, solved in the FMUs' own model code and confirmed by the assembled FMUs.
//!
//! What each FMU does at initialization (docs/carbody.md, docs/bolster.md): the car body puts its flexible modes
//! in static equilibrium under its force inputs and its rigid modes so that the vertical contact points sit at
//! `rest.z` (a force-weighted fit); each bolster sits at its own rest height (set by `load` and the air-spring
//! pressure), level, and reports the contact forces its springs give against the body's points; the actuators
//! start at F = 0 with their rods where the bolster puts them. Neither the body nor the bolster moves its rigid
//! position to balance forces, and the plain iterated exchange of the master between the two diverges (the
//! rims' 2.5e8 N/m against the body's local compliance: the exchange's gain is above 1; measured 4e15 N after
//! 100 rounds). So the rest state is solved here: unknowns are the 20 contact forces on the body and the two
//! bolster heights (air-spring pressure, `rig::air_pressure`, with `load` = the body's weight share, so the air
//! springs carry load + bolster weight exactly); equations are "the bolster's contact laws against the body's
//! rest shape under these forces give these forces back" and "each end carries its share". Newton with a
//! finite-difference Jacobian, on `carbody::dynamics::Body::rest` and `bolster::dynamics::eval` (the code the
//! FMUs run). The result becomes start values of every connected input, and one initial exchange of the
//! assembled FMUs through the master checks it (it then converges in two rounds).
use super::{
    assemble, Fmus, Heights, RigError, RigSettings, BODY_FORCES, BODY_MOTION, BOLSTERS, CARBODY, VERTICAL_FORCES,
};
use cosim::coupling::InputApprox;
use cosim::execution::{AlgorithmChoice, Execution, Options};
use cosim::system::SystemStructure;
use cosim::time::{Duration, Time};

/// Relative residual of each end's vertical force balance at which the rest state is accepted. The master's
/// exchange converges to 1e-12·(1 + |v|) per input (≈ 1e-7 N on 1e5 N rim forces, 3e-13 of a 4e5 N weight
/// share); 1e-11 leaves a margin of 30 above that floor.
pub(crate) const REST_TOLERANCE: f64 = 1e-11;
const MAX_ITERATIONS: usize = 20;
/// Rounds of the side-bearing shim fixed point, and the compression error it stops at [m].
const MAX_SHIM_ROUNDS: usize = 8;
const SHIM_TOLERANCE: f64 = 1e-10;

/// The rest state the rig is built in.
#[derive(Debug, Clone, serde::Serialize)]
pub struct RestState {
    #[serde(skip)]
    pub(crate) heights: Heights,
    /// Total mass of the car body (with cargo) [kg] and its weight [N].
    pub mass: f64,
    pub weight: f64,
    /// Static load on each bolster (A, B) [N]: the car body's `weight.a`, `weight.b`.
    pub load: [f64; 2],
    /// Bolster heights (A, B) [m] and the car body's contact height `rest.z` [m].
    pub bolster_z: [f64; 2],
    pub(crate) body_z: f64,
    /// Σ vertical contact forces on the body per end at t = 0 [N], and the relative residual vs `load`.
    pub(crate) contact_fz: [f64; 2],
    pub residual: [f64; 2],
    /// The car body's own report: unbalanced rigid force / weight, and the spread of its loaded contact points.
    pub body_imbalance: f64,
    pub(crate) body_spread: f64,
    /// Newton iterations of the static solve (all shim rounds together).
    pub(crate) iterations: usize,
    /// Side-bearing shim of each bolster (A, B) [m] that puts its bearings at their installed state at rest.
    pub(crate) sb_shim: [f64; 2],
    /// Start value of every connected input at the rest state (`component.input`, value).
    #[serde(skip)]
    pub start_values: Vec<(String, f64)>,
}

fn init(sys: &SystemStructure, s: &RigSettings, observe: &[String]) -> Result<Execution, RigError> {
    let h = Duration::from_secs("rig step", s.step).map_err(|e| RigError::Setup(e.to_string()))?;
    let mut o = Options::new(Time(0), Time(h.0), h, AlgorithmChoice::Jacobi(InputApprox::Hold));
    o.observe = observe.to_vec();
    let mut ex = Execution::new(sys, o)?;
    ex.initialize()?;
    Ok(ex)
}

fn read(ex: &Execution, name: &str) -> Result<f64, RigError> {
    let p = ex.probe(name).ok_or_else(|| RigError::Setup(format!("the rig has no variable {name}")))?;
    Ok(ex.value(p))
}

/// The car body's weight shares, from the car body FMU itself (its modal file's mass and center of gravity).
fn weights(fmus: &Fmus, s: &RigSettings) -> Result<(f64, [f64; 2]), RigError> {
    let mut sys = SystemStructure::single_fmu(fmus.carbody.clone(), CARBODY);
    sys.name = "carbody".into();
    let obs: Vec<String> = ["mass", "weight.a", "weight.b"].iter().map(|v| format!("{CARBODY}.{v}")).collect();
    let ex = init(&sys, s, &obs)?;
    Ok((read(&ex, &obs[0])?, [read(&ex, &obs[1])?, read(&ex, &obs[2])?]))
}

/// Σ vertical contact forces per end, as the bolsters report them after the initial exchange.
fn contact_sums(ex: &Execution) -> Result<[f64; 2], RigError> {
    let mut out = [0.0; 2];
    for (e, b) in BOLSTERS.iter().enumerate() {
        for f in VERTICAL_FORCES {
            out[e] += read(ex, &format!("{b}.{f}"))?;
        }
    }
    Ok(out)
}

/// Reads the car body FMU's modal file (`resources/modal.json`, docs/carbody.md) out of the archive.
pub(super) fn modal_file(fmu: &std::path::Path) -> Result<carbody::ModalFile, RigError> {
    use std::io::Read;
    let e = |m: String| RigError::Setup(format!("{}: {m}", fmu.display()));
    let f = std::fs::File::open(fmu).map_err(|x| e(format!("cannot open: {x}")))?;
    let mut z = zip::ZipArchive::new(f).map_err(|x| e(format!("not a zip archive: {x}")))?;
    let mut entry = z.by_name("resources/modal.json").map_err(|_| e("no resources/modal.json".into()))?;
    let mut text = String::new();
    (&mut entry).take(1 << 30).read_to_string(&mut text).map_err(|x| e(x.to_string()))?;
    carbody::ModalFile::from_json(&text).map_err(|x| e(x.to_string()))
}

/// The static problem in the FMUs' own model code (the `carbody` and `bolster` libraries the FMUs export):
/// unknowns are the 20 contact forces on the body and the two bolster heights; equations are "the bolster's
/// contact laws at the body's rest shape give these forces back" (20) and "each end carries its weight share"
/// (2).
struct Statics {
    body: carbody::dynamics::Body,
    /// Car body force-port and motion-port indices of each end's contact ports.
    force_ix: [[usize; 10]; 2],
    motion_ix: [[usize; 20]; 2],
    n_inputs: usize,
    params: [bolster::params::Params; 2],
    load: [f64; 2],
}

const N_UNKNOWNS: usize = 22;

impl Statics {
    fn new(file: &carbody::ModalFile, body_z: f64, s: &RigSettings, load: [f64; 2]) -> Result<Statics, RigError> {
        let settings = carbody::dynamics::Settings { rest_z: body_z, ..Default::default() };
        let sys = carbody::dynamics::System::new(file, &settings)
            .map_err(|e| RigError::Setup(format!("car body modal file: {e}")))?;
        let n_inputs = sys.n_inputs;
        let fp = carbody::ports::force_ports();
        let mp = carbody::ports::motion_ports();
        let find = |v: &[String], n: &str| {
            v.iter().position(|x| x == n).ok_or_else(|| RigError::Setup(format!("car body has no port {n}")))
        };
        let fnames: Vec<String> = fp.into_iter().map(|p| p.name).collect();
        let mnames: Vec<String> = mp.into_iter().map(|p| p.name).collect();
        let mut force_ix = [[0; 10]; 2];
        let mut motion_ix = [[0; 20]; 2];
        for e in 0..2 {
            let ep = ["a", "b"][e];
            for (k, f) in BODY_FORCES.iter().enumerate() {
                force_ix[e][k] = find(&fnames, &format!("{ep}.{f}"))?;
            }
            for (k, m) in BODY_MOTION.iter().enumerate() {
                motion_ix[e][k] = find(&mnames, &format!("{ep}.{m}"))?;
            }
        }
        let bp = bolster::params::Params::default();
        let params = [0, 1].map(|e| bolster::params::Params { load: load[e], cp_clear: s.gap, ..bp });
        Ok(Statics {
            body: carbody::dynamics::Body::new(std::sync::Arc::new(sys)),
            force_ix,
            motion_ix,
            n_inputs,
            params,
            load,
        })
    }

    fn params_at(&self, e: usize, z: f64) -> bolster::params::Params {
        bolster::params::Params { air_p: super::air_pressure(self.load[e], z), ..self.params[e] }
    }

    /// Residual of the static problem at `x` = [forces of end A (10, BODY_FORCES order), of end B, z_A, z_B];
    /// also the body motion at its rest (per end, BODY_MOTION order).
    fn residual(&mut self, x: &[f64; N_UNKNOWNS]) -> Result<([f64; N_UNKNOWNS], [[f64; 20]; 2]), RigError> {
        use bolster::dynamics as bd;
        let mut u = vec![0.0; self.n_inputs];
        for e in 0..2 {
            for k in 0..10 {
                u[self.force_ix[e][k]] = x[10 * e + k];
            }
        }
        self.body.rest(&u).map_err(|m| RigError::Rest(format!("car body: {m}")))?;
        let mut r = [0.0; N_UNKNOWNS];
        let mut motion = [[0.0; 20]; 2];
        for e in 0..2 {
            for k in 0..20 {
                motion[e][k] = self.body.motion(self.motion_ix[e][k]);
            }
            let m = &motion[e];
            // BODY_MOTION order: cp1..4 (z, vz), cp (x, y, vx, vy), sbl (z, vz, x, vx), sbr (z, vz, x, vx)
            let d = bd::BolsterInputs {
                cp_z: [m[0], m[2], m[4], m[6]],
                cp_vz: [m[1], m[3], m[5], m[7]],
                cp_xy: [m[8], m[9]],
                cp_vxy: [m[10], m[11]],
                sb_z: [m[12], m[16]],
                sb_vz: [m[13], m[17]],
                sb_x: [m[14], m[18]],
                sb_vx: [m[15], m[19]],
                ..Default::default()
            };
            let p = self.params_at(e, x[20 + e]);
            let q = [0.0, 0.0, p.rest().z, 0.0, 0.0];
            let (_, c) = bd::eval(&p, &d, &q, &[0.0; 5], 0.0);
            let f = [
                c.cp_fz[0], c.cp_fz[1], c.cp_fz[2], c.cp_fz[3], c.cp_fx, c.cp_fy, c.sb_fz[0], c.sb_fx[0], c.sb_fz[1],
                c.sb_fx[1],
            ];
            for k in 0..10 {
                r[10 * e + k] = f[k] - x[10 * e + k];
            }
            r[20 + e] = VERTICAL_IX.iter().map(|&k| x[10 * e + k]).sum::<f64>() - self.load[e];
        }
        Ok((r, motion))
    }
}

/// Indices of the vertical forces in BODY_FORCES.
const VERTICAL_IX: [usize; 6] = [0, 1, 2, 3, 6, 8];

fn gauss_solve(mut a: Vec<[f64; N_UNKNOWNS]>, mut b: [f64; N_UNKNOWNS]) -> Option<[f64; N_UNKNOWNS]> {
    let n = N_UNKNOWNS;
    for c in 0..n {
        let p = (c..n).max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))?;
        if a[p][c].abs() < 1e-300 {
            return None;
        }
        a.swap(c, p);
        b.swap(c, p);
        for i in c + 1..n {
            let f = a[i][c] / a[c][c];
            if f != 0.0 {
                for j in c..n {
                    a[i][j] -= f * a[c][j];
                }
                b[i] -= f * b[c];
            }
        }
    }
    let mut x = [0.0; N_UNKNOWNS];
    for i in (0..n).rev() {
        let s: f64 = (i + 1..n).map(|j| a[i][j] * x[j]).sum();
        x[i] = (b[i] - s) / a[i][i];
    }
    Some(x)
}

/// Scale of each equation for the convergence test: forces against the end's weight share.
fn scaled(r: &[f64; N_UNKNOWNS], load: [f64; 2]) -> f64 {
    (0..N_UNKNOWNS).map(|i| r[i].abs() / load[if i < 10 || i == 20 { 0 } else { 1 }]).fold(0.0, f64::max)
}

/// Newton on the 22 unknowns from `x`; returns the iterations taken.
fn newton(
    st: &mut Statics,
    x: &mut [f64; N_UNKNOWNS],
    load: [f64; 2],
    progress: &mut dyn FnMut(&str),
) -> Result<usize, RigError> {
    let mut it = 0;
    loop {
        let (r, _) = st.residual(x)?;
        let err = scaled(&r, load);
        progress(&format!("rest: Newton iteration {it}: largest force residual {err:.2e} of the weight share"));
        if err <= REST_TOLERANCE * 0.1 {
            return Ok(it);
        }
        it += 1;
        if it > MAX_ITERATIONS {
            return Err(RigError::Rest(format!(
                "the static problem did not converge in {MAX_ITERATIONS} Newton iterations (residual {err:.2e})"
            )));
        }
        // forward-difference Jacobian (the problem is nearly linear: contacts closed past their smoothing knee)
        let mut jac = vec![[0.0; N_UNKNOWNS]; N_UNKNOWNS];
        for j in 0..N_UNKNOWNS {
            let dx = if j < 20 { 1e-6 * (1.0 + x[j].abs()) } else { 1e-9 };
            let mut xp = *x;
            xp[j] += dx;
            let (rp, _) = st.residual(&xp)?;
            for i in 0..N_UNKNOWNS {
                jac[i][j] = (rp[i] - r[i]) / dx;
            }
        }
        let neg: [f64; N_UNKNOWNS] = std::array::from_fn(|i| -r[i]);
        let d = gauss_solve(jac, neg).ok_or_else(|| RigError::Rest("singular static Jacobian".into()))?;
        for i in 0..N_UNKNOWNS {
            x[i] += d[i];
        }
    }
}

pub(crate) fn solve(fmus: &Fmus, s: &RigSettings, progress: &mut dyn FnMut(&str)) -> Result<RestState, RigError> {
    let (mass, load) = weights(fmus, s)?;
    let file = modal_file(&fmus.carbody)?;
    let bp = bolster::params::Params::default();
    // The body's contact height: where the default-parameter bolster at height 0 would seat end A's share.
    let seat = |w: f64| bolster::params::Params { load: w, ..bp }.rest().seat;
    let body_z = -seat(load[0]);
    let mut st = Statics::new(&file, body_z, s, load)?;
    // Newton on the 22 unknowns from the level-body guess (each rim W/4, bolster at body_z + seat).
    let mut x = [0.0; N_UNKNOWNS];
    for e in 0..2 {
        for k in 0..4 {
            x[10 * e + k] = 0.25 * load[e] * (1.0 - 0.01);
        }
        x[10 * e + 6] = 0.005 * load[e];
        x[10 * e + 8] = 0.005 * load[e];
        x[20 + e] = body_z + seat(load[e]);
    }
    let mut it = newton(&mut st, &mut x, load, progress)?;
    // Side bearings shimmed on the assembled car: the elastic body does not sit flat (its body bolsters sag
    // between plate and side bearings), so the bolster's nominal set-up would leave each bearing more or less
    // compressed than installed. Each bolster's `sb.shim` is set so that its bearings carry `sb.preload` with
    // `sb.travel` to the rollers at rest (a fixed point: the shim moves the forces, the forces the body).
    for round in 1..=MAX_SHIM_ROUNDS {
        let (_, motion) = st.residual(&x)?;
        let mut worst: f64 = 0.0;
        for e in 0..2 {
            let p = st.params_at(e, x[20 + e]);
            // BODY_MOTION: sbl.z at 12, sbr.z at 16; the bolster is level at rest
            let d = 0.5 * ((p.sb_d0() + p.rest().z - motion[e][12]) + (p.sb_d0() + p.rest().z - motion[e][16]));
            let excess = d - p.sb_rest_d();
            st.params[e].sb_shim -= excess;
            worst = worst.max(excess.abs());
        }
        progress(&format!(
            "rest: side-bearing shims, round {round}: compression off its installed value by {worst:.2e} m"
        ));
        if worst <= SHIM_TOLERANCE {
            break;
        }
        if round == MAX_SHIM_ROUNDS {
            return Err(RigError::Rest(format!(
                "the side-bearing shims did not settle in {MAX_SHIM_ROUNDS} rounds (last change {worst:.2e} m)"
            )));
        }
        it += newton(&mut st, &mut x, load, progress)?;
    }
    let (_, motion) = st.residual(&x)?;
    let z = [x[20], x[21]];
    let heights = Heights { body_z, bolster_z: z, load, sb_shim: [st.params[0].sb_shim, st.params[1].sb_shim] };
    // start values of the body ↔ bolster links, then one real initial exchange of the assembled rig confirms the
    // point and gives every other connected input (actuator F, K, C, x_meas, v_meas, rods)
    let mut start = Vec::new();
    for e in 0..2 {
        let (ep, b) = (["a", "b"][e], BOLSTERS[e]);
        for (k, f) in BODY_FORCES.iter().enumerate() {
            start.push((format!("{CARBODY}.{ep}.{f}"), x[10 * e + k]));
        }
        for (k, m) in BODY_MOTION.iter().enumerate() {
            start.push((format!("{b}.body.{m}"), motion[e][k]));
        }
    }
    let sys = assemble(fmus, s, &heights, &start);
    let obs = vec![format!("{CARBODY}.rest.imbalance"), format!("{CARBODY}.rest.spread")];
    let ex = init(&sys, s, &obs)?;
    let f = contact_sums(&ex)?;
    let rel = [(f[0] - load[0]) / load[0], (f[1] - load[1]) / load[1]];
    progress(&format!(
        "rest: assembled rig after its initial exchange: contact force residual {:.2e} / {:.2e} of the load",
        rel[0], rel[1]
    ));
    if !rel.iter().all(|r| r.abs() <= REST_TOLERANCE) {
        return Err(RigError::Rest(format!(
            "the assembled rig's initial exchange left a contact force residual {rel:?} (tolerance {REST_TOLERANCE:e})"
        )));
    }
    Ok(RestState {
        heights,
        mass,
        weight: load[0] + load[1],
        load,
        bolster_z: z,
        body_z,
        contact_fz: f,
        residual: rel,
        body_imbalance: read(&ex, &obs[0])?,
        body_spread: read(&ex, &obs[1])?,
        iterations: it,
        sb_shim: [st.params[0].sb_shim, st.params[1].sb_shim],
        start_values: connected_values(&sys, &ex)?,
    })
}

/// The value every connected input receives at the rest state (source output through the connection's
/// transformation), so the system can carry them as start values.
fn connected_values(sys: &SystemStructure, ex: &Execution) -> Result<Vec<(String, f64)>, RigError> {
    let mut out = Vec::new();
    for c in &sys.connections {
        if c.start.component.is_none() {
            continue;
        }
        let v = read(ex, &c.start.to_string())?;
        let v = c.transform.map_or(v, |l| l.factor * v + l.offset);
        out.push((c.end.to_string(), v));
    }
    Ok(out)
}
