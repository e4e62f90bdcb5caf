//! The fatigue test evaluation of `railrig fatigue` over files: every block's line record,
//! compressed target (optional) and rig response are read once each (`record::scan`), the
//! measuring points' damages go into the mileage arithmetic (`mileage::evaluate`), and the
//! result is one serialisable [`Evaluation`] (docs/json.md "railrig fatigue").
use super::mileage::{self, Block};
use super::record::{self, AlarmChannel, AlarmRule, Distance, LimitCheck, Point};
use signals::rainflow::Residue;
use signals::sn::SnCurve;
use signals::ChannelInfo;
use std::path::{Path, PathBuf};

/// Default target mileage \[km\]: 25 years at 125 000 km a year.
pub const TARGET_KM: f64 = 3.125e6;

/// How a measuring point's damage is measured.
#[derive(Debug, Clone, PartialEq)]
pub enum Measure {
    /// Miner damage on an S-N curve spec (stress channels).
    Miner(String),
    /// Pseudo-damage Σ n·S^m (acceleration, force): only its ratios mean something.
    Pseudo(f64),
}

/// The code a curve spec belongs to and its allowable Miner sum for variable amplitude:
/// EN 1993-1-9 D = 1, IIW D = 0.5 (Hobbacher), user curves D = 1.
pub(crate) fn code_of(spec: &str) -> (&'static str, f64) {
    match spec.split(':').next().unwrap_or("").trim() {
        "en1993" | "en1993-nocutoff" => ("EN 1993-1-9", 1.0),
        "iiw" => ("IIW", 0.5),
        _ => ("user", 1.0),
    }
}

/// One block of the test as given: files and weights.
#[derive(Debug, Clone, PartialEq)]
pub struct Input {
    pub name: String,
    pub line: PathBuf,
    pub response: PathBuf,
    pub target: Option<PathBuf>,
    pub share: f64,
    pub repeats: Option<f64>,
    /// Mean speed [km/h] when the line record has no distance or speed channel.
    pub speed_kmh: Option<f64>,
}

/// Settings shared by all blocks.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    pub target_km: f64,
    /// Playback-speed factor (1 = real time).
    pub speed: f64,
    pub overhead_h: f64,
    pub residue: Residue,
    pub distance: Distance,
    pub alarms: AlarmRule,
    /// Overrides the code's allowable Miner sum on every Miner point.
    pub allowable: Option<f64>,
    /// Measuring points by name (empty: every response channel the line record has too).
    pub channels: Vec<String>,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            target_km: TARGET_KM,
            speed: 1.0,
            overhead_h: 0.0,
            residue: Residue::Repeat,
            distance: Distance::None,
            alarms: AlarmRule::default(),
            allowable: None,
            channels: Vec::new(),
        }
    }
}

/// A point's damage in one block.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct BlockChannel {
    pub name: String,
    /// Damage of the uncompressed line record.
    pub damage_line: f64,
    /// Damage of one rig pass (residue as `residue`).
    pub damage_rig: f64,
    /// Damage of the compressed target (with --target / `target`).
    pub damage_target: Option<f64>,
    /// damage_target / damage_line: the compression's own damage retention.
    pub retention: Option<f64>,
    /// damage_rig / damage_target: how well the rig replicated its target.
    pub replication: Option<f64>,
    /// damage_rig / damage_line.
    pub rig_over_line: f64,
}

#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct BlockResult {
    pub name: String,
    pub(crate) line: String,
    pub(crate) response: String,
    pub(crate) target: Option<String>,
    /// Normalised share of the service km.
    pub share: f64,
    pub km_per_pass: f64,
    /// Where km_per_pass came from.
    pub km_from: String,
    pub line_duration_s: f64,
    /// Duration of one pass of the drive as recorded (the response file) \[s\].
    pub drive_s: f64,
    /// drive_s / speed \[s\].
    pub pass_time_s: f64,
    pub passes: f64,
    pub channels: Vec<BlockChannel>,
    pub alarms: Vec<AlarmChannel>,
    pub limits: Vec<LimitCheck>,
}

#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PointResult {
    pub name: String,
    pub(crate) unit: String,
    /// "miner" or "pseudo".
    pub(crate) kind: &'static str,
    /// Curve spec, or "pseudo:m".
    pub sn: String,
    pub(crate) code: Option<&'static str>,
    pub allowable: Option<f64>,
    pub(crate) service_damage_per_km: f64,
    pub test_damage: f64,
    pub equivalent_km: f64,
    pub mileage_ratio: f64,
    pub life_km: Option<f64>,
    pub utilisation: Option<f64>,
    pub(crate) passes_factor_for_target: f64,
}

/// The whole evaluation.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Evaluation {
    pub target_km: f64,
    pub speed: f64,
    pub(crate) overhead_h: f64,
    pub residue: Residue,
    pub passes: f64,
    pub nominal_km: f64,
    pub test_time_h: f64,
    pub blocks: Vec<BlockResult>,
    pub points: Vec<PointResult>,
    /// Least equivalent mileage over the Miner points (over all points when none is a Miner point).
    pub min_equivalent_km: Option<f64>,
    pub min_point: Option<String>,
    /// Σ alarm rises and limit exceedances over all blocks (one pass each).
    pub alarm_events: u64,
    pub notes: Vec<String>,
}

/// Opens a time-history file as a stream (the CLI adds a progress bar).
pub(crate) type Opener<'a> = dyn FnMut(&Path, &str) -> Result<Box<dyn signals::BlockSource>, String> + 'a;

fn header(open: &mut Opener, p: &Path) -> Result<Vec<ChannelInfo>, String> {
    Ok(open(p, "channels")?.channels().to_vec())
}

/// Runs the evaluation. `measure` says how each point is measured (from the case's channel
/// tables and --sn).
pub fn evaluate(
    inputs: &[Input],
    s: &Settings,
    measure: &dyn Fn(&ChannelInfo) -> Result<Measure, String>,
    open: &mut Opener,
) -> Result<Evaluation, String> {
    let first = inputs.first().ok_or("no line record and response to evaluate")?;
    if !(s.speed > 0.0 && s.speed.is_finite()) {
        return Err(format!("playback speed {} must be positive", s.speed));
    }
    if !(s.target_km > 0.0 && s.target_km.is_finite()) {
        return Err(format!("target mileage {} km must be positive", s.target_km));
    }
    let mut notes = Vec::new();
    // Measuring points: from the first block's response and line record.
    let rch = header(open, &first.response)?;
    let lch = header(open, &first.line)?;
    let dist_name = match &s.distance {
        Distance::Channel(n) | Distance::Speed(n) => Some(n.as_str()),
        Distance::None => None,
    };
    let chosen: Vec<ChannelInfo> = if s.channels.is_empty() {
        let limit = |n: &str| s.alarms.limits.iter().any(|(c, _)| c == n);
        let skipped: Vec<&str> = rch
            .iter()
            .filter(|c| {
                !lch.iter().any(|l| l.name == c.name) && !record::is_alarm(&s.alarms, &c.name) && !limit(&c.name)
            })
            .map(|c| c.name.as_str())
            .collect();
        if !skipped.is_empty() {
            notes.push(format!("response channels not in the line record, not evaluated: {}", skipped.join(", ")));
        }
        rch.iter()
            .filter(|c| {
                lch.iter().any(|l| l.name == c.name)
                    && !record::is_alarm(&s.alarms, &c.name)
                    && Some(c.name.as_str()) != dist_name
            })
            .cloned()
            .collect()
    } else {
        s.channels
            .iter()
            .map(|n| {
                rch.iter()
                    .find(|c| &c.name == n)
                    .cloned()
                    .ok_or_else(|| format!("{}: no channel named '{n}'", first.response.display()))
            })
            .collect::<Result<_, _>>()?
    };
    if chosen.is_empty() {
        return Err(format!("{} and {} share no measuring point", first.response.display(), first.line.display()));
    }
    let mut models = Vec::new();
    for c in &chosen {
        let m = measure(c)?;
        let curve = match &m {
            Measure::Miner(spec) => SnCurve::parse(spec).map_err(|e| format!("channel {}: {e}", c.name))?,
            Measure::Pseudo(mm) => SnCurve::basquin(1.0, 1.0, *mm),
        };
        models.push((c.clone(), m, curve));
    }
    let points: Vec<Point> =
        models.iter().map(|(c, _, k)| Point { channel: c.name.clone(), curves: vec![k.clone()] }).collect();
    let no_alarms = AlarmRule { channels: Some(vec![]), limits: vec![] };
    let wsum: f64 = inputs.iter().map(|i| i.share).sum();
    let mut blocks = Vec::new();
    let mut outs = Vec::new();
    for inp in inputs {
        let line_name = inp.line.display().to_string();
        let mut src = open(&inp.line, "line record")?;
        same_units(src.channels(), &models, &line_name, &first.response)?;
        let line = record::scan(src.as_mut(), &line_name, &points, s.residue, &s.distance, &no_alarms)?;
        let (km, km_from) = match (line.distance_km, inp.speed_kmh) {
            (Some(km), _) => (km, format!("{} channel {}", if matches!(s.distance, Distance::Speed(_)) { "speed" } else { "distance" }, dist_name.unwrap_or(""))),
            (None, Some(v)) => (v * line.duration_s() / 3600.0, format!("mean speed {v} km/h × {:.1} s", line.duration_s())),
            (None, None) => return Err(format!("{line_name}: no distance: give the line record's distance_channel or speed_channel, or speed_kmh ([fatigue] in the case file, or --speed-kmh)")),
        };
        if !(km > 0.0 && km.is_finite()) {
            return Err(format!(
                "{line_name}: the record covers {km} km; a line record must cover a positive distance"
            ));
        }
        let resp_name = inp.response.display().to_string();
        let mut src = open(&inp.response, "rig response")?;
        same_units(src.channels(), &models, &resp_name, &first.response)?;
        let rig = record::scan(src.as_mut(), &resp_name, &points, s.residue, &Distance::None, &s.alarms)?;
        let target = match &inp.target {
            Some(t) => {
                let mut src = open(t, "target")?;
                same_units(src.channels(), &models, &t.display().to_string(), &first.response)?;
                Some(record::scan(
                    src.as_mut(),
                    &t.display().to_string(),
                    &points,
                    s.residue,
                    &Distance::None,
                    &no_alarms,
                )?)
            }
            None => None,
        };
        let passes = inp.repeats.unwrap_or_else(|| mileage::passes_for(s.target_km, inp.share / wsum, km));
        let channels = models
            .iter()
            .enumerate()
            .map(|(j, (c, _, _))| {
                let (dl, dr) = (line.damage[j][0], rig.damage[j][0]);
                let dt = target.as_ref().map(|t| t.damage[j][0]);
                BlockChannel {
                    name: c.name.clone(),
                    damage_line: dl,
                    damage_rig: dr,
                    damage_target: dt,
                    retention: dt.map(|d| d / dl),
                    replication: dt.map(|d| dr / d),
                    rig_over_line: dr / dl,
                }
            })
            .collect();
        outs.push(Block {
            name: inp.name.clone(),
            share: inp.share,
            km_per_pass: km,
            d_line: line.damage.iter().map(|d| d[0]).collect(),
            d_rig: rig.damage.iter().map(|d| d[0]).collect(),
            drive_s: rig.duration_s(),
            passes,
        });
        blocks.push(BlockResult {
            name: inp.name.clone(),
            line: line_name,
            response: resp_name,
            target: inp.target.as_ref().map(|t| t.display().to_string()),
            share: inp.share / wsum,
            km_per_pass: km,
            km_from,
            line_duration_s: line.duration_s(),
            drive_s: rig.duration_s(),
            pass_time_s: mileage::pass_time_s(rig.duration_s(), s.speed),
            passes,
            channels,
            alarms: rig.alarms,
            limits: rig.limits,
        });
    }
    let allowable: Vec<f64> = models
        .iter()
        .map(|(_, m, _)| match m {
            Measure::Miner(spec) => s.allowable.unwrap_or(code_of(spec).1),
            Measure::Pseudo(_) => f64::NAN,
        })
        .collect();
    let r = mileage::evaluate(&outs, &allowable, s.target_km, s.speed, s.overhead_h)?;
    let points: Vec<PointResult> = models
        .iter()
        .zip(&r.points)
        .zip(&allowable)
        .map(|(((c, m, _), p), a)| {
            let miner = matches!(m, Measure::Miner(_));
            PointResult {
                name: c.name.clone(),
                unit: c.unit.clone(),
                kind: if miner { "miner" } else { "pseudo" },
                sn: match m {
                    Measure::Miner(spec) => spec.clone(),
                    Measure::Pseudo(mm) => format!("pseudo:{mm}"),
                },
                code: match m {
                    Measure::Miner(spec) => Some(code_of(spec).0),
                    Measure::Pseudo(_) => None,
                },
                allowable: miner.then_some(*a),
                service_damage_per_km: p.service_damage_per_km,
                test_damage: p.test_damage,
                equivalent_km: p.equivalent_km,
                mileage_ratio: p.mileage_ratio,
                life_km: miner.then_some(p.life_km),
                utilisation: miner.then_some(p.utilisation),
                passes_factor_for_target: p.passes_factor_for_target,
            }
        })
        .collect();
    let any_miner = points.iter().any(|p| p.kind == "miner");
    let min = points
        .iter()
        .filter(|p| (!any_miner || p.kind == "miner") && p.equivalent_km.is_finite())
        .min_by(|a, b| a.equivalent_km.total_cmp(&b.equivalent_km));
    for p in &points {
        if !p.equivalent_km.is_finite() {
            notes.push(format!("{}: the line record does no damage on {}; no equivalent mileage", p.name, p.sn));
        }
    }
    let alarm_events = blocks
        .iter()
        .map(|b| b.alarms.iter().map(|a| a.rises).sum::<u64>() + b.limits.iter().map(|l| l.exceedances).sum::<u64>())
        .sum();
    Ok(Evaluation {
        target_km: s.target_km,
        speed: s.speed,
        overhead_h: s.overhead_h,
        residue: s.residue,
        passes: r.passes,
        nominal_km: r.nominal_km,
        test_time_h: r.test_time_h,
        blocks,
        min_equivalent_km: min.map(|p| p.equivalent_km),
        min_point: min.map(|p| p.name.clone()),
        points,
        alarm_events,
        notes,
    })
}

/// Every file's measuring points in the unit the first response gives them (the damage ratios compare
/// ranges across files: a gauge in kPa in one and MPa in another would be off by 10⁹ in Miner damage).
/// MPa and N/mm² are one unit; otherwise the unit strings must match (surrounding spaces aside).
fn same_units(
    chans: &[ChannelInfo],
    models: &[(ChannelInfo, Measure, SnCurve)],
    file: &str,
    reference: &Path,
) -> Result<(), String> {
    for (c, _, _) in models {
        let Some(here) = chans.iter().find(|h| h.name == c.name) else { continue };
        let same = here.unit.trim() == c.unit.trim()
            || (signals::case::is_stress_unit(&here.unit) && signals::case::is_stress_unit(&c.unit));
        if !same {
            return Err(format!(
                "{file}: channel '{}' is in '{}', but {} gives it in '{}': convert the file so that every record \
                 states a measuring point in one unit",
                c.name,
                here.unit,
                reference.display(),
                c.unit
            ));
        }
    }
    Ok(())
}
