//! The stages of the pipeline: each reads the case and earlier stages' files in DIR, writes its own files and
//! returns its record (`DIR/stages/NAME.json`, the summary's section). The file names are in docs/pipeline.md.
use super::{Case, Event, FmuSource, Key, Progress};
use crate::fatigue::evaluate::{self, Input, Measure, Settings};
use crate::fatigue::record::{AlarmRule, Distance};
use crate::rig::{self, LoadCase, RigSettings};
use crate::twr::case::TwrCase;
use crate::twr::history::HistoryDir;
use crate::twr::identify::{band_summary, coherence_warnings, identify_system, welch_for, COHERENCE_WARN};
use crate::twr::level::{matched_noise, MatchSettings};
use crate::twr::run::COUPLER_INPUT;
use crate::twr::{RigOptions, SystemRig};
use ::twr::inverse::InverseSettings;
use ::twr::{ControlBand, DriveLimits, IterSettings};
use anyhow::{anyhow, bail, Context, Result};
use serde_json::{json, Value};
use signals::compress::{self, ChannelGate};
use signals::{BlockSource, ChannelInfo, FileError, TimeHistory};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

pub(crate) struct Ctx<'a, 'b> {
    pub(crate) case: &'a Case,
    pub(crate) dir: &'a Path,
    pub(crate) fmus: &'a mut FmuSource<'b>,
    pub(crate) progress: Progress,
    /// Keys of the stages passed so far in this run.
    pub(crate) keys: BTreeMap<&'static str, String>,
    /// The rig's FMUs and their key, packaged at most once per run.
    pub(crate) loaded: Option<(LoadCase, rig::Fmus, String)>,
}

/// Line record file in DIR: `line.rsp` when generated, `line.<ext>` for a user's record.
fn line_file(c: &Case) -> String {
    if c.p.line == "generate" {
        "line.rsp".into()
    } else {
        let ext = Path::new(&c.p.line).extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
        format!("line.{ext}")
    }
}

fn user_line(c: &Case) -> Option<PathBuf> {
    (c.p.line != "generate").then(|| c.base.join(&c.p.line))
}

fn rig_settings(c: &Case) -> Result<RigSettings> {
    c.file.rig.clone().unwrap_or_default().settings().map_err(|e| anyhow!("case file {}: {e}", c.path.display()))
}

impl Ctx<'_, '_> {
    /// The rig's FMUs (from the caller, once) and a key of their contents.
    fn fmus(&mut self) -> Result<(rig::Fmus, String)> {
        let settings = rig_settings(self.case)?;
        let load = settings.load;
        if let Some((l, f, k)) = &self.loaded {
            if *l == load {
                return Ok((f.clone(), k.clone()));
            }
        }
        (self.progress)(Event::Message("packaging the rig's FMUs".into()));
        let f = (self.fmus)(load)?;
        f.check().map_err(anyhow::Error::msg)?;
        let f = rig::with_body_factors(&f, &settings, &self.dir.join("body"))?;
        let mut k = Key::new("fmus");
        for p in [&f.actuator, &f.bolster, &f.carbody] {
            k.file(p)?;
        }
        self.loaded = Some((load, f.clone(), k.hex()));
        Ok((f, k.hex()))
    }

    fn prior(&self, name: &str) -> &str {
        self.keys.get(name).map_or("", String::as_str)
    }
}

/// The key of a stage: what it reads (docs/pipeline.md, "Resume").
pub(crate) fn key(ctx: &mut Ctx, name: &str) -> Result<String> {
    let c = ctx.case;
    let mut k = Key::new(name);
    match name {
        "line" => {
            k.text(&c.p.line);
            match user_line(c) {
                Some(p) => {
                    k.file(&p).with_context(|| format!("case file {}: [pipeline] line", c.path.display()))?;
                }
                None => {
                    k.text(&c.p.hours.to_string()).text(&c.section("line"));
                }
            }
        }
        "compress" => {
            k.text(ctx.prior("line"));
            for t in ["compress", "defaults", "channels", "preprocess"] {
                k.text(&c.section(t));
            }
        }
        "identify" => {
            for t in ["noise", "limits", "rig"] {
                k.text(&c.section(t));
            }
            let p = &c.p;
            k.text(&p.identification);
            if p.identification == "level-matched" {
                // the first drive follows the target and the inverse's settings
                k.text(ctx.prior("compress"));
                k.text(&format!(
                    "{:?}",
                    (
                        p.probe_s,
                        p.level_floor,
                        p.level_smooth_hz,
                        p.level_scale,
                        p.level_correlated,
                        p.level_independent
                    )
                ));
                k.text(&format!("{:?}", (p.band, p.taper_hz, &p.reg, p.ramp_s)));
            }
            for ch in c.p.targets.iter().chain(&c.p.validation) {
                k.text(ch).text(&c.p.response_of(ch).map_err(|e| anyhow!("case file {}: {e}", c.path.display()))?);
            }
            let (_, fk) = ctx.fmus()?;
            k.text(&fk);
        }
        "iterate" => {
            k.text(ctx.prior("compress")).text(ctx.prior("identify")).text(&c.section("limits"));
            let p = &c.p;
            k.text(&format!(
                "{:?}",
                (
                    p.passes,
                    p.alpha,
                    p.beta,
                    p.tol,
                    p.band,
                    p.taper_hz,
                    &p.reg,
                    p.ramp_s,
                    p.per_channel,
                    p.model_update,
                    &p.coupler,
                    &p.band_edges
                )
            ));
            k.text(&format!("{:?}", (&p.targets, &p.validation)));
        }
        "fatigue" => {
            k.text(ctx.prior("line")).text(ctx.prior("compress")).text(ctx.prior("iterate"));
            for t in ["fatigue", "defaults", "channels", "limits"] {
                k.text(&c.section(t));
            }
        }
        _ => {
            k.text(&format!("{:?}", ctx.keys));
            k.text(&format!("{:?}", (c.p.target_goal, c.p.validation_goal, c.p.goal_passes)));
        }
    }
    Ok(k.hex())
}

/// Every file a stage record names under `files` exists in DIR.
pub(crate) fn outputs_exist(dir: &Path, rec: &Value) -> bool {
    rec.get("files")
        .and_then(Value::as_object)
        .is_some_and(|m| m.values().filter_map(Value::as_str).all(|f| dir.join(f).exists()))
}

pub(crate) fn run(ctx: &mut Ctx, name: &str, key: &str, records: &serde_json::Map<String, Value>) -> Result<Value> {
    match name {
        "line" => line(ctx),
        "compress" => compress_stage(ctx),
        "identify" => identify(ctx),
        "iterate" => iterate(ctx, key),
        "fatigue" => fatigue(ctx),
        _ => super::html::report(ctx, records),
    }
}

/// Streams a file with the progress sink told the samples read.
fn open_progress<'a>(p: &Path, progress: &'a Progress) -> Result<Box<dyn BlockSource + 'a>, FileError> {
    let inner = signals::file::open(p)?;
    if let Some(n) = inner.len_hint() {
        progress(Event::Length(n));
    }
    Ok(Box::new(signals::history::ProgressSource::new(inner, move |s: signals::history::Progress| {
        progress(Event::Position(s.samples))
    })))
}

fn line(ctx: &mut Ctx) -> Result<Value> {
    let c = ctx.case;
    let out = ctx.dir.join(line_file(c));
    let generated = match user_line(c) {
        Some(src) => {
            (ctx.progress)(Event::Message(format!("copying {}", src.display())));
            std::fs::copy(&src, &out).with_context(|| format!("copying {} to {}", src.display(), out.display()))?;
            // read it once through the checked reader: a bad row or unit is named now, with the user's file
            let th = TimeHistory::read(&src).with_context(|| format!("line record {}", src.display()))?;
            if th.len() < 2 {
                bail!("line record {}: fewer than 2 samples", src.display());
            }
            None
        }
        None => {
            let s = match c.raw.get("line") {
                Some(v) => line::LineSettings::from_toml(v.clone())
                    .map_err(|e| anyhow!("case file {}: {e}", c.path.display()))?,
                None => line::LineSettings::default(),
            };
            let samples = (c.p.hours * 3600.0 / s.dt).round() as u64 + 1;
            (ctx.progress)(Event::Length(samples));
            let mut w: Option<signals::rpc3::Rpc3Writer> = None;
            let dt = s.dt;
            let mut sink = |ch: &[ChannelInfo], block: &[&[f64]]| -> Result<(), String> {
                if w.is_none() {
                    w = Some(
                        signals::rpc3::Rpc3Writer::create(&out, ch, dt, signals::rpc3::WriteOptions::float32(), None)
                            .map_err(|e| e.to_string())?,
                    );
                }
                w.as_mut().ok_or("no writer")?.write_block(block).map_err(|e| e.to_string())
            };
            let progress = ctx.progress.clone();
            let summary = line::generate(&s, samples, &mut sink, &mut |n| progress(Event::Position(n)))
                .map_err(|e| anyhow!("line generator: {e}"))?;
            w.ok_or_else(|| anyhow!("the line generator wrote nothing"))?.finish()?;
            Some(summary)
        }
    };
    let th = TimeHistory::read(&out).with_context(|| format!("line record {}", out.display()))?;
    for ch in c.p.targets.iter().chain(&c.p.validation) {
        if th.channel_index(ch).is_none() {
            bail!(
                "case file {}: [pipeline] names channel {ch}, which the line record {} does not have (channels: {})",
                c.path.display(),
                user_line(c).unwrap_or(out.clone()).display(),
                th.channels.iter().map(|c| c.name.as_str()).collect::<Vec<_>>().join(", ")
            );
        }
    }
    let rms = |x: &[f64]| {
        let m = x.iter().sum::<f64>() / x.len() as f64;
        (x.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / x.len() as f64).sqrt()
    };
    Ok(json!({
        "source": user_line(c).map_or("generated".to_string(), |p| p.display().to_string()),
        "files": { "line": line_file(c) },
        "dt": th.dt,
        "samples": th.len(),
        "duration_s": th.duration(),
        "distance_km": generated.as_ref().map(|s| s.distance_m / 1000.0),
        "mean_speed_kmh": generated.as_ref().map(|s| s.mean_speed_kmh),
        "seed": generated.as_ref().map(|s| s.seed),
        "channels": th.channels.iter().zip(&th.data).map(|(ch, x)| json!({"name": ch.name, "unit": ch.unit, "rms_demeaned": rms(x)})).collect::<Vec<_>>(),
    }))
}

fn compress_stage(ctx: &mut Ctx) -> Result<Value> {
    let c = ctx.case;
    let file = ctx.dir.join(line_file(c));
    let out = ctx.dir.join("target.rsp");
    let tables = signals::case::ChannelTables {
        path: c.path.display().to_string(),
        defaults: c.file.defaults.clone().unwrap_or_default(),
        channels: c.file.channels.clone(),
    };
    let probe = signals::file::open(&file)?;
    let chans = probe.channels().to_vec();
    let dt = probe.dt();
    drop(probe);
    tables.check_channels(&chans).map_err(anyhow::Error::msg)?;
    // the gates exactly as `railrig compress --case` resolves them (no command-line overrides)
    let resolved: Vec<signals::case::Resolved> = chans
        .iter()
        .map(|ch| signals::case::resolve_gate(ch, Some(&tables), None, None, "fraction:0.2"))
        .collect::<Result<_, String>>()
        .map_err(anyhow::Error::msg)?;
    let gates: Vec<ChannelGate> = resolved.iter().map(|r| r.gate.clone()).collect();
    let cc = c.file.compress.clone().unwrap_or_default();
    let d = compress::Options::default();
    let opts = compress::Options {
        guard_s: cc.guard_s.unwrap_or(d.guard_s),
        taper_s: cc.taper_s.unwrap_or(d.taper_s),
        search_s: cc.search_s.unwrap_or(d.search_s),
        reach_s: cc.reach_s.unwrap_or(d.reach_s),
        repeats: cc.repeats.unwrap_or(1.0),
        speed: cc.speed.unwrap_or(1.0),
    };
    for (v, what) in [
        (opts.guard_s, "guard_s"),
        (opts.taper_s, "taper_s"),
        (opts.search_s, "search_s"),
        (opts.reach_s, "reach_s"),
        (opts.repeats, "repeats"),
        (opts.speed, "speed"),
    ] {
        if !(v > 0.0 && v.is_finite()) {
            bail!("case file {}: [compress] {what} = {v} must be positive", c.path.display());
        }
    }
    let steps = c.file.preprocess.clone().unwrap_or_default();
    let pre = if steps.is_empty() {
        None
    } else {
        Some(
            signals::preprocess::Pipeline::new(&steps, &chans, dt, &file.display().to_string())
                .map_err(|e| anyhow!("{}: preprocessing: {e}", file.display()))?,
        )
    };
    let dt_out = pre.as_ref().map_or(dt, |p| p.dt_out());
    let (wopts, template) = match signals::file::Format::of(&file)? {
        signals::file::Format::Rpc3 => {
            let r = signals::rpc3::Rpc3Reader::open(&file)?;
            let o = signals::rpc3::WriteOptions {
                data_type: r.layout.data_type,
                endian: r.layout.endian,
                pts_per_frame: r.layout.pts_per_frame,
                pts_per_group: r.layout.pts_per_group,
                ..signals::rpc3::WriteOptions::float32()
            };
            (o, Some(r.header.clone()))
        }
        signals::file::Format::Csv => (signals::rpc3::WriteOptions::float32(), None),
    };
    let mut w = signals::rpc3::Rpc3Writer::create(&out, &chans, dt_out, wopts, template.as_ref())?;
    let progress = ctx.progress.clone();
    let mut pass = 0;
    let mut raw = || -> Result<Box<dyn BlockSource + '_>, FileError> {
        pass += 1;
        progress(Event::Message(format!("compress pass {pass}")));
        open_progress(&file, &progress)
    };
    let mut open = || -> Result<Box<dyn BlockSource + '_>, FileError> {
        match &pre {
            Some(p) => p.open(&mut raw),
            None => raw(),
        }
    };
    let rep = compress::compress_stream(&mut open, &gates, &opts, &mut w)?;
    w.finish()?;
    let rows = if cc.sweep.is_empty() { Vec::new() } else { compress::sweep(&mut open, &gates, &opts, &cc.sweep)? };
    let channels: Vec<Value> = rep
        .channels
        .iter()
        .zip(&resolved)
        .map(|(r, res)| {
            let mut v = serde_json::to_value(r).unwrap_or(Value::Null);
            v["sn"] = json!(res.curve.as_ref().map(|(s, _)| s.clone()));
            v
        })
        .collect();
    Ok(json!({
        "files": { "target": "target.rsp" },
        "dt": rep.dt,
        "samples_before": rep.samples_before,
        "samples_after": rep.samples_after,
        "duration_before_h": rep.duration_before_h,
        "duration_after_h": rep.duration_after_h,
        "ratio": rep.ratio,
        "repeats": rep.repeats,
        "speed": rep.speed,
        "test_time_h": rep.test_time_h,
        "options": opts,
        "channels": channels,
        "n_segments": rep.segments.len(),
        "sweep": rows,
        "preprocess": pre.as_ref().and_then(|p| p.report()),
    }))
}

/// The iterated channels: line name, rig response, weight (1 target, 0 validation).
pub(crate) fn channels(c: &Case) -> Result<Vec<(String, String, f64)>> {
    c.p.targets
        .iter()
        .map(|n| (n, 1.0))
        .chain(c.p.validation.iter().map(|n| (n, 0.0)))
        .map(|(n, w)| {
            Ok((n.clone(), c.p.response_of(n).map_err(|e| anyhow!("case file {}: {e}", c.path.display()))?, w))
        })
        .collect()
}

fn open_rig(ctx: &mut Ctx, responses: Vec<String>) -> Result<(SystemRig, RigSettings)> {
    let s = rig_settings(ctx.case)?;
    let (fmus, _) = ctx.fmus()?;
    let progress = ctx.progress.clone();
    progress(Event::Message("rig at rest".into()));
    let r = rig::build(&fmus, &s, &mut |m| progress(Event::Message(m.to_string())))?;
    let opts = RigOptions { algorithm: s.algorithm, responses, ..RigOptions::default() };
    Ok((SystemRig::new(r.system, opts)?, s))
}

/// The inverse's settings of the case (the control band, regularisation, weights 1 target / 0 validation).
fn inverse_settings(c: &Case, chans: &[(String, String, f64)]) -> Result<InverseSettings> {
    let p = &c.p;
    let [lo, hi] = p.band;
    Ok(InverseSettings {
        reg: p.regularisation().map_err(|e| anyhow!("case file {}: {e}", c.path.display()))?,
        f_lo: lo,
        f_hi: hi,
        taper_hz: p.taper_hz,
        weights: chans.iter().map(|c| c.2).collect(),
    })
}

/// The iteration's settings of the case.
fn iter_settings(c: &Case, chans: &[(String, String, f64)], limits: Option<DriveLimits>) -> IterSettings {
    let p = &c.p;
    let [lo, hi] = p.band;
    IterSettings {
        alpha: p.alpha,
        beta: p.beta,
        passes: p.passes,
        tol: p.tol,
        backoff: true,
        backoff_factor: 0.5,
        min_beta: 0.02,
        ramp_s: p.ramp_s,
        weights: chans.iter().map(|c| c.2).collect(),
        limits,
        band: ControlBand { f_lo: lo, f_hi: hi, edge_hz: p.taper_hz },
        per_channel: p.per_channel,
    }
}

fn rms_demeaned(x: &[f64]) -> f64 {
    let m = x.iter().sum::<f64>() / x.len().max(1) as f64;
    (x.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / x.len().max(1) as f64).sqrt()
}

/// Noise played, FRF estimated, with the band's coherence per channel and sub-band and its warnings.
fn identify_once(
    rig: &mut SystemRig,
    noise: &TimeHistory,
    limits: &DriveLimits,
    min_averages: usize,
    band: [f64; 2],
) -> Result<(::twr::Frf, Value, Vec<String>)> {
    let (w, wnote) = welch_for(noise.dt, noise.len(), 0.02, 1.0, min_averages);
    if w.nfft > noise.len() {
        bail!("{} s of noise is shorter than one Welch frame of {} samples", noise.duration(), w.nfft);
    }
    let (frf, mut notes) = identify_system(rig, noise, Some(limits), &w).context("identifying the rig")?;
    notes.extend(wnote);
    let [lo, hi] = band;
    let (subs, warn) = coherence_warnings(&frf, lo, hi);
    notes.extend(warn);
    let v = json!({
        "nfft": frf.nfft,
        "df": frf.df(),
        "averages": frf.averages,
        "skipped": frf.skipped,
        "estimator": frf.estimator,
        "band": band_summary(&frf, lo, hi),
        "sub_bands": subs,
        "coherence_warn": COHERENCE_WARN,
    });
    Ok((frf, v, notes))
}

fn identify(ctx: &mut Ctx) -> Result<Value> {
    let c = ctx.case;
    let what = format!("case file {}", c.path.display());
    let twr = TwrCase {
        noise: c.file.noise.clone().unwrap_or_default(),
        limits: c.file.limits.clone().unwrap_or_default(),
        has_limits: c.file.limits.is_some(),
    };
    let s = twr.noise_settings().map_err(|e| anyhow!("{what}: {e}"))?;
    let names = twr.drive_names().map_err(|e| anyhow!("{what}: {e}"))?;
    let limits = twr.drive_limits(names.len(), &[]).map_err(|e| anyhow!("{what}: {e}"))?;
    let chans = channels(c)?;
    let (mut rig, rs) = open_rig(ctx, chans.iter().map(|c| c.1.clone()).collect())?;
    let h = rig.step(s.dt);
    let as_th = |d: Vec<Vec<f64>>| {
        TimeHistory::new(s.dt, names.iter().map(|n| ChannelInfo::new(n.clone(), "m")).collect(), d)
            .map_err(anyhow::Error::msg)
    };
    let level = c.p.identification == "level-matched";
    let mut notes = Vec::new();
    let mut files = serde_json::Map::new();
    let mut probe_rec = Value::Null;
    let (noise, scale, requested) = if level {
        // 1. a short probe at the [noise] level, only to shape the noise that follows
        let ps = ::twr::excitation::NoiseSettings { duration_s: c.p.probe_s, ..s.clone() };
        let ex = ::twr::excitation::noise(&ps, Some(&limits)).with_context(|| format!("probe noise from {what}"))?;
        let probe = as_th(ex.drives)?;
        probe.write(&ctx.dir.join("probe.drv"))?;
        (ctx.progress)(Event::Message(format!("playing {} s of probe noise on the rig", probe.duration())));
        let (frf0, rec0, n0) = identify_once(&mut rig, &probe, &limits, 16, c.p.band)
            .with_context(|| format!("{what}: [pipeline] probe_s = {} s", c.p.probe_s))?;
        ::twr::files::write_frf(&ctx.dir.join("frf_probe.frf"), &frf0)?;
        files.insert("probe".into(), json!("probe.drv"));
        files.insert("probe_frf".into(), json!("frf_probe.frf"));
        // 2. the first drive the probe's FRF asks for (α = 1: the level the iteration converges to)
        let (target, _) = iteration_target(ctx.dir, &chans)?;
        let (aligned, _) = crate::twr::run::align_target(&frf0, &target)?;
        let inverse = ::twr::inverse::invert(&frf0, &inverse_settings(c, &chans)?)?;
        let it =
            ::twr::Iteration::new(&inverse, &aligned, IterSettings { alpha: 1.0, ..iter_settings(c, &chans, None) })
                .context("the first drive from the probe's FRF")?;
        let u1 = it.drive();
        let u1_rms: Vec<f64> = u1.iter().map(|x| rms_demeaned(x)).collect();
        // 3. noise at that drive's level and spectrum per actuator
        let [lo, hi] = c.p.band;
        let band = ControlBand { f_lo: lo, f_hi: hi, edge_hz: c.p.taper_hz };
        let m = MatchSettings {
            floor: c.p.level_floor,
            smooth_hz: c.p.level_smooth_hz,
            scale: c.p.level_scale,
            correlated: c.p.level_correlated.then_some(c.p.level_independent),
        };
        let mt = matched_noise(u1, &s, &band, &m, Some(&limits)).map_err(|e| anyhow!("{what}: {e}"))?;
        for (j, k) in mt.limit_scale.iter().enumerate() {
            if *k < 1.0 {
                notes.push(format!(
                    "level-matched noise on {} scaled by {k:.3} to stay inside its displacement/velocity limits",
                    names[j]
                ));
            }
        }
        probe_rec = json!({
            "duration_s": probe.duration(),
            "rms_m": s.rms,
            "scale": ex.scale,
            "frf": rec0,
            "notes": n0,
            "first_drive_rms_m": u1_rms,
        });
        (as_th(mt.drives)?, mt.limit_scale, mt.rms_requested)
    } else {
        let ex = ::twr::excitation::noise(&s, Some(&limits)).with_context(|| format!("noise from {what}"))?;
        (as_th(ex.drives)?, ex.scale, s.rms.clone())
    };
    noise.write(&ctx.dir.join("noise.drv"))?;
    (ctx.progress)(Event::Message(format!("playing {} s of noise on the rig", noise.duration())));
    let (frf, rec, n1) = identify_once(&mut rig, &noise, &limits, 32, c.p.band)
        .with_context(|| format!("{what}: [noise] duration_s = {} s", s.duration_s))?;
    notes.extend(n1);
    ::twr::files::write_frf(&ctx.dir.join("frf.frf"), &frf)?;
    files.insert("noise".into(), json!("noise.drv"));
    files.insert("frf".into(), json!("frf.frf"));
    let played_rms: Vec<f64> = noise.data.iter().map(|x| rms_demeaned(x)).collect();
    let mut out = json!({
        "files": files,
        "method": c.p.identification,
        "noise": {
            "dt": s.dt, "duration_s": noise.duration(), "rms_m": requested, "played_rms_m": played_rms, "scale": scale,
            "f_lo": if level { c.p.band[0] } else { s.f_lo }, "f_hi": if level { c.p.band[1] } else { s.f_hi },
            "seed": s.seed,
        },
        "probe": probe_rec,
        "rig": { "gap_m": rs.gap, "load": rs.load.name(), "step_s": h, "algorithm": rig.algorithm_name() },
        "drives": names,
        "responses": chans.iter().map(|(n, r, w)| json!({"channel": n, "response": r, "role": if *w > 0.0 { "target" } else { "validation" }})).collect::<Vec<_>>(),
        "notes": notes,
    });
    if let (Some(o), Some(r)) = (out.as_object_mut(), rec.as_object()) {
        for (k, v) in r {
            o.insert(k.clone(), v.clone());
        }
    }
    Ok(out)
}

fn fin(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

/// The iteration's target: the compressed record's iterated channels, in `chans` order, named as the rig's
/// responses (the FRF's outputs).
pub(crate) fn iteration_target(dir: &Path, chans: &[(String, String, f64)]) -> Result<(TimeHistory, Vec<ChannelInfo>)> {
    let t = TimeHistory::read(&dir.join("target.rsp")).context("compressed target")?;
    let mut data = Vec::new();
    let mut info = Vec::new();
    let mut line_info = Vec::new();
    for (n, r, _) in chans {
        let i = t.channel_index(n).ok_or_else(|| anyhow!("target.rsp has no channel {n}"))?;
        data.push(t.data[i].clone());
        info.push(ChannelInfo::new(r.clone(), t.channels[i].unit.clone()));
        line_info.push(t.channels[i].clone());
    }
    Ok((TimeHistory::new(t.dt, info, data).map_err(anyhow::Error::msg)?, line_info))
}

/// The coupler force the coupler actuator plays during the passes: the line channel `[pipeline] coupler`
/// (unset: `FC` when the compressed target has it) as a fixed drive at the drives' interval `dt`. None when
/// there is none.
fn coupler_force(c: &Case, dir: &Path, dt: f64) -> Result<Option<(String, Vec<f64>)>> {
    let t = TimeHistory::read(&dir.join("target.rsp")).context("compressed target")?;
    let name = match c.p.coupler.as_deref() {
        Some("") => return Ok(None),
        Some(n) => n.to_string(),
        None if t.channel_index("FC").is_some() => "FC".to_string(),
        None => return Ok(None),
    };
    let x = crate::twr::run::coupler_drive(&t, &name, dt, c.p.ramp_s).map_err(|e| {
        anyhow!("case file {}: [pipeline] coupler = \"{name}\": the line record's {e}", c.path.display())
    })?;
    Ok(Some((name, x)))
}

fn iterate(ctx: &mut Ctx, key: &str) -> Result<Value> {
    let c = ctx.case;
    let p = &c.p;
    let what = format!("case file {}", c.path.display());
    let frf = ::twr::files::read_frf(&ctx.dir.join("frf.frf"))?;
    let chans = channels(c)?;
    if frf.out_names != chans.iter().map(|c| c.1.clone()).collect::<Vec<_>>() {
        bail!(
            "frf.frf's responses ({}) are not the case's channels; the identify stage must be redone",
            frf.out_names.join(", ")
        );
    }
    let (target, line_info) = iteration_target(ctx.dir, &chans)?;
    let inv = inverse_settings(c, &chans)?;
    let twr = TwrCase { limits: c.file.limits.clone().unwrap_or_default(), ..TwrCase::default() };
    let limits = twr.drive_limits(frf.n_in, &frf.out_names).map_err(|e| anyhow!("{what}: {e}"))?;
    let s = iter_settings(c, &chans, Some(limits));
    let (mut rig, _) = open_rig(ctx, frf.out_names.clone())?;
    let (aligned, align_note) = crate::twr::run::align_target(&frf, &target)?;
    let mut notes: Vec<String> = align_note.into_iter().collect();
    let coupler = coupler_force(c, ctx.dir, frf.dt)?;
    if let Some((name, x)) = &coupler {
        rig.set_fixed_drive(COUPLER_INPUT, x.clone())?;
        notes.push(format!("the coupler actuator ({COUPLER_INPUT}) plays the line's {name} in every pass"));
    }
    let hdir = ctx.dir.join("iterate");
    let key_file = ctx.dir.join("iterate.key");
    let h = rig.step(frf.dt);
    let progress = ctx.progress.clone();
    progress(Event::Length(p.passes as u64));
    // An unfinished history written under this stage's key is continued from its last pass (rebuilt from its
    // stored responses, bit for bit); any other is replaced (the history format never overwrites).
    let resumable =
        std::fs::read_to_string(&key_file).ok().as_deref() == Some(key) && hdir.join("manifest.json").is_file();
    let resume = || -> Result<(HistoryDir, ::twr::Iteration, BTreeMap<usize, Vec<Vec<f64>>>)> {
        let hd = HistoryDir::open(&hdir)?;
        let n = hd.manifest.passes.len();
        let it = hd.rebuild(p.passes, p.tol, n)?;
        let mut responses = BTreeMap::new();
        for e in &hd.manifest.passes {
            responses.insert(e.pass, hd.pass_files(e.pass)?.1.data);
        }
        Ok((hd, it, responses))
    };
    let resumed = match resumable.then(resume) {
        Some(Ok(r)) => {
            progress(Event::Message(format!("resumed after pass {}", r.1.history.len())));
            Some(r)
        }
        Some(Err(e)) => {
            notes.push(format!("the unfinished iteration history could not be continued ({e:#}); started again"));
            None
        }
        None => None,
    };
    let (mut hist, it, mut responses) = match resumed {
        Some(r) => r,
        None => {
            if hdir.exists() {
                std::fs::remove_dir_all(&hdir).with_context(|| format!("removing {}", hdir.display()))?;
            }
            let inverse = ::twr::inverse::invert(&frf, &inv)?;
            let mut it = ::twr::Iteration::new(&inverse, &aligned, s.clone())?;
            // force limits predicted from the FRF's force rows before every drive is played (no-op without them)
            it.set_force_model(&frf)?;
            let update = p.model_update.then(::twr::ModelUpdate::default);
            if let Some(u) = update {
                it.set_model_update(&frf, &inv, u)?;
            }
            let bands = (!p.band_edges.is_empty()).then(|| crate::twr::run::band_split(p.band_edges.clone()));
            if let Some(b) = &bands {
                it.set_band_gains(b.clone()).with_context(|| format!("{what}: [pipeline] band_edges"))?;
            }
            let mut hd = HistoryDir::create(
                &hdir,
                "the virtual rig (railrig::rig, case [rig])",
                (rig.algorithm_name(), h),
                &frf,
                "frf.frf",
                it.target(),
                "target.rsp",
                &inv,
                &s,
            )?;
            if let Some(u) = update {
                hd.set_model_update(u)?;
            }
            if let Some(b) = bands {
                hd.set_band_gains(b)?;
            }
            signals::file::atomic::write_atomic(&key_file, key.as_bytes())
                .with_context(|| format!("writing {}", key_file.display()))?;
            (hd, it, BTreeMap::new())
        }
    };
    progress(Event::Position(it.history.len() as u64));
    // the passes left, on an iteration that may have been rebuilt
    let next = |it: &::twr::Iteration| Event::Message(format!("playing pass {}", it.history.len() + 1));
    if it.finished().is_none() {
        progress(next(&it));
    }
    let mut hist_err = None;
    let out = crate::twr::run::play_passes(&mut rig, &frf, it, s.limits.as_ref(), notes, |rec, it, drive, y| {
        if let Err(e) = hist.pass(rec, it, drive, y) {
            hist_err.get_or_insert(e);
        }
        responses.insert(rec.pass, y.to_vec());
        progress(Event::Position(rec.pass as u64));
        if it.finished().is_none() {
            progress(next(it));
        }
    });
    if let Some(e) = hist_err {
        return Err(e.into());
    }
    let out = out?;
    let (it, stop, notes) = (out.iteration, out.stop, out.notes);
    let best_pass = crate::twr::history::best_pass(&it)
        .ok_or_else(|| anyhow!("no pass of the iteration produced a finite response: {}", notes.join("; ")))?;
    hist.finish(stop, best_pass, &notes)?;
    let mut best_drive = it.best_drive().ok_or_else(|| anyhow!("no best drive"))?.to_vec();
    let mut drive_channels: Vec<ChannelInfo> = frf.in_names.iter().map(|n| ChannelInfo::new(n.clone(), "m")).collect();
    if let Some((_, x)) = &coupler {
        // the drive file replays what the rig played: the coupler force beside the iterated drives
        best_drive.push(x.clone());
        drive_channels.push(ChannelInfo::new(COUPLER_INPUT, "N"));
    }
    let drive = TimeHistory::new(it.dt(), drive_channels, best_drive).map_err(anyhow::Error::msg)?;
    drive.write(&ctx.dir.join("drive.drv"))?;
    // the best pass's response, named and in the units of the line record: the fatigue evaluation's input
    let y = responses.get(&best_pass).ok_or_else(|| anyhow!("no response of the best pass {best_pass}"))?;
    let resp = TimeHistory::new(it.dt(), line_info.clone(), y.clone()).map_err(anyhow::Error::msg)?;
    resp.write(&ctx.dir.join("response.rsp"))?;
    let passes: Vec<Value> = it
        .history
        .iter()
        .map(|r| {
            json!({
                "pass": r.pass,
                "gain": r.gain,
                "action": r.action,
                "next_beta": r.next_beta,
                "worst_rms_error": fin(r.worst_rms_error),
                "channels": r.metrics.as_ref().map(|m| m.iter().zip(&chans).map(|(x, (n, _, w))| json!({
                    "name": n,
                    "role": if *w > 0.0 { "target" } else { "validation" },
                    "rms_error": fin(x.rms_error),
                    "rms_error_full": fin(x.rms_error_full),
                    "peak_error": fin(x.peak_error),
                    "rms_ratio": fin(x.rms_ratio),
                })).collect::<Vec<_>>()),
                "notes": r.notes,
            })
        })
        .collect();
    let verdict = convergence(c, &it, &chans);
    Ok(json!({
        "files": { "history": "iterate/manifest.json", "drive": "drive.drv", "response": "response.rsp", "key": "iterate.key" },
        "dt": it.dt(),
        "samples": drive.len(),
        "stop": stop,
        "best_pass": best_pass,
        "coupler": coupler.as_ref().map(|(name, x)| json!({"channel": name, "input": COUPLER_INPUT, "rms_n": (x.iter().map(|v| v * v).sum::<f64>() / x.len().max(1) as f64).sqrt(), "peak_n": x.iter().fold(0.0f64, |m, v| m.max(v.abs()))})),
        "passes": passes,
        "convergence": verdict,
        "notes": notes,
    }))
}

/// Whether the convergence target was met: the first pass within `goal_passes` whose every target channel is
/// below `target_goal` and every validation channel below `validation_goal`.
fn convergence(c: &Case, it: &::twr::Iteration, chans: &[(String, String, f64)]) -> Value {
    let p = &c.p;
    let worst = |m: &[::twr::metrics::ChannelMetrics], target: bool| {
        m.iter()
            .zip(chans)
            .filter(|(_, ch)| (ch.2 > 0.0) == target)
            .map(|(x, _)| if x.rms_error.is_finite() { x.rms_error } else { f64::INFINITY })
            .fold(f64::NEG_INFINITY, f64::max)
    };
    let mut met_at = None;
    let mut best: Option<(usize, f64, f64)> = None;
    for r in &it.history {
        let Some(m) = &r.metrics else { continue };
        let (t, v) = (worst(m, true), worst(m, false));
        let v_ok = p.validation.is_empty() || v < p.validation_goal;
        if r.pass <= p.goal_passes && met_at.is_none() && t < p.target_goal && v_ok {
            met_at = Some(r.pass);
        }
        // closest in units of the goals: the target and validation goals differ (6 % and 13 % by default)
        let distance = |t: f64, v: f64| {
            let v = if p.validation.is_empty() { 0.0 } else { v / p.validation_goal };
            (t / p.target_goal).max(v)
        };
        if best.is_none_or(|b| distance(t, v) < distance(b.1, b.2)) {
            best = Some((r.pass, t, v));
        }
    }
    let played = it.history.len();
    let pct = |x: f64| if x.is_finite() { format!("{:.1} %", 100.0 * x) } else { "failed".to_string() };
    let statement = match (met_at, best) {
        (Some(k), _) => format!(
            "Convergence target met at pass {k}: every target channel below {} and every validation channel below {} (goal: within {} passes).",
            pct(p.target_goal),
            pct(p.validation_goal),
            p.goal_passes
        ),
        (None, Some((k, t, v))) => format!(
            "Convergence target NOT met: {played} passes played (the target allows {}); the closest pass, {k}, has worst target error {} (goal < {}){}.",
            p.goal_passes,
            pct(t),
            pct(p.target_goal),
            if p.validation.is_empty() {
                String::new()
            } else {
                format!(" and worst validation error {} (goal < {})", pct(v), pct(p.validation_goal))
            }
        ),
        (None, None) => format!("Convergence target NOT met: none of the {played} passes produced a finite response."),
    };
    json!({
        "met": met_at.is_some(),
        "met_at_pass": met_at,
        "target_goal": p.target_goal,
        "validation_goal": p.validation_goal,
        "goal_passes": p.goal_passes,
        "passes_played": played,
        "closest_pass": best.map(|b| b.0),
        "closest_worst_target_error": best.and_then(|b| fin(b.1)),
        "closest_worst_validation_error": best.and_then(|b| fin(b.2)),
        "statement": statement,
    })
}

fn fatigue(ctx: &mut Ctx) -> Result<Value> {
    let c = ctx.case;
    let f = c.file.fatigue.clone().unwrap_or_default();
    let distance = match (f.distance_channel.clone(), f.speed_channel.clone()) {
        (Some(_), Some(_)) => {
            bail!("case file {}: [fatigue]: a distance channel or a speed channel, not both", c.path.display())
        }
        (Some(d), None) => Distance::Channel(d),
        (None, Some(v)) => Distance::Speed(v),
        (None, None) => Distance::None,
    };
    // the settings exactly as `railrig fatigue --case` builds them (no command-line overrides)
    let settings = Settings {
        target_km: f.target_km.unwrap_or(evaluate::TARGET_KM),
        speed: f.speed.unwrap_or(1.0),
        overhead_h: f.overhead_h.unwrap_or(0.0),
        residue: f.residue.unwrap_or(signals::rainflow::Residue::Repeat),
        distance,
        alarms: AlarmRule {
            channels: f.alarm_channels.clone(),
            limits: c
                .file
                .limits
                .as_ref()
                .map_or(vec![], |l| l.force.iter().map(|x| (x.channel.clone(), x.max_n)).collect()),
        },
        allowable: f.allowable,
        channels: Vec::new(),
    };
    if let Some(v) = settings.allowable {
        if !(v > 0.0 && v.is_finite()) {
            bail!("case file {}: [fatigue] allowable = {v}: must be positive", c.path.display());
        }
    }
    let dir = ctx.dir;
    let input = Input {
        name: "line".into(),
        line: dir.join(line_file(c)),
        response: dir.join("response.rsp"),
        target: Some(dir.join("target.rsp")),
        share: 1.0,
        repeats: f.repeats,
        speed_kmh: f.speed_kmh,
    };
    let defaults = c.file.defaults.clone().unwrap_or_default();
    let measure = |ch: &ChannelInfo| -> Result<Measure, String> {
        let own = c.file.channels.get(&ch.name).cloned().unwrap_or_default();
        let stress = own.stress.or(defaults.stress).unwrap_or_else(|| signals::case::is_stress_unit(&ch.unit));
        if stress {
            own.sn.or_else(|| defaults.sn.clone()).map(Measure::Miner).ok_or_else(|| {
                format!(
                    "stress channel {} [{}]: no S-N curve (sn in the case file's [channels.{}] or [defaults])",
                    ch.name, ch.unit, ch.name
                )
            })
        } else {
            Ok(Measure::Pseudo(own.pseudo_m.or(defaults.pseudo_m).unwrap_or(5.0)))
        }
    };
    let progress = ctx.progress.clone();
    let mut opener = |p: &Path, what: &str| -> Result<Box<dyn BlockSource>, String> {
        if what != "channels" {
            progress(Event::Message(format!("{what} {}", p.display())));
        }
        signals::file::open(p).map_err(|e| e.to_string())
    };
    let e = evaluate::evaluate(&[input], &settings, &measure, &mut opener).map_err(|e| anyhow!(e))?;
    let mut v = serde_json::to_value(&e)?;
    // paths relative to DIR, so a summary does not depend on where DIR is
    for b in v["blocks"].as_array_mut().into_iter().flatten() {
        b["line"] = json!(line_file(c));
        b["response"] = json!("response.rsp");
        b["target"] = json!("target.rsp");
    }
    v["files"] = json!({});
    Ok(v)
}

/// The records' files read back for the report.
pub(crate) fn read_th(dir: &Path, f: &str) -> Result<TimeHistory> {
    TimeHistory::read(&dir.join(f)).with_context(|| format!("reading {}", dir.join(f).display()))
}
