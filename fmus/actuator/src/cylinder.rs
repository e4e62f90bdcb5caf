//! Double-ended cylinder (equal areas, MTS 244 type): two chambers with pressure build-up from the bulk modulus
//! in stroke-dependent volumes, cross-port leakage, friction and physical end stops (Merritt 1967).
//!
//! Chamber state: the *pressure potential* `ψ_i = p_i + β·ln(V_i(y)/V_mid)`. For a constant bulk modulus,
//! `ψ_i` measures the oil mass in the chamber (`β·ln(m_i/ρ_0 V_mid)` up to a constant), so
//! `ψ̇_i = β·Q_i,net / V_i` and `p_i = ψ_i − β ln(V_i/V_mid)` gives Merritt's `ṗ = β/V·(Q − A ẏ)` exactly, while
//! the pressure depends on the rod *position*: a position handed in by the co-simulation master that differs
//! from where the last step ended compresses the oil column by exactly that difference (no drift between
//! `rod.x` and the integral of `rod.v`), and `K = −∂F/∂x` is the oil-column stiffness.

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cylinder {
    /// Piston area, both sides [m²].
    pub area: f64,
    /// Half stroke: the piston travels `−stroke ..= +stroke` [m] about mid-stroke.
    pub stroke: f64,
    /// Oil volume of one chamber with the piston at that chamber's end of stroke (dead stroke, manifold,
    /// hose) [m³].
    pub v_dead: f64,
    /// Effective bulk modulus [Pa].
    pub beta: f64,
    /// Cross-port leakage coefficient [m³/(s·Pa)].
    pub c_leak: f64,
    /// Coulomb friction [N], viscous friction [N·s/m], velocity of the tanh regularisation [m/s].
    pub f_coulomb: f64,
    pub b_visc: f64,
    pub v_eps: f64,
    /// End stop contact stiffness [N/m] and damping [N·s/m], acting beyond ±stroke.
    pub k_stop: f64,
    pub c_stop: f64,
}

/// Force of the end stops on the rod and its partial derivatives.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Stop {
    pub force: f64,
    /// −∂F/∂y, −∂F/∂ẏ
    pub k: f64,
    pub c: f64,
    pub engaged: bool,
}

impl Cylinder {
    /// Chamber volume at mid-stroke [m³].
    #[inline]
    pub fn v_mid(&self) -> f64 {
        self.v_dead + self.area * self.stroke
    }

    /// The piston position the chambers see: the rod position limited to the stroke (beyond it the piston
    /// rests on the stop, which deflects instead).
    #[inline]
    pub fn piston(&self, y: f64) -> f64 {
        y.clamp(-self.stroke, self.stroke)
    }

    /// Chamber volumes `(V1, V2)` [m³]; chamber 1 grows with y (y > 0: extension).
    #[inline]
    pub fn volumes(&self, y: f64) -> (f64, f64) {
        let yp = self.piston(y);
        (self.v_dead + self.area * (self.stroke + yp), self.v_dead + self.area * (self.stroke - yp))
    }

    /// Pressures `(p1, p2)` [Pa] from the potentials at rod position y.
    #[inline]
    pub fn pressures(&self, psi1: f64, psi2: f64, y: f64) -> (f64, f64) {
        let (v1, v2) = self.volumes(y);
        self.pressures_at(psi1, psi2, v1, v2)
    }

    /// Pressures from the potentials at given chamber volumes.
    #[inline]
    pub fn pressures_at(&self, psi1: f64, psi2: f64, v1: f64, v2: f64) -> (f64, f64) {
        let vm = self.v_mid();
        (psi1 - self.beta * (v1 / vm).ln(), psi2 - self.beta * (v2 / vm).ln())
    }

    /// Potentials for given pressures at rod position y (inverse of [`Cylinder::pressures`]).
    pub fn potentials(&self, p1: f64, p2: f64, y: f64) -> (f64, f64) {
        let (v1, v2) = self.volumes(y);
        let vm = self.v_mid();
        (p1 + self.beta * (v1 / vm).ln(), p2 + self.beta * (v2 / vm).ln())
    }

    /// Oil-column stiffness `β A² (1/V1 + 1/V2)` [N/m] at y (0 beyond the stroke, where the piston rests).
    #[inline]
    pub fn oil_stiffness(&self, y: f64) -> f64 {
        if y.abs() >= self.stroke {
            return 0.0;
        }
        let (v1, v2) = self.volumes(y);
        self.beta * self.area * self.area * (1.0 / v1 + 1.0 / v2)
    }

    /// Friction force on the piston, opposing ẏ: `F_c tanh(ẏ/v_ε) + b ẏ` [N], and its slope ∂/∂ẏ.
    #[inline]
    pub fn friction(&self, v: f64) -> (f64, f64) {
        if self.f_coulomb == 0.0 {
            return (self.b_visc * v, self.b_visc);
        }
        let t = (v / self.v_eps).tanh();
        (self.f_coulomb * t + self.b_visc * v, self.f_coulomb / self.v_eps * (1.0 - t * t) + self.b_visc)
    }

    /// Unilateral spring–damper end stops beyond ±stroke: they push the rod back, never pull.
    #[inline]
    pub fn stop(&self, y: f64, v: f64) -> Stop {
        let over = if y > self.stroke {
            y - self.stroke
        } else if y < -self.stroke {
            y + self.stroke
        } else {
            return Stop::default();
        };
        let f = -(self.k_stop * over + self.c_stop * v);
        // Compression only: a stop never pulls the rod (sign of f must oppose the overtravel).
        if f * over < 0.0 {
            Stop { force: f, k: self.k_stop, c: self.c_stop, engaged: true }
        } else {
            Stop { force: 0.0, k: 0.0, c: 0.0, engaged: true }
        }
    }
}
