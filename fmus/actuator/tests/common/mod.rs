//! Test harness: the actuator driving a rigid mass (optionally on a spring to ground), integrated as one
//! monolithic ODE by RK4 so the tests see the model's physics without co-simulation coupling error; a small
//! complex type for the hand-derived linear transfer functions; sine correlation.
#![allow(dead_code)]
use actuator::{Actuator, ActuatorInputs, Params, State};

/// Actuator + load `m ÿ = F − k_load·y − c_load·ẏ`.
pub struct Rig {
    pub act: Actuator,
    pub s: State,
    pub y: f64,
    pub v: f64,
    pub m: f64,
    pub k_load: f64,
    pub t: f64,
}

impl Rig {
    pub fn new(p: Params, m: f64, k_load: f64, r0: f64) -> Rig {
        let act = Actuator::new(p).unwrap();
        let s = act.equilibrium(0.0, r0);
        Rig { act, s, y: 0.0, v: 0.0, m, k_load, t: 0.0 }
    }

    fn deriv(&self, s: &State, y: f64, v: f64, r: f64) -> (State, f64, f64) {
        let d = ActuatorInputs { y, v, r };
        let ds = self.act.derivative(s, &d);
        let f = self.act.outputs(s, y, v).force;
        (ds, v, (f - self.k_load * y) / self.m)
    }

    /// One RK4 step of the coupled system with the command `r(t)`.
    pub fn step(&mut self, dt: f64, r: &dyn Fn(f64) -> f64) {
        let t = self.t;
        let add = |s: &State, h: f64, d: &State| {
            let (a, b) = (s.to_array(), d.to_array());
            let mut o = [0.0; actuator::actuator::N];
            for i in 0..o.len() {
                o[i] = a[i] + h * b[i];
            }
            State::from_array(&o)
        };
        let (k1, y1, v1) = self.deriv(&self.s, self.y, self.v, r(t));
        let (k2, y2, v2) =
            self.deriv(&add(&self.s, dt / 2.0, &k1), self.y + dt / 2.0 * y1, self.v + dt / 2.0 * v1, r(t + dt / 2.0));
        let (k3, y3, v3) =
            self.deriv(&add(&self.s, dt / 2.0, &k2), self.y + dt / 2.0 * y2, self.v + dt / 2.0 * v2, r(t + dt / 2.0));
        let (k4, y4, v4) = self.deriv(&add(&self.s, dt, &k3), self.y + dt * y3, self.v + dt * v3, r(t + dt));
        let (a, d1, d2, d3, d4) = (self.s.to_array(), k1.to_array(), k2.to_array(), k3.to_array(), k4.to_array());
        let mut o = [0.0; actuator::actuator::N];
        for i in 0..o.len() {
            o[i] = a[i] + dt / 6.0 * (d1[i] + 2.0 * (d2[i] + d3[i]) + d4[i]);
        }
        self.s = State::from_array(&o);
        self.y += dt / 6.0 * (y1 + 2.0 * (y2 + y3) + y4);
        self.v += dt / 6.0 * (v1 + 2.0 * (v2 + v3) + v4);
        self.t += dt;
    }

    pub fn force(&self) -> f64 {
        self.act.outputs(&self.s, self.y, self.v).force
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cx(pub f64, pub f64);

impl Cx {
    pub fn re(x: f64) -> Cx {
        Cx(x, 0.0)
    }
    pub fn abs(self) -> f64 {
        self.0.hypot(self.1)
    }
    pub fn arg(self) -> f64 {
        self.1.atan2(self.0)
    }
    pub fn db(self) -> f64 {
        20.0 * self.abs().log10()
    }
    pub fn inv(self) -> Cx {
        let d = self.0 * self.0 + self.1 * self.1;
        Cx(self.0 / d, -self.1 / d)
    }
}
impl std::ops::Add for Cx {
    type Output = Cx;
    fn add(self, o: Cx) -> Cx {
        Cx(self.0 + o.0, self.1 + o.1)
    }
}
impl std::ops::Sub for Cx {
    type Output = Cx;
    fn sub(self, o: Cx) -> Cx {
        Cx(self.0 - o.0, self.1 - o.1)
    }
}
impl std::ops::Mul for Cx {
    type Output = Cx;
    fn mul(self, o: Cx) -> Cx {
        Cx(self.0 * o.0 - self.1 * o.1, self.0 * o.1 + self.1 * o.0)
    }
}
impl std::ops::Div for Cx {
    type Output = Cx;
    fn div(self, o: Cx) -> Cx {
        let d = o.0 * o.0 + o.1 * o.1;
        Cx((self.0 * o.0 + self.1 * o.1) / d, (self.1 * o.0 - self.0 * o.1) / d)
    }
}
impl std::ops::Mul<Cx> for f64 {
    type Output = Cx;
    fn mul(self, o: Cx) -> Cx {
        Cx(self * o.0, self * o.1)
    }
}

/// Complex amplitude of the component of `x` (sampled at `dt`) at frequency `f` [Hz] (DFT at one frequency).
pub fn phasor(x: &[f64], dt: f64, f: f64) -> Cx {
    let w = 2.0 * std::f64::consts::PI * f * dt;
    // Rotating unit phasor, re-anchored every 1024 samples to keep rounding from accumulating.
    let (mut re, mut im) = (0.0, 0.0);
    let (c1, s1) = (w.cos(), w.sin());
    let (mut c, mut s) = (1.0, 0.0);
    for (i, &v) in x.iter().enumerate() {
        if i % 1024 == 0 {
            let a = w * i as f64;
            (c, s) = (a.cos(), a.sin());
        }
        re += v * c;
        im -= v * s;
        (c, s) = (c * c1 - s * s1, s * c1 + c * s1);
    }
    Cx(re, im)
}

/// Wraps a phase difference into (−π, π].
pub fn wrap(p: f64) -> f64 {
    let tau = 2.0 * std::f64::consts::PI;
    let mut x = p % tau;
    if x > std::f64::consts::PI {
        x -= tau;
    }
    if x <= -std::f64::consts::PI {
        x += tau;
    }
    x
}

/// `sqrt_s` of docs/actuator.md, written out here so the expected numbers do not call the model's code.
pub fn sqrt_s(dp: f64, eps: f64) -> f64 {
    dp / (dp * dp + eps * eps).powf(0.25)
}
