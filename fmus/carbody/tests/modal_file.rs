//! The modal file: exact round trip, physical content, and every rejection the reader promises.
mod common;
use carbody::modal_file::{ModalFile, ModalFileError, ModeKind};
use common::loaded;
use serde_json::Value;

fn json() -> Value {
    serde_json::from_str(&loaded().file.to_json().unwrap()).unwrap()
}

/// Parses an edited file; the hash is cleared so the check under test is the one that fires.
fn read_edited(edit: impl FnOnce(&mut Value)) -> Result<ModalFile, ModalFileError> {
    let mut v = json();
    edit(&mut v);
    v["provenance"]["sha256"] = Value::String(String::new());
    ModalFile::from_json(&v.to_string())
}

#[test]
fn round_trip_is_exact_and_hash_checked() {
    let f = &loaded().file;
    let text = f.to_json().unwrap();
    let back = ModalFile::from_json(&text).unwrap();
    assert_eq!(&back, f);
    let path = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("rr_carbody_modal.json");
    f.write(&path).unwrap();
    assert_eq!(&ModalFile::read(&path).unwrap(), f);
    std::fs::remove_file(&path).ok();
    assert_eq!(f.provenance.sha256.len(), 64);
    // Any edit that keeps the file well-formed is caught by the content hash.
    let mut v: Value = serde_json::from_str(&text).unwrap();
    v["gauges"][0]["calibration_factor"] = Value::from(1.25);
    let err = ModalFile::from_json(&v.to_string()).unwrap_err();
    assert!(matches!(err, ModalFileError::Hash { .. }), "{err}");
    // A user's file without a hash is accepted.
    assert!(read_edited(|_| {}).is_ok());
}

#[test]
fn content_is_physical() {
    let b = loaded();
    let f = &b.file;
    let n = f.n_modes();
    assert_eq!(n, b.basis.ncols());
    assert_eq!(f.modes.iter().filter(|m| m.kind == ModeKind::Rigid).count(), 6);
    assert!((f.rigid_body.mass - 84_800.0).abs() < 1e-6 * 84_800.0);
    // Rigid translation modes through the CG move every point by 1/√m along their axis.
    let s = 1.0 / f.rigid_body.mass.sqrt();
    for p in &f.points {
        for d in 0..3 {
            for k in 0..3 {
                let expected = if d == k { s } else { 0.0 };
                assert!((p.shape[d][k] - expected).abs() < 1e-12, "{} {d}{k}", p.name);
            }
        }
    }
    // Damping: rigid 0, elastic 2 % in the 0–30 Hz band, 1 % above; attachment modes above the band.
    for m in &f.modes {
        match m.kind {
            ModeKind::Rigid => assert_eq!(m.damping_ratio, 0.0),
            ModeKind::Elastic => assert_eq!(m.damping_ratio, if m.frequency_hz <= 30.0 { 0.02 } else { 0.01 }),
            ModeKind::Attachment => {
                assert_eq!(m.damping_ratio, 0.01);
                assert!(m.frequency_hz > 30.0, "attachment mode at {} Hz", m.frequency_hz);
            }
        }
    }
    // Every port of docs/ports.md (rr_carbody) and every gauge and measuring point is present.
    let names: Vec<&str> =
        f.points.iter().map(|p| p.name.as_str()).chain(f.gauges.iter().map(|g| g.name.as_str())).collect();
    for e in ["a", "b"] {
        for p in ["cp1", "cp2", "cp3", "cp4", "cp", "sbl", "sbr"] {
            assert!(names.contains(&format!("{e}.{p}").as_str()), "{e}.{p}");
        }
    }
    for p in
        ["coupler", "load_bar", "AZN11", "AZN12", "AZN21", "AZN22", "AYN1", "AYN2", "SH1", "SZ02", "SZ121", "SZ122"]
    {
        assert!(names.contains(&p), "{p}");
    }
    // The centre-plate points sit at radius 0.1875 m around x = ±4.605 m.
    let cp1 = f.points.iter().find(|p| p.name == "a.cp1").unwrap();
    assert_eq!(cp1.position, [4.605 + 0.1875, 0.0, 0.0]);
}

#[test]
fn rejects_bad_files_with_clear_errors() {
    let msg = |r: Result<ModalFile, ModalFileError>| r.expect_err("must be rejected").to_string();

    let e = msg(read_edited(|v| {
        v.as_object_mut().unwrap().remove("generalized_mass");
    }));
    assert!(e.contains("missing field `generalized_mass`"), "{e}");

    let e = msg(read_edited(|v| {
        v["points"][0]["shape"][2].as_array_mut().unwrap().pop();
    }));
    assert!(e.contains("points[0] (a.cp1).shape.z") && e.contains("expected"), "{e}");

    let e = msg(read_edited(|v| {
        v["gauges"][1]["stress_coefficients"].as_array_mut().unwrap().push(Value::from(0.0));
    }));
    assert!(e.contains("stress_coefficients"), "{e}");

    let e = msg(read_edited(|v| {
        v["generalized_mass"].as_array_mut().unwrap().pop();
    }));
    assert!(e.contains("generalized_mass (rows)"), "{e}");

    let e = msg(read_edited(|v| v["generalized_mass"][7][7] = Value::from(1.01)));
    assert!(e.contains("not mass-orthonormal") && e.contains("[7][7]"), "{e}");
    let e = msg(read_edited(|v| v["generalized_mass"][7][9] = Value::from(0.02)));
    assert!(e.contains("not mass-orthonormal"), "{e}");

    let e = msg(read_edited(|v| v["modes"][8]["frequency_hz"] = Value::from(-3.0)));
    assert!(e.contains("mode 8: negative frequency"), "{e}");

    // A frequency that disagrees with the generalised stiffness beyond the reader's tolerance (1e-6 of the
    // largest entry, (2π · 5.2 kHz)² for the stiffest attachment mode): 50 % on the 10.5 Hz mode.
    let e = msg(read_edited(|v| {
        let f = v["modes"][8]["frequency_hz"].as_f64().unwrap();
        v["modes"][8]["frequency_hz"] = Value::from(f * 1.5);
    }));
    assert!(e.contains("generalized_stiffness[8][8]"), "{e}");

    let e = msg(read_edited(|v| v["modes"][2]["frequency_hz"] = Value::from(1.0)));
    assert!(e.contains("rigid mode"), "{e}");
    let e = msg(read_edited(|v| v["modes"][9]["damping_ratio"] = Value::from(1.5)));
    assert!(e.contains("damping ratio"), "{e}");
    let e = msg(read_edited(|v| v["version"] = Value::from(2)));
    assert!(e.contains("unsupported modal file version 2"), "{e}");
    let e = msg(read_edited(|v| v["format"] = Value::from("mnf")));
    assert!(e.contains("not a railrig modal file"), "{e}");
    let e = msg(read_edited(|v| v["units"]["length"] = Value::from("mm")));
    assert!(e.contains("units must be SI") && e.contains("length"), "{e}");
    let e = msg(read_edited(|v| v["modes"][3]["kind"] = Value::from("wobbly")));
    assert!(e.contains("unknown variant"), "{e}");
    let e = msg(read_edited(|v| v["points"][1]["name"] = v["points"][0]["name"].clone()));
    assert!(e.contains("not unique"), "{e}");
    let e = msg(read_edited(|v| v["rigid_body"]["mass"] = Value::from(-1.0)));
    assert!(e.contains("rigid_body.mass"), "{e}");
    let e = msg(read_edited(|v| v["points"][2]["load_directions"] = serde_json::json!(["w"])));
    assert!(e.contains("load direction"), "{e}");
    let e = msg(read_edited(|v| v["modes"] = serde_json::json!([])));
    assert!(e.contains("no modes"), "{e}");

    // Not JSON at all, truncated, and a missing file: errors, never panics.
    assert!(matches!(ModalFile::from_json("not json"), Err(ModalFileError::Json(_))));
    let text = loaded().file.to_json().unwrap();
    assert!(matches!(ModalFile::from_json(&text[..text.len() / 2]), Err(ModalFileError::Json(_))));
    let e = ModalFile::read(std::path::Path::new("/nonexistent/modal.json")).unwrap_err().to_string();
    assert!(e.contains("cannot read modal file /nonexistent/modal.json"), "{e}");
}

/// A uniform modulus change (stiffness −5 %, damping ×1.5): frequencies by √0.95, damping ratios by 1.5, and
/// under a fixed load the static deflection grows by 1/0.95 while the static stress stays (σ = E·ε, ε ∝ 1/E).
#[test]
fn perturbed_body_is_a_uniform_modulus_change() {
    let f = &loaded().file;
    let p = f.perturbed(0.95, 1.5).unwrap();
    assert_eq!(ModalFile::from_json(&p.to_json().unwrap()).unwrap(), p, "valid and sealed");
    assert_ne!(p.provenance.sha256, f.provenance.sha256);
    for (a, b) in f.modes.iter().zip(&p.modes) {
        if a.kind == ModeKind::Rigid {
            assert_eq!(a, b);
        } else {
            assert!((b.frequency_hz / a.frequency_hz - 0.95f64.sqrt()).abs() < 1e-12);
            assert!((b.damping_ratio - (1.5 * a.damping_ratio).min(0.99)).abs() < 1e-15);
        }
    }
    // static response to a unit vertical force at the first contact point, by modal superposition
    let c = f.points.iter().position(|p| p.load_directions.iter().any(|d| d == "z")).unwrap();
    let statics = |m: &ModalFile| {
        let w2 = |i: usize| (2.0 * std::f64::consts::PI * m.modes[i].frequency_hz).powi(2);
        let q: Vec<f64> = (0..m.n_modes())
            .map(|i| if m.modes[i].kind == ModeKind::Rigid { 0.0 } else { m.points[c].shape[2][i] / w2(i) })
            .collect();
        let w: f64 = q.iter().zip(&m.points[c].shape[2]).map(|(q, s)| q * s).sum();
        let sigma: Vec<f64> =
            m.gauges.iter().map(|g| g.stress_coefficients.iter().zip(&q).map(|(s, q)| s * q).sum()).collect();
        (w, sigma)
    };
    let ((w0, s0), (w1, s1)) = (statics(f), statics(&p));
    assert!((w1 / w0 - 1.0 / 0.95).abs() < 1e-12, "deflection {w0} → {w1}");
    for (a, b) in s0.iter().zip(&s1) {
        assert!((a - b).abs() <= 1e-12 * a.abs().max(1e-300), "stress {a} → {b}");
    }
    for (kf, cf) in [(0.0, 1.0), (-1.0, 1.0), (f64::NAN, 1.0), (1.0, -0.5), (1.0, f64::INFINITY)] {
        let e = f.perturbed(kf, cf).unwrap_err().to_string();
        assert!(e.contains("perturbation"), "{e}");
    }
}
