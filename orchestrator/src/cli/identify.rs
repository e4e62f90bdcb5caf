//! `railrig identify SYSTEM --out FRF [--noise NOISE.drv] [--json]`: plays the identification noise on a
//! system whose drive inputs are open and estimates the MIMO FRF (Welch H1/H2/Hv, docs/twr.md); or, with
//! `--drive D --response R` and no system, estimates it from a physical rig's measured records.
use ::twr::{Estimator, Frf, WelchSettings, Window};
use anyhow::{bail, Context, Result};
use cosim::execution::{AlgorithmChoice, AlgorithmName};
use railrig::twr::case::TwrCase;
use railrig::twr::identify::{
    band_summary, identify_records, identify_system, sub_bands, welch_for, BandSummary, COHERENCE_WARN,
};
use railrig::twr::{RigOptions, SystemRig};
use signals::{ChannelInfo, TimeHistory};
use std::path::PathBuf;
use std::process::ExitCode;

/// How a system is run as a rig (shared by `identify` and `iterate`).
#[derive(clap::Args, Debug, Clone)]
pub(crate) struct RigArgs {
    /// Drive mapping `CHANNEL=component.input` (or `=systemInput`), repeatable; unmapped channels go to the
    /// input of the same name, else to the open inputs in order.
    #[arg(long = "map", value_name = "CHANNEL=INPUT")]
    pub(crate) map: Vec<String>,
    /// Response channel `component.variable`, repeatable (default: every Real output of the system; for
    /// measured files: channel names of the response file, default all).
    #[arg(long = "record", value_name = "NAME")]
    pub(crate) record: Vec<String>,
    /// Master step [s] (default: the system file's base step — 0.125 ms for `railrig rig` — else the drive's
    /// sample interval; must divide the drive interval). Responses are recorded at it and decimated to the
    /// drive interval through an anti-alias filter (docs/twr.md).
    #[arg(long)]
    pub(crate) step: Option<f64>,
    /// Master algorithm, fixed step: jacobi or gauss-seidel, each with its default inputs. Default for an
    /// .ssp/.ssd: Gauss-Seidel with linear inputs (the rig's stable choice, docs/rig.md; SSP does not carry
    /// the algorithm); for a single .fmu: Jacobi with held inputs (one FMU has no coupling to order; the drive
    /// is held over each sample).
    #[arg(long, value_parser = fixed_step_algorithm)]
    pub(crate) algorithm: Option<AlgorithmName>,
    /// Parameter override `component.variable=value` (Real), repeatable.
    #[arg(long = "set")]
    pub(crate) sets: Vec<String>,
}

/// `--algorithm`: the master's one name parser, refused at parse time when the name is not fixed-step (the
/// rig plays its drive at a fixed step).
fn fixed_step_algorithm(s: &str) -> std::result::Result<AlgorithmName, String> {
    let name: AlgorithmName = s.parse()?;
    AlgorithmChoice::fixed_step(name, None).map(|_| name)
}

impl RigArgs {
    pub(crate) fn options(&self, system: Option<&std::path::Path>) -> Result<RigOptions> {
        let single_fmu = system.and_then(|p| p.extension()).is_some_and(|e| e.eq_ignore_ascii_case("fmu"));
        let name =
            self.algorithm.unwrap_or(if single_fmu { AlgorithmName::Jacobi } else { AlgorithmName::GaussSeidel });
        let mut o = RigOptions {
            algorithm: AlgorithmChoice::fixed_step(name, None).map_err(anyhow::Error::msg)?,
            step: self.step,
            responses: self.record.clone(),
            ..RigOptions::default()
        };
        for m in &self.map {
            let (c, t) = m.split_once('=').with_context(|| format!("--map '{m}': expected CHANNEL=INPUT"))?;
            o.drive_map.push((c.to_string(), t.to_string()));
        }
        for s in &self.sets {
            let (name, v) =
                s.split_once('=').with_context(|| format!("--set '{s}': expected component.variable=value"))?;
            let (c, var) =
                name.split_once('.').with_context(|| format!("--set '{s}': expected component.variable=value"))?;
            let x: f64 = v.parse().with_context(|| format!("--set '{s}': '{v}' is not a number"))?;
            o.sets.push((c.to_string(), var.to_string(), x));
        }
        Ok(o)
    }
}

#[derive(clap::Args, Debug)]
pub(crate) struct Args {
    /// The system (.ssp, .ssd or .fmu) whose open drive inputs are played. Omit it with --drive/--response.
    pub(crate) system: Option<PathBuf>,
    /// FRF file to write (docs/twr.md, `.frf`).
    #[arg(long)]
    pub(crate) out: PathBuf,
    /// Noise drive file (RPC III or CSV, e.g. from `railrig noise`); default: generated from --case.
    #[arg(long)]
    pub(crate) noise: Option<PathBuf>,
    /// Case file: `[noise]` (when --noise is not given) and `[limits]` (checked before the noise is played).
    #[arg(long)]
    pub(crate) case: Option<PathBuf>,
    /// Measured drive file of a physical rig's noise run (with --response, no system).
    #[arg(long, requires = "response", conflicts_with_all = ["system", "noise"])]
    pub(crate) drive: Option<PathBuf>,
    /// Measured response file recorded with --drive.
    #[arg(long, requires = "drive")]
    pub(crate) response: Option<PathBuf>,
    #[command(flatten)]
    pub(crate) rig: RigArgs,
    #[command(flatten)]
    pub(crate) welch: WelchArgs,
    /// Control band [Hz] of the coherence / condition summary, `LO,HI` (the one control band, docs/twr.md).
    #[arg(long, default_value = "0.5,30")]
    pub(crate) band: String,
    /// Print the summary as JSON (docs/json.md, TWR).
    #[arg(long)]
    pub(crate) json: bool,
}

#[derive(clap::Args, Debug, Clone)]
pub(crate) struct WelchArgs {
    /// Frame length [samples] (even); default from --zeta and --f-min (Δf ≤ ζ·f_min/2), limited by the record.
    #[arg(long)]
    pub(crate) nfft: Option<usize>,
    /// Overlap of consecutive frames (fraction).
    #[arg(long, default_value_t = 0.5)]
    pub(crate) overlap: f64,
    #[arg(long, value_enum, default_value_t = Win::Hann)]
    pub(crate) window: Win,
    #[arg(long, value_enum, default_value_t = Est::H1)]
    pub(crate) estimator: Est,
    /// Lowest modal damping ratio expected (frame length rule).
    #[arg(long, default_value_t = 0.02)]
    pub(crate) zeta: f64,
    /// Lowest mode frequency expected [Hz] (frame length rule).
    #[arg(long, default_value_t = 1.0)]
    pub(crate) f_min: f64,
    /// Fewest frames averaged when the frame length is chosen automatically.
    #[arg(long, default_value_t = 32)]
    pub(crate) min_averages: usize,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Win {
    Hann,
    Rect,
}
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Est {
    H1,
    H2,
    Hv,
    /// Local polynomial method (leakage-free; docs/twr.md).
    Lpm,
}

impl WelchArgs {
    fn settings(&self, dt: f64, len: usize) -> Result<(WelchSettings, Option<String>)> {
        if !(0.0..1.0).contains(&self.overlap) {
            bail!("--overlap must be within [0, 1)");
        }
        let (mut w, note) = match self.nfft {
            Some(n) => {
                if n < 8 || n % 2 != 0 {
                    bail!("--nfft must be even and at least 8");
                }
                (WelchSettings { nfft: n, overlap: 0.5, window: Window::Hann, estimator: Estimator::H1 }, None)
            }
            None => {
                if !(self.zeta > 0.0 && self.f_min > 0.0) {
                    bail!("--zeta and --f-min must be positive");
                }
                welch_for(dt, len, self.zeta, self.f_min, self.min_averages.max(1))
            }
        };
        if w.nfft > len {
            bail!("the record has {len} samples, fewer than one frame of {}; give a longer noise record or a smaller --nfft", w.nfft);
        }
        w.overlap = self.overlap;
        w.window = match self.window {
            Win::Hann => Window::Hann,
            Win::Rect => Window::Rect,
        };
        w.estimator = match self.estimator {
            Est::H1 => Estimator::H1,
            Est::H2 => Estimator::H2,
            Est::Hv => Estimator::Hv,
            Est::Lpm => Estimator::Lpm,
        };
        Ok((w, note))
    }
}

pub(crate) fn parse_band(s: &str) -> Result<(f64, f64)> {
    let (a, b) = s.split_once(',').with_context(|| format!("band '{s}': expected LO,HI in Hz"))?;
    let (lo, hi): (f64, f64) = (
        a.trim().parse().with_context(|| format!("band '{s}'"))?,
        b.trim().parse().with_context(|| format!("band '{s}'"))?,
    );
    if !(lo >= 0.0 && hi > lo) {
        bail!("band '{s}': need 0 ≤ LO < HI");
    }
    Ok((lo, hi))
}

#[derive(serde::Serialize)]
struct Report {
    source: String,
    out: String,
    dt: f64,
    nfft: usize,
    df: f64,
    overlap: f64,
    window: Window,
    estimator: Estimator,
    averages: usize,
    skipped: usize,
    n_in: usize,
    n_out: usize,
    in_names: Vec<String>,
    out_names: Vec<String>,
    band: BandSummary,
    /// The control band split in sub-bands (0.5–2, 2–10, 10–30 Hz within it), per response channel.
    sub_bands: Vec<BandSummary>,
    /// Master algorithm and step the system was run with (null for measured records).
    master: Option<Master>,
    notes: Vec<String>,
}

#[derive(serde::Serialize)]
struct Master {
    algorithm: String,
    step_s: f64,
    step_from: String,
}

fn noise_history(a: &Args) -> Result<(TimeHistory, Option<::twr::DriveLimits>)> {
    let case = match &a.case {
        Some(p) => Some(TwrCase::read(p)?),
        None => None,
    };
    let th = match &a.noise {
        Some(p) => {
            let th = TimeHistory::read(p).with_context(|| format!("noise file {}", p.display()))?;
            if th.is_empty() || th.channels.is_empty() {
                bail!("noise file {}: no samples", p.display());
            }
            th
        }
        None => {
            let c = case.clone().unwrap_or_default();
            let s = c.noise_settings().map_err(anyhow::Error::msg)?;
            let names = c.drive_names().map_err(anyhow::Error::msg)?;
            let l = c.drive_limits(names.len(), &[]).map_err(anyhow::Error::msg)?;
            let ex = ::twr::excitation::noise(&s, Some(&l))?;
            TimeHistory::new(s.dt, names.iter().map(|n| ChannelInfo::new(n.clone(), "m")).collect(), ex.drives)
                .map_err(anyhow::Error::msg)?
        }
    };
    // limits: the case's if it has them (the noise must respect the rig), else none for a given file
    let limits = match &case {
        Some(c) if c.has_limits || a.noise.is_none() => {
            Some(c.drive_limits(th.channels.len(), &[]).map_err(anyhow::Error::msg)?)
        }
        None if a.noise.is_none() => {
            Some(TwrCase::default().drive_limits(th.channels.len(), &[]).map_err(anyhow::Error::msg)?)
        }
        _ => None,
    };
    Ok((th, limits))
}

pub(crate) fn run(a: Args) -> Result<ExitCode> {
    let (lo, hi) = parse_band(&a.band)?;
    let mut master = None;
    let (frf, mut notes, source): (Frf, Vec<String>, String) = match (&a.system, &a.drive, &a.response) {
        (None, Some(d), Some(r)) => {
            let dth = TimeHistory::read(d).with_context(|| format!("measured drive {}", d.display()))?;
            let rth = TimeHistory::read(r).with_context(|| format!("measured response {}", r.display()))?;
            let (w, note) = a.welch.settings(dth.dt, dth.len())?;
            let (frf, mut notes) = identify_records(&dth, &rth, &a.rig.record, &w)
                .with_context(|| format!("identifying from {} and {}", d.display(), r.display()))?;
            notes.extend(note);
            (frf, notes, format!("{} + {}", d.display(), r.display()))
        }
        (Some(sys), None, None) => {
            let (noise, limits) = noise_history(&a)?;
            let (w, note) = a.welch.settings(noise.dt, noise.len())?;
            let mut rig = SystemRig::open(sys, a.rig.options(Some(sys))?)?;
            let h = rig.step(noise.dt);
            master =
                Some(Master { algorithm: rig.algorithm_name().into(), step_s: h, step_from: rig.step_source().into() });
            if !a.json {
                println!(
                    "playing {} s of noise on {}: {}, master step {h} s (from {}), responses decimated {}× to {} s",
                    noise.duration(),
                    sys.display(),
                    rig.algorithm_name(),
                    rig.step_source(),
                    (noise.dt / h).round(),
                    noise.dt
                );
            }
            let bar = (!a.json && std::io::IsTerminal::is_terminal(&std::io::stderr())).then(|| {
                let b = indicatif::ProgressBar::new_spinner();
                b.set_message(format!("playing {} s of noise on {}", noise.duration(), sys.display()));
                b.enable_steady_tick(std::time::Duration::from_millis(200));
                b
            });
            let r = identify_system(&mut rig, &noise, limits.as_ref(), &w);
            if let Some(b) = bar {
                b.finish_and_clear();
            }
            let (frf, mut notes) = r.with_context(|| format!("identifying {}", sys.display()))?;
            notes.extend(note);
            (frf, notes, sys.display().to_string())
        }
        _ => bail!("give a SYSTEM (optionally with --noise), or --drive and --response for measured records"),
    };
    ::twr::files::write_frf(&a.out, &frf)?;
    let band = band_summary(&frf, lo, hi);
    if band.low_coherence_lines > 0 {
        notes.push(format!(
            "{} lines in {lo}–{hi} Hz have a multiple coherence below 0.6 on some response",
            band.low_coherence_lines
        ));
    }
    let subs: Vec<BandSummary> = sub_bands(lo, hi).into_iter().map(|(l, h)| band_summary(&frf, l, h)).collect();
    for b in &subs {
        for (o, c) in b.coherence_mean.iter().enumerate() {
            if b.lines > 0 && *c < COHERENCE_WARN {
                let name = frf.out_names.get(o).cloned().unwrap_or_else(|| format!("y{}", o + 1));
                notes.push(format!("warning: {name}: mean coherence {c:.3} in {}–{} Hz is below {COHERENCE_WARN}; the inverse there follows noise or nonlinearity (more or stronger noise, or a more linear rig)", b.f_lo, b.f_hi));
            }
        }
    }
    let report = Report {
        source,
        out: a.out.display().to_string(),
        dt: frf.dt,
        nfft: frf.nfft,
        df: frf.df(),
        overlap: a.welch.overlap,
        window: match a.welch.window {
            Win::Hann => Window::Hann,
            Win::Rect => Window::Rect,
        },
        estimator: frf.estimator,
        averages: frf.averages,
        skipped: frf.skipped,
        n_in: frf.n_in,
        n_out: frf.n_out,
        in_names: frf.in_names.clone(),
        out_names: frf.out_names.clone(),
        band,
        sub_bands: subs,
        master,
        notes,
    };
    if a.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        println!(
            "{}: {}×{} FRF ({:?}), nfft {} (Δf {:.4} Hz), {} averages{}, from {}",
            report.out,
            report.n_out,
            report.n_in,
            report.estimator,
            report.nfft,
            report.df,
            report.averages,
            if report.skipped > 0 { format!(" ({} skipped)", report.skipped) } else { String::new() },
            report.source
        );
        println!(
            "{} lines in {}–{} Hz: cond max {:.3e}, median {:.3e}",
            report.band.lines, lo, hi, report.band.cond_max, report.band.cond_median
        );
        let head: String =
            report.sub_bands.iter().map(|b| format!(" {:>11}", format!("{}–{} Hz", b.f_lo, b.f_hi))).collect();
        println!("{:<24} {:>9} {:>9}  mean γ² per band:{head}", "response", "γ² min", "γ² mean");
        for (o, name) in report.out_names.iter().enumerate() {
            let per: String = report.sub_bands.iter().map(|b| format!(" {:>11.4}", b.coherence_mean[o])).collect();
            println!(
                "{:<24} {:>9.4} {:>9.4}                  {per}",
                name, report.band.coherence_min[o], report.band.coherence_mean[o]
            );
        }
        for n in &report.notes {
            println!("note: {n}");
        }
    }
    Ok(ExitCode::SUCCESS)
}
