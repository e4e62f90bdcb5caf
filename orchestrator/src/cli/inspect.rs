//! `railrig inspect FILE [--json] [--strict]`: an .fmu or a modelDescription.xml → variables (causality, unit,
//! start), capabilities, archive entries and the rule checker's verdict, each problem with its severity
//! (`cosim::import::rules`). An .ssp is read as `simulate` reads it (the same safe extraction and SSD checks)
//! and each FMU it names is inspected, named by its path in the archive. Exit code 0: usable (minor rules
//! broken at most, printed as warnings), 1: a problem the importer refuses (with `--strict`: any problem),
//! 2: it could not be read.
use anyhow::{bail, Context};
use cosim::import::rules::{severity_of_line, Severity};
use railrig::package::inspect::Report;
use std::io::Read;
use std::path::Path;
use std::process::ExitCode;

#[derive(clap::Args)]
pub(crate) struct Args {
    /// An .fmu archive, a modelDescription.xml or an .ssp archive
    pub(crate) file: std::path::PathBuf,
    /// Print the report as JSON
    #[arg(long)]
    pub(crate) json: bool,
    /// Every broken rule counts as an error (exit code 1), as `railrig simulate --strict` refuses it
    #[arg(long)]
    pub(crate) strict: bool,
}

pub(crate) fn run(a: Args) -> anyhow::Result<ExitCode> {
    if a.file.extension().is_some_and(|e| e.eq_ignore_ascii_case("ssp")) {
        return run_ssp(&a);
    }
    let r = railrig::package::inspect::inspect(&a.file)?;
    let usable = if a.json {
        let (v, usable) = json(&r, a.strict)?;
        println!("{}", serde_json::to_string_pretty(&v)?);
        usable
    } else {
        print_text(&r, a.strict)
    };
    Ok(if usable { ExitCode::SUCCESS } else { ExitCode::from(1) })
}

/// The report's problems split by severity: (errors, warnings).
fn split(r: &Report, strict: bool) -> (Vec<&String>, Vec<&String>) {
    let sev = |p: &String| if strict { Severity::Error } else { severity_of_line(p) };
    let errors = r.problems.iter().filter(|p| sev(p) == Severity::Error).collect();
    let warnings = r.problems.iter().filter(|p| sev(p) == Severity::Warning).collect();
    (errors, warnings)
}

/// The JSON report with `errors`, `warnings`, `usable` and `strict` added (docs/json.md); and whether usable.
fn json(r: &Report, strict: bool) -> anyhow::Result<(serde_json::Value, bool)> {
    let (errors, warnings) = split(r, strict);
    let mut v = serde_json::to_value(r)?;
    if let Some(o) = v.as_object_mut() {
        o.insert("errors".into(), serde_json::json!(errors));
        o.insert("warnings".into(), serde_json::json!(warnings));
        o.insert("usable".into(), serde_json::json!(errors.is_empty()));
        o.insert("strict".into(), serde_json::json!(strict));
    }
    Ok((v, errors.is_empty()))
}

/// Prints the report and its verdict; returns whether the FMU is usable.
fn print_text(r: &Report, strict: bool) -> bool {
    let (errors, warnings) = split(r, strict);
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
    errors.is_empty()
}

/// An .ssp that is empty or no zip file is named as such before anything is unpacked.
fn check_is_zip(path: &Path) -> anyhow::Result<()> {
    let mut head = Vec::new();
    std::fs::File::open(path)
        .and_then(|f| f.take(16).read_to_end(&mut head))
        .with_context(|| format!("reading {}", path.display()))?;
    if head.is_empty() {
        bail!("{}: empty file (an .ssp is a zip archive)", path.display());
    }
    if !(head.starts_with(b"PK\x03\x04") || head.starts_with(b"PK\x05\x06")) {
        bail!(
            "{}: not a zip archive (an .ssp is a zip file; this one starts with {:?})",
            path.display(),
            String::from_utf8_lossy(&head)
        );
    }
    Ok(())
}

/// The system in an .ssp and every FMU it names, each FMU once (with the components that use it). Each FMU is
/// named `ARCHIVE!PATH`, its path inside the archive, in the report and in any error.
fn run_ssp(a: &Args) -> anyhow::Result<ExitCode> {
    let path = &a.file;
    check_is_zip(path)?;
    let loaded = cosim::ssp::read(path)?;
    let root = loaded.extracted_to().context("an .ssp is unpacked into a folder of its own")?.to_path_buf();
    let sys = &loaded.structure;
    // each FMU file once, in the order the system first names it
    let mut fmus: Vec<(&Path, Vec<&str>)> = Vec::new();
    for c in &sys.components {
        match fmus.iter_mut().find(|(p, _)| *p == c.source.as_path()) {
            Some((_, names)) => names.push(&c.name),
            None => fmus.push((&c.source, vec![&c.name])),
        }
    }
    let mut reports = Vec::new();
    for (source, names) in &fmus {
        let inside = source.strip_prefix(&root).unwrap_or(source).display().to_string();
        let named = format!("{}!{inside}", path.display());
        let mut r = railrig::package::inspect::inspect(source)
            .map_err(|e| anyhow::anyhow!(loaded.in_archive(&format!("{e:#}"))))?;
        r.file = named;
        reports.push((inside, names, r));
    }
    let mut usable = true;
    if a.json {
        let mut fmu_reports = Vec::new();
        for (inside, names, r) in &reports {
            let (v, ok) = json(r, a.strict)?;
            usable &= ok;
            fmu_reports.push(serde_json::json!({ "source": inside, "components": names, "report": v }));
        }
        let v = serde_json::json!({
            "file": path.display().to_string(),
            "system": sys.name,
            "components": sys.components.len(),
            "fmus": fmu_reports,
            "usable": usable,
            "strict": a.strict,
        });
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        println!(
            "{}\n  system {}, {} component(s), {} FMU file(s)",
            path.display(),
            sys.name,
            sys.components.len(),
            reports.len()
        );
        for (_, names, r) in &reports {
            println!("\ncomponent(s) {}:", names.join(", "));
            usable &= print_text(r, a.strict);
        }
        if !usable {
            println!("\nverdict: refused by railrig simulate (an FMU above has errors)");
        }
    }
    Ok(if usable { ExitCode::SUCCESS } else { ExitCode::from(1) })
}
