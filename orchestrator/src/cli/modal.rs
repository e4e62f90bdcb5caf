//! `railrig modal`: build the C70E car body's modal model from the parametric frame model and
//! write its modal file (`docs/modal-file.md`); prints the frequency table, or JSON with `--json`
//! (`docs/carbody.md`).
use anyhow::Context;
use carbody::{build_modal, BuildOptions, Case};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub(crate) enum CaseArg {
    Empty,
    Loaded,
}

#[derive(clap::Args)]
pub(crate) struct Args {
    /// Empty body, or loaded with the cargo as mass elements on the floor.
    #[arg(long, value_enum, default_value = "loaded")]
    pub(crate) case: CaseArg,
    /// Cargo mass for the loaded case, kg (default 70 000).
    #[arg(long, value_name = "KG")]
    pub(crate) cargo_mass: Option<f64>,
    /// Keep the free-free elastic modes up to this frequency, Hz.
    #[arg(long, value_name = "HZ", default_value_t = 200.0)]
    pub(crate) max_frequency: f64,
    /// Where to write the modal file (default target/modal/c70e_<case>.json).
    #[arg(long, value_name = "FILE")]
    pub(crate) out: Option<PathBuf>,
    /// Print the figures as JSON on stdout (progress stays on stderr).
    #[arg(long)]
    pub(crate) json: bool,
}

pub(crate) fn run(a: Args) -> anyhow::Result<ExitCode> {
    let case = match a.case {
        CaseArg::Empty => Case::Empty,
        CaseArg::Loaded => Case::Loaded,
    };
    let mut opts = BuildOptions::for_case(case);
    if let Some(m) = a.cargo_mass {
        anyhow::ensure!(matches!(case, Case::Loaded), "--cargo-mass needs --case loaded");
        anyhow::ensure!(m.is_finite() && m >= 0.0, "--cargo-mass must be a mass ≥ 0 kg, got {m}");
        opts.cargo.mass = m;
    }
    anyhow::ensure!(a.max_frequency.is_finite() && a.max_frequency > 0.0, "--max-frequency must be > 0 Hz");
    opts.max_frequency_hz = a.max_frequency;
    let t0 = Instant::now();
    let mut progress = |stage: &str| eprintln!("[{:6.2} s] {stage}", t0.elapsed().as_secs_f64());
    let b = build_modal(&opts, &mut progress).context("building the modal model")?;
    let case_name = match case {
        Case::Empty => "empty",
        Case::Loaded => "loaded",
    };
    let out = a.out.unwrap_or_else(|| PathBuf::from(format!("target/modal/c70e_{case_name}.json")));
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    b.file.write(&out).with_context(|| format!("writing {}", out.display()))?;
    progress(&format!("wrote {}", out.display()));

    let f = &b.file;
    let rb = &b.rigid_body;
    let elastic: Vec<f64> = f.modes[b.n_rigid..b.n_rigid + b.n_elastic].iter().map(|m| m.frequency_hz).collect();
    if a.json {
        let v = serde_json::json!({
            "case": case_name,
            "cargo_mass_kg": opts.cargo.mass,
            "body_mass_kg": rb.mass - opts.cargo.mass,
            "total_mass_kg": rb.mass,
            "center_of_gravity_m": rb.center_of_gravity,
            "inertia_about_cg_kgm2": rb.inertia_about_cg,
            "nodes": b.frame.model.nodes.len(),
            "dof": b.k.nrows(),
            "modes": { "rigid": b.n_rigid, "elastic": b.n_elastic, "attachment": b.n_attachment, "total": f.n_modes() },
            "max_frequency_hz": opts.max_frequency_hz,
            "named_modes": b.named.iter().map(|n| serde_json::json!({
                "shape": n.shape, "mode": n.mode, "frequency_hz": n.frequency_hz, "mac": n.mac })).collect::<Vec<_>>(),
            "elastic_frequencies_hz": elastic,
            "file": out.display().to_string(),
            "sha256": f.provenance.sha256,
            "timings_s": b.timings.iter().map(|(k, v)| (k.to_string(), serde_json::json!(v))).collect::<serde_json::Map<_, _>>(),
        });
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        println!(
            "C70E car body, {case_name}: {:.0} kg total ({:.0} kg cargo), CG at ({:.3}, {:.3}, {:.3}) m",
            rb.mass, opts.cargo.mass, rb.center_of_gravity[0], rb.center_of_gravity[1], rb.center_of_gravity[2]
        );
        println!(
            "frame: {} nodes, {} DOF; modes: {} rigid + {} elastic (≤ {} Hz) + {} attachment = {}",
            b.frame.model.nodes.len(),
            b.k.nrows(),
            b.n_rigid,
            b.n_elastic,
            opts.max_frequency_hz,
            b.n_attachment,
            f.n_modes()
        );
        println!("{:<26} {:>5} {:>10} {:>6}", "global mode", "mode", "f [Hz]", "MAC");
        for n in &b.named {
            println!("{:<26} {:>5} {:>10.3} {:>6.3}", n.shape.label(), n.mode, n.frequency_hz, n.mac);
        }
        println!("{:>5} {:>10} {:>8}  label", "mode", "f [Hz]", "damping");
        for (i, m) in f.modes.iter().enumerate().skip(b.n_rigid).take_while(|(_, m)| m.frequency_hz <= 40.0) {
            println!(
                "{:>5} {:>10.3} {:>8.3}  {}",
                i,
                m.frequency_hz,
                m.damping_ratio,
                m.label.as_deref().unwrap_or("")
            );
        }
        println!("modal file: {} (sha256 {})", out.display(), f.provenance.sha256);
    }
    Ok(ExitCode::SUCCESS)
}
