//! The draft gear between the coupler actuator and the car body (docs/carbody.md, "Draft gear"): a friction
//! draft gear's force–travel law with loading and unloading branches, and the massless coupler head that the
//! actuator's rod pulls on.
//!
//! Travel `s` is the head's displacement from the body's coupler point along x (draft/tension s > 0, buff
//! s < 0; the gear compresses by |s| either way, through the yoke in draft). The force on the body is
//! `F = clamp(F₀ + k_lock·(s − s₀), lower(s), upper(s))` from the previous state (s₀, F₀): while the travel
//! grows the force rides the loading branch, when it reverses the friction wedges lock and the force drops
//! through the locked gear's stiffness to the unloading branch, which it follows back (Cole, "Longitudinal
//! train dynamics", in Iwnicki (ed.), Handbook of Railway Vehicle Dynamics, CRC 2006, ch. 9: loading/
//! unloading curves with a stiff transition; Wagner, Cole, Spiryagin, "A review on design and testing
//! methodologies of modern freight train draft gear system", Railway Engineering Science 29 (2021)). The law
//! is nondecreasing in s for any state, so the head's balance against the actuator has one solution.

/// Force–travel law of a friction draft gear, SI units. Defaults [A]: a Mark 50-class friction gear (the
/// figures the cited train-dynamics work uses for it): 83 mm of travel to solid, 2 MN at solid on the loading
/// branch, stiffness rising with travel, unloading at 30 % of the loading force (≈ 70 % of the work absorbed).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DraftGearLaw {
    /// Travel to solid, m.
    pub travel: f64,
    /// Loading-branch force at solid, N.
    pub force_solid: f64,
    /// Loading-branch stiffness at zero travel, N/m (the stiffness rises with travel up to solid).
    pub k0: f64,
    /// Force to start the gear moving, N (the gear's assembly preload).
    pub preload: f64,
    /// Unloading force as a fraction of the loading force at the same travel, 0..1.
    pub unloading: f64,
    /// Stiffness of the gear locked by friction (coupler, yoke and followers), N/m: the transition between
    /// the branches.
    pub k_lock: f64,
    /// Stiffness beyond solid (the closed gear and the sill), N/m.
    pub k_solid: f64,
}

impl Default for DraftGearLaw {
    fn default() -> Self {
        DraftGearLaw {
            travel: 0.083,
            force_solid: 2.0e6,
            k0: 5.0e6,
            preload: 0.0,
            unloading: 0.3,
            k_lock: 2.0e8,
            k_solid: 1.0e9,
        }
    }
}

/// The gear's history: travel and force at the end of the last step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DraftGearState {
    pub s: f64,
    pub force: f64,
}

/// Admissible range `[min, max]` of each parameter under its FMI name, declared by the FMU as `min`/`max`
/// and checked by [`DraftGearLaw::validate`] (docs/carbody.md, "Parameter ranges"). `travel`, `k_lock` and
/// `k_solid` must moreover be > 0 (exactly 0 is refused at initialisation naming them). Ceilings: travel 1 m
/// (a draft gear travels about 0.1 m), forces and stiffnesses about 1e3× the default rounded up to a decade.
pub const RANGES: [(&str, f64, f64); 7] = [
    ("draft_gear.travel", 0.0, 1.0),
    ("draft_gear.F_solid", 0.0, 1e10),
    ("draft_gear.k0", 0.0, 1e10),
    ("draft_gear.preload", 0.0, 1e10),
    ("draft_gear.unloading", 0.0, 1.0),
    ("draft_gear.k_lock", 0.0, 1e12),
    ("draft_gear.k_solid", 0.0, 1e12),
];

impl DraftGearLaw {
    /// The parameters in the order of [`RANGES`].
    pub fn values(&self) -> [f64; 7] {
        [self.travel, self.force_solid, self.k0, self.preload, self.unloading, self.k_lock, self.k_solid]
    }

    /// Checks the parameters (names as the FMU's).
    pub fn validate(&self) -> Result<(), String> {
        for (&(name, lo, hi), x) in RANGES.iter().zip(self.values()) {
            if !(x.is_finite() && x >= lo && x <= hi) {
                return Err(format!("parameter '{name}' = {x} must be finite and in [{lo:e}, {hi:e}]"));
            }
        }
        if !(self.travel > 0.0 && self.k_lock > 0.0 && self.k_solid > 0.0) {
            return Err(
                "parameters 'draft_gear.travel', 'draft_gear.k_lock' and 'draft_gear.k_solid' must be > 0".into()
            );
        }
        if self.preload + self.k0 * self.travel > self.force_solid {
            return Err(format!(
                "draft gear: preload + k0 × travel = {:.4e} N exceeds F_solid = {:.4e} N (the loading branch must rise to solid)",
                self.preload + self.k0 * self.travel,
                self.force_solid
            ));
        }
        if !(0.0..=1.0).contains(&self.unloading) {
            return Err(format!("parameter 'draft_gear.unloading' = {} outside [0, 1]", self.unloading));
        }
        Ok(())
    }

    /// Loading branch at compression d ≥ 0: F₀ + k0·d + c·(d/d_s)³ up to solid (stiffness k0 + 3c·d²/d_s³,
    /// rising with travel), then `k_solid` beyond.
    pub fn loading(&self, d: f64) -> f64 {
        let ds = self.travel;
        let c = self.force_solid - self.preload - self.k0 * ds;
        if d <= ds {
            self.preload + self.k0 * d + c * (d / ds).powi(3)
        } else {
            self.force_solid + self.k_solid * (d - ds)
        }
    }

    /// Unloading branch at compression d ≥ 0; beyond solid the closed gear is elastic (same slope).
    pub fn unloading(&self, d: f64) -> f64 {
        let ds = self.travel;
        if d <= ds {
            self.unloading * self.loading(d)
        } else {
            self.unloading * self.force_solid + self.k_solid * (d - ds)
        }
    }

    /// The force range the gear can carry at travel s: (lower, upper), both nondecreasing in s.
    pub fn bounds(&self, s: f64) -> (f64, f64) {
        if s > 0.0 {
            (self.unloading(s), self.loading(s))
        } else if s < 0.0 {
            (-self.loading(-s), -self.unloading(-s))
        } else {
            (-self.preload, self.preload)
        }
    }

    /// Force on the body at travel `s`, from the state at the end of the last step.
    pub fn force(&self, st: &DraftGearState, s: f64) -> f64 {
        let (lo, hi) = self.bounds(s);
        (st.force + self.k_lock * (s - st.s)).clamp(lo, hi)
    }
}

/// What the coupler actuator reports (docs/ports.md, stiffness-augmented coupling): its force `f` at the rod
/// motion (`x_meas`, `v_meas`) and the restoring slopes `k`, `c` ≥ 0, so that its force at rod motion (x, v)
/// is f − k(x − x_meas) − c(v − v_meas). k = c = 0: a plain force.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ActuatorLink {
    pub f: f64,
    pub k: f64,
    pub c: f64,
    pub x_meas: f64,
    pub v_meas: f64,
}

impl ActuatorLink {
    fn force(&self, x: f64, v: f64) -> f64 {
        self.f - self.k * (x - self.x_meas) - self.c * (v - self.v_meas)
    }
}

/// The massless coupler head between the actuator and the draft gear: position, velocity and the gear's
/// history.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CouplerHead {
    pub x: f64,
    pub v: f64,
    pub gear: DraftGearState,
}

impl CouplerHead {
    /// The head at rest on the body's coupler point `x_body` under a constant force `f` (loaded from zero
    /// travel along the loading branch).
    pub fn at_rest(law: &DraftGearLaw, x_body: f64, f: f64) -> CouplerHead {
        let start = CouplerHead { x: x_body, v: 0.0, gear: DraftGearState::default() };
        let mut h = start.balance(law, &ActuatorLink { f, ..Default::default() }, x_body, f64::INFINITY);
        h.v = 0.0;
        h
    }

    /// The head at the end of a step of length `h` (∞: static): the actuator's force at the head's motion
    /// equals the gear's force, with the body's coupler point at `x_body` and the head velocity
    /// (x − x_start)/h. Returns the new head; its `gear.force` is the force on the body over the step.
    pub fn balance(&self, law: &DraftGearLaw, act: &ActuatorLink, x_body: f64, h: f64) -> CouplerHead {
        let inv_h = if h.is_finite() && h > 0.0 { 1.0 / h } else { 0.0 };
        let gap = |x: f64| act.force(x, (x - self.x) * inv_h) - law.force(&self.gear, x - x_body);
        // gap is strictly decreasing where the gear or the actuator has stiffness: bracket the root.
        let scale = law.travel.max(1e-6);
        let x0 = self.x;
        let g0 = gap(x0);
        let (mut a, mut b) = (x0, x0);
        let mut step = 1e-6 * scale;
        if g0 > 0.0 {
            while gap(b) > 0.0 && step < 1e3 {
                a = b;
                b = x0 + step;
                step *= 4.0;
            }
        } else if g0 < 0.0 {
            while gap(a) < 0.0 && step < 1e3 {
                b = a;
                a = x0 - step;
                step *= 4.0;
            }
        }
        // Bisection on [a, b] (gap(a) ≥ 0 ≥ gap(b)): the law has kinks and a jump at s = 0, Newton does not
        // pay; 60 halvings reach round-off of any bracket here.
        for _ in 0..200 {
            if b - a <= 1e-15 * (1.0 + a.abs().max(b.abs())) {
                break;
            }
            let m = 0.5 * (a + b);
            if gap(m) > 0.0 {
                a = m;
            } else {
                b = m;
            }
        }
        let x = 0.5 * (a + b);
        let v = (x - self.x) * inv_h;
        let s = x - x_body;
        // At a jump of the law (s = 0 with a preload) the force is the actuator's, within the jump; elsewhere
        // both ends of the bracket give the same gear force.
        let (fa, fb) = (law.force(&self.gear, a - x_body), law.force(&self.gear, b - x_body));
        let f = act.force(x, v).clamp(fa.min(fb), fa.max(fb));
        CouplerHead { x, v, gear: DraftGearState { s, force: f } }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn branches_rise_to_solid_and_unload_lower() {
        let l = DraftGearLaw::default();
        l.validate().unwrap();
        assert!((l.loading(l.travel) - l.force_solid).abs() < 1e-6);
        // Stiffness rises with travel.
        let k = |d: f64| (l.loading(d + 1e-6) - l.loading(d)) / 1e-6;
        assert!(k(0.0) < k(0.04) && k(0.04) < k(0.08));
        assert!((l.unloading(0.05) / l.loading(0.05) - 0.3).abs() < 1e-12);
        assert!((l.loading(0.09) - l.force_solid - l.k_solid * 0.007).abs() < 1e-6);
    }

    #[test]
    fn a_load_cycle_traces_the_hysteresis_loop() {
        let l = DraftGearLaw::default();
        let mut st = DraftGearState::default();
        let mut work = 0.0;
        let n = 3600;
        let mut f_at_half_up = 0.0;
        let mut f_at_half_down = 0.0;
        for i in 1..=n {
            let s = 0.06 * (std::f64::consts::PI * i as f64 / (n as f64 / 2.0)).sin().max(0.0);
            let f = l.force(&st, s);
            work += 0.5 * (f + st.force) * (s - st.s);
            if i == n / 12 {
                f_at_half_up = f;
            }
            if i == 5 * n / 12 {
                f_at_half_down = f;
            }
            st = DraftGearState { s, force: f };
        }
        // sin(π/6) = 0.5: 30 mm up and down.
        assert!((f_at_half_up - l.loading(0.03)).abs() < 1e-6 * l.force_solid, "{f_at_half_up} vs {}", l.loading(0.03));
        assert!(
            (f_at_half_down - l.unloading(0.03)).abs() < 1e-6 * l.force_solid,
            "{f_at_half_down} vs {}",
            l.unloading(0.03)
        );
        // The loop's area is the work between the branches, ∫(F_L − F_U) ds over 0..60 mm, less the triangle
        // cut off at the top where the locked gear drops from F_L to F_U along k_lock.
        let between: f64 =
            (0..6000).map(|i| (i as f64 + 0.5) * 1e-5).map(|d| (l.loading(d) - l.unloading(d)) * 1e-5).sum();
        let drop = l.loading(0.06) - l.unloading(0.06);
        let expected = between - drop * drop / (2.0 * l.k_lock);
        assert!(work > 0.0 && (work - expected).abs() < 0.01 * expected, "loop work {work} J vs {expected} J");
    }

    #[test]
    fn the_head_balances_a_plain_force_and_a_stiff_actuator() {
        let l = DraftGearLaw::default();
        // A plain 1.5 MN pull from rest: the head travels to F_L⁻¹(1.5 MN).
        let h = CouplerHead::at_rest(&l, 0.002, 1.5e6);
        assert!((h.gear.force - 1.5e6).abs() < 1e-3, "{}", h.gear.force);
        assert!((l.loading(h.gear.s) - 1.5e6).abs() < 1e-3 && h.gear.s > 0.07 && h.gear.s < l.travel);
        assert!((h.x - 0.002 - h.gear.s).abs() < 1e-15);
        // A stiff actuator holding its rod at 10 mm: the gear's force at 10 mm of travel, the head where the
        // actuator's stiffness and the gear balance.
        let act = ActuatorLink { f: 0.0, k: 1.8e9, c: 0.0, x_meas: 0.01, v_meas: 0.0 };
        let mut head = CouplerHead::default();
        for _ in 0..50 {
            head = head.balance(&l, &act, 0.0, 1.25e-4);
        }
        let s = head.gear.s;
        let fa = -1.8e9 * (head.x - 0.01);
        assert!((head.gear.force - fa).abs() < 1e-6 * fa.abs().max(1.0), "{} vs {fa}", head.gear.force);
        assert!(s > 0.0 && s < 0.01 && (head.gear.force - l.loading(s)).abs() < 1.0, "{s} {}", head.gear.force);
    }
}
