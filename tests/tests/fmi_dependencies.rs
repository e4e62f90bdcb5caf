//! Output dependencies declared once on `Var` (`depends_on_as`, `no_feedthrough`, `initial_depends_on`), end to
//! end: they are in the packaged modelDescription.xml of the test FMUs, `modeldesc`'s checker and
//! `fmpy validate` accept the files, and the master's Gauss-Seidel ordering now opens a mass–coupler–mass loop
//! of the real FMUs at the mass (no direct feedthrough) instead of refusing it as an algebraic loop — with the
//! coupled result converging to the exact two-mass solution. Stripping the declarations from the same FMUs
//! brings the refusal back (so the declarations, not something else, are what the master reads).
mod fmi_common;
use cosim::coupling::InputApprox;
use cosim::error::MasterError;
use cosim::execution::{AlgorithmChoice, Execution, Options};
use cosim::system::SystemStructure;
use cosim::time::{Duration, Time};
use fmi_common::extract;
use modeldesc::{DependencyKind, ModelDescription};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

const CRATES: [&str; 4] = ["rr_msd", "rr_mass", "rr_coupler", "rr_gain"];

fn packaged() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let root = railrig_tests::workspace_root();
        let out = root.join("target/fmu-test/fmi_dependencies");
        railrig::package::package_selected(&root, &out, Some(&CRATES)).expect("packaging the test FMUs");
        out
    })
}

fn fmu(id: &str) -> PathBuf {
    packaged().join(format!("{id}.fmu"))
}

fn model_description(fmu: &Path) -> ModelDescription {
    let (_tmp, dir) = extract(fmu, "md");
    ModelDescription::parse(&std::fs::read_to_string(dir.join("modelDescription.xml")).unwrap()).unwrap()
}

/// Output name → (names it depends on, dependenciesKind) as the file says; `None`: attribute absent.
type Deps = Option<(Vec<String>, Option<Vec<DependencyKind>>)>;
fn deps(md: &ModelDescription, initial: bool) -> HashMap<String, Deps> {
    let list = if initial { &md.model_structure.initial_unknowns } else { &md.model_structure.outputs };
    let name = |i: u32| md.variable_at(i).unwrap().name.clone();
    list.iter()
        .map(|u| {
            (
                name(u.index),
                u.dependencies.as_ref().map(|d| (d.iter().map(|&i| name(i)).collect(), u.dependencies_kind.clone())),
            )
        })
        .collect()
}

fn on(names: &[&str], kind: Option<DependencyKind>) -> Deps {
    Some((names.iter().map(|s| s.to_string()).collect(), kind.map(|k| vec![k; names.len()])))
}

#[test]
fn the_packaged_test_fmus_carry_their_true_dependencies_and_pass_both_checkers() {
    use DependencyKind::Fixed;
    let want: [(&str, Vec<(&str, Deps)>); 4] = [
        (
            "rr_msd",
            vec![("x", on(&[], None)), ("v", on(&[], None)), ("a", on(&["F"], Some(Fixed))), ("steps", on(&[], None))],
        ),
        ("rr_mass", vec![("x", on(&[], None)), ("v", on(&[], None)), ("a", on(&["F"], Some(Fixed)))]),
        ("rr_coupler", vec![("F", on(&["x1", "v1"], Some(Fixed))), ("x", on(&[], None)), ("v", on(&[], None))]),
        ("rr_gain", vec![("y", on(&["u"], Some(Fixed)))]),
    ];
    for (id, outputs) in &want {
        let md = model_description(&fmu(id));
        assert!(md.check().is_empty(), "{id}: {:?}", md.check());
        let got = deps(&md, false);
        assert_eq!(got.len(), outputs.len(), "{id}: outputs {got:?}");
        for (out, d) in outputs {
            assert_eq!(&got[*out], d, "{id}.{out}");
        }
    }
    // initialization: the states start from their parameters, the acceleration from everything it is made of
    let msd = deps(&model_description(&fmu("rr_msd")), true);
    assert_eq!(msd["x"], on(&["x0"], None));
    assert_eq!(msd["a"], on(&["F", "m", "k", "c", "x0", "v0", "gravity"], None));
    assert_eq!(msd["steps"], on(&[], None));
    let coupler = deps(&model_description(&fmu("rr_coupler")), true);
    assert_eq!(coupler["F"], on(&["x1", "v1", "k_c", "d_c", "x0", "v0"], None));

    // fmpy 0.3.32 (XSD + model-structure checks) as the independent judge
    let py = railrig_tests::require_python();
    let script = railrig_tests::workspace_root().join("tests/python/fmi_validate.py");
    let files: Vec<PathBuf> = CRATES.iter().map(|c| fmu(c)).collect();
    let out = Command::new(py).arg(script).args(&files).output().expect("run python");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let problems: HashMap<String, Vec<String>> = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(problems.len(), files.len());
    for (f, p) in problems {
        assert!(p.is_empty(), "fmpy validate {f}: {p:?}");
    }
}

// The two-mass system of the master's stability tests (docs/master.md): body 1 = rr_mass (force in, x/v out), body 2 =
// rr_coupler (x1/v1 in, spring force out). m1 = m2 = 1 kg, coupling k_c, ground springs 0.01·k_c.
const KC: f64 = 1e3;
const DC: f64 = 2.0;
const KG: f64 = 0.01 * KC;
const DG: f64 = 0.1;
const X0: f64 = 0.01;

fn two_mass(mass: &Path, coupler: &Path) -> SystemStructure {
    let mut s = SystemStructure { name: "two_mass".into(), ..Default::default() };
    s.add_component("mass", mass).real("m", 1.0).real("k", KG).real("c", DG).real("x0", X0);
    s.add_component("spring", coupler).real("m", 1.0).real("k_g", KG).real("d_g", DG).real("k_c", KC).real("d_c", DC);
    s.connect("spring.F", "mass.F");
    s.connect("mass.x", "spring.x1");
    s.connect("mass.v", "spring.v1");
    s
}

/// x1(t), x2(t) of the coupled linear system by RK4 at `n` substeps per `h` (the reference; RK4's error at
/// h/n = 1e-6 s is ~1e-16 relative here).
fn reference(h: f64, steps: usize, n: usize) -> Vec<(f64, f64)> {
    let f = |s: [f64; 4]| {
        let [x1, v1, x2, v2] = s;
        let fc = KC * (x2 - x1) + DC * (v2 - v1);
        [v1, fc - KG * x1 - DG * v1, v2, -fc - KG * x2 - DG * v2]
    };
    let (mut s, dt, mut out) = ([X0, 0.0, 0.0, 0.0], h / n as f64, Vec::with_capacity(steps));
    let add = |a: [f64; 4], b: [f64; 4], k: f64| std::array::from_fn::<f64, 4, _>(|i| a[i] + k * b[i]);
    for _ in 0..steps {
        for _ in 0..n {
            let k1 = f(s);
            let k2 = f(add(s, k1, dt / 2.0));
            let k3 = f(add(s, k2, dt / 2.0));
            let k4 = f(add(s, k3, dt));
            s = std::array::from_fn(|i| s[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
        }
        out.push((s[0], s[2]));
    }
    out
}

/// Max |x − x_ref| of both bodies over 0.5 s of Gauss-Seidel at step `h`.
fn gauss_seidel_error(sys: &SystemStructure, h_ns: i64) -> f64 {
    let steps = (500_000_000 / h_ns) as usize;
    let opts =
        Options::new(Time(0), Time(500_000_000), Duration(h_ns), AlgorithmChoice::GaussSeidel(InputApprox::Linear));
    let mut ex = Execution::new(sys, opts).expect("Gauss-Seidel accepts the loop");
    ex.initialize().unwrap();
    let (p1, p2) = (ex.probe("mass.x").unwrap().clone(), ex.probe("spring.x").unwrap().clone());
    let r = reference(h_ns as f64 * 1e-9, steps, (h_ns / 1000) as usize);
    let mut err = 0.0f64;
    for (x1, x2) in r {
        ex.step().unwrap();
        err = err.max((ex.value(&p1) - x1).abs()).max((ex.value(&p2) - x2).abs());
    }
    err
}

#[test]
fn gauss_seidel_opens_the_mass_coupler_loop_at_the_mass_and_converges_to_the_exact_motion() {
    let sys = two_mass(&fmu("rr_mass"), &fmu("rr_coupler"));
    // ω_c = √(2·k_c) ≈ 44.7 rad/s: h·ω_c = 0.045 and 0.022
    let (e1, e2) = (gauss_seidel_error(&sys, 1_000_000), gauss_seidel_error(&sys, 500_000));
    // Gauss-Seidel with interpolated inputs is a second-order coupling: the error is of order (h·ω_c)²·x0
    // (2.0e-5 m at h = 1 ms; measured 8.7e-6 m) and falls 4× per halving of h (measured order 2.00). Inputs
    // the master failed to deliver, or a wrong order, would leave an error that does not shrink like that.
    let bound = (1e-3 * (2.0 * KC).sqrt()).powi(2) * X0;
    assert!(e1 < bound, "error {e1} m at h = 1 ms, bound {bound} m");
    let order = (e1 / e2).log2();
    assert!(order > 1.8, "observed order {order} (errors {e1}, {e2})");
    eprintln!("Gauss-Seidel mass–coupler: max error {e1:.3e} m (h = 1 ms), {e2:.3e} m (h = 0.5 ms), order {order:.2}");
}

/// The same FMU with every `dependencies` attribute removed (what the layer wrote before outputs could declare
/// them): "every output may depend on every input".
fn without_declarations(src: &Path, dst: &Path) {
    let (_tmp, dir) = extract(src, "strip");
    let p = dir.join("modelDescription.xml");
    let mut md = ModelDescription::parse(&std::fs::read_to_string(&p).unwrap()).unwrap();
    for u in md.model_structure.outputs.iter_mut().chain(md.model_structure.initial_unknowns.iter_mut()) {
        u.dependencies = None;
        u.dependencies_kind = None;
    }
    std::fs::write(&p, md.to_xml()).unwrap();
    let entries = railrig::package::archive::read_tree(&dir).unwrap();
    let entries = entries.into_iter().map(|(n, b)| (n.clone(), b, n.starts_with("binaries/"))).collect();
    railrig::package::archive::write_zip(dst, entries).unwrap();
}

#[test]
fn without_the_declarations_or_with_true_feedthrough_the_loop_is_refused() {
    let opts = || {
        Options::new(Time(0), Time(10_000_000), Duration(1_000_000), AlgorithmChoice::GaussSeidel(InputApprox::Linear))
    };
    let tmp = tempfile::tempdir().unwrap();
    let (m, c) = (tmp.path().join("rr_mass.fmu"), tmp.path().join("rr_coupler.fmu"));
    without_declarations(&fmu("rr_mass"), &m);
    without_declarations(&fmu("rr_coupler"), &c);
    match Execution::new(&two_mass(&m, &c), opts()) {
        Err(MasterError::AlgebraicLoop { cycle }) => {
            assert!(cycle.contains("mass") && cycle.contains("spring"), "{cycle}")
        }
        Err(e) => panic!("expected an algebraic loop, got {e}"),
        Ok(_) => panic!("undeclared dependencies must keep their old meaning (feedthrough everywhere)"),
    }
    // rr_gain declares y = k·u: a ring of two gains is a true algebraic loop
    let mut ring = SystemStructure { name: "ring".into(), ..Default::default() };
    ring.add_component("g1", fmu("rr_gain")).real("k", 0.5);
    ring.add_component("g2", fmu("rr_gain")).real("k", 0.5);
    ring.connect("g1.y", "g2.u");
    ring.connect("g2.y", "g1.u");
    assert!(matches!(Execution::new(&ring, opts()), Err(MasterError::AlgebraicLoop { .. })));
    // while Jacobi (every connection delayed) runs it
    let jacobi =
        Options::new(Time(0), Time(10_000_000), Duration(1_000_000), AlgorithmChoice::Jacobi(InputApprox::Hold));
    assert!(Execution::new(&ring, jacobi).is_ok());
}
