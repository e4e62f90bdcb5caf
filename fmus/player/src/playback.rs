//! Playing a sampled record at arbitrary times: hold or linear interpolation, a start time, repeats.
//! Free of the FMI binding so the rig assembly and tests can evaluate exactly what the FMU outputs.

/// How values between samples are formed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interpolation {
    /// The last sample at or before the time (zero-order hold).
    Hold,
    /// Straight line between the neighbouring samples.
    Linear,
}

impl Interpolation {
    /// The FMU's `interpolation` parameter: 0 hold, 1 linear.
    pub fn from_code(code: i32) -> Option<Interpolation> {
        match code {
            0 => Some(Interpolation::Hold),
            1 => Some(Interpolation::Linear),
            _ => None,
        }
    }
}

/// Where playback stands at a time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Position {
    /// 1-based pass (repetition) being played; `repeats + 1` once every pass has ended.
    pub pass: u64,
    /// Sample at or before the time within the pass.
    pub index: usize,
    /// Fraction of the way to the next sample, in [0, 1).
    pub fraction: f64,
    /// Whether a sample follows `index` (the next sample of the pass, or the first of the next pass).
    pub next: Option<usize>,
}

/// A record of `samples` samples at interval `dt`, played from `start` for `repeats` passes (0: without end).
/// A pass lasts `samples · dt`: the interval after the last sample leads to the next pass's first sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Schedule {
    pub dt: f64,
    pub samples: usize,
    pub start: f64,
    pub repeats: u64,
}

impl Schedule {
    /// Length of one pass [s].
    pub fn pass_length(&self) -> f64 {
        self.samples as f64 * self.dt
    }

    /// Time at which the last pass ends (its last sample is then held); `None` when playback never ends.
    pub fn end(&self) -> Option<f64> {
        (self.repeats > 0).then(|| self.start + self.repeats as f64 * self.pass_length() - self.dt)
    }

    pub fn position(&self, t: f64) -> Position {
        let last = self.samples - 1;
        let tau = t - self.start;
        if tau <= 0.0 {
            return Position { pass: 1, index: 0, fraction: 0.0, next: None };
        }
        // Sample count since the start, snapped to an integer when within rounding of one, so a
        // communication point on a sample instant plays that sample exactly.
        let s = tau / self.dt;
        let r = s.round();
        let s = if (s - r).abs() <= 1e-9 * r.max(1.0) { r } else { s };
        let whole = s.floor();
        let fraction = s - whole;
        let k = whole as u64; // saturates for absurd times; those land past the end
        let n = self.samples as u64;
        let pass = k / n + 1;
        if self.repeats > 0 && (pass > self.repeats || (pass == self.repeats && k % n == n - 1)) {
            // Past the last sample of the last pass: hold it.
            return Position {
                pass: if pass > self.repeats { self.repeats + 1 } else { pass },
                index: last,
                fraction: 0.0,
                next: None,
            };
        }
        let index = (k % n) as usize;
        let next = if index < last { Some(index + 1) } else { Some(0) };
        Position { pass, index, fraction, next }
    }

    /// The value of `record` (one channel) at time `t`.
    pub fn value(&self, record: &[f64], t: f64, how: Interpolation) -> f64 {
        let p = self.position(t);
        match (how, p.next) {
            (Interpolation::Linear, Some(j)) if p.fraction > 0.0 => {
                record[p.index] + p.fraction * (record[j] - record[p.index])
            }
            _ => record[p.index],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sched(repeats: u64) -> Schedule {
        Schedule { dt: 0.1, samples: 4, start: 0.0, repeats }
    }

    #[test]
    fn samples_are_played_exactly_on_their_instants() {
        let rec = [1.0, 2.0, 4.0, 8.0];
        let s = sched(1);
        for (k, &x) in rec.iter().enumerate() {
            // 0.1 * 3 is not 0.3 in binary: the snapping must still pick sample 3.
            let t = (0..k).map(|_| 0.1).sum::<f64>();
            assert_eq!(s.value(&rec, t, Interpolation::Linear), x, "sample {k}");
            assert_eq!(s.value(&rec, t, Interpolation::Hold), x, "sample {k}");
        }
    }

    #[test]
    fn linear_and_hold_between_samples() {
        let rec = [1.0, 2.0, 4.0, 8.0];
        let s = sched(1);
        assert!((s.value(&rec, 0.125, Interpolation::Linear) - 2.5).abs() < 1e-12);
        assert_eq!(s.value(&rec, 0.125, Interpolation::Hold), 2.0);
    }

    #[test]
    fn repeats_wrap_to_the_first_sample_and_the_end_holds() {
        let rec = [1.0, 2.0, 4.0, 8.0];
        let s = sched(2);
        // Between the last sample of pass 1 (t = 0.3) and the first of pass 2 (t = 0.4).
        assert!((s.value(&rec, 0.35, Interpolation::Linear) - 4.5).abs() < 1e-12);
        assert_eq!(s.position(0.45).pass, 2);
        assert!((s.value(&rec, 0.45, Interpolation::Linear) - 1.5).abs() < 1e-12);
        // Pass 2's last sample at 0.7 and everything after it: held.
        assert!((s.end().unwrap() - 0.7).abs() < 1e-12);
        for t in [0.7, 0.75, 10.0, 1e300] {
            assert_eq!(s.value(&rec, t, Interpolation::Linear), 8.0, "t = {t}");
        }
        assert_eq!(s.position(10.0).pass, 3);
    }

    #[test]
    fn endless_playback_keeps_wrapping() {
        let rec = [1.0, 2.0, 4.0, 8.0];
        let s = sched(0);
        assert_eq!(s.end(), None);
        assert_eq!(s.position(40.05).pass, 101);
        assert!((s.value(&rec, 40.05, Interpolation::Linear) - 1.5).abs() < 1e-9);
    }

    #[test]
    fn before_the_start_the_first_sample_is_held() {
        let rec = [1.0, 2.0];
        let s = Schedule { dt: 1.0, samples: 2, start: 5.0, repeats: 1 };
        assert_eq!(s.value(&rec, 0.0, Interpolation::Linear), 1.0);
        assert_eq!(s.value(&rec, 5.5, Interpolation::Linear), 1.5);
    }
}
