//! `railrig compare` on records made here: a file against itself (zero error, damage ratio 1), a
//! response with a known gain g (RMS error |g − 1| in the full and the control band, damage ratio
//! g^m on single-slope Basquin curves), the text table, and refused input.
mod cli;
use cli::{json, railrig};
use signals::{ChannelInfo, TimeHistory};
use std::path::Path;

/// Two channels of tones in 0.5–30 Hz plus an offset, 40 s at 200 Hz.
fn record(path: &Path, gain: f64) {
    let dt = 0.005;
    let w = 2.0 * std::f64::consts::PI;
    let t: Vec<f64> = (0..8000).map(|i| i as f64 * dt).collect();
    let sz: Vec<f64> = t
        .iter()
        .map(|t| {
            20.0 + gain * (30.0 * (w * 1.7 * t).sin() + 12.0 * (w * 9.3 * t + 0.3).sin() + 5.0 * (w * 23.0 * t).cos())
        })
        .collect();
    let az: Vec<f64> = t.iter().map(|t| gain * (0.8 * (w * 3.1 * t).sin() + 0.3 * (w * 17.0 * t).sin())).collect();
    let th =
        TimeHistory::new(dt, vec![ChannelInfo::new("SZ121", "MPa"), ChannelInfo::new("AZN11", "m/s^2")], vec![sz, az])
            .unwrap();
    th.write(path).unwrap();
}

#[test]
fn a_file_against_itself() {
    let d = cli::dir("compare", "self");
    let a = d.join("a.rsp");
    record(&a, 1.0);
    let v = json(&[
        "compare",
        a.to_str().unwrap(),
        a.to_str().unwrap(),
        "--sn",
        "en1993:71",
        "--sn",
        "basquin:1,1,3",
        "--json",
    ]);
    for c in v["channels"].as_array().unwrap() {
        assert_eq!(c["rms_error"].as_f64().unwrap(), 0.0, "{c}");
        assert_eq!(c["rms_error_band"].as_f64().unwrap(), 0.0, "{c}");
        for r in c["damage"].as_array().unwrap() {
            if r["damage_a"].as_f64().unwrap() > 0.0 {
                assert_eq!(r["ratio"].as_f64().unwrap(), 1.0, "{r}");
            } else {
                // The accelerations' cycles are all below category 71's cut-off: 0/0 has no ratio.
                assert!(c["name"] == "AZN11" && r["sn"] == "en1993:71" && r["ratio"].is_null(), "{r}");
            }
        }
    }
    assert_eq!(v["worst_rms_error"].as_f64().unwrap(), 0.0);
}

#[test]
fn a_known_gain() {
    let d = cli::dir("compare", "gain");
    let (a, b) = (d.join("target.csv"), d.join("response.csv"));
    let g = 0.93;
    record(&a, 1.0);
    record(&b, g);
    let v = json(&[
        "compare",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--sn",
        "basquin:1,1,3",
        "--sn",
        "basquin:100,2e6,5",
        "--band",
        "0.5",
        "30",
        "--json",
    ]);
    assert_eq!(v["band"], serde_json::json!([0.5, 30.0]));
    for c in v["channels"].as_array().unwrap() {
        let name = c["name"].as_str().unwrap();
        // CSV holds every digit (shortest round trip), so the identities hold to rounding.
        assert!((c["rms_error"].as_f64().unwrap() - (1.0 - g)).abs() < 1e-12, "{name}: {}", c["rms_error"]);
        assert!((c["rms_error_band"].as_f64().unwrap() - (1.0 - g)).abs() < 1e-9, "{name}: {}", c["rms_error_band"]);
        assert!((c["rms_ratio"].as_f64().unwrap() - g).abs() < 1e-12);
        let d = c["damage"].as_array().unwrap();
        for (r, m) in d.iter().zip([3.0, 5.0]) {
            let ratio = r["ratio"].as_f64().unwrap();
            assert!(
                (ratio - g.powf(m)).abs() < 1e-12 * g.powf(m),
                "{name} {}: {ratio} vs g^{m} = {}",
                r["sn"],
                g.powf(m)
            );
        }
    }
    let (ok, out, _) = railrig(&["compare", a.to_str().unwrap(), b.to_str().unwrap(), "--channels", "SZ121"]);
    assert!(ok && out.contains("SZ121") && out.contains("7.000%") && !out.contains("AZN11"), "{out}");
}

#[test]
fn bad_input_is_refused() {
    let d = cli::dir("compare", "bad");
    let a = d.join("a.csv");
    record(&a, 1.0);
    let other = d.join("other.csv");
    TimeHistory::new(0.01, vec![ChannelInfo::new("SZ121", "MPa")], vec![vec![0.0; 100]])
        .unwrap()
        .write(&other)
        .unwrap();
    let (ok, _, err) = railrig(&["compare", a.to_str().unwrap(), other.to_str().unwrap()]);
    assert!(!ok && err.contains("sample intervals differ"), "{err}");
    let (ok, _, err) = railrig(&["compare", a.to_str().unwrap(), a.to_str().unwrap(), "--channels", "XX"]);
    assert!(!ok && err.contains("no channel named 'XX'"), "{err}");
    let (ok, _, err) = railrig(&["compare", a.to_str().unwrap(), a.to_str().unwrap(), "--sn", "en1993"]);
    assert!(!ok && err.contains("--sn"), "{err}");
    let (ok, _, err) = railrig(&["compare", a.to_str().unwrap(), a.to_str().unwrap(), "--band", "30", "0.5"]);
    assert!(!ok && err.contains("control band"), "{err}");
}
