//! 12-DOF 3-D Euler–Bernoulli beam with consistent mass, and the axial-only bar used for shear diagonals and
//! plate membrane strips.
//!
//! Node DOF order everywhere: ux, uy, uz, rx, ry, rz (m, rad). Local frame: x along the element (node 1 → 2),
//! z from the reference vector (global z for non-vertical members, global x for vertical ones, so the vertical
//! bending of every horizontal member and the in-plane bending of every pillar uses `i_y`), y = z × x.

/// Isotropic linear-elastic material, SI: E and G in Pa, density in kg/m³.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Material {
    pub e: f64,
    pub g: f64,
    pub rho: f64,
}

impl Material {
    /// Structural steel (Q450NQR1 class): E = 206 GPa, G = 79 GPa, ρ = 7850 kg/m³.
    pub const STEEL: Material = Material { e: 206e9, g: 79e9, rho: 7850.0 };
}

/// Beam cross-section, SI (m², m⁴). `i_y` bends in the local x–z plane (vertical for horizontal members),
/// `i_z` in the local x–y plane; `j` is the St-Venant torsion constant. `depth`/`width` are the outer
/// dimensions along local z / y, used only to place gauge fibres.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Section {
    pub area: f64,
    pub i_y: f64,
    pub i_z: f64,
    pub j: f64,
    pub depth: f64,
    pub width: f64,
}

pub type Mat12 = [[f64; 12]; 12];
pub type Mat3 = [[f64; 3]; 3];

/// Rotation matrix whose rows are the local unit axes (x, y, z) in global coordinates.
/// Errors if the nodes coincide.
pub fn local_axes(p1: [f64; 3], p2: [f64; 3]) -> Result<(Mat3, f64), String> {
    let d = [p2[0] - p1[0], p2[1] - p1[1], p2[2] - p1[2]];
    let len = norm3(d);
    if !(len > 1e-9) {
        return Err(format!("element of zero length between {p1:?} and {p2:?}"));
    }
    let ex = [d[0] / len, d[1] / len, d[2] / len];
    // Reference vector: global z unless the member is (nearly) vertical, then global x.
    let r = if ex[2].abs() > 0.9 { [1.0, 0.0, 0.0] } else { [0.0, 0.0, 1.0] };
    let rx = dot3(r, ex);
    let mut ez = [r[0] - rx * ex[0], r[1] - rx * ex[1], r[2] - rx * ex[2]];
    let nz = norm3(ez);
    ez = [ez[0] / nz, ez[1] / nz, ez[2] / nz];
    let ey = cross3(ez, ex);
    Ok(([ex, ey, ez], len))
}

/// Local stiffness matrix (N/m, N·m/rad).
pub fn local_stiffness(mat: &Material, s: &Section, l: f64) -> Mat12 {
    let mut k = [[0.0; 12]; 12];
    let ea = mat.e * s.area / l;
    let gj = mat.g * s.j / l;
    put_sym(&mut k, &[0, 6], &[[ea, -ea], [-ea, ea]]);
    put_sym(&mut k, &[3, 9], &[[gj, -gj], [-gj, gj]]);
    // Bending in x–y (v, θz): I_z.
    let a = mat.e * s.i_z / (l * l * l);
    let (l1, l2) = (l, l * l);
    let kb = [
        [12.0, 6.0 * l1, -12.0, 6.0 * l1],
        [6.0 * l1, 4.0 * l2, -6.0 * l1, 2.0 * l2],
        [-12.0, -6.0 * l1, 12.0, -6.0 * l1],
        [6.0 * l1, 2.0 * l2, -6.0 * l1, 4.0 * l2],
    ];
    put4(&mut k, [1, 5, 7, 11], &kb, a, [1.0, 1.0, 1.0, 1.0]);
    // Bending in x–z (w, θy): I_y; θy = −w', hence the sign flips on the rotation rows/columns.
    let b = mat.e * s.i_y / (l * l * l);
    put4(&mut k, [2, 4, 8, 10], &kb, b, [1.0, -1.0, 1.0, -1.0]);
    k
}

/// Local consistent mass matrix (kg, kg·m²). Torsional inertia uses the polar moment I_y + I_z.
pub fn local_mass(mat: &Material, s: &Section, l: f64) -> Mat12 {
    let mut m = [[0.0; 12]; 12];
    let mt = mat.rho * s.area * l;
    put_sym(&mut m, &[0, 6], &[[mt / 3.0, mt / 6.0], [mt / 6.0, mt / 3.0]]);
    let jp = mat.rho * (s.i_y + s.i_z) * l;
    put_sym(&mut m, &[3, 9], &[[jp / 3.0, jp / 6.0], [jp / 6.0, jp / 3.0]]);
    let c = mt / 420.0;
    let (l1, l2) = (l, l * l);
    let mb = [
        [156.0, 22.0 * l1, 54.0, -13.0 * l1],
        [22.0 * l1, 4.0 * l2, 13.0 * l1, -3.0 * l2],
        [54.0, 13.0 * l1, 156.0, -22.0 * l1],
        [-13.0 * l1, -3.0 * l2, -22.0 * l1, 4.0 * l2],
    ];
    put4(&mut m, [1, 5, 7, 11], &mb, c, [1.0, 1.0, 1.0, 1.0]);
    put4(&mut m, [2, 4, 8, 10], &mb, c, [1.0, -1.0, 1.0, -1.0]);
    m
}

/// Tᵀ A T for T = blockdiag(Λ, Λ, Λ, Λ).
pub fn to_global(a: &Mat12, lam: &Mat3) -> Mat12 {
    let t = transform(lam);
    let mut at = [[0.0; 12]; 12];
    for i in 0..12 {
        for j in 0..12 {
            at[i][j] = (0..12).map(|k| a[i][k] * t[k][j]).sum();
        }
    }
    let mut out = [[0.0; 12]; 12];
    for i in 0..12 {
        for j in 0..12 {
            out[i][j] = (0..12).map(|k| t[k][i] * at[k][j]).sum();
        }
    }
    out
}

/// The 12×12 transformation u_local = T u_global.
pub fn transform(lam: &Mat3) -> Mat12 {
    let mut t = [[0.0; 12]; 12];
    for b in 0..4 {
        for i in 0..3 {
            for j in 0..3 {
                t[3 * b + i][3 * b + j] = lam[i][j];
            }
        }
    }
    t
}

/// Axial bar stiffness in global translations (6×6: node 1 ux,uy,uz, node 2 ux,uy,uz).
pub fn bar_stiffness(e: f64, area: f64, p1: [f64; 3], p2: [f64; 3]) -> Result<[[f64; 6]; 6], String> {
    let (lam, l) = local_axes(p1, p2)?;
    let ex = lam[0];
    let k = e * area / l;
    let mut out = [[0.0; 6]; 6];
    for i in 0..3 {
        for j in 0..3 {
            let v = k * ex[i] * ex[j];
            out[i][j] = v;
            out[i + 3][j + 3] = v;
            out[i][j + 3] = -v;
            out[i + 3][j] = -v;
        }
    }
    Ok(out)
}

/// Row vector r (over the 12 global element DOFs) such that the axial stress at local fibre (y, z) and
/// fraction `xi` ∈ [0, 1] along the element is σ = r·u_e (Pa): σ = N/A + M_y z/I_y − M_z y/I_z, with N
/// constant and M linear between the end values recovered from f = K_e T u_e.
pub fn stress_row(
    mat: &Material,
    s: &Section,
    p1: [f64; 3],
    p2: [f64; 3],
    xi: f64,
    y: f64,
    z: f64,
) -> Result<[f64; 12], String> {
    let (lam, l) = local_axes(p1, p2)?;
    let kl = local_stiffness(mat, s, l);
    let t = transform(&lam);
    // Rows of K_l T for the end forces we need.
    let row = |r: usize| -> [f64; 12] {
        let mut out = [0.0; 12];
        for (j, o) in out.iter_mut().enumerate() {
            *o = (0..12).map(|k| kl[r][k] * t[k][j]).sum();
        }
        out
    };
    let (n2, my1, my2, mz1, mz2) = (row(6), row(4), row(10), row(5), row(11));
    let mut out = [0.0; 12];
    for j in 0..12 {
        // Internal moment: −(end-1 moment) at ξ = 0, +(end-2 moment) at ξ = 1.
        let my = (1.0 - xi) * (-my1[j]) + xi * my2[j];
        let mz = (1.0 - xi) * (-mz1[j]) + xi * mz2[j];
        out[j] = n2[j] / s.area + my * z / s.i_y - mz * y / s.i_z;
    }
    Ok(out)
}

fn put_sym(k: &mut Mat12, idx: &[usize; 2], v: &[[f64; 2]; 2]) {
    for a in 0..2 {
        for b in 0..2 {
            k[idx[a]][idx[b]] += v[a][b];
        }
    }
}

fn put4(k: &mut Mat12, idx: [usize; 4], v: &[[f64; 4]; 4], scale: f64, sign: [f64; 4]) {
    for a in 0..4 {
        for b in 0..4 {
            k[idx[a]][idx[b]] += scale * v[a][b] * sign[a] * sign[b];
        }
    }
}

pub fn dot3(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
pub fn norm3(a: [f64; 3]) -> f64 {
    dot3(a, a).sqrt()
}
pub fn cross3(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}
