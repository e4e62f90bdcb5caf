//! Anti-alias decimation of responses recorded at the master's step to the drive's sample interval.
//!
//! A rig stepped at `h` and driven at `dt = down·h` has response content far above the drive band (rim
//! and bar impacts); taking every `down`-th master sample folds it into the control band. The filter is
//! the one of `signals`' resampler (`scipy.signal.resample_poly(x, 1, down)`: the Kaiser-windowed
//! (β = 5) low-pass `firwin(20·down + 1, 1/down)`, cut-off at the new Nyquist frequency, zero phase),
//! but the record is extended by its first and last sample instead of zeros (scipy's
//! `padtype="edge"`), so a channel with a static offset (a stress under dead weight) does not taper at
//! the ends. Output `m` is centred on input `m·down`: with inputs at `t_j = t_0 + j·h`, output `m` is
//! the response at `t_0 + m·dt`, the instant of drive sample `m`. Streaming: only the filter's window
//! of inputs is kept, so a long noise run at the master step costs no record-sized buffer.
use signals::preprocess::firwin;

/// Streaming decimator over a fixed number of channels (one sample per channel per [`Decimator::push`]).
pub struct Decimator {
    down: usize,
    half: usize,
    taps: Vec<f64>,
    /// Per channel: inputs from absolute index `base − half` (the left edge extension included).
    buf: Vec<Vec<f64>>,
    base: usize,
    seen: usize,
    next: usize,
    out: Vec<Vec<f64>>,
}

impl Decimator {
    /// `down` ≥ 1 input samples per output sample, `channels` channels. `down = 1` passes samples through.
    pub fn new(down: usize, channels: usize) -> Decimator {
        let down = down.max(1);
        let half = if down == 1 { 0 } else { 10 * down };
        let taps = if down == 1 { vec![1.0] } else { firwin(2 * half + 1, &[(0.0, 1.0 / down as f64)], 5.0) };
        Decimator {
            down,
            half,
            taps,
            buf: vec![Vec::new(); channels],
            base: 0,
            seen: 0,
            next: 0,
            out: vec![Vec::new(); channels],
        }
    }

    pub fn factor(&self) -> usize {
        self.down
    }

    /// Gain of the filter at `f` [Hz] for inputs at interval `h` [s] (1 in the pass band).
    pub fn gain(&self, h: f64, f: f64) -> f64 {
        signals::preprocess::band_gain(&self.taps, h, f)
    }

    /// One input sample per channel.
    pub fn push(&mut self, x: &[f64]) {
        if self.seen == 0 {
            for (b, &v) in self.buf.iter_mut().zip(x) {
                b.extend(std::iter::repeat_n(v, self.half));
            }
        }
        for (b, &v) in self.buf.iter_mut().zip(x) {
            b.push(v);
        }
        self.seen += 1;
        // output m needs inputs up to m·down + half
        while self.next * self.down + self.half < self.seen {
            self.emit();
        }
    }

    /// Output `self.next` from the buffered window (every input it needs is there).
    fn emit(&mut self) {
        let centre = self.next * self.down;
        // buffer index of input (centre − half) is centre − half + half − base = centre − base
        let start = centre - self.base;
        for (o, b) in self.out.iter_mut().zip(&self.buf) {
            let w = &b[start..start + self.taps.len()];
            o.push(w.iter().zip(&self.taps).map(|(a, c)| a * c).sum());
        }
        self.next += 1;
        let keep_from = self.next * self.down;
        if keep_from - self.base > 8192 {
            let drop = keep_from - self.base;
            for b in &mut self.buf {
                b.drain(..drop);
            }
            self.base += drop;
        }
    }

    /// The decimated record: `⌈n/down⌉` samples per channel for `n` inputs, the last inputs extended by the
    /// final sample. Resets the decimator.
    pub fn finish(&mut self) -> Vec<Vec<f64>> {
        if self.seen > 0 {
            let n_out = self.seen.div_ceil(self.down);
            let pad = (n_out - 1) * self.down + self.half + 1 - self.seen.min((n_out - 1) * self.down + self.half + 1);
            for b in &mut self.buf {
                let last = *b.last().expect("seen > 0");
                b.extend(std::iter::repeat_n(last, pad));
            }
            while self.next < n_out {
                self.emit();
            }
        }
        let out = std::mem::replace(&mut self.out, vec![Vec::new(); self.buf.len()]);
        self.buf.iter_mut().for_each(Vec::clear);
        (self.base, self.seen, self.next) = (0, 0, 0);
        out
    }
}

/// Decimates whole records `[channel][sample]` by `down` (see the module docs).
pub fn decimate(x: &[Vec<f64>], down: usize) -> Vec<Vec<f64>> {
    let mut d = Decimator::new(down, x.len());
    let n = x.first().map_or(0, Vec::len);
    let mut s = vec![0.0; x.len()];
    for i in 0..n {
        for (v, c) in s.iter_mut().zip(x) {
            *v = c[i];
        }
        d.push(&s);
    }
    d.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// scipy.signal.resample_poly(x, 1, down) written out (zero padding), for the interior comparison.
    fn resample_poly_zero(x: &[f64], down: usize) -> Vec<f64> {
        let half = 10 * down;
        let h = firwin(2 * half + 1, &[(0.0, 1.0 / down as f64)], 5.0);
        (0..x.len().div_ceil(down))
            .map(|m| {
                let c = (m * down) as isize;
                (0..h.len())
                    .map(|j| {
                        let i = c - half as isize + j as isize;
                        if i >= 0 && (i as usize) < x.len() {
                            h[j] * x[i as usize]
                        } else {
                            0.0
                        }
                    })
                    .sum()
            })
            .collect()
    }

    #[test]
    fn interior_is_resample_poly_and_edges_hold_constants() {
        let n: usize = 5003;
        let x: Vec<f64> = (0..n).map(|i| 3.0 + (i as f64 * 0.013).sin() + 0.4 * (i as f64 * 2.1).cos()).collect();
        for down in [1usize, 2, 7, 16] {
            let y = &decimate(&[x.clone()], down)[0];
            let r = resample_poly_zero(&x, down);
            assert_eq!(y.len(), n.div_ceil(down));
            let half = 10 * down;
            for m in 0..y.len() {
                let c = m * down;
                if c >= half && c + half < n {
                    assert!((y[m] - r[m]).abs() < 1e-12, "down {down} m {m}: {} vs {}", y[m], r[m]);
                }
            }
        }
        let c = decimate(&[vec![2.5; 1000]], 16);
        assert!(c[0].iter().all(|v| (v - 2.5).abs() < 1e-12 * 2.5 + 1e-12));
    }

    #[test]
    fn passes_the_band_and_stops_aliases() {
        // 16 × 0.125 ms = 2 ms: a 30 Hz line passes, a 900 Hz line (which would fold to 100 Hz) is gone
        let (h, down, n) = (1.25e-4, 16usize, 160_000);
        let tone = |f: f64| (0..n).map(|i| (std::f64::consts::TAU * f * i as f64 * h).sin()).collect::<Vec<f64>>();
        let d = Decimator::new(down, 1);
        // Kaiser β = 5 ripple ≈ 3e-3 in the pass band (1.0012 at 30 Hz), 6e-5 at 900 Hz
        for f in [0.5, 5.0, 30.0, 100.0, 200.0] {
            assert!((d.gain(h, f) - 1.0).abs() < 3e-3, "{f} Hz: {}", d.gain(h, f));
        }
        assert!(d.gain(h, 900.0) < 1e-4);
        let y = &decimate(&[tone(30.0)], down)[0];
        let want = tone(30.0).into_iter().step_by(down).collect::<Vec<f64>>();
        let mid = &y[500..y.len() - 500];
        let err = mid.iter().zip(&want[500..]).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(err < 2e-3, "30 Hz through the filter: {err}");
        let y = &decimate(&[tone(900.0)], down)[0];
        assert!(y[500..y.len() - 500].iter().all(|v| v.abs() < 3e-3));
    }
}
