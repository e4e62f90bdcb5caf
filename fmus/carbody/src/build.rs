//! The modal model builder: frame → K, M → free-free modes → attachment modes → stress coefficients →
//! [`ModalFile`]. One entry point, [`build_modal`], with a progress callback for the CLI.
use crate::assemble::assemble;
use crate::classify::{mac_m, reference_field, GlobalShape};
use crate::eigen::{refine_lowest, rigid_body_properties, rigid_modes, solve_generalized, EigenSolution, RigidBodyProperties};
use crate::frame::{self, CargoParams, Frame, FrameParams, PointRole};
use crate::modal_file::{self, Gauge, ModalFile, Mode, ModeKind, Point, Provenance, Units};
use crate::reduce::attachment_modes;
use crate::stress::{gauge_functional, gauge_position, modal_coefficients};
use faer::Mat;
use std::time::Instant;

/// Empty car or loaded with the default 70 t.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Case {
    Empty,
    Loaded,
}

#[derive(Clone, Debug, serde::Serialize)]
pub struct BuildOptions {
    pub frame: FrameParams,
    pub cargo: CargoParams,
    /// Free-free elastic modes kept up to this frequency, Hz (≈ 1.5–2 × the 30 Hz test band).
    pub max_frequency_hz: f64,
    /// Upper end of the rig's test band, Hz.
    pub test_band_hz: f64,
    /// Modal damping ratio of elastic modes inside the test band (no modal test data: physics-notes §2.2).
    pub damping_in_band: f64,
    /// Modal damping ratio above the test band (paper §4.2: 1 %), also used for attachment modes.
    pub damping_above_band: f64,
    /// Cargo interface DOFs (0–2: force along x, y, z at the cargo's centre of gravity; 3–5: moment about
    /// x, y, z) whose static correction joins the attachment modes, at every cargo element. A lateral load on
    /// the cargo reaches the floor 1 m below as a force and a roll couple; the crossbeams' and centre sill's
    /// response to it lives largely in modes of 200–500 Hz, far above the kept band (docs/carbody.md,
    /// "Reduction check"). Default: y and z (50 vectors for 25 elements); x, the moments — and with them more
    /// modes, so a slower step — on request. Empty car: no cargo, nothing added.
    pub cargo_residual_dofs: Vec<usize>,
}

impl BuildOptions {
    pub fn for_case(case: Case) -> BuildOptions {
        BuildOptions {
            frame: FrameParams::default(),
            cargo: match case {
                Case::Empty => CargoParams::EMPTY,
                Case::Loaded => CargoParams::LOADED,
            },
            max_frequency_hz: 200.0,
            test_band_hz: 30.0,
            damping_in_band: 0.02,
            damping_above_band: 0.01,
            cargo_residual_dofs: vec![1, 2],
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum BuildError {
    #[error(transparent)]
    Frame(#[from] frame::FrameError),
    #[error(transparent)]
    Assemble(#[from] crate::assemble::AssembleError),
    #[error(transparent)]
    Eigen(#[from] crate::eigen::EigenError),
    #[error(transparent)]
    Reduce(#[from] crate::reduce::ReduceError),
    #[error("{0}")]
    Other(String),
}

/// One identified global mode.
#[derive(Clone, Debug, serde::Serialize)]
pub struct NamedMode {
    pub shape: GlobalShape,
    /// Index among all modes of the file (rigid modes first).
    pub mode: usize,
    pub frequency_hz: f64,
    pub mac: f64,
}

/// Everything the build produced; tests and the CLI read the intermediate results too.
pub struct ModalBuild {
    /// How many of the lowest full-model modes were refined (residual at round-off).
    pub n_refined: usize,
    pub frame: Frame,
    pub k: Mat<f64>,
    pub m: Mat<f64>,
    /// All free-free eigenpairs of the full model.
    pub full: EigenSolution,
    /// The reduced basis [rigid, kept elastic, attachment] (ndof × n_modes), M-orthonormal.
    pub basis: Mat<f64>,
    pub n_rigid: usize,
    pub n_elastic: usize,
    pub n_attachment: usize,
    pub rigid_body: RigidBodyProperties,
    pub named: Vec<NamedMode>,
    pub file: ModalFile,
    /// Wall-clock seconds per stage.
    pub timings: Vec<(&'static str, f64)>,
}

/// The 3-2-1 support for the inertia-relief solve: A-end centre (x, y, z), B-end centre (y, z), a side-sill
/// corner (z). Statically determinate, so it carries no reaction under a self-equilibrated load.
fn support_dofs(f: &Frame) -> [usize; 6] {
    let fl = &f.floor_nodes;
    let (a, b, c) = (fl[fl.len() - 1][2], fl[0][2], fl[0][0]);
    [6 * a, 6 * a + 1, 6 * a + 2, 6 * b + 1, 6 * b + 2, 6 * c + 2]
}

/// Unit loads on every cargo element's interface DOFs `dofs`, mapped to the floor through its link (Tᵀ e_d):
/// one column per element and DOF. A load on the cargo reaches the structure only this way.
fn cargo_interface_loads(f: &Frame, dofs: &[usize]) -> Result<Mat<f64>, BuildError> {
    if let Some(d) = dofs.iter().find(|&&d| d >= 6) {
        return Err(BuildError::Other(format!("cargo residual DOF {d} is not 0..5 (x, y, z, rx, ry, rz)")));
    }
    let cargo: Vec<_> = f.model.linked.iter().filter(|l| l.kind == crate::model::MassKind::Cargo).collect();
    let mut loads = Mat::<f64>::zeros(f.model.ndof(), cargo.len() * dofs.len());
    for (e, l) in cargo.iter().enumerate() {
        for (j, &d) in dofs.iter().enumerate() {
            let row = if d < 3 { &l.translation[d] } else { &l.rotation[d - 3] };
            for &(dof, c) in row {
                loads[(dof, e * dofs.len() + j)] += c;
            }
        }
    }
    Ok(loads)
}

pub fn build_modal(opts: &BuildOptions, progress: &mut dyn FnMut(&str)) -> Result<ModalBuild, BuildError> {
    let mut timings = Vec::new();
    let mut t = Instant::now();
    let lap = |name: &'static str, t: &mut Instant, timings: &mut Vec<(&'static str, f64)>| {
        timings.push((name, t.elapsed().as_secs_f64()));
        *t = Instant::now();
    };
    progress("building the frame");
    let fr = frame::build(&opts.frame, &opts.cargo)?;
    let (k, m) = assemble(&fr.model)?;
    lap("frame + assembly", &mut t, &mut timings);
    progress(&format!("free-free eigen solution ({} DOF)", fr.model.ndof()));
    let mut full = solve_generalized(k.as_ref(), m.as_ref())?;
    // Refine everything up to 1.5 × the kept band (the top of the refined block converges slowest).
    let n_refine = (0..full.lambda.len()).take_while(|&i| full.frequency_hz(i) <= 1.5 * opts.max_frequency_hz).count();
    progress(&format!("refining the lowest {n_refine} modes"));
    refine_lowest(k.as_ref(), m.as_ref(), &mut full, n_refine, 3)?;
    lap("eigen", &mut t, &mut timings);

    let rb = rigid_body_properties(m.as_ref(), &fr.model.nodes);
    let rigid = rigid_modes(m.as_ref(), &fr.model.nodes, &rb)?;
    let n_rigid = 6;
    let kept: Vec<usize> = (n_rigid..full.lambda.len()).filter(|&i| full.frequency_hz(i) <= opts.max_frequency_hz).collect();
    if kept.is_empty() {
        return Err(BuildError::Other(format!("no elastic mode below {} Hz", opts.max_frequency_hz)));
    }
    let phi_e = Mat::from_fn(k.nrows(), kept.len(), |i, j| full.phi[(i, kept[j])]);

    progress("attachment modes at the contact points and the cargo interfaces");
    let contact_dofs: Vec<usize> = fr
        .points
        .iter()
        .filter(|p| p.role == PointRole::Contact)
        .flat_map(|p| p.load_directions.iter().map(move |&d| 6 * p.node + d))
        .collect();
    let mut uniq = contact_dofs.clone();
    uniq.sort();
    uniq.dedup();
    let cargo_loads = cargo_interface_loads(&fr, &opts.cargo_residual_dofs)?;
    let nc = uniq.len();
    let loads = Mat::from_fn(k.nrows(), nc + cargo_loads.ncols(), |i, j| if j >= nc { cargo_loads[(i, j - nc)] } else if i == uniq[j] { 1.0 } else { 0.0 });
    let att = attachment_modes(k.as_ref(), m.as_ref(), loads.as_ref(), rigid.as_ref(), phi_e.as_ref(), &support_dofs(&fr))?;
    lap("attachment modes", &mut t, &mut timings);

    let n_elastic = kept.len();
    let n_att = att.psi.ncols();
    let nm = n_rigid + n_elastic + n_att;
    let n = k.nrows();
    let basis = Mat::from_fn(n, nm, |i, j| {
        if j < n_rigid {
            rigid[(i, j)]
        } else if j < n_rigid + n_elastic {
            phi_e[(i, j - n_rigid)]
        } else {
            att.psi[(i, j - n_rigid - n_elastic)]
        }
    });
    let two_pi = 2.0 * std::f64::consts::PI;
    let mut modes: Vec<Mode> = Vec::with_capacity(nm);
    for _ in 0..n_rigid {
        modes.push(Mode { kind: ModeKind::Rigid, frequency_hz: 0.0, damping_ratio: 0.0, label: None });
    }
    let damping = |f: f64| if f <= opts.test_band_hz { opts.damping_in_band } else { opts.damping_above_band };
    for &i in &kept {
        let f = full.frequency_hz(i);
        modes.push(Mode { kind: ModeKind::Elastic, frequency_hz: f, damping_ratio: damping(f), label: None });
    }
    for &l in &att.lambda {
        let f = l.max(0.0).sqrt() / two_pi;
        modes.push(Mode { kind: ModeKind::Attachment, frequency_hz: f, damping_ratio: opts.damping_above_band, label: None });
    }

    // Name the global modes among the kept elastic ones.
    let mut named = Vec::new();
    for shape in GlobalShape::ALL {
        let r = reference_field(shape, &fr.model.nodes);
        let mac = mac_m(m.as_ref(), phi_e.as_ref(), &r);
        let (j, &best) = mac.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1)).expect("kept modes");
        let mode = n_rigid + j;
        modes[mode].label = Some(shape.label().to_string());
        named.push(NamedMode { shape, mode, frequency_hz: modes[mode].frequency_hz, mac: best });
    }

    progress("modal stress coefficients and the modal file");
    let gm = basis.transpose() * crate::sparse::Csr::from_dense(m.as_ref()).mul(basis.as_ref());
    let gk = basis.transpose() * crate::sparse::Csr::from_dense(k.as_ref()).mul(basis.as_ref());
    let to_rows = |a: &Mat<f64>| (0..a.nrows()).map(|i| (0..a.ncols()).map(|j| a[(i, j)]).collect()).collect();
    let mut gk_rows: Vec<Vec<f64>> = to_rows(&gk);
    // Rigid modes are exactly rigid; their K-products are pure round-off of the assembled K.
    for i in 0..nm {
        for j in 0..nm {
            if i < n_rigid || j < n_rigid {
                gk_rows[i][j] = 0.0;
            }
        }
    }
    let points = fr
        .points
        .iter()
        .map(|p| Point {
            name: p.name.clone(),
            role: match p.role {
                PointRole::Contact => modal_file::PointRole::Contact,
                PointRole::Measuring => modal_file::PointRole::Measuring,
            },
            position: fr.model.nodes[p.node],
            load_directions: p.load_directions.iter().map(|&d| ["x", "y", "z"][d].to_string()).collect(),
            direction: p.measure_direction.map(|d| ["x", "y", "z"][d].to_string()),
            shape: [0, 1, 2].map(|d| (0..nm).map(|j| basis[(6 * p.node + d, j)]).collect()),
        })
        .collect();
    let mut gauges = Vec::new();
    for g in &fr.gauges {
        let s = gauge_functional(&fr.model, g).map_err(BuildError::Other)?;
        let member = serde_json::to_value(fr.model.beams[g.beam].member).ok().and_then(|v| v.as_str().map(String::from)).unwrap_or_default();
        gauges.push(Gauge {
            name: g.name.clone(),
            description: g.description.clone(),
            position: gauge_position(&fr.model, g),
            member,
            fiber: g.fiber,
            calibration_factor: g.calibration_factor,
            stress_coefficients: modal_coefficients(&s, basis.as_ref()),
        });
    }
    let parameters = serde_json::to_value(opts).map_err(|e| BuildError::Other(e.to_string()))?;
    let file = ModalFile {
        format: modal_file::FORMAT.into(),
        version: modal_file::VERSION,
        description: format!(
            "C70E gondola body, {} ({:.0} kg cargo): {} rigid, {} free-free elastic (≤ {} Hz), {} attachment modes; frame {} nodes, {} DOF",
            if opts.cargo.mass > 0.0 { "loaded" } else { "empty" },
            opts.cargo.mass,
            n_rigid,
            n_elastic,
            opts.max_frequency_hz,
            n_att,
            fr.model.nodes.len(),
            n
        ),
        units: Units::si(),
        modes,
        generalized_mass: to_rows(&gm),
        generalized_stiffness: gk_rows,
        points,
        gauges,
        rigid_body: rb.clone(),
        provenance: Provenance { generator: format!("carbody {}", env!("CARGO_PKG_VERSION")), parameters, sha256: String::new() },
    };
    let mut file = file;
    file.provenance.sha256 = file.content_hash().map_err(|e| BuildError::Other(e.to_string()))?;
    lap("stress + file", &mut t, &mut timings);
    Ok(ModalBuild { n_refined: n_refine, frame: fr, k, m, full, basis, n_rigid, n_elastic, n_attachment: n_att, rigid_body: rb, named, file, timings })
}
