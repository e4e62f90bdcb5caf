//! Free-free generalised eigenproblem K φ = λ M φ via the Cholesky transform (faer has no
//! symmetric-definite generalised solver): M = L Lᵀ, C = L⁻¹ K L⁻ᵀ, C y = λ y, φ = L⁻ᵀ y, so φᵀ M φ = I.
use faer::{Mat, MatRef, Side};

#[derive(Debug, thiserror::Error)]
pub enum EigenError {
    #[error("mass matrix is not positive definite (a DOF without mass?): {0}")]
    MassNotDefinite(String),
    #[error("symmetric eigen solver failed: {0}")]
    Evd(String),
    #[error("matrix shapes differ: K is {0}×{1}, M is {2}×{3}")]
    Shape(usize, usize, usize, usize),
}

/// All eigenpairs, eigenvalues λ = ω² ascending, columns of `phi` M-orthonormal.
pub struct EigenSolution {
    pub lambda: Vec<f64>,
    pub phi: Mat<f64>,
}

impl EigenSolution {
    /// Natural frequency in Hz (λ clamped at 0: rigid modes come out as ±round-off).
    pub fn frequency_hz(&self, i: usize) -> f64 {
        self.lambda[i].max(0.0).sqrt() / (2.0 * std::f64::consts::PI)
    }
}

pub fn solve_generalized(k: MatRef<'_, f64>, m: MatRef<'_, f64>) -> Result<EigenSolution, EigenError> {
    let n = k.nrows();
    if k.ncols() != n || m.nrows() != n || m.ncols() != n {
        return Err(EigenError::Shape(k.nrows(), k.ncols(), m.nrows(), m.ncols()));
    }
    let llt = m.llt(Side::Lower).map_err(|e| EigenError::MassNotDefinite(format!("{e:?}")))?;
    let l = llt.L();
    let mut x = k.to_owned();
    l.solve_lower_triangular_in_place(x.as_mut()); // L⁻¹ K
    let mut c = x.transpose().to_owned();
    l.solve_lower_triangular_in_place(c.as_mut()); // L⁻¹ (L⁻¹ K)ᵀ = L⁻¹ K L⁻ᵀ
    let c = Mat::from_fn(n, n, |i, j| 0.5 * (c[(i, j)] + c[(j, i)]));
    let evd = c.self_adjoint_eigen(Side::Lower).map_err(|e| EigenError::Evd(format!("{e:?}")))?;
    let s = evd.S().column_vector();
    let lambda: Vec<f64> = (0..n).map(|i| s[i]).collect();
    let mut phi = evd.U().to_owned();
    l.transpose().solve_upper_triangular_in_place(phi.as_mut());
    Ok(EigenSolution { lambda, phi })
}

/// Refines the lowest `count` eigenpairs in place by block inverse iteration with a negative shift
/// ((K + σM) is positive definite even with the rigid modes) followed by Rayleigh–Ritz. The plain Cholesky
/// transform's eigenvector error scales with the *largest* eigenvalue (short stiff elements, small rotary
/// masses), which leaves residuals around 1e-7 for the low modes; a few refinement steps bring them to
/// round-off. Modes near the top of the block converge slowest: refine more than you keep.
pub fn refine_lowest(
    k: MatRef<'_, f64>,
    m: MatRef<'_, f64>,
    sol: &mut EigenSolution,
    count: usize,
    iterations: usize,
) -> Result<(), EigenError> {
    use faer::linalg::solvers::Solve;
    let n = k.nrows();
    let count = count.min(n);
    if count == 0 {
        return Ok(());
    }
    // Shift ≈ (2π · 1 Hz)² scaled to the block: keeps K + σM well conditioned without hiding the rigid modes.
    let sigma = (2.0 * std::f64::consts::PI).powi(2);
    let ks = Mat::from_fn(n, n, |i, j| k[(i, j)] + sigma * m[(i, j)]);
    let llt = ks.llt(Side::Lower).map_err(|e| EigenError::MassNotDefinite(format!("K + σM: {e:?}")))?;
    // K and M are sparse: their products with the block cost nnz instead of n² per vector.
    let (k_s, m_s) = (crate::sparse::Csr::from_dense(k), crate::sparse::Csr::from_dense(m));
    let mut x = Mat::from_fn(n, count, |i, j| sol.phi[(i, j)]);
    for _ in 0..iterations {
        let mut y = llt.solve(m_s.mul(x.as_ref()));
        // M-normalise columns so the Ritz problem is well scaled.
        let my = m_s.mul(y.as_ref());
        for j in 0..count {
            let g = (y.col(j).transpose() * my.col(j)).sqrt();
            for i in 0..n {
                y[(i, j)] /= g;
            }
        }
        let kr = y.transpose() * k_s.mul(y.as_ref());
        let mr = y.transpose() * m_s.mul(y.as_ref());
        let kr = Mat::from_fn(count, count, |i, j| 0.5 * (kr[(i, j)] + kr[(j, i)]));
        let mr = Mat::from_fn(count, count, |i, j| 0.5 * (mr[(i, j)] + mr[(j, i)]));
        let ritz = solve_generalized(kr.as_ref(), mr.as_ref())?;
        x = &y * &ritz.phi;
        for j in 0..count {
            sol.lambda[j] = ritz.lambda[j];
        }
    }
    for j in 0..count {
        for i in 0..n {
            sol.phi[(i, j)] = x[(i, j)];
        }
    }
    Ok(())
}

/// ‖K φ − λ M φ‖₂ / (‖K‖_F ‖φ‖₂) for one mode.
pub fn relative_residual(k: MatRef<'_, f64>, m: MatRef<'_, f64>, phi: MatRef<'_, f64>, lambda: f64) -> f64 {
    let r = k * phi - (m * phi) * faer::Scale(lambda);
    r.norm_l2() / (k.norm_l2() * phi.norm_l2())
}

/// Exact rigid-body displacement fields (ndof × 6): translations x, y, z, then rotations about the global
/// x, y, z axes through the origin.
pub fn rigid_body_vectors(nodes: &[[f64; 3]]) -> Mat<f64> {
    let n = 6 * nodes.len();
    let mut r = Mat::<f64>::zeros(n, 6);
    for (i, p) in nodes.iter().enumerate() {
        let b = 6 * i;
        for k in 0..3 {
            r[(b + k, k)] = 1.0;
            r[(b + 3 + k, 3 + k)] = 1.0;
        }
        // Rotation about axis a: u = a × p.
        r[(b + 1, 3)] = -p[2];
        r[(b + 2, 3)] = p[1];
        r[(b, 4)] = p[2];
        r[(b + 2, 4)] = -p[0];
        r[(b, 5)] = -p[1];
        r[(b + 1, 5)] = p[0];
    }
    r
}

/// Rigid-body mass properties from the assembled mass matrix: mass, CG, inertia about the CG (kg·m²).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RigidBodyProperties {
    pub mass: f64,
    pub center_of_gravity: [f64; 3],
    pub inertia_about_cg: [[f64; 3]; 3],
}

pub fn rigid_body_properties(m: MatRef<'_, f64>, nodes: &[[f64; 3]]) -> RigidBodyProperties {
    let r = rigid_body_vectors(nodes);
    let mr = r.transpose() * (m * &r); // 6×6 rigid mass about the origin
    let mass = (mr[(0, 0)] + mr[(1, 1)] + mr[(2, 2)]) / 3.0;
    // First moments: mr[(ty, rx)] = Σ m (−z) etc. (u_y of rotation about x is −z).
    let cg = [mr[(1, 5)] / mass, mr[(2, 3)] / mass, mr[(0, 4)] / mass];
    let mut inertia = [[0.0; 3]; 3];
    // Parallel-axis shift from origin to CG: I_cg = I_o − m (|c|² δ − c cᵀ).
    let c2 = cg[0] * cg[0] + cg[1] * cg[1] + cg[2] * cg[2];
    for a in 0..3 {
        for b in 0..3 {
            let d = if a == b { c2 } else { 0.0 };
            inertia[a][b] = mr[(3 + a, 3 + b)] - mass * (d - cg[a] * cg[b]);
        }
    }
    RigidBodyProperties { mass, center_of_gravity: cg, inertia_about_cg: inertia }
}

/// Six exactly rigid, M-orthonormal modes: translations through the CG scaled by 1/√m and rotations about
/// the principal axes through the CG scaled by 1/√I. They replace the numerically computed rigid subspace.
pub fn rigid_modes(
    m: MatRef<'_, f64>,
    nodes: &[[f64; 3]],
    props: &RigidBodyProperties,
) -> Result<Mat<f64>, EigenError> {
    let i3 = Mat::from_fn(3, 3, |a, b| props.inertia_about_cg[a][b]);
    let evd = i3.self_adjoint_eigen(Side::Lower).map_err(|e| EigenError::Evd(format!("{e:?}")))?;
    let axes = evd.U();
    let n = 6 * nodes.len();
    let c = props.center_of_gravity;
    let mut out = Mat::<f64>::zeros(n, 6);
    for (i, p) in nodes.iter().enumerate() {
        let b = 6 * i;
        let d = [p[0] - c[0], p[1] - c[1], p[2] - c[2]];
        for k in 0..3 {
            out[(b + k, k)] = 1.0;
            let a = [axes[(0, k)], axes[(1, k)], axes[(2, k)]];
            let u = crate::beam::cross3(a, d);
            for q in 0..3 {
                out[(b + q, 3 + k)] = u[q];
                out[(b + 3 + q, 3 + k)] = a[q];
            }
        }
    }
    // Normalise each column in the M-norm (exact for translations through / rotations about the CG).
    for j in 0..6 {
        let col = out.col(j).to_owned();
        let g = (col.transpose() * (m * &col)).sqrt();
        for i in 0..n {
            out[(i, j)] /= g;
        }
    }
    Ok(out)
}
