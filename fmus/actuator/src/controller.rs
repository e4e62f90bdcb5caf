//! Inner-loop servo controller, MTS style, in continuous time with its own states
//! (integrated with the hydraulics at the internal step, which is finer than a 1–6 kHz digital loop).
//!
//! Displacement control (`cmd` = reference position r [m]):
//! `u = (kp·e + ki·∫e + kd·ė_f + kff·ṙ_f)/v_max − kdp·HP(Δp)/(p_s − p_t)`, e = r − x_meas,
//! where `v_max` is the no-load rod speed at full spool opening, so `kp` is the position-loop gain in 1/s,
//! `kff = 1` is the ideal no-load velocity feed-forward (`K_ff = A/(K_v √((p_s−p_t)/2))`), and `kdp` is the
//! spool opening per supply-pressure-worth of high-passed Δp (acts like extra valve leakage, damping the oil
//! column without fighting static loads).
//! Force control (`cmd` = force F_ref [N] on the attached body): `u = (kpf·e_F + kif·∫e_F)/F_max + kvf·ẏ/v_max`,
//! e_F = F_ref − F, `F_max = (p_s − p_t)·A`. The last term is rod-velocity compensation: the spool opening
//! that supplies the flow A·ẏ the moving load displaces, so the force loop sees the oil column alone (the
//! same loop gain on any load, rather than a gain that jumps ~5× from a compliant load's low frequencies to
//! the blocked rod above its resonance — what destabilised the uncompensated coupler loop on 2 t / 5e8 N/m).
//! Open loop (`cmd` = spool command u, ±1): for identification and tests.
//! ė_f and ṙ_f are first-order filtered derivatives (corner `f_d`), HP a first-order high pass (corner `f_hp`).

/// `control` parameter values.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    OpenLoop = 0,
    Displacement = 1,
    Force = 2,
}

impl Mode {
    pub fn from_i32(i: i32) -> Option<Mode> {
        match i {
            0 => Some(Mode::OpenLoop),
            1 => Some(Mode::Displacement),
            2 => Some(Mode::Force),
            _ => None,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Controller {
    pub mode: Mode,
    /// Displacement loop: kp [1/s], ki [1/s²], kd [-], kff [-], kdp [-].
    pub kp: f64,
    pub ki: f64,
    pub kd: f64,
    pub kff: f64,
    pub kdp: f64,
    /// Force loop: kpf [-], kif [1/s], rod-velocity compensation kvf [-].
    pub kpf: f64,
    pub kif: f64,
    pub kvf: f64,
    /// Derivative / reference-rate filter corner [rad/s] and Δp high-pass corner [rad/s].
    pub w_d: f64,
    pub w_hp: f64,
    /// Normalisations: no-load full-opening speed [m/s], full force (p_s − p_t)·A [N], p_s − p_t [Pa].
    pub v_max: f64,
    pub f_max: f64,
    pub dp_max: f64,
}

/// Controller states.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CtrlState {
    /// ∫e (m·s in displacement control, N·s in force control).
    pub integral: f64,
    /// Low-passed error (derivative filter), low-passed reference (rate filter), low-passed Δp (high pass).
    pub e_lp: f64,
    pub r_lp: f64,
    pub dp_lp: f64,
}

/// What the controller measures at an instant.
#[derive(Debug, Clone, Copy)]
pub struct Measured {
    pub r: f64,
    pub x: f64,
    /// Rod velocity [m/s].
    pub v: f64,
    pub force: f64,
    pub dp: f64,
}

impl Controller {
    /// Control error for the mode.
    #[inline]
    pub fn error(&self, m: &Measured) -> f64 {
        match self.mode {
            Mode::OpenLoop => 0.0,
            Mode::Displacement => m.r - m.x,
            Mode::Force => m.r - m.force,
        }
    }

    /// Spool command before saturation.
    #[inline]
    pub fn command(&self, s: &CtrlState, m: &Measured) -> f64 {
        let e = self.error(m);
        match self.mode {
            Mode::OpenLoop => m.r,
            Mode::Displacement => {
                let de = self.w_d * (e - s.e_lp);
                let dr = self.w_d * (m.r - s.r_lp);
                (self.kp * e + self.ki * s.integral + self.kd * de + self.kff * dr) / self.v_max
                    - self.kdp * (m.dp - s.dp_lp) / self.dp_max
            }
            Mode::Force => (self.kpf * e + self.kif * s.integral) / self.f_max + self.kvf * m.v / self.v_max,
        }
    }

    /// State derivatives given the command `u` computed from the same state (for the anti-windup: the
    /// integral holds while the spool command is saturated in the direction the error pushes).
    #[inline]
    pub fn derivative(&self, s: &CtrlState, m: &Measured, u: f64) -> CtrlState {
        let e = self.error(m);
        let winding = (u > 1.0 && e > 0.0) || (u < -1.0 && e < 0.0);
        CtrlState {
            integral: if winding || self.mode == Mode::OpenLoop { 0.0 } else { e },
            e_lp: self.w_d * (e - s.e_lp),
            r_lp: self.w_d * (m.r - s.r_lp),
            dp_lp: self.w_hp * (m.dp - s.dp_lp),
        }
    }

    /// States at rest for the given measurement (no derivative kick, high pass at zero output).
    pub fn at_rest(&self, m: &Measured) -> CtrlState {
        CtrlState { integral: 0.0, e_lp: self.error(m), r_lp: m.r, dp_lp: m.dp }
    }
}
