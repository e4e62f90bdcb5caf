//! Regularised inverse of the FRF, per line, and its application to long records.
//!
//! Per line, with response weights W (diagonal) and `W^½·H = U·S·Vᴴ`:
//! `H⁺ = V·diag(φ(s))·Uᴴ·W^½`, the weighted least-squares solution of `min ‖W^½(y − H·u)‖²`, with
//! `φ(s) = 1/s` (none), `s/(s² + ε·s_max²)` (Tikhonov) or `1/s` for `s ≥ s_max/κ` else 0
//! (truncation). H⁺ is zeroed outside the control band with raised-cosine edges and on unexcited
//! lines, turned into a centred FIR of `nfft` taps (Tukey-windowed) and applied by overlap-save FFT.
use crate::error::{input, TwrError};
use crate::frf::Frf;
use crate::la;
use crate::metrics::ControlBand;
use crate::spectral::{band_gain, tukey};
use crate::C64;
use rustfft::{Fft, FftPlanner};
use std::sync::Arc;

#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Regularisation {
    /// Plain pseudo-inverse; a line with cond(W^½H) > 1e12 is an error.
    None,
    /// λ = ε·s_max² per line.
    Tikhonov { eps: f64 },
    /// Keep singular values ≥ s_max/κ.
    Truncation { kappa: f64 },
}

#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct InverseSettings {
    pub reg: Regularisation,
    /// Control band [Hz] and the width of its cosine edges [Hz].
    pub f_lo: f64,
    pub f_hi: f64,
    pub taper_hz: f64,
    /// Response weights (W diagonal); empty = all 1.
    pub weights: Vec<f64>,
}

impl Default for InverseSettings {
    fn default() -> Self {
        InverseSettings {
            reg: Regularisation::Tikhonov { eps: 1e-3 },
            f_lo: ControlBand::default().f_lo,
            f_hi: ControlBand::default().f_hi,
            taper_hz: ControlBand::default().edge_hz,
            weights: Vec::new(),
        }
    }
}

/// Condition number above which the plain inverse refuses a line.
pub const COND_SINGULAR: f64 = 1e12;

/// H⁺ on the FRF lines: `hp[(k·n_in + i)·n_out + o]`, with the rank retained per line.
#[derive(Debug, Clone)]
pub struct Inverse {
    pub dt: f64,
    pub nfft: usize,
    pub n_in: usize,
    pub n_out: usize,
    pub hp: Vec<C64>,
    pub rank: Vec<usize>,
    pub cond: Vec<f64>,
}

pub fn invert(frf: &Frf, s: &InverseSettings) -> Result<Inverse, TwrError> {
    let (m, n) = (frf.n_in, frf.n_out);
    let w: Vec<f64> = if s.weights.is_empty() { vec![1.0; n] } else { s.weights.clone() };
    if w.len() != n || w.iter().any(|v| !(*v >= 0.0 && v.is_finite())) || w.iter().all(|v| *v == 0.0) {
        return input(format!("inverse: {} response weights for {n} responses, each ≥ 0, not all 0", w.len()));
    }
    if !(s.f_hi > s.f_lo && s.f_lo >= 0.0 && s.taper_hz >= 0.0) {
        return input(format!("inverse: control band {}–{} Hz is empty", s.f_lo, s.f_hi));
    }
    match s.reg {
        Regularisation::Tikhonov { eps } if !(eps > 0.0) => return input("inverse: Tikhonov ε must be > 0"),
        Regularisation::Truncation { kappa } if !(kappa >= 1.0) => return input("inverse: truncation κ must be ≥ 1"),
        _ => {}
    }
    let sw: Vec<f64> = w.iter().map(|v| v.sqrt()).collect();
    let nl = frf.n_lines();
    let k_dim = m.min(n);
    let mut hp = vec![C64::default(); nl * m * n];
    let mut rank = vec![0; nl];
    let mut cond = vec![f64::INFINITY; nl];
    let mut hw = vec![C64::default(); n * m];
    for k in 0..nl {
        let f = frf.freq(k);
        let g = band_gain(f, s.f_lo, s.f_hi, s.taper_hz);
        if g == 0.0 || !frf.excited[k] {
            continue;
        }
        let line = frf.line(k);
        if line.iter().any(|z| !(z.re.is_finite() && z.im.is_finite())) {
            return Err(TwrError::NonFinite(format!("FRF line {f:.4} Hz holds NaN or infinite values")));
        }
        for o in 0..n {
            for i in 0..m {
                hw[o * m + i] = line[o * m + i] * sw[o];
            }
        }
        let (u, sv, v) =
            la::svd(&hw, n, m).ok_or_else(|| TwrError::Linalg { f_hz: f, what: "SVD of the weighted FRF".into() })?;
        let smax = sv[0];
        let smin = sv[k_dim - 1];
        cond[k] = if smin > 0.0 { smax / smin } else { f64::INFINITY };
        if smax == 0.0 {
            continue;
        }
        let phi: Vec<f64> = match s.reg {
            Regularisation::None => {
                if !(cond[k] <= COND_SINGULAR) {
                    return Err(TwrError::Singular {
                        f_hz: f,
                        what: format!(
                            "FRF has condition number {:.2e}; use Tikhonov or truncation regularisation",
                            cond[k]
                        ),
                    });
                }
                sv.iter().map(|x| 1.0 / x).collect()
            }
            Regularisation::Tikhonov { eps } => sv.iter().map(|x| x / (x * x + eps * smax * smax)).collect(),
            Regularisation::Truncation { kappa } => {
                sv.iter().map(|x| if *x >= smax / kappa { 1.0 / x } else { 0.0 }).collect()
            }
        };
        rank[k] = phi.iter().filter(|p| **p != 0.0).count();
        let out = &mut hp[k * m * n..(k + 1) * m * n];
        for i in 0..m {
            for o in 0..n {
                let mut z = C64::default();
                for l in 0..k_dim {
                    z += v[i * k_dim + l] * phi[l] * u[o * k_dim + l].conj();
                }
                out[i * n + o] = z * (sw[o] * g);
            }
        }
    }
    Ok(Inverse { dt: frf.dt, nfft: frf.nfft, n_in: m, n_out: n, hp, rank, cond })
}

/// Applies an [`Inverse`] (n_out → n_in) to whole records by overlap-save, with the plans, the
/// filter spectra and the block buffers made once and reused.
pub struct Applier {
    n_in: usize,
    n_out: usize,
    /// FIR length L and delay L/2 (the FIR is centred: H⁺ is non-causal).
    taps: usize,
    block: usize,
    /// Filter spectra on the block grid, lines 0..=block/2: `g[(k·n_in + i)·n_out + o]`.
    g: Vec<C64>,
    fwd: Arc<dyn Fft<f64>>,
    inv: Arc<dyn Fft<f64>>,
    scratch: Vec<C64>,
    xs: Vec<Vec<C64>>,
    zs: Vec<Vec<C64>>,
    buf: Vec<C64>,
}

impl Applier {
    pub fn new(inv: &Inverse) -> Self {
        let (m, n, l) = (inv.n_in, inv.n_out, inv.nfft);
        let block = (4 * l).next_power_of_two();
        let mut planner = FftPlanner::new();
        let ifft_l = planner.plan_fft_inverse(l);
        let fwd = planner.plan_fft_forward(block);
        let binv = planner.plan_fft_inverse(block);
        let scratch_len =
            fwd.get_inplace_scratch_len().max(binv.get_inplace_scratch_len()).max(ifft_l.get_inplace_scratch_len());
        let mut scratch = vec![C64::default(); scratch_len];
        let win = tukey(l, 0.5);
        let nb = block / 2 + 1;
        let mut g = vec![C64::default(); nb * m * n];
        let mut sp = vec![C64::default(); l];
        let mut big = vec![C64::default(); block];
        let nl = l / 2 + 1;
        for i in 0..m {
            for o in 0..n {
                // Two-sided spectrum of the real FIR, inverse transform, centre, window, pad, transform.
                for k in 0..nl {
                    sp[k] = inv.hp[(k * m + i) * n + o];
                }
                sp[l / 2] = C64::new(sp[l / 2].re, 0.0);
                sp[0] = C64::new(sp[0].re, 0.0);
                for k in 1..l / 2 {
                    sp[l - k] = sp[k].conj();
                }
                ifft_l.process_with_scratch(&mut sp, &mut scratch);
                big.iter_mut().for_each(|z| *z = C64::default());
                for t in 0..l {
                    let src = (t + l - l / 2) % l; // tap t ↔ lag t − L/2
                    big[t] = C64::new(sp[src].re / l as f64 * win[t], 0.0);
                }
                fwd.process_with_scratch(&mut big, &mut scratch);
                for k in 0..nb {
                    g[(k * m + i) * n + o] = big[k];
                }
            }
        }
        Applier {
            n_in: m,
            n_out: n,
            taps: l,
            block,
            g,
            fwd,
            inv: binv,
            scratch,
            xs: vec![vec![C64::default(); nb]; n],
            zs: vec![vec![C64::default(); nb]; m],
            buf: vec![C64::default(); block],
        }
    }

    pub fn n_in(&self) -> usize {
        self.n_in
    }
    pub fn n_out(&self) -> usize {
        self.n_out
    }

    /// `out[i] = Σ_o h⁺_io ∗ e[o]` for records of equal length; `out` is overwritten.
    pub fn apply(&mut self, e: &[Vec<f64>], out: &mut [Vec<f64>]) -> Result<(), TwrError> {
        let (m, n, l, b) = (self.n_in, self.n_out, self.taps, self.block);
        if e.len() != n || out.len() != m {
            return input(format!(
                "inverse: {} response channels and {} drive outputs, expected {n} and {m}",
                e.len(),
                out.len()
            ));
        }
        let len = e[0].len();
        if e.iter().any(|c| c.len() != len) {
            return input("inverse: response channels differ in length");
        }
        for o in out.iter_mut() {
            o.clear();
            o.resize(len, 0.0);
        }
        let nb = b / 2 + 1;
        let valid = b - l + 1;
        let lead = (l - 1) as isize - (l / 2) as isize; // input offset: x[n0 + L/2 − (L − 1) + q]
        let mut n0 = 0usize;
        while n0 < len {
            let start = n0 as isize - lead;
            // Forward: two real response channels per complex FFT.
            let mut c = 0;
            while c < n {
                let c2 = if c + 1 < n { Some(c + 1) } else { None };
                for q in 0..b {
                    let t = start + q as isize;
                    let inside = t >= 0 && (t as usize) < len;
                    let a = if inside { e[c][t as usize] } else { 0.0 };
                    let bb = match (c2, inside) {
                        (Some(c2), true) => e[c2][t as usize],
                        _ => 0.0,
                    };
                    self.buf[q] = C64::new(a, bb);
                }
                self.fwd.process_with_scratch(&mut self.buf, &mut self.scratch);
                for k in 0..nb {
                    let x = self.buf[k];
                    let xr = self.buf[(b - k) % b].conj();
                    self.xs[c][k] = (x + xr) * 0.5;
                    if let Some(c2) = c2 {
                        let d = (x - xr) * 0.5;
                        self.xs[c2][k] = C64::new(d.im, -d.re);
                    }
                }
                c += 2;
            }
            // Per line: Z_i = Σ_o G_io X_o.
            for k in 0..nb {
                let gk = &self.g[k * m * n..(k + 1) * m * n];
                for i in 0..m {
                    let gi = &gk[i * n..(i + 1) * n];
                    let mut z = C64::default();
                    for o in 0..n {
                        z += gi[o] * self.xs[o][k];
                    }
                    self.zs[i][k] = z;
                }
            }
            // Inverse: two real drive outputs per complex IFFT (C = A + iB, Hermitian A and B).
            let take = valid.min(len - n0);
            let mut i = 0;
            while i < m {
                let i2 = if i + 1 < m { Some(i + 1) } else { None };
                for k in 0..nb {
                    let a = self.zs[i][k];
                    let bb = i2.map_or(C64::default(), |i2| self.zs[i2][k]);
                    let ib = C64::new(-bb.im, bb.re);
                    self.buf[k] = a + ib;
                    if k != 0 && k != b / 2 {
                        let ibc = C64::new(bb.im, bb.re); // i·conj(B)
                        self.buf[b - k] = a.conj() + ibc;
                    }
                }
                self.inv.process_with_scratch(&mut self.buf, &mut self.scratch);
                let s = 1.0 / b as f64;
                for j in 0..take {
                    let z = self.buf[l - 1 + j];
                    out[i][n0 + j] = z.re * s;
                    if let Some(i2) = i2 {
                        out[i2][n0 + j] = z.im * s;
                    }
                }
                i += 2;
            }
            n0 += valid;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An Inverse whose every line is the same n_in × n_out matrix times e^{−j2πf·lag·dt}.
    fn flat(m: usize, n: usize, nfft: usize, a: &[f64], lag: f64) -> Inverse {
        let nl = nfft / 2 + 1;
        let mut hp = vec![C64::default(); nl * m * n];
        for k in 0..nl {
            let ph = C64::from_polar(1.0, -2.0 * std::f64::consts::PI * k as f64 / nfft as f64 * lag);
            for idx in 0..m * n {
                hp[k * m * n + idx] = ph * a[idx];
            }
        }
        Inverse { dt: 0.01, nfft, n_in: m, n_out: n, hp, rank: vec![m; nl], cond: vec![1.0; nl] }
    }

    #[test]
    fn applier_is_exact_for_a_constant_matrix_and_a_delay() {
        let (m, n, nfft) = (3, 5, 64);
        let a: Vec<f64> = (0..m * n).map(|i| (i as f64 * 0.37).sin()).collect();
        let len = 1000;
        let e: Vec<Vec<f64>> = (0..n)
            .map(|o| (0..len).map(|t| ((t * (o + 3)) as f64 * 0.013).sin() + (t % 7) as f64 * 0.1).collect())
            .collect();
        for lag in [0usize, 5] {
            let inv = flat(m, n, nfft, &a, lag as f64);
            let mut ap = Applier::new(&inv);
            let mut out = vec![Vec::new(); m];
            ap.apply(&e, &mut out).unwrap();
            let mut worst = 0.0f64;
            for i in 0..m {
                for t in 0..len {
                    let want: f64 = if t >= lag { (0..n).map(|o| a[i * n + o] * e[o][t - lag]).sum() } else { 0.0 };
                    worst = worst.max((out[i][t] - want).abs());
                }
            }
            assert!(worst < 1e-12, "lag {lag}: worst {worst}");
        }
    }
}
