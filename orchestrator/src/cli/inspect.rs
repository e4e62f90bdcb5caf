//! `railrig inspect FILE [--json] [--strict]`: an .fmu or a modelDescription.xml → variables (causality, unit,
//! start), capabilities, archive entries and the rule checker's verdict, each problem with its severity
//! (`cosim::import::rules`). Exit code 0: usable (minor rules broken at most, printed as warnings), 1: a
//! problem the importer refuses (with `--strict`: any problem), 2: it could not be read.
use cosim::import::rules::{severity_of_line, Severity};
use std::process::ExitCode;

#[derive(clap::Args)]
pub struct Args {
    /// An .fmu archive or a modelDescription.xml
    pub file: std::path::PathBuf,
    /// Print the report as JSON
    #[arg(long)]
    pub json: bool,
    /// Every broken rule counts as an error (exit code 1), as `railrig simulate --strict` refuses it
    #[arg(long)]
    pub strict: bool,
}

pub fn run(a: Args) -> anyhow::Result<ExitCode> {
    let r = railrig::package::inspect::inspect(&a.file)?;
    let sev = |p: &String| if a.strict { Severity::Error } else { severity_of_line(p) };
    let errors: Vec<&String> = r.problems.iter().filter(|p| sev(p) == Severity::Error).collect();
    let warnings: Vec<&String> = r.problems.iter().filter(|p| sev(p) == Severity::Warning).collect();
    if a.json {
        let mut v = serde_json::to_value(&r)?;
        if let Some(o) = v.as_object_mut() {
            o.insert("errors".into(), serde_json::json!(errors));
            o.insert("warnings".into(), serde_json::json!(warnings));
            o.insert("usable".into(), serde_json::json!(errors.is_empty()));
            o.insert("strict".into(), serde_json::json!(a.strict));
        }
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        print!("{}", r.to_text());
        if !r.problems.is_empty() {
            println!(
                "severity: {} error(s), {} warning(s){}",
                errors.len(),
                warnings.len(),
                if errors.is_empty() {
                    " — usable: railrig simulate accepts it (--strict refuses it)"
                } else {
                    " — refused by railrig simulate"
                }
            );
            for w in &warnings {
                println!("  warning: {w}");
            }
        }
    }
    Ok(if errors.is_empty() { ExitCode::SUCCESS } else { ExitCode::from(1) })
}
