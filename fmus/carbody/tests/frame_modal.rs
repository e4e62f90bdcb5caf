//! The default C70E frame: eigen solution quality, rigid modes, mass bookkeeping, calibrated mass and the
//! plausible frequency windows (docs/carbody.md, "Frequencies").
mod common;
use carbody::classify::GlobalShape;
use carbody::eigen::relative_residual;
use carbody::model::MassKind;
use carbody::ModalBuild;
use common::{empty, loaded, print_table};
use faer::Mat;

fn named(b: &ModalBuild, s: GlobalShape) -> f64 {
    b.named.iter().find(|n| n.shape == s).unwrap().frequency_hz
}

#[test]
fn frame_has_every_member_and_fine_stations() {
    use carbody::model::Member::*;
    let b = loaded();
    for member in [
        CenterSill,
        SideSill,
        FloorStringer,
        BodyBolster,
        LargeCrossbeam,
        SmallCrossbeam,
        EndSill,
        Pillar,
        CornerPost,
        TopChord,
        EndPost,
        EndBelt,
        EndTopChord,
    ] {
        assert!(b.frame.model.beams.iter().any(|e| e.member == member), "{member:?} missing");
    }
    let xs = &b.frame.stations;
    assert!(xs.windows(2).all(|w| w[1] - w[0] <= 0.65 + 1e-12 && w[1] > w[0]));
    assert!(xs.iter().any(|x| (x - 4.605).abs() < 1e-12) && xs.iter().any(|x| (x + 4.605).abs() < 1e-12));
    assert!(b.frame.model.bars.iter().any(|x| x.kind == carbody::model::BarKind::ShearDiagonal));
}

#[test]
fn eigen_residuals_and_mass_orthonormality() {
    for (name, b) in [("empty", empty()), ("loaded", loaded())] {
        print_table(name, b);
        let n = b.k.nrows();
        let nr = b.n_refined;
        assert!(nr >= 6 + b.n_elastic, "{name}: refined block ({nr}) must cover the kept modes");
        let phi = b.full.phi.subcols(0, nr);
        let lam = Mat::from_fn(nr, nr, |i, j| if i == j { b.full.lambda[i] } else { 0.0 });
        let r = &b.k * phi - &b.m * phi * &lam;
        let knorm = b.k.norm_l2();
        let mut worst: f64 = 0.0;
        for j in 6..nr {
            let rel = r.col(j).norm_l2() / (knorm * phi.col(j).norm_l2());
            worst = worst.max(rel);
        }
        println!("{name}: worst residual ‖Kφ − λMφ‖/(‖K‖‖φ‖) over the {} refined elastic modes = {worst:.2e}", nr - 6);
        assert!(worst <= 1e-10, "{name}: residual {worst:e}");
        let one = relative_residual(b.k.as_ref(), b.m.as_ref(), phi.col(6).as_mat(), b.full.lambda[6]);
        assert!(one <= 1e-10);
        let g = phi.transpose() * (&b.m * phi);
        let dev = (0..nr)
            .flat_map(|i| (0..nr).map(move |j| (i, j)))
            .map(|(i, j)| (g[(i, j)] - if i == j { 1.0 } else { 0.0 }).abs())
            .fold(0.0, f64::max);
        println!("{name}: max |ΦᵀMΦ − I| over the refined modes = {dev:.2e} ({n} DOF)");
        assert!(dev <= 1e-10, "{name}: ΦᵀMΦ deviates by {dev:e}");
        // The reduced basis written to the modal file is M-orthonormal too.
        let nb = b.basis.ncols();
        let gb = b.basis.transpose() * (&b.m * &b.basis);
        let devb = (0..nb)
            .flat_map(|i| (0..nb).map(move |j| (i, j)))
            .map(|(i, j)| (gb[(i, j)] - if i == j { 1.0 } else { 0.0 }).abs())
            .fold(0.0, f64::max);
        println!("{name}: max |ΨᵀMΨ − I| (reduced basis, {nb} modes) = {devb:.2e}");
        assert!(devb <= 1e-10);
    }
}

#[test]
fn six_rigid_modes() {
    for (name, b) in [("empty", empty()), ("loaded", loaded())] {
        let f: Vec<f64> = (0..8).map(|i| b.full.frequency_hz(i)).collect();
        println!("{name}: lowest frequencies {f:?}");
        for (i, fi) in f.iter().enumerate().take(6) {
            assert!(*fi < 0.01, "{name}: rigid mode {i} at {fi} Hz");
            assert!(b.full.lambda[i].abs() < (2.0 * std::f64::consts::PI * 0.01f64).powi(2));
        }
        assert!(f[6] > 1.0, "{name}: seventh mode {} Hz is not elastic", f[6]);
    }
}

#[test]
fn mass_and_cg_equal_sums_of_element_masses() {
    for (name, b) in [("empty", empty()), ("loaded", loaded())] {
        let sum = b.frame.model.mass_sum();
        let rb = &b.rigid_body;
        println!(
            "{name}: M gives {:.3} kg at {:?}; elements sum {:.3} kg at {:?}",
            rb.mass, rb.center_of_gravity, sum.mass, sum.center_of_gravity
        );
        assert!((rb.mass - sum.mass).abs() <= 1e-9 * sum.mass);
        for k in 0..3 {
            assert!((rb.center_of_gravity[k] - sum.center_of_gravity[k]).abs() <= 1e-9, "{name}: CG[{k}]");
        }
        // The three translational rigid masses agree with each other.
        let r = carbody::eigen::rigid_body_vectors(&b.frame.model.nodes);
        let mr = r.transpose() * (&b.m * &r);
        for k in 0..3 {
            assert!((mr[(k, k)] - sum.mass).abs() <= 1e-9 * sum.mass);
        }
    }
}

#[test]
fn body_mass_is_calibrated_to_14_8_t_and_cargo_to_70_t() {
    let e = empty();
    assert!((e.rigid_body.mass - 14_800.0).abs() < 1e-6 * 14_800.0, "empty body {} kg", e.rigid_body.mass);
    assert!(e.frame.steel_mass > 0.6 * 14_800.0, "structural steel {} kg implausibly low", e.frame.steel_mass);
    let l = loaded();
    assert!((l.frame.model.mass_of(MassKind::Cargo) - 70_000.0).abs() < 1e-6 * 70_000.0);
    assert!((l.rigid_body.mass - 84_800.0).abs() < 1e-6 * 84_800.0);
    // Cargo centre of gravity 1 m above the floor raises the loaded CG well above the empty one.
    assert!(l.rigid_body.center_of_gravity[2] > e.rigid_body.center_of_gravity[2] + 0.3);
    println!(
        "steel {:.0} kg, non-structural {:.0} kg; CG empty {:?}, loaded {:?}",
        e.frame.steel_mass, e.frame.non_structural_mass, e.rigid_body.center_of_gravity, l.rigid_body.center_of_gravity
    );
}

#[test]
fn frequencies_in_plausible_windows() {
    let (e, l) = (empty(), loaded());
    print_table("empty", e);
    print_table("loaded", l);
    let lt = named(l, GlobalShape::FirstTorsion);
    let lv = named(l, GlobalShape::FirstVerticalBending);
    let ev = named(e, GlobalShape::FirstVerticalBending);
    assert!((2.0..=5.0).contains(&lt), "loaded first torsion {lt} Hz");
    assert!((7.0..=16.0).contains(&lv), "loaded first vertical bending {lv} Hz");
    assert!((12.0..=25.0).contains(&ev), "empty first vertical bending {ev} Hz");
    // The identification must be unambiguous enough to mean something.
    for b in [e, l] {
        for nm in &b.named {
            assert!(nm.mac > 0.3, "{:?} identified with MAC {}", nm.shape, nm.mac);
        }
    }
    // Cargo lowers every global frequency.
    for s in GlobalShape::ALL {
        assert!(named(l, s) < named(e, s), "{s:?}: loaded {} ≥ empty {}", named(l, s), named(e, s));
    }
}
