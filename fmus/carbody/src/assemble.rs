//! Global stiffness and mass matrices, dense (a few thousand DOFs at most; faer's dense kernels are fast
//! enough and keep the eigen path simple).
use crate::beam::{bar_stiffness, local_axes, local_mass, local_stiffness, to_global};
use crate::model::FeModel;
use faer::Mat;

#[derive(Debug, thiserror::Error)]
pub enum AssembleError {
    #[error("beam {index}: {msg}")]
    Beam { index: usize, msg: String },
    #[error("bar {index}: {msg}")]
    Bar { index: usize, msg: String },
    #[error("point mass {index}: node {node} does not exist")]
    MassNode { index: usize, node: usize },
}

/// Assembles (K, M), both ndof × ndof, symmetric.
pub fn assemble(model: &FeModel) -> Result<(Mat<f64>, Mat<f64>), AssembleError> {
    let n = model.ndof();
    let mut k = Mat::<f64>::zeros(n, n);
    let mut m = Mat::<f64>::zeros(n, n);
    for (index, b) in model.beams.iter().enumerate() {
        let (p1, p2) = node_pair(model, b.n1, b.n2).map_err(|msg| AssembleError::Beam { index, msg })?;
        let (lam, l) = local_axes(p1, p2).map_err(|msg| AssembleError::Beam { index, msg })?;
        let kg = to_global(&local_stiffness(&b.material, &b.section, l), &lam);
        let mg = to_global(&local_mass(&b.material, &b.section, l), &lam);
        let dofs = beam_dofs(b.n1, b.n2);
        for i in 0..12 {
            for j in 0..12 {
                k[(dofs[i], dofs[j])] += kg[i][j];
                m[(dofs[i], dofs[j])] += mg[i][j];
            }
        }
    }
    for (index, b) in model.bars.iter().enumerate() {
        let (p1, p2) = node_pair(model, b.n1, b.n2).map_err(|msg| AssembleError::Bar { index, msg })?;
        let kb = bar_stiffness(b.e, b.area, p1, p2).map_err(|msg| AssembleError::Bar { index, msg })?;
        let dofs = [6 * b.n1, 6 * b.n1 + 1, 6 * b.n1 + 2, 6 * b.n2, 6 * b.n2 + 1, 6 * b.n2 + 2];
        for i in 0..6 {
            for j in 0..6 {
                k[(dofs[i], dofs[j])] += kb[i][j];
            }
        }
    }
    for (index, pm) in model.masses.iter().enumerate() {
        if pm.node >= model.nodes.len() {
            return Err(AssembleError::MassNode { index, node: pm.node });
        }
        let block = rigid_offset_mass(pm.mass, pm.offset, pm.inertia);
        let base = 6 * pm.node;
        for i in 0..6 {
            for j in 0..6 {
                m[(base + i, base + j)] += block[i][j];
            }
        }
    }
    for (index, lm) in model.linked.iter().enumerate() {
        let rows =
            lm.translation.iter().map(|r| (r, lm.mass)).chain(lm.rotation.iter().zip(lm.inertia).map(|(r, i)| (r, i)));
        for (row, w) in rows {
            for &(a, ca) in row {
                if a >= n {
                    return Err(AssembleError::MassNode { index, node: a / 6 });
                }
                for &(b, cb) in row {
                    m[(a, b)] += w * ca * cb;
                }
            }
        }
    }
    Ok((k, m))
}

pub fn beam_dofs(n1: usize, n2: usize) -> [usize; 12] {
    let mut d = [0; 12];
    for i in 0..6 {
        d[i] = 6 * n1 + i;
        d[6 + i] = 6 * n2 + i;
    }
    d
}

fn node_pair(model: &FeModel, a: usize, b: usize) -> Result<([f64; 3], [f64; 3]), String> {
    match (model.nodes.get(a), model.nodes.get(b)) {
        (Some(p), Some(q)) => Ok((*p, *q)),
        _ => Err(format!("node {a} or {b} does not exist")),
    }
}

/// 6×6 nodal mass of a rigid body of mass m whose centre sits at `r` from the node, with principal inertia
/// `inertia` about its centre (global axes): Tᵀ m T + diag(0, I), T = [I₃, −[r]×], since the centre moves by
/// u + θ × r.
pub fn rigid_offset_mass(m: f64, r: [f64; 3], inertia: [f64; 3]) -> [[f64; 6]; 6] {
    // −[r]× : (θ ↦ θ × r) = −r × θ.
    let neg_rx = [[0.0, r[2], -r[1]], [-r[2], 0.0, r[0]], [r[1], -r[0], 0.0]];
    let mut t = [[0.0; 6]; 3];
    for i in 0..3 {
        t[i][i] = 1.0;
        for j in 0..3 {
            t[i][3 + j] = neg_rx[i][j];
        }
    }
    let mut out = [[0.0; 6]; 6];
    for i in 0..6 {
        for j in 0..6 {
            out[i][j] = m * (0..3).map(|k| t[k][i] * t[k][j]).sum::<f64>();
        }
    }
    for k in 0..3 {
        out[3 + k][3 + k] += inertia[k];
    }
    out
}
