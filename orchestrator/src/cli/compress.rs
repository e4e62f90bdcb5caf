//! `railrig compress FILE`: synchronous multichannel compression (signals::compress) with
//! per-channel gates from the command line or a TOML case file; writes the compressed record
//! (`--out`), reports damage retention, extremes, RMS, durations and rig test time, and prints a
//! threshold sweep in the layout of the paper's Table 2 (`--sweep`). Also holds what the rainflow
//! and damage subcommands share: the progress bar and the case file's tables.
use anyhow::{anyhow, bail, Result};
use indicatif::{ProgressBar, ProgressStyle};
use signals::case::{ChannelTables, Resolved};
use signals::compress::{self, ChannelGate, Options};
use signals::history::{Progress, ProgressSource};
use signals::{BlockSource, FileError};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(clap::Args, Debug)]
pub(crate) struct Args {
    /// Time-history file: RPC III (.rsp/.drv/.tim/.rpc) or CSV (.csv)
    pub(crate) file: PathBuf,
    /// Range threshold for every stress channel (unit MPa) [MPa]; default: the cut-off of its S-N curve
    #[arg(long)]
    pub(crate) threshold: Option<f64>,
    /// S-N curve of the stress channels (e.g. en1993:71, iiw:90, curve:71,2e6,3/5,5e6,1e8)
    #[arg(long)]
    pub(crate) sn: Option<String>,
    /// Gate of the non-stress channels: range:X, fraction:F or pseudo:F
    #[arg(long, default_value = "fraction:0.2")]
    pub(crate) other_gate: String,
    /// Case file (TOML) with per-channel curves and gates (docs/case.md)
    #[arg(long)]
    pub(crate) case: Option<PathBuf>,
    /// Write the compressed record here (.rsp/.drv/.csv)
    #[arg(long)]
    pub(crate) out: Option<PathBuf>,
    /// Thresholds [MPa] for a Table-2 sweep, comma separated (e.g. 23,29,36)
    #[arg(long, value_delimiter = ',')]
    pub(crate) sweep: Vec<f64>,
    /// Repeats of the compressed drive on the rig (test time)
    #[arg(long)]
    pub(crate) repeats: Option<f64>,
    /// Playback speed factor (1 = real time)
    #[arg(long)]
    pub(crate) speed: Option<f64>,
    /// Preprocess: cut invalid stretches (NaN, dropouts, spikes; docs/case.md) from all channels
    #[arg(long)]
    pub(crate) remove_invalid: bool,
    /// Preprocess: de-zero each channel by its mean (`mean`) or a static offset (`static:SECONDS`)
    #[arg(long)]
    pub(crate) dezero: Option<String>,
    /// Preprocess: zero-phase band-pass LO,HI[,EDGE] in Hz
    #[arg(long, value_delimiter = ',')]
    pub(crate) band: Vec<f64>,
    /// Preprocess: resample to this sample interval [s]
    #[arg(long)]
    pub(crate) resample_dt: Option<f64>,
    /// List every kept segment in the JSON output
    #[arg(long)]
    pub(crate) segments: bool,
    /// Print the result as JSON (docs/json.md)
    #[arg(long)]
    pub(crate) json: bool,
}

/// Opens a time-history file as a stream with a progress bar labelled `what` (stderr; hidden
/// when not a TTY or with --json).
pub(crate) fn open_with_progress(path: &Path, what: &str, quiet: bool) -> Result<Box<dyn BlockSource>, FileError> {
    let inner = signals::file::open(path)?;
    let bar = if quiet || !std::io::stderr().is_terminal() {
        ProgressBar::hidden()
    } else {
        match inner.len_hint() {
            Some(n) => ProgressBar::new(n),
            None => ProgressBar::new_spinner(),
        }
    };
    bar.set_style(
        ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} samples ({eta})")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar.set_message(what.to_string());
    Ok(Box::new(ProgressSource::new(inner, move |p: Progress| {
        bar.set_position(p.samples);
        if p.done {
            bar.finish_and_clear();
        }
    })))
}

pub(crate) use railrig::case::CompressCase;

/// The tables of the case file that compress and damage read (the schema is railrig::case;
/// docs/case.md).
#[derive(Debug, Default)]
pub(crate) struct Case {
    pub(crate) compress: CompressCase,
    /// `[defaults]` and `[channels.NAME]`.
    pub(crate) tables: ChannelTables,
    /// Preprocessing steps (signals::preprocess::Steps).
    pub(crate) preprocess: signals::preprocess::Steps,
}

impl Case {
    pub(crate) fn read(path: &Path) -> Result<Case> {
        let c = railrig::case::CaseFile::read(path).map_err(anyhow::Error::msg)?;
        Ok(Case {
            compress: c.compress.unwrap_or_default(),
            tables: ChannelTables {
                path: path.display().to_string(),
                defaults: c.defaults.unwrap_or_default(),
                channels: c.channels,
            },
            preprocess: c.preprocess.unwrap_or_default(),
        })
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

pub(crate) fn run(a: Args) -> Result<ExitCode> {
    let case = match &a.case {
        Some(p) => Some(Case::read(p)?),
        None => None,
    };
    let probe = signals::file::open(&a.file)?;
    let chans = probe.channels().to_vec();
    let dt = probe.dt();
    drop(probe);
    if let Some(k) = &case {
        k.tables.check_channels(&chans).map_err(anyhow::Error::msg)?;
    }
    if let Some(t) = a.threshold {
        if !(t >= 0.0 && t.is_finite()) {
            bail!("--threshold must be a finite range ≥ 0 MPa");
        }
    }
    let resolved: Vec<Resolved> = chans
        .iter()
        .map(|c| {
            signals::case::resolve_gate(
                c,
                case.as_ref().map(|k| &k.tables),
                a.sn.as_deref(),
                a.threshold,
                &a.other_gate,
            )
        })
        .collect::<Result<_, String>>()
        .map_err(anyhow::Error::msg)?;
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
    for (v, what) in [
        (opts.guard_s, "guard_s"),
        (opts.taper_s, "taper_s"),
        (opts.search_s, "search_s"),
        (opts.reach_s, "reach_s"),
        (opts.repeats, "repeats"),
        (opts.speed, "speed"),
    ] {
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
    let sweep: Vec<f64> =
        if a.sweep.is_empty() { cc.map(|c| c.sweep.clone()).unwrap_or_default() } else { a.sweep.clone() };

    let file = a.file.clone();
    let quiet = a.json;
    // Preprocessing streams too: every pass re-reads the file through the pipeline, which
    // learns on the first complete pass what later passes replay (signals::preprocess).
    let pipeline = if steps.is_empty() {
        None
    } else {
        Some(
            signals::preprocess::Pipeline::new(&steps, &chans, dt, &a.file.display().to_string())
                .map_err(|e| anyhow!("{}: preprocessing: {e}", a.file.display()))?,
        )
    };
    let dt = pipeline.as_ref().map_or(dt, |p| p.dt_out());
    let mut out = match &a.out {
        None => Out::None,
        Some(p) => match signals::file::Format::of(p)? {
            signals::file::Format::Csv => Out::Csv(signals::csvfile::CsvWriter::create(p, &chans, dt)?),
            signals::file::Format::Rpc3 => {
                // From RPC III keep the input's header (extra keys, scales, data type): the
                // extremes are kept, so the int16 scales still fit.
                let (opts, template) = match signals::file::Format::of(&a.file)? {
                    signals::file::Format::Rpc3 => {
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
                    signals::file::Format::Csv => (signals::rpc3::WriteOptions::float32(), None),
                };
                Out::Rpc(signals::rpc3::Rpc3Writer::create(p, &chans, dt, opts, template.as_ref())?)
            }
        },
    };
    let mut pass = 0;
    let mut raw = || -> Result<Box<dyn BlockSource>, FileError> {
        pass += 1;
        open_with_progress(&file, &format!("compress pass {pass}"), quiet)
    };
    let mut open = || -> Result<Box<dyn BlockSource>, FileError> {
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
                println!(
                    "{:<14} S-N {s}; damage {:.6e} -> {:.6e}",
                    "",
                    r.damage_before.unwrap_or(0.0),
                    r.damage_after.unwrap_or(0.0)
                );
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
            println!(
                "\nThreshold sweep (stress channels; layout of the paper's Table 2):\n{}",
                compress::sweep_table(&rows)
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}
