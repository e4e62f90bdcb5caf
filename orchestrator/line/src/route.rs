//! The route: speed sections (time domain, limited acceleration, braking ahead of a lower section) and
//! horizontal curves with cant (distance domain) that give the quasi-static lateral acceleration
//! a_y = V² κ − g h / s (cant deficiency).
use crate::rng::Rng;
use serde::{Deserialize, Serialize};

/// `[line.route]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RouteSettings {
    /// Speed sections: mean length [m] (exponential), share of restricted sections, speed ranges [km/h].
    pub section_mean_m: f64,
    pub line_speed_kmh: [f64; 2],
    pub restricted_share: f64,
    pub restricted_speed_kmh: [f64; 2],
    /// Acceleration and braking rates [m/s²].
    pub accel_m_s2: f64,
    pub decel_m_s2: f64,
    /// Curves: mean straight between curves [m], radius range [m] (log-uniform), circular arc length range
    /// [m], transition length [m], the speed the cant is set for [km/h], largest cant [m], rail spacing [m].
    pub straight_mean_m: f64,
    pub radius_m: [f64; 2],
    pub arc_m: [f64; 2],
    pub transition_m: f64,
    pub cant_speed_kmh: f64,
    pub max_cant_m: f64,
    pub rail_spacing_m: f64,
}

impl Default for RouteSettings {
    fn default() -> Self {
        RouteSettings {
            section_mean_m: 20_000.0,
            line_speed_kmh: [88.0, 115.0],
            restricted_share: 0.15,
            restricted_speed_kmh: [50.0, 80.0],
            accel_m_s2: 0.15,
            decel_m_s2: 0.3,
            straight_mean_m: 2500.0,
            radius_m: [800.0, 4000.0],
            arc_m: [300.0, 1500.0],
            transition_m: 100.0,
            cant_speed_kmh: 75.0,
            max_cant_m: 0.150,
            rail_spacing_m: 1.5,
        }
    }
}

const KEY_SPEED: u64 = 3;
const KEY_CURVES: u64 = 4;
pub const G: f64 = 9.80665;

impl RouteSettings {
    pub fn check(&self) -> Result<(), String> {
        let pos = |v: f64| v.is_finite() && v > 0.0;
        let range = |r: [f64; 2]| pos(r[0]) && r[1] >= r[0] && r[1].is_finite();
        if !(pos(self.section_mean_m) && pos(self.accel_m_s2) && pos(self.decel_m_s2) && pos(self.straight_mean_m)) {
            return Err("route: section_mean_m, accel_m_s2, decel_m_s2, straight_mean_m must be > 0".into());
        }
        if !(range(self.line_speed_kmh)
            && range(self.restricted_speed_kmh)
            && range(self.radius_m)
            && range(self.arc_m))
        {
            return Err("route: speed, radius and arc ranges must be [lo, hi] with 0 < lo <= hi".into());
        }
        if self.line_speed_kmh[1] > 120.0 || self.restricted_speed_kmh[0] < 20.0 {
            return Err(
                "route: speeds must lie in 20–120 km/h (C70E maximum 120 km/h; creep forces need rolling)".into()
            );
        }
        if !(0.0..=1.0).contains(&self.restricted_share) {
            return Err("route: restricted_share must lie in [0, 1]".into());
        }
        if !(pos(self.transition_m) && pos(self.cant_speed_kmh) && pos(self.rail_spacing_m) && self.max_cant_m >= 0.0) {
            return Err("route: transition_m, cant_speed_kmh, rail_spacing_m must be > 0, max_cant_m >= 0".into());
        }
        Ok(())
    }
}

/// One speed section [start, end) in metres with its target speed [m/s].
#[derive(Clone, Copy, Debug)]
struct Section {
    end: f64,
    v: f64,
}

/// Speed profile: the car's speed and distance, advanced one output interval at a time with a constant
/// acceleration inside each interval (so distance is exactly the trapezoidal integral of the speed samples).
pub struct Speed {
    s: RouteSettings,
    rng: Rng,
    cur: Section,
    next: Section,
    pub v: f64,
    pub x: f64,
}

impl Speed {
    pub fn new(s: &RouteSettings, seed: u64, x0: f64) -> Speed {
        let mut rng = Rng::keyed(seed, &[KEY_SPEED]);
        let first = Self::draw(s, &mut rng, x0);
        let next = Self::draw(s, &mut rng, first.end);
        Speed { s: s.clone(), rng, cur: first, next, v: first.v, x: x0 }
    }

    fn draw(s: &RouteSettings, rng: &mut Rng, start: f64) -> Section {
        let len = rng.exponential(s.section_mean_m).max(500.0);
        let r = if rng.uniform() < s.restricted_share { s.restricted_speed_kmh } else { s.line_speed_kmh };
        Section { end: start + len, v: rng.range(r[0], r[1]) / 3.6 }
    }

    /// Advances by dt; returns the acceleration used over the interval.
    pub fn step(&mut self, dt: f64) -> f64 {
        while self.x >= self.cur.end {
            self.cur = self.next;
            self.next = Self::draw(&self.s, &mut self.rng, self.cur.end);
        }
        // Brake so that a lower next section is entered at its speed.
        let to_end = self.cur.end - self.x;
        let brake_dist = (self.v * self.v - self.next.v * self.next.v) / (2.0 * self.s.decel_m_s2);
        let target = if self.next.v < self.v && to_end <= brake_dist { self.next.v } else { self.cur.v };
        let a = if target > self.v {
            ((target - self.v) / dt).min(self.s.accel_m_s2)
        } else {
            -((self.v - target) / dt).min(self.s.decel_m_s2)
        };
        let v1 = self.v + a * dt;
        self.x += 0.5 * (self.v + v1) * dt;
        self.v = v1;
        a
    }
}

/// One curve: entry transition, arc, exit transition.
#[derive(Clone, Copy, Debug)]
struct Curve {
    start: f64,
    lt: f64,
    arc: f64,
    kappa: f64,
    cant: f64,
}

/// Horizontal alignment: curvature κ [1/m] (signed, + = left) and cant h [m] along x.
pub struct Curves {
    s: RouteSettings,
    rng: Rng,
    cur: Curve,
}

impl Curves {
    pub fn new(s: &RouteSettings, seed: u64) -> Curves {
        let mut rng = Rng::keyed(seed, &[KEY_CURVES]);
        let cur = Self::draw(s, &mut rng, 0.0);
        Curves { s: s.clone(), rng, cur }
    }

    fn draw(s: &RouteSettings, rng: &mut Rng, after: f64) -> Curve {
        let start = after + rng.exponential(s.straight_mean_m).max(100.0);
        let r = rng.log_uniform(s.radius_m[0], s.radius_m[1]);
        let dir = if rng.uniform() < 0.5 { 1.0 } else { -1.0 };
        let v = s.cant_speed_kmh / 3.6;
        let cant = (v * v / r * s.rail_spacing_m / G).min(s.max_cant_m);
        Curve { start, lt: s.transition_m, arc: rng.range(s.arc_m[0], s.arc_m[1]), kappa: dir / r, cant }
    }

    /// (κ, |h|) at x; x must not decrease between calls.
    pub fn at(&mut self, x: f64) -> (f64, f64) {
        let c = self.cur;
        let end = c.start + 2.0 * c.lt + c.arc;
        if x >= end {
            self.cur = Self::draw(&self.s, &mut self.rng, end);
            return self.at(x);
        }
        let u = x - c.start;
        let f = if u <= 0.0 {
            0.0
        } else if u < c.lt {
            u / c.lt
        } else if u < c.lt + c.arc {
            1.0
        } else {
            (end - x) / c.lt
        };
        (f * c.kappa, f * c.cant)
    }

    /// Unbalanced lateral acceleration in the track plane [m/s²] (toward the outside of the curve is −κ side).
    pub fn lateral_acceleration(&self, kappa: f64, cant: f64, v: f64) -> f64 {
        // Centrifugal V²κ points away from the centre (−y for a left curve κ > 0); cant tilts gravity toward
        // the centre. In the track frame the body feels −(V²|κ| − g h/s) along the curve's outward side.
        let out = v * v * kappa.abs() - G * cant / self.s.rail_spacing_m;
        -kappa.signum() * out
    }
}
