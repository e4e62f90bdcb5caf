//! The car body's modal dynamics as the FMU integrates them (docs/carbody.md, "The FMU").
//!
//! The modal file gives mass-normalised modes (u = Φ q, Φᵀ M Φ = I, Φᵀ K Φ = diag ω²). The B end is held by
//! the longitudinal load bar, a spring k (and dashpot c) from the file's `load_bar` point to ground along x. Its
//! stiffness is a rank-one term k φ φᵀ (φ: the bar point's x shapes), so the supported body's modes follow from
//! the symmetric eigenproblem diag(ω²) + k φ φᵀ = V Λ Vᵀ, solved once at initialisation; in the system basis
//! q = V p every equation is again scalar and is integrated exactly for inputs held over the step (`zoh`).
//! Damping: ζ per file mode (the file's ratio up to the test band, `zeta_above` beyond it, per-mode overrides),
//! carried to the system modes as the diagonal of Vᵀ C V plus the bar dashpot's c ψ_j² (the usual
//! proportional-damping approximation; exact when k = c = 0, where V = I).
//!
//! Weight: gravity is a uniform body force, so in a free-free basis it loads only the rigid modes, with
//! modal force −g Φᵀ M e_z = −g c, c the coefficients of the unit vertical translation in the rigid modes (found
//! from the point shapes and checked against the file's total mass). The contact forces the bolsters return
//! carry it back: forces are total forces.
use crate::kernel::{self, flat, flat_mut, lanes, to_lanes, Lane, Portable, Rows, Simd};
use crate::modal_file::{ModalFile, ModeKind};
use crate::ports::{acc_ports, check_points, force_ports, motion_ports, LOAD_BAR_POINT};
use crate::zoh::Zoh;
use faer::{Mat, Side};

/// Modes whose eigenvalue lies below (2π · 0.01 Hz)² are rigid (the file's limit for rigid modes).
pub const RIGID_LAMBDA: f64 = 4.0 * std::f64::consts::PI * std::f64::consts::PI * 1e-4;

/// The FMU parameters that shape the system.
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    /// Gravitational acceleration, m/s².
    pub g: f64,
    /// Load bar stiffness (N/m) and damping (N·s/m), x direction at the `load_bar` point.
    pub load_bar_k: f64,
    pub load_bar_c: f64,
    /// Height the contact points rest at, m (the bolsters' `rest.body.z`).
    pub rest_z: f64,
    /// Top of the test band, Hz; modes above it get `zeta_above`.
    pub band_hz: f64,
    pub zeta_above: f64,
    /// System modes above this frequency (Hz) are quasi-static: each step sets them to their static response
    /// to the force held over the step (q = f/ω², no velocity, no acceleration). A force/displacement link at
    /// the communication step cannot carry a mode whose period is shorter than a few steps, and those modes are
    /// the contact points' local flexibility (docs/carbody.md, "Quasi-static modes"). ∞: every mode dynamic.
    pub quasi_static_hz: f64,
    /// (file mode index, ζ) overriding everything else.
    pub overrides: Vec<(usize, f64)>,
}

impl Default for Settings {
    fn default() -> Settings {
        Settings {
            g: 9.80665,
            load_bar_k: 1.0e9,
            load_bar_c: 3.0e5,
            rest_z: DEFAULT_REST_Z,
            band_hz: 30.0,
            zeta_above: 0.01,
            quasi_static_hz: DEFAULT_QUASI_STATIC_HZ,
            overrides: Vec::new(),
        }
    }
}

/// Admissible range `[min, max]` of each setting under its FMI parameter name: the FMU declares these as
/// `min`/`max` and [`System::new`] checks them (docs/carbody.md, "Parameter ranges"). Lower ends are the
/// model's limits; upper ends generous ceilings (about 1e3× the default rounded up to a decade; `g` ten
/// times the Earth's, `rest.z` a metre either way). `damping.above` must moreover be < 1 (checked at
/// initialisation): at ζ = 1 the exact discretisation of a mode degenerates.
pub const RANGES: [(&str, f64, f64); 7] = [
    ("g", 0.0, 100.0),
    ("load_bar.k", 0.0, 1e12),
    ("load_bar.c", 0.0, 1e9),
    ("rest.z", -1.0, 1.0),
    ("damping.band", 0.0, 1e5),
    ("damping.above", 0.0, 1.0),
    ("modes.quasi_static_above", 1e-3, 1e6),
];

/// The declared range of the setting `name` (one of [`RANGES`]).
pub fn range(name: &str) -> (f64, f64) {
    let r = RANGES.iter().find(|r| r.0 == name).unwrap_or_else(|| panic!("no range for '{name}'"));
    (r.1, r.2)
}

/// Default of [`Settings::quasi_static_hz`]: at the rig's 0.125 ms step a 1 kHz mode has ω·h = 0.79, about the
/// largest a co-simulation link still follows.
pub const DEFAULT_QUASI_STATIC_HZ: f64 = 1000.0;

/// rr_bolster's `rest.body.z` for its default parameters (docs/bolster.md: seat 0.415 mm under 415.8 kN).
pub const DEFAULT_REST_Z: f64 = -4.150_306_060_606_061e-4;

/// Parses `"7:0.03, 12:0.015"` (file mode index : damping ratio).
pub fn parse_overrides(s: &str) -> Result<Vec<(usize, f64)>, String> {
    let mut v = Vec::new();
    for item in s.split([',', ';']).map(str::trim).filter(|t| !t.is_empty()) {
        let (i, z) = item.split_once(':').ok_or_else(|| format!("damping override '{item}' is not 'mode:ratio'"))?;
        let i: usize =
            i.trim().parse().map_err(|_| format!("damping override '{item}': mode '{}' is not an index", i.trim()))?;
        let z: f64 =
            z.trim().parse().map_err(|_| format!("damping override '{item}': ratio '{}' is not a number", z.trim()))?;
        if !(0.0..1.0).contains(&z) {
            return Err(format!("damping override '{item}': ratio {z} outside [0, 1)"));
        }
        v.push((i, z));
    }
    Ok(v)
}

/// The supported body in its own modal basis; immutable once built (shared between instances and restores).
#[derive(Debug)]
pub struct System {
    pub n: usize,
    pub n_inputs: usize,
    /// System modes: eigenvalue ω² (0 for rigid), damping coefficient 2ζω, rigid flag.
    pub omega2: Vec<f64>,
    pub c: Vec<f64>,
    pub rigid: Vec<bool>,
    /// System modes treated quasi-statically (`Settings::quasi_static_hz`).
    pub quasi_static: Vec<bool>,
    /// Damping ratio used for each file mode.
    pub zeta_file: Vec<f64>,
    /// q_file = V p (row-major n × n).
    pub v: Vec<f64>,
    /// Lanes per modal vector (n padded with zeros to whole lanes, see `kernel`).
    pub chunks: usize,
    /// Shapes at the ports (force port k and motion ports at the same point and axis share row k), then the
    /// load bar's x shape as the last row: modal force per newton, displacement per modal coordinate and
    /// velocity per modal velocity.
    ports: Rows,
    /// Gauge stresses [MPa] per modal coordinate; accelerations at the measuring points per modal acceleration.
    gauges: Rows,
    accs: Rows,
    f_grav: Vec<Lane>,
    /// Per motion port: (velocity?, row in `ports`).
    motion_rows: Vec<(bool, usize)>,
    pub settings: Settings,
}

fn point<'a>(file: &'a ModalFile, name: &str) -> &'a crate::modal_file::Point {
    file.points.iter().find(|p| p.name == name).expect("checked by check_points")
}

impl System {
    pub fn new(file: &ModalFile, s: &Settings) -> Result<System, String> {
        check_points(file)?;
        for (what, x) in [
            ("g", s.g),
            ("load_bar.k", s.load_bar_k),
            ("load_bar.c", s.load_bar_c),
            ("rest.z", s.rest_z),
            ("damping.band", s.band_hz),
            ("damping.above", s.zeta_above),
            ("modes.quasi_static_above", s.quasi_static_hz),
        ] {
            let (lo, hi) = range(what);
            if !(x.is_finite() && x >= lo && x <= hi) {
                return Err(format!("parameter '{what}' = {x} must be finite and in [{lo:e}, {hi:e}]"));
            }
        }
        if s.zeta_above >= 1.0 {
            return Err(format!("parameter 'damping.above' = {} outside [0, 1)", s.zeta_above));
        }
        let n = file.n_modes();
        let two_pi = 2.0 * std::f64::consts::PI;
        let w2f: Vec<f64> = file
            .modes
            .iter()
            .map(|m| if m.kind == ModeKind::Rigid { 0.0 } else { (two_pi * m.frequency_hz).powi(2) })
            .collect();
        let mut zeta_file: Vec<f64> = file
            .modes
            .iter()
            .map(|m| match m.kind {
                ModeKind::Rigid => 0.0,
                _ if m.frequency_hz > s.band_hz => s.zeta_above,
                _ => m.damping_ratio,
            })
            .collect();
        for &(i, z) in &s.overrides {
            if i >= n {
                return Err(format!("damping override for mode {i}: the modal file has {n} modes (0..{})", n - 1));
            }
            zeta_file[i] = z;
        }

        // Gravity: coefficients of the unit vertical translation in the rigid modes, fitted at every point.
        let rigid_file: Vec<usize> = (0..n).filter(|&i| file.modes[i].kind == ModeKind::Rigid).collect();
        let mut c_grav = vec![0.0; n];
        if !rigid_file.is_empty() {
            let nr = rigid_file.len();
            let rows = 3 * file.points.len();
            let a = Mat::from_fn(rows, nr, |r, j| file.points[r / 3].shape[r % 3][rigid_file[j]]);
            let b = Mat::from_fn(rows, 1, |r, _| if r % 3 == 2 { 1.0 } else { 0.0 });
            let ata = a.transpose() * &a;
            let atb = a.transpose() * &b;
            let llt = ata.llt(Side::Lower).map_err(|_| {
                "modal file: the rigid modes' shapes at the points are linearly dependent (cannot place the weight)"
                    .to_string()
            })?;
            let x = faer::linalg::solvers::Solve::solve(&llt, &atb);
            let resid = (&a * &x - &b).norm_max();
            if resid > 1e-6 {
                return Err(format!("modal file: the rigid modes do not contain a rigid vertical translation at the points (fit residual {resid:.3e})"));
            }
            let m_fit: f64 = (0..nr).map(|j| x[(j, 0)] * x[(j, 0)]).sum();
            let m_file = file.rigid_body.mass;
            if ((m_fit - m_file) / m_file).abs() > 1e-3 {
                return Err(format!("modal file is inconsistent: its rigid modes carry {m_fit:.1} kg in vertical translation, rigid_body.mass is {m_file:.1} kg"));
            }
            for (j, &i) in rigid_file.iter().enumerate() {
                c_grav[i] = x[(j, 0)];
            }
        }

        // Load bar: diag(ω²) + k φ φᵀ = V Λ Vᵀ.
        let phi_lb = &point(file, LOAD_BAR_POINT).shape[0];
        let (lambda, v) = if s.load_bar_k > 0.0 {
            let kh =
                Mat::from_fn(n, n, |i, j| s.load_bar_k * phi_lb[i] * phi_lb[j] + if i == j { w2f[i] } else { 0.0 });
            symmetric_evd(&kh)?
        } else {
            (w2f.clone(), (0..n * n).map(|k| if k / n == k % n { 1.0 } else { 0.0 }).collect())
        };
        let rigid: Vec<bool> = lambda.iter().map(|&l| l < RIGID_LAMBDA).collect();
        let omega2: Vec<f64> = lambda.iter().zip(&rigid).map(|(&l, &r)| if r { 0.0 } else { l }).collect();
        let w2_qs = (two_pi * s.quasi_static_hz).powi(2);
        let quasi_static: Vec<bool> = omega2.iter().map(|&w2| w2 > w2_qs).collect();
        // Vᵀ x for a row x over the file modes.
        let proj = |x: &[f64]| -> Vec<f64> { (0..n).map(|j| (0..n).map(|i| v[i * n + j] * x[i]).sum()).collect() };
        let psi_lb = proj(phi_lb);
        let c: Vec<f64> = (0..n)
            .map(|j| {
                let modal: f64 = (0..n).map(|i| v[i * n + j].powi(2) * 2.0 * zeta_file[i] * w2f[i].sqrt()).sum();
                modal + s.load_bar_c * psi_lb[j] * psi_lb[j]
            })
            .collect();

        let chunks = lanes(n);
        let ports = force_ports();
        let mut port_rows: Vec<Vec<f64>> = ports.iter().map(|p| proj(&point(file, &p.point).shape[p.dir])).collect();
        port_rows.push(psi_lb);
        let f_grav: Vec<f64> = proj(&c_grav).into_iter().map(|x| -s.g * x).collect();
        let motion_rows = motion_ports()
            .iter()
            .map(|m| match ports.iter().position(|p| p.point == m.point && p.dir == m.dir) {
                Some(k) => Ok((m.velocity, k)),
                None => Err(format!("motion port '{}' has no force port at its point and axis", m.name)),
            })
            .collect::<Result<Vec<_>, String>>()?;
        let gauge_rows: Vec<Vec<f64>> = file
            .gauges
            .iter()
            .map(|g| proj(&g.stress_coefficients.iter().map(|x| x * g.calibration_factor * 1e-6).collect::<Vec<_>>()))
            .collect();
        let acc_rows: Vec<Vec<f64>> =
            acc_ports(file).iter().map(|a| proj(&point(file, &a.point).shape[a.dir])).collect();
        let rows = |r: &[Vec<f64>]| Rows::new(chunks, r.iter().map(|x| x.as_slice()));
        Ok(System {
            n,
            n_inputs: ports.len(),
            omega2,
            c,
            rigid,
            quasi_static,
            zeta_file,
            v,
            chunks,
            ports: rows(&port_rows),
            gauges: rows(&gauge_rows),
            accs: rows(&acc_rows),
            f_grav: to_lanes(&f_grav, chunks),
            motion_rows,
            settings: s.clone(),
        })
    }

    pub fn n_motion(&self) -> usize {
        self.motion_rows.len()
    }
    pub fn n_gauges(&self) -> usize {
        self.gauges.rows()
    }
    pub fn n_acc(&self) -> usize {
        self.accs.rows()
    }
    /// Input k's row of modal forces per newton.
    pub fn input_row(&self, k: usize) -> &[f64] {
        &flat(self.ports.row(k))[..self.n]
    }
}

/// Eigenvalues ascending and eigenvectors (row-major) of a symmetric matrix, single-threaded: an FMU must not
/// start a thread pool inside its host.
fn symmetric_evd(a: &Mat<f64>) -> Result<(Vec<f64>, Vec<f64>), String> {
    use faer::dyn_stack::{MemBuffer, MemStack};
    use faer::linalg::evd::{self, ComputeEigenvectors};
    let n = a.nrows();
    let mut s = faer::Col::<f64>::zeros(n);
    let mut u = Mat::<f64>::zeros(n, n);
    let par = faer::Par::Seq;
    let mut buf =
        MemBuffer::new(evd::self_adjoint_evd_scratch::<f64>(n, ComputeEigenvectors::Yes, par, Default::default()));
    evd::self_adjoint_evd(
        a.as_ref(),
        s.as_mut().as_diagonal_mut(),
        Some(u.as_mut()),
        par,
        MemStack::new(&mut buf),
        Default::default(),
    )
    .map_err(|e| format!("eigen solution of the body on its load bar failed: {e:?}"))?;
    let lambda = (0..n).map(|i| s[i]).collect();
    let v = (0..n * n).map(|k| u[(k / n, k % n)]).collect();
    Ok((lambda, v))
}

/// What [`Body::rest`] found.
#[derive(Clone, Debug, PartialEq)]
pub struct Rest {
    /// ‖rigid-mode force‖ / (g √m): 0 when the start forces balance the weight.
    pub imbalance: f64,
    /// Largest |z − rest.z| over the vertical contact points carrying ≥ 10 % of the largest force, m.
    pub spread: f64,
}

/// One body's state and the per-step work arrays (allocated once; a step allocates nothing). Modal vectors
/// are padded to whole lanes (`kernel`); the padding modes have all coefficients zero and stay at zero.
pub struct Body {
    pub sys: std::sync::Arc<System>,
    p: Vec<Lane>,
    pv: Vec<Lane>,
    f: Vec<Lane>,
    pa: Vec<Lane>,
    /// ZOH coefficients per mode for step size `h` (NaN: none yet): Φ₁₁, Φ₁₂, Φ₂₁, Φ₂₂, Γ₁, Γ₂, then the
    /// acceleration's 2ζω and ω².
    h: f64,
    zoh: [Vec<Lane>; 8],
    /// Outputs, evaluated once per step: port displacements (last: bar extension) and velocities, stresses
    /// [MPa], accelerations.
    yq: Vec<f64>,
    yv: Vec<f64>,
    ys: Vec<f64>,
    ya: Vec<f64>,
    /// Run the AVX build of the step (detected once; same results as the portable build).
    avx: bool,
}

/// Σ a_i b_i with four partial sums (initialisation only; the step uses `kernel`).
#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut s = [0.0; 4];
    let chunks = n / 4;
    for k in 0..chunks {
        for l in 0..4 {
            s[l] += a[4 * k + l] * b[4 * k + l];
        }
    }
    let mut t = (s[0] + s[2]) + (s[1] + s[3]);
    for i in 4 * chunks..n {
        t += a[i] * b[i];
    }
    t
}

fn has_avx() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

impl Body {
    pub fn new(sys: std::sync::Arc<System>) -> Body {
        let c = sys.chunks;
        let z = || vec![Lane::default(); c];
        let mut zoh: [Vec<Lane>; 8] = std::array::from_fn(|_| z());
        zoh[6] = to_lanes(&sys.c, c);
        zoh[7] = to_lanes(&sys.omega2, c);
        Body {
            p: z(),
            pv: z(),
            f: z(),
            pa: z(),
            h: f64::NAN,
            zoh,
            yq: vec![0.0; sys.ports.rows()],
            yv: vec![0.0; sys.ports.rows()],
            ys: vec![0.0; sys.gauges.rows()],
            ya: vec![0.0; sys.accs.rows()],
            avx: has_avx(),
            sys,
        }
    }

    fn modal_force(&mut self, u: &[f64]) {
        // SAFETY: Portable needs no CPU feature.
        unsafe {
            kernel::project::<Portable>(
                &self.sys.ports,
                &u[..self.sys.n_inputs.min(u.len())],
                &self.sys.f_grav,
                &mut self.f,
            )
        };
    }

    fn accelerations(&mut self) {
        let [.., c, w2] = &self.zoh;
        for ((((a, f), v), p), (c, w2)) in
            self.pa.iter_mut().zip(&self.f).zip(&self.pv).zip(&self.p).zip(c.iter().zip(w2))
        {
            for l in 0..kernel::W {
                a.0[l] = f.0[l] - c.0[l] * v.0[l] - w2.0[l] * p.0[l];
            }
        }
    }

    fn eval_outputs(&mut self) {
        // SAFETY: Portable needs no CPU feature (initialisation and restores only; the step has its own).
        unsafe { self.outputs::<Portable>() }
    }

    /// # Safety
    /// `S`'s CPU features must be present.
    #[inline(always)]
    unsafe fn outputs<S: Simd>(&mut self) {
        let s = &*self.sys;
        kernel::matvec2::<S>(&s.ports, &self.p, &self.pv, &mut self.yq, &mut self.yv);
        kernel::matvec::<S>(&s.gauges, &self.p, &mut self.ys);
        kernel::matvec::<S>(&s.accs, &self.pa, &mut self.ya);
    }

    /// Static equilibrium under the inputs `u` (force ports) and the weight: elastic system modes at f/ω²,
    /// the rigid ones placed so that the contact points sit at `rest.z` vertically and at 0 horizontally
    /// (least squares; the coupler port is left free), velocities zero. The vertical rows are weighted by the
    /// force each point carries (relative to the largest, floor 1e-6): the elastic body's sag makes the points
    /// differ in height, and the stiff, loaded rim points are the ones whose height sets the contact forces,
    /// not the lightly preloaded side bearings.
    pub fn rest(&mut self, u: &[f64]) -> Result<Rest, String> {
        let sys = self.sys.clone();
        let n = sys.n;
        self.modal_force(u);
        let (p, f) = (flat_mut(&mut self.p), flat(&self.f));
        let rig: Vec<usize> = (0..n).filter(|&j| sys.rigid[j]).collect();
        for j in 0..n {
            p[j] = if sys.rigid[j] { 0.0 } else { f[j] / sys.omega2[j] };
        }
        self.pv.fill(Lane::default());
        let ports = force_ports();
        let targets: Vec<(usize, f64)> = ports
            .iter()
            .enumerate()
            .filter(|(_, p)| p.point != "coupler")
            .map(|(k, p)| (k, if p.dir == 2 { sys.settings.rest_z } else { 0.0 }))
            .collect();
        let fmax = targets.iter().filter(|(k, _)| ports[*k].dir == 2).map(|(k, _)| u[*k].abs()).fold(0.0, f64::max);
        let row_w: Vec<f64> =
            targets
                .iter()
                .map(|(k, _)| {
                    if ports[*k].dir == 2 {
                        (if fmax > 0.0 { u[*k].abs() / fmax } else { 1.0 }).max(1e-6)
                    } else {
                        1.0
                    }
                })
                .collect();
        if !rig.is_empty() {
            let a =
                Mat::from_fn(targets.len(), rig.len(), |r, j| row_w[r].sqrt() * sys.input_row(targets[r].0)[rig[j]]);
            let b = Mat::from_fn(targets.len(), 1, |r, _| {
                row_w[r].sqrt() * (targets[r].1 - dot(sys.input_row(targets[r].0), p))
            });
            let llt = (a.transpose() * &a).llt(Side::Lower).map_err(|_| {
                "the contact points do not fix the rigid-body position (modal file shapes degenerate)".to_string()
            })?;
            let x = faer::linalg::solvers::Solve::solve(&llt, &(a.transpose() * &b));
            for (j, &m) in rig.iter().enumerate() {
                p[m] = x[(j, 0)];
            }
        }
        self.accelerations();
        self.eval_outputs();
        let (p, f) = (flat(&self.p), flat(&self.f));
        let weight = flat(&sys.f_grav).iter().map(|x| x * x).sum::<f64>().sqrt();
        let fr = rig.iter().map(|&j| f[j] * f[j]).sum::<f64>().sqrt();
        let imbalance = if weight > 0.0 { fr / weight } else { fr };
        let spread = targets
            .iter()
            .zip(&row_w)
            .filter(|((k, _), w)| ports[*k].dir == 2 && **w >= 0.1)
            .map(|(&(k, z), _)| (dot(sys.input_row(k), p) - z).abs())
            .fold(0.0, f64::max);
        Ok(Rest { imbalance, spread })
    }

    /// One step of size `h` with the force inputs `u` held; allocation-free.
    pub fn step(&mut self, u: &[f64], h: f64) {
        if h != self.h {
            let s = &self.sys;
            for j in 0..s.n {
                // A quasi-static mode lands on f/ω² with no velocity; its acceleration f − c·0 − ω²·f/ω² is 0.
                let coefficients = if s.quasi_static[j] {
                    [0.0, 0.0, 0.0, 0.0, 1.0 / s.omega2[j], 0.0]
                } else {
                    let z = Zoh::new(s.omega2[j], s.c[j], h);
                    [z.phi[0][0], z.phi[0][1], z.phi[1][0], z.phi[1][1], z.gamma[0], z.gamma[1]]
                };
                for (k, x) in coefficients.into_iter().enumerate() {
                    flat_mut(&mut self.zoh[k])[j] = x;
                }
            }
            self.h = h;
        }
        #[cfg(target_arch = "x86_64")]
        if self.avx {
            // SAFETY: the CPU supports AVX (detected at run time in `Body::new`).
            unsafe { self.advance_avx(u) };
            return;
        }
        // SAFETY: Portable needs no CPU feature.
        unsafe { self.advance::<Portable>(u) };
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    unsafe fn advance_avx(&mut self, u: &[f64]) {
        self.advance::<kernel::Avx>(u);
    }

    /// Projection, exact update of every mode, accelerations, outputs, all inlined here so that
    /// `advance_avx` compiles them with AVX.
    ///
    /// # Safety
    /// `S`'s CPU features must be present.
    #[inline(always)]
    unsafe fn advance<S: Simd>(&mut self, u: &[f64]) {
        let s = &*self.sys;
        kernel::project::<S>(&s.ports, &u[..s.n_inputs.min(u.len())], &s.f_grav, &mut self.f);
        let n = s.chunks;
        let (p, v, f, pa) = (&mut self.p[..n], &mut self.pv[..n], &self.f[..n], &mut self.pa[..n]);
        let [a11, a12, a21, a22, b1, b2, c, w2] = &self.zoh;
        let (a11, a12, a21, a22, b1, b2, c, w2) =
            (&a11[..n], &a12[..n], &a21[..n], &a22[..n], &b1[..n], &b2[..n], &c[..n], &w2[..n]);
        for i in 0..n {
            let (pp, vv, ff) = (S::load(&p[i]), S::load(&v[i]), S::load(&f[i]));
            let pn = S::load(&a11[i]).mul(pp).add(S::load(&a12[i]).mul(vv)).add(S::load(&b1[i]).mul(ff));
            let vn = S::load(&a21[i]).mul(pp).add(S::load(&a22[i]).mul(vv)).add(S::load(&b2[i]).mul(ff));
            pn.store(&mut p[i]);
            vn.store(&mut v[i]);
            ff.sub(S::load(&c[i]).mul(vn)).sub(S::load(&w2[i]).mul(pn)).store(&mut pa[i]);
        }
        self.outputs::<S>();
    }

    /// Motion port i (in `ports::motion_ports` order).
    pub fn motion(&self, i: usize) -> f64 {
        match self.sys.motion_rows[i] {
            (false, r) => self.yq[r],
            (true, r) => self.yv[r],
        }
    }
    /// Gauge stress in MPa (calibration factor applied).
    pub fn stress(&self, g: usize) -> f64 {
        self.ys[g]
    }
    pub fn acc(&self, a: usize) -> f64 {
        self.ya[a]
    }
    /// Force of the load bar on the body along x, N.
    pub fn load_bar_force(&self) -> f64 {
        let s = &self.sys.settings;
        let bar = self.sys.ports.rows() - 1;
        -s.load_bar_k * self.yq[bar] - s.load_bar_c * self.yv[bar]
    }
    /// System modal coordinates and velocities.
    pub fn state(&self) -> (&[f64], &[f64]) {
        let n = self.sys.n;
        (&flat(&self.p)[..n], &flat(&self.pv)[..n])
    }
    /// File-basis modal coordinates q = V p.
    pub fn file_coordinates(&self) -> Vec<f64> {
        let n = self.sys.n;
        (0..n).map(|i| dot(&self.sys.v[i * n..(i + 1) * n], self.state().0)).collect()
    }
    /// Restores p, ṗ and the last modal force (for the acceleration outputs), then re-evaluates the outputs.
    pub fn set_state(&mut self, p: &[f64], pv: &[f64], f: &[f64]) -> Result<(), String> {
        let n = self.sys.n;
        if p.len() != n || pv.len() != n || f.len() != n {
            return Err(format!(
                "state has {} / {} / {} modal values, the body has {n} modes",
                p.len(),
                pv.len(),
                f.len()
            ));
        }
        flat_mut(&mut self.p)[..n].copy_from_slice(p);
        flat_mut(&mut self.pv)[..n].copy_from_slice(pv);
        flat_mut(&mut self.f)[..n].copy_from_slice(f);
        self.accelerations();
        self.eval_outputs();
        Ok(())
    }
    pub fn modal_forces(&self) -> &[f64] {
        &flat(&self.f)[..self.sys.n]
    }
    /// Whether every modal coordinate and velocity is finite (branch-free over the padded lanes).
    pub fn is_finite(&self) -> bool {
        self.p.iter().chain(&self.pv).fold(true, |ok, l| l.0.iter().fold(ok, |ok, x| ok & x.is_finite()))
    }
}
