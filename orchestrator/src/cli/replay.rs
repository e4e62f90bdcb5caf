//! `railrig replay SYSTEM DRIVE --out OUT [--json]`: plays a drive file (from a physical rig or a virtual
//! iteration; RPC III or CSV) into the virtual rig from its rest state and records every measuring point the
//! car body's modal file defines — its `acc.*` accelerations and `stress.*` gauges, including gauges the
//! physical car did not carry — with damage per point. The run is the one a TWR pass makes
//! ([`railrig::twr::SystemRig::play`]): responses recorded at the master step and decimated to the drive's
//! rate through the anti-alias filter, sample k centred one master step after drive sample k starts
//! (docs/twr.md "Timeline on a system"), so a replayed response is what `railrig iterate` records and can
//! be fed to the offline `railrig iterate --history`.
use super::identify::RigArgs;
use anyhow::{anyhow, bail, Context, Result};
use modeldesc::{Causality, TypeKind, VariableValue};
use railrig::twr::case::TwrCase;
use railrig::twr::SystemRig;
use signals::case::is_stress_unit;
use signals::fatigue::{CurveDamage, DamageOptions};
use signals::history::MemorySource;
use signals::rainflow::Residue;
use signals::sn::{MinerRule, SnCurve};
use signals::{BlockSource, ChannelInfo, FileError, TimeHistory};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args, Debug)]
pub(crate) struct Args {
    /// The rig system (.ssp from `railrig rig`, .ssd or .fmu).
    pub(crate) system: PathBuf,
    /// Drive file (RPC III or CSV), channels named as the system's drive inputs (u1..u7 on the rig).
    pub(crate) drive: PathBuf,
    /// Response file to write: .csv (every digit) or RPC III (.rsp, float32).
    #[arg(long)]
    pub(crate) out: PathBuf,
    /// Component whose `acc.*` and `stress.*` outputs are recorded (the car body of `railrig rig`).
    #[arg(long, default_value = railrig::rig::CARBODY)]
    pub(crate) body: String,
    /// S-N curve of the stress channels (en1993:DSC, iiw:FAT, basquin:S,N,M, ...); the case file's
    /// `[channels]`/`[defaults]` take precedence per channel. Without one, stress points get pseudo-damage only.
    #[arg(long)]
    pub(crate) sn: Option<String>,
    /// Case file: `[limits]` (the drive is refused over them), `[channels]`/`[defaults]` (S-N curve,
    /// pseudo_m per point).
    #[arg(long)]
    pub(crate) case: Option<PathBuf>,
    /// Residue of the rainflow count: repeat (the drive is played again and again), half or discard.
    #[arg(long, default_value = "repeat")]
    pub(crate) residue: Residue,
    #[command(flatten)]
    pub(crate) rig: RigArgs,
    /// Print the result as JSON (docs/json.md "railrig replay").
    #[arg(long)]
    pub(crate) json: bool,
}

/// One measuring point's figures (docs/json.md "railrig replay").
#[derive(serde::Serialize)]
struct Point {
    name: String,
    unit: String,
    /// `stress` (a gauge, by its unit) or `acceleration`/other.
    kind: &'static str,
    peak: f64,
    rms: f64,
    cycles: f64,
    /// S-N curve spec of a stress point (null: none given, or not a stress point).
    sn: Option<String>,
    /// Miner damage of one pass of the drive on `sn`.
    damage: Option<f64>,
    /// Exponent and value of the pseudo-damage Σ n·Δ^m (every point; only ratios mean something).
    pseudo_m: f64,
    pseudo_damage: f64,
}

#[derive(serde::Serialize)]
struct Report {
    system: String,
    drive: String,
    out: String,
    master: &'static str,
    master_step_s: f64,
    dt: f64,
    samples: usize,
    duration_s: f64,
    drives: Vec<String>,
    residue: Residue,
    points: Vec<Point>,
    /// The reason the run ended early (samples after it are NaN), else null.
    failure: Option<String>,
    notes: Vec<String>,
}

/// The unit of a Real variable: its own, else its declared type's.
fn unit_of(md: &modeldesc::ModelDescription, v: &modeldesc::ScalarVariable) -> String {
    let VariableValue::Real(r) = &v.value else { return String::new() };
    r.attrs
        .unit
        .clone()
        .or_else(|| {
            let t = md.type_definitions.iter().find(|t| Some(&t.name) == r.declared_type.as_ref())?;
            match &t.kind {
                TypeKind::Real(rt) => rt.unit.clone(),
                _ => None,
            }
        })
        .unwrap_or_default()
}

/// The measuring points of component `body`: its Real outputs named `acc.*` or `stress.*` (the modal
/// file's points and gauges, in file order), as `body.variable` with their units.
fn measuring_points(sys: &cosim::system::SystemStructure, body: &str) -> Result<Vec<ChannelInfo>> {
    let c = sys.components.iter().find(|c| c.name == body).ok_or_else(|| {
        anyhow!(
            "the system has no component '{body}' (components: {}); name the car body with --body, or give --record",
            sys.components.iter().map(|c| c.name.as_str()).collect::<Vec<_>>().join(", ")
        )
    })?;
    let fmu = cosim::import::Fmu::open(&c.source).with_context(|| format!("component {body}"))?;
    let md = &fmu.md;
    let pts: Vec<ChannelInfo> = md
        .model_variables
        .iter()
        .filter(|v| v.causality == Some(Causality::Output) && matches!(v.value, VariableValue::Real(_)))
        .filter(|v| v.name.starts_with("acc.") || v.name.starts_with("stress."))
        .map(|v| ChannelInfo::new(format!("{body}.{}", v.name), unit_of(md, v)))
        .collect();
    if pts.is_empty() {
        bail!("component '{body}' has no acc.* or stress.* outputs (measuring points); give --record");
    }
    Ok(pts)
}

/// Units of explicitly recorded channels, from their components' model descriptions ("" when unknown).
fn units_of(sys: &cosim::system::SystemStructure, names: &[String]) -> Vec<String> {
    names
        .iter()
        .map(|n| {
            let Some((comp, var)) = n.split_once('.') else { return String::new() };
            let Some(c) = sys.components.iter().find(|c| c.name == comp) else { return String::new() };
            let Ok(f) = cosim::import::Fmu::open(&c.source) else { return String::new() };
            f.md.model_variables.iter().find(|v| v.name == var).map_or(String::new(), |v| unit_of(&f.md, v))
        })
        .collect()
}

pub(crate) fn run(a: Args) -> Result<ExitCode> {
    let drive = TimeHistory::read(&a.drive).with_context(|| format!("drive file {}", a.drive.display()))?;
    let (sys, _guard) = railrig::twr::rig::load_system(&a.system)?;
    let case = a.case.as_ref().map(|p| TwrCase::read(p)).transpose()?;
    let tables = match &a.case {
        Some(p) => Some(super::compress::Case::read(p)?.tables),
        None => None,
    };
    let mut opts = a.rig.options(Some(&a.system))?;
    let points: Vec<ChannelInfo> = if opts.responses.is_empty() {
        let p = measuring_points(&sys, &a.body)?;
        opts.responses = p.iter().map(|c| c.name.clone()).collect();
        p
    } else {
        opts.responses
            .iter()
            .zip(units_of(&sys, &opts.responses))
            .map(|(n, u)| ChannelInfo::new(n.clone(), u))
            .collect()
    };
    let names: Vec<String> = drive.channels.iter().map(|c| c.name.clone()).collect();
    let limits = match &case {
        Some(c) if c.has_limits => Some(c.drive_limits(names.len(), &[]).map_err(|e| anyhow!("case file: {e}"))?),
        _ => None,
    };
    let mut rig = SystemRig::new(sys, opts)?;
    let h = rig.step(drive.dt);
    let quiet = a.json;
    let spinner = (!quiet && std::io::IsTerminal::is_terminal(&std::io::stderr())).then(|| {
        let b = indicatif::ProgressBar::new_spinner();
        b.set_message(format!(
            "replaying {:.1} s of {} on {} ({}, {h} s)",
            drive.len() as f64 * drive.dt,
            a.drive.display(),
            a.system.display(),
            rig.algorithm_name()
        ));
        b.enable_steady_tick(std::time::Duration::from_millis(200));
        b
    });
    let played = rig.play(&names, &drive.data, drive.dt, limits.as_ref());
    if let Some(b) = &spinner {
        b.finish_and_clear();
    }
    let played = played.with_context(|| format!("replaying {} on {}", a.drive.display(), a.system.display()))?;
    let th = TimeHistory::new(drive.dt, points.clone(), played.y).map_err(anyhow::Error::msg)?;
    th.write(&a.out).with_context(|| format!("writing {}", a.out.display()))?;
    // The damage of what was written: a float32 file's own values, so `railrig damage OUT` agrees.
    let written = TimeHistory::read(&a.out).with_context(|| format!("reading back {}", a.out.display()))?;
    let mut notes = Vec::new();
    let mut curves = Vec::new();
    for c in &points {
        let own = tables.as_ref().and_then(|t| t.channels.get(&c.name));
        let defaults = tables.as_ref().map(|t| &t.defaults);
        let stress =
            own.and_then(|o| o.stress).or(defaults.and_then(|d| d.stress)).unwrap_or_else(|| is_stress_unit(&c.unit));
        let pseudo_m = own.and_then(|o| o.pseudo_m).or(defaults.and_then(|d| d.pseudo_m)).unwrap_or(if stress {
            3.0
        } else {
            5.0
        });
        let spec = if stress {
            own.and_then(|o| o.sn.clone()).or_else(|| a.sn.clone()).or_else(|| defaults.and_then(|d| d.sn.clone()))
        } else {
            None
        };
        let curve = match &spec {
            Some(s) => SnCurve::parse(s).map_err(|e| anyhow!("channel {}: {e}", c.name))?,
            None => SnCurve::basquin(1.0, 1.0, pseudo_m),
        };
        if stress && spec.is_none() {
            notes.push(format!("{}: no S-N curve (--sn or the case file), pseudo-damage only", c.name));
        }
        curves.push((
            stress,
            spec.clone(),
            pseudo_m,
            vec![CurveDamage::new(spec.unwrap_or_default(), &curve, MinerRule::Curve, None, pseudo_m)],
        ));
    }
    let sel: Vec<usize> = (0..points.len()).collect();
    let finite = written.data.iter().all(|c| c.iter().all(|v| v.is_finite()));
    let res = if finite {
        let mut open = || -> Result<Box<dyn BlockSource + '_>, FileError> { Ok(Box::new(MemorySource::new(&written))) };
        Some(signals::fatigue::damage(
            &mut open,
            &sel,
            curves.iter().map(|c| c.3.clone()).collect(),
            &DamageOptions { residue: a.residue },
        )?)
    } else {
        notes.push("the response holds NaN or infinite samples: no damage counted".into());
        None
    };
    let pts: Vec<Point> = points
        .iter()
        .enumerate()
        .map(|(k, c)| {
            let x = &written.data[k];
            let (stress, spec, pseudo_m, _) = &curves[k];
            let d = res.as_ref().map(|r| &r.curves[k][0]);
            Point {
                name: c.name.clone(),
                unit: c.unit.clone(),
                kind: if *stress {
                    "stress"
                } else if c.name.contains(".acc.") {
                    "acceleration"
                } else {
                    "other"
                },
                peak: x.iter().fold(0.0f64, |m, v| m.max(v.abs())),
                rms: (x.iter().map(|v| v * v).sum::<f64>() / x.len().max(1) as f64).sqrt(),
                cycles: d.map_or(f64::NAN, |d| d.damage.cycles),
                sn: spec.clone(),
                damage: spec.as_ref().and(d).map(|d| d.damage.total()),
                pseudo_m: *pseudo_m,
                pseudo_damage: d.map_or(f64::NAN, |d| d.pseudo.total()),
            }
        })
        .collect();
    let report = Report {
        system: a.system.display().to_string(),
        drive: a.drive.display().to_string(),
        out: a.out.display().to_string(),
        master: rig.algorithm_name(),
        master_step_s: h,
        dt: drive.dt,
        samples: written.len(),
        duration_s: written.len() as f64 * drive.dt,
        drives: names,
        residue: a.residue,
        points: pts,
        failure: played.failure.clone(),
        notes,
    };
    if a.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        println!(
            "{} on {}: {} samples at {} s ({}, master step {h} s), {} measuring points in {}",
            report.drive,
            report.system,
            report.samples,
            report.dt,
            report.master,
            report.points.len(),
            report.out
        );
        println!(
            "{:<24} {:>6} {:>12} {:>12} {:>10} {:>18} {:>12} {:>14}",
            "point", "unit", "peak", "rms", "cycles", "S-N", "damage", "pseudo-damage"
        );
        for p in &report.points {
            println!(
                "{:<24} {:>6} {:>12.5e} {:>12.5e} {:>10} {:>18} {:>12} {:>14.5e}",
                p.name,
                p.unit,
                p.peak,
                p.rms,
                p.cycles,
                p.sn.as_deref().unwrap_or("—"),
                p.damage.map_or("—".into(), |d| format!("{d:.5e}")),
                p.pseudo_damage
            );
        }
        for n in &report.notes {
            println!("note: {n}");
        }
    }
    match &report.failure {
        Some(f) => {
            eprintln!("error: {f} (the response up to then is in {})", report.out);
            Ok(ExitCode::from(1))
        }
        None => Ok(ExitCode::SUCCESS),
    }
}
