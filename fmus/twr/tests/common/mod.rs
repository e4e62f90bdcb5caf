//! Shared set-up for the TWR tests: the reference 6 × 12 plant, its noise identification, targets.
#![allow(dead_code)]
use rand::{rngs::StdRng, SeedableRng};
use rand_distr::{Distribution, Normal};
use signals::preprocess::BandPass;
use twr::excitation::{noise, NoiseSettings};
use twr::frf::{estimate, Frf, WelchSettings};
use twr::plant::ModalPlant;

pub const FS: f64 = 200.0;
pub const DT: f64 = 1.0 / FS;
pub const ZETA: f64 = 0.03;
pub const F_MIN: f64 = 1.5;

/// 6 drives, 12 outputs, 10 modes 1.5–30 Hz at ζ = 3 %.
pub fn plant() -> ModalPlant {
    ModalPlant::random(DT, 6, 12, 10, F_MIN, 30.0, ZETA, 7)
}

pub fn noise_settings(duration_s: f64, rms: f64, seed: u64) -> NoiseSettings {
    NoiseSettings {
        dt: DT,
        duration_s,
        rms: vec![rms; 6],
        f_lo: 0.3,
        f_hi: 45.0,
        edge_hz: 2.0,
        pink_fraction: 0.5,
        ramp_s: 2.0,
        seed,
    }
}

/// Adds seeded Gaussian noise of `rel` × each channel's RMS (measurement noise).
pub fn add_noise(y: &mut [Vec<f64>], rel: f64, seed: u64) {
    let mut rng = StdRng::seed_from_u64(seed);
    for c in y.iter_mut() {
        let r = (c.iter().map(|v| v * v).sum::<f64>() / c.len() as f64).sqrt();
        let nd = Normal::new(0.0, rel * r).unwrap();
        c.iter_mut().for_each(|v| *v += nd.sample(&mut rng));
    }
}

/// Welch settings for the plant: Δf ≤ ζ·f_min.
pub fn welch() -> WelchSettings {
    WelchSettings::for_resolution(DT, ZETA, F_MIN)
}

/// Noise records (u, y) long enough for `averages` Welch frames.
pub fn noise_records(
    p: &ModalPlant,
    averages: usize,
    rms: f64,
    out_noise: f64,
    seed: u64,
) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
    let w = welch();
    let dur = ((averages + 1) * (w.nfft - w.noverlap())) as f64 * DT;
    let u = noise(&noise_settings(dur, rms, seed), None).unwrap().drives;
    let mut y = p.simulate(&u);
    if out_noise > 0.0 {
        add_noise(&mut y, out_noise, seed + 1000);
    }
    (u, y)
}

pub fn identify(p: &ModalPlant, averages: usize, out_noise: f64, seed: u64) -> Frf {
    let (u, y) = noise_records(p, averages, 1e-3, out_noise, seed);
    estimate(&u, &y, DT, &welch()).unwrap()
}

/// Seeded Gaussian signals band-passed to [f_lo, f_hi] with cosine ramps of `ramp_s` at both ends.
pub fn band_noise(ch: usize, n: usize, f_lo: f64, f_hi: f64, rms: f64, ramp_s: f64, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = StdRng::seed_from_u64(seed);
    let nd = Normal::new(0.0, 1.0).unwrap();
    let mut bp = BandPass::new(n, DT, f_lo, f_hi, 0.5);
    let nr = (ramp_s * FS) as usize;
    (0..ch)
        .map(|_| {
            let mut x: Vec<f64> = (0..n).map(|_| nd.sample(&mut rng)).collect();
            bp.apply(&mut x);
            let r = (x.iter().map(|v| v * v).sum::<f64>() / n as f64).sqrt();
            for (i, v) in x.iter_mut().enumerate() {
                let d = i.min(n - 1 - i);
                let w = if d >= nr { 1.0 } else { 0.5 * (1.0 - (std::f64::consts::PI * d as f64 / nr as f64).cos()) };
                *v *= rms / r * w;
            }
            x
        })
        .collect()
}

pub fn history(y: Vec<Vec<f64>>) -> signals::TimeHistory {
    let ch = (0..y.len()).map(|i| signals::ChannelInfo::new(format!("y{}", i + 1), "m/s^2")).collect();
    signals::TimeHistory::new(DT, ch, y).unwrap()
}
