//! Element checks against closed-form results: free-free Euler–Bernoulli bending frequencies, exact
//! rigid-body mass, and the stress recovery sign convention under an imposed curvature.
use carbody::assemble::assemble;
use carbody::beam::{stress_row, Material, Section};
use carbody::eigen::{rigid_body_properties, solve_generalized};
use carbody::model::{Beam, FeModel, Member};

const STEEL: Material = Material::STEEL;
// Deliberately different vertical and lateral stiffness so the two bending families separate.
const SEC: Section = Section { area: 1.6e-2, i_y: 2.6e-4, i_z: 1.1e-4, j: 3.0e-4, depth: 0.31, width: 0.35 };

/// A straight beam from (−L/2, 0.3, 0.2) to (L/2, 0.3, 0.2) — off-origin so the transform and the rigid
/// body properties are exercised — in `n` elements.
fn straight_beam(len: f64, n: usize) -> FeModel {
    let mut m = FeModel::default();
    for i in 0..=n {
        m.add_node([-0.5 * len + len * i as f64 / n as f64, 0.3, 0.2]);
    }
    for i in 0..n {
        m.beams.push(Beam { n1: i, n2: i + 1, material: STEEL, section: SEC, member: Member::Generic });
    }
    m
}

/// Which translational direction dominates a mode (share of Σ u² over the nodes).
fn dominant_direction(phi: &[f64]) -> (usize, f64) {
    let mut s = [0.0; 6];
    for (i, v) in phi.iter().enumerate() {
        s[i % 6] += v * v;
    }
    let tot: f64 = s[..3].iter().sum::<f64>() + 1e-300;
    let (d, v) = s[..3].iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1)).unwrap();
    (d, v / tot)
}

#[test]
fn free_free_bending_matches_euler_bernoulli_within_half_percent() {
    let len = 13.2;
    let model = straight_beam(len, 48);
    let (k, m) = assemble(&model).unwrap();
    let sol = solve_generalized(k.as_ref(), m.as_ref()).unwrap();
    let n = k.nrows();
    let beta_l = [4.730_040_7, 7.853_204_6, 10.995_607_8];
    let mu = STEEL.rho * SEC.area;
    for (dir, i_bend, name) in [(2usize, SEC.i_y, "vertical (x–z)"), (1, SEC.i_z, "lateral (x–y)")] {
        // Elastic modes dominated by displacement along `dir`.
        let mut found = Vec::new();
        for j in 6..n {
            let col: Vec<f64> = (0..n).map(|i| sol.phi[(i, j)]).collect();
            let (d, share) = dominant_direction(&col);
            if d == dir && share > 0.95 {
                found.push(sol.frequency_hz(j));
            }
            if found.len() == 3 {
                break;
            }
        }
        assert_eq!(found.len(), 3, "{name}: fewer than three bending modes found");
        for (i, bl) in beta_l.iter().enumerate() {
            let exact = bl * bl / (2.0 * std::f64::consts::PI * len * len) * (STEEL.e * i_bend / mu).sqrt();
            let err = (found[i] - exact).abs() / exact;
            println!("{name} mode {}: FE {:.4} Hz, analytic {:.4} Hz, error {:.2e}", i + 1, found[i], exact, err);
            assert!(err < 5e-3, "{name} mode {}: {} Hz vs analytic {} Hz", i + 1, found[i], exact);
        }
    }
    // Six rigid modes, the seventh clearly elastic.
    for j in 0..6 {
        assert!(sol.frequency_hz(j) < 0.01, "rigid mode {j}: {} Hz", sol.frequency_hz(j));
    }
    assert!(sol.frequency_hz(6) > 1.0);
}

#[test]
fn consistent_mass_gives_exact_rigid_body_properties() {
    let len = 6.0;
    let model = straight_beam(len, 7);
    let (_, m) = assemble(&model).unwrap();
    let rb = rigid_body_properties(m.as_ref(), &model.nodes);
    let mass = STEEL.rho * SEC.area * len;
    assert!((rb.mass - mass).abs() < 1e-9 * mass);
    for (a, b) in rb.center_of_gravity.iter().zip([0.0, 0.3, 0.2]) {
        assert!((a - b).abs() < 1e-12);
    }
    // Slender-rod inertia about the transverse axes through the CG: m L²/12 (+ the rotary terms ρ I L);
    // about the axis: ρ (I_y + I_z) L.
    let i_x = STEEL.rho * (SEC.i_y + SEC.i_z) * len;
    assert!((rb.inertia_about_cg[0][0] - i_x).abs() < 1e-9 * i_x);
    let i_t = mass * len * len / 12.0;
    // The consistent (Hermite) mass has no rotary inertia of the section, so exactly m L²/12.
    assert!((rb.inertia_about_cg[1][1] - i_t).abs() < 1e-9 * i_t, "{} vs {}", rb.inertia_about_cg[1][1], i_t);
    assert!((rb.inertia_about_cg[2][2] - i_t).abs() < 1e-9 * i_t);
}

#[test]
fn stress_recovery_under_imposed_curvature_and_stretch() {
    // u = ε0 x, w = c x²/2 (sagging when c > 0 ⇒ bottom fibre in tension), v = d x²/2.
    let (p1, p2) = ([1.0, 0.5, 0.0], [1.6, 0.5, 0.0]);
    let (eps0, c, d) = (2e-4, 3e-4, -1e-4);
    let field = |x: f64| -> [f64; 6] { [eps0 * x, 0.5 * d * x * x, 0.5 * c * x * x, 0.0, -c * x, d * x] };
    let mut u = [0.0; 12];
    u[..6].copy_from_slice(&field(p1[0]));
    u[6..].copy_from_slice(&field(p2[0]));
    for xi in [0.0, 0.3, 1.0] {
        for (y, z) in [(0.0, -0.155), (0.175, -0.155), (-0.175, 0.155)] {
            let r = stress_row(&STEEL, &SEC, p1, p2, xi, y, z).unwrap();
            let sigma: f64 = r.iter().zip(&u).map(|(a, b)| a * b).sum();
            // ε = ε0 − z w'' − y v''.
            let exact = STEEL.e * (eps0 - z * c - y * d);
            assert!((sigma - exact).abs() < 1e-9 * exact.abs().max(1.0), "ξ={xi} y={y} z={z}: {sigma} vs {exact}");
        }
    }
}
