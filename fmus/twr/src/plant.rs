//! Reference plants with known answers, for tests and the `rr_linplant` FMU.
//!
//! [`ModalPlant`]: a linear MIMO plant in modal form. Mode r obeys `q̈ = −ω²q − 2ζωq̇ + Σ_j b_rj u_j`;
//! output i is the modal acceleration sum `y_i = Σ_r c_ir q̈_r` (displacement drives → accelerations,
//! with direct feedthrough, as on a displacement-controlled rig). The drive is held constant over a
//! sample (ZOH) and each mode is advanced by its exact discrete solution, so the sampled plant is
//! exactly the discrete system `(Ad, Bd, C, D)` whose frequency response [`ModalPlant::frf`] gives in
//! closed form. [`ClearancePlant`]: the same plant behind a free play (backlash) of ±g on every drive.
use crate::C64;
use rand::{rngs::StdRng, SeedableRng};
use rand_distr::{Distribution, Normal};
use std::f64::consts::PI;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mode {
    pub f_hz: f64,
    pub zeta: f64,
}

/// Exact ZOH discretisation of one mode: `x = [q, q̇]`, `x⁺ = Ad x + bd f`, `q̈ = cr·x + f`.
#[derive(Debug, Clone, Copy)]
struct Disc {
    ad: [[f64; 2]; 2],
    bd: [f64; 2],
    cr: [f64; 2],
}

fn discretise(m: Mode, dt: f64) -> Disc {
    let w = 2.0 * PI * m.f_hz;
    let s = m.zeta * w;
    let wd = w * (1.0 - m.zeta * m.zeta).sqrt();
    let e = (-s * dt).exp();
    let (c, sn) = ((wd * dt).cos(), (wd * dt).sin());
    let ad = [[e * (c + s / wd * sn), e * sn / wd], [-e * w * w / wd * sn, e * (c - s / wd * sn)]];
    // bd = A⁻¹(Ad − I)·[0, 1]ᵀ
    let bd = [(1.0 - ad[1][1] - 2.0 * s * ad[0][1]) / (w * w), ad[0][1]];
    Disc { ad, bd, cr: [-w * w, -2.0 * s] }
}

#[derive(Debug, Clone)]
pub struct ModalPlant {
    pub dt: f64,
    pub modes: Vec<Mode>,
    /// Modal participation of the drives, `b[r][j]`.
    pub b: Vec<Vec<f64>>,
    /// Output shapes, `c[i][r]`.
    pub c: Vec<Vec<f64>>,
    disc: Vec<Disc>,
}

impl ModalPlant {
    pub fn new(dt: f64, modes: Vec<Mode>, b: Vec<Vec<f64>>, c: Vec<Vec<f64>>) -> Result<Self, String> {
        if modes.is_empty() || b.len() != modes.len() || c.iter().any(|r| r.len() != modes.len()) {
            return Err("plant: b must have one row per mode and c one column per mode".into());
        }
        let m = b[0].len();
        if m == 0 || b.iter().any(|r| r.len() != m) || c.is_empty() {
            return Err("plant: b rows must have one entry per drive; at least one output".into());
        }
        if modes.iter().any(|md| !(md.f_hz > 0.0 && md.zeta > 0.0 && md.zeta < 1.0 && md.f_hz < 0.5 / dt)) {
            return Err("plant: modes need 0 < f < Nyquist and 0 < ζ < 1".into());
        }
        let disc = modes.iter().map(|&md| discretise(md, dt)).collect();
        Ok(ModalPlant { dt, modes, b, c, disc })
    }

    /// The reference rig-like plant: `n_in` drives, `n_out` outputs, `n_modes` modes log-spaced over
    /// [f1, f2] Hz with damping ζ, Gaussian participations and shapes from `seed`.
    pub fn random(dt: f64, n_in: usize, n_out: usize, n_modes: usize, f1: f64, f2: f64, zeta: f64, seed: u64) -> Self {
        let mut rng = StdRng::seed_from_u64(seed);
        let nd = Normal::new(0.0, 1.0).unwrap();
        let modes = (0..n_modes)
            .map(|r| {
                let t = if n_modes > 1 { r as f64 / (n_modes - 1) as f64 } else { 0.0 };
                Mode { f_hz: f1 * (f2 / f1).powf(t), zeta }
            })
            .collect();
        let b = (0..n_modes).map(|_| (0..n_in).map(|_| nd.sample(&mut rng)).collect()).collect();
        let c = (0..n_out).map(|_| (0..n_modes).map(|_| nd.sample(&mut rng)).collect()).collect();
        ModalPlant::new(dt, modes, b, c).expect("valid random plant")
    }

    pub fn n_in(&self) -> usize {
        self.b[0].len()
    }
    pub fn n_out(&self) -> usize {
        self.c.len()
    }

    /// Exact frequency response of the sampled plant at `f` Hz, row-major `n_out × n_in`.
    pub fn frf(&self, f: f64) -> Vec<C64> {
        let z = C64::from_polar(1.0, 2.0 * PI * f * self.dt);
        let (n, m) = (self.n_out(), self.n_in());
        let g: Vec<C64> = self
            .disc
            .iter()
            .map(|d| {
                // cr·(zI − Ad)⁻¹·bd + 1 by the 2×2 adjugate
                let (a, b, c, dd) = (z - d.ad[0][0], C64::from(-d.ad[0][1]), C64::from(-d.ad[1][0]), z - d.ad[1][1]);
                let det = a * dd - b * c;
                let x0 = (dd * d.bd[0] - b * d.bd[1]) / det;
                let x1 = (-c * d.bd[0] + a * d.bd[1]) / det;
                x0 * d.cr[0] + x1 * d.cr[1] + 1.0
            })
            .collect();
        let mut h = vec![C64::default(); n * m];
        for i in 0..n {
            for (r, gr) in g.iter().enumerate() {
                let cg = *gr * self.c[i][r];
                for j in 0..m {
                    h[i * m + j] += cg * self.b[r][j];
                }
            }
        }
        h
    }

    /// The direct feedthrough `D = Σ_r c_ir·b_rj`, row-major `n_out × n_in`.
    pub fn feedthrough(&self) -> Vec<C64> {
        let (n, m) = (self.n_out(), self.n_in());
        (0..n * m)
            .map(|idx| C64::from((0..self.modes.len()).map(|r| self.c[idx / m][r] * self.b[r][idx % m]).sum::<f64>()))
            .collect()
    }

    /// Frequency response in the end-of-interval convention of a co-simulation step ([`PlantState::step_end`]):
    /// from the drive sample `u_k`, held over `[t_k, t_k+1)`, to the output at `t_k+1` (left limit, still
    /// under `u_k`): `z·C(zI − A_d)⁻¹B_d + D = z·(H(z) − D) + D` with `H` = [`ModalPlant::frf`].
    pub fn frf_end(&self, f: f64) -> Vec<C64> {
        let z = C64::from_polar(1.0, 2.0 * PI * f * self.dt);
        self.frf(f).into_iter().zip(self.feedthrough()).map(|(h, d)| z * (h - d) + d).collect()
    }

    /// Response to the drives `u[j][k]` from rest, sample k at the end of the interval u_k is held over
    /// (what a co-simulation master reads after each step): `y[i][k]` = output at `t_k+1`.
    pub fn simulate_end(&self, u: &[Vec<f64>]) -> Vec<Vec<f64>> {
        let mut state = PlantState::new(self);
        let n = u.first().map_or(0, Vec::len);
        let mut y = vec![vec![0.0; n]; self.n_out()];
        let mut uk = vec![0.0; self.n_in()];
        let mut yk = vec![0.0; self.n_out()];
        for k in 0..n {
            for (j, v) in uk.iter_mut().enumerate() {
                *v = u[j][k];
            }
            state.step_end(self, &uk, &mut yk);
            for (i, v) in yk.iter().enumerate() {
                y[i][k] = *v;
            }
        }
        y
    }

    /// Response to the drives `u[j][k]` from rest.
    pub fn simulate(&self, u: &[Vec<f64>]) -> Vec<Vec<f64>> {
        let mut state = PlantState::new(self);
        let n = u.first().map_or(0, Vec::len);
        let mut y = vec![vec![0.0; n]; self.n_out()];
        let mut uk = vec![0.0; self.n_in()];
        let mut yk = vec![0.0; self.n_out()];
        for k in 0..n {
            for (j, v) in uk.iter_mut().enumerate() {
                *v = u[j][k];
            }
            state.step(self, &uk, &mut yk);
            for (i, v) in yk.iter().enumerate() {
                y[i][k] = *v;
            }
        }
        y
    }
}

/// Modal state of a [`ModalPlant`], advanced one sample at a time (used by the FMU too).
#[derive(Debug, Clone)]
pub struct PlantState {
    x: Vec<[f64; 2]>,
    f: Vec<f64>,
    acc: Vec<f64>,
}

impl PlantState {
    pub fn new(p: &ModalPlant) -> Self {
        PlantState { x: vec![[0.0; 2]; p.modes.len()], f: vec![0.0; p.modes.len()], acc: vec![0.0; p.modes.len()] }
    }

    /// Outputs at this sample for the drive `u` held over the coming interval, then advance.
    pub fn step(&mut self, p: &ModalPlant, u: &[f64], y: &mut [f64]) {
        for (r, d) in p.disc.iter().enumerate() {
            let f: f64 = p.b[r].iter().zip(u).map(|(b, u)| b * u).sum();
            let x = self.x[r];
            self.acc[r] = d.cr[0] * x[0] + d.cr[1] * x[1] + f;
            self.f[r] = f;
        }
        for (i, yi) in y.iter_mut().enumerate() {
            *yi = p.c[i].iter().zip(&self.acc).map(|(c, a)| c * a).sum();
        }
        for (r, d) in p.disc.iter().enumerate() {
            let x = self.x[r];
            let f = self.f[r];
            self.x[r] = [
                d.ad[0][0] * x[0] + d.ad[0][1] * x[1] + d.bd[0] * f,
                d.ad[1][0] * x[0] + d.ad[1][1] * x[1] + d.bd[1] * f,
            ];
        }
    }

    /// Advance over one interval with `u` held, then the outputs at its end (left limit, still under
    /// `u`): `y = C·x⁺ + D·u`. The co-simulation convention of the `rr_linplant` FMU.
    pub fn step_end(&mut self, p: &ModalPlant, u: &[f64], y: &mut [f64]) {
        for (r, d) in p.disc.iter().enumerate() {
            let f: f64 = p.b[r].iter().zip(u).map(|(b, u)| b * u).sum();
            let x = self.x[r];
            let xn = [
                d.ad[0][0] * x[0] + d.ad[0][1] * x[1] + d.bd[0] * f,
                d.ad[1][0] * x[0] + d.ad[1][1] * x[1] + d.bd[1] * f,
            ];
            self.x[r] = xn;
            self.acc[r] = d.cr[0] * xn[0] + d.cr[1] * xn[1] + f;
        }
        for (i, yi) in y.iter_mut().enumerate() {
            *yi = p.c[i].iter().zip(&self.acc).map(|(c, a)| c * a).sum();
        }
    }

    /// The modal state as flat numbers (for FMU state save/load).
    pub fn to_vec(&self) -> Vec<f64> {
        self.x.iter().flat_map(|x| x.iter().copied()).collect()
    }
    pub fn set_from(&mut self, v: &[f64]) -> bool {
        if v.len() != 2 * self.x.len() {
            return false;
        }
        for (r, x) in self.x.iter_mut().enumerate() {
            *x = [v[2 * r], v[2 * r + 1]];
        }
        true
    }
}

/// [`ModalPlant`] driven through a free play of half-width `gap` [m] on every drive: the transmitted
/// displacement `v` stays put until the drive has crossed the clearance, then follows it at ±gap.
#[derive(Debug, Clone)]
pub struct ClearancePlant {
    pub linear: ModalPlant,
    pub gap: f64,
}

impl ClearancePlant {
    /// The drives after the free play: per drive the transmitted displacement, from rest at 0.
    pub fn transmitted(&self, u: &[Vec<f64>]) -> Vec<Vec<f64>> {
        u.iter()
            .map(|ch| {
                let mut p = 0.0f64;
                ch.iter()
                    .map(|&x| {
                        if x - p > self.gap {
                            p = x - self.gap;
                        } else if x - p < -self.gap {
                            p = x + self.gap;
                        }
                        p
                    })
                    .collect()
            })
            .collect()
    }

    pub fn simulate(&self, u: &[Vec<f64>]) -> Vec<Vec<f64>> {
        self.linear.simulate(&self.transmitted(u))
    }

    /// As [`Self::simulate`] with each output read at the end of its step: what the rr_clearance FMU outputs.
    pub fn simulate_end(&self, u: &[Vec<f64>]) -> Vec<Vec<f64>> {
        self.linear.simulate_end(&self.transmitted(u))
    }
}
