//! Reduction study (development aid behind the table in docs/carbody.md, "Reduction check"): worst gauge error
//! of several bases against the full model's direct frequency response, for loads outside the bases' static
//! span. `cargo run --release -p carbody --example reduction_study [variant …]`.
use carbody::reduction_check::{
    cargo_load, direct_response, modal_response, nodal_load, relative_errors, span_residual,
};
use carbody::stress::gauge_functional;
use carbody::{build_modal, BuildOptions, CargoCorrections, Case};
use faer::Mat;

const ETA: f64 = 0.02;
const FREQS: [f64; 3] = [5.0, 10.0, 20.0];

fn variant(name: &str) -> Option<BuildOptions> {
    let mut o = BuildOptions::for_case(Case::Loaded);
    let mut parts = name.split(':');
    let kind = parts.next()?;
    let hz: f64 = parts.next().and_then(|s| s.parse().ok()).unwrap_or(200.0);
    o.max_frequency_hz = hz;
    o.cargo_corrections = match kind {
        "points" => CargoCorrections::Points { dofs: vec![1, 2], skip: vec![] },
        "points-skipmid" => CargoCorrections::Points { dofs: vec![1, 2], skip: vec![12] },
        k if k.starts_with("skip=") => CargoCorrections::Points {
            dofs: vec![1, 2],
            skip: k[5..].split(',').map(|v| v.parse().ok()).collect::<Option<Vec<usize>>>()?,
        },
        "points-skip3" => CargoCorrections::Points { dofs: vec![1, 2], skip: vec![11, 12, 13] },
        "points-skipodd" => {
            CargoCorrections::Points { dofs: vec![1, 2], skip: (0..25).filter(|i| i % 2 == 1).collect() }
        }
        "points-skipeven" => {
            CargoCorrections::Points { dofs: vec![1, 2], skip: (0..25).filter(|i| i % 2 == 0).collect() }
        }
        "none" => CargoCorrections::None,
        k if k.starts_with("patterns") => {
            CargoCorrections::Patterns { dofs: vec![1, 2], max_order: k["patterns".len()..].parse().ok()? }
        }
        k if k.starts_with("patfull") => {
            CargoCorrections::Patterns { dofs: vec![0, 1, 2, 3, 4, 5], max_order: k["patfull".len()..].parse().ok()? }
        }
        _ => return None,
    };
    Some(o)
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let names: Vec<String> = if args.is_empty() {
        ["points", "points-skipmid", "none", "patterns8", "none:500"].map(String::from).to_vec()
    } else {
        args
    };
    let base = build_modal(&BuildOptions::for_case(Case::Loaded), &mut |_| {}).expect("build");
    let fr = &base.frame;
    let mid = fr.stations.iter().position(|x| x.abs() < 1e-9).unwrap();
    let quarter = (0..fr.stations.len())
        .min_by(|&a, &b| (fr.stations[a] + 2.3).abs().total_cmp(&(fr.stations[b] + 2.3).abs()))
        .unwrap();
    let fl = &fr.floor_nodes;
    let mut loads = Vec::new();
    let xs = &fr.stations;
    for d in [2, 1] {
        loads.push(cargo_load(fr, 0.0, d).unwrap());
        loads.push(cargo_load(fr, 0.5 * (xs[mid] + xs[mid + 1]), d).unwrap());
        loads.push(cargo_load(fr, xs[quarter], d).unwrap());
        loads.push(cargo_load(fr, 0.5 * (xs[quarter] + xs[quarter + 1]), d).unwrap());
        if std::env::var_os("NODES").is_some() {
            loads.push(nodal_load(fr, fl[mid][2], d, "centre sill"));
            loads.push(nodal_load(fr, fl[mid][3], d, "stringer"));
            loads.push(nodal_load(fr, fl[mid][4], d, "side sill"));
        }
        loads.push(cargo_load(fr, xs[mid + 3], d).unwrap());
        loads.push(cargo_load(fr, 0.5 * (xs[mid] + xs[mid - 1]), d).unwrap());
        loads.push(cargo_load(fr, 0.5 * (xs[mid + 3] + xs[mid + 2]), d).unwrap());
        loads.push(cargo_load(fr, 0.5 * (xs[mid - 3] + xs[mid - 2]), d).unwrap());
    }
    let gauges: Vec<Vec<f64>> = fr
        .gauges
        .iter()
        .map(|g| gauge_functional(&fr.model, g).unwrap())
        .map(|c| (0..c.nrows()).map(|i| c[i]).collect())
        .collect();
    let t = std::time::Instant::now();
    let full = direct_response(base.k.as_ref(), base.m.as_ref(), &gauges, &loads, &FREQS, ETA);
    eprintln!("direct response: {:.1} s", t.elapsed().as_secs_f64());
    let names_g: Vec<&str> = fr.gauges.iter().map(|g| g.name.as_str()).collect();
    for name in &names {
        let Some(o) = variant(name) else {
            eprintln!("unknown variant {name}");
            continue;
        };
        let t = std::time::Instant::now();
        let b = build_modal(&o, &mut |_| {}).expect("build");
        let secs = t.elapsed().as_secs_f64();
        let red = modal_response(&b.file, b.basis.as_ref(), &loads, &FREQS, ETA);
        let err = relative_errors(&full, &red);
        let mr = &b.m * &b.basis.subcols(0, 6);
        let span = Mat::from_fn(b.static_loads.nrows(), b.static_loads.ncols() + 6, |i, j| {
            if j < 6 {
                mr[(i, j)]
            } else {
                b.static_loads[(i, j - 6)]
            }
        });
        println!(
            "== {name}: {} modes ({} elastic, {} attachment), build {secs:.1} s",
            b.file.n_modes(),
            b.n_elastic,
            b.n_attachment
        );
        for (li, l) in loads.iter().enumerate() {
            let largest = full[li].iter().flatten().map(|z| z.norm()).fold(0.0, f64::max);
            let per_gauge: Vec<String> = (0..names_g.len())
                .map(|g| {
                    let mag = full[li].iter().map(|r| r[g].norm()).fold(0.0, f64::max);
                    if mag <= 1e-9 * largest {
                        format!("{} (0)", names_g[g])
                    } else {
                        format!(
                            "{} {:.2}% ({:.1e})",
                            names_g[g],
                            100.0 * err[li].iter().map(|r| r[g]).fold(0.0, f64::max),
                            mag
                        )
                    }
                })
                .collect();
            println!(
                "  {:<40} span res {:.3}  {}",
                l.name,
                span_residual(span.as_ref(), &l.force),
                per_gauge.join("  ")
            );
            if std::env::var_os("DETAIL").is_some() {
                for (fi, hz) in FREQS.iter().enumerate() {
                    let row: Vec<String> = (0..names_g.len())
                        .map(|g| {
                            format!("{} {:.1e}/{:.2}%", names_g[g], full[li][fi][g].norm(), 100.0 * err[li][fi][g])
                        })
                        .collect();
                    println!("      {hz:>4} Hz  {}", row.join("  "));
                }
            }
        }
    }
}
