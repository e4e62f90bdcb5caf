//! `railrig rig` writes an SSP that `railrig simulate` runs, and the same archive runs in libcosimpy and in
//! ecospy with the same result. libcosim refuses an archive with SSP system-level connectors (`from_ssp_file` returns no
//! execution), so this comparison uses `--no-drive-inputs` (commands at their rest bindings); the signal compared
//! is the rig's own start transient (the bolsters' longitudinal preload taken up by their actuators, see
//! rig_assembly.rs), under Jacobi at 0.0625 ms (the Jacobi-stable step, docs/rig.md) — libcosim's algorithm.
use std::path::PathBuf;
use std::process::Command;

fn railrig() -> PathBuf {
    let exe = std::env::current_exe().expect("test binary path");
    let p = exe.parent().and_then(|d| d.parent()).expect("target/<profile>").join("railrig");
    assert!(p.exists(), "{} missing: run `cargo build -p railrig` (cargo test --workspace builds it)", p.display());
    p
}

fn fmus() -> PathBuf {
    let root = railrig_tests::workspace_root();
    let out = root.join("target/fmu-test/rig_assembly_ssp");
    railrig::package::package_selected(&root, &out, Some(&["rr_actuator", "rr_bolster", "rr_carbody"]))
        .expect("packaging");
    out
}

const STEP_NS: u64 = 62_500;
const STEPS: usize = 200;
const VARS: [&str; 6] = ["a_xl.F", "b_xr.F", "bol_a.bolster.x", "car.a.sbl.x", "car.acc.AZN11", "cpl.F"];

/// Absolute floor of the agreement bound per variable. Step sizes that differ from n·h in the last bits (2.4e-10
/// relative, docs/master.md) reach an actuator's force through its force or position loop at the scale of its
/// authority, so an actuator force gets 1e-10 of its rating (longitudinal 160 kN, coupler 3.5 MN: the coupler
/// holds the draft gear's massless head at ≈ 1e-4 N, loop residue, where 1e-9 N would be below its noise);
/// everything else 1e-9 in SI units.
fn floor(v: &str) -> f64 {
    match v {
        "cpl.F" => 1e-10 * 3.5e6,
        "a_xl.F" | "b_xr.F" => 1e-10 * 160e3,
        _ => 1e-9,
    }
}

const SCRIPT: &str = r#"
import json, os, sys, tempfile, zipfile
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimObserver import CosimObserver
ssp, step_ns, steps = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
variables = sys.argv[4:]
with tempfile.TemporaryDirectory() as d:
    with zipfile.ZipFile(ssp) as z:
        z.extractall(d)
    ex = CosimExecution.from_ssp_file(os.path.join(d, "SystemStructure.ssd"), step_size=step_ns)
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    refs = []
    for v in variables:
        comp, name = v.split(".", 1)
        i = ex.slave_index_from_instance_name(comp)
        refs.append((i, next(x.reference for x in ex.slave_variables(i) if x.name.decode() == name)))
    rows = {v: [] for v in variables}
    for n in range(steps):
        ex.step()
        for v, (i, vr) in zip(variables, refs):
            rows[v].append(obs.last_real_values(i, [vr])[0])
print("RAILRIG_JSON " + json.dumps(rows), flush=True)
"#;

#[test]
fn written_ssp_runs_in_railrig_simulate_libcosim_and_ecos_alike() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("railrig-rig-ssp");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let case = dir.join("case.toml");
    std::fs::write(&case, "[rig]\ngap_m = 1e-3\nstep_s = 6.25e-5\nalgorithm = \"jacobi\"\n").unwrap();
    let fmu_dir = fmus();
    let ssp = dir.join("rig.ssp");
    let o = Command::new(railrig())
        .args([
            "rig",
            "--case",
            case.to_str().unwrap(),
            "--fmus",
            fmu_dir.to_str().unwrap(),
            "--no-drive-inputs",
            "--json",
            "--out",
            ssp.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "railrig rig: {}", String::from_utf8_lossy(&o.stderr));
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(report["rest"]["residual"][0].as_f64().unwrap().abs() < 1e-11, "{report}");

    // railrig simulate on the archive (its base step comes from the SSP's annotation)
    let csv = dir.join("r.csv");
    let stop = format!("{}", STEPS as f64 * STEP_NS as f64 * 1e-9);
    let mut cmd = Command::new(railrig());
    cmd.args([
        "simulate",
        ssp.to_str().unwrap(),
        "--algorithm",
        "jacobi",
        "--stop",
        &stop,
        "--out",
        csv.to_str().unwrap(),
    ]);
    for v in VARS {
        cmd.args(["--var", v]);
    }
    let o = cmd.output().unwrap();
    assert!(o.status.success(), "railrig simulate: {}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let rows: Vec<Vec<f64>> = lines.map(|l| l.split(',').map(|x| x.parse().unwrap()).collect()).collect();
    assert_eq!(rows.len(), STEPS + 1);

    let script = dir.join("rig_libcosim.py");
    std::fs::write(&script, SCRIPT).unwrap();
    let mut args =
        vec![script.display().to_string(), ssp.display().to_string(), STEP_NS.to_string(), STEPS.to_string()];
    args.extend(VARS.iter().map(|s| s.to_string()));
    let out = Command::new(railrig_tests::require_python()).args(&args).output().unwrap();
    assert!(out.status.success(), "libcosimpy: {}", String::from_utf8_lossy(&out.stderr));
    let stdout = String::from_utf8_lossy(&out.stdout);
    let line = stdout.lines().find_map(|l| l.strip_prefix("RAILRIG_JSON ")).expect("no RAILRIG_JSON line");
    let lc: serde_json::Value = serde_json::from_str(line).unwrap();
    // Bound: libcosim hands the FMUs step sizes that differ from n·h in the last bits (docs/master.md: 2.4e-10
    // relative on the two-mass system); the rig's stiff links amplify that, so 1e-6 of each signal's range plus
    // an absolute floor (`floor`; the accelerations at rest are ~1e-5 m/s², differences of 1e5 N forces on 85 t).
    for v in VARS {
        let c = header.iter().position(|h| *h == v).unwrap_or_else(|| panic!("{v} not in {header:?}"));
        let ours: Vec<f64> = rows[1..].iter().map(|r| r[c]).collect();
        let theirs: Vec<f64> = lc[v].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
        assert_eq!(theirs.len(), STEPS);
        let range = ours.iter().map(|x| x.abs()).fold(0.0, f64::max);
        let diff = ours.iter().zip(&theirs).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        eprintln!(
            "{v}: max |x| {range:.3e}, max |railrig − libcosim| {diff:.3e} ({:.1e} of the range)",
            diff / range.max(f64::MIN_POSITIVE)
        );
        assert!(range > 0.0, "{v} does not move: the comparison would not test anything");
        assert!(diff <= 1e-6 * range + floor(v), "{v}: railrig and libcosim differ by {diff} (range {range})");
    }
    // ecos (ecospy), asked for the writer's parameter set (docs/master.md: ecos applies bindings only as a named
    // set): same steps, same bound
    let script = railrig_tests::workspace_root().join("tests/python/master_ecos.py");
    let mut args = vec![
        script.display().to_string(),
        ssp.display().to_string(),
        STEP_NS.to_string(),
        STEPS.to_string(),
        cosim::ssp::PARAMETER_SET.to_string(),
    ];
    args.extend(VARS.iter().map(|s| s.to_string()));
    let out = Command::new(railrig_tests::require_python()).args(&args).output().unwrap();
    assert!(out.status.success(), "ecospy: {}", String::from_utf8_lossy(&out.stderr));
    let stdout = String::from_utf8_lossy(&out.stdout);
    let line =
        stdout.lines().find_map(|l| l.strip_prefix("RAILRIG_JSON ")).expect("no RAILRIG_JSON line from master_ecos.py");
    let ec: serde_json::Value = serde_json::from_str(line).unwrap();
    assert!(ec["ecos"].is_object(), "ecospy could not run the rig: {}", ec["ecos_error"]);
    for v in VARS {
        let c = header.iter().position(|h| *h == v).unwrap();
        let ours: Vec<f64> = rows[1..].iter().map(|r| r[c]).collect();
        let theirs: Vec<f64> = ec["ecos"][v].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
        assert_eq!(theirs.len(), STEPS);
        let range = ours.iter().map(|x| x.abs()).fold(0.0, f64::max);
        let diff = ours.iter().zip(&theirs).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        eprintln!("{v}: max |railrig − ecos| {diff:.3e} ({:.1e} of the range)", diff / range.max(f64::MIN_POSITIVE));
        assert!(diff <= 1e-6 * range + floor(v), "{v}: railrig and ecos differ by {diff} (range {range})");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The written archive with its drive inputs: `railrig simulate RIG.ssp --drive D.csv` plays channel u1 into the
/// A-left vertical actuator (offset to the bolster's rest height by the SSP's LinearTransformation).
#[test]
fn simulate_plays_a_drive_file_into_the_rig() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("railrig-rig-drive");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let fmu_dir = fmus();
    let ssp = dir.join("rig.ssp");
    let o = Command::new(railrig())
        .args(["rig", "--fmus", fmu_dir.to_str().unwrap(), "--json", "--out", ssp.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "railrig rig: {}", String::from_utf8_lossy(&o.stderr));
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let z_a = report["rest"]["bolster_z"][0].as_f64().unwrap();
    let drv = dir.join("d.csv");
    let mut text = String::from("time,u1\n");
    for k in 0..=1000 {
        let t = k as f64 * 1e-3;
        text.push_str(&format!("{t},{}\n", if t >= 0.05 { 1e-3 } else { 0.0 }));
    }
    std::fs::write(&drv, text).unwrap();
    let csv = dir.join("r.csv");
    let o = Command::new(railrig())
        .args([
            "simulate",
            ssp.to_str().unwrap(),
            "--json",
            "--stop",
            "1.0",
            "--drive",
            drv.to_str().unwrap(),
            "--var",
            "bol_a.act.zl.x",
            "--out",
            csv.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "railrig simulate: {}", String::from_utf8_lossy(&o.stderr));
    // no --algorithm: the archive's master annotation names the rig's (Gauss-Seidel, linear inputs)
    let run: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!((run["algorithm"].as_str(), run["inputs"].as_str()), (Some("gauss-seidel"), Some("linear")), "{run}");
    let text = std::fs::read_to_string(&csv).unwrap();
    let last: f64 = text.lines().last().unwrap().split(',').nth(1).unwrap().parse().unwrap();
    eprintln!("zl attachment at 1 s: {:.4} mm above rest for a 1 mm drive", (last - z_a) * 1e3);
    assert!((last - z_a - 1e-3).abs() < 0.05e-3, "zl at {last} m, rest {z_a} m");
    let _ = std::fs::remove_dir_all(&dir);
}
