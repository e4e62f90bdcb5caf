//! Test harness: an in-process rr_bolster instance addressed by variable names, actuator emulation and a
//! rigid car-body end coupled at the communication step.
#![allow(dead_code)]
use fmi_export::{Instance, Resources, Status};
use rr_bolster::Bolster;
use std::collections::HashMap;

pub const H: f64 = 2.5e-4;

pub struct Rig {
    pub inst: Instance<Bolster>,
    vrs: HashMap<String, u32>,
    pub t: f64,
}

impl Rig {
    /// Instantiates, sets `params` (and string `end`), initializes. Panics on any non-Ok status.
    pub fn new(params: &[(&str, f64)]) -> Rig {
        let mut r = Rig::instantiate();
        for (n, x) in params {
            assert_eq!(r.try_set(n, *x), Status::Ok, "setting {n}");
        }
        assert_eq!(r.inst.enter_initialization_mode(), Status::Ok);
        assert_eq!(r.inst.exit_initialization_mode(), Status::Ok);
        r
    }
    pub fn instantiate() -> Rig {
        let inst = Instance::<Bolster>::new("test", None, Resources::none(), None, false).expect("instantiate");
        let vrs = inst
            .variables()
            .iter()
            .filter(|v| v.kind == fmi_export::Kind::Real)
            .map(|v| (v.name.clone(), v.vr))
            .collect();
        Rig { inst, vrs, t: 0.0 }
    }
    pub fn vr(&self, name: &str) -> u32 {
        *self.vrs.get(name).unwrap_or_else(|| panic!("no Real variable '{name}'"))
    }
    pub fn try_set(&mut self, name: &str, x: f64) -> Status {
        let vr = self.vr(name);
        self.inst.set_real(&[vr], &[x])
    }
    pub fn set(&mut self, name: &str, x: f64) {
        assert_eq!(self.try_set(name, x), Status::Ok, "set {name} = {x}");
    }
    pub fn get(&mut self, name: &str) -> f64 {
        let vr = self.vr(name);
        let mut out = [0.0];
        assert_eq!(self.inst.get_real(&[vr], &mut out), Status::Ok, "get {name}");
        out[0]
    }
    pub fn step(&mut self) {
        assert_eq!(self.inst.do_step(self.t, H, true), Status::Ok, "doStep at t = {}", self.t);
        self.t += H;
    }
    /// Displacement-controlled actuator `a` ("zl", "y", ...) holding its attachment at `x0`: an oil column of
    /// stiffness `k` and damping `c`, sent as F = −k (x − x0) − c v with its K and C (what rr_actuator outputs),
    /// and the motion (x, v) that F refers to as `x_meas`, `v_meas`.
    pub fn hold(&mut self, a: &str, x0: f64, k: f64, c: f64) {
        let x = self.get(&format!("act.{a}.x"));
        let v = self.get(&format!("act.{a}.v"));
        self.set(&format!("act.{a}.F"), -k * (x - x0) - c * v);
        self.set(&format!("act.{a}.K"), k);
        self.set(&format!("act.{a}.C"), c);
        self.set(&format!("act.{a}.x_meas"), x);
        self.set(&format!("act.{a}.v_meas"), v);
    }
    /// Sets the body at the center plate and side bearings to a rigid-body pose: heave `z`, roll `phi` (about
    /// +x, through the plate center), lateral `y`, and their rates.
    pub fn body_pose(&mut self, z: f64, vz: f64, phi: f64, vphi: f64, y: f64, vy: f64) {
        self.body_pose_about(0.0, z, vz, phi, vphi, y, vy)
    }
    /// As [`Rig::body_pose`], rolling about the axis at lateral position `yc`.
    #[allow(clippy::too_many_arguments)]
    pub fn body_pose_about(&mut self, yc: f64, z: f64, vz: f64, phi: f64, vphi: f64, y: f64, vy: f64) {
        let r = self.get("cp.r");
        let s = self.get("sb.y");
        for (i, dy) in [(1, 0.0), (2, r), (3, 0.0), (4, -r)] {
            let dy = dy - yc;
            self.set(&format!("body.cp{i}.z"), z + phi * dy);
            self.set(&format!("body.cp{i}.vz"), vz + vphi * dy);
        }
        for (n, dy) in [("sbl", s), ("sbr", -s)] {
            let dy = dy - yc;
            self.set(&format!("body.{n}.z"), z + phi * dy);
            self.set(&format!("body.{n}.vz"), vz + vphi * dy);
        }
        self.set("body.cp.y", y);
        self.set("body.cp.vy", vy);
    }
    /// Sum of the vertical forces on the body.
    pub fn body_fz(&mut self) -> f64 {
        (1..=4).map(|i| self.get(&format!("cp{i}.Fz"))).sum::<f64>() + self.get("sbl.Fz") + self.get("sbr.Fz")
    }
}

/// Least-squares slope of y over x.
pub fn slope(xs: &[f64], ys: &[f64]) -> f64 {
    let n = xs.len() as f64;
    let mx = xs.iter().sum::<f64>() / n;
    let my = ys.iter().sum::<f64>() / n;
    let sxy: f64 = xs.iter().zip(ys).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = xs.iter().map(|x| (x - mx) * (x - mx)).sum();
    sxy / sxx
}
