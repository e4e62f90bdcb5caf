//! Reduction check: a harmonic load on the cargo mass element at mid-length (not an attachment point) at
//! 5, 10 and 20 Hz, vertical and lateral. Gauge stresses from the reduced modal model (the modal file's modes and stress
//! coefficients) must be within 5 % of the full frame model's direct frequency response. Both use the same
//! hysteretic damping η (K → (1 + iη) K), so the only difference is the modal truncation.
mod common;
use carbody::model::MassKind;
use carbody::stress::gauge_functional;
use carbody::{build_modal, BuildOptions, Case, ModalBuild};
use common::loaded;
use faer::linalg::solvers::Solve;
use faer::{c64, Mat};

const ETA: f64 = 0.02;

/// Worst relative gauge error (vertical, lateral) of `b`'s modal file against the direct solution of its
/// frame model. Lateral skips SZ02: it sits on the centre line, the neutral axis of lateral bending, where a
/// load on the centre line gives zero stress by symmetry — asserted instead to stay at round-off in both.
fn worst_errors(b: &ModalBuild) -> (f64, f64) {
    let model = &b.frame.model;
    let n = model.ndof();
    // The cargo element at x = 0 and its link rows: a force F on it loads the floor with Tᵀ F.
    let cargo = model.linked.iter().find(|l| l.kind == MassKind::Cargo && l.center[0].abs() < 1e-9).expect("cargo at mid-length");
    let attachment: Vec<usize> = b.frame.points.iter().filter(|p| !p.load_directions.is_empty()).map(|p| p.node).collect();
    for row in cargo.translation.iter() {
        assert!(row.iter().all(|(d, _)| !attachment.contains(&(d / 6))), "load point must not be a contact point");
    }
    let mut worst = [0.0f64; 2];
    let gauges: Vec<_> = b.frame.gauges.iter().map(|g| (g.name.clone(), gauge_functional(model, g).unwrap())).collect();
    for (dir, label) in [(2usize, "vertical"), (1, "lateral")] {
        let mut f = vec![0.0; n];
        for &(d, c) in &cargo.translation[dir] {
            f[d] += c;
        }
        let modal_force: Vec<f64> = (0..b.basis.ncols()).map(|j| (0..n).map(|i| b.basis[(i, j)] * f[i]).sum()).collect();
        for hz in [5.0, 10.0, 20.0] {
            let w2 = (2.0 * std::f64::consts::PI * hz).powi(2);
            // Full model.
            let a = Mat::<c64>::from_fn(n, n, |i, j| c64::new(b.k[(i, j)] - w2 * b.m[(i, j)], ETA * b.k[(i, j)]));
            let rhs = Mat::<c64>::from_fn(n, 1, |i, _| c64::new(f[i], 0.0));
            let u = a.partial_piv_lu().solve(&rhs);
            // Reduced model from the file's content.
            let file = &b.file;
            let q: Vec<c64> = (0..file.n_modes())
                .map(|j| {
                    let l = (2.0 * std::f64::consts::PI * file.modes[j].frequency_hz).powi(2);
                    c64::new(modal_force[j], 0.0) / c64::new(l - w2, ETA * l)
                })
                .collect();
            let full: Vec<c64> = gauges.iter().map(|(_, s)| (0..n).fold(c64::new(0.0, 0.0), |acc, i| acc + u[(i, 0)] * s[i])).collect();
            let reduced: Vec<c64> = file.gauges.iter().map(|g| g.stress_coefficients.iter().zip(&q).fold(c64::new(0.0, 0.0), |acc, (s, q)| acc + q * *s)).collect();
            let largest = full.iter().map(|z| z.norm()).fold(0.0, f64::max);
            for (k, (name, _)) in gauges.iter().enumerate() {
                let err = (reduced[k] - full[k]).norm() / full[k].norm();
                println!("{label} {hz:>4} Hz {name:<6} full {:10.4e} Pa/N  reduced {:10.4e} Pa/N  error {:6.3} %", full[k].norm(), reduced[k].norm(), 100.0 * err);
                if dir == 1 && name == "SZ02" {
                    assert!(full[k].norm() <= 1e-9 * largest && reduced[k].norm() <= 1e-9 * largest, "SZ02 under a lateral load on the centre line: {} / {} Pa/N", full[k].norm(), reduced[k].norm());
                    continue;
                }
                let w = &mut worst[if dir == 2 { 0 } else { 1 }];
                *w = w.max(err);
            }
        }
    }
    println!("{} modes ({} attachment); worst vertical gauge error {:.3} %, lateral {:.3} %", b.file.n_modes(), b.n_attachment, 100.0 * worst[0], 100.0 * worst[1]);
    (worst[0], worst[1])
}

#[test]
fn reduced_gauge_stresses_match_full_direct_frequency_response() {
    let (vertical, lateral) = worst_errors(loaded());
    assert!(vertical <= 0.05, "worst vertical gauge error {:.2} %", 100.0 * vertical);
    assert!(lateral <= 0.05, "worst lateral gauge error {:.2} %", 100.0 * lateral);
}

/// The check sees truncation: without the cargo interface corrections the same 200 Hz basis misses the
/// lateral response (measured 19.1 % at SH1, 5 Hz; the crossbeams' response to the cargo's roll couple lives
/// in modes of 200–500 Hz), while the vertical one stays within 5 %.
#[test]
fn without_cargo_interface_corrections_the_lateral_check_fails() {
    let mut opts = BuildOptions::for_case(Case::Loaded);
    opts.cargo_residual_dofs.clear();
    let b = build_modal(&opts, &mut |_| {}).expect("build without cargo corrections");
    let (vertical, lateral) = worst_errors(&b);
    assert!(vertical <= 0.05, "vertical {:.2} %", 100.0 * vertical);
    assert!(lateral > 0.10, "lateral {:.2} %: expected the truncation to show", 100.0 * lateral);
}
