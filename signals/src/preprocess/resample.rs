//! Streaming rational resampling, as scipy.signal.resample_poly(x, up, down) with its defaults
//! (window ("kaiser", 5.0), zero padding): low-pass h = up·firwin(2·10·max(up, down)+1,
//! 1/max(up, down)) and
//!
//! ```text
//! y[m] = Σ_i h[L + m·down − i·up] · x[i],   L = 10·max(up, down),   m < ⌈n·up/down⌉,
//! ```
//!
//! a zero-phase filter centred on the output instant m·down/up (in input samples). Each output
//! depends on a fixed window of inputs, so the stream holds only that window and the result does
//! not depend on the chunking. Zero padding outside the record (scipy's default) makes the first
//! and last ≈ L/up input samples' outputs taper toward zero; the interval ratio must be a ratio
//! of integers up to `MAX_FACTOR`.
use super::fir::firwin;

/// Largest up or down factor accepted (the filter grows as 20·max(up, down)).
pub const MAX_FACTOR: u64 = 1000;

/// up/down with up/down = dt_in/dt_out to 1e-9 (smallest denominators first).
pub fn ratio(dt_in: f64, dt_out: f64) -> Result<(u64, u64), String> {
    if !(dt_out > 0.0 && dt_out.is_finite()) {
        return Err(format!("resample interval {dt_out} s is not positive"));
    }
    let r = dt_in / dt_out;
    for down in 1..=MAX_FACTOR {
        let up = (r * down as f64).round();
        if up >= 1.0 && up <= MAX_FACTOR as f64 && ((up / down as f64) / r - 1.0).abs() < 1e-9 {
            return Ok((up as u64, down));
        }
    }
    Err(format!(
        "resample: dt {dt_in} s → {dt_out} s is not a ratio of integers up to {MAX_FACTOR} (up/down within 1e-9)"
    ))
}

pub(crate) struct ResampleStage {
    up: u64,
    down: u64,
    half: u64,
    h: Vec<f64>,
    /// Per channel: input samples from absolute index `base`.
    buf: Vec<Vec<f64>>,
    base: u64,
    seen: u64,
    next: u64,
}

impl ResampleStage {
    pub(crate) fn new(up: u64, down: u64, nch: usize) -> Self {
        let mr = up.max(down);
        let half = 10 * mr;
        let mut h = firwin((2 * half + 1) as usize, &[(0.0, 1.0 / mr as f64)], 5.0);
        h.iter_mut().for_each(|v| *v *= up as f64);
        ResampleStage { up, down, half, h, buf: vec![Vec::new(); nch], base: 0, seen: 0, next: 0 }
    }

    /// Outputs while their inputs are here; at the end (`last`) every output m < `until`, with
    /// the inputs beyond the record zero.
    fn run(&mut self, last: bool, until: u64, out: &mut [Vec<f64>]) {
        let (up, down, half) = (self.up, self.down, self.half);
        while self.next < until {
            let t = self.next * down + half;
            let i_hi = t / up;
            if i_hi >= self.seen && !last {
                break;
            }
            let i_lo = if t >= 2 * half { (t - 2 * half).div_ceil(up) } else { 0 };
            let hi = i_hi.min(self.seen.saturating_sub(1));
            for (o, b) in out.iter_mut().zip(&self.buf) {
                let mut s = 0.0;
                if self.seen > 0 {
                    let mut i = i_lo;
                    while i <= hi {
                        s += self.h[(t - i * up) as usize] * b[(i - self.base) as usize];
                        i += 1;
                    }
                }
                o.push(s);
            }
            self.next += 1;
            // Inputs before the next output's window are done with.
            let t2 = self.next * down + half;
            let lo2 = if t2 >= 2 * half { (t2 - 2 * half).div_ceil(up) } else { 0 };
            let drop = lo2.min(self.seen).saturating_sub(self.base);
            if drop as usize > 4096 {
                for b in self.buf.iter_mut() {
                    b.drain(..drop as usize);
                }
                self.base += drop;
            }
        }
    }

    pub(crate) fn push(&mut self, x: &[Vec<f64>], out: &mut [Vec<f64>]) {
        for (b, v) in self.buf.iter_mut().zip(x) {
            b.extend_from_slice(v);
        }
        self.seen += x.first().map_or(0, Vec::len) as u64;
        self.run(false, u64::MAX, out);
    }

    pub(crate) fn finish(&mut self, out: &mut [Vec<f64>]) {
        let n_out = (self.seen * self.up).div_ceil(self.down);
        self.run(true, n_out, out);
    }
}
