//! `railrig history DIR [--json]`: the passes of an iteration history (docs/twr.md "Iteration history"), and
//! the offline history steps of `railrig iterate --history DIR` without a system: start a history from an FRF
//! and a target, record a measured response as the next pass, roll back to a pass, branch with other
//! settings. The directory logic is `railrig::twr::history`; this file parses, checks and prints.
use super::iterate::{self, pct, settings, update_flags};
use ::twr::iterate::{LimitEvent, Stop};
use ::twr::metrics::ChannelMetrics;
use anyhow::{bail, Context, Result};
use railrig::twr::history::{self as hist, HistoryDir, Manifest};
use signals::{ChannelInfo, TimeHistory};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(clap::Args, Debug)]
pub(crate) struct Args {
    /// The iteration-history directory (`railrig iterate --history DIR`).
    pub(crate) history: PathBuf,
    /// Print the manifest as JSON (docs/twr.md "Iteration history").
    #[arg(long)]
    pub(crate) json: bool,
}

pub(crate) fn run(a: Args) -> Result<ExitCode> {
    list(&a.history, a.json)
}

fn opt_pct(x: Option<f64>) -> String {
    x.map_or("failed".into(), pct)
}

/// Prints a history's passes (or its manifest as JSON).
pub(crate) fn list(dir: &Path, json: bool) -> Result<ExitCode> {
    let m: Manifest = hist::read_manifest(dir)?;
    if json {
        println!("{}", serde_json::to_string_pretty(&m)?);
        return Ok(ExitCode::SUCCESS);
    }
    println!(
        "{}: {} drives, {} responses at {} s; {} (master {} {} s); FRF {}, target {}",
        dir.display(),
        m.drives.len(),
        m.responses.len(),
        m.dt,
        m.system,
        m.master,
        m.master_step_s,
        m.frf_source,
        m.target_source
    );
    if let Some(p) = &m.parent {
        println!("branch of {} at its pass {}", p.history, p.pass);
    }
    println!(
        "{:>5} {:>10} {:>10} {:>10} {:>8} {:>10}  response",
        "pass", "worst %", "score %", "action", "next β", "min gain"
    );
    for e in &m.passes {
        println!(
            "{:>5} {:>10} {:>10} {:>10} {:>8.4} {:>10.4}  {}",
            e.pass,
            opt_pct(e.worst_rms_error),
            opt_pct(e.score),
            format!("{:?}", e.action),
            e.next_beta,
            e.channel_gains.iter().copied().fold(f64::INFINITY, f64::min),
            e.response_source.as_deref().unwrap_or("(recorded by the master)")
        );
    }
    for r in &m.rolled_back {
        println!(
            "rolled back to pass {}: passes {} kept in {}",
            r.after_pass,
            r.passes.iter().map(|p| p.pass.to_string()).collect::<Vec<_>>().join(", "),
            r.dir
        );
    }
    match (&m.stop, &m.next_drive) {
        (Some(s), _) => println!("stopped: {s:?}, best pass {}", m.best_pass.map_or("—".into(), |p| p.to_string())),
        (None, Some(d)) => println!("next drive: {}", dir.join(d).display()),
        (None, None) => println!("no next drive written"),
    }
    for n in &m.notes {
        println!("note: {n}");
    }
    Ok(ExitCode::SUCCESS)
}

/// One recorded pass in the report (docs/json.md "iterate --history").
#[derive(serde::Serialize)]
struct Recorded {
    pass: usize,
    response: String,
    worst_rms_error: Option<f64>,
    score: Option<f64>,
    action: ::twr::iterate::Action,
    next_beta: f64,
    channels: Option<Vec<ChannelMetrics>>,
    limits: Vec<LimitEvent>,
    notes: Vec<String>,
}

#[derive(serde::Serialize)]
struct Report {
    mode: &'static str,
    history: String,
    /// created, resumed, recorded or branched.
    action: &'static str,
    rolled_back_to: Option<usize>,
    branch_of: Option<hist::Parent>,
    passes: usize,
    recorded: Option<Recorded>,
    stop: Option<Stop>,
    best_pass: Option<usize>,
    /// The drive to play next (inside the history), null once the iteration has stopped.
    next_drive: Option<String>,
    out: Option<String>,
    dt: f64,
    samples: usize,
    drives: Vec<String>,
    responses: Vec<String>,
    notes: Vec<String>,
}

/// `railrig iterate --history H` without a system.
pub(crate) fn offline(a: &iterate::Args, h: &Path) -> Result<ExitCode> {
    let exists = h.join("manifest.json").exists();
    let mut notes = Vec::new();
    let mut rolled = None;
    let (mut hd, it, action) = if let Some(newdir) = &a.branch {
        if !exists {
            bail!("--branch: {} holds no history (manifest.json) to branch from", h.display());
        }
        if a.target.is_some() {
            bail!("--branch keeps the target of {}; start a new history for another target", h.display());
        }
        let parent = HistoryDir::open(h)?;
        let m = &parent.manifest;
        let (frf, frf_src) = match &a.frf {
            Some(p) => (::twr::files::read_frf(p)?, p.display().to_string()),
            None => (parent.frf()?, parent.dir().join(&m.frf).display().to_string()),
        };
        let (inv, s) = settings(a, frf.n_in, &frf.out_names, Some((&m.inverse, &m.settings)))?;
        let pass = match a.from_pass {
            Some(p) => p,
            None => best_entry(m).with_context(|| format!("{}: no successful pass to branch from", h.display()))?,
        };
        let (b, it) = parent.branch(newdir, pass, &frf, &frf_src, &inv, &s)?;
        (b, it, "branched")
    } else if exists {
        if a.frf.is_some() || a.target.is_some() {
            bail!("{} has its own FRF and target; give --branch NEWDIR to go on with another FRF", h.display());
        }
        let flags = update_flags(a);
        if !flags.is_empty() {
            bail!(
                "{} change how {} updates its drive; give --branch NEWDIR to go on with other settings (only --iterations and --tol may change when a history is continued)",
                flags.join(", "),
                h.display()
            );
        }
        let mut hd = HistoryDir::open(h)?;
        if let Some(n) = a.from_pass {
            hd.roll_back(n)?;
            rolled = Some(n);
        }
        let old = (hd.manifest.settings.passes, hd.manifest.settings.tol);
        let (passes, tol) = (a.iterations.unwrap_or(old.0), a.tol.unwrap_or(old.1));
        if (passes, tol) != old {
            notes.push(format!("after pass {}: at most {passes} passes, tol {tol}", hd.manifest.passes.len()));
            hd.manifest.notes.push(notes[0].clone());
            (hd.manifest.settings.passes, hd.manifest.settings.tol) = (passes, tol);
        }
        let n = hd.manifest.passes.len();
        let mut it = hd.rebuild(passes, tol, n)?;
        let mut action = "resumed";
        if let Some(r) = &a.response {
            if let Some(d) = &a.drive {
                check_drive(d, &it, &hd.manifest.drives, h)?;
            }
            let th = TimeHistory::read(r).with_context(|| format!("response {}", r.display()))?;
            let fitted = hd.fit_response(&th, &format!("response {}", r.display()))?;
            notes.extend(fitted.notes.iter().cloned());
            hd.record_pass(&mut it, &fitted, &r.display().to_string())?;
            action = "recorded";
        }
        (hd, it, action)
    } else {
        let (Some(fp), Some(tp)) = (&a.frf, &a.target) else {
            bail!("{} holds no history yet: give --frf and --target to start one", h.display());
        };
        if a.response.is_some() || a.from_pass.is_some() {
            bail!(
                "a new history has no drive played yet: play {}, then give --response",
                h.join("next_drive.csv").display()
            );
        }
        let frf = ::twr::files::read_frf(fp)?;
        let target = TimeHistory::read(tp).with_context(|| format!("target {}", tp.display()))?;
        let (t, tn) = railrig::twr::run::align_target(&frf, &target)?;
        notes.extend(tn);
        let (inv, s) = settings(a, frf.n_in, &frf.out_names, None)?;
        let inverse = ::twr::inverse::invert(&frf, &inv)?;
        let mut it = ::twr::Iteration::new(&inverse, &t, s.clone())?;
        it.set_force_model(&frf).context("force limits")?;
        notes.extend(it.notes.iter().cloned());
        let mut hd = HistoryDir::create(
            h,
            "offline (measured responses)",
            ("none", 0.0),
            &frf,
            &fp.display().to_string(),
            it.target(),
            &tp.display().to_string(),
            &inv,
            &s,
        )?;
        let units: Vec<String> = t.channels.iter().map(|c| c.unit.trim().to_string()).collect();
        hd.set_response_units(&units)?;
        (hd, it, "created")
    };
    hd.set_next_drive(&it)?;
    let m = &hd.manifest;
    let out = match &a.out {
        Some(p) => {
            let d = if it.finished().is_some() { it.best_drive().unwrap_or(it.drive()) } else { it.drive() };
            let th = TimeHistory::new(
                it.dt(),
                m.drives.iter().map(|n| ChannelInfo::new(n.clone(), "m")).collect(),
                d.to_vec(),
            )
            .map_err(anyhow::Error::msg)?;
            th.write(p).with_context(|| format!("writing {}", p.display()))?;
            Some(p.display().to_string())
        }
        None => None,
    };
    let recorded = (action != "resumed" && action != "created").then(|| it.history.last().cloned()).flatten();
    let report = Report {
        mode: "history",
        history: h.display().to_string(),
        action,
        rolled_back_to: rolled,
        branch_of: m.parent.clone(),
        passes: m.passes.len(),
        recorded: recorded.map(|p| Recorded {
            pass: p.pass,
            response: m.passes.last().and_then(|e| e.response_source.clone()).unwrap_or_default(),
            worst_rms_error: p.worst_rms_error.is_finite().then_some(p.worst_rms_error),
            score: p.score.is_finite().then_some(p.score),
            action: p.action,
            next_beta: p.next_beta,
            channels: p.metrics.clone(),
            limits: p.limits.clone(),
            notes: p.notes.clone(),
        }),
        stop: it.finished(),
        best_pass: hist::best_pass(&it),
        next_drive: m.next_drive.as_ref().map(|d| hd.dir().join(d).display().to_string()),
        out,
        dt: it.dt(),
        samples: it.drive()[0].len(),
        drives: m.drives.clone(),
        responses: m.responses.clone(),
        notes,
    };
    if a.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
        return Ok(ExitCode::SUCCESS);
    }
    if let Some(r) = &report.recorded {
        eprintln!(
            "{:<24} {:>10} {:>10} {:>9} {:>9} {:>9}",
            "response", "rms err %", "peak err %", "rms ratio", "D m=3", "D m=5"
        );
        for (n, c) in report.responses.iter().zip(r.channels.iter().flatten()) {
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
            "pass {}: worst RMS error {} % ({:?}), next β {:.4}",
            r.pass,
            opt_pct(r.worst_rms_error),
            r.action,
            r.next_beta
        );
    }
    if let Some(n) = report.rolled_back_to {
        eprintln!("rolled back to pass {n}");
    }
    match (&report.stop, &report.next_drive) {
        (Some(s), _) => eprintln!(
            "{}: {} passes, stopped ({s:?}); best pass {}{}",
            report.history,
            report.passes,
            report.best_pass.map_or("—".into(), |p| p.to_string()),
            report.out.as_ref().map_or(String::new(), |o| format!(", its drive written to {o}"))
        ),
        (None, Some(d)) => eprintln!(
            "{} ({}): {} passes; play {}{}",
            report.history,
            report.action,
            report.passes,
            d,
            report.out.as_ref().map_or(String::new(), |o| format!(" (also written to {o})"))
        ),
        (None, None) => {}
    }
    for n in &report.notes {
        eprintln!("note: {n}");
    }
    Ok(ExitCode::SUCCESS)
}

/// The pass a branch starts from by default: the last improved pass with the lowest score.
fn best_entry(m: &Manifest) -> Option<usize> {
    let best = m
        .passes
        .iter()
        .filter(|e| e.action == ::twr::iterate::Action::Improved)
        .filter_map(|e| e.score)
        .fold(f64::INFINITY, f64::min);
    m.passes
        .iter()
        .filter(|e| e.action == ::twr::iterate::Action::Improved && e.score == Some(best))
        .map(|e| e.pass)
        .next_back()
}

/// A drive file said to have been played must be the history's next drive (to 1e-4 of each channel's peak,
/// which an int16 file meets).
fn check_drive(p: &Path, it: &::twr::Iteration, names: &[String], h: &Path) -> Result<()> {
    let th = TimeHistory::read(p).with_context(|| format!("drive {}", p.display()))?;
    let mut notes = Vec::new();
    let th = iterate::align_drive(th, names, &format!("drive {}", p.display()), &mut notes)?;
    let want = it.drive();
    if (th.dt - it.dt()).abs() > 1e-9 * it.dt() || th.len() != want[0].len() {
        bail!(
            "drive {}: {} samples at {} s, the history's next drive {} at {} s",
            p.display(),
            th.len(),
            th.dt,
            want[0].len(),
            it.dt()
        );
    }
    for (j, (a, b)) in th.data.iter().zip(want).enumerate() {
        let peak = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let diff = a.iter().zip(b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
        if diff > 1e-4 * peak + 1e-12 {
            bail!(
                "drive {} is not the history's next drive: channel {} differs by {diff:.3e} m (peak {peak:.3e} m); play {}",
                p.display(),
                names[j],
                h.join("next_drive.csv").display()
            );
        }
    }
    Ok(())
}
