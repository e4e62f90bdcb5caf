//! Whole-record spectral tools: an ideal FFT band mask and FFT resampling (as
//! scipy.signal.resample). They need the whole signal and treat it as one period (even extension
//! for the mask), which is what generating band-limited identification noise, test signals and
//! TWR targets wants. The preprocessing steps (`Steps`) do not use them: those stream (fir.rs,
//! resample.rs).
use rustfft::{num_complex::Complex64, Fft, FftPlanner};
use std::sync::Arc;

/// Zero-phase FFT band-pass for signals of one length; plans are made once and reused for every
/// channel.
pub struct BandPass {
    n: usize,
    fwd: Arc<dyn Fft<f64>>,
    inv: Arc<dyn Fft<f64>>,
    mask: Vec<f64>,
    buf: Vec<Complex64>,
    scratch: Vec<Complex64>,
}

impl BandPass {
    /// Pass band [f_lo, f_hi] in Hz (f_lo = 0: low-pass; f_hi ≥ Nyquist: high-pass), with cosine
    /// transitions of width `edge_hz` outside it; signals of `n` samples at `dt` seconds.
    pub fn new(n: usize, dt: f64, f_lo: f64, f_hi: f64, edge_hz: f64) -> Self {
        let m = 2 * n; // even extension: no jump at the wrap-around
        let mut p = FftPlanner::new();
        let fwd = p.plan_fft_forward(m);
        let inv = p.plan_fft_inverse(m);
        let df = 1.0 / (m as f64 * dt);
        let gain = |f: f64| -> f64 {
            let t = |d: f64| {
                if edge_hz <= 0.0 {
                    if d <= 0.0 {
                        1.0
                    } else {
                        0.0
                    }
                } else if d <= 0.0 {
                    1.0
                } else if d >= edge_hz {
                    0.0
                } else {
                    0.5 * (1.0 + (std::f64::consts::PI * d / edge_hz).cos())
                }
            };
            t(f_lo - f) * t(f - f_hi)
        };
        let mask = (0..m).map(|k| gain(k.min(m - k) as f64 * df)).collect();
        let scratch_len = fwd.get_inplace_scratch_len().max(inv.get_inplace_scratch_len());
        BandPass {
            n,
            fwd,
            inv,
            mask,
            buf: vec![Complex64::default(); m],
            scratch: vec![Complex64::default(); scratch_len],
        }
    }

    /// Filters `x` (length n) in place.
    pub fn apply(&mut self, x: &mut [f64]) {
        assert_eq!(x.len(), self.n, "BandPass planned for another length");
        let n = self.n;
        for (k, b) in self.buf.iter_mut().enumerate() {
            let v = if k < n { x[k] } else { x[2 * n - 1 - k] };
            *b = Complex64::new(v, 0.0);
        }
        self.fwd.process_with_scratch(&mut self.buf, &mut self.scratch);
        for (b, g) in self.buf.iter_mut().zip(&self.mask) {
            *b *= *g;
        }
        self.inv.process_with_scratch(&mut self.buf, &mut self.scratch);
        let s = 1.0 / (2 * n) as f64;
        for (v, b) in x.iter_mut().zip(&self.buf) {
            *v = b.re * s;
        }
    }
}

/// Band-limited resampling of `x` to `m` samples (FFT, as scipy.signal.resample: the spectrum is
/// truncated or zero-padded; an even-length Nyquist bin is split).
pub fn resample(x: &[f64], m: usize) -> Vec<f64> {
    let n = x.len();
    if n == 0 || m == 0 {
        return vec![0.0; m];
    }
    let mut p = FftPlanner::new();
    let mut a: Vec<Complex64> = x.iter().map(|&v| Complex64::new(v, 0.0)).collect();
    p.plan_fft_forward(n).process(&mut a);
    let mut b = vec![Complex64::default(); m];
    let k = n.min(m);
    let nyq = k / 2;
    b[..=nyq.min(m - 1)].copy_from_slice(&a[..=nyq.min(m - 1)]);
    for j in 1..(k + 1) / 2 {
        b[m - j] = a[n - j];
    }
    if k % 2 == 0 {
        if m < n {
            // Down: the kept Nyquist bin gets both halves' content (symmetric).
            b[nyq] = a[nyq] + a[n - nyq];
        } else if m > n {
            b[nyq] = a[nyq] * 0.5;
            b[m - nyq] = a[nyq] * 0.5;
        }
    }
    p.plan_fft_inverse(m).process(&mut b);
    let s = 1.0 / n as f64;
    b.iter().map(|c| c.re * s).collect()
}
