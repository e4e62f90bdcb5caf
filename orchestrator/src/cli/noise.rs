//! `railrig noise --case CASE --out NOISE.drv`: the identification noise (uncorrelated white + pink per
//! actuator, band-limited, ramped, scaled into the actuator limits), from the case file's `[noise]` and
//! `[limits]` tables (docs/case.md), written as RPC III (or CSV by extension).
use ::twr::excitation::{noise_bytes, MAX_NOISE_SAMPLES};
use anyhow::{Context, Result};
use railrig::twr::case::TwrCase;
use signals::{ChannelInfo, TimeHistory};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args, Debug)]
pub(crate) struct Args {
    /// Case file (TOML) with `[noise]` and `[limits]` (docs/case.md); without it the defaults apply.
    #[arg(long)]
    pub(crate) case: Option<PathBuf>,
    /// Output drive file: .drv (RPC III, default noise.drv) or .csv.
    #[arg(long, default_value = "noise.drv")]
    pub(crate) out: PathBuf,
    /// Override the case's seed.
    #[arg(long)]
    pub(crate) seed: Option<u64>,
    /// Print the summary as JSON (docs/json.md, TWR).
    #[arg(long)]
    pub(crate) json: bool,
}

#[derive(serde::Serialize)]
struct Channel {
    name: String,
    rms_m: f64,
    requested_rms_m: f64,
    peak_m: f64,
    peak_velocity_m_s: f64,
    /// Factor applied to respect the limits (1 = as requested).
    scale: f64,
    limit_disp_m: f64,
    limit_vel_m_s: f64,
}

#[derive(serde::Serialize)]
struct Report {
    out: String,
    dt: f64,
    samples: usize,
    duration_s: f64,
    f_lo: f64,
    f_hi: f64,
    pink_fraction: f64,
    seed: u64,
    limits_from: &'static str,
    channels: Vec<Channel>,
}

pub(crate) fn run(a: Args) -> Result<ExitCode> {
    let case = match &a.case {
        Some(p) => TwrCase::read(p)?,
        None => TwrCase::default(),
    };
    let what = a.case.as_ref().map_or("defaults".to_string(), |p| format!("case file {}", p.display()));
    let mut s = case.noise_settings().map_err(|e| anyhow::anyhow!("{what}: {e}"))?;
    if let Some(seed) = a.seed {
        s.seed = seed;
    }
    let names = case.drive_names().map_err(|e| anyhow::anyhow!("{what}: {e}"))?;
    let limits = case.drive_limits(names.len(), &[]).map_err(|e| anyhow::anyhow!("{what}: {e}"))?;
    for (key, v) in [("dt", s.dt), ("duration_s", s.duration_s)] {
        if !(v > 0.0 && v.is_finite()) {
            anyhow::bail!("{what}: [noise] {key} = {v} s must be positive and finite");
        }
    }
    // The record is held in memory: its length is checked against the documented limit before anything is made.
    let samples = (s.duration_s / s.dt).round();
    if !((16.0..=MAX_NOISE_SAMPLES as f64).contains(&samples)) {
        anyhow::bail!(
            "{what}: [noise] duration_s = {} s at dt = {} s is {samples:e} samples per drive ({:.3e} bytes for {} drives); at least 16, and the limit is {MAX_NOISE_SAMPLES} samples per drive (docs/formats.md)",
            s.duration_s,
            s.dt,
            noise_bytes(samples, names.len()),
            names.len()
        );
    }
    let ex = ::twr::excitation::noise(&s, Some(&limits)).with_context(|| format!("noise from {what}"))?;
    let rms = |x: &[f64]| (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt();
    let channels: Vec<Channel> = ex
        .drives
        .iter()
        .enumerate()
        .map(|(j, x)| Channel {
            name: names[j].clone(),
            rms_m: rms(x),
            requested_rms_m: s.rms[j],
            peak_m: x.iter().fold(0.0f64, |m, v| m.max(v.abs())),
            peak_velocity_m_s: x.windows(2).fold(0.0f64, |m, w| m.max((w[1] - w[0]).abs())) / s.dt,
            scale: ex.scale[j],
            limit_disp_m: limits.disp[j],
            limit_vel_m_s: limits.vel[j],
        })
        .collect();
    let th = TimeHistory::new(s.dt, names.iter().map(|n| ChannelInfo::new(n.clone(), "m")).collect(), ex.drives)
        .map_err(anyhow::Error::msg)?;
    th.write(&a.out).with_context(|| format!("writing {}", a.out.display()))?;
    let report = Report {
        out: a.out.display().to_string(),
        dt: s.dt,
        samples: th.len(),
        duration_s: th.duration(),
        f_lo: s.f_lo,
        f_hi: s.f_hi,
        pink_fraction: s.pink_fraction,
        seed: s.seed,
        limits_from: if case.has_limits { "case" } else { "defaults" },
        channels,
    };
    if a.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        eprintln!(
            "{}: {} drives × {} samples at {} Hz ({} s), band {}–{} Hz, pink share {}",
            report.out,
            report.channels.len(),
            report.samples,
            1.0 / s.dt,
            report.duration_s,
            s.f_lo,
            s.f_hi,
            s.pink_fraction
        );
        eprintln!("{:<12} {:>11} {:>11} {:>12} {:>7}", "drive", "rms [m]", "peak [m]", "peak [m/s]", "scale");
        for c in &report.channels {
            eprintln!(
                "{:<12} {:>11.4e} {:>11.4e} {:>12.4e} {:>7.3}",
                c.name, c.rms_m, c.peak_m, c.peak_velocity_m_s, c.scale
            );
        }
        if report.channels.iter().any(|c| c.scale < 1.0) {
            eprintln!(
                "note: drives with scale < 1 were lowered to stay inside their limits ({} limits)",
                report.limits_from
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}
