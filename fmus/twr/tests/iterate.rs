//! Drive iteration on the exact 6 × 12 modal plant: reachable targets (< 1 % in ≤ 4 passes) and
//! unreachable ones (the per-line least-squares optimum with the analytic FRF, `twr::optimum`).
mod common;
use common::*;
use twr::inverse::{invert, InverseSettings, Regularisation};
use twr::iterate::{IterSettings, Iteration, Plant, Stop};
use twr::plant::ModalPlant;
use twr::TwrError;

struct Exact<'a>(&'a ModalPlant);
impl Plant for Exact<'_> {
    fn play(&mut self, d: &[Vec<f64>], _dt: f64) -> Result<Vec<Vec<f64>>, TwrError> {
        Ok(self.0.simulate(d))
    }
}

fn inverse_settings() -> InverseSettings {
    InverseSettings {
        reg: Regularisation::Tikhonov { eps: 1e-4 },
        f_lo: 0.5,
        f_hi: 40.0,
        taper_hz: 0.5,
        weights: vec![],
    }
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
    let stop = it
        .run(&mut Exact(&p), |r| {
            eprintln!("pass {}: worst RMS error {:.5} ({:?})", r.pass, r.worst_rms_error, r.action)
        })
        .unwrap();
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

#[test]
fn unreachable_target_reaches_least_squares_optimum() {
    let p = plant();
    let frf = identify(&p, 120, 0.02, 11);
    let inv = invert(&frf, &inverse_settings()).unwrap();
    let n = (300.0 * FS) as usize;
    let yt = band_noise(12, n, 0.5, 20.0, 1.0, 2.0, 4242);
    let opt = twr::optimum::ls_residual(&yt, DT, p.n_in(), |f| p.frf(f)).unwrap();
    let target = history(yt);
    let s = IterSettings { alpha: 0.7, beta: 0.8, passes: 10, tol: 0.0, ramp_s: 2.0, ..IterSettings::default() };
    let mut it = Iteration::new(&inv, &target, s).unwrap();
    it.run(&mut Exact(&p), |r| eprintln!("pass {}: worst RMS error {:.5} ({:?})", r.pass, r.worst_rms_error, r.action))
        .unwrap();
    let best = it
        .history
        .iter()
        .filter(|r| r.metrics.is_some())
        .min_by(|a, b| a.worst_rms_error.partial_cmp(&b.worst_rms_error).unwrap())
        .unwrap();
    for (c, (m, o)) in best.metrics.as_ref().unwrap().iter().zip(&opt).enumerate() {
        eprintln!("channel {c}: iterated {:.4}, optimum {:.4}", m.rms_error, o);
        assert!((m.rms_error / o - 1.0).abs() < 0.05, "channel {c}: {} vs optimum {o}", m.rms_error);
    }
}
