//! Coupler force FC [N] (draft > 0) of a car in a freight train: a running-resistance draft that grows with
//! speed and follows the grade of the trailing load, plus Poisson-distributed train-dynamics events (slack
//! run-in/run-out, braking, traction surges) as raised-cosine pulses of log-uniform amplitude.
use crate::rng::Rng;
use serde::{Deserialize, Serialize};

/// `[line.coupler]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CouplerSettings {
    /// Draft from the trailing cars' running resistance: base [N] + coefficient [N/(m/s)²]·V².
    pub resistance_n: f64,
    pub resistance_v2_n: f64,
    /// Trailing load [kg] on a grade drawn per section: grade range [‰] and mean section length [m].
    pub trailing_mass_kg: f64,
    pub grade_permille: f64,
    pub grade_section_m: f64,
    /// Events: rate [1/h], share that are buff (compressive), amplitude range [N] (log-uniform), duration
    /// range [s] (uniform).
    pub events_per_hour: f64,
    pub buff_share: f64,
    pub amplitude_n: [f64; 2],
    pub duration_s: [f64; 2],
}

impl Default for CouplerSettings {
    fn default() -> Self {
        CouplerSettings {
            resistance_n: 40e3,
            resistance_v2_n: 40.0,
            trailing_mass_kg: 2.0e6,
            grade_permille: 4.0,
            grade_section_m: 3000.0,
            events_per_hour: 30.0,
            buff_share: 0.5,
            amplitude_n: [100e3, 1.0e6],
            duration_s: [0.5, 6.0],
        }
    }
}

impl CouplerSettings {
    pub fn check(&self) -> Result<(), String> {
        let ok = |v: f64| v.is_finite() && v >= 0.0;
        if ![self.resistance_n, self.resistance_v2_n, self.trailing_mass_kg, self.grade_permille, self.events_per_hour]
            .into_iter()
            .all(ok)
        {
            return Err("coupler: resistance, mass, grade and event rate must be finite and >= 0".into());
        }
        if !(self.grade_section_m > 0.0 && (0.0..=1.0).contains(&self.buff_share)) {
            return Err("coupler: grade_section_m must be > 0 and buff_share in [0, 1]".into());
        }
        let r = |a: [f64; 2]| a[0] > 0.0 && a[1] >= a[0] && a[1].is_finite();
        if !(r(self.amplitude_n) && r(self.duration_s)) {
            return Err("coupler: amplitude_n and duration_s must be [lo, hi] with 0 < lo <= hi".into());
        }
        Ok(())
    }
}

const KEY_COUPLER: u64 = 5;

#[derive(Clone, Copy, Debug)]
struct Pulse {
    t0: f64,
    dur: f64,
    amp: f64,
}

/// Coupler force generator; call `at` with non-decreasing time and distance.
pub struct Coupler {
    s: CouplerSettings,
    rng: Rng,
    grade: (f64, f64, f64),
    grade_start: f64,
    next_t: f64,
    live: Vec<Pulse>,
    pub events: u64,
}

impl Coupler {
    pub fn new(s: &CouplerSettings, seed: u64) -> Coupler {
        let mut rng = Rng::keyed(seed, &[KEY_COUPLER]);
        let g0 = rng.range(-s.grade_permille, s.grade_permille) * 1e-3;
        let g1 = rng.range(-s.grade_permille, s.grade_permille) * 1e-3;
        let len = rng.exponential(s.grade_section_m).max(200.0);
        let next_t = if s.events_per_hour > 0.0 { rng.exponential(3600.0 / s.events_per_hour) } else { f64::INFINITY };
        Coupler { s: s.clone(), rng, grade: (len, g0, g1), grade_start: 0.0, next_t, live: Vec::new(), events: 0 }
    }

    /// FC [N] at time t [s], distance x [m], speed v [m/s].
    pub fn at(&mut self, t: f64, x: f64, v: f64) -> f64 {
        let s = &self.s;
        // Grade: linear between section ends (vertical curves), sections of exponential length.
        while x >= self.grade.0 {
            let (end, _, g1) = self.grade;
            let g2 = self.rng.range(-s.grade_permille, s.grade_permille) * 1e-3;
            let len = self.rng.exponential(s.grade_section_m).max(200.0);
            self.grade = (end + len, g1, g2);
            self.grade_start = end;
        }
        let (end, g0, g1) = self.grade;
        let w = ((x - self.grade_start) / (end - self.grade_start)).clamp(0.0, 1.0);
        let grade = g0 + w * (g1 - g0);
        let mut f = s.resistance_n + s.resistance_v2_n * v * v + s.trailing_mass_kg * crate::route::G * grade;
        while t >= self.next_t {
            let sign = if self.rng.uniform() < s.buff_share { -1.0 } else { 1.0 };
            let amp = sign * self.rng.log_uniform(s.amplitude_n[0], s.amplitude_n[1]);
            let dur = self.rng.range(s.duration_s[0], s.duration_s[1]);
            self.live.push(Pulse { t0: self.next_t, dur, amp });
            self.events += 1;
            self.next_t += self.rng.exponential(3600.0 / s.events_per_hour);
        }
        self.live.retain(|p| t < p.t0 + p.dur);
        for p in &self.live {
            let u = (t - p.t0) / p.dur;
            f += p.amp * 0.5 * (1.0 - (2.0 * std::f64::consts::PI * u).cos());
        }
        f
    }
}
