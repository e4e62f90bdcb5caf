//! `railrig fatigue RESPONSE LINE`: the fatigue test evaluation — Miner damage per measuring point
//! from the rig's response (residue closed by repetition), equivalent mileage against the line
//! record, test time, allowable damage and life, duty cycles from the case file, and the rig's limit
//! alarms (docs/fatigue.md; library `railrig::fatigue`).
use anyhow::{anyhow, bail, Result};
use indicatif::{ProgressBar, ProgressStyle};
use railrig::case::CaseFile;
use railrig::fatigue::evaluate::{self, Input, Measure, Settings};
use railrig::fatigue::html;
use railrig::fatigue::record::{AlarmRule, Distance};
use signals::{BlockSource, ChannelInfo, FileError};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(clap::Args, Debug)]
pub(crate) struct Args {
    /// Rig response to one pass of the drive: RPC III (.rsp/.drv/.tim/.rpc) or CSV
    pub(crate) response: Option<PathBuf>,
    /// Line record (uncompressed, preprocessed) the drive was made from
    pub(crate) line: Option<PathBuf>,
    /// Compressed drive target, for the compression's own damage retention
    #[arg(long)]
    pub(crate) target: Option<PathBuf>,
    /// Case file (TOML): [fatigue], [defaults], [channels.NAME], [limits] (docs/case.md)
    #[arg(long)]
    pub(crate) case: Option<PathBuf>,
    /// S-N curve of the stress channels without one in the case file (e.g. en1993:71, iiw:90)
    #[arg(long)]
    pub(crate) sn: Option<String>,
    /// Measuring points (default: every response channel the line record has too)
    #[arg(long, num_args = 1..)]
    pub(crate) channels: Vec<String>,
    /// Target service mileage [km] (default 3.125e6)
    #[arg(long)]
    pub(crate) target_km: Option<f64>,
    /// Passes of the drive (default: the target mileage in whole passes)
    #[arg(long)]
    pub(crate) repeats: Option<f64>,
    /// Playback-speed factor (1 = real time; 0.5 = half speed, twice the time)
    #[arg(long)]
    pub(crate) speed: Option<f64>,
    /// Mean speed of the line record [km/h] when it has no distance or speed channel
    #[arg(long)]
    pub(crate) speed_kmh: Option<f64>,
    /// Odometer channel of the line record (unit km or m)
    #[arg(long)]
    pub(crate) distance_channel: Option<String>,
    /// Speed channel of the line record (unit km/h or m/s)
    #[arg(long)]
    pub(crate) speed_channel: Option<String>,
    /// Print the result as JSON (docs/json.md)
    #[arg(long)]
    pub(crate) json: bool,
    /// Write an HTML report
    #[arg(long, value_name = "OUT.html")]
    pub(crate) html: Option<PathBuf>,
}

/// Counts samples through a progress bar (stderr; hidden when not a terminal or with --json).
struct Progress {
    inner: Box<dyn BlockSource>,
    bar: ProgressBar,
}

impl BlockSource for Progress {
    fn channels(&self) -> &[ChannelInfo] {
        self.inner.channels()
    }
    fn dt(&self) -> f64 {
        self.inner.dt()
    }
    fn len_hint(&self) -> Option<u64> {
        self.inner.len_hint()
    }
    fn read_block(&mut self, out: &mut [Vec<f64>], max: usize) -> Result<usize, FileError> {
        let n = self.inner.read_block(out, max)?;
        self.bar.inc(n as u64);
        if n == 0 {
            self.bar.finish_and_clear();
        }
        Ok(n)
    }
}

fn open(path: &Path, what: &str, quiet: bool) -> Result<Box<dyn BlockSource>, String> {
    let inner = signals::file::open(path).map_err(|e| e.to_string())?;
    let bar = if quiet || what == "channels" || !std::io::stderr().is_terminal() {
        ProgressBar::hidden()
    } else {
        inner.len_hint().map_or_else(ProgressBar::new_spinner, ProgressBar::new)
    };
    bar.set_style(
        ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} samples ({eta})")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar.set_message(format!("{what} {}", path.display()));
    Ok(Box::new(Progress { inner, bar }))
}

pub(crate) fn run(a: Args) -> Result<ExitCode> {
    let case = match &a.case {
        Some(p) => CaseFile::read(p).map_err(anyhow::Error::msg)?,
        None => CaseFile::default(),
    };
    let f = case.fatigue.clone().unwrap_or_default();
    let base = a.case.as_ref().and_then(|p| p.parent()).unwrap_or(Path::new("")).to_path_buf();
    let distance = match (
        a.distance_channel.clone().or(f.distance_channel.clone()),
        a.speed_channel.clone().or(f.speed_channel.clone()),
    ) {
        (Some(_), Some(_)) => bail!("give a distance channel or a speed channel, not both"),
        (Some(d), None) => Distance::Channel(d),
        (None, Some(v)) => Distance::Speed(v),
        (None, None) => Distance::None,
    };
    let settings = Settings {
        target_km: a.target_km.or(f.target_km).unwrap_or(evaluate::TARGET_KM),
        speed: a.speed.or(f.speed).unwrap_or(1.0),
        overhead_h: f.overhead_h.unwrap_or(0.0),
        residue: f.residue.unwrap_or(signals::rainflow::Residue::Repeat),
        distance,
        alarms: AlarmRule {
            channels: f.alarm_channels.clone(),
            limits: case
                .limits
                .as_ref()
                .map_or(vec![], |l| l.force.iter().map(|x| (x.channel.clone(), x.max_n)).collect()),
        },
        allowable: f.allowable,
        channels: a.channels.clone(),
    };
    if let Some(v) = settings.allowable {
        if !(v > 0.0 && v.is_finite()) {
            bail!("[fatigue] allowable = {v}: must be positive");
        }
    }
    let inputs: Vec<Input> = match (&a.response, &a.line, f.duty.is_empty()) {
        (Some(r), Some(l), true) => vec![Input {
            name: l.file_stem().map_or("line".into(), |s| s.to_string_lossy().into_owned()),
            line: l.clone(),
            response: r.clone(),
            target: a.target.clone(),
            share: 1.0,
            repeats: a.repeats.or(f.repeats),
            speed_kmh: a.speed_kmh.or(f.speed_kmh),
        }],
        (None, None, false) => {
            if a.target.is_some() || a.repeats.is_some() {
                bail!("--target and --repeats are per duty-cycle entry: set them in [[fatigue.duty]]");
            }
            f.duty
                .iter()
                .enumerate()
                .map(|(k, d)| Input {
                    name: d.name.clone().unwrap_or_else(|| format!("duty {}", k + 1)),
                    line: base.join(&d.line),
                    response: base.join(&d.response),
                    target: d.target.as_ref().map(|t| base.join(t)),
                    share: d.share,
                    repeats: d.repeats,
                    speed_kmh: d.speed_kmh.or(a.speed_kmh).or(f.speed_kmh),
                })
                .collect()
        }
        (Some(_), Some(_), false) => {
            bail!("the case file has a duty cycle ([[fatigue.duty]]): give no RESPONSE and LINE, or remove it")
        }
        _ => bail!("give RESPONSE and LINE files, or a case file with a duty cycle ([[fatigue.duty]])"),
    };
    let defaults = case.defaults.clone().unwrap_or_default();
    let sn = a.sn.clone();
    // A point's measure: stress channels (by unit, or `stress` in the case) get Miner damage on the
    // case file's curve for the channel, else --sn, else [defaults]; others pseudo-damage.
    let measure = |c: &ChannelInfo| -> Result<Measure, String> {
        let own = case.channels.get(&c.name).cloned().unwrap_or_default();
        let stress = own.stress.or(defaults.stress).unwrap_or_else(|| signals::case::is_stress_unit(&c.unit));
        if stress {
            own.sn.or_else(|| sn.clone()).or_else(|| defaults.sn.clone()).map(Measure::Miner).ok_or_else(|| {
                format!(
                    "stress channel {} [{}]: no S-N curve (--sn, or sn in the case file's [channels.{}] or [defaults])",
                    c.name, c.unit, c.name
                )
            })
        } else {
            Ok(Measure::Pseudo(own.pseudo_m.or(defaults.pseudo_m).unwrap_or(5.0)))
        }
    };
    let quiet = a.json;
    let mut opener = |p: &Path, what: &str| open(p, what, quiet);
    let e = evaluate::evaluate(&inputs, &settings, &measure, &mut opener).map_err(|e| anyhow!(e))?;
    if let Some(out) = &a.html {
        html::fatigue_report("Fatigue test evaluation", &e).write(out).map_err(anyhow::Error::msg)?;
    }
    if a.json {
        let mut v = serde_json::to_value(&e)?;
        v["html"] = a.html.as_ref().map(|p| p.display().to_string()).into();
        println!("{}", serde_json::to_string_pretty(&v)?);
        return Ok(ExitCode::SUCCESS);
    }
    print_text(&e, a.html.as_deref());
    Ok(ExitCode::SUCCESS)
}

fn print_text(e: &evaluate::Evaluation, html: Option<&Path>) {
    println!(
        "target {:.0} km; {} passes = {:.0} km nominal; test time {:.1} h (playback speed {}, residue {:?})",
        e.target_km, e.passes, e.nominal_km, e.test_time_h, e.speed, e.residue
    );
    for b in &e.blocks {
        println!(
            "\n{} (share {:.3}): {:.1} km per pass ({}), line record {:.1} h, drive {:.1} s, {:.1} min per pass played, {} passes",
            b.name,
            b.share,
            b.km_per_pass,
            b.km_from,
            b.line_duration_s / 3600.0,
            b.drive_s,
            b.pass_time_s / 60.0,
            b.passes
        );
        println!(
            "{:<18} {:>12} {:>12} {:>12} {:>10} {:>11} {:>10}",
            "point", "D line", "D target", "D rig/pass", "retention", "replication", "rig/line"
        );
        for c in &b.channels {
            let o = |v: Option<f64>| v.map_or("–".to_string(), |x| format!("{x:.4e}"));
            let r = |v: Option<f64>| v.map_or("–".to_string(), |x| format!("{x:.4}"));
            println!(
                "{:<18} {:>12.4e} {:>12} {:>12.4e} {:>10} {:>11} {:>10.4}",
                c.name,
                c.damage_line,
                o(c.damage_target),
                c.damage_rig,
                r(c.retention),
                r(c.replication),
                c.rig_over_line
            );
        }
        for al in &b.alarms {
            println!(
                "alarm {}: {} rises ({}), active {:.3} s",
                al.channel,
                al.rises,
                if al.what.is_empty() { "none".into() } else { al.what.join(", ") },
                al.active_s
            );
        }
        for l in &b.limits {
            println!(
                "limit {} |x| ≤ {}: peak {:.4e}, {} exceedances, {:.3} s over",
                l.channel, l.limit, l.peak, l.exceedances, l.over_s
            );
        }
    }
    println!(
        "\n{:<18} {:>22} {:>10} {:>12} {:>14} {:>9} {:>14} {:>11}",
        "point", "S-N", "allowable", "test D", "equivalent km", "ratio", "life km", "utilisation"
    );
    for p in &e.points {
        let o = |v: Option<f64>, w: usize| v.map_or("–".to_string(), |x| format!("{x:.w$e}"));
        println!(
            "{:<18} {:>22} {:>10} {:>12.4e} {:>14.1} {:>9.4} {:>14} {:>11}",
            p.name,
            p.sn,
            p.allowable.map_or("–".into(), |v| v.to_string()),
            p.test_damage,
            p.equivalent_km,
            p.mileage_ratio,
            o(p.life_km, 4),
            o(p.utilisation, 4)
        );
    }
    match (&e.min_point, e.min_equivalent_km) {
        (Some(p), Some(km)) => {
            println!("\nleast equivalent mileage {km:.0} km at {p} ({:.1} % of the target)", 100.0 * km / e.target_km)
        }
        _ => println!("\nno equivalent mileage (no point with line-record damage)"),
    }
    println!("alarm events in one pass of each block: {}", e.alarm_events);
    for n in &e.notes {
        println!("note: {n}");
    }
    if let Some(h) = html {
        println!("HTML: {}", h.display());
    }
}
