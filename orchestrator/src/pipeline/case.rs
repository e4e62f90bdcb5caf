//! The `[pipeline]` table of a case file (docs/pipeline.md): where the line record comes from, which of its
//! channels are iterated on the rig and which are only compared, the iteration settings and the convergence
//! target the summary is judged by.
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// `[pipeline]`; every key optional.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct PipelineCase {
    /// `"generate"` (the line generator, `[line]` table) or the path of the user's record (RPC III or CSV),
    /// relative to the case file.
    #[serde(default = "d_line")]
    pub(crate) line: String,
    /// Length of a generated record [h].
    #[serde(default = "d_hours")]
    pub(crate) hours: f64,
    /// Line channels the drives are iterated against (one rig response each).
    #[serde(default = "d_targets")]
    pub(crate) targets: Vec<String>,
    /// Line channels recorded on the rig and compared with the target, not iterated (weight 0).
    #[serde(default = "d_validation")]
    pub(crate) validation: Vec<String>,
    /// Rig response of a line channel, where the default rule (docs/pipeline.md) does not fit.
    #[serde(default)]
    pub(crate) responses: BTreeMap<String, String>,
    /// Identification: `"level-matched"` (a short probe at the `[noise]` level, the first drive from its FRF,
    /// then the `[noise]` duration of noise whose RMS and spectrum per actuator follow that drive) or
    /// `"noise"` (the `[noise]` table's noise alone).
    #[serde(default = "d_identification")]
    pub(crate) identification: String,
    /// Length of the level-matched identification's probe noise [s].
    #[serde(default = "d_probe_s")]
    pub(crate) probe_s: f64,
    /// Share of the level-matched noise's variance in a white in-band part (0 … 1).
    #[serde(default = "d_level_floor")]
    pub(crate) level_floor: f64,
    /// Smoothing of the first drive's spectrum for the level-matched noise [Hz].
    #[serde(default = "d_level_smooth_hz")]
    pub(crate) level_smooth_hz: f64,
    /// RMS of the level-matched noise per actuator relative to the first drive's (α = 1).
    #[serde(default = "d_level_scale")]
    pub(crate) level_scale: f64,
    /// The level-matched drives keep the first drive's cross-spectra between actuators (its bounce, pitch,
    /// roll and lateral patterns) plus an independent part of `level_independent` times each one's own
    /// spectrum (true), or are independent (false).
    #[serde(default = "d_true")]
    pub(crate) level_correlated: bool,
    #[serde(default = "d_level_independent")]
    pub(crate) level_independent: f64,
    /// Passes played at most.
    #[serde(default = "d_passes")]
    pub(crate) passes: usize,
    /// First-drive gain α and update gain β.
    #[serde(default = "d_alpha")]
    pub(crate) alpha: f64,
    #[serde(default = "d_beta")]
    pub(crate) beta: f64,
    /// The iteration stops early when every target channel's error is below this (fraction).
    #[serde(default = "d_tol")]
    pub(crate) tol: f64,
    /// Control band of the inverse and of the errors [Hz].
    #[serde(default = "d_band")]
    pub(crate) band: [f64; 2],
    /// Cosine edges of the band [Hz].
    #[serde(default = "d_taper")]
    pub(crate) taper_hz: f64,
    /// Regularisation of the inverse: `tikhonov:EPS`, `truncation:KAPPA` or `none`.
    #[serde(default = "d_reg")]
    pub(crate) reg: String,
    /// Ramp in and out of every drive [s].
    #[serde(default = "d_ramp")]
    pub(crate) ramp_s: f64,
    /// Per-channel gains (true) or the paper's worst-channel law (false).
    #[serde(default = "d_true")]
    pub(crate) per_channel: bool,
    /// Line channel the coupler actuator plays as it was recorded during every pass (not iterated); unset:
    /// `FC` when the record has it, `""`: none.
    #[serde(default)]
    pub(crate) coupler: Option<String>,
    /// Inner edges [Hz] splitting the update into bands, each with its own back-off per channel
    /// (`twr::iterate::BandGains`, crossovers 0.5 Hz wide); empty: one band.
    #[serde(default)]
    pub(crate) band_edges: Vec<f64>,
    /// Every pass updates the FRF it inverts from the passes' own drives and responses (`twr::ModelUpdate`
    /// defaults), or the identified FRF is inverted throughout (false).
    #[serde(default = "d_true")]
    pub(crate) model_update: bool,
    /// Convergence target: every target channel below `target_goal` and every validation channel below
    /// `validation_goal` (RMS error in the control band, fractions) within `goal_passes` passes.
    #[serde(default = "d_target_goal")]
    pub(crate) target_goal: f64,
    #[serde(default = "d_validation_goal")]
    pub(crate) validation_goal: f64,
    #[serde(default = "d_goal_passes")]
    pub(crate) goal_passes: usize,
}

fn d_line() -> String {
    "generate".into()
}
fn d_hours() -> f64 {
    0.25
}
fn d_targets() -> Vec<String> {
    ["AZN11", "AZN12", "AZN21", "AZN22", "AYN1", "AYN2"].map(String::from).to_vec()
}
fn d_validation() -> Vec<String> {
    ["SZ02", "SZ121", "SZ122", "SH1"].map(String::from).to_vec()
}
fn d_identification() -> String {
    "level-matched".into()
}
fn d_probe_s() -> f64 {
    120.0
}
fn d_level_floor() -> f64 {
    0.01
}
fn d_level_smooth_hz() -> f64 {
    0.25
}
fn d_level_independent() -> f64 {
    0.25
}
fn d_level_scale() -> f64 {
    1.0
}
fn d_passes() -> usize {
    9
}
fn d_alpha() -> f64 {
    0.7
}
fn d_beta() -> f64 {
    0.8
}
fn d_tol() -> f64 {
    0.01
}
/// 0.75–30 Hz with 0.25 Hz edges: no weight below 0.5 Hz. With the library's 0.5 Hz edges below 0.5 Hz the
/// first drive of a line target put 59 % of its variance below 0.5 Hz (9.5 mm of the 12.7 mm a rigid body
/// needs) for 0.3 % of the target's variance there (docs/pipeline.md, "Control band").
fn d_band() -> [f64; 2] {
    [0.75, 30.0]
}
fn d_taper() -> f64 {
    0.25
}
fn d_reg() -> String {
    "tikhonov:1e-3".into()
}
fn d_ramp() -> f64 {
    1.0
}
fn d_true() -> bool {
    true
}
/// The acceptance figures of the virtual rig: accelerations < 6 %, gauges < 13 % within 9 passes.
fn d_target_goal() -> f64 {
    0.06
}
fn d_validation_goal() -> f64 {
    0.13
}
fn d_goal_passes() -> usize {
    9
}

impl Default for PipelineCase {
    fn default() -> Self {
        toml::from_str("").expect("every key has a default")
    }
}

impl PipelineCase {
    /// Checks the values; errors name the key.
    pub(crate) fn check(&self) -> Result<(), String> {
        let pos = |v: f64, k: &str| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(format!("[pipeline] {k} = {v}: must be positive"))
            }
        };
        pos(self.hours, "hours")?;
        pos(self.alpha, "alpha")?;
        pos(self.beta, "beta")?;
        pos(self.ramp_s, "ramp_s")?;
        pos(self.probe_s, "probe_s")?;
        pos(self.level_scale, "level_scale")?;
        if !["level-matched", "noise"].contains(&self.identification.as_str()) {
            return Err(format!(
                "[pipeline] identification = \"{}\": expected \"level-matched\" or \"noise\"",
                self.identification
            ));
        }
        if !(0.0..=1.0).contains(&self.level_floor) {
            return Err(format!("[pipeline] level_floor = {}: must be within 0 … 1", self.level_floor));
        }
        if !(self.level_independent.is_finite() && self.level_independent >= 0.0) {
            return Err(format!("[pipeline] level_independent = {}: must be ≥ 0", self.level_independent));
        }
        if !(self.level_smooth_hz.is_finite() && self.level_smooth_hz >= 0.0) {
            return Err(format!("[pipeline] level_smooth_hz = {}: must be ≥ 0", self.level_smooth_hz));
        }
        pos(self.target_goal, "target_goal")?;
        pos(self.validation_goal, "validation_goal")?;
        if !(self.tol.is_finite() && self.tol >= 0.0) {
            return Err(format!("[pipeline] tol = {}: must be ≥ 0", self.tol));
        }
        if !(self.taper_hz.is_finite() && self.taper_hz >= 0.0) {
            return Err(format!("[pipeline] taper_hz = {}: must be ≥ 0", self.taper_hz));
        }
        if self.passes == 0 {
            return Err("[pipeline] passes = 0: at least one pass".into());
        }
        if self.goal_passes == 0 {
            return Err("[pipeline] goal_passes = 0: at least one pass".into());
        }
        let [lo, hi] = self.band;
        if !(lo >= 0.0 && hi > lo && hi.is_finite()) {
            return Err(format!("[pipeline] band = [{lo}, {hi}]: need 0 ≤ LO < HI [Hz]"));
        }
        if self.targets.is_empty() {
            return Err("[pipeline] targets: at least one line channel to iterate against".into());
        }
        let mut seen = std::collections::BTreeSet::new();
        for c in self.targets.iter().chain(&self.validation) {
            if !seen.insert(c) {
                return Err(format!("[pipeline] channel {c} is named twice in targets / validation"));
            }
        }
        for c in &seen {
            self.response_of(c)?;
        }
        if let Some(k) = self.responses.keys().find(|k| !seen.contains(k)) {
            return Err(format!("[pipeline] responses.{k}: {k} is neither a target nor a validation channel"));
        }
        Ok(())
    }

    /// The rig response variable recorded for line channel `name`: the `responses` table, else the default
    /// rule — body accelerations `car.acc.NAME`, gauges `car.stress.NAME`, bolster accelerations B1–B6 the
    /// bolsters' `acc.zl`, `acc.zr`, `acc.y` (A end, then B end).
    pub(crate) fn response_of(&self, name: &str) -> Result<String, String> {
        if let Some(r) = self.responses.get(name) {
            return Ok(r.clone());
        }
        let bolster = ["bol_a.acc.zl", "bol_a.acc.zr", "bol_a.acc.y", "bol_b.acc.zl", "bol_b.acc.zr", "bol_b.acc.y"];
        if let Some(k) = name.strip_prefix('B').and_then(|d| d.parse::<usize>().ok()).filter(|k| (1..=6).contains(k)) {
            return Ok(bolster[k - 1].into());
        }
        if name.starts_with("AZN") || name.starts_with("AYN") {
            return Ok(format!("car.acc.{name}"));
        }
        if name.starts_with("SZ") || name.starts_with("SH") {
            return Ok(format!("car.stress.{name}"));
        }
        Err(format!(
            "[pipeline]: no rig response for line channel {name}; name one in [pipeline.responses] ({name} = \"component.variable\")"
        ))
    }

    /// The inverse's regularisation.
    pub(crate) fn regularisation(&self) -> Result<::twr::inverse::Regularisation, String> {
        use ::twr::inverse::Regularisation;
        let s = &self.reg;
        let (k, v) = s.split_once(':').unwrap_or((s, ""));
        let num = || -> Result<f64, String> {
            let x: f64 = v.parse().map_err(|_| format!("[pipeline] reg = \"{s}\": '{v}' is not a number"))?;
            if x.is_finite() && x > 0.0 {
                Ok(x)
            } else {
                Err(format!("[pipeline] reg = \"{s}\": the parameter must be positive"))
            }
        };
        match k {
            "none" => Ok(Regularisation::None),
            "tikhonov" => Ok(Regularisation::Tikhonov { eps: num()? }),
            "truncation" => Ok(Regularisation::Truncation { kappa: num()? }),
            _ => Err(format!("[pipeline] reg = \"{s}\": expected tikhonov:EPS, truncation:KAPPA or none")),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_rules_and_refusals() {
        let c = PipelineCase::default();
        c.check().unwrap();
        assert_eq!(c.response_of("AZN11").unwrap(), "car.acc.AZN11");
        assert_eq!(c.response_of("SH1").unwrap(), "car.stress.SH1");
        assert_eq!(c.response_of("B4").unwrap(), "bol_b.acc.zl");
        assert!(c.response_of("FC").unwrap_err().contains("[pipeline.responses]"));
        let e = toml::from_str::<PipelineCase>("pases = 3").unwrap_err().to_string();
        assert!(e.contains("pases"), "{e}");
        let c: PipelineCase = toml::from_str("passes = 0").unwrap();
        assert!(c.check().unwrap_err().contains("passes"));
        let c: PipelineCase = toml::from_str("targets = [\"AZN11\"]\nvalidation = [\"AZN11\"]").unwrap();
        assert!(c.check().unwrap_err().contains("twice"));
        let c: PipelineCase = toml::from_str("reg = \"tikhonov:x\"").unwrap();
        assert!(c.regularisation().unwrap_err().contains("reg"));
    }
}
