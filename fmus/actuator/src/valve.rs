//! Servo valve: second-order spool and the metering edges of a critically lapped 4-way valve
//! (Merritt 1967).

/// Regularised square root with sign: `Δp / (Δp² + ε²)^{1/4}`. Equals `sign(Δp)·√|Δp|` for |Δp| ≫ ε and has
/// the finite slope 1/√ε at 0, so the flow stays Lipschitz where a chamber reaches supply or return pressure.
#[inline]
pub fn sqrt_s(dp: f64, eps: f64) -> f64 {
    dp / (dp * dp + eps * eps).sqrt().sqrt()
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Valve {
    /// Flow coefficient per metering edge [m³/(s·√Pa)]: `Q = Kv·x·√Δp_edge`.
    pub kv: f64,
    /// Spool natural frequency [rad/s] and damping ratio [-].
    pub omega: f64,
    pub zeta: f64,
    /// Smoothing pressure of [`sqrt_s`] [Pa].
    pub dp_eps: f64,
}

impl Valve {
    /// `Kv` from a data-sheet rating: `q_rated` [m³/s] at the *total* valve drop `dp_rated` [Pa] (both edges,
    /// as Moog at 70 bar and MTS at 1000 psi rate), i.e. `dp_rated/2` per edge.
    pub fn kv_from_rating(q_rated: f64, dp_rated: f64) -> f64 {
        q_rated / (0.5 * dp_rated).sqrt()
    }

    /// Spool acceleration `ω²(sat(u) − x) − 2ζω ẋ` (x, u normalised to ±1).
    #[inline]
    pub fn spool_accel(&self, u: f64, x: f64, xdot: f64) -> f64 {
        let w = self.omega;
        w * w * (u.clamp(-1.0, 1.0) - x) - 2.0 * self.zeta * w * xdot
    }

    /// Flows `(Q1 into chamber 1, Q2 out of chamber 2)` [m³/s] for spool position `x` (clamped to the spool's
    /// travel ±1) and chamber pressures `p1`, `p2` between supply `ps` and return `pt`.
    #[inline]
    pub fn flows(&self, x: f64, p1: f64, p2: f64, ps: f64, pt: f64) -> (f64, f64) {
        let x = x.clamp(-1.0, 1.0);
        let k = self.kv * x;
        let e = self.dp_eps;
        if x >= 0.0 {
            (k * sqrt_s(ps - p1, e), k * sqrt_s(p2 - pt, e))
        } else {
            (k * sqrt_s(p1 - pt, e), k * sqrt_s(ps - p2, e))
        }
    }
}
