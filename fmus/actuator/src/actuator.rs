//! The assembled actuator: valve + cylinder + controller as one ODE in the rod motion, its outputs, and the
//! fixed-step RK4 that advances it over a communication step.
use crate::controller::{Controller, CtrlState, Measured, Mode};
use crate::cylinder::Cylinder;
use crate::params::Params;
use crate::valve::Valve;

/// Number of ODE states.
pub const N: usize = 8;

/// The ODE state: spool position and velocity, chamber potentials, controller states.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct State {
    /// Spool position (normalised, ±1 is full opening) and velocity [1/s].
    pub xv: f64,
    pub vv: f64,
    /// Chamber pressure potentials ψ1, ψ2 [Pa] (see [`crate::cylinder`]).
    pub psi1: f64,
    pub psi2: f64,
    pub ctrl: CtrlState,
}

impl State {
    pub fn to_array(&self) -> [f64; N] {
        let c = &self.ctrl;
        [self.xv, self.vv, self.psi1, self.psi2, c.integral, c.e_lp, c.r_lp, c.dp_lp]
    }
    pub fn from_array(a: &[f64; N]) -> State {
        State {
            xv: a[0],
            vv: a[1],
            psi1: a[2],
            psi2: a[3],
            ctrl: CtrlState { integral: a[4], e_lp: a[5], r_lp: a[6], dp_lp: a[7] },
        }
    }
    fn axpy(&self, h: f64, d: &State) -> State {
        let (a, b) = (self.to_array(), d.to_array());
        let mut o = [0.0; N];
        for i in 0..N {
            o[i] = a[i] + h * b[i];
        }
        State::from_array(&o)
    }
}

/// The actuator's inputs at an instant: rod motion and command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActuatorInputs {
    /// Rod position [m] and velocity [m/s] along the actuator axis (extension positive).
    pub y: f64,
    pub v: f64,
    /// Command: position [m], force [N] or spool command [-] by control mode.
    pub r: f64,
}

/// Polynomial inputs over a communication step: `y(τ) = y + v τ + a τ²/2`, `ẏ = v + a τ`, `r(τ) = r + ṙ τ`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepInputs {
    pub y: f64,
    pub v: f64,
    pub a: f64,
    pub r: f64,
    pub rdot: f64,
}

impl StepInputs {
    #[inline]
    pub fn at(&self, tau: f64) -> ActuatorInputs {
        ActuatorInputs {
            y: self.y + tau * (self.v + 0.5 * self.a * tau),
            v: self.v + self.a * tau,
            r: self.r + self.rdot * tau,
        }
    }
}

/// What a derivative needs of one rod position and velocity, computed once per point of the substep grid
/// (RK4 evaluates the midpoint twice and hands the end point on to the next substep): the reciprocal chamber
/// volumes [1/m³] (a multiply instead of a divide per derivative), `β ln(V_i/V_mid)` [Pa], and in force
/// control the non-hydraulic part of F (friction and end stop) [N].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Geometry {
    pub inv_v1: f64,
    pub inv_v2: f64,
    pub l1: f64,
    pub l2: f64,
    pub f_ext: f64,
}

/// `ln(1 + x)` for |x| ≤ 0.01 by its series to x⁷ (truncation ≤ x⁸/8 ≈ 1.3e-17, below rounding): a
/// fraction of the cost of a libm `ln`. A chamber volume changes by at most ~1 % within a communication step
/// (A·v·h/V_min = 0.03 m² · 1 m/s · 0.25 ms / 8e-4 m³ ≈ 0.9 % for the vertical actuator at full speed), so
/// the logarithms of a step's substep grid follow from the exact ones at the step start.
#[inline]
fn ln1p_small(x: f64) -> f64 {
    x * (1.0 + x * (-0.5 + x * (1.0 / 3.0 + x * (-0.25 + x * (0.2 + x * (-1.0 / 6.0 + x * (1.0 / 7.0)))))))
}

/// The exact chamber logarithms at the start of a communication step, from which [`Actuator::point`] expands
/// the grid points of that step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Anchor {
    yp: f64,
    inv_v1: f64,
    inv_v2: f64,
    l1: f64,
    l2: f64,
}

/// What the actuator shows at an instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outputs {
    /// Force on the attached body along the axis [N].
    pub force: f64,
    /// −∂F/∂y [N/m] and −∂F/∂ẏ [N·s/m] at fixed internal state.
    pub k: f64,
    pub c: f64,
    pub p1: f64,
    pub p2: f64,
    pub stop_engaged: bool,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Actuator {
    pub p: Params,
    pub valve: Valve,
    pub cyl: Cylinder,
    pub ctrl: Controller,
}

impl Actuator {
    /// Builds the model from checked parameters.
    pub fn new(p: Params) -> Result<Actuator, String> {
        p.validate()?;
        let kv = Valve::kv_from_rating(p.q_rated, p.dp_rated);
        let valve = Valve { kv, omega: 2.0 * std::f64::consts::PI * p.f_valve, zeta: p.zeta_valve, dp_eps: p.dp_eps };
        let cyl = Cylinder {
            area: p.area,
            stroke: p.stroke,
            v_dead: p.v_dead,
            beta: p.beta,
            c_leak: p.c_leak,
            f_coulomb: p.f_coulomb,
            b_visc: p.b_visc,
            v_eps: p.v_eps,
            k_stop: p.k_stop,
            c_stop: p.c_stop,
        };
        let dp_max = p.p_s - p.p_t;
        let ctrl = Controller {
            mode: p.control,
            kp: p.kp,
            ki: p.ki,
            kd: p.kd,
            kff: p.kff,
            kdp: p.kdp,
            kpf: p.kpf,
            kif: p.kif,
            kvf: p.kvf,
            w_d: 2.0 * std::f64::consts::PI * p.f_d,
            w_hp: 2.0 * std::f64::consts::PI * p.f_hp,
            v_max: kv * (0.5 * dp_max).sqrt() / p.area,
            f_max: dp_max * p.area,
            dp_max,
        };
        Ok(Actuator { p, valve, cyl, ctrl })
    }

    /// No-load rod speed at full spool opening [m/s].
    pub fn v_max(&self) -> f64 {
        self.ctrl.v_max
    }
    /// Largest hydraulic force (p_s − p_t)·A [N].
    pub fn f_max(&self) -> f64 {
        self.ctrl.f_max
    }

    #[inline]
    pub fn outputs(&self, s: &State, y: f64, v: f64) -> Outputs {
        let (p1, p2) = self.cyl.pressures(s.psi1, s.psi2, y);
        let (ff, dff) = self.cyl.friction(v);
        let stop = self.cyl.stop(y, v);
        Outputs {
            force: self.cyl.area * (p1 - p2) - ff + stop.force,
            k: self.cyl.oil_stiffness(y) + stop.k,
            c: dff + stop.c,
            p1,
            p2,
            stop_engaged: stop.engaged,
        }
    }

    /// Static equilibrium at rod position `y` at rest with command `r`: spool centred, p1 − p2 carrying the
    /// commanded force in force control (else 0), centred about the valve's null pressure (p_s + p_t)/2.
    pub fn equilibrium(&self, y: f64, r: f64) -> State {
        let pm = 0.5 * (self.p.p_s + self.p.p_t);
        let dp = if self.ctrl.mode == Mode::Force { r / self.cyl.area } else { 0.0 };
        let (psi1, psi2) = self.cyl.potentials(pm + 0.5 * dp, pm - 0.5 * dp, y);
        let mut s = State { xv: 0.0, vv: 0.0, psi1, psi2, ctrl: CtrlState::default() };
        let o = self.outputs(&s, y, 0.0);
        s.ctrl = self.ctrl.at_rest(&Measured { r, x: y, v: 0.0, force: o.force, dp: o.p1 - o.p2 });
        s
    }

    /// The exact chamber logarithms at rod position y.
    #[inline]
    pub fn anchor(&self, y: f64) -> Anchor {
        let (v1, v2) = self.cyl.volumes(y);
        let vm = self.cyl.v_mid();
        let b = self.cyl.beta;
        Anchor {
            yp: self.cyl.piston(y),
            inv_v1: 1.0 / v1,
            inv_v2: 1.0 / v2,
            l1: b * (v1 / vm).ln(),
            l2: b * (v2 / vm).ln(),
        }
    }

    /// Everything a derivative needs at rod position/velocity `d.y`, `d.v`, expanded from the step's anchor:
    /// `ln(V/V_mid) = ln(V0/V_mid) + ln(1 + ΔV/V0)` with the short series while |ΔV/V0| ≤ 0.01 (always, within
    /// a step, short of a rod faster than 1 m/s), else the exact logarithm.
    #[inline]
    pub fn point(&self, an: &Anchor, d: &ActuatorInputs) -> Geometry {
        let c = &self.cyl;
        let dv = c.area * (c.piston(d.y) - an.yp);
        let (x1, x2) = (dv * an.inv_v1, -dv * an.inv_v2);
        let (l1, l2, inv_v1, inv_v2) = if x1.abs() <= 0.01 && x2.abs() <= 0.01 {
            (
                an.l1 + c.beta * ln1p_small(x1),
                an.l2 + c.beta * ln1p_small(x2),
                an.inv_v1 / (1.0 + x1),
                an.inv_v2 / (1.0 + x2),
            )
        } else {
            let a = self.anchor(d.y);
            (a.l1, a.l2, a.inv_v1, a.inv_v2)
        };
        let f_ext = if self.ctrl.mode == Mode::Force {
            let stop = c.stop(d.y, d.v);
            stop.force - c.friction(d.v).0
        } else {
            0.0
        };
        Geometry { inv_v1, inv_v2, l1, l2, f_ext }
    }

    /// Everything a derivative needs at rod motion `d`, from scratch.
    #[inline]
    pub fn geometry(&self, d: &ActuatorInputs) -> Geometry {
        self.point(&self.anchor(d.y), d)
    }

    /// Time derivative of the state for the rod motion and command `d`.
    #[inline]
    pub fn derivative(&self, s: &State, d: &ActuatorInputs) -> State {
        self.derivative_in(s, d, &self.geometry(d))
    }

    /// [`Actuator::derivative`] with the grid point's [`Geometry`] already computed.
    #[inline]
    pub fn derivative_in(&self, s: &State, d: &ActuatorInputs, g: &Geometry) -> State {
        let (p1, p2) = (s.psi1 - g.l1, s.psi2 - g.l2);
        let dp = p1 - p2;
        // The force (friction, stops) is only measured by the force loop.
        let force = self.cyl.area * dp + g.f_ext;
        let m = Measured { r: d.r, x: d.y, v: d.v, force, dp };
        let u = self.ctrl.command(&s.ctrl, &m);
        let (q1, q2) = self.valve.flows(s.xv, p1, p2, self.p.p_s, self.p.p_t);
        let ql = self.cyl.c_leak * dp;
        State {
            xv: s.vv,
            vv: self.valve.spool_accel(u, s.xv, s.vv),
            psi1: self.cyl.beta * (q1 - ql) * g.inv_v1,
            psi2: self.cyl.beta * (ql - q2) * g.inv_v2,
            ctrl: self.ctrl.derivative(&s.ctrl, &m, u),
        }
    }

    /// One classical RK4 step of size h from τ0 along the step inputs; `g0` is the grid point at τ0, the one at
    /// τ0 + h is returned with the new state for the next substep.
    #[inline]
    pub fn rk4(&self, s: &State, inp: &StepInputs, an: &Anchor, tau0: f64, h: f64, g0: &Geometry) -> (State, Geometry) {
        let (d0, dm, d1) = (inp.at(tau0), inp.at(tau0 + 0.5 * h), inp.at(tau0 + h));
        let (gm, g1) = (self.point(an, &dm), self.point(an, &d1));
        let k1 = self.derivative_in(s, &d0, g0);
        let k2 = self.derivative_in(&s.axpy(0.5 * h, &k1), &dm, &gm);
        let k3 = self.derivative_in(&s.axpy(0.5 * h, &k2), &dm, &gm);
        let k4 = self.derivative_in(&s.axpy(h, &k3), &d1, &g1);
        let (a, d1, d2, d3, d4) = (s.to_array(), k1.to_array(), k2.to_array(), k3.to_array(), k4.to_array());
        let mut o = [0.0; N];
        for i in 0..N {
            o[i] = a[i] + h / 6.0 * (d1[i] + 2.0 * (d2[i] + d3[i]) + d4[i]);
        }
        (State::from_array(&o), g1)
    }

    /// Substeps for a communication step `h`: the fewest equal ones no longer than `h_int`, and enough for
    /// RK4 stability (h·λ ≤ 2 < 2.78) against the fastest chamber mode, the relaxation of a chamber pressure
    /// through the open metering edge and the leak, λ ≤ β (K_v |x_v| / √Δp_ε + 2 C_leak) / V_min (the steepest
    /// slope of √s is 1/√Δp_ε). That bound matters when a chamber sits at supply or return pressure with the
    /// spool open (a blocked, saturated actuator); near null it is far below 1/h_int. It depends on the state
    /// at the step start only, so a step stays reproducible bit for bit.
    pub fn substeps(&self, s: &State, inp: &StepInputs, h: f64) -> usize {
        let n_acc = ((h / self.p.h_int) * (1.0 - 1e-12)).ceil().max(1.0);
        let (a1, a2) = self.cyl.volumes(inp.y);
        let (b1, b2) = self.cyl.volumes(inp.at(h).y);
        let v_min = a1.min(a2).min(b1).min(b2);
        // The spool can move further during the step; a quarter opening margin covers 0.25 ms of a 100 Hz valve.
        let open = (s.xv.abs() + 0.25).min(1.0);
        let lam = self.cyl.beta * (self.valve.kv * open / self.valve.dp_eps.sqrt() + 2.0 * self.cyl.c_leak) / v_min;
        let n_stab = (h * lam / 2.0).ceil();
        n_acc.max(n_stab).min(1e6) as usize
    }

    /// Advances the state over a communication step `h` with the polynomial inputs.
    pub fn advance(&self, s: &State, inp: &StepInputs, h: f64) -> State {
        let n = self.substeps(s, inp, h);
        let dt = h / n as f64;
        let mut x = *s;
        let d0 = inp.at(0.0);
        let an = self.anchor(d0.y);
        let mut g = self.point(&an, &d0);
        for i in 0..n {
            (x, g) = self.rk4(&x, inp, &an, i as f64 * dt, dt, &g);
        }
        x
    }
}
