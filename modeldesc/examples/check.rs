//! `cargo run -p modeldesc --example check -- FILE...`: read each modelDescription.xml, print the rule checker's
//! verdict, and confirm that writing it again reads back equal.
use modeldesc::ModelDescription;
use std::process::ExitCode;

fn main() -> ExitCode {
    let mut failed = false;
    for path in std::env::args().skip(1) {
        let text = match std::fs::read(&path) {
            Ok(t) => t,
            Err(e) => {
                eprintln!("{path}: {e}");
                failed = true;
                continue;
            }
        };
        match ModelDescription::parse_bytes(&text) {
            Err(e) => {
                println!("{path}: {e}");
                failed = true;
            }
            Ok(md) => {
                let problems = md.check();
                let round_trip = ModelDescription::parse(&md.to_xml()).map(|b| b == md).unwrap_or(false);
                println!(
                    "{path}: {} variables, {} problem(s), round trip {}",
                    md.model_variables.len(),
                    problems.len(),
                    if round_trip { "equal" } else { "DIFFERS" }
                );
                for p in &problems {
                    println!("  {p}");
                }
                failed |= !problems.is_empty() || !round_trip;
            }
        }
    }
    if failed {
        ExitCode::FAILURE
    } else {
        ExitCode::SUCCESS
    }
}
