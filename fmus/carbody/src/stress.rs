//! Gauge stress as a linear functional of the nodal displacements, σ = sᵀ u (Pa), from the beam section
//! forces of the element the gauge sits on (see [`crate::beam::stress_row`]).
use crate::assemble::beam_dofs;
use crate::frame::GaugeDef;
use crate::model::FeModel;
use faer::{Col, MatRef};

/// The n-vector s with σ_beam = sᵀ u (calibration factor not applied).
pub fn gauge_functional(model: &FeModel, g: &GaugeDef) -> Result<Col<f64>, String> {
    let b = model.beams.get(g.beam).ok_or_else(|| format!("gauge {}: beam {} does not exist", g.name, g.beam))?;
    if !(0.0..=1.0).contains(&g.xi) {
        return Err(format!("gauge {}: position {} along the element is outside [0, 1]", g.name, g.xi));
    }
    let row = crate::beam::stress_row(
        &b.material,
        &b.section,
        model.nodes[b.n1],
        model.nodes[b.n2],
        g.xi,
        g.fiber[0],
        g.fiber[1],
    )?;
    let mut s = Col::<f64>::zeros(model.ndof());
    for (i, d) in beam_dofs(b.n1, b.n2).into_iter().enumerate() {
        s[d] += row[i];
    }
    Ok(s)
}

/// Modal stress coefficients S_i = sᵀ φ_i (Pa per unit modal coordinate), one per column of `phi`.
pub fn modal_coefficients(s: &Col<f64>, phi: MatRef<'_, f64>) -> Vec<f64> {
    let r = s.transpose() * phi;
    (0..phi.ncols()).map(|j| r[j]).collect()
}

/// Global position of a gauge (interpolated along its element), m.
pub fn gauge_position(model: &FeModel, g: &GaugeDef) -> [f64; 3] {
    let b = &model.beams[g.beam];
    let (p, q) = (model.nodes[b.n1], model.nodes[b.n2]);
    [0, 1, 2].map(|k| p[k] + g.xi * (q[k] - p[k]))
}
