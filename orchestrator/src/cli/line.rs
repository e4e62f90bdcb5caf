//! `railrig line [--case CASE] --hours H --out FILE [--seed N] [--json]`: synthetic revenue-service line
//! data of a loaded C70E (docs/line.md), from the case file's `[line]` table (docs/case.md), streamed into
//! RPC III (.rsp/.drv/.tim/.rpc, float32) or CSV by extension.
use anyhow::{bail, Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use line::LineSettings;
use signals::ChannelInfo;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Case file (TOML) with a `[line]` table (docs/case.md); without it the defaults apply.
    #[arg(long)]
    pub case: Option<PathBuf>,
    /// Record length [h].
    #[arg(long)]
    pub hours: f64,
    /// Output file: .rsp/.drv/.tim/.rpc (RPC III, float32) or .csv.
    #[arg(long)]
    pub out: PathBuf,
    /// Override the case's seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Print the summary as JSON (docs/json.md, line).
    #[arg(long)]
    pub json: bool,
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

pub fn run(a: Args) -> Result<ExitCode> {
    if !(a.hours.is_finite() && a.hours > 0.0) {
        bail!("--hours must be a positive number of hours");
    }
    let mut s = settings(a.case.as_deref())?;
    if let Some(seed) = a.seed {
        s.seed = seed;
    }
    let samples = (a.hours * 3600.0 / s.dt).round() as u64 + 1;
    let ext = a.out.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    let csv = match ext.as_str() {
        "csv" => true,
        "rsp" | "drv" | "tim" | "rpc" => false,
        _ => bail!("--out {}: the extension must be .rsp, .drv, .tim, .rpc (RPC III) or .csv", a.out.display()),
    };
    let bar = if a.json { ProgressBar::hidden() } else { ProgressBar::new(samples) };
    bar.set_style(
        ProgressStyle::with_template("line [{bar:40}] {pos}/{len} samples ({eta})")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let mut writer: Option<Writer> = None;
    let out = a.out.clone();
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
            "out": a.out.display().to_string(),
            "wall_s": wall,
            "summary": summary,
            "settings": s,
        });
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        println!(
            "{}: {} samples at {} s ({:.3} h, {:.1} km, mean {:.1} km/h), seed {}; {} joints, {} switches, {} coupler events; {:.1} s wall",
            a.out.display(),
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
