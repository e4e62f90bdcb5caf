//! Per-channel replication metrics, target `yt` against response `y`.
use crate::spectral::{peak, rms};
use signals::rainflow::{self, Residue};

#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ChannelMetrics {
    /// Paper Eq. 6: rms(yt − y)/rms(yt).
    pub rms_error: f64,
    /// max|yt − y| / max|yt|.
    pub peak_error: f64,
    /// rms(y)/rms(yt).
    pub rms_ratio: f64,
    /// Pseudo-damage ratio D(y)/D(yt), rainflow with half-cycle residue and Basquin slope m = 3 and 5.
    pub damage_ratio_m3: f64,
    pub damage_ratio_m5: f64,
}

pub fn channel(yt: &[f64], y: &[f64]) -> ChannelMetrics {
    let e: Vec<f64> = yt.iter().zip(y).map(|(a, b)| a - b).collect();
    let (rt, pt) = (rms(yt), peak(yt));
    let ct = rainflow::count(yt, 0.0, Residue::Half);
    let cy = rainflow::count(y, 0.0, Residue::Half);
    let dr = |m: f64| rainflow::sum_n_s_m(&cy, m) / rainflow::sum_n_s_m(&ct, m);
    ChannelMetrics { rms_error: rms(&e) / rt, peak_error: peak(&e) / pt, rms_ratio: rms(y) / rt, damage_ratio_m3: dr(3.0), damage_ratio_m5: dr(5.0) }
}
