//! `railrig rainflow / damage / compress` end to end: the JSON they print agrees with the library,
//! the compressed file reads back, and bad input gives clear errors (exit code 2).
//! Runs the `railrig` binary that `cargo test --workspace` builds into target/debug.
use serde_json::Value;
use signals::rainflow::{self, Residue};
use signals::sn::{self, SnCurve};
use std::path::PathBuf;
use std::process::Command;

fn railrig() -> PathBuf {
    // The test binary sits in <target>/<profile>/deps/; the `railrig` binary one level up (works with any
    // CARGO_TARGET_DIR).
    let exe = std::env::current_exe().expect("test binary path");
    let p = exe.parent().and_then(|d| d.parent()).expect("target/<profile>").join("railrig");
    assert!(p.exists(), "{} missing: run `cargo build -p railrig` (cargo test --workspace builds it)", p.display());
    p
}

fn fixture() -> PathBuf {
    railrig_tests::workspace_root().join("signals/tests/fixtures/rpc3/SignalExample.rsp")
}

fn run_json(args: &[&str]) -> Value {
    let o = Command::new(railrig()).args(args).output().unwrap();
    assert!(o.status.success(), "railrig {args:?}: {}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

fn run_err(args: &[&str]) -> String {
    let o = Command::new(railrig()).args(args).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "railrig {args:?} should fail");
    String::from_utf8_lossy(&o.stderr).to_string()
}

#[test]
fn rainflow_and_damage_json_agree_with_the_library() {
    let f = fixture();
    let (th, _) = signals::rpc3::read(&f).unwrap();
    let j = run_json(&["rainflow", f.to_str().unwrap(), "--channel", "ACC_76zGlob", "--json", "--table", "3"]);
    let c = &j["channels"][0];
    let x = &th.data[th.channel_index("ACC_76zGlob").unwrap()];
    let cyc = rainflow::count(x, 0.0, Residue::Half);
    let s = rainflow::Summary::of(&cyc);
    assert_eq!(c["full"].as_u64().unwrap(), s.full);
    assert_eq!(c["half"].as_u64().unwrap(), s.half);
    assert_eq!(c["max_range"].as_f64().unwrap(), s.max_range);
    let hist: f64 = c["histogram"]["counts"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).sum();
    assert_eq!(hist, s.full as f64 + 0.5 * s.half as f64);
    assert_eq!(c["largest"].as_array().unwrap().len(), 3);
    assert_eq!(c["largest"][0]["range"].as_f64().unwrap(), s.max_range);

    let j = run_json(&["damage", f.to_str().unwrap(), "--sn", "en1993:71", "--json"]);
    assert_eq!(j["channels"].as_array().unwrap().len(), 5);
    for (k, ch) in j["channels"].as_array().unwrap().iter().enumerate() {
        let d = sn::damage(&rainflow::count(&th.data[k], 0.0, Residue::Half), &SnCurve::en1993(71.0), None);
        let got = ch["damage"].as_f64().unwrap();
        assert!((got - d).abs() <= 1e-12 * d.max(1e-300), "{}: {got} vs {d}", ch["name"]);
    }
}

/// 200 s, 3 channels: bursts in quiet noise, written as CSV.
fn burst_csv(dir: &std::path::Path) -> PathBuf {
    let n = 100_000;
    let mut st = 12345u64;
    let mut noise = move || {
        st = st.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((st >> 11) as f64 / (1u64 << 53) as f64) - 0.5
    };
    let mut data = vec![vec![0.0; n]; 3];
    for c in 0..3 {
        let mut y = 0.0;
        for i in 0..n {
            y = 0.95 * y + noise(); // quiet AR(1) noise, ranges well below the gates
            data[c][i] = y * [1.0, 1.0, 0.05][c];
        }
    }
    for b in 0..5 {
        let s0 = 10_000 + b * 18_000;
        for i in 0..1000 {
            let t = i as f64 / 500.0;
            let w = (std::f64::consts::TAU * 2.0 * t).sin();
            data[0][s0 + i] += 40.0 * w;
            data[1][s0 + i + 20] += 35.0 * w;
            data[2][s0 + i + 10] += 3.0 * w;
        }
    }
    let th = signals::TimeHistory::new(
        0.002,
        vec![
            signals::ChannelInfo::new("SZ121", "MPa"),
            signals::ChannelInfo::new("SH1", "MPa"),
            signals::ChannelInfo::new("AZN11", "m/s^2"),
        ],
        data,
    )
    .unwrap();
    let p = dir.join("line.csv");
    th.write(&p).unwrap();
    p
}

#[test]
fn compress_with_case_file_writes_a_readable_target() {
    let dir = tempfile::tempdir().unwrap();
    let csv = burst_csv(dir.path());
    let case = dir.path().join("case.toml");
    std::fs::write(
        &case,
        r#"
[compress]
repeats = 734
sweep = [23, 29, 36]

[defaults]
sn = "en1993:71"
other_gate = "fraction:0.2"

[channels.SZ121]
sn = "en1993:56"
"#,
    )
    .unwrap();
    let out = dir.path().join("target.rsp");
    let j = run_json(&[
        "compress",
        csv.to_str().unwrap(),
        "--case",
        case.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    let after = j["samples_after"].as_u64().unwrap();
    assert!(after < 6000 && after > 5000, "kept {after} samples for 5 × 1000-sample bursts");
    assert_eq!(j["channels"][0]["sn"], "en1993:56");
    assert!((j["channels"][0]["threshold_tensile"].as_f64().unwrap() - 22.66).abs() < 0.01);
    assert!((j["channels"][1]["threshold_tensile"].as_f64().unwrap() - 28.73).abs() < 0.01);
    for c in 0..2 {
        let r = j["channels"][c]["retention"].as_f64().unwrap();
        assert!((0.99..=1.01).contains(&r), "retention {r}");
    }
    assert_eq!(j["sweep"].as_array().unwrap().len(), 3);
    assert!((j["test_time_h"].as_f64().unwrap() - 734.0 * j["duration_after_h"].as_f64().unwrap()).abs() < 1e-9);
    // The written RPC III file holds exactly the compressed samples, extremes intact.
    let (back, _) = signals::rpc3::read(&out).unwrap();
    assert_eq!(back.len() as u64, after);
    let orig = signals::TimeHistory::read(&csv).unwrap();
    let mx = |v: &[f64]| v.iter().cloned().fold(f64::MIN, f64::max);
    assert!((mx(&back.data[0]) - mx(&orig.data[0])).abs() < 1e-5 * mx(&orig.data[0]));
}

#[test]
fn bad_input_gives_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let csv = burst_csv(dir.path());
    let case = dir.path().join("bad.toml");
    std::fs::write(&case, "[channels.SZ121]\nsn = \"en1993:56\"\ngaet = \"cutoff\"\n").unwrap();
    let e = run_err(&["compress", csv.to_str().unwrap(), "--case", case.to_str().unwrap()]);
    assert!(e.contains("bad.toml") && e.contains("gaet"), "{e}");
    std::fs::write(&case, "[channels.NOPE]\ngate = \"range:3\"\n").unwrap();
    let e = run_err(&["compress", csv.to_str().unwrap(), "--case", case.to_str().unwrap(), "--sn", "en1993:71"]);
    assert!(e.contains("[channels.NOPE]"), "{e}");
    std::fs::write(&case, "[channels.SZ121]\nsn = \"en1993:fifty\"\n").unwrap();
    let e = run_err(&["compress", csv.to_str().unwrap(), "--case", case.to_str().unwrap()]);
    assert!(e.contains("channels.SZ121.sn") && e.contains("'fifty' is not a number"), "{e}");
    let e = run_err(&["rainflow", csv.to_str().unwrap(), "--channel", "XX"]);
    assert!(e.contains("no channel named 'XX'"), "{e}");
    let broken = dir.path().join("broken.rsp");
    std::fs::write(&broken, &std::fs::read(fixture()).unwrap()[..20000]).unwrap();
    let e = run_err(&["damage", broken.to_str().unwrap(), "--sn", "en1993:71"]);
    assert!(e.contains("broken.rsp") && e.contains("truncated"), "{e}");
}

/// One case file holds every command's tables: compress and noise both read it; a typo'd table
/// name is refused by both, by name.
#[test]
fn one_case_file_serves_compress_and_noise() {
    let dir = tempfile::tempdir().unwrap();
    let csv = burst_csv(dir.path());
    let case = dir.path().join("case.toml");
    let text = r#"
[compress]
repeats = 10

[defaults]
sn = "en1993:71"

[preprocess]
band = [0.5, 40.0, 2.0]
dezero = "mean"

[preprocess.invalid]
spike_k = 12.0

[noise]
dt = 0.002
duration_s = 20.0
rms_m = [0.001, 0.002]

[limits]
disp_m = 0.075
"#;
    std::fs::write(&case, text).unwrap();
    let j = run_json(&["compress", csv.to_str().unwrap(), "--case", case.to_str().unwrap(), "--json"]);
    assert_eq!(j["repeats"].as_f64(), Some(10.0));
    assert_eq!(j["preprocess"]["band"][1].as_f64(), Some(40.0));
    assert!(j["preprocess"]["band_taps"].as_u64().unwrap() > 1000);
    assert_eq!(j["preprocess"]["samples_before"].as_u64(), Some(100_000));
    let drv = dir.path().join("noise.drv");
    let o = Command::new(railrig())
        .args(["noise", "--case", case.to_str().unwrap(), "--out", drv.to_str().unwrap(), "--json"])
        .output()
        .unwrap();
    assert!(o.status.success(), "noise: {}", String::from_utf8_lossy(&o.stderr));
    let (noise, _) = signals::rpc3::read(&drv).unwrap();
    assert_eq!((noise.channels.len(), noise.len()), (2, 10_000));
    // A typo'd table: both commands name it and the known tables.
    std::fs::write(&case, text.replace("[compress]", "[compres]")).unwrap();
    let e = run_err(&["compress", csv.to_str().unwrap(), "--case", case.to_str().unwrap()]);
    assert!(
        e.contains("case.toml") && e.contains("[compres] (did you mean [compress]?)") && e.contains("[limits]"),
        "{e}"
    );
    let o = Command::new(railrig())
        .args(["noise", "--case", case.to_str().unwrap(), "--out", drv.to_str().unwrap()])
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && e.contains("[compres] (did you mean [compress]?)"), "{e}");
}

/// `railrig compress` with preprocessing streams the file through the same pipeline as the
/// library's in-memory steps: the same samples are cut, the same compressed record comes out.
#[test]
fn compress_streams_preprocessing_like_the_library() {
    let dir = tempfile::tempdir().unwrap();
    let csv = burst_csv(dir.path());
    let mut th = signals::TimeHistory::read(&csv).unwrap();
    th.data[1][30_000] = f64::NAN;
    th.data[0][50_000] += 300.0; // a spike
    let csv2 = dir.path().join("defects.csv");
    th.write(&csv2).unwrap();
    let th = signals::TimeHistory::read(&csv2).unwrap(); // as the CLI sees it (CSV digits)
    let out = dir.path().join("out.csv");
    let j = run_json(&[
        "compress",
        csv2.to_str().unwrap(),
        "--sn",
        "en1993:71",
        "--remove-invalid",
        "--dezero",
        "static:1",
        "--band",
        "0.5,40,2",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    let steps = signals::preprocess::Steps {
        invalid: Some(Default::default()),
        dezero: Some(signals::preprocess::Dezero::Static { static_s: 1.0 }),
        band: Some((0.5, 40.0, 2.0)),
        resample_dt: None,
    };
    let (pre, rep) = steps.apply(&th).unwrap();
    let removed: Vec<(u64, u64, String)> = j["preprocess"]["removed"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| (s["start"].as_u64().unwrap(), s["end"].as_u64().unwrap(), s["reason"].as_str().unwrap().to_string()))
        .collect();
    let want: Vec<(u64, u64, String)> =
        rep.removed.iter().map(|s| (s.start as u64, s.end as u64, s.reason.clone())).collect();
    assert_eq!(removed, want);
    assert!(want.iter().any(|w| w.2 == "nan") && want.iter().any(|w| w.2 == "spike"), "{want:?}");
    let curve = SnCurve::parse("en1993:71").unwrap();
    let gates = vec![
        signals::compress::ChannelGate::stress(curve.clone()),
        signals::compress::ChannelGate::stress(curve),
        signals::compress::ChannelGate::other(signals::compress::Threshold::Fraction(0.2), 5.0),
    ];
    let (lib, lrep) = signals::compress::compress(&pre, &gates, &Default::default()).unwrap();
    assert_eq!(j["samples_after"].as_u64(), Some(lrep.samples_after));
    let back = signals::TimeHistory::read(&out).unwrap();
    assert_eq!(back.len(), lib.len());
    for (a, b) in back.data.iter().flatten().zip(lib.data.iter().flatten()) {
        // CSV holds the written values to its printed digits (docs/formats.md).
        assert!((a - b).abs() <= 1e-9 * b.abs().max(1.0), "{a} vs {b}");
    }
}
