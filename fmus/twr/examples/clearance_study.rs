//! Clearance-plant study: FRF identified at a low level, then fixed β = 1, back-off, fixed β = 0.5.
//! Run: cargo run --release -p twr --example clearance_study -- GAP_M ID_RMS_M
use rand::SeedableRng;
use rand_distr::Distribution;
use signals::preprocess::BandPass;
use twr::excitation::{noise, NoiseSettings};
use twr::frf::{estimate, WelchSettings};
use twr::inverse::{invert, InverseSettings, Regularisation};
use twr::iterate::{IterSettings, Iteration, Plant};
use twr::plant::{ClearancePlant, ModalPlant};
use twr::TwrError;
struct P(ClearancePlant);
impl Plant for P {
    fn play(&mut self, d: &[Vec<f64>], _dt: f64) -> Result<Vec<Vec<f64>>, TwrError> {
        Ok(self.0.simulate(d))
    }
}
fn main() {
    let a: Vec<f64> = std::env::args().skip(1).map(|s| s.parse().unwrap()).collect();
    let (gap, id_rms) = (a[0], a[1]);
    let dt = 1.0 / 200.0;
    let cp = ClearancePlant { linear: ModalPlant::random(dt, 6, 12, 10, 1.5, 30.0, 0.03, 7), gap };
    let w = WelchSettings::for_resolution(dt, 0.03, 1.5);
    let s = NoiseSettings {
        dt,
        duration_s: 60.0 * w.nfft as f64 * dt / 2.0,
        rms: vec![id_rms; 6],
        f_lo: 0.3,
        f_hi: 45.0,
        edge_hz: 2.0,
        pink_fraction: 0.5,
        ramp_s: 2.0,
        seed: 3,
    };
    let u = noise(&s, None).unwrap().drives;
    let y = cp.simulate(&u);
    let frf = estimate(&u, &y, dt, &w).unwrap();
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
    let n = 60000;
    let mut rng = rand::rngs::StdRng::seed_from_u64(9);
    let nd = rand_distr::Normal::new(0.0, 1.0).unwrap();
    let mut bp = BandPass::new(n, dt, 0.5, 20.0, 0.5);
    let uref: Vec<Vec<f64>> = (0..6)
        .map(|_| {
            let mut x: Vec<f64> = (0..n).map(|_| nd.sample(&mut rng)).collect();
            bp.apply(&mut x);
            let r = (x.iter().map(|v| v * v).sum::<f64>() / n as f64).sqrt();
            let rp: Vec<f64> = (0..n)
                .map(|i| {
                    let d = i.min(n - 1 - i) as f64;
                    if d >= 400.0 {
                        1.0
                    } else {
                        0.5 * (1.0 - (std::f64::consts::PI * d / 400.0).cos())
                    }
                })
                .collect();
            x.iter().zip(&rp).map(|(v, w)| v * 1e-3 / r * w).collect()
        })
        .collect();
    let yt = cp.simulate(&uref);
    let ch = (0..12).map(|i| signals::ChannelInfo::new(format!("y{i}"), "m/s^2")).collect();
    let target = signals::TimeHistory::new(dt, ch, yt).unwrap();
    for (beta, backoff) in [(1.0, false), (1.0, true), (0.5, false)] {
        let st =
            IterSettings { alpha: 0.7, beta, passes: 12, tol: 0.0, ramp_s: 2.0, backoff, ..IterSettings::default() };
        let mut it = Iteration::new(&inv, &target, st).unwrap();
        let mut errs = vec![];
        let r = it.run(&mut P(cp.clone()), |p| {
            errs.push(format!(
                "{:.4}{}",
                p.worst_rms_error,
                match p.action {
                    twr::iterate::Action::Reverted => "R",
                    _ => "",
                }
            ))
        });
        println!("beta {beta} backoff {backoff}: {:?} {}", r, errs.join(" "));
    }
}
