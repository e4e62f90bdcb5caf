//! The car body on the line: the modal file's modes up to `max_mode_hz` integrated in time, the others
//! quasi-static (mode-acceleration method: q_i = f_i/ω_i², which keeps the static stress of every mode the
//! file carries, attachment modes included). Optional perturbation relative to the rig's body.
use carbody::modal_file::{ModalFile, ModeKind};
use serde::{Deserialize, Serialize};

/// How the line vehicle's body differs from the rig's (the file): a replication test is only honest when
/// the model that made the target is not the one that replays it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Perturbation {
    /// Off: the body exactly as in the file.
    pub enabled: bool,
    /// Factor on every flexible mode's stiffness ω² (a uniform modulus change, so the stress per modal
    /// coordinate, σ = E ε, scales with it too).
    pub stiffness_factor: f64,
    /// Factor on every flexible mode's damping ratio.
    pub damping_factor: f64,
    /// Vertical shift of the cargo's centre of gravity [m] (rigid-body inertia only).
    pub cargo_cg_shift_m: f64,
}

impl Default for Perturbation {
    fn default() -> Self {
        Perturbation { enabled: true, stiffness_factor: 0.95, damping_factor: 1.5, cargo_cg_shift_m: 0.05 }
    }
}

/// A force or motion port: a point of the file and an axis (0 = x, 1 = y, 2 = z).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Port {
    pub point: usize,
    pub axis: usize,
}

/// The body in the modal coordinates that are integrated.
#[derive(Clone)]
pub struct Body {
    /// Number of integrated modes; the first `n_rigid` are rigid.
    pub n: usize,
    pub n_rigid: usize,
    /// ω² and 2ζω per integrated mode.
    pub omega2: Vec<f64>,
    pub c: Vec<f64>,
    /// Inverse of the rigid-mode generalised mass (row-major n_rigid²); I without a CG shift.
    pub rigid_mass_inv: Vec<f64>,
    /// Rigid coordinates of a uniform unit translation along y, times the rigid generalised mass:
    /// the generalised force of a uniform lateral acceleration of 1 m/s² on the body.
    pub lateral_inertia: Vec<f64>,
    /// Per port: shape over the integrated modes.
    pub rows: Vec<Vec<f64>>,
    /// Per measuring point: (name, axis, shape over the integrated modes).
    pub acc_rows: Vec<(String, usize, Vec<f64>)>,
    /// Per gauge: name, stress per integrated modal coordinate [MPa], quasi-static stress per port force
    /// [MPa/N], static stress under the rest loads [MPa] (set by `set_rest`).
    pub gauges: Vec<GaugeRows>,
    /// Total mass and yaw inertia (rigid body).
    pub mass: f64,
    pub inertia_zz: f64,
    /// The force ports (point, axis), in the order of `rows`.
    pub ports: Vec<Port>,
    pub stiffness_factor: f64,
}

#[derive(Clone)]
pub struct GaugeRows {
    pub name: String,
    pub dynamic: Vec<f64>,
    pub quasi_static: Vec<f64>,
    pub rest_mpa: f64,
    /// Full stress row over the file's modes (rest stress).
    all: Vec<f64>,
}

fn point_index(f: &ModalFile, name: &str) -> Result<usize, String> {
    f.points.iter().position(|p| p.name == name).ok_or_else(|| format!("modal file has no point '{name}'"))
}

/// Fits u(r) = t + θ × (r − c) to a rigid mode's point shapes (least squares over all points).
fn rigid_field(f: &ModalFile, mode: usize, c: [f64; 3]) -> [f64; 6] {
    // Normal equations of the 6 unknowns (t, θ) over every point and axis.
    let mut a = [[0.0; 6]; 6];
    let mut b = [0.0; 6];
    for p in &f.points {
        let d = [p.position[0] - c[0], p.position[1] - c[1], p.position[2] - c[2]];
        // rows of u = t + θ × d: u_x = t_x + θ_y d_z − θ_z d_y, …
        let rows =
            [[1.0, 0.0, 0.0, 0.0, d[2], -d[1]], [0.0, 1.0, 0.0, -d[2], 0.0, d[0]], [0.0, 0.0, 1.0, d[1], -d[0], 0.0]];
        for (ax, row) in rows.iter().enumerate() {
            let u = p.shape[ax][mode];
            for i in 0..6 {
                b[i] += row[i] * u;
                for j in 0..6 {
                    a[i][j] += row[i] * row[j];
                }
            }
        }
    }
    solve6(a, b)
}

fn solve6(mut a: [[f64; 6]; 6], mut b: [f64; 6]) -> [f64; 6] {
    for k in 0..6 {
        let p = (k..6).max_by(|&i, &j| a[i][k].abs().total_cmp(&a[j][k].abs())).unwrap_or(k);
        a.swap(k, p);
        b.swap(k, p);
        let d = a[k][k];
        for i in k + 1..6 {
            let m = a[i][k] / d;
            for j in k..6 {
                a[i][j] -= m * a[k][j];
            }
            b[i] -= m * b[k];
        }
    }
    let mut x = [0.0; 6];
    for k in (0..6).rev() {
        let s: f64 = (k + 1..6).map(|j| a[k][j] * x[j]).sum();
        x[k] = (b[k] - s) / a[k][k];
    }
    x
}

fn invert(m: &[f64], n: usize) -> Result<Vec<f64>, String> {
    let mut a = m.to_vec();
    let mut inv: Vec<f64> = (0..n * n).map(|k| if k / n == k % n { 1.0 } else { 0.0 }).collect();
    for k in 0..n {
        let p = (k..n).max_by(|&i, &j| a[i * n + k].abs().total_cmp(&a[j * n + k].abs())).unwrap_or(k);
        if a[p * n + k].abs() < 1e-12 {
            return Err("rigid-body generalised mass is singular".into());
        }
        for j in 0..n {
            a.swap(k * n + j, p * n + j);
            inv.swap(k * n + j, p * n + j);
        }
        let d = a[k * n + k];
        for j in 0..n {
            a[k * n + j] /= d;
            inv[k * n + j] /= d;
        }
        for i in 0..n {
            if i != k {
                let m = a[i * n + k];
                for j in 0..n {
                    a[i * n + j] -= m * a[k * n + j];
                    inv[i * n + j] -= m * inv[k * n + j];
                }
            }
        }
    }
    Ok(inv)
}

impl Body {
    /// `ports`: (point name, axis) of every force the vehicle applies.
    pub fn new(
        file: &ModalFile,
        ports: &[(&str, usize)],
        max_mode_hz: f64,
        pert: &Perturbation,
    ) -> Result<Body, String> {
        let (kf, cf, dz) = if pert.enabled {
            (pert.stiffness_factor, pert.damping_factor, pert.cargo_cg_shift_m)
        } else {
            (1.0, 1.0, 0.0)
        };
        if !(kf > 0.0 && kf.is_finite() && cf >= 0.0 && cf.is_finite() && dz.is_finite()) {
            return Err(format!(
                "perturbation: stiffness factor {kf} must be > 0, damping factor {cf} >= 0, CG shift finite"
            ));
        }
        let nm = file.n_modes();
        let rigid: Vec<usize> = (0..nm).filter(|&i| file.modes[i].kind == ModeKind::Rigid).collect();
        if rigid.len() != 6 {
            return Err(format!("modal file has {} rigid modes, the line vehicle needs all 6", rigid.len()));
        }
        let dynamic: Vec<usize> = rigid
            .iter()
            .copied()
            .chain(
                (0..nm).filter(|&i| file.modes[i].kind != ModeKind::Rigid && file.modes[i].frequency_hz <= max_mode_hz),
            )
            .collect();
        let ports_idx: Vec<Port> = ports
            .iter()
            .map(|(n, ax)| point_index(file, n).map(|p| Port { point: p, axis: *ax }))
            .collect::<Result<_, _>>()?;
        let shape = |p: Port, i: usize| file.points[p.point].shape[p.axis][i];
        let rows: Vec<Vec<f64>> = ports_idx.iter().map(|&p| dynamic.iter().map(|&i| shape(p, i)).collect()).collect();
        let w2 = |i: usize| {
            let w = 2.0 * std::f64::consts::PI * file.modes[i].frequency_hz;
            w * w * kf
        };
        let omega2: Vec<f64> =
            dynamic.iter().map(|&i| if file.modes[i].kind == ModeKind::Rigid { 0.0 } else { w2(i) }).collect();
        let c: Vec<f64> = dynamic
            .iter()
            .zip(&omega2)
            .map(|(&i, &o2)| 2.0 * (file.modes[i].damping_ratio * cf).min(0.99) * o2.sqrt())
            .collect();
        let qs: Vec<(f64, Vec<f64>)> = (0..nm)
            .filter(|i| !dynamic.contains(i))
            .map(|i| (w2(i), ports_idx.iter().map(|&p| shape(p, i)).collect()))
            .collect();
        let qs_modes: Vec<usize> = (0..nm).filter(|i| !dynamic.contains(i)).collect();

        // Rigid block: u = Φ_r q_r; a cargo lump moved by dz adds m_c (Φ(r')ᵀΦ(r') − Φ(r)ᵀΦ(r)).
        let rb = &file.rigid_body;
        let cg = rb.center_of_gravity;
        let fields: Vec<[f64; 6]> = rigid.iter().map(|&i| rigid_field(file, i, cg)).collect();
        let at = |r: [f64; 3], j: usize| -> [f64; 3] {
            let [tx, ty, tz, ax, ay, az] = fields[j];
            let d = [r[0] - cg[0], r[1] - cg[1], r[2] - cg[2]];
            [tx + ay * d[2] - az * d[1], ty + az * d[0] - ax * d[2], tz + ax * d[1] - ay * d[0]]
        };
        let mut mrr: Vec<f64> = (0..36).map(|k| if k / 6 == k % 6 { 1.0 } else { 0.0 }).collect();
        if dz != 0.0 {
            let cargo = file.provenance.parameters.get("cargo");
            let m_c = cargo.and_then(|c| c.get("mass")).and_then(|v| v.as_f64());
            let h_c = cargo.and_then(|c| c.get("cg_height")).and_then(|v| v.as_f64());
            let (Some(m_c), Some(h_c)) = (m_c, h_c) else {
                return Err(
                    "a cargo CG shift needs the cargo's mass and CG height (provenance.parameters.cargo.mass, \
                            .cg_height); set the shift to 0 for this modal file"
                        .into(),
                );
            };
            // The CG height is above the floor; the floor sits `frame.contact_depth` above the contact plane.
            let floor = file
                .provenance
                .parameters
                .get("frame")
                .and_then(|f| f.get("contact_depth"))
                .and_then(|v| v.as_f64())
                .unwrap_or(0.0);
            let (r0, r1) = ([0.0, 0.0, floor + h_c], [0.0, 0.0, floor + h_c + dz]);
            for i in 0..6 {
                for j in 0..6 {
                    let (a0, b0, a1, b1) = (at(r0, i), at(r0, j), at(r1, i), at(r1, j));
                    let d: f64 = (0..3).map(|k| a1[k] * b1[k] - a0[k] * b0[k]).sum();
                    mrr[i * 6 + j] += m_c * d;
                }
            }
        }
        let rigid_mass_inv = invert(&mrr, 6)?;
        // Uniform unit y translation in rigid coordinates: solve Σ_j r_j u_j(x) = e_y through the field fit.
        let mut a = [[0.0; 6]; 6];
        for i in 0..6 {
            for j in 0..6 {
                a[j][i] = fields[i][j];
            }
        }
        let r_y = solve6(a, [0.0, 1.0, 0.0, 0.0, 0.0, 0.0]);
        let mut lateral_inertia = vec![0.0; dynamic.len()];
        for i in 0..6 {
            lateral_inertia[i] = (0..6).map(|j| mrr[i * 6 + j] * r_y[j]).sum();
        }

        let acc_rows = file
            .points
            .iter()
            .filter(|p| p.direction.is_some())
            .map(|p| {
                let ax = match p.direction.as_deref() {
                    Some("x") => 0,
                    Some("y") => 1,
                    _ => 2,
                };
                (p.name.clone(), ax, dynamic.iter().map(|&i| p.shape[ax][i]).collect())
            })
            .collect();
        let gauges = file
            .gauges
            .iter()
            .map(|g| {
                let s = |i: usize| g.calibration_factor * g.stress_coefficients[i] * kf * 1e-6;
                let dynamic_row = dynamic.iter().map(|&i| s(i)).collect();
                let mut quasi = vec![0.0; ports_idx.len()];
                for (k, &i) in qs_modes.iter().enumerate() {
                    let (o2, sh) = &qs[k];
                    for (q, v) in quasi.iter_mut().zip(sh) {
                        *q += s(i) * v / o2;
                    }
                }
                GaugeRows {
                    name: g.name.clone(),
                    dynamic: dynamic_row,
                    quasi_static: quasi,
                    rest_mpa: 0.0,
                    all: (0..nm).map(s).collect(),
                }
            })
            .collect();
        Ok(Body {
            n: dynamic.len(),
            n_rigid: 6,
            omega2,
            c,
            rigid_mass_inv,
            lateral_inertia,
            rows,
            acc_rows,
            gauges,
            mass: rb.mass,
            inertia_zz: rb.inertia_about_cg[2][2],
            ports: ports_idx,
            stiffness_factor: kf,
        })
    }

    /// Sets each gauge's rest stress from the rest port forces (the body's weight is carried by them; gravity
    /// itself loads only the rigid modes, so it adds no stress).
    pub fn set_rest(&mut self, file: &ModalFile, rest: &[f64]) {
        let nm = file.n_modes();
        let kf = self.stiffness_factor;
        for g in &mut self.gauges {
            let mut s = 0.0;
            for i in 0..nm {
                if file.modes[i].kind == ModeKind::Rigid {
                    continue;
                }
                let w = 2.0 * std::f64::consts::PI * file.modes[i].frequency_hz;
                let f: f64 = self.ports.iter().zip(rest).map(|(p, r)| file.points[p.point].shape[p.axis][i] * r).sum();
                s += g.all[i] * f / (w * w * kf);
            }
            g.rest_mpa = s;
        }
    }
}
