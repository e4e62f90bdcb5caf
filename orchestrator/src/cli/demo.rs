//! `railrig demo [--out DIR]`: the pipeline on the bundled demo case (`cases/demo.toml`, compiled in), with
//! its short summary and the report's path; it asserts nothing itself (its figures: docs/pipeline.md).
use anyhow::{Context, Result};
use std::path::PathBuf;
use std::process::ExitCode;

/// The demo case, as shipped in `cases/demo.toml`.
const DEMO_CASE: &str = include_str!("../../../cases/demo.toml");

#[derive(clap::Args, Debug)]
pub(crate) struct Args {
    /// Output folder (an existing one is resumed).
    #[arg(long, default_value = "railrig-demo")]
    pub(crate) out: PathBuf,
    #[command(flatten)]
    pub(crate) common: super::pipeline::Common,
}

pub(crate) fn run(a: Args) -> Result<ExitCode> {
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let case = a.out.join("demo.toml");
    // written only when it differs, so a resumed demo sees the same case file
    if std::fs::read_to_string(&case).ok().as_deref() != Some(DEMO_CASE) {
        std::fs::write(&case, DEMO_CASE).with_context(|| format!("writing {}", case.display()))?;
    }
    if !a.common.json {
        eprintln!("demo case: {} (a copy of cases/demo.toml); results in {}", case.display(), a.out.display());
    }
    super::pipeline::run_case(&case, &a.out, &a.common, None)
}
