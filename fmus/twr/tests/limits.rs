//! Force limits checked before a drive is played: with the force model, no pass is ever played whose
//! force response exceeds its limit; without it (after-pass check only) the same iteration plays one.
mod common;
use common::*;
use twr::frf::Frf;
use twr::inverse::{invert, InverseSettings, Regularisation};
use twr::iterate::{DriveLimits, IterSettings, Iteration, Plant};
use twr::plant::ModalPlant;
use twr::TwrError;

struct Exact<'a>(&'a ModalPlant, Vec<f64>);
impl Plant for Exact<'_> {
    fn play(&mut self, d: &[Vec<f64>], _dt: f64) -> Result<Vec<Vec<f64>>, TwrError> {
        let y = self.0.simulate(d);
        // Peak of the "force" channel 0 of every pass played.
        self.1.push(y[0].iter().fold(0.0f64, |m, v| m.max(v.abs())));
        Ok(y)
    }
}

/// Channel 0 of the target is the force to limit; the limit is 90 % of the target's own peak, so
/// converging on the target must run into it.
fn run(with_model: bool) -> (Vec<f64>, f64, Vec<String>) {
    let p = plant();
    // 16384 lines: the forward FIR spans ±41 s, far beyond the slowest mode's decay (τ = 3.5 s).
    let frf = Frf::from_fn(DT, 16384, 6, 12, |f| p.frf(f));
    let inv =
        invert(&frf, &InverseSettings { reg: Regularisation::Tikhonov { eps: 1e-6 }, ..InverseSettings::default() })
            .unwrap();
    let n = (120.0 * FS) as usize;
    let target = history(p.simulate(&band_noise(6, n, 0.5, 20.0, 1e-3, 2.0, 31)));
    let limit = 0.9 * target.data[0].iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let limits = DriveLimits { disp: vec![1.0; 6], vel: vec![10.0; 6], force: vec![(0, limit)] };
    let s = IterSettings {
        alpha: 0.5,
        beta: 1.0,
        passes: 6,
        tol: 0.0,
        ramp_s: 2.0,
        limits: Some(limits),
        ..IterSettings::default()
    };
    let mut it = Iteration::new(&inv, &target, s).unwrap();
    if with_model {
        it.set_force_model(&frf).unwrap();
    }
    let mut pl = Exact(&p, Vec::new());
    it.run(&mut pl, |r| eprintln!("model {with_model}: pass {} worst {:.4} {:?}", r.pass, r.worst_rms_error, r.action))
        .unwrap();
    (pl.1, limit, it.notes.clone())
}

#[test]
fn predicted_force_limits_stop_a_drive_before_it_is_played() {
    let (played, limit, notes) = run(true);
    eprintln!("with model: limit {limit:.4}, played peaks {played:?}");
    assert!(notes.iter().any(|n| n.contains("predicted force")), "{notes:?}");
    // The prediction is the exact plant's FRF: only the FIR truncation separates it from the response.
    for (k, p) in played.iter().enumerate() {
        assert!(*p <= limit * 1.001, "pass {} played a force peak {p} over the limit {limit}", k + 1);
    }
    let (played, limit, notes) = run(false);
    eprintln!("after-pass check only: played peaks {played:?}");
    assert!(played.iter().any(|p| *p > limit * 1.001), "without the model the iteration should play over the limit");
    assert!(notes.iter().any(|n| n.contains("pass rejected")), "{notes:?}");
}
