//! Zero-phase band-pass as a linear-phase FIR: Kaiser-window design (as scipy.signal.kaiserord +
//! firwin) applied by FFT overlap-save with the group delay removed, so y[i] = Σ h[M+m]·x[i+m]
//! (m = −M..M, h symmetric): exactly zero phase, and the result of a sample depends only on the
//! 2M+1 samples around it — never on how the record is chunked.
//!
//! Ends: the record is extended by M samples mirrored about each end with the end sample repeated
//! (numpy `pad(mode="symmetric")`), like the even extension of the whole-record FFT filter, so a
//! constant or slow signal passes the ends without a step.
use rustfft::{num_complex::Complex64, Fft, FftPlanner};
use std::sync::Arc;

/// Stop-band attenuation and pass-band ripple guaranteed: δ = 10^(−A/20) = 1e-4, so a pass-band
/// cycle's range is kept to 1e-4 (its damage to 5e-4 at slope 5).
pub const ATTENUATION_DB: f64 = 80.0;
/// What kaiserord is asked for: Kaiser's length formula is empirical and falls short by up to
/// ≈ 5 dB at these lengths (measured 75.2 dB for an 80 dB request), so the design asks 6 dB more
/// and the guarantee above is tested on the designed taps (8 % more taps).
pub const DESIGN_DB: f64 = 86.0;
/// Longest filter accepted (a transition of 0.0015 % of the sample rate); longer is refused.
pub const MAX_TAPS: usize = 1 << 20;

/// scipy.signal.kaiser_beta.
pub fn kaiser_beta(a: f64) -> f64 {
    if a > 50.0 {
        0.1102 * (a - 8.7)
    } else if a > 21.0 {
        0.5842 * (a - 21.0).powf(0.4) + 0.07886 * (a - 21.0)
    } else {
        0.0
    }
}

/// Modified Bessel function I0 by its power series (terms fall below 1e-17 of the sum for the
/// β ≤ 20 used here).
fn bessel_i0(x: f64) -> f64 {
    let (mut sum, mut term, q) = (1.0, 1.0, 0.25 * x * x);
    let mut k = 1.0;
    while term > 1e-17 * sum {
        term *= q / (k * k);
        sum += term;
        k += 1.0;
    }
    sum
}

fn sinc(x: f64) -> f64 {
    if x == 0.0 {
        1.0
    } else {
        let p = std::f64::consts::PI * x;
        p.sin() / p
    }
}

/// The taps of the band-pass with pass band [lo, hi] Hz and transitions of `edge` Hz outside it,
/// at sample interval `dt`: cutoffs (−6 dB) at lo − edge/2 and hi + edge/2, taps and β from
/// scipy.signal.kaiserord(DESIGN_DB, edge / Nyquist) made odd (type I: also a high-pass),
/// gain 1 at the centre of the pass band (firwin's `scale=True`). `None` = no filter is needed
/// (the band covers 0 to Nyquist).
pub fn design(dt: f64, lo: f64, hi: f64, edge: f64) -> Result<Option<(Vec<f64>, f64)>, String> {
    if !(lo >= 0.0 && hi > lo && lo.is_finite() && edge > 0.0 && edge.is_finite()) {
        return Err(format!("band-pass [{lo}, {hi}] Hz with edge {edge} Hz: need 0 ≤ lo < hi and edge > 0"));
    }
    let nyq = 0.5 / dt;
    let (f1, f2) = ((lo - 0.5 * edge) / nyq, (hi + 0.5 * edge) / nyq);
    let (low_stop, high_stop) = (f1 > 0.0, f2 < 1.0);
    if !low_stop && !high_stop {
        return Ok(None);
    }
    let width = edge / nyq;
    let taps = ((DESIGN_DB - 7.95) / 2.285 / (std::f64::consts::PI * width) + 1.0).ceil();
    if !(taps <= MAX_TAPS as f64) {
        return Err(format!(
            "band-pass edge {edge} Hz at {} Hz sampling needs {taps} taps (more than {MAX_TAPS}); widen the edge",
            1.0 / dt
        ));
    }
    let mut l = taps as usize;
    if l % 2 == 0 {
        l += 1;
    }
    let beta = kaiser_beta(DESIGN_DB);
    let bands: Vec<(f64, f64)> = match (low_stop, high_stop) {
        (true, true) => vec![(f1, f2)],
        (false, true) => vec![(0.0, f2)],
        (true, false) => vec![(f1, 1.0)],
        (false, false) => unreachable!("handled above"),
    };
    let h = firwin(l, &bands, beta);
    Ok(Some((h, beta)))
}

/// scipy.signal.firwin(l, cutoffs, window=("kaiser", beta), scale=True) for pass bands given as
/// (left, right) pairs relative to Nyquist: the windowed ideal response, scaled to gain 1 at the
/// centre of the first band (at 0 for a low-pass, at Nyquist for a high-pass).
pub fn firwin(l: usize, bands: &[(f64, f64)], beta: f64) -> Vec<f64> {
    let alpha = 0.5 * (l - 1) as f64;
    let i0b = bessel_i0(beta);
    let mut h: Vec<f64> = (0..l)
        .map(|n| {
            let m = n as f64 - alpha;
            let ideal: f64 = bands.iter().map(|&(a, b)| b * sinc(b * m) - a * sinc(a * m)).sum();
            let r = if alpha > 0.0 { m / alpha } else { 0.0 };
            ideal * bessel_i0(beta * (1.0 - r * r).max(0.0).sqrt()) / i0b
        })
        .collect();
    let (a, b) = bands[0];
    let fs = if a == 0.0 {
        0.0
    } else if b == 1.0 {
        1.0
    } else {
        0.5 * (a + b)
    };
    let s: f64 = h.iter().enumerate().map(|(n, v)| v * (std::f64::consts::PI * (n as f64 - alpha) * fs).cos()).sum();
    h.iter_mut().for_each(|v| *v /= s);
    h
}

/// |H(f)| of symmetric taps at frequency f [Hz] (zero-phase amplitude response).
pub fn gain(h: &[f64], dt: f64, f: f64) -> f64 {
    let alpha = 0.5 * (h.len() - 1) as f64;
    let w = std::f64::consts::TAU * f * dt;
    h.iter().enumerate().map(|(n, v)| v * (w * (n as f64 - alpha)).cos()).sum::<f64>().abs()
}

/// One pair of channels in one complex FFT (x1 + i·x2: the taps are real, so the real and
/// imaginary parts of the result are the two filtered channels, no unpacking).
struct Lane {
    buf: Vec<Complex64>,
    scratch: Vec<Complex64>,
}

/// The streaming filter over all channels of a record.
pub(crate) struct FirStage {
    m: usize,
    l: usize,
    n: usize,
    spec: Arc<Vec<Complex64>>,
    fwd: Arc<dyn Fft<f64>>,
    inv: Arc<dyn Fft<f64>>,
    lanes: Vec<Lane>,
    /// Extended samples from the current block start, per channel.
    ext: Vec<Vec<f64>>,
    /// Input samples seen.
    seen: u64,
    /// Output samples handed out.
    emitted: u64,
    /// Output ranges wanted (BlockSource::want_only); blocks outside them are zeros, not filtered.
    want: Option<Vec<(u64, u64)>>,
    wi: usize,
}

impl FirStage {
    pub(crate) fn new(h: &[f64], nch: usize) -> Self {
        let l = h.len();
        let n = (4 * l).next_power_of_two().max(4096);
        let mut p = FftPlanner::new();
        let (fwd, inv) = (p.plan_fft_forward(n), p.plan_fft_inverse(n));
        let mut spec: Vec<Complex64> = (0..n).map(|k| Complex64::new(if k < l { h[k] } else { 0.0 }, 0.0)).collect();
        fwd.process(&mut spec);
        let s = 1.0 / n as f64;
        spec.iter_mut().for_each(|c| *c *= s);
        let scratch = fwd.get_inplace_scratch_len().max(inv.get_inplace_scratch_len());
        let lanes = (0..nch.div_ceil(2))
            .map(|_| Lane { buf: vec![Complex64::default(); n], scratch: vec![Complex64::default(); scratch] })
            .collect();
        FirStage {
            m: (l - 1) / 2,
            l,
            n,
            spec: Arc::new(spec),
            fwd,
            inv,
            lanes,
            ext: vec![Vec::with_capacity(2 * n); nch],
            seen: 0,
            emitted: 0,
            want: None,
            wi: 0,
        }
    }

    /// Only the outputs in `ranges` (sorted, disjoint) will be used: FFT blocks with none of
    /// them give zeros. The others are computed as without the hint, so those samples keep
    /// their bits.
    pub(crate) fn want_only(&mut self, ranges: Vec<(u64, u64)>) {
        self.want = Some(ranges);
        self.wi = 0;
    }

    /// Does the output [lo, hi) hold a wanted sample? (Called with increasing lo.)
    fn wanted(&mut self, lo: u64, hi: u64) -> bool {
        let Some(w) = &self.want else { return true };
        while self.wi < w.len() && w[self.wi].1 <= lo {
            self.wi += 1;
        }
        self.wi < w.len() && w[self.wi].0 < hi
    }

    /// Filters every full FFT block in `ext` (at the end also the last partial one), appending
    /// the outputs. One parallel call per push: each lane (channel pair) runs all its blocks.
    fn run_blocks(&mut self, out: &mut [Vec<f64>], last: bool) {
        let (n, l) = (self.n, self.l);
        let b = n - l + 1;
        let have = self.ext[0].len();
        // Block starts, output counts and whether they are wanted: full blocks, then at the
        // end the partial one.
        let mut blocks: Vec<(usize, usize, bool)> = Vec::new();
        let mut off = 0;
        while have - off >= n {
            let w = self.wanted(self.emitted, self.emitted + b as u64);
            blocks.push((off, b, w));
            self.emitted += b as u64;
            off += b;
        }
        if last && have - off >= l {
            let k = have - off - l + 1;
            let w = self.wanted(self.emitted, self.emitted + k as u64);
            blocks.push((off, k, w));
            self.emitted += k as u64;
            off = have;
        }
        if blocks.is_empty() {
            return;
        }
        let (fwd, inv, spec) = (&self.fwd, &self.inv, &self.spec);
        let ext = &self.ext;
        let nch = ext.len();
        let mut work: Vec<(usize, &mut Lane, &mut [Vec<f64>])> =
            self.lanes.iter_mut().zip(out.chunks_mut(2)).enumerate().map(|(p, (lane, o))| (p, lane, o)).collect();
        let blocks = &blocks;
        crate::compress::par_each(&mut work, |(p, lane, o)| {
            for &(start, k, wanted) in blocks {
                if !wanted {
                    o.iter_mut().for_each(|v| v.resize(v.len() + k, 0.0));
                    continue;
                }
                let x1 = &ext[2 * *p][start..];
                let x2 = if 2 * *p + 1 < nch { Some(&ext[2 * *p + 1][start..]) } else { None };
                let m = x1.len().min(n);
                match x2 {
                    Some(x2) => {
                        for ((z, &a), &b) in lane.buf[..m].iter_mut().zip(&x1[..m]).zip(&x2[..m]) {
                            *z = Complex64::new(a, b);
                        }
                    }
                    None => {
                        for (z, &a) in lane.buf[..m].iter_mut().zip(&x1[..m]) {
                            *z = Complex64::new(a, 0.0);
                        }
                    }
                }
                lane.buf[m..].iter_mut().for_each(|z| *z = Complex64::default());
                fwd.process_with_scratch(&mut lane.buf, &mut lane.scratch);
                lane.buf.iter_mut().zip(spec.iter()).for_each(|(z, s)| *z *= *s);
                inv.process_with_scratch(&mut lane.buf, &mut lane.scratch);
                let valid = &lane.buf[l - 1..l - 1 + k];
                o[0].extend(valid.iter().map(|z| z.re));
                if let Some(o1) = o.get_mut(1) {
                    o1.extend(valid.iter().map(|z| z.im));
                }
            }
        });
        // Drop what no later block needs.
        for e in self.ext.iter_mut() {
            e.drain(..off);
        }
    }

    pub(crate) fn push(&mut self, x: &[Vec<f64>], out: &mut [Vec<f64>]) -> Result<(), String> {
        let m = self.m as u64;
        for (c, (e, v)) in self.ext.iter_mut().zip(x).enumerate() {
            if let Some(i) = (!super::all_finite(v)).then(|| v.iter().position(|s| !s.is_finite())).flatten() {
                return Err(format!(
                    "channel {}: sample {} is not finite (NaN or infinite) at the band-pass: enable invalid-stretch removal",
                    c + 1,
                    self.seen + i as u64
                ));
            }
            // The front extension x[M−1], …, x[0] goes in once the first M samples are here.
            if self.seen < m {
                let need = (m - self.seen) as usize;
                e.extend_from_slice(v);
                if v.len() >= need {
                    let head: Vec<f64> = e[..self.m].iter().rev().copied().collect();
                    e.splice(0..0, head);
                }
            } else {
                e.extend_from_slice(v);
            }
        }
        self.seen += x.first().map_or(0, Vec::len) as u64;
        if self.seen >= m {
            self.run_blocks(out, false);
        }
        Ok(())
    }

    pub(crate) fn finish(&mut self, out: &mut [Vec<f64>]) -> Result<(), String> {
        if self.seen == 0 {
            return Ok(());
        }
        if self.seen < self.m as u64 + 1 {
            return Err(format!(
                "the record ({} samples) is shorter than the band-pass filter's half length + 1 ({}; {} taps): widen the band's edge",
                self.seen,
                self.m + 1,
                self.l
            ));
        }
        for e in self.ext.iter_mut() {
            let len = e.len();
            let tail: Vec<f64> = e[len - self.m..].iter().rev().copied().collect();
            e.extend_from_slice(&tail);
        }
        self.run_blocks(out, true);
        Ok(())
    }
}
