//! Support for the master's tests (`orchestrator/master/tests/master_*.rs`, and the CLI's runs of the same
//! systems in `orchestrator/tests/simulate_cli.rs`): the master test FMUs (`fmus/testkit`), built and packaged
//! once per test process by `testkit-package` (the master's tests do not depend on the application), the test
//! systems, and the project venv's python (for the libcosimpy / fmpy comparisons).
#![allow(dead_code)]
pub mod nested;
pub mod patch;
pub mod probe_system;
pub mod switches;

use cosim::system::SystemStructure;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

pub fn workspace_root() -> PathBuf {
    testkit_package::workspace_root()
}

/// `<target>/master-test-fmus`, shared by the master's and the CLI's test processes.
fn fmu_dir() -> PathBuf {
    let target = std::env::var_os("CARGO_TARGET_DIR").map(PathBuf::from);
    target.unwrap_or_else(|| workspace_root().join("target")).join("master-test-fmus")
}

/// A fresh, empty scratch folder `<target>/tmp/cosim-test/<test binary>/<name>` (names unique within a test
/// binary): the next run of the same test empties it, so scratch folders do not pile up across runs.
pub fn scratch(name: &str) -> PathBuf {
    // the test binary's name without cargo's hash suffix
    let exe = std::env::current_exe().ok().and_then(|p| {
        let stem = p.file_stem()?.to_string_lossy().into_owned();
        Some(stem.rsplit_once('-').map_or(stem.clone(), |(name, _)| name.to_string()))
    });
    let base = Path::new(env!("CARGO_TARGET_TMPDIR")).join("cosim-test");
    let d = base.join(exe.unwrap_or_else(|| "tests".into())).join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The project venv's python (`scripts/setup-venv.sh` creates it); tests needing it fail with this hint.
pub fn require_python() -> PathBuf {
    let p = workspace_root().join(".venv/bin/python");
    assert!(p.exists(), "the project venv is missing: run `bash scripts/setup-venv.sh`");
    p
}

/// Runs `tests/python/<script>` with the venv's python and returns the JSON of its stdout line marked
/// `RAILRIG_JSON` (libcosim and ecos log on stdout too); a failed run fails the test with python's stderr.
pub fn python_json<S: AsRef<std::ffi::OsStr>>(script: &str, args: impl IntoIterator<Item = S>) -> serde_json::Value {
    let path = workspace_root().join("tests/python").join(script);
    let out = std::process::Command::new(require_python()).arg(&path).args(args).output().unwrap();
    assert!(out.status.success(), "{script} failed:\n{}", String::from_utf8_lossy(&out.stderr));
    let stdout = String::from_utf8_lossy(&out.stdout);
    let line = stdout
        .lines()
        .find_map(|l| l.strip_prefix("RAILRIG_JSON "))
        .unwrap_or_else(|| panic!("no RAILRIG_JSON line from {script}:\n{stdout}"));
    serde_json::from_str(line).unwrap()
}

/// Paths of the packaged test FMUs.
#[derive(Debug, Clone)]
pub struct TestFmus {
    pub mass: PathBuf,
    pub coupler: PathBuf,
    pub gain: PathBuf,
    pub dir: PathBuf,
}

/// Builds (release) and packages rr_mass, rr_coupler and rr_gain into `<target>/master-test-fmus`, once.
pub fn test_fmus() -> &'static TestFmus {
    static FMUS: OnceLock<TestFmus> = OnceLock::new();
    FMUS.get_or_init(|| {
        let dir = fmu_dir();
        // the FMUs declare their own output dependencies (x, v of the masses are states: no feedthrough)
        testkit_package::package(&["rr_mass", "rr_coupler", "rr_gain"], &dir)
            .unwrap_or_else(|e| panic!("packaging the master test FMUs failed: {e:#}"));
        TestFmus {
            mass: dir.join("rr_mass.fmu"),
            coupler: dir.join("rr_coupler.fmu"),
            gain: dir.join("rr_gain.fmu"),
            dir,
        }
    })
}

/// The two-mass system of docs/master.md (stability): m1 = m2 = 1 kg, coupling spring `kc` with damping ratio
/// `zeta_c` (of the coupling mode, d_c = 2·ζ_c·√(k_c·m_eff), m_eff = m1·m2/(m1+m2)), ground springs
/// c_g = 0.01·k_c with ζ_g = 0.05 on each mass. Body 1 (`mass`) takes the force, body 2 (`coupler`) owns the
/// spring and takes body 1's displacement and velocity. Returns the system and ω_c = √(k_c(1/m1+1/m2)).
pub fn two_mass(f: &TestFmus, kc: f64, zeta_c: f64, x0: f64) -> (SystemStructure, f64) {
    let (m1, m2) = (1.0, 1.0);
    let m_eff = m1 * m2 / (m1 + m2);
    let dc = 2.0 * zeta_c * (kc * m_eff).sqrt();
    let kg = 0.01 * kc;
    let dg1 = 2.0 * 0.05 * (kg * m1).sqrt();
    let dg2 = 2.0 * 0.05 * (kg * m2).sqrt();
    let mut s = SystemStructure { name: "two_mass".into(), ..Default::default() };
    s.add_component("mass", &f.mass).real("m", m1).real("k", kg).real("c", dg1).real("x0", x0);
    s.add_component("spring", &f.coupler)
        .real("m", m2)
        .real("k_g", kg)
        .real("d_g", dg2)
        .real("k_c", kc)
        .real("d_c", dc);
    s.connect("spring.F", "mass.F");
    s.connect("mass.x", "spring.x1");
    s.connect("mass.v", "spring.v1");
    (s, (kc * (1.0 / m1 + 1.0 / m2)).sqrt())
}

/// Builds (release) and packages rr_switch (String ports) into `<target>/master-test-fmus`, once.
pub fn switch_fmu() -> &'static Path {
    static FMU: OnceLock<PathBuf> = OnceLock::new();
    FMU.get_or_init(|| {
        let dir = fmu_dir();
        testkit_package::package(&["rr_switch"], &dir).unwrap_or_else(|e| panic!("packaging rr_switch failed: {e:#}"));
        dir.join("rr_switch.fmu")
    })
}
