//! Shared builds: the default frame, empty and loaded, built once per test binary.
#![allow(dead_code)]
use carbody::{build_modal, BuildOptions, Case, ModalBuild};
use std::sync::OnceLock;

pub fn loaded() -> &'static ModalBuild {
    static B: OnceLock<ModalBuild> = OnceLock::new();
    B.get_or_init(|| build_modal(&BuildOptions::for_case(Case::Loaded), &mut |_| {}).expect("loaded build"))
}

pub fn empty() -> &'static ModalBuild {
    static B: OnceLock<ModalBuild> = OnceLock::new();
    B.get_or_init(|| build_modal(&BuildOptions::for_case(Case::Empty), &mut |_| {}).expect("empty build"))
}

pub fn print_table(name: &str, b: &ModalBuild) {
    println!(
        "{name}: {} nodes, {} DOF, {} modes ({} elastic, {} attachment); timings {:?}",
        b.frame.model.nodes.len(),
        b.k.nrows(),
        b.file.n_modes(),
        b.n_elastic,
        b.n_attachment,
        b.timings
    );
    for nm in &b.named {
        println!("  {:<24} mode {:>3}  {:8.3} Hz  MAC {:.3}", nm.shape.label(), nm.mode, nm.frequency_hz, nm.mac);
    }
    let freqs: Vec<String> =
        (6..(6 + b.n_elastic).min(36)).map(|i| format!("{:.2}", b.file.modes[i].frequency_hz)).collect();
    println!("  elastic: {}", freqs.join(" "));
}
