//! Drive iteration on the exact 6 × 12 modal plant: reachable targets (< 1 % in ≤ 4 passes) and
//! unreachable ones (the least-squares optimum, computed here independently per DFT line).
mod common;
use common::*;
use twr::inverse::{invert, InverseSettings, Regularisation};
use twr::iterate::{IterSettings, Iteration, Plant, Stop};
use twr::plant::ModalPlant;
use twr::{TwrError, C64};
use rustfft::FftPlanner;

struct Exact<'a>(&'a ModalPlant);
impl Plant for Exact<'_> {
    fn play(&mut self, d: &[Vec<f64>], _dt: f64) -> Result<Vec<Vec<f64>>, TwrError> {
        Ok(self.0.simulate(d))
    }
}

fn inverse_settings() -> InverseSettings {
    InverseSettings { reg: Regularisation::Tikhonov { eps: 1e-4 }, f_lo: 0.5, f_hi: 40.0, taper_hz: 0.5, weights: vec![] }
}

#[test]
fn reachable_target_below_one_percent_in_four_passes() {
    let p = plant();
    let frf = identify(&p, 120, 0.02, 11);
    let inv = invert(&frf, &inverse_settings()).unwrap();
    let n = (300.0 * FS) as usize;
    let u_ref = band_noise(6, n, 0.5, 20.0, 1e-3, 2.0, 99);
    let target = history(p.simulate(&u_ref));
    let s = IterSettings { alpha: 0.7, beta: 1.0, passes: 4, tol: 0.01, ramp_s: 2.0, ..IterSettings::default() };
    let mut it = Iteration::new(&inv, &target, s).unwrap();
    let stop = it.run(&mut Exact(&p), |r| eprintln!("pass {}: worst RMS error {:.5} ({:?})", r.pass, r.worst_rms_error, r.action)).unwrap();
    assert_eq!(stop, Stop::Converged, "stopped with {stop:?}");
    let last = it.history.last().unwrap();
    assert!(it.history.len() <= 4);
    for (c, m) in last.metrics.as_ref().unwrap().iter().enumerate() {
        assert!(m.rms_error < 0.01, "channel {c}: RMS error {}", m.rms_error);
        assert!((m.rms_ratio - 1.0).abs() < 0.01 && (m.damage_ratio_m3 - 1.0).abs() < 0.05, "channel {c}: {m:?}");
    }
    // U₁ = α·H⁺·Y: the first response is ≈ α times the target, so its RMS ratio is ≈ α.
    let first = it.history[0].metrics.as_ref().unwrap();
    for m in first {
        assert!((m.rms_ratio - 0.7).abs() < 0.05, "first-pass RMS ratio {}", m.rms_ratio);
    }
}

/// Least-squares solve of the n×m complex system `h·x = y` (normal equations, Gauss–Jordan).
fn lstsq(h: &[C64], n: usize, m: usize, y: &[C64]) -> Vec<C64> {
    let mut a = vec![C64::default(); m * (m + 1)];
    for i in 0..m {
        for j in 0..m {
            a[i * (m + 1) + j] = (0..n).map(|o| h[o * m + i].conj() * h[o * m + j]).sum();
        }
        a[i * (m + 1) + m] = (0..n).map(|o| h[o * m + i].conj() * y[o]).sum();
    }
    for c in 0..m {
        let piv = (c..m).max_by(|&x, &z| a[x * (m + 1) + c].norm().partial_cmp(&a[z * (m + 1) + c].norm()).unwrap()).unwrap();
        for j in 0..=m {
            a.swap(c * (m + 1) + j, piv * (m + 1) + j);
        }
        let d = a[c * (m + 1) + c];
        for j in 0..=m {
            a[c * (m + 1) + j] /= d;
        }
        for r in 0..m {
            if r != c {
                let f = a[r * (m + 1) + c];
                for j in 0..=m {
                    let v = a[c * (m + 1) + j];
                    a[r * (m + 1) + j] -= f * v;
                }
            }
        }
    }
    (0..m).map(|i| a[i * (m + 1) + m]).collect()
}

/// Per-channel RMS of the least-squares residual `y − H·u*` over the whole record (per DFT line).
fn ls_optimum(p: &ModalPlant, y: &[Vec<f64>]) -> Vec<f64> {
    let (n_out, m, len) = (y.len(), p.n_in(), y[0].len());
    let mut pl = FftPlanner::new();
    let fwd = pl.plan_fft_forward(len);
    let inv = pl.plan_fft_inverse(len);
    let mut spec: Vec<Vec<C64>> = y.iter().map(|c| c.iter().map(|&v| C64::new(v, 0.0)).collect()).collect();
    spec.iter_mut().for_each(|s| fwd.process(s));
    let mut res = vec![vec![C64::default(); len]; n_out];
    for k in 0..=len / 2 {
        let f = k as f64 / (len as f64 * DT);
        let h = p.frf(f);
        let yk: Vec<C64> = spec.iter().map(|s| s[k]).collect();
        let u = lstsq(&h, n_out, m, &yk);
        for o in 0..n_out {
            let e = yk[o] - (0..m).map(|i| h[o * m + i] * u[i]).sum::<C64>();
            res[o][k] = e;
            if k != 0 && k != len - k {
                res[o][len - k] = e.conj();
            }
        }
    }
    res.iter_mut()
        .map(|r| {
            inv.process(r);
            (r.iter().map(|z| (z.re / len as f64).powi(2)).sum::<f64>() / len as f64).sqrt()
        })
        .zip(y)
        .map(|(e, c)| e / (c.iter().map(|v| v * v).sum::<f64>() / len as f64).sqrt())
        .collect()
}

#[test]
fn unreachable_target_reaches_least_squares_optimum() {
    let p = plant();
    let frf = identify(&p, 120, 0.02, 11);
    let inv = invert(&frf, &inverse_settings()).unwrap();
    let n = (300.0 * FS) as usize;
    let yt = band_noise(12, n, 0.5, 20.0, 1.0, 2.0, 4242);
    let opt = ls_optimum(&p, &yt);
    let target = history(yt);
    let s = IterSettings { alpha: 0.7, beta: 0.8, passes: 10, tol: 0.0, ramp_s: 2.0, ..IterSettings::default() };
    let mut it = Iteration::new(&inv, &target, s).unwrap();
    it.run(&mut Exact(&p), |r| eprintln!("pass {}: worst RMS error {:.5} ({:?})", r.pass, r.worst_rms_error, r.action)).unwrap();
    let best = it.history.iter().filter(|r| r.metrics.is_some()).min_by(|a, b| a.worst_rms_error.partial_cmp(&b.worst_rms_error).unwrap()).unwrap();
    for (c, (m, o)) in best.metrics.as_ref().unwrap().iter().zip(&opt).enumerate() {
        eprintln!("channel {c}: iterated {:.4}, optimum {:.4}", m.rms_error, o);
        assert!((m.rms_error / o - 1.0).abs() < 0.05, "channel {c}: {} vs optimum {o}", m.rms_error);
    }
}
