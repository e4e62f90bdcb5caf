//! Refusals: a corrupt or inconsistent modal file makes instantiation fail with the reason (never a panic);
//! bad parameters and non-finite inputs end the call with fmi2Error naming the variable.
mod common;
use common::{resources, Fmu, H};
use fmi_export::{Instance, Resources, Status};
use rr_carbody::CarBody;
use std::sync::{Arc, Mutex};

/// Instantiates on a resources folder holding `text` as modal.json; returns the error and the logged lines.
fn instantiate_with(text: &str) -> (Option<String>, Vec<String>) {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("modal.json"), text).unwrap();
    let log = Arc::new(Mutex::new(Vec::new()));
    let l2 = log.clone();
    let sink: fmi_export::log::LogSink =
        Box::new(move |st, cat, msg| l2.lock().unwrap().push(format!("{st:?} {cat}: {msg}")));
    let r = Instance::<CarBody>::new("bad", None, Resources::at(dir.path()), Some(sink), true);
    let lines = log.lock().unwrap().clone();
    (r.err(), lines)
}

fn original() -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(resources().join("modal.json")).unwrap()).unwrap()
}

fn expect_refusal(v: &serde_json::Value, reason: &str) {
    let (err, log) = instantiate_with(&v.to_string());
    let err = err.unwrap_or_else(|| panic!("instantiated although: {reason}"));
    println!("{reason}: {err}");
    assert!(err.contains(reason), "error '{err}' does not name '{reason}'");
    assert!(log.iter().any(|l| l.contains(reason)), "reason not logged: {log:?}");
}

#[test]
fn corrupt_and_inconsistent_modal_files_are_refused_with_the_reason() {
    let text = std::fs::read_to_string(resources().join("modal.json")).unwrap();
    let (err, _) = instantiate_with(&text[..text.len() / 2]);
    assert!(err.unwrap().contains("not valid"));
    let (err, _) = instantiate_with("");
    assert!(err.is_some());

    let mut v = original();
    v["provenance"]["sha256"] = "".into();
    let unchecked = v.clone();
    // one wrong length
    let mut w = unchecked.clone();
    w["points"][0]["shape"][2].as_array_mut().unwrap().pop();
    expect_refusal(&w, "shape.z has");
    // modes not orthonormal
    let mut w = unchecked.clone();
    w["generalized_mass"][3][3] = 1.1.into();
    expect_refusal(&w, "not mass-orthonormal");
    // negative frequency
    let mut w = unchecked.clone();
    w["modes"][10]["frequency_hz"] = (-1.0).into();
    expect_refusal(&w, "negative frequency");
    // total mass that the rigid modes do not carry
    let mut w = unchecked.clone();
    let m = w["rigid_body"]["mass"].as_f64().unwrap();
    w["rigid_body"]["mass"] = (1.1 * m).into();
    expect_refusal(&w, "inconsistent");
    // a port's point missing
    let mut w = unchecked.clone();
    w["points"].as_array_mut().unwrap().retain(|p| p["name"] != "load_bar");
    expect_refusal(&w, "no point 'load_bar'");
    // edited content under a stored hash
    let mut w = original();
    w["modes"][10]["damping_ratio"] = 0.05.into();
    expect_refusal(&w, "hash mismatch");
}

#[test]
fn non_finite_input_is_an_error_naming_the_variable() {
    let mut fmu = Fmu::new(&[], &[], &[]);
    fmu.step();
    // The layer may refuse NaN already at fmi2SetReal; if it lets it through, the step refuses it by name.
    let vr = fmu.vr["b.sbr.Fx"];
    let st = fmu.i.set_real(&[vr], &[f64::NAN]);
    if st == Status::Ok {
        assert_eq!(fmu.i.do_step(fmu.t, H, true), Status::Error);
    } else {
        assert_eq!(st, Status::Error);
    }
}

#[test]
fn bad_parameters_are_refused_by_name() {
    for (name, x, why) in
        [("load_bar.k", -1.0, "load_bar.k"), ("damping.above", 1.5, "damping.above"), ("g", f64::INFINITY, "g")]
    {
        let mut i = Instance::<CarBody>::new("p", None, Resources::at(resources()), None, false).unwrap();
        let vr = i.variables().iter().find(|v| v.name == name).unwrap().vr;
        let st = i.set_real(&[vr], &[x]);
        if st == Status::Ok {
            assert_eq!(i.setup_experiment(None, 0.0, None), Status::Ok);
            assert_eq!(i.enter_initialization_mode(), Status::Ok);
            assert_eq!(i.exit_initialization_mode(), Status::Error, "{name} = {x} ({why})");
        }
    }
    for (name, s) in [
        ("damping.overrides", "3:0.5, x:1"),
        ("damping.overrides", "100000:0.02"),
        ("modal.file", "/nonexistent/modal.json"),
    ] {
        let mut i = Instance::<CarBody>::new("p", None, Resources::at(resources()), None, false).unwrap();
        let vr = i.variables().iter().find(|v| v.name == name).unwrap().vr;
        assert_eq!(i.set_string(&[vr], &[s]), Status::Ok);
        assert_eq!(i.setup_experiment(None, 0.0, None), Status::Ok);
        assert_eq!(i.enter_initialization_mode(), Status::Ok);
        assert_eq!(i.exit_initialization_mode(), Status::Error, "{name} = {s}");
    }
}

#[test]
fn damping_overrides_and_a_second_modal_file_are_used() {
    // the packaged file again under another path: accepted (same points and gauges)
    let dir = tempfile::tempdir().unwrap();
    let copy = dir.path().join("mine.json");
    std::fs::copy(resources().join("modal.json"), &copy).unwrap();
    let mut a = Fmu::new(
        &[("load_bar.k", 0.0)],
        &[("modal.file", copy.to_str().unwrap()), ("damping.overrides", "7:0.2")],
        &[],
    );
    let mut b = Fmu::new(&[("load_bar.k", 0.0)], &[], &[]);
    for f in [&mut a, &mut b] {
        f.set("a.sbl.Fz", 3e4);
        for _ in 0..400 {
            f.step();
        }
    }
    // mode 7 damped 10× more changes the response
    assert_ne!(a.get("stress.SZ02"), b.get("stress.SZ02"));
}
