//! `railrig iterate SYSTEM --frf FRF --target TARGET --iterations N --out DRIVE.drv [--json]`: TWR drive
//! iteration on a system whose drive inputs are open (docs/twr.md): U₁ = α·H⁺·Y_t, then U ← U + β·H⁺·E per
//! pass, with per-channel errors each pass, β back-off and return to the best drive, drive limits checked
//! before every drive is played, ramps in and out. The best drive is written as RPC III (or CSV).
//!
//! `railrig iterate --frf FRF --target TARGET --drive D --response R --out NEXT.drv [--json]` (no system):
//! one offline step for a physical rig — the per-channel errors of the measured response R to the drive D
//! that was played, and the next drive `D + β·ramp·H⁺·(TARGET − R)`, limits checked (with back-off) before
//! it is written ([`::twr::Iteration::from_drive`]).
use super::identify::{parse_band, RigArgs};
use ::twr::inverse::{InverseSettings, Regularisation};
use ::twr::iterate::{Action, Stop};
use ::twr::metrics::ChannelMetrics;
use ::twr::IterSettings;
use anyhow::{bail, Context, Result};
use railrig::twr::case::TwrCase;
use railrig::twr::run::iterate_system;
use railrig::twr::run::COUPLER_INPUT;
use railrig::twr::SystemRig;
use signals::{ChannelInfo, TimeHistory};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args, Debug)]
pub(crate) struct Args {
    /// The system (.ssp, .ssd or .fmu) whose open drive inputs are played. Omit it with --drive/--response
    /// or for an offline --history.
    pub(crate) system: Option<PathBuf>,
    /// Offline step: the drive last played on a physical rig (RPC III or CSV, at the FRF's rate). With
    /// --history: checked to be the history's next drive (to 1e-4 of each channel's peak: int16 files pass).
    #[arg(long, requires = "response", conflicts_with = "system")]
    pub(crate) drive: Option<PathBuf>,
    /// Offline step: the response measured to --drive (one channel per FRF response, same length). With
    /// --history: the response to the history's next drive, recorded as its next pass.
    #[arg(long, conflicts_with = "system")]
    pub(crate) response: Option<PathBuf>,
    /// FRF file from `railrig identify` (its response names are the channels recorded). With an existing
    /// --history only together with --branch (the history keeps its own).
    #[arg(long)]
    pub(crate) frf: Option<PathBuf>,
    /// Target time history (RPC III or CSV), one channel per FRF response; resampled to the FRF rate.
    #[arg(long)]
    pub(crate) target: Option<PathBuf>,
    /// Maximum passes (drives played), default 10; not used by the history-free offline step. May be raised
    /// when an offline --history is continued.
    #[arg(long)]
    pub(crate) iterations: Option<usize>,
    /// Output drive file: .drv (RPC III) or .csv. On a system: the best drive; offline: the next drive to play
    /// (the best one once the iteration has stopped). Optional with --history (the history holds
    /// next_drive.csv).
    #[arg(long)]
    pub(crate) out: Option<PathBuf>,
    /// Iteration-history directory (docs/twr.md "Iteration history"). With a system: written as each pass
    /// ends (a new directory, or this same command's unfinished one, continued after its last pass).
    /// Without: created (with --frf, --target) or continued offline.
    #[arg(long)]
    pub(crate) history: Option<PathBuf>,
    /// Offline --history: go on from this pass; the passes after it are set aside (rolled-back-K/), 0 = from
    /// the first drive. With --branch: the pass the branch starts from (default: the best pass).
    #[arg(long, requires = "history")]
    pub(crate) from_pass: Option<usize>,
    /// Offline --history: start a new history in this directory from one pass of --history, with the
    /// settings given here (the others as in --history).
    #[arg(long, requires = "history", conflicts_with_all = ["system", "response"])]
    pub(crate) branch: Option<PathBuf>,
    /// List the passes of --history (as `railrig history`).
    #[arg(long, requires = "history")]
    pub(crate) list: bool,
    /// Case file: `[limits]` (drive displacement/velocity, response force limits).
    #[arg(long)]
    pub(crate) case: Option<PathBuf>,
    /// First-drive gain α (Eq. 3), default 0.7.
    #[arg(long)]
    pub(crate) alpha: Option<f64>,
    /// Update gain β (Eq. 4), default 0.8.
    #[arg(long)]
    pub(crate) beta: Option<f64>,
    /// Stop when every weighted channel's RMS error is below this (fraction), default 0.01.
    #[arg(long)]
    pub(crate) tol: Option<f64>,
    /// Fixed gain: no back-off to the best drive on divergence.
    #[arg(long)]
    pub(crate) no_backoff: bool,
    /// Back-off factor on β (and on a channel's gain), default 0.5.
    #[arg(long)]
    pub(crate) backoff_factor: Option<f64>,
    /// Stop (stalled) when β would fall below this, default 0.02.
    #[arg(long)]
    pub(crate) min_beta: Option<f64>,
    /// Ramp in/out of every drive [s], default 1.
    #[arg(long)]
    pub(crate) ramp: Option<f64>,
    /// Control band [Hz] of the inverse and of the errors (mean removed), `LO,HI`, default 0.5,30.
    #[arg(long)]
    pub(crate) band: Option<String>,
    /// Judge a pass by its worst channel and use one gain for all (the paper's law); default: per-channel
    /// gains, a channel whose error grew gets its share of the update backed off (docs/twr.md).
    #[arg(long)]
    pub(crate) worst_channel: bool,
    /// Update the FRF the iteration inverts from every pass's own drive and response (the model update,
    /// docs/twr.md, with `twr::ModelUpdate`'s defaults); recorded in the --history manifest. On a system only.
    #[arg(long)]
    pub(crate) model_update: bool,
    /// Target channel the coupler actuator (u7) plays in every pass as it is, not iterated (the line's coupler
    /// force, e.g. FC [N]); it leaves the target and joins the written drive. On a system only.
    #[arg(long, value_name = "CHANNEL")]
    pub(crate) coupler: Option<String>,
    /// Split the update into frequency bands at these inner edges [Hz] (`2,10`: 3 bands), each backed off on
    /// its own per channel (crossovers 0.5 Hz wide; docs/twr.md); recorded in the --history manifest.
    #[arg(long, value_name = "HZ,HZ,...")]
    pub(crate) band_edges: Option<String>,
    /// Width of the band's cosine edges [Hz], default 0.5.
    #[arg(long)]
    pub(crate) taper: Option<f64>,
    /// Regularisation: `tikhonov:EPS`, `truncation:KAPPA` or `none`; default tikhonov:1e-3.
    #[arg(long)]
    pub(crate) reg: Option<String>,
    /// Response weights (inverse and pass score), comma-separated, one per response.
    #[arg(long)]
    pub(crate) weights: Option<String>,
    #[command(flatten)]
    pub(crate) rig: RigArgs,
    /// Print the result as JSON (docs/json.md, TWR).
    #[arg(long)]
    pub(crate) json: bool,
}

/// The iteration settings the flags give, starting from `base` (a history's) or the defaults.
pub(super) fn settings(
    a: &Args,
    n_in: usize,
    out_names: &[String],
    base: Option<(&InverseSettings, &IterSettings)>,
) -> Result<(InverseSettings, IterSettings)> {
    let d_inv = InverseSettings {
        reg: Regularisation::Tikhonov { eps: 1e-3 },
        f_lo: 0.5,
        f_hi: 30.0,
        taper_hz: 0.5,
        weights: Vec::new(),
    };
    let d_s = IterSettings {
        passes: 10,
        per_channel: true,
        band: ::twr::ControlBand { f_lo: 0.5, f_hi: 30.0, edge_hz: 0.5 },
        ..IterSettings::default()
    };
    let (mut inv, mut s) = match base {
        Some((i, s)) => (i.clone(), s.clone()),
        None => (d_inv, d_s),
    };
    if let Some(b) = &a.band {
        let (lo, hi) = parse_band(b)?;
        (inv.f_lo, inv.f_hi, s.band.f_lo, s.band.f_hi) = (lo, hi, lo, hi);
    }
    if let Some(t) = a.taper {
        (inv.taper_hz, s.band.edge_hz) = (t, t);
    }
    if let Some(r) = &a.reg {
        inv.reg = parse_reg(r)?;
    }
    if let Some(w) = &a.weights {
        let w = w
            .split(',')
            .map(|x| x.trim().parse::<f64>().with_context(|| format!("--weights: '{x}' is not a number")))
            .collect::<Result<Vec<_>>>()?;
        if w.len() != out_names.len() {
            bail!("--weights: {} values for {} responses", w.len(), out_names.len());
        }
        (inv.weights, s.weights) = (w.clone(), w);
    }
    if let Some(p) = &a.case {
        let c = TwrCase::read(p)?;
        s.limits =
            Some(c.drive_limits(n_in, out_names).map_err(|e| anyhow::anyhow!("case file {}: {e}", p.display()))?);
    }
    let set = |x: &mut f64, v: Option<f64>| {
        if let Some(v) = v {
            *x = v;
        }
    };
    set(&mut s.alpha, a.alpha);
    set(&mut s.beta, a.beta);
    set(&mut s.tol, a.tol);
    set(&mut s.backoff_factor, a.backoff_factor);
    set(&mut s.min_beta, a.min_beta);
    set(&mut s.ramp_s, a.ramp);
    if let Some(n) = a.iterations {
        s.passes = n;
    }
    if a.no_backoff {
        s.backoff = false;
    }
    if a.worst_channel {
        s.per_channel = false;
    }
    Ok((inv, s))
}

/// Flags that change how the iteration updates its drive (everything but the stop criteria).
pub(super) fn update_flags(a: &Args) -> Vec<&'static str> {
    let given = [
        ("--alpha", a.alpha.is_some()),
        ("--beta", a.beta.is_some()),
        ("--no-backoff", a.no_backoff),
        ("--backoff-factor", a.backoff_factor.is_some()),
        ("--min-beta", a.min_beta.is_some()),
        ("--ramp", a.ramp.is_some()),
        ("--band", a.band.is_some()),
        ("--worst-channel", a.worst_channel),
        ("--taper", a.taper.is_some()),
        ("--reg", a.reg.is_some()),
        ("--weights", a.weights.is_some()),
        ("--case", a.case.is_some()),
    ];
    given.iter().filter(|(_, g)| *g).map(|(n, _)| *n).collect()
}

fn parse_reg(s: &str) -> Result<Regularisation> {
    let (k, v) = s.split_once(':').unwrap_or((s, ""));
    let num = |v: &str| -> Result<f64> {
        let x: f64 = v.parse().with_context(|| format!("--reg '{s}': '{v}' is not a number"))?;
        if !(x.is_finite() && x > 0.0) {
            bail!("--reg '{s}': the parameter must be positive");
        }
        Ok(x)
    };
    Ok(match k {
        "none" => Regularisation::None,
        "tikhonov" => Regularisation::Tikhonov { eps: num(v)? },
        "truncation" => Regularisation::Truncation { kappa: num(v)? },
        _ => bail!("--reg '{s}': expected tikhonov:EPS, truncation:KAPPA or none"),
    })
}

#[derive(serde::Serialize)]
struct PassOut {
    pass: usize,
    gain: f64,
    /// Worst weighted RMS error; null for a failed pass.
    worst_rms_error: Option<f64>,
    action: Action,
    next_beta: f64,
    drive_peak_m: Vec<f64>,
    /// Per response channel, null for a failed pass.
    channels: Option<Vec<ChannelMetrics>>,
    notes: Vec<String>,
}

#[derive(serde::Serialize)]
struct Report {
    system: String,
    frf: String,
    target: String,
    out: String,
    history: Option<String>,
    dt: f64,
    samples: usize,
    drives: Vec<String>,
    /// The target channel played as u7 (`--coupler`).
    coupler: Option<String>,
    responses: Vec<String>,
    stop: Stop,
    best_pass: usize,
    best_worst_rms_error: f64,
    /// The best pass's metrics per response channel.
    best: Vec<ChannelMetrics>,
    passes: Vec<PassOut>,
    limits: Option<::twr::DriveLimits>,
    notes: Vec<String>,
}

pub(super) fn pct(x: f64) -> String {
    if x.is_finite() {
        format!("{:.3}", 100.0 * x)
    } else {
        "—".into()
    }
}

/// The offline step's report (docs/json.md, TWR).
#[derive(serde::Serialize)]
struct StepReport {
    mode: &'static str,
    frf: String,
    target: String,
    drive: String,
    response: String,
    out: String,
    dt: f64,
    samples: usize,
    drives: Vec<String>,
    responses: Vec<String>,
    /// Worst weighted RMS error of the measured response.
    worst_rms_error: Option<f64>,
    /// Per response channel: the errors of the measured response to --drive.
    channels: Option<Vec<ChannelMetrics>>,
    /// Gain of the update written (β, less after limit back-offs).
    beta: f64,
    limits_hit: Vec<::twr::iterate::LimitEvent>,
    limits: Option<::twr::DriveLimits>,
    notes: Vec<String>,
}

/// Puts a file's channels in `names`' order when its names allow it (else file order, with a note).
pub(super) fn align_drive(
    th: TimeHistory,
    names: &[String],
    what: &str,
    notes: &mut Vec<String>,
) -> Result<TimeHistory> {
    if th.channels.len() != names.len() {
        bail!("{what} has {} channels, the FRF has {} drives ({})", th.channels.len(), names.len(), names.join(", "));
    }
    let idx: Option<Vec<usize>> = names.iter().map(|n| th.channel_index(n)).collect();
    match idx {
        Some(p) if p.iter().enumerate().any(|(i, &j)| i != j) => {
            notes.push(format!("{what} channels reordered by name to the FRF's drive order"));
            Ok(TimeHistory {
                dt: th.dt,
                channels: p.iter().map(|&j| th.channels[j].clone()).collect(),
                data: p.iter().map(|&j| th.data[j].clone()).collect(),
            })
        }
        Some(_) => Ok(th),
        None => {
            notes.push(format!("{what} channel names do not match the FRF's drives; taken in file order"));
            Ok(th)
        }
    }
}

fn run_offline(
    a: &Args,
    frf: ::twr::Frf,
    target: TimeHistory,
    inv: InverseSettings,
    mut s: IterSettings,
    drive: &std::path::Path,
    response: &std::path::Path,
) -> Result<ExitCode> {
    let mut notes = Vec::new();
    let read =
        |p: &std::path::Path, what: &str| TimeHistory::read(p).with_context(|| format!("{what} {}", p.display()));
    let (d, r) = (read(drive, "drive")?, read(response, "response")?);
    for (th, what) in [(&d, "drive"), (&r, "response")] {
        if (th.dt - frf.dt).abs() > 1e-9 * frf.dt {
            bail!("the {what} is sampled at {:.6} Hz, the FRF at {:.6} Hz; the drive and its response must be at the FRF's rate", 1.0 / th.dt, 1.0 / frf.dt);
        }
    }
    if d.len() != r.len() {
        bail!("the drive has {} samples, the response {}; they must cover the same run", d.len(), r.len());
    }
    let in_names: Vec<String> = if frf.in_names.len() == frf.n_in {
        frf.in_names.clone()
    } else {
        (1..=frf.n_in).map(|j| format!("u{j}")).collect()
    };
    let d = align_drive(d, &in_names, "drive", &mut notes)?;
    let (target, tn) = railrig::twr::run::align_target(&frf, &target)?;
    let (r, rn) = railrig::twr::run::align_target(&frf, &r).map_err(|e| anyhow::anyhow!("response: {e}"))?;
    notes.extend(tn);
    notes.extend(rn.map(|n| n.replace("target", "response")));
    // One update: score the measured pass and always build the next drive (no convergence stop).
    s.passes = 2;
    s.tol = 0.0;
    let limits = s.limits.clone();
    let inverse = ::twr::inverse::invert(&frf, &inv)?;
    let mut it = ::twr::Iteration::from_drive(&inverse, &target, s, d.data).context("offline step")?;
    it.set_force_model(&frf).context("force limits")?;
    if it.target()[0].len() != r.len() {
        bail!(
            "the response has {} samples, the target {} at the FRF's rate; record the response to the whole drive",
            r.len(),
            it.target()[0].len()
        );
    }
    let stop = it.record(&r.data).context("scoring the measured response")?;
    let last = it.history.last().cloned().expect("one recorded pass");
    notes.extend(it.notes.iter().cloned());
    if stop == Some(Stop::Stalled) {
        bail!("no next drive within the limits (β fell below --min-beta while backing off): {}", notes.join("; "));
    }
    let th = TimeHistory::new(
        it.dt(),
        in_names.iter().map(|n| ChannelInfo::new(n.clone(), "m")).collect(),
        it.drive().to_vec(),
    )
    .map_err(anyhow::Error::msg)?;
    let out = a.out.clone().context("give --out for the next drive")?;
    th.write(&out).with_context(|| format!("writing {}", out.display()))?;
    let names = if frf.out_names.len() == frf.n_out {
        frf.out_names.clone()
    } else {
        (1..=frf.n_out).map(|i| format!("y{i}")).collect()
    };
    let report = StepReport {
        mode: "offline step",
        frf: a.frf.as_ref().map(|p| p.display().to_string()).unwrap_or_default(),
        target: a.target.as_ref().map(|p| p.display().to_string()).unwrap_or_default(),
        drive: drive.display().to_string(),
        response: response.display().to_string(),
        out: out.display().to_string(),
        dt: it.dt(),
        samples: th.len(),
        drives: in_names,
        responses: names.clone(),
        worst_rms_error: last.worst_rms_error.is_finite().then_some(last.worst_rms_error),
        channels: last.metrics.clone(),
        beta: last.next_beta,
        limits_hit: last.limits.clone(),
        limits,
        notes,
    };
    if a.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        eprintln!(
            "{:<24} {:>10} {:>10} {:>9} {:>9} {:>9}",
            "response", "rms err %", "peak err %", "rms ratio", "D m=3", "D m=5"
        );
        for (n, c) in names.iter().zip(report.channels.iter().flatten()) {
            eprintln!(
                "{:<24} {:>10} {:>10} {:>9.4} {:>9.4} {:>9.4}",
                n,
                pct(c.rms_error),
                pct(c.peak_error),
                c.rms_ratio,
                c.damage_ratio_m3,
                c.damage_ratio_m5
            );
        }
        eprintln!(
            "measured response: worst RMS error {} %; next drive (β = {:.4}) written to {}",
            pct(last.worst_rms_error),
            report.beta,
            report.out
        );
        for n in &report.notes {
            eprintln!("note: {n}");
        }
    }
    Ok(ExitCode::SUCCESS)
}

pub(crate) fn run(a: Args) -> Result<ExitCode> {
    if a.iterations == Some(0) {
        bail!("--iterations must be at least 1");
    }
    if a.list {
        return super::history::list(a.history.as_deref().expect("clap: --list requires --history"), a.json);
    }
    if a.system.is_none() {
        if let Some(h) = &a.history {
            return super::history::offline(&a, h);
        }
    }
    let (Some(frf_path), Some(target_path)) = (&a.frf, &a.target) else {
        bail!("give --frf and --target (or an existing offline --history)");
    };
    let Some(out_path) = a.out.clone() else { bail!("give --out for the drive to write") };
    let frf = ::twr::files::read_frf(frf_path)?;
    let mut target = TimeHistory::read(target_path).with_context(|| format!("target {}", target_path.display()))?;
    let (inv, s) = settings(&a, frf.n_in, &frf.out_names, None)?;
    let coupler = match &a.coupler {
        Some(_) if a.system.is_none() || a.drive.is_some() => {
            bail!("--coupler needs a SYSTEM to play the coupler force on")
        }
        Some(name) => {
            let x = railrig::twr::run::coupler_drive(&target, name, frf.dt, s.ramp_s)
                .map_err(|e| anyhow::anyhow!("--coupler {name}: target {}: {e}", target_path.display()))?;
            let i = target.channel_index(name).expect("coupler_drive found the channel");
            target.channels.remove(i);
            target.data.remove(i);
            Some((name.clone(), x))
        }
        None => None,
    };
    let (lo, hi) = (s.band.f_lo, s.band.f_hi);
    let limits = s.limits.clone();
    let bands = match &a.band_edges {
        Some(_) if a.system.is_none() || a.drive.is_some() => {
            bail!("--band-edges needs a SYSTEM to iterate on")
        }
        Some(e) => {
            let edges_hz = e
                .split(',')
                .map(|v| v.trim().parse::<f64>().map_err(|_| anyhow::anyhow!("--band-edges: '{v}' is not a frequency")))
                .collect::<Result<Vec<f64>>>()?;
            Some(railrig::twr::run::band_split(edges_hz))
        }
        None => None,
    };
    if a.model_update && (a.system.is_none() || a.drive.is_some()) {
        bail!("--model-update needs a SYSTEM to iterate on (it learns from the passes the system plays)");
    }
    if let (Some(d), Some(r)) = (&a.drive, &a.response) {
        return run_offline(&a, frf, target, inv, s, d, r);
    }
    if a.response.is_some() {
        bail!("--response needs --drive (the drive it was measured with), or --history");
    }
    let Some(system) = a.system.clone() else {
        bail!("give a SYSTEM to iterate on, or --drive D --response R for one offline step of a physical rig");
    };
    let settings = s.clone();
    let mut opts = a.rig.options(Some(&system))?;
    if opts.responses.is_empty() {
        // record exactly the FRF's responses, in its order
        opts.responses = frf.out_names.clone();
    } else if opts.responses.len() != frf.n_out {
        bail!("--record names {} channels, the FRF has {} responses", opts.responses.len(), frf.n_out);
    }
    let mut rig = SystemRig::open(&system, opts)?;
    if let Some((_, x)) = &coupler {
        rig.set_fixed_drive(COUPLER_INPUT, x.clone())?;
    }
    let quiet = a.json;
    let bar = (!quiet && std::io::IsTerminal::is_terminal(&std::io::stderr())).then(|| {
        let b = indicatif::ProgressBar::new(s.passes as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template("pass {pos}/{len} {bar:30} {msg}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b.set_message("playing the first drive");
        b
    });
    let names = if frf.out_names.len() == frf.n_out {
        frf.out_names.clone()
    } else {
        (1..=frf.n_out).map(|i| format!("y{i}")).collect()
    };
    let h = rig.step(frf.dt);
    if !quiet {
        println!(
            "iterating on {}: {}, master step {h} s (from {}), responses decimated {}× to {} s; errors in {lo}–{hi} Hz, mean removed ({})",
            system.display(),
            rig.algorithm_name(),
            rig.step_source(),
            (frf.dt / h).round(),
            frf.dt,
            if s.per_channel { "per-channel gains" } else { "judged by the worst channel" }
        );
        println!(
            "RMS error [%] per response channel and pass ({} passes at most, tol {} %): {}",
            s.passes,
            100.0 * s.tol,
            names.join(" ")
        );
    }
    let update = a.model_update.then(::twr::ModelUpdate::default);
    // a history this same command started and did not end (killed, interrupted) is continued after its
    // last pass; any other existing history is refused
    let mut resumed = None;
    let mut hist = match &a.history {
        Some(d) => {
            let (t, _) = railrig::twr::run::align_target(&frf, &target)?;
            // the target at the FRF's rate, as the iteration sees it
            let tt =
                ::twr::Iteration::new(&::twr::inverse::invert(&frf, &inv)?, &t, settings.clone())?.target().to_vec();
            let system_name = system.display().to_string();
            if d.join("manifest.json").is_file() {
                let (hd, it) = railrig::twr::history::HistoryDir::resume(
                    d,
                    &system_name,
                    (rig.algorithm_name(), h),
                    &frf,
                    &tt,
                    &inv,
                    &settings,
                    update,
                    bands.as_ref(),
                )?;
                resumed = Some(it);
                Some(hd)
            } else {
                let mut hd = railrig::twr::history::HistoryDir::create(
                    d,
                    &system_name,
                    (rig.algorithm_name(), h),
                    &frf,
                    &frf_path.display().to_string(),
                    &tt,
                    &target_path.display().to_string(),
                    &inv,
                    &settings,
                )?;
                if let Some(u) = update {
                    hd.set_model_update(u)?;
                }
                if let Some(b) = &bands {
                    hd.set_band_gains(b.clone())?;
                }
                Some(hd)
            }
        }
        None => None,
    };
    let mut hist_err = None;
    let on_pass = |p: &::twr::PassRecord, it: &::twr::Iteration, drive: &[Vec<f64>], y: &[Vec<f64>]| {
        if let Some(hd) = hist.as_mut() {
            if let Err(e) = hd.pass(p, it, drive, y) {
                hist_err.get_or_insert(e);
            }
        }
        let line = format!(
            "pass {:>2}: worst {:>8} %  gain {:.3}  {:?}  [{}]{}",
            p.pass,
            pct(p.worst_rms_error),
            p.gain,
            p.action,
            p.metrics.as_ref().map_or("failed".to_string(), |m| m
                .iter()
                .map(|c| pct(c.rms_error))
                .collect::<Vec<_>>()
                .join(" ")),
            if it.channel_gains().iter().any(|g| *g < 1.0) {
                format!(
                    "  channel gains [{}]",
                    it.channel_gains().iter().map(|g| format!("{g:.3}")).collect::<Vec<_>>().join(" ")
                )
            } else {
                String::new()
            }
        );
        match &bar {
            Some(b) => {
                b.println(&line);
                b.set_position(p.pass as u64);
                b.set_message(format!("worst {} %, β {:.3}", pct(p.worst_rms_error), p.next_beta));
            }
            None if !quiet => println!("{line}"),
            None => {}
        }
    };
    let result = match resumed {
        Some(it) => {
            let done = it.history.len();
            let d = a.history.as_ref().expect("a resumed run has a history").display();
            match &bar {
                Some(b) => {
                    b.println(format!("continuing the iteration history {d} after pass {done}"));
                    b.set_position(done as u64);
                }
                None if !quiet => println!("continuing the iteration history {d} after pass {done}"),
                None => {}
            }
            let (_, note) = railrig::twr::run::align_target(&frf, &target)?;
            railrig::twr::run::play_passes(&mut rig, &frf, it, limits.as_ref(), note.into_iter().collect(), on_pass)
        }
        None => iterate_system(&mut rig, &frf, &target, &inv, s, update, bands, on_pass),
    };
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    if let Some(e) = hist_err {
        return Err(e.into());
    }
    let out = result.with_context(|| format!("iterating on {}", system.display()))?;
    let it = &out.iteration;
    let mut drive_names = if frf.in_names.len() == frf.n_in {
        frf.in_names.clone()
    } else {
        (1..=frf.n_in).map(|j| format!("u{j}")).collect()
    };
    let mut channels: Vec<ChannelInfo> = drive_names.iter().map(|n| ChannelInfo::new(n.clone(), "m")).collect();
    let mut data = out.drive().to_vec();
    if let Some((_, x)) = &coupler {
        // the written drive replays what the rig played: the coupler force beside the iterated drives
        channels.push(ChannelInfo::new(COUPLER_INPUT, "N"));
        data.push(x.clone());
        drive_names.push(COUPLER_INPUT.to_string());
    }
    let th = TimeHistory::new(it.dt(), channels, data).map_err(anyhow::Error::msg)?;
    th.write(&out_path).with_context(|| format!("writing {}", out_path.display()))?;
    if let Some(hd) = hist.as_mut() {
        hd.finish(out.stop, out.best_pass, &out.notes)?;
    }
    let best = it.history.iter().find(|p| p.pass == out.best_pass).and_then(|p| p.metrics.clone()).unwrap_or_default();
    let report = Report {
        system: system.display().to_string(),
        frf: frf_path.display().to_string(),
        target: target_path.display().to_string(),
        out: out_path.display().to_string(),
        history: a.history.as_ref().map(|h| h.display().to_string()),
        dt: it.dt(),
        samples: th.len(),
        drives: drive_names,
        coupler: coupler.map(|c| c.0),
        responses: names.clone(),
        stop: out.stop,
        best_pass: out.best_pass,
        best_worst_rms_error: it.best_score().unwrap_or(f64::INFINITY),
        best,
        passes: it
            .history
            .iter()
            .map(|p| PassOut {
                pass: p.pass,
                gain: p.gain,
                worst_rms_error: p.worst_rms_error.is_finite().then_some(p.worst_rms_error),
                action: p.action,
                next_beta: p.next_beta,
                drive_peak_m: p.drive_peak.clone(),
                channels: p.metrics.clone(),
                notes: p.notes.clone(),
            })
            .collect(),
        limits,
        notes: out.notes.clone(),
    };
    if a.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        println!(
            "{:<24} {:>10} {:>10} {:>9} {:>9} {:>9} {:>10}",
            "response", "rms err %", "peak err %", "rms ratio", "D m=3", "D m=5", "full band %"
        );
        for (n, c) in names.iter().zip(&report.best) {
            println!(
                "{:<24} {:>10} {:>10} {:>9.4} {:>9.4} {:>9.4} {:>10}",
                n,
                pct(c.rms_error),
                pct(c.peak_error),
                c.rms_ratio,
                c.damage_ratio_m3,
                c.damage_ratio_m5,
                pct(c.rms_error_full)
            );
        }
        println!(
            "{:?} after {} passes; best drive (pass {}, worst RMS error {} %) written to {}",
            report.stop,
            report.passes.len(),
            report.best_pass,
            pct(report.best_worst_rms_error),
            report.out
        );
        for n in &report.notes {
            println!("note: {n}");
        }
    }
    Ok(ExitCode::SUCCESS)
}
