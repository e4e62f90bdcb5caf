//! Windows, tapers and small signal helpers shared by the modules.
use std::f64::consts::PI;

/// Periodic Hann window of length n (scipy.signal.get_window("hann", n), the spectral-analysis form).
pub fn hann_periodic(n: usize) -> Vec<f64> {
    (0..n).map(|i| 0.5 - 0.5 * (2.0 * PI * i as f64 / n as f64).cos()).collect()
}

/// Tukey window of length n with cosine tails covering `frac` of the length (0: rectangular, 1: Hann).
pub fn tukey(n: usize, frac: f64) -> Vec<f64> {
    let w = (frac.clamp(0.0, 1.0) * (n as f64 - 1.0) / 2.0).max(0.0);
    (0..n)
        .map(|i| {
            let x = i as f64;
            let d = x.min(n as f64 - 1.0 - x);
            if w <= 0.0 || d >= w {
                1.0
            } else {
                0.5 * (1.0 - (PI * d / w).cos())
            }
        })
        .collect()
}

/// Gain of a band [f_lo, f_hi] with raised-cosine edges of width `edge` outside it (0 beyond).
pub fn band_gain(f: f64, f_lo: f64, f_hi: f64, edge: f64) -> f64 {
    let side = |d: f64| {
        if d <= 0.0 {
            1.0
        } else if edge <= 0.0 || d >= edge {
            0.0
        } else {
            0.5 * (1.0 + (PI * d / edge).cos())
        }
    };
    side(f_lo - f) * side(f - f_hi)
}

/// Ramp weights for a record of n samples: raised cosine from 0 to 1 over `nr` samples at each end.
pub fn ramp(n: usize, nr: usize) -> Vec<f64> {
    let nr = nr.min(n / 2);
    (0..n)
        .map(|i| {
            let d = i.min(n - 1 - i);
            if d >= nr {
                1.0
            } else {
                0.5 * (1.0 - (PI * d as f64 / nr as f64).cos())
            }
        })
        .collect()
}

pub fn rms(x: &[f64]) -> f64 {
    if x.is_empty() {
        return 0.0;
    }
    (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt()
}

pub fn peak(x: &[f64]) -> f64 {
    x.iter().fold(0.0f64, |m, v| m.max(v.abs()))
}

/// Largest |Δx/dt| between consecutive samples.
pub fn peak_rate(x: &[f64], dt: f64) -> f64 {
    x.windows(2).fold(0.0f64, |m, w| m.max((w[1] - w[0]).abs())) / dt
}
