//! Clearance (free play ±0.2 mm) in front of every drive of the reference plant; FRF identified at
//! 30 % of the operating level (0.3 mm vs 1 mm RMS). Fixed β = 1 diverges; back-off converges.
mod common;
use common::*;
use twr::excitation::noise;
use twr::frf::estimate;
use twr::inverse::{invert, InverseSettings, Regularisation};
use twr::iterate::{Action, IterSettings, Iteration, Plant};
use twr::plant::ClearancePlant;
use twr::TwrError;

struct P(ClearancePlant);
impl Plant for P {
    fn play(&mut self, d: &[Vec<f64>], _dt: f64) -> Result<Vec<Vec<f64>>, TwrError> {
        Ok(self.0.simulate(d))
    }
}

fn run(backoff: bool) -> Vec<f64> {
    let cp = ClearancePlant { linear: plant(), gap: 2e-4 };
    let w = welch();
    let u = noise(&noise_settings(30.0 * w.nfft as f64 * DT, 3e-4, 3), None).unwrap().drives;
    let frf = estimate(&u, &cp.simulate(&u), DT, &w).unwrap();
    let inv = invert(
        &frf,
        &InverseSettings {
            reg: Regularisation::Tikhonov { eps: 1e-4 },
            f_lo: 0.5,
            f_hi: 40.0,
            taper_hz: 0.5,
            weights: vec![],
        },
    )
    .unwrap();
    let n = (300.0 * FS) as usize;
    let target = history(cp.simulate(&band_noise(6, n, 0.5, 20.0, 1e-3, 2.0, 9)));
    let s =
        IterSettings { alpha: 0.7, beta: 1.0, passes: 12, tol: 0.0, ramp_s: 2.0, backoff, ..IterSettings::default() };
    let mut it = Iteration::new(&inv, &target, s).unwrap();
    it.run(&mut P(cp), |_| {}).unwrap();
    let e: Vec<f64> = it.history.iter().map(|r| r.worst_rms_error).collect();
    eprintln!("backoff {backoff}: {}", e.iter().map(|v| format!("{v:.4}")).collect::<Vec<_>>().join(" "));
    if backoff {
        assert!(it.history.iter().any(|r| r.action == Action::Reverted), "back-off never engaged");
    }
    e
}

#[test]
fn fixed_gain_diverges_and_backoff_converges() {
    let fixed = run(false);
    let best_fixed = fixed.iter().cloned().fold(f64::INFINITY, f64::min);
    assert!(best_fixed > 0.05, "fixed β = 1 reached {best_fixed}: it should stall above 5 %");
    assert!(*fixed.last().unwrap() > 3.0 * best_fixed, "fixed β = 1 did not diverge: {fixed:?}");
    let backed = run(true);
    let best = backed.iter().cloned().fold(f64::INFINITY, f64::min);
    assert!(best < 0.01, "back-off reached only {best}");
}
