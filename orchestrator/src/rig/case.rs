//! The `[rig]` table of a case file (docs/case.md), read through the one case-file schema (`crate::case`).
use super::{LoadCase, RigSettings};
use cosim::coupling::InputApprox;
use cosim::execution::{AlgorithmChoice, AlgorithmName};
use serde::Deserialize;

#[derive(Debug, Default, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RigCase {
    /// Radial center-plate clearance [m]: 1e-3 (after the fix, default) or 2e-3 (as built).
    pub(crate) gap_m: Option<f64>,
    /// "loaded" (default) or "empty".
    pub(crate) load: Option<String>,
    /// Communication step [s] (default 1.25e-4, the measured stable step; docs/rig.md).
    pub(crate) step_s: Option<f64>,
    /// "gauss-seidel" (default) or "jacobi".
    pub(crate) algorithm: Option<String>,
    /// "hold" or "linear" input approximation (default: hold for jacobi, linear for gauss-seidel).
    pub(crate) inputs: Option<String>,
    /// Factor on the car body's elastic stiffness (default 1; 0.95 for stiffness −5 %).
    pub(crate) body_stiffness_factor: Option<f64>,
    /// Factor on the car body's modal damping ratios (default 1).
    pub(crate) body_damping_factor: Option<f64>,
}

impl RigCase {
    /// The settings, defaults filled in; errors name the key.
    pub fn settings(&self) -> Result<RigSettings, String> {
        let d = RigSettings::default();
        let gap = self.gap_m.unwrap_or(d.gap);
        if !(gap.is_finite() && gap >= 0.0) {
            return Err(format!("[rig] gap_m = {gap}: must be a clearance >= 0 m"));
        }
        let step = self.step_s.unwrap_or(d.step);
        if !(step.is_finite() && step > 0.0) {
            return Err(format!("[rig] step_s = {step}: must be > 0 s"));
        }
        // the master counts time in whole nanoseconds: a step must be one, and not round to none
        match cosim::time::Duration::from_secs("step_s", step) {
            Ok(h) if h.0 > 0 => {}
            Ok(_) => return Err(format!("[rig] step_s = {step:e} s rounds to 0 ns; the step must be at least 1 ns")),
            Err(cosim::time::TimeError::NotATick { nearest, .. }) => {
                return Err(format!(
                    "[rig] step_s = {step:e} s is not a whole number of nanoseconds (nearest: {nearest} ns)"
                ))
            }
            Err(e) => return Err(format!("[rig] {e}")),
        }
        let load = match &self.load {
            None => d.load,
            Some(s) => LoadCase::parse(s).map_err(|e| format!("[rig] {e}"))?,
        };
        let inputs = self
            .inputs
            .as_deref()
            .map(str::parse::<InputApprox>)
            .transpose()
            .map_err(|e| format!("[rig] inputs: {e}"))?;
        let algorithm = match self.algorithm.as_deref() {
            None => match inputs {
                None => d.algorithm,
                Some(i) => AlgorithmChoice::GaussSeidel(i),
            },
            Some(name) => {
                let name = name.parse::<AlgorithmName>().map_err(|e| format!("[rig] {e}"))?;
                AlgorithmChoice::fixed_step(name, inputs)
                    .map_err(|e| format!("[rig] algorithm: {e} (the rig runs at a fixed step)"))?
            }
        };
        let body_stiffness = self.body_stiffness_factor.unwrap_or(d.body_stiffness);
        if !(body_stiffness.is_finite() && body_stiffness > 0.0) {
            return Err(format!("[rig] body_stiffness_factor = {body_stiffness}: must be a factor > 0"));
        }
        let body_damping = self.body_damping_factor.unwrap_or(d.body_damping);
        if !(body_damping.is_finite() && body_damping >= 0.0) {
            return Err(format!("[rig] body_damping_factor = {body_damping}: must be a factor >= 0"));
        }
        Ok(RigSettings { gap, load, step, algorithm, body_stiffness, body_damping })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_and_refusals() {
        let s = RigCase::default().settings().unwrap();
        assert_eq!(s, RigSettings::default());
        let c: RigCase =
            toml::from_str("gap_m = 2e-3\nload = \"empty\"\nstep_s = 2.5e-4\nalgorithm = \"jacobi\"\n").unwrap();
        let s = c.settings().unwrap();
        assert_eq!((s.gap, s.load, s.step), (2e-3, LoadCase::Empty, 2.5e-4));
        assert_eq!(s.algorithm, AlgorithmChoice::Jacobi(InputApprox::Hold));
        let c: RigCase = toml::from_str("body_stiffness_factor = 0.95\nbody_damping_factor = 1.5\n").unwrap();
        let s = c.settings().unwrap();
        assert_eq!((s.body_stiffness, s.body_damping), (0.95, 1.5));
        for (text, key) in [
            ("gap_m = -1.0", "gap_m"),
            ("step_s = 0.0", "step_s"),
            ("step_s = 1e-16", "step_s = 1e-16 s rounds to 0 ns"),
            ("step_s = 1e-12", "step_s = 1e-12 s is not a whole number of nanoseconds (nearest: 0 ns)"),
            ("load = \"full\"", "load"),
            ("algorithm = \"variable\"", "algorithm"),
            ("inputs = \"cubic\"", "inputs"),
            ("body_stiffness_factor = 0.0", "body_stiffness_factor"),
            ("body_damping_factor = -1.0", "body_damping_factor"),
        ] {
            let c: RigCase = toml::from_str(text).unwrap();
            let e = c.settings().unwrap_err();
            assert!(e.contains(key), "{text}: {e}");
        }
        assert!(toml::from_str::<RigCase>("gap = 1e-3").is_err(), "unknown key refused");
    }
}
