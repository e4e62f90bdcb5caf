//! `railrig package [--out DIR] [--modal FILE]`: build the FMU crates (release) and write `<modelIdentifier>.fmu`
//! files; with `--modal`, only the car body FMU, carrying the given modal file (docs/modal-file.md).
use anyhow::{anyhow, Result};
use railrig::package;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args)]
pub(crate) struct Args {
    /// Output directory (default: <workspace>/target/fmu)
    #[arg(long)]
    pub(crate) out: Option<PathBuf>,
    /// Workspace root (default: the Cargo workspace containing the current directory)
    #[arg(long)]
    pub(crate) workspace: Option<PathBuf>,
    /// Print the written FMUs as JSON
    #[arg(long)]
    pub(crate) json: bool,
    /// Build only rr_carbody, with this modal file as its resources/modal.json (its measuring points, gauges
    /// and modes); default output directory target/fmu/<file stem>
    #[arg(long, value_name = "FILE")]
    pub(crate) modal: Option<PathBuf>,
}

pub(crate) fn run(a: Args) -> Result<ExitCode> {
    let root = match a.workspace {
        Some(w) => w,
        None => {
            let cwd = std::env::current_dir()?;
            package::find_workspace_root(&cwd)
                .ok_or_else(|| anyhow!("not inside a Cargo workspace ({}); pass --workspace", cwd.display()))?
        }
    };
    let written = match &a.modal {
        Some(modal) => {
            let stem = modal.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "modal".into());
            let out = a.out.clone().unwrap_or_else(|| root.join("target/fmu").join(stem));
            vec![package::package_carbody_with_modal(&root, &out, modal)?]
        }
        None => package::package_all(&root, &a.out.clone().unwrap_or_else(|| root.join("target/fmu")))?,
    };
    if a.json {
        println!("{}", serde_json::to_string_pretty(&written)?);
    } else {
        for p in &written {
            println!(
                "{}: {} ({} bytes, {} variables, GUID {})",
                p.model_identifier,
                p.path.display(),
                p.bytes,
                p.variables,
                p.guid
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}
