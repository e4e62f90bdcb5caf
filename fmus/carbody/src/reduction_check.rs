//! Reduction check: gauge stresses of the reduced modal model under a harmonic load against the
//! full frame model's direct frequency-response solution, (K (1 + iη) − ω² M) u = f, solved densely. Both
//! sides use the same hysteretic damping η, so their difference is the modal truncation alone.
//!
//! The loads are nodal load vectors; [`cargo_load`] maps a force on a cargo element's centre of gravity to the
//! floor through its link (Tᵀ e_d), [`nodal_load`] is a point force on one node. [`span_residual`] says how far
//! a load lies outside the static span of the loads a basis was built from, so a check can show that its
//! load is not one of the basis' own correction loads.
use crate::frame::Frame;
use crate::modal_file::ModalFile;
use crate::model::MassKind;
use faer::linalg::solvers::Solve;
use faer::{c64, Mat, MatRef};

/// A named nodal load vector (N per unit amplitude, length = the model's DOF count).
#[derive(Clone, Debug)]
pub struct HarmonicLoad {
    pub name: String,
    pub force: Vec<f64>,
}

/// The cargo elements, ordered along x (one per station).
pub fn cargo_elements(frame: &Frame) -> Vec<&crate::model::LinkedMass> {
    let mut c: Vec<_> = frame.model.linked.iter().filter(|l| l.kind == MassKind::Cargo).collect();
    c.sort_by(|a, b| a.center[0].total_cmp(&b.center[0]));
    c
}

/// A unit force along `d` (0 = x, 1 = y, 2 = z) on the cargo at `x` on the centre line: on the element there,
/// or between two elements shared between them in linear proportion (a load on the bulk between two element
/// centres), mapped to the floor through the elements' links. `None` without cargo or outside its length.
pub fn cargo_load(frame: &Frame, x: f64, d: usize) -> Option<HarmonicLoad> {
    let els = cargo_elements(frame);
    let i = els.windows(2).position(|w| w[0].center[0] <= x + 1e-9 && x <= w[1].center[0] + 1e-9)?;
    let (a, b) = (els[i], els[i + 1]);
    let t = ((x - a.center[0]) / (b.center[0] - a.center[0])).clamp(0.0, 1.0);
    let mut force = vec![0.0; frame.model.ndof()];
    for (el, w) in [(a, 1.0 - t), (b, t)] {
        if w.abs() < 1e-12 {
            continue;
        }
        for &(dof, c) in &el.translation[d] {
            force[dof] += w * c;
        }
    }
    let at = if t < 1e-12 || t > 1.0 - 1e-12 { "element" } else { "between elements" };
    Some(HarmonicLoad { name: format!("cargo x={x:+.3} ({at}) {}", ["x", "y", "z"][d]), force })
}

/// A unit point force along `d` on node `node`.
pub fn nodal_load(frame: &Frame, node: usize, d: usize, label: &str) -> HarmonicLoad {
    let mut force = vec![0.0; frame.model.ndof()];
    force[6 * node + d] = 1.0;
    let p = frame.model.nodes[node];
    HarmonicLoad { name: format!("{label} ({:+.3}, {:+.3}, {:+.3}) {}", p[0], p[1], p[2], ["x", "y", "z"][d]), force }
}

/// Gauge stresses, Pa per N: `[load][frequency][gauge]`.
pub type Response = Vec<Vec<Vec<c64>>>;

/// Direct solution of the full model, one dense complex LU per frequency shared by all loads. `gauges`: the
/// stress functionals s (σ = sᵀ u) in the order of the result.
pub fn direct_response(
    k: MatRef<'_, f64>,
    m: MatRef<'_, f64>,
    gauges: &[Vec<f64>],
    loads: &[HarmonicLoad],
    freqs_hz: &[f64],
    eta: f64,
) -> Response {
    let n = k.nrows();
    let rhs = Mat::<c64>::from_fn(n, loads.len(), |i, j| c64::new(loads[j].force[i], 0.0));
    let mut out = vec![vec![Vec::new(); freqs_hz.len()]; loads.len()];
    for (fi, &hz) in freqs_hz.iter().enumerate() {
        let w2 = (2.0 * std::f64::consts::PI * hz).powi(2);
        let a = Mat::<c64>::from_fn(n, n, |i, j| c64::new(k[(i, j)] - w2 * m[(i, j)], eta * k[(i, j)]));
        let u = a.partial_piv_lu().solve(&rhs);
        for (li, row) in out.iter_mut().enumerate() {
            row[fi] =
                gauges.iter().map(|s| (0..n).fold(c64::new(0.0, 0.0), |acc, i| acc + u[(i, li)] * s[i])).collect();
        }
    }
    out
}

/// The reduced model's response from the modal file's frequencies and stress coefficients; `basis` (DOF ×
/// modes, the file's mode order) gives the modal forces φᵀ f. Gauges in the file's order.
pub fn modal_response(
    file: &ModalFile,
    basis: MatRef<'_, f64>,
    loads: &[HarmonicLoad],
    freqs_hz: &[f64],
    eta: f64,
) -> Response {
    let n = basis.nrows();
    let two_pi = 2.0 * std::f64::consts::PI;
    loads
        .iter()
        .map(|l| {
            let fm: Vec<f64> = (0..basis.ncols()).map(|j| (0..n).map(|i| basis[(i, j)] * l.force[i]).sum()).collect();
            freqs_hz
                .iter()
                .map(|&hz| {
                    let w2 = (two_pi * hz).powi(2);
                    let q: Vec<c64> = file
                        .modes
                        .iter()
                        .zip(&fm)
                        .map(|(md, &f)| {
                            let lam = (two_pi * md.frequency_hz).powi(2);
                            c64::new(f, 0.0) / c64::new(lam - w2, eta * lam)
                        })
                        .collect();
                    file.gauges
                        .iter()
                        .map(|g| {
                            g.stress_coefficients.iter().zip(&q).fold(c64::new(0.0, 0.0), |acc, (s, q)| acc + q * *s)
                        })
                        .collect()
                })
                .collect()
        })
        .collect()
}

/// ‖f − P f‖ / ‖f‖ with P the least-squares projector onto the columns of `span` (the loads a basis' static
/// corrections were built from, with M R for the rigid body's inertia relief): 0 if the basis holds the static
/// response to `f` exactly, 1 if `f` is orthogonal to all of them.
pub fn span_residual(span: MatRef<'_, f64>, f: &[f64]) -> f64 {
    let n = span.nrows();
    let fm = Mat::<f64>::from_fn(n, 1, |i, _| f[i]);
    let norm = fm.norm_l2();
    if span.ncols() == 0 || norm == 0.0 {
        return 1.0;
    }
    // Orthonormal basis of the span from the eigenvectors of its Gram matrix (drops dependent columns).
    let scale: Vec<f64> = (0..span.ncols()).map(|j| span.col(j).norm_l2().max(f64::MIN_POSITIVE)).collect();
    let s = Mat::<f64>::from_fn(n, span.ncols(), |i, j| span[(i, j)] / scale[j]);
    let gram = s.transpose() * &s;
    let gram = Mat::from_fn(gram.nrows(), gram.ncols(), |i, j| 0.5 * (gram[(i, j)] + gram[(j, i)]));
    let Ok(evd) = gram.self_adjoint_eigen(faer::Side::Lower) else { return f64::NAN };
    let d = evd.S().column_vector();
    let dmax = (0..d.nrows()).map(|i| d[i]).fold(0.0, f64::max);
    let keep: Vec<usize> = (0..d.nrows()).filter(|&i| d[i] > 1e-12 * dmax).collect();
    let q = &s * Mat::from_fn(s.ncols(), keep.len(), |i, j| evd.U()[(i, keep[j])] / d[keep[j]].sqrt());
    let r = &fm - &q * (q.transpose() * &fm);
    r.norm_l2() / norm
}

/// |reduced − full| / |full| per load, frequency and gauge.
pub fn relative_errors(full: &Response, reduced: &Response) -> Vec<Vec<Vec<f64>>> {
    full.iter()
        .zip(reduced)
        .map(|(fl, rl)| {
            fl.iter()
                .zip(rl)
                .map(|(ff, rf)| ff.iter().zip(rf).map(|(a, b)| (b - a).norm() / a.norm()).collect())
                .collect()
        })
        .collect()
}
