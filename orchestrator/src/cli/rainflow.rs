//! `railrig rainflow FILE`: ASTM E1049 rainflow count per channel — counts, Σ n·S^m, range
//! histogram and the largest cycles (full table with `--cycles-csv`). The counting is
//! `signals::fatigue::rainflow`; this file parses the arguments and prints.
use anyhow::{bail, Context, Result};
use signals::fatigue::{Bin, RainflowOptions};
use signals::file::atomic::AtomicFile;
use signals::rainflow::{Cycle, CycleSink, Residue};
use signals::{BlockSource, FileError};
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args, Debug)]
pub(crate) struct Args {
    /// Time-history file: RPC III (.rsp/.drv/.tim/.rpc) or CSV (.csv)
    pub(crate) file: PathBuf,
    /// Channel to count (repeatable; default: all)
    #[arg(long)]
    pub(crate) channel: Vec<String>,
    /// Hysteresis gate in the channel's unit: reversals retreating by ≤ this are ignored
    #[arg(long, default_value_t = 0.0)]
    pub(crate) gate: f64,
    /// Residue treatment: half (ASTM / `rainflow` package), repeat (closed as fatpack), discard
    #[arg(long, default_value = "half")]
    pub(crate) residue: Residue,
    /// Histogram bin width in the channel's unit (default: signal range / 50)
    #[arg(long)]
    pub(crate) bin: Option<f64>,
    /// Number of largest cycles listed
    #[arg(long, default_value_t = 20)]
    pub(crate) table: usize,
    /// Write every cycle to this CSV (channel, range, mean, count, i_start, i_end, t_start_s, t_end_s)
    #[arg(long)]
    pub(crate) cycles_csv: Option<PathBuf>,
    /// Print the result as JSON (docs/json.md)
    #[arg(long)]
    pub(crate) json: bool,
}

/// The `--cycles-csv` table: one row per cycle, channel by channel within each block read.
struct CycleTable<'a> {
    out: Option<&'a std::cell::RefCell<std::io::BufWriter<AtomicFile>>>,
    name: String,
    dt: f64,
    err: Option<std::io::Error>,
}

impl CycleSink for CycleTable<'_> {
    fn cycle(&mut self, c: Cycle) {
        let (Some(w), None) = (self.out, &self.err) else { return };
        let r = writeln!(
            w.borrow_mut(),
            "{},{},{},{},{},{},{},{}",
            self.name,
            c.range,
            c.mean,
            c.count,
            c.i_start,
            c.i_end,
            c.i_start as f64 * self.dt,
            c.i_end as f64 * self.dt
        );
        if let Err(e) = r {
            self.err = Some(e);
        }
    }
}

pub(crate) fn run(a: Args) -> Result<ExitCode> {
    if !(a.gate >= 0.0 && a.gate.is_finite()) {
        bail!("--gate must be a finite range ≥ 0");
    }
    if a.bin.is_some_and(|b| !(b > 0.0 && b.is_finite())) {
        bail!("--bin must be positive");
    }
    let probe = signals::file::open(&a.file)?;
    let chans = probe.channels().to_vec();
    let dt = probe.dt();
    drop(probe);
    let sel = signals::history::select_channels(&chans, &a.channel, &a.file.display().to_string())?;
    let csv_out = match &a.cycles_csv {
        Some(p) => {
            // complete or absent: renamed into place once every cycle is written
            let file = AtomicFile::create(p).with_context(|| format!("{}", p.display()))?;
            let mut f = std::io::BufWriter::new(file);
            writeln!(f, "channel,range,mean,count,i_start,i_end,t_start_s,t_end_s")?;
            Some(std::cell::RefCell::new(f))
        }
        None => None,
    };
    let mut tables: Vec<CycleTable> =
        sel.iter().map(|&c| CycleTable { out: csv_out.as_ref(), name: chans[c].name.clone(), dt, err: None }).collect();
    let opts = RainflowOptions {
        gate: a.gate,
        residue: a.residue,
        bin: a.bin.map_or(Bin::Auto, Bin::Width),
        largest: a.table,
    };
    let mut open = || -> Result<Box<dyn BlockSource>, FileError> {
        super::compress::open_with_progress(&a.file, "rainflow", a.json)
    };
    let res = signals::fatigue::rainflow(&mut open, &sel, &opts, &mut tables)
        .with_context(|| format!("counting {}", a.file.display()))?;
    if let Some(e) = tables.iter_mut().find_map(|t| t.err.take()) {
        return Err(e).context("writing the cycle table");
    }
    drop(tables);
    if let Some(f) = csv_out {
        let file = f.into_inner().into_inner().map_err(|e| e.into_error()).context("writing the cycle table")?;
        file.commit().context("writing the cycle table")?;
    }
    let (n, dt) = (res.samples, res.dt);
    if a.json {
        let channels: Vec<serde_json::Value> = res
            .channels
            .iter()
            .zip(&sel)
            .map(|(s, &k)| {
                let c = &chans[k];
                serde_json::json!({
                    "name": c.name, "unit": c.unit,
                    "full": s.full, "half": s.half, "cycles": s.cycles, "max_range": s.max_range,
                    "sum_n_s3": s.sum_n_s3, "sum_n_s5": s.sum_n_s5,
                    "histogram": {
                        "bin_width": s.bin_width,
                        "upper_edges": (0..s.histogram.len()).map(|i| i as f64 * s.bin_width).collect::<Vec<_>>(),
                        "counts": s.histogram,
                    },
                    "largest": s.largest.iter().map(|c| serde_json::json!({
                        "range": c.range, "mean": c.mean, "count": c.count,
                        "i_start": c.i_start, "i_end": c.i_end,
                        "t_start_s": c.i_start as f64 * dt, "t_end_s": c.i_end as f64 * dt,
                    })).collect::<Vec<_>>(),
                })
            })
            .collect();
        let v = serde_json::json!({
            "file": a.file.display().to_string(), "dt": dt, "samples": n,
            "residue": a.residue, "gate": a.gate, "channels": channels,
        });
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        println!("{}: {} samples at {} s, residue {:?}, gate {}", a.file.display(), n, dt, a.residue, a.gate);
        for (s, &k) in res.channels.iter().zip(&sel) {
            let c = &chans[k];
            let bin = s.bin_width;
            println!(
                "\n{} [{}]: {} full + {} half cycles (Σ count {}), max range {:.6}",
                c.name, c.unit, s.full, s.half, s.cycles, s.max_range
            );
            println!("  Σ n·S³ = {:.6e}   Σ n·S⁵ = {:.6e}", s.sum_n_s3, s.sum_n_s5);
            println!("  range histogram (bin {bin:.4} {}):", c.unit);
            for (i, h) in s.histogram.iter().enumerate().filter(|(_, h)| **h > 0.0) {
                println!("    ({:>10.4}, {:>10.4}]  {h}", (i as f64 - 1.0).max(0.0) * bin, i as f64 * bin);
            }
            if !s.largest.is_empty() {
                println!("  largest cycles:");
                println!("    {:>12} {:>12} {:>5} {:>12} {:>12}", "range", "mean", "count", "t_start/s", "t_end/s");
                for y in &s.largest {
                    println!(
                        "    {:>12.4} {:>12.4} {:>5} {:>12.4} {:>12.4}",
                        y.range,
                        y.mean,
                        y.count,
                        y.i_start as f64 * dt,
                        y.i_end as f64 * dt
                    );
                }
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}
