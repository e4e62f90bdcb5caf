//! Simulation time as integer nanoseconds (as libcosim): communication points are `start + n·h` exactly, never
//! an accumulated `t += h`. FMUs get `ticks / 1e9` (one correctly rounded division, as `std::chrono` does).

/// A point in simulation time, in nanoseconds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub struct Time(pub i64);

/// A time span, in nanoseconds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub struct Duration(pub i64);

pub(crate) const TICKS_PER_SECOND: i64 = 1_000_000_000;

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TimeError {
    #[error("{what} = {value} s is not a finite time within ±292 years")]
    OutOfRange { what: &'static str, value: f64 },
    #[error("{what} = {value} s is not a whole number of nanoseconds (nearest: {nearest} ns)")]
    NotATick { what: &'static str, value: f64, nearest: i64 },
}

fn ticks(what: &'static str, s: f64) -> Result<i64, TimeError> {
    if !s.is_finite() || s.abs() > 9.2e9 {
        return Err(TimeError::OutOfRange { what, value: s });
    }
    let n = (s * TICKS_PER_SECOND as f64).round() as i64;
    // A decimal such as 1e-4 is not exact in binary; accept it if it is the nearest double to n ns.
    if (n as f64 / TICKS_PER_SECOND as f64 - s).abs() > 1e-15 * s.abs().max(1.0) {
        return Err(TimeError::NotATick { what, value: s, nearest: n });
    }
    Ok(n)
}

impl Time {
    pub fn from_secs(what: &'static str, s: f64) -> Result<Time, TimeError> {
        ticks(what, s).map(Time)
    }
    pub fn secs(self) -> f64 {
        self.0 as f64 / TICKS_PER_SECOND as f64
    }
    pub fn after(self, d: Duration) -> Time {
        Time(self.0 + d.0)
    }
    pub fn since(self, earlier: Time) -> Duration {
        Duration(self.0 - earlier.0)
    }
}

impl Duration {
    pub fn from_secs(what: &'static str, s: f64) -> Result<Duration, TimeError> {
        ticks(what, s).map(Duration)
    }
    pub fn secs(self) -> f64 {
        self.0 as f64 / TICKS_PER_SECOND as f64
    }
    pub fn times(self, n: i64) -> Duration {
        Duration(self.0 * n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn decimal_steps_are_exact_ticks() {
        assert_eq!(Duration::from_secs("h", 1e-4).unwrap(), Duration(100_000));
        assert_eq!(Duration::from_secs("h", 0.1).unwrap().secs(), 0.1);
        assert!(matches!(Duration::from_secs("h", 1.5e-10), Err(TimeError::NotATick { .. })));
        // 10 000 steps of 0.1 land exactly on 1000 s, unlike 10 000 additions of 0.1
        let t = Time(0).after(Duration::from_secs("h", 0.1).unwrap().times(10_000));
        assert_eq!(t.secs(), 1000.0);
    }
}
