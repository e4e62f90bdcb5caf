//! Packaging and fmpy 0.3.32 as judge: archive layout and determinism, the shared library's symbols and
//! dependencies, `fmpy validate` on every packaged FMU, fmpy simulations of rr_msd against exact references, and
//! FMU2Slave state handling.
mod fmi_common;
use fmi_common::*;
use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};
use std::process::Command;

fn python(script: &str, args: &[&Path]) -> serde_json::Value {
    let py = railrig_tests::require_python();
    let script = railrig_tests::workspace_root().join("tests/python").join(script);
    let out = Command::new(py).arg(&script).args(args).output().expect("run python");
    assert!(out.status.success(), "{} failed:\n{}", script.display(), String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("{e}: {}", String::from_utf8_lossy(&out.stdout)))
}

fn f(v: &serde_json::Value, case: &str, key: &str) -> f64 {
    v[case][key].as_f64().unwrap_or_else(|| panic!("{case}.{key} missing in {v}"))
}

#[test]
fn archives_are_deterministic_with_the_fmi_layout() {
    let root = railrig_tests::workspace_root();
    let a = root.join("target/fmu-test/determinism-a");
    let b = root.join("target/fmu-test/determinism-b");
    let pa = railrig::package::package_selected(&root, &a, Some(&["rr_msd"])).unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1100)); // a timestamp leaking in would now differ
    railrig::package::package_selected(&root, &b, Some(&["rr_msd"])).unwrap();
    let (fa, fb) = (std::fs::read(a.join("rr_msd.fmu")).unwrap(), std::fs::read(b.join("rr_msd.fmu")).unwrap());
    assert_eq!(fa, fb, "two packagings of the same inputs differ");
    assert_eq!(
        pa[0].entries,
        ["binaries/linux64/rr_msd.so", "documentation/index.html", "modelDescription.xml", "resources/parameters.txt"]
    );
    let mut z = zip::ZipArchive::new(std::io::Cursor::new(fa)).unwrap();
    for i in 0..z.len() {
        let e = z.by_index(i).unwrap();
        assert!(!e.name().contains('\\'));
        let t = e.last_modified().unwrap();
        assert_eq!((t.year(), t.month(), t.day(), t.hour(), t.minute()), (1980, 1, 1, 0, 0), "{}", e.name());
    }
    // the packaged resources and the documentation say what the model says
    let html = String::from_utf8(read_entry(&mut z, "documentation/index.html")).unwrap();
    for needle in [
        "<code>F</code>",
        "<td>N</td>",
        "<code>k</code>",
        "<td>800</td>",
        "canInterpolateInputs: true",
        "maxOutputDerivativeOrder: 2",
    ] {
        assert!(html.contains(needle), "index.html lacks {needle}");
    }
    let res = read_entry(&mut z, "resources/parameters.txt");
    assert_eq!(res, std::fs::read(rr_msd::resources_dir().join("parameters.txt")).unwrap());
}

fn read_entry(z: &mut zip::ZipArchive<std::io::Cursor<Vec<u8>>>, name: &str) -> Vec<u8> {
    let mut v = Vec::new();
    std::io::Read::read_to_end(&mut z.by_name(name).unwrap(), &mut v).unwrap();
    v
}

#[test]
fn the_library_exports_the_34_functions_and_needs_only_the_c_runtime() {
    let (_tmp, dir) = extract(&msd_fmu(), "x");
    let so = dir.join("binaries/linux64/rr_msd.so");
    let nm = Command::new("nm").args(["-D", "--defined-only"]).arg(&so).output().expect("nm (binutils)");
    let text = String::from_utf8_lossy(&nm.stdout);
    let exported: Vec<&str> =
        text.lines().filter_map(|l| l.split_whitespace().nth(2)).filter(|s| !s.starts_with('_')).collect();
    let mut fmi: Vec<&str> = exported.iter().copied().filter(|s| s.starts_with("fmi2")).collect();
    fmi.sort();
    let mut want = fmi_export::ffi::FMI2_CS_FUNCTIONS.to_vec();
    want.sort();
    assert_eq!(fmi, want);
    let mut others: Vec<&str> = exported.iter().copied().filter(|s| !s.starts_with("fmi2")).collect();
    others.sort();
    // the packager's describe entry and the one-FMU-per-link marker (a byte of data, see export_fmu!)
    assert_eq!(
        others,
        ["RAILRIG_EXPORT_FMU_ONCE_PER_LINK__SEE_DOCS_FMI_EXPORT_MD", "railrig_fmu_describe"],
        "unexpected exports"
    );
    let re = Command::new("readelf").arg("-d").arg(&so).output().expect("readelf (binutils)");
    let needed: Vec<String> = String::from_utf8_lossy(&re.stdout)
        .lines()
        .filter(|l| l.contains("(NEEDED)"))
        .filter_map(|l| l.split('[').nth(1).map(|s| s.trim_end_matches(']').to_string()))
        .collect();
    // glibc's own libraries (libc, libm, the loader, and on older glibc libpthread/libdl) plus libgcc_s
    let c_runtime =
        ["libc.so.6", "libm.so.6", "libgcc_s.so.1", "ld-linux-x86-64.so.2", "libpthread.so.0", "libdl.so.2"];
    assert!(needed.iter().all(|n| c_runtime.contains(&n.as_str())), "needs more than the C runtime: {needed:?}");
    assert!(needed.contains(&"libc.so.6".to_string()));
    let ldd = Command::new("ldd").arg(&so).output().expect("ldd");
    assert!(!String::from_utf8_lossy(&ldd.stdout).contains("not found"));
}

#[test]
fn fmpy_validate_finds_no_problem_in_any_packaged_fmu() {
    let root = railrig_tests::workspace_root();
    let out = root.join("target/fmu-test/all");
    let written = railrig::package::package_all(&root, &out).expect("packaging every FMU crate");
    let files: Vec<PathBuf> = written.iter().map(|p| p.path.clone()).collect();
    assert!(files.iter().any(|p| p.ends_with("rr_msd.fmu")));
    let refs: Vec<&Path> = files.iter().map(PathBuf::as_path).collect();
    let problems: HashMap<String, Vec<String>> = serde_json::from_value(python("fmi_validate.py", &refs)).unwrap();
    assert_eq!(problems.len(), files.len());
    let bad: BTreeMap<_, _> = problems.into_iter().filter(|(_, p)| !p.is_empty()).collect();
    assert!(bad.is_empty(), "fmpy validate: {bad:#?}");
    // and our own reader + rule checker agree
    for f in &files {
        let (_tmp, dir) = extract(f, "v");
        let md =
            modeldesc::ModelDescription::parse(&std::fs::read_to_string(dir.join("modelDescription.xml")).unwrap())
                .unwrap();
        assert!(md.check().is_empty(), "{}: {:?}", f.display(), md.check());
    }
}

/// Bounds: the FMU integrates the linear ODE exactly for the affine force of each step, so against scipy's
/// matrix-exponential discretisation of the same forcing only rounding remains: |Δx| ≤ 1e-12 m and |Δv| ≤ 1e-10
/// m/s on amplitudes of 0.01–0.09 m over 2000 steps; against solve_ivp (rtol 1e-12) |Δx| ≤ 1e-9 m.
#[test]
fn fmpy_simulations_match_the_exact_solution() {
    let r = python("fmi_simulate.py", &[&msd_fmu()]);
    assert_eq!(r["free"]["n"], 2001);
    assert_eq!(f(&r, "free", "t_end"), 2.0);
    assert_eq!(r["free"]["steps"], 2000);
    for case in ["free", "sine_held", "sine_interpolated"] {
        assert!(f(&r, case, "dx_exact") <= 1e-12, "{case}: {r}");
        assert!(f(&r, case, "dv_exact") <= 1e-10, "{case}: {r}");
        assert!(f(&r, case, "amplitude") >= 0.01, "{case}: the test must move the mass");
    }
    for case in ["free", "sine_interpolated"] {
        assert!(f(&r, case, "dx_smooth") <= 1e-9, "{case}: {r}");
    }
    // interpolating the input matters: holding it instead is off by ~1e-3 m
    assert!(f(&r, "sine_interpolated", "dx_held_vs_interpolated") > 1e-4, "{r}");
    // the Rust analytic solution agrees with fmpy's run of the FMU at t = 2 s
    let p = rr_msd::Params { m: 2.0, k: 800.0, c: 4.0 };
    let (x, _) = rr_msd::response(&p, 0.01, 0.0, 0.0, 0.0, 2.0);
    let x_fmpy = python_free_x_end();
    assert!((x - x_fmpy).abs() <= 1e-12, "{x} vs {x_fmpy}");
}

fn python_free_x_end() -> f64 {
    let py = railrig_tests::require_python();
    let code = "import sys, fmpy; r = fmpy.simulate_fmu(sys.argv[1], stop_time=2.0, output_interval=1e-3, output=['x']); print(repr(float(r['x'][-1])))";
    let out = Command::new(py).args(["-c", code]).arg(msd_fmu()).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8_lossy(&out.stdout).trim().parse().unwrap()
}

#[test]
fn fmpy_slave_instances_states_and_reset_reproduce_outputs() {
    let r = python("fmi_slave.py", &[&msd_fmu()]);
    for key in ["restore_same_instance", "moved_to_other_instance", "reset_a", "reset_b"] {
        assert_eq!(r[key].as_f64(), Some(0.0), "{key}: {r}");
    }
    // the two instances really ran different systems side by side
    assert!(r["a_differs_from_b"].as_f64().unwrap() > 1.0, "{r}");
    assert!(r["blob_bytes"].as_u64().unwrap() > 100);
}
