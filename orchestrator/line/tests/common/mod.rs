#![allow(dead_code)]
//! Shared test helpers: Welch PSD, band-passed RMS, one vehicle per test binary.
use rustfft::{num_complex::Complex64, FftPlanner};

/// One-sided Welch PSD of x sampled at spacing d (Hann window, 50 % overlap): (frequencies [1/unit],
/// PSD [x²·unit], averages).
pub fn welch(x: &[f64], d: f64, seg: usize) -> (Vec<f64>, Vec<f64>, usize) {
    let w: Vec<f64> =
        (0..seg).map(|i| 0.5 * (1.0 - (2.0 * std::f64::consts::PI * i as f64 / seg as f64).cos())).collect();
    let u: f64 = w.iter().map(|v| v * v).sum();
    let fft = FftPlanner::new().plan_fft_forward(seg);
    let mut acc = vec![0.0; seg / 2 + 1];
    let mut n = 0;
    let mut start = 0;
    let mut buf = vec![Complex64::new(0.0, 0.0); seg];
    while start + seg <= x.len() {
        let mean = x[start..start + seg].iter().sum::<f64>() / seg as f64;
        for i in 0..seg {
            buf[i] = Complex64::new((x[start + i] - mean) * w[i], 0.0);
        }
        fft.process(&mut buf);
        for k in 0..=seg / 2 {
            let s = if k == 0 || k == seg / 2 { 1.0 } else { 2.0 };
            acc[k] += s * buf[k].norm_sqr() * d / u;
        }
        n += 1;
        start += seg / 2;
    }
    let f = (0..=seg / 2).map(|k| k as f64 / (seg as f64 * d)).collect();
    (f, acc.iter().map(|a| a / n as f64).collect(), n)
}

/// RMS of x after a zero-phase 0.5–30 Hz band-pass (0.5 Hz cosine edges) with the mean removed.
pub fn band_rms(x: &[f64], dt: f64, lo: f64, hi: f64) -> f64 {
    let mut y = x.to_vec();
    let m = y.iter().sum::<f64>() / y.len() as f64;
    y.iter_mut().for_each(|v| *v -= m);
    signals::preprocess::BandPass::new(y.len(), dt, lo, hi, 0.5).apply(&mut y);
    (y.iter().map(|v| v * v).sum::<f64>() / y.len() as f64).sqrt()
}

/// Generates `seconds` of line data in memory.
pub fn record(s: &line::LineSettings, seconds: f64) -> (Vec<String>, Vec<Vec<f64>>, line::Summary) {
    let n = (seconds / s.dt).round() as u64 + 1;
    let mut names = Vec::new();
    let mut data: Vec<Vec<f64>> = Vec::new();
    let mut sink = |ch: &[signals::ChannelInfo], b: &[&[f64]]| {
        if data.is_empty() {
            names = ch.iter().map(|c| c.name.clone()).collect();
            data = vec![Vec::new(); b.len()];
        }
        for (d, x) in data.iter_mut().zip(b) {
            d.extend_from_slice(x);
        }
        Ok(())
    };
    let sum = line::generate(s, n, &mut sink, &mut |_| {}).expect("generate");
    (names, data, sum)
}

pub fn channel<'a>(names: &[String], data: &'a [Vec<f64>], name: &str) -> &'a [f64] {
    &data[names.iter().position(|n| n == name).unwrap_or_else(|| panic!("no channel {name}"))]
}
