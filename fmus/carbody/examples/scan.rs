//! Calibration scan: named global frequencies of the default frame and of variants (development aid).
use carbody::{build_modal, BuildOptions, Case};
fn main() {
    let variants: Vec<(&str, Box<dyn Fn(&mut BuildOptions)>)> = vec![("default", Box::new(|_| {}))];
    for (name, f) in &variants {
        for case in [Case::Empty, Case::Loaded] {
            let mut o = BuildOptions::for_case(case);
            f(&mut o);
            let b = build_modal(&o, &mut |_| {}).unwrap();
            let s: Vec<String> = b
                .named
                .iter()
                .map(|n| format!("{} {:.2} Hz (MAC {:.2}, mode {})", n.shape.label(), n.frequency_hz, n.mac, n.mode))
                .collect();
            let el: Vec<String> =
                (6..(6 + b.n_elastic).min(16)).map(|i| format!("{:.1}", b.file.modes[i].frequency_hz)).collect();
            println!("{name:<22} {case:?}: {} | {}", s.join("; "), el.join(" "));
        }
    }
}
