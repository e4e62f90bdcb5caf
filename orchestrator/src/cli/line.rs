//! `railrig line [--case CASE] --hours H --out FILE [--seed N] [--json]`: synthetic revenue-service line
//! data of a loaded C70E (docs/line.md), from the case file's `[line]` table (docs/case.md), streamed into
//! RPC III (.rsp/.drv/.tim/.rpc, float32) or CSV by extension. `railrig line --bench SECONDS` measures the
//! generator against the virtual rig in the same run instead (docs/line.md, "Speed").
use anyhow::{anyhow, bail, Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use line::LineSettings;
use signals::ChannelInfo;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(clap::Args, Debug)]
pub(crate) struct Args {
    /// Case file (TOML) with a `[line]` table (docs/case.md); without it the defaults apply.
    #[arg(long)]
    pub(crate) case: Option<PathBuf>,
    /// Record length [h].
    #[arg(long, required_unless_present = "bench")]
    pub(crate) hours: Option<f64>,
    /// Output file: .rsp/.drv/.tim/.rpc (RPC III, float32) or .csv.
    #[arg(long, required_unless_present = "bench")]
    pub(crate) out: Option<PathBuf>,
    /// Override the case's seed.
    #[arg(long)]
    pub(crate) seed: Option<u64>,
    /// Print the summary as JSON (docs/json.md, line).
    #[arg(long)]
    pub(crate) json: bool,
    /// Benchmark instead of writing a record: generate SECONDS of the case's line data (in memory, one
    /// thread), then play SECONDS of a zero drive through the virtual rig (loaded, docs/rig.md defaults) in
    /// the same process; prints simulated seconds per CPU second of each and their ratio.
    #[arg(long, value_name = "SECONDS", conflicts_with_all = ["hours", "out"])]
    pub(crate) bench: Option<f64>,
    /// With --bench: folder holding rr_actuator.fmu, rr_bolster.fmu and rr_carbody.fmu (default: packaged from
    /// the source tree into target/fmu).
    #[arg(long, requires = "bench")]
    pub(crate) fmus: Option<PathBuf>,
}

fn settings(case: Option<&Path>) -> Result<LineSettings> {
    let Some(path) = case else { return Ok(LineSettings::default()) };
    let text = std::fs::read_to_string(path).with_context(|| format!("reading case file {}", path.display()))?;
    let table: toml::Table =
        text.parse().map_err(|e: toml::de::Error| anyhow::anyhow!("case file {}: {}", path.display(), e.message()))?;
    match table.get("line") {
        Some(v) => LineSettings::from_toml(v.clone()).map_err(|e| anyhow::anyhow!("case file {}: {e}", path.display())),
        None => Ok(LineSettings::default()),
    }
}

enum Writer {
    Rpc(signals::rpc3::Rpc3Writer),
    Csv(signals::csvfile::CsvWriter),
}

pub(crate) fn run(a: Args) -> Result<ExitCode> {
    let mut s = settings(a.case.as_deref())?;
    if let Some(seed) = a.seed {
        s.seed = seed;
    }
    if let Some(secs) = a.bench {
        return bench(&s, secs, a.fmus.as_deref(), a.json);
    }
    let (Some(hours), Some(out)) = (a.hours, a.out.clone()) else { bail!("--hours and --out are required") };
    if !(hours.is_finite() && hours > 0.0) {
        bail!("--hours must be a positive number of hours");
    }
    let samples = (hours * 3600.0 / s.dt).round() as u64 + 1;
    let ext = out.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    let csv = match ext.as_str() {
        "csv" => true,
        "rsp" | "drv" | "tim" | "rpc" => false,
        _ => bail!("--out {}: the extension must be .rsp, .drv, .tim, .rpc (RPC III) or .csv", out.display()),
    };
    let bar = if a.json { ProgressBar::hidden() } else { ProgressBar::new(samples) };
    bar.set_style(
        ProgressStyle::with_template("line [{bar:40}] {pos}/{len} samples ({eta})")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let mut writer: Option<Writer> = None;
    let dt = s.dt;
    let mut sink = |ch: &[ChannelInfo], block: &[&[f64]]| -> Result<(), String> {
        if writer.is_none() {
            writer = Some(if csv {
                Writer::Csv(signals::csvfile::CsvWriter::create(&out, ch, dt).map_err(|e| e.to_string())?)
            } else {
                Writer::Rpc(
                    signals::rpc3::Rpc3Writer::create(&out, ch, dt, signals::rpc3::WriteOptions::float32(), None)
                        .map_err(|e| e.to_string())?,
                )
            });
        }
        match writer.as_mut() {
            Some(Writer::Csv(w)) => w.write_block(block).map_err(|e| e.to_string()),
            Some(Writer::Rpc(w)) => w.write_block(block).map_err(|e| e.to_string()),
            None => Err("no writer".into()),
        }
    };
    let t0 = std::time::Instant::now();
    let summary = line::generate(&s, samples, &mut sink, &mut |n| bar.set_position(n))
        .map_err(|e| anyhow::anyhow!("railrig line: {e}"))?;
    match writer {
        Some(Writer::Csv(w)) => w.finish(),
        Some(Writer::Rpc(w)) => w.finish(),
        None => Ok(()),
    }
    .map_err(|e| anyhow::anyhow!("{e}"))?;
    bar.finish_and_clear();
    let wall = t0.elapsed().as_secs_f64();
    if a.json {
        let v = serde_json::json!({
            "out": out.display().to_string(),
            "wall_s": wall,
            "summary": summary,
            "settings": s,
        });
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        println!(
            "{}: {} samples at {} s ({:.3} h, {:.1} km, mean {:.1} km/h), seed {}; {} joints, {} switches, {} coupler events; {:.1} s wall",
            out.display(),
            summary.samples,
            summary.dt,
            summary.duration_s / 3600.0,
            summary.distance_m / 1000.0,
            summary.mean_speed_kmh,
            summary.seed,
            summary.counts.joints,
            summary.counts.switches,
            summary.counts.coupler_events,
            wall
        );
        for c in &summary.channels {
            println!("  {:>8} [{}]: rms {:.4} min {:.4} max {:.4}", c.name, c.unit, c.rms, c.min, c.max);
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// CPU time of the calling thread [s] (the generator runs on it alone).
fn thread_cpu_s() -> f64 {
    cpu_s(libc::RUSAGE_THREAD)
}

/// CPU time of the whole process [s] (the master and its FMUs, whatever threads they use).
fn process_cpu_s() -> f64 {
    cpu_s(libc::RUSAGE_SELF)
}

fn cpu_s(who: libc::c_int) -> f64 {
    // SAFETY: getrusage writes a plain struct it is given; a zeroed rusage is a valid value to pass.
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    if unsafe { libc::getrusage(who, &mut u) } != 0 {
        return f64::NAN;
    }
    let t = |v: libc::timeval| v.tv_sec as f64 + v.tv_usec as f64 * 1e-6;
    t(u.ru_utime) + t(u.ru_stime)
}

/// `--bench`: the line generator and the virtual rig, each for `secs` simulated seconds, in this process.
fn bench(s: &LineSettings, secs: f64, fmus: Option<&Path>, json: bool) -> Result<ExitCode> {
    use railrig::rig::{self, Fmus, LoadCase, RigSettings};
    use railrig::twr::rig::{RigOptions, SystemRig};
    if !(secs.is_finite() && secs > 0.0) {
        bail!("--bench must be a positive number of seconds");
    }
    let samples = (secs / s.dt).round() as u64 + 1;
    if !json {
        eprintln!("line: generating {secs} s ...");
    }
    let (w0, c0) = (std::time::Instant::now(), thread_cpu_s());
    let summary =
        line::generate(s, samples, &mut |_, _| Ok(()), &mut |_| {}).map_err(|e| anyhow!("railrig line: {e}"))?;
    let (line_wall, line_cpu) = (w0.elapsed().as_secs_f64(), thread_cpu_s() - c0);
    let line_s = summary.duration_s;

    let fmus = match fmus {
        Some(d) => Fmus::in_dir(d),
        None => {
            let cwd = std::env::current_dir()?;
            let root = railrig::package::find_workspace_root(&cwd).ok_or_else(|| {
                anyhow!("--bench: not inside the RailRig source tree ({}); pass --fmus DIR", cwd.display())
            })?;
            super::rig::package_fmus(&root, LoadCase::Loaded)?
        }
    };
    fmus.check().map_err(anyhow::Error::msg)?;
    let rs = RigSettings::default();
    if !json {
        eprintln!("rig: rest state ...");
    }
    let r = rig::build(&fmus, &rs, &mut |_| {})?;
    let mut sr = SystemRig::new(r.system, RigOptions { algorithm: rs.algorithm, ..RigOptions::default() })?;
    let names: Vec<String> = rig::DRIVES.iter().map(|(u, _)| u.to_string()).collect();
    let n = samples as usize;
    let drive = vec![vec![0.0; n]; names.len()];
    if !json {
        eprintln!("rig: playing {secs} s of a zero drive ...");
    }
    let (w1, c1) = (std::time::Instant::now(), process_cpu_s());
    let played = sr.play(&names, &drive, s.dt, None)?;
    let (rig_wall, rig_cpu) = (w1.elapsed().as_secs_f64(), process_cpu_s() - c1);
    if let Some(f) = played.failure {
        bail!("the rig run failed: {f}");
    }
    let rig_s = (n - 1) as f64 * s.dt;
    let (line_rate, rig_rate) = (line_s / line_cpu, rig_s / rig_cpu);
    if json {
        let v = serde_json::json!({
            "seconds": secs,
            "line": { "simulated_s": line_s, "cpu_s": line_cpu, "wall_s": line_wall, "per_cpu_s": line_rate },
            "rig": {
                "simulated_s": rig_s, "cpu_s": rig_cpu, "wall_s": rig_wall, "per_cpu_s": rig_rate,
                "step_s": sr.step(s.dt), "algorithm": sr.algorithm_name(),
            },
            "ratio": line_rate / rig_rate,
        });
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        println!(
            "line: {line_s:.1} s generated in {line_cpu:.2} s CPU ({line_wall:.2} s wall): {line_rate:.1} s per CPU second"
        );
        println!(
            "rig:  {rig_s:.1} s simulated in {rig_cpu:.2} s CPU ({rig_wall:.2} s wall, step {} s, {}): {rig_rate:.2} s per CPU second",
            sr.step(s.dt),
            sr.algorithm_name()
        );
        println!("line / rig: {:.1}", line_rate / rig_rate);
    }
    Ok(ExitCode::SUCCESS)
}
