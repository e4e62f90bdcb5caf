//! Shared helpers: the packaged modal file, instances at chosen parameters, value references by name.
#![allow(dead_code)]
use fmi_export::{Instance, Resources, Status};
use rr_carbody::CarBody;
use std::collections::HashMap;
use std::path::PathBuf;

pub const H: f64 = 2.5e-4;

pub fn resources() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("resources")
}

pub fn file() -> carbody::ModalFile {
    carbody::ModalFile::read(&resources().join("modal.json")).expect("packaged modal file")
}

pub struct Fmu {
    pub i: Instance<CarBody>,
    pub vr: HashMap<String, u32>,
    pub t: f64,
}

impl Fmu {
    /// Instantiated, parameters set, initialised with `inputs` (name, value) set in initialization mode.
    pub fn new(params: &[(&str, f64)], strings: &[(&str, &str)], inputs: &[(&str, f64)]) -> Fmu {
        let mut i =
            Instance::<CarBody>::new("carbody", None, Resources::at(resources()), None, false).expect("instantiate");
        let vr: HashMap<String, u32> = i.variables().iter().map(|v| (v.name.clone(), v.vr)).collect();
        for (n, x) in params {
            assert_eq!(i.set_real(&[vr[*n]], &[*x]), Status::Ok, "{n}");
        }
        for (n, s) in strings {
            assert_eq!(i.set_string(&[vr[*n]], &[*s]), Status::Ok, "{n}");
        }
        assert_eq!(i.setup_experiment(None, 0.0, None), Status::Ok);
        assert_eq!(i.enter_initialization_mode(), Status::Ok);
        for (n, x) in inputs {
            assert_eq!(i.set_real(&[vr[*n]], &[*x]), Status::Ok, "{n}");
        }
        assert_eq!(i.exit_initialization_mode(), Status::Ok);
        Fmu { i, vr, t: 0.0 }
    }
    pub fn set(&mut self, name: &str, x: f64) {
        assert_eq!(self.i.set_real(&[self.vr[name]], &[x]), Status::Ok, "{name}");
    }
    pub fn get(&mut self, name: &str) -> f64 {
        let mut y = [0.0];
        assert_eq!(self.i.get_real(&[self.vr[name]], &mut y), Status::Ok, "{name}");
        y[0]
    }
    pub fn step(&mut self) {
        assert_eq!(self.i.do_step(self.t, H, true), Status::Ok);
        self.t += H;
    }
    pub fn names(&self, prefix: &str) -> Vec<String> {
        let mut v: Vec<String> =
            self.i.variables().iter().filter(|v| v.name.starts_with(prefix)).map(|v| v.name.clone()).collect();
        v.sort();
        v
    }
}

/// Closed-form response of q̈ + 2ζωq̇ + ω²q = f (constant) from (q0, v0) after time t; ω² = 0 is the double
/// integrator. Independent of the FMU's matrix-exponential discretisation.
pub fn analytic(w2: f64, zeta: f64, q0: f64, v0: f64, f: f64, t: f64) -> (f64, f64) {
    if w2 == 0.0 {
        assert_eq!(zeta, 0.0);
        return (q0 + v0 * t + 0.5 * f * t * t, v0 + f * t);
    }
    let w = w2.sqrt();
    let s = zeta * w;
    let wd = w * (1.0 - zeta * zeta).sqrt();
    let (x0, qs) = (q0 - f / w2, f / w2);
    let e = (-s * t).exp();
    let (sn, cs) = (wd * t).sin_cos();
    (qs + e * (x0 * cs + (v0 + s * x0) / wd * sn), e * (v0 * cs - (w2 * x0 + s * v0) / wd * sn))
}
