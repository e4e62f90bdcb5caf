//! `railrig rig --reference`: the rig's co-simulation error against its reference solution (docs/rig.md
//! "Reference solution") under the identification noise, per algorithm and step.
use anyhow::Result;
use cosim::coupling::InputApprox;
use cosim::execution::AlgorithmChoice;
use indicatif::{ProgressBar, ProgressStyle};
use railrig::rig::reference::{self, ReferenceSettings};
use railrig::rig::Rig;
use std::io::IsTerminal;
use std::process::ExitCode;

/// The steps of the table in docs/rig.md [s].
pub(crate) const STEPS: [f64; 4] = [6.25e-5, 1.25e-4, 2.5e-4, 5e-4];

/// Measures Jacobi (held inputs) and Gauss-Seidel (linear inputs) at every step of [`STEPS`] and the rig's
/// own algorithm and step, `record_s` seconds of noise with 0.1 s ramps (seed 1).
pub(crate) fn run(r: &Rig, record_s: f64, json: bool) -> Result<ExitCode> {
    anyhow::ensure!(record_s.is_finite() && record_s >= 0.2, "--reference-s {record_s}: at least 0.2 s");
    let mut masters = vec![(r.settings.algorithm, r.settings.step)];
    for alg in [AlgorithmChoice::Jacobi(InputApprox::Hold), AlgorithmChoice::GaussSeidel(InputApprox::Linear)] {
        for h in STEPS {
            if (alg, h) != masters[0] {
                masters.push((alg, h));
            }
        }
    }
    let bar = if json || !std::io::stderr().is_terminal() {
        ProgressBar::hidden()
    } else {
        ProgressBar::new((record_s * 1e3).round() as u64)
    };
    bar.set_style(
        ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} ms")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let rep = reference::measure(r, ReferenceSettings::default(), &masters, record_s, 0.1, 1, &mut |what, t| {
        bar.set_message(what.to_string());
        bar.set_position((t * 1e3).round() as u64);
    })?;
    bar.finish_and_clear();
    if json {
        println!("{}", serde_json::to_string_pretty(&rep)?);
        return Ok(ExitCode::SUCCESS);
    }
    let s = &rep.sweeps;
    println!(
        "reference: iterated Gauss-Seidel at {} µs, {:.2} sweeps per step (at most {}); noise {} s, seed {}",
        rep.reference.step * 1e6,
        s.sweeps as f64 / s.steps.max(1) as f64,
        s.max_sweeps,
        rep.record_s,
        rep.seed
    );
    for c in &rep.cells {
        let head = format!("{} ({}) {} ms", c.algorithm, c.inputs, c.step_s * 1e3);
        match (c.worst(&rep.points), &c.failure) {
            (Some((w, at)), _) => println!("{head}: worst {:.3} % RMS ({at})", 100.0 * w),
            (None, Some(f)) => println!("{head}: failed: {f}"),
            (None, None) => println!("{head}: no result"),
        }
    }
    let own = &rep.cells[0];
    if let Some(e) = &own.errors {
        println!("per measuring point at the rig's algorithm and step (% RMS of the reference's fluctuation):");
        for ((n, e), rms) in rep.points.iter().zip(e).zip(&rep.reference_rms) {
            println!("  {n}: {:.3} % (reference RMS {rms:.4e})", 100.0 * e);
        }
    }
    Ok(ExitCode::SUCCESS)
}
