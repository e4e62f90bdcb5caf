//! Welch power spectral density of one channel, with scipy.signal.welch's defaults and scaling
//! (periodic Hann window, 50 % overlap, constant detrend per frame, one-sided density in unit²/Hz),
//! for the PSD overlays of `railrig compare` and the report.
use rustfft::{num_complex::Complex64, FftPlanner};

/// A one-sided PSD: `psd[k]` [unit²/Hz] at `k · df` [Hz].
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Psd {
    pub(crate) df: f64,
    pub(crate) psd: Vec<f64>,
    /// Frames averaged.
    pub(crate) frames: usize,
}

impl Psd {
    pub(crate) fn freqs(&self) -> Vec<f64> {
        (0..self.psd.len()).map(|k| k as f64 * self.df).collect()
    }
    #[cfg(test)]
    /// ∫ PSD df over [f_lo, f_hi] [unit²] (rectangle rule on the lines inside): the variance in
    /// the band.
    pub(crate) fn band_power(&self, f_lo: f64, f_hi: f64) -> f64 {
        self.psd
            .iter()
            .enumerate()
            .filter(|(k, _)| (f_lo..=f_hi).contains(&(*k as f64 * self.df)))
            .map(|(_, p)| p * self.df)
            .sum()
    }
}

/// The frame length for a record of `len` samples: the power of two closest to `len / 8` (about
/// 15 averages at 50 % overlap), at most `max_nfft`, at least 16 (or the record, if shorter).
pub(crate) fn frame_for(len: usize, max_nfft: usize) -> usize {
    let want = (len / 8).max(16).min(max_nfft.max(16));
    let p = want.next_power_of_two();
    let p = if p > want && p / 2 >= 16 && (p - want) > (want - p / 2) { p / 2 } else { p };
    p.min(len.max(1))
}

/// Welch PSD of `x` sampled every `dt` seconds with frames of `nfft` samples. Frames holding a
/// non-finite sample are skipped. Errors when `nfft` < 2 or longer than the record, or when every
/// frame is skipped.
pub(crate) fn welch(x: &[f64], dt: f64, nfft: usize) -> Result<Psd, String> {
    if nfft < 2 || nfft > x.len() {
        return Err(format!("PSD frame of {nfft} samples for a record of {}", x.len()));
    }
    if !(dt > 0.0 && dt.is_finite()) {
        return Err(format!("sample interval {dt} s is not positive"));
    }
    let w: Vec<f64> =
        (0..nfft).map(|i| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * i as f64 / nfft as f64).cos()).collect();
    let s2: f64 = w.iter().map(|v| v * v).sum();
    let step = nfft - nfft / 2;
    let fft = FftPlanner::new().plan_fft_forward(nfft);
    let mut buf = vec![Complex64::default(); nfft];
    let nl = nfft / 2 + 1;
    let mut acc = vec![0.0; nl];
    let mut frames = 0;
    let mut start = 0;
    while start + nfft <= x.len() {
        let seg = &x[start..start + nfft];
        start += step;
        if seg.iter().any(|v| !v.is_finite()) {
            continue;
        }
        let mean = seg.iter().sum::<f64>() / nfft as f64;
        for ((b, v), wi) in buf.iter_mut().zip(seg).zip(&w) {
            *b = Complex64::new((v - mean) * wi, 0.0);
        }
        fft.process(&mut buf);
        for (a, b) in acc.iter_mut().zip(&buf) {
            *a += b.norm_sqr();
        }
        frames += 1;
    }
    if frames == 0 {
        return Err("no PSD frame without NaN or infinite samples".into());
    }
    let scale = dt / (s2 * frames as f64);
    let mut psd: Vec<f64> = acc.iter().map(|a| a * scale).collect();
    // One-sided: the inner lines carry the negative frequencies too (not DC, not an even Nyquist).
    let inner_end = if nfft % 2 == 0 { nl - 1 } else { nl };
    for p in &mut psd[1..inner_end] {
        *p *= 2.0;
    }
    Ok(Psd { df: 1.0 / (nfft as f64 * dt), psd, frames })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sine_puts_its_variance_at_its_frequency() {
        // 5 Hz, amplitude 2 at 200 Hz: variance 2, all of it within a few lines of 5 Hz.
        let dt = 1.0 / 200.0;
        let x: Vec<f64> =
            (0..40_000).map(|i| 2.0 * (2.0 * std::f64::consts::PI * 5.0 * i as f64 * dt).sin() + 0.7).collect();
        let p = welch(&x, dt, 1024).unwrap();
        assert!((p.df - 200.0 / 1024.0).abs() < 1e-12);
        let near = p.band_power(4.0, 6.0);
        // Hann's equivalent noise bandwidth is 1.5 lines: the rectangle sum recovers the variance.
        assert!((near - 2.0).abs() < 2e-3, "{near}");
        assert!(p.band_power(10.0, 100.0) < 1e-6);
        // The offset 0.7 is removed per frame: a constant has no power at all.
        let c = welch(&vec![0.7; 4096], dt, 1024).unwrap();
        assert!(c.psd.iter().all(|v| *v < 1e-24), "{:?}", &c.psd[..3]);
    }

    #[test]
    fn frames_and_errors() {
        assert_eq!(frame_for(600_000, 8192), 8192);
        assert_eq!(frame_for(1000, 8192), 128);
        assert!(welch(&[1.0; 10], 0.01, 16).is_err());
        let mut x = vec![0.0; 64];
        x[3] = f64::NAN;
        assert!(welch(&x, 0.01, 64).is_err());
    }
}
