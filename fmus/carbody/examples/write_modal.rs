//! Writes the default modal file of a case (what `railrig modal --case CASE --out FILE` writes) without building
//! the CLI: `cargo run --release -p carbody --example write_modal -- loaded fmus/carbody/fmu/resources/modal.json`.
use carbody::{build_modal, BuildOptions, Case};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let case = match args.get(1).map(String::as_str) {
        Some("empty") => Case::Empty,
        Some("loaded") | None => Case::Loaded,
        Some(other) => return Err(format!("case must be empty or loaded, got {other}").into()),
    };
    let out = args.get(2).map(String::as_str).unwrap_or("modal.json");
    let b = build_modal(&BuildOptions::for_case(case), &mut |s| eprintln!("{s}"))?;
    b.file.write(std::path::Path::new(out))?;
    eprintln!("{out}: {} modes, timings {:?}", b.file.n_modes(), b.timings);
    Ok(())
}
