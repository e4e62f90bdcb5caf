//! The `[fatigue]` table of the case file (docs/case.md "fatigue"): target mileage, passes,
//! playback, where the distance comes from, residue, allowable damage, alarm channels and an
//! optional duty cycle of several line records and load states.
use serde::Deserialize;

/// `[fatigue]`; every key optional.
#[derive(Debug, Default, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FatigueCase {
    /// Target service mileage [km] (default 3.125e6: 25 years at 125 000 km).
    pub target_km: Option<f64>,
    /// Passes of the drive (one-record tests; default: the target mileage in whole passes).
    pub repeats: Option<f64>,
    /// Playback-speed factor: 1 real time, 0.5 the drive played at half speed.
    pub speed: Option<f64>,
    /// Time outside the passes (ramps, inspections) [h].
    pub overhead_h: Option<f64>,
    /// Odometer channel of the line record (unit km or m).
    pub distance_channel: Option<String>,
    /// Speed channel of the line record (unit km/h or m/s), integrated.
    pub speed_channel: Option<String>,
    /// Mean speed of the line record [km/h] when it has neither channel: km = speed × duration.
    pub speed_kmh: Option<f64>,
    /// Residue of the rainflow count: "repeat" (default), "half" or "discard".
    pub residue: Option<signals::rainflow::Residue>,
    /// Allowable Miner sum for every point (default by the curve's code: 1 EN 1993-1-9, 0.5 IIW).
    pub allowable: Option<f64>,
    /// Alarm channels of the response (default: channels named `alarm` or `*.alarm`).
    pub alarm_channels: Option<Vec<String>>,
    /// Duty cycle: one entry per line record / load state; empty = the command line's one record.
    #[serde(default)]
    pub duty: Vec<DutyCase>,
}

/// One `[[fatigue.duty]]` entry. Paths are relative to the case file.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DutyCase {
    pub name: Option<String>,
    /// Line record (uncompressed, preprocessed) of this load state.
    pub line: String,
    /// Rig response to one pass of its drive.
    pub response: String,
    /// Compressed drive target, for the compression's own damage retention.
    pub target: Option<String>,
    /// Share of the service kilometres (weights are normalised).
    pub share: f64,
    /// Passes of this entry (default: its share of the target mileage in whole passes).
    pub repeats: Option<f64>,
    /// Mean speed [km/h] of this line record when it has no distance or speed channel.
    pub speed_kmh: Option<f64>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_a_duty_cycle() {
        let c: FatigueCase = toml::from_str(
            "target_km = 1e6\nspeed = 0.52\nresidue = \"half\"\n[[duty]]\nline = \"l.rsp\"\nresponse = \"r.rsp\"\nshare = 0.6\n[[duty]]\nname = \"empty\"\nline = \"e.rsp\"\nresponse = \"re.rsp\"\nshare = 0.4\nrepeats = 12\n",
        )
        .unwrap();
        assert_eq!(c.duty.len(), 2);
        assert_eq!(c.duty[1].repeats, Some(12.0));
        assert_eq!(c.residue, Some(signals::rainflow::Residue::Half));
        let e = toml::from_str::<FatigueCase>("target = 3").unwrap_err().to_string();
        assert!(e.contains("target"), "{e}");
    }
}
