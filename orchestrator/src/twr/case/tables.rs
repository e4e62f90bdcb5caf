//! The `[noise]` and `[limits]` tables of a case file (docs/case.md): unknown keys inside them are errors.
use serde::Deserialize;

/// One number for every drive, or one per drive.
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
pub(crate) enum PerDrive {
    All(f64),
    Each(Vec<f64>),
}

impl PerDrive {
    pub(super) fn expand(&self, n: usize, key: &str) -> Result<Vec<f64>, String> {
        let v = match self {
            PerDrive::All(x) => vec![*x; n],
            PerDrive::Each(v) if v.len() == n => v.clone(),
            PerDrive::Each(v) => return Err(format!("{key} has {} values for {n} drives", v.len())),
        };
        if let Some(x) = v.iter().find(|x| !(x.is_finite() && **x > 0.0)) {
            return Err(format!("{key}: {x} is not a positive number"));
        }
        Ok(v)
    }
    pub(super) fn len(&self) -> Option<usize> {
        match self {
            PerDrive::All(_) => None,
            PerDrive::Each(v) => Some(v.len()),
        }
    }
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct NoiseCase {
    /// Sample interval [s].
    #[serde(default = "d_dt")]
    pub(crate) dt: f64,
    #[serde(default = "d_duration")]
    pub(crate) duration_s: f64,
    /// RMS displacement per drive [m].
    #[serde(default = "d_rms")]
    pub(crate) rms_m: PerDrive,
    /// Number of drives when neither `rms_m` nor `names` is a list (default 6: docs/design.md, "Drive channels").
    pub(crate) drives: Option<usize>,
    /// Drive channel names (default u1..uN).
    pub(crate) names: Option<Vec<String>>,
    #[serde(default = "d_flo")]
    pub(crate) f_lo: f64,
    #[serde(default = "d_fhi")]
    pub(crate) f_hi: f64,
    #[serde(default = "d_edge")]
    pub(crate) edge_hz: f64,
    #[serde(default = "d_pink")]
    pub(crate) pink_fraction: f64,
    #[serde(default = "d_ramp")]
    pub(crate) ramp_s: f64,
    #[serde(default = "d_seed")]
    pub(crate) seed: u64,
}

fn d_dt() -> f64 {
    0.002
}
fn d_duration() -> f64 {
    600.0
}
/// 0.5 mm RMS: the drive level of line-like targets on the rig (pillow-beam accelerations ≈ 1 m/s² vertical),
/// so the FRF is identified where the iteration works (the rig is not linear: the center plate's clearance);
/// 2 mm was cut to 0.7 mm by the velocity limit anyway.
fn d_rms() -> PerDrive {
    PerDrive::All(0.0005)
}
fn d_flo() -> f64 {
    ::twr::ControlBand::default().f_lo
}
/// The control band's upper edge (`twr::ControlBand`).
fn d_fhi() -> f64 {
    ::twr::ControlBand::default().f_hi
}
fn d_edge() -> f64 {
    ::twr::ControlBand::default().edge_hz
}
fn d_pink() -> f64 {
    0.5
}
fn d_ramp() -> f64 {
    2.0
}
fn d_seed() -> u64 {
    1
}

impl Default for NoiseCase {
    fn default() -> Self {
        toml::from_str("").expect("every key has a default")
    }
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimitsCase {
    /// Peak displacement per drive [m] (paper Table 1: ±75 mm for the vertical and lateral actuators).
    #[serde(default = "d_disp")]
    pub(crate) disp_m: PerDrive,
    /// Peak velocity per drive [m/s] (the valves are sized for ≈ 0.4–0.5 m/s, docs/actuator.md `Q_rated`).
    #[serde(default = "d_vel")]
    pub(crate) vel_m_s: PerDrive,
    /// Force limits on response channels: `{ channel = "comp.var", max_n = 630e3 }`, checked after a pass.
    #[serde(default)]
    pub force: Vec<ForceLimit>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ForceLimit {
    pub channel: String,
    pub max_n: f64,
}

fn d_disp() -> PerDrive {
    PerDrive::All(0.075)
}
fn d_vel() -> PerDrive {
    PerDrive::All(0.4)
}

impl Default for LimitsCase {
    fn default() -> Self {
        toml::from_str("").expect("every key has a default")
    }
}
