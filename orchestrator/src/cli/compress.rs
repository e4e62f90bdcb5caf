//! `railrig compress FILE`: synchronous multichannel compression (signals::compress) with
//! per-channel gates from the command line or a TOML case file; writes the compressed record
//! (`--out`), reports damage retention, extremes, RMS, durations and rig test time, and prints a
//! threshold sweep in the layout of the paper's Table 2 (`--sweep`). Also holds the helpers the
//! rainflow and damage subcommands share: progress-reporting sources, channel selection and
//! the case file.
use anyhow::{anyhow, bail, Result};
use indicatif::{ProgressBar, ProgressStyle};
use signals::compress::{self, ChannelGate, Options, Threshold};
use signals::sn::SnCurve;
use signals::{ChannelInfo, FileError, Source};
use std::collections::BTreeMap;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Time-history file: RPC III (.rsp/.drv/.tim/.rpc) or CSV (.csv)
    pub file: PathBuf,
    /// Range threshold for every stress channel (unit MPa) [MPa]; default: the cut-off of its S-N curve
    #[arg(long)]
    pub threshold: Option<f64>,
    /// S-N curve of the stress channels (e.g. en1993:71, iiw:90, curve:71,2e6,3/5,5e6,1e8)
    #[arg(long)]
    pub sn: Option<String>,
    /// Gate of the non-stress channels: range:X, fraction:F or pseudo:F
    #[arg(long, default_value = "fraction:0.2")]
    pub other_gate: String,
    /// Case file (TOML) with per-channel curves and gates (docs/case.md)
    #[arg(long)]
    pub case: Option<PathBuf>,
    /// Write the compressed record here (.rsp/.drv/.csv)
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Thresholds [MPa] for a Table-2 sweep, comma separated (e.g. 23,29,36)
    #[arg(long, value_delimiter = ',')]
    pub sweep: Vec<f64>,
    /// Repeats of the compressed drive on the rig (test time)
    #[arg(long)]
    pub repeats: Option<f64>,
    /// Playback speed factor (1 = real time)
    #[arg(long)]
    pub speed: Option<f64>,
    /// Preprocess: cut invalid stretches (NaN, dropouts, spikes; docs/case.md) from all channels
    #[arg(long)]
    pub remove_invalid: bool,
    /// Preprocess: de-zero each channel by its mean (`mean`) or a static offset (`static:SECONDS`)
    #[arg(long)]
    pub dezero: Option<String>,
    /// Preprocess: zero-phase band-pass LO,HI[,EDGE] in Hz
    #[arg(long, value_delimiter = ',')]
    pub band: Vec<f64>,
    /// Preprocess: resample to this sample interval [s]
    #[arg(long)]
    pub resample_dt: Option<f64>,
    /// List every kept segment in the JSON output
    #[arg(long)]
    pub segments: bool,
    /// Print the result as JSON (docs/json.md)
    #[arg(long)]
    pub json: bool,
}

/// Counts samples through a progress bar (stderr; hidden when not a TTY or with --json).
pub struct Progress {
    inner: Box<dyn Source>,
    bar: ProgressBar,
}

impl Source for Progress {
    fn channels(&self) -> &[ChannelInfo] {
        self.inner.channels()
    }
    fn dt(&self) -> f64 {
        self.inner.dt()
    }
    fn len_hint(&self) -> Option<u64> {
        self.inner.len_hint()
    }
    fn want_only(&mut self, ranges: &[(u64, u64)]) {
        self.inner.want_only(ranges)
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

/// Opens a time-history file as a stream with a progress bar labelled `what`.
pub fn open_with_progress(path: &Path, what: &str, quiet: bool) -> Result<Box<dyn Source>> {
    let inner = signals::history::open(path)?;
    let bar = if quiet || !std::io::stderr().is_terminal() {
        ProgressBar::hidden()
    } else {
        match inner.len_hint() {
            Some(n) => ProgressBar::new(n),
            None => ProgressBar::new_spinner(),
        }
    };
    bar.set_style(
        ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} samples ({eta})").unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar.set_message(what.to_string());
    Ok(Box::new(Progress { inner, bar }))
}

/// Indices of the named channels (all when `names` is empty).
pub fn select_channels(ch: &[ChannelInfo], names: &[String], file: &Path) -> Result<Vec<usize>> {
    if names.is_empty() {
        return Ok((0..ch.len()).collect());
    }
    names
        .iter()
        .map(|n| {
            ch.iter().position(|c| &c.name == n).ok_or_else(|| {
                anyhow!(
                    "{}: no channel named '{n}' (channels: {})",
                    file.display(),
                    ch.iter().map(|c| c.name.as_str()).collect::<Vec<_>>().join(", ")
                )
            })
        })
        .collect()
}

/// Stress channels are recognised by unit.
pub fn is_stress_unit(u: &str) -> bool {
    matches!(u.trim(), "MPa" | "N/mm^2" | "N/mm2" | "N/mm²")
}

pub use railrig::case::{ChannelCase, CompressCase};

/// The tables of the case file that compress and damage read (the schema is railrig::case;
/// docs/case.md).
#[derive(Debug, Default)]
pub struct Case {
    pub compress: CompressCase,
    pub defaults: ChannelCase,
    pub channels: BTreeMap<String, ChannelCase>,
    /// Preprocessing steps (signals::preprocess::Steps).
    pub preprocess: signals::preprocess::Steps,
}

impl Case {
    pub fn read(path: &Path) -> Result<Case> {
        let c = railrig::case::CaseFile::read(path).map_err(anyhow::Error::msg)?;
        Ok(Case {
            compress: c.compress.unwrap_or_default(),
            defaults: c.defaults.unwrap_or_default(),
            channels: c.channels,
            preprocess: c.preprocess.unwrap_or_default(),
        })
    }

    /// Checks that every `[channels.NAME]` names a channel of the record.
    pub fn check_channels(&self, path: &Path, ch: &[ChannelInfo]) -> Result<()> {
        for k in self.channels.keys() {
            if !ch.iter().any(|c| &c.name == k) {
                bail!("case file {}: [channels.{k}]: the record has no channel named '{k}'", path.display());
            }
        }
        Ok(())
    }
}

/// One channel's curve (if stress) and gate from the case file and the command line.
pub struct Resolved {
    pub curve: Option<(String, SnCurve)>,
    pub gate: ChannelGate,
}

pub fn resolve_channel(
    c: &ChannelInfo,
    case: Option<(&Case, &Path)>,
    sn: Option<&str>,
    threshold: Option<f64>,
    other_gate: &str,
) -> Result<Resolved> {
    let empty = ChannelCase::default();
    let (def, own, cpath) = match case {
        Some((k, p)) => (&k.defaults, k.channels.get(&c.name).unwrap_or(&empty), p.display().to_string()),
        None => (&empty, &empty, String::new()),
    };
    let key = |field: &str, own_has: bool| {
        if own_has { format!("case file {cpath}: channels.{}.{field}", c.name) } else { format!("case file {cpath}: defaults.{field}") }
    };
    let stress = own.stress.or(def.stress).unwrap_or_else(|| is_stress_unit(&c.unit));
    let pseudo_m = own.pseudo_m.or(def.pseudo_m).unwrap_or(if stress { 3.0 } else { 5.0 });
    if !(pseudo_m > 0.0 && pseudo_m.is_finite()) {
        bail!("{}: pseudo_m = {pseudo_m} must be positive", key("pseudo_m", own.pseudo_m.is_some()));
    }
    let parse_gate = |s: &str, field: &str, own_has: bool| -> Result<Threshold> {
        Threshold::parse(s).map_err(|e| if case.is_some() { anyhow!("{}: {e}", key(field, own_has)) } else { anyhow!("{e}") })
    };
    if stress {
        let spec = own.sn.clone().or_else(|| sn.map(str::to_string)).or_else(|| def.sn.clone());
        let curve = match &spec {
            Some(s) => Some((
                s.clone(),
                SnCurve::parse(s).map_err(|e| if own.sn.is_some() { anyhow!("{}: {e}", key("sn", true)) } else { anyhow!("{e}") })?,
            )),
            None => None,
        };
        let tensile = match (threshold, own.gate.as_deref().or(def.gate.as_deref())) {
            (Some(t), _) => Threshold::Range(t),
            (None, Some(g)) => parse_gate(g, "gate", own.gate.is_some())?,
            (None, None) if curve.is_some() => Threshold::Cutoff,
            (None, None) => bail!("stress channel {}: give --threshold, --sn or a case file gate", c.name),
        };
        if tensile == Threshold::Cutoff && curve.as_ref().is_none_or(|(_, k)| k.cutoff.is_none()) {
            bail!("stress channel {}: gate 'cutoff' needs an S-N curve with a cut-off (e.g. en1993:71)", c.name);
        }
        let compressive = match own.compressive_gate.as_deref().or(def.compressive_gate.as_deref()) {
            Some(g) => Some(parse_gate(g, "compressive_gate", own.compressive_gate.is_some())?),
            None => None,
        };
        Ok(Resolved {
            gate: ChannelGate { tensile, compressive, curve: curve.as_ref().map(|(_, k)| k.clone()), pseudo_m },
            curve,
        })
    } else {
        let g = own.gate.as_deref().or(def.other_gate.as_deref()).unwrap_or(other_gate);
        let tensile = parse_gate(g, if own.gate.is_some() { "gate" } else { "other_gate" }, own.gate.is_some())?;
        if tensile == Threshold::Cutoff {
            bail!("channel {} [{}] has no S-N curve: gate 'cutoff' applies to stress channels only", c.name, c.unit);
        }
        let compressive = match own.compressive_gate.as_deref() {
            Some(g) => Some(parse_gate(g, "compressive_gate", true)?),
            None => None,
        };
        Ok(Resolved { gate: ChannelGate { tensile, compressive, curve: None, pseudo_m }, curve: None })
    }
}

enum Out {
    Rpc(signals::rpc3::Rpc3Writer),
    Csv(signals::csvfile::CsvWriter),
    None,
}

impl compress::BlockSink for Out {
    fn write_block(&mut self, block: &[&[f64]]) -> Result<(), FileError> {
        match self {
            Out::Rpc(w) => w.write_block(block),
            Out::Csv(w) => w.write_block(block),
            Out::None => Ok(()),
        }
    }
}

pub fn run(a: Args) -> Result<ExitCode> {
    let case = match &a.case {
        Some(p) => Some(Case::read(p)?),
        None => None,
    };
    let probe = signals::history::open(&a.file)?;
    let chans = probe.channels().to_vec();
    let dt = probe.dt();
    drop(probe);
    if let (Some(k), Some(p)) = (&case, &a.case) {
        k.check_channels(p, &chans)?;
    }
    if let Some(t) = a.threshold {
        if !(t >= 0.0 && t.is_finite()) {
            bail!("--threshold must be a finite range ≥ 0 MPa");
        }
    }
    let resolved: Vec<Resolved> = chans
        .iter()
        .map(|c| resolve_channel(c, case.as_ref().zip(a.case.as_deref()), a.sn.as_deref(), a.threshold, &a.other_gate))
        .collect::<Result<_>>()?;
    let gates: Vec<ChannelGate> = resolved.iter().map(|r| r.gate.clone()).collect();
    let cc = case.as_ref().map(|k| &k.compress);
    let d = Options::default();
    let opts = Options {
        guard_s: cc.and_then(|c| c.guard_s).unwrap_or(d.guard_s),
        taper_s: cc.and_then(|c| c.taper_s).unwrap_or(d.taper_s),
        search_s: cc.and_then(|c| c.search_s).unwrap_or(d.search_s),
        reach_s: cc.and_then(|c| c.reach_s).unwrap_or(d.reach_s),
        repeats: a.repeats.or(cc.and_then(|c| c.repeats)).unwrap_or(1.0),
        speed: a.speed.or(cc.and_then(|c| c.speed)).unwrap_or(1.0),
    };
    for (v, what) in [(opts.guard_s, "guard_s"), (opts.taper_s, "taper_s"), (opts.search_s, "search_s"), (opts.reach_s, "reach_s"), (opts.repeats, "repeats"), (opts.speed, "speed")] {
        if !(v > 0.0 && v.is_finite()) {
            bail!("{what} = {v} must be positive");
        }
    }
    let mut steps = case.as_ref().map(|k| k.preprocess.clone()).unwrap_or_default();
    if a.remove_invalid {
        steps.invalid.get_or_insert_with(Default::default);
    }
    if let Some(d) = &a.dezero {
        steps.dezero = Some(match d.split_once(':') {
            None if d == "mean" => signals::preprocess::Dezero::Mean,
            Some(("static", v)) => signals::preprocess::Dezero::Static {
                static_s: v.parse().map_err(|_| anyhow!("--dezero static:{v}: not a number of seconds"))?,
            },
            _ => bail!("--dezero {d}: expected mean or static:SECONDS"),
        });
    }
    match a.band.as_slice() {
        [] => {}
        [lo, hi] => steps.band = Some((*lo, *hi, 0.1 * (hi - lo))),
        [lo, hi, e] => steps.band = Some((*lo, *hi, *e)),
        _ => bail!("--band takes LO,HI or LO,HI,EDGE [Hz]"),
    }
    if a.resample_dt.is_some() {
        steps.resample_dt = a.resample_dt;
    }
    let sweep: Vec<f64> = if a.sweep.is_empty() { cc.map(|c| c.sweep.clone()).unwrap_or_default() } else { a.sweep.clone() };

    let file = a.file.clone();
    let quiet = a.json;
    // Preprocessing streams too: every pass re-reads the file through the pipeline, which
    // learns on the first complete pass what later passes replay (signals::preprocess).
    let pipeline = if steps.is_empty() {
        None
    } else {
        Some(signals::preprocess::Pipeline::new(&steps, &chans, dt, &a.file.display().to_string()).map_err(|e| anyhow!("{}: preprocessing: {e}", a.file.display()))?)
    };
    let dt = pipeline.as_ref().map_or(dt, |p| p.dt_out());
    let mut out = match &a.out {
        None => Out::None,
        Some(p) => match signals::history::Format::of(p)? {
            signals::history::Format::Csv => Out::Csv(signals::csvfile::CsvWriter::create(p, &chans, dt)?),
            signals::history::Format::Rpc3 => {
                // From RPC III keep the input's header (extra keys, scales, data type): the
                // extremes are kept, so the int16 scales still fit.
                let (opts, template) = match signals::history::Format::of(&a.file)? {
                    signals::history::Format::Rpc3 => {
                        let r = signals::rpc3::Rpc3Reader::open(&a.file)?;
                        let o = signals::rpc3::WriteOptions {
                            data_type: r.layout.data_type,
                            endian: r.layout.endian,
                            pts_per_frame: r.layout.pts_per_frame,
                            pts_per_group: r.layout.pts_per_group,
                            ..signals::rpc3::WriteOptions::float32()
                        };
                        (o, Some(r.header.clone()))
                    }
                    signals::history::Format::Csv => (signals::rpc3::WriteOptions::float32(), None),
                };
                Out::Rpc(signals::rpc3::Rpc3Writer::create(p, &chans, dt, opts, template.as_ref())?)
            }
        },
    };
    let mut pass = 0;
    let mut raw = || -> Result<Box<dyn Source>, FileError> {
        pass += 1;
        let label = format!("compress pass {pass}");
        open_with_progress(&file, &label, quiet).map_err(|e| match e.downcast::<FileError>() {
            Ok(f) => f,
            Err(e) => FileError::Invalid { path: file.display().to_string(), msg: e.to_string() },
        })
    };
    let mut open = || -> Result<Box<dyn Source>, FileError> {
        match &pipeline {
            Some(p) => p.open(&mut raw),
            None => raw(),
        }
    };
    let rep = compress::compress_stream(&mut open, &gates, &opts, &mut out)?;
    match out {
        Out::Rpc(w) => w.finish()?,
        Out::Csv(w) => w.finish()?,
        Out::None => {}
    }
    let rows = if sweep.is_empty() { Vec::new() } else { compress::sweep(&mut open, &gates, &opts, &sweep)? };

    let pre = pipeline.as_ref().and_then(|p| p.report());
    if a.json {
        let channels: Vec<serde_json::Value> = rep
            .channels
            .iter()
            .zip(&resolved)
            .map(|(r, res)| {
                let mut v = serde_json::to_value(r).expect("report serialises");
                v["sn"] = serde_json::json!(res.curve.as_ref().map(|(s, _)| s.clone()));
                v
            })
            .collect();
        let mut v = serde_json::json!({
            "file": a.file.display().to_string(),
            "out": a.out.as_ref().map(|p| p.display().to_string()),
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
            "preprocess": pre,
        });
        if a.segments {
            v["segments"] = serde_json::to_value(&rep.segments)?;
        }
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        println!(
            "{}: {:.4} h -> {:.4} h ({:.3} % of the record, {} kept segments); test time {:.1} h for {} repeats at speed {}",
            a.file.display(),
            rep.duration_before_h,
            rep.duration_after_h,
            100.0 * rep.ratio,
            rep.segments.len(),
            rep.test_time_h,
            rep.repeats,
            rep.speed
        );
        println!(
            "\n{:<14} {:>8} {:>10} {:>10} {:>10} {:>11} {:>10} {:>12} {:>12} {:>8}",
            "channel", "unit", "gate", "gate(-)", "retention", "ret.1slope", "pseudo", "max kept", "min kept", "rms Δ%"
        );
        for (r, res) in rep.channels.iter().zip(&resolved) {
            let f = |x: Option<f64>| x.map_or("-".to_string(), |v| format!("{v:.4}"));
            println!(
                "{:<14} {:>8} {:>10.3} {:>10.3} {:>10} {:>11} {:>10.4} {:>12} {:>12} {:>8.1}",
                r.name,
                r.unit,
                r.threshold_tensile,
                r.threshold_compressive,
                f(r.retention),
                f(r.retention_single_slope),
                r.pseudo_retention,
                if r.max_after == r.max_before { "exact" } else { "CHANGED" },
                if r.min_after == r.min_before { "exact" } else { "CHANGED" },
                100.0 * r.rms_change
            );
            if let Some((s, _)) = &res.curve {
                println!("{:<14} S-N {s}; damage {:.6e} -> {:.6e}", "", r.damage_before.unwrap_or(0.0), r.damage_after.unwrap_or(0.0));
            }
        }
        if let Some(r) = &pre {
            println!(
                "\npreprocessing: {} invalid stretches ({} samples) removed{}, offsets {:?}, band {:?} Hz ({} taps), dt {} -> {} s",
                r.removed.len(),
                r.removed_samples,
                if r.removed_by_channel.is_empty() {
                    String::new()
                } else {
                    format!(" [by channel: {}]", r.removed_by_channel.iter().map(|(c, n)| format!("{c} {n}")).collect::<Vec<_>>().join(", "))
                },
                r.offsets,
                r.band,
                r.band_taps.unwrap_or(0),
                r.dt_before,
                r.dt_after
            );
        }
        if !rows.is_empty() {
            println!("\nThreshold sweep (stress channels; layout of the paper's Table 2):\n{}", compress::sweep_table(&rows));
        }
    }
    Ok(ExitCode::SUCCESS)
}
