//! The damage of one rig pass with the residue closed by repetition is what each pass adds to a
//! long repeated record: checked against the Python `rainflow` package (ASTM E1049, the project's
//! .venv, scripts/setup-venv.sh) counting the record repeated K and K + 1 times. The signal is
//! quantised like int16 RPC III data, so equal ranges (ties) occur, which is where a residue
//! closure can count cycles twice.
use signals::{ChannelInfo, TimeHistory};
use std::path::PathBuf;
use std::process::Command;

fn python() -> PathBuf {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let py = root.join(".venv/bin/python");
    assert!(
        py.exists(),
        "{} is missing: run `bash scripts/setup-venv.sh` (it installs the `rainflow` package)",
        py.display()
    );
    py
}

#[test]
fn residue_closure_matches_the_rainflow_package_on_a_repeated_record() {
    let d = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("railrig_fatigue_py");
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    let mut s = 987654321u64;
    let x: Vec<f64> = (0..4000)
        .map(|i| {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            let r = (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            (25.0 * r + 40.0 * (i as f64 * 0.02).sin() + 10.0 * (i as f64 * 0.003).cos()).round()
        })
        .collect();
    let rec = d.join("pass.csv");
    TimeHistory::new(0.01, vec![ChannelInfo::new("SZ1", "MPa")], vec![x.clone()]).unwrap().write(&rec).unwrap();
    // Σ n·S³ of the record repeated 31 times minus 30 times, counted by the `rainflow` package.
    let script = r#"
import csv, math, sys, rainflow
rows = [r for r in csv.reader(open(sys.argv[1])) if r and not r[0].startswith('#')][1:]
x = [float(r[1]) for r in rows]
s3 = lambda seq: math.fsum(n * rng ** 3 for rng, n in rainflow.count_cycles(seq))
print(repr(s3(x * 31) - s3(x * 30)))
"#;
    let o = Command::new(python()).args(["-c", script, rec.to_str().unwrap()]).output().unwrap();
    assert!(o.status.success(), "python: {}", String::from_utf8_lossy(&o.stderr));
    let py: f64 = String::from_utf8_lossy(&o.stdout).trim().parse().unwrap();
    // railrig fatigue on Basquin S = 1 at N = 1, m = 3: the damage is Σ n·S³.
    let o = Command::new(env!("CARGO_BIN_EXE_railrig"))
        .args([
            "fatigue",
            rec.to_str().unwrap(),
            rec.to_str().unwrap(),
            "--sn",
            "basquin:1,1,3",
            "--speed-kmh",
            "80",
            "--repeats",
            "1",
            "--json",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let ours = v["blocks"][0]["channels"][0]["damage_rig"].as_f64().unwrap();
    assert!((ours - py).abs() <= 1e-9 * py, "per pass: railrig {ours}, rainflow package {py}");
    // The same record as line and response: equivalent mileage = passes · km exactly.
    assert!((v["points"][0]["mileage_ratio"].as_f64().unwrap() - 1.0).abs() < 1e-15);
}
