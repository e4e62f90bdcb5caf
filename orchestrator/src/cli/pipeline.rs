//! `railrig pipeline CASE.toml --out DIR [--stop-after STAGE] [--fmus DIR] [--json]`: the method end to end
//! (docs/pipeline.md) with one progress bar per stage; a re-run with the same DIR resumes at the first stage
//! whose inputs changed or that did not finish.
use anyhow::{anyhow, Result};
use indicatif::{ProgressBar, ProgressStyle};
use railrig::pipeline::{self, Event, Options, Progress};
use railrig::rig::{Fmus, LoadCase};
use serde_json::Value;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::{Arc, Mutex};

#[derive(clap::Args, Debug)]
pub(crate) struct Args {
    /// Case file (TOML): `[pipeline]` and every table the stages read (docs/pipeline.md, docs/case.md).
    pub(crate) case: PathBuf,
    /// Output folder (created; an existing one is resumed).
    #[arg(long)]
    pub(crate) out: PathBuf,
    #[command(flatten)]
    pub(crate) common: Common,
    /// Stop after this stage with its state saved: line, compress, identify, iterate, fatigue, report.
    #[arg(long, value_name = "STAGE")]
    pub(crate) stop_after: Option<String>,
}

/// What `pipeline` and `demo` share.
#[derive(clap::Args, Debug)]
pub(crate) struct Common {
    /// Folder holding rr_actuator.fmu, rr_bolster.fmu and rr_carbody.fmu; default: packaged from the workspace
    /// into target/fmu (as `railrig rig` does).
    #[arg(long)]
    pub(crate) fmus: Option<PathBuf>,
    /// Print the summary as JSON (docs/json.md, pipeline).
    #[arg(long)]
    pub(crate) json: bool,
}

/// The workspace the FMUs are packaged from: the one around the current directory, else the one this binary
/// was built in.
fn workspace() -> Result<PathBuf> {
    let cwd = std::env::current_dir()?;
    railrig::package::find_workspace_root(&cwd)
        .or_else(|| railrig::package::find_workspace_root(Path::new(env!("CARGO_MANIFEST_DIR"))))
        .ok_or_else(|| anyhow!("not inside the RailRig workspace ({}); pass --fmus DIR", cwd.display()))
}

/// One progress bar per stage on stderr (hidden when not a terminal or with --json).
fn bars(quiet: bool) -> Progress {
    let show = !quiet && std::io::stderr().is_terminal();
    let bar: Arc<Mutex<Option<ProgressBar>>> = Arc::new(Mutex::new(None));
    Arc::new(move |e: Event| {
        let Ok(mut b) = bar.lock() else { return };
        match e {
            Event::Stage { index, name, kept } => {
                if let Some(old) = b.take() {
                    old.finish_and_clear();
                }
                let p = if show { ProgressBar::new_spinner() } else { ProgressBar::hidden() };
                p.set_style(
                    ProgressStyle::with_template("{prefix:>14} [{bar:30}] {pos}/{len} {msg} ({elapsed})")
                        .unwrap_or_else(|_| ProgressStyle::default_bar()),
                );
                p.set_prefix(format!("{}/{} {name}", index + 1, pipeline::STAGES.len()));
                if kept {
                    p.set_message("kept (inputs unchanged)");
                }
                p.enable_steady_tick(std::time::Duration::from_millis(250));
                *b = Some(p);
            }
            Event::Length(n) => {
                if let Some(p) = b.as_ref() {
                    p.set_length(n);
                    p.set_position(0);
                }
            }
            Event::Position(n) => {
                if let Some(p) = b.as_ref() {
                    p.set_position(n);
                }
            }
            Event::Message(m) => {
                if let Some(p) = b.as_ref() {
                    p.set_message(m);
                }
            }
            Event::Done { name, wall_s } => {
                if let Some(p) = b.take() {
                    p.finish_and_clear();
                }
                if !quiet {
                    if wall_s > 0.0 {
                        eprintln!("{name}: done in {wall_s:.1} s");
                    } else {
                        eprintln!("{name}: kept (inputs unchanged)");
                    }
                }
            }
        }
    })
}

/// Runs the pipeline and prints its summary; shared with `railrig demo`.
pub(crate) fn run_case(case: &Path, out: &Path, common: &Common, stop_after: Option<String>) -> Result<ExitCode> {
    let mut fmus = |load: LoadCase| -> Result<Fmus> {
        match &common.fmus {
            Some(d) => Ok(Fmus::in_dir(d)),
            None => super::rig::package_fmus(&workspace()?, load),
        }
    };
    let summary = pipeline::run(case, out, &Options { stop_after }, &mut fmus, bars(common.json))?;
    let Some(s) = summary else {
        if common.json {
            println!("{}", serde_json::json!({ "stopped": true, "dir": out.display().to_string() }));
        } else {
            println!("stopped as asked; state saved in {} (run again to resume)", out.display());
        }
        return Ok(ExitCode::SUCCESS);
    };
    if common.json {
        println!("{}", serde_json::to_string_pretty(&s)?);
    } else {
        print_summary(&s, out);
    }
    Ok(ExitCode::SUCCESS)
}

fn pct(v: &Value) -> String {
    v.as_f64().map_or("–".into(), |x| format!("{:.2} %", 100.0 * x))
}

/// The short text summary: compression, passes, worst errors, convergence, damage, mileage, report path.
pub(crate) fn print_summary(s: &Value, out: &Path) {
    let c = &s["compression"];
    println!(
        "compression: {:.4} h -> {:.4} h ({:.2} % kept, {} segments)",
        c["duration_before_h"].as_f64().unwrap_or(f64::NAN),
        c["duration_after_h"].as_f64().unwrap_or(f64::NAN),
        100.0 * c["ratio"].as_f64().unwrap_or(f64::NAN),
        c["n_segments"]
    );
    let it = &s["iteration"];
    let v = &s["convergence"];
    println!(
        "iteration: {} passes, best pass {}, stop {}; closest pass {}: worst target error {}, worst validation error {}",
        it["passes"].as_array().map_or(0, Vec::len),
        it["best_pass"],
        it["stop"],
        v["closest_pass"],
        pct(&v["closest_worst_target_error"]),
        pct(&v["closest_worst_validation_error"])
    );
    if let Some(p) = it["passes"].as_array().and_then(|p| p.iter().find(|p| p["pass"] == it["best_pass"])) {
        let errs: Vec<String> = p["channels"]
            .as_array()
            .into_iter()
            .flatten()
            .map(|c| format!("{} {}", c["name"].as_str().unwrap_or(""), pct(&c["rms_error"])))
            .collect();
        println!("  best pass errors: {}", errs.join(", "));
    }
    println!("{}", v["statement"].as_str().unwrap_or(""));
    let f = &s["fatigue"];
    if let Some(w) = f["points"].as_array().and_then(|p| {
        p.iter().filter(|p| p["kind"] == "miner").max_by(|a, b| {
            a["test_damage"].as_f64().unwrap_or(0.0).total_cmp(&b["test_damage"].as_f64().unwrap_or(0.0))
        })
    }) {
        println!(
            "worst damage: {} = {:.4e} over the test (allowable {})",
            w["name"].as_str().unwrap_or(""),
            w["test_damage"].as_f64().unwrap_or(f64::NAN),
            w["allowable"]
        );
    }
    println!(
        "least equivalent mileage: {} km at {} (target {} km)",
        f["min_equivalent_km"].as_f64().map_or("–".into(), |x| format!("{x:.0}")),
        f["min_point"].as_str().unwrap_or("–"),
        f["target_km"]
    );
    println!("summary: {}", out.join("summary.json").display());
    println!("report: {}", out.join("report.html").display());
}

pub(crate) fn run(a: Args) -> Result<ExitCode> {
    run_case(&a.case, &a.out, &a.common, a.stop_after)
}
