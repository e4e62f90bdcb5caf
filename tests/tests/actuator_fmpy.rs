//! rr_actuator packaged (through the packaging library) and judged by fmpy: `validate_fmu` finds no problems,
//! and `simulate_fmu` with a step command (rod driven at constant speed) equals the native in-process run of
//! the same model with the same step sequence to 1e-6 relative.
use fmi_export::{Instance, Resources, Status};
use rr_actuator::RrActuator;
use std::collections::HashMap;
use std::process::Command;

const H: f64 = 2.5e-4;
const STOP: f64 = 0.2;
const INPUTS: [&str; 3] = ["cmd", "rod.x", "rod.v"];
const OUTPUTS: [&str; 8] = ["F", "K", "C", "x_meas", "dp", "xv", "p1", "p2"];

/// Input row at communication point `t`: a 5 mm command step at 10 ms; the rod pushed at 20 mm/s.
fn inputs(t: f64) -> [f64; 3] {
    [if t < 0.01 - 1e-9 { 0.0 } else { 5e-3 }, 0.02 * t, 0.02]
}

fn native(params: &[(&str, f64)]) -> HashMap<String, Vec<f64>> {
    let mut i = Instance::<RrActuator>::new("native", None, Resources::none(), None, false).unwrap();
    let vr: HashMap<String, u32> = i.variables().iter().map(|v| (v.name.clone(), v.vr)).collect();
    for (n, x) in params {
        assert_eq!(i.set_real(&[vr[*n]], &[*x]), Status::Ok);
    }
    let in_vr: Vec<u32> = INPUTS.iter().map(|n| vr[*n]).collect();
    let out_vr: Vec<u32> = OUTPUTS.iter().map(|n| vr[*n]).collect();
    let mut res: HashMap<String, Vec<f64>> = HashMap::new();
    let mut record = |i: &mut Instance<RrActuator>| {
        let mut y = vec![0.0; out_vr.len()];
        assert_eq!(i.get_real(&out_vr, &mut y), Status::Ok);
        for (n, x) in OUTPUTS.iter().zip(y) {
            res.entry(n.to_string()).or_default().push(x);
        }
    };
    assert_eq!(i.setup_experiment(None, 0.0, Some(STOP)), Status::Ok);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    assert_eq!(i.set_real(&in_vr, &inputs(0.0)), Status::Ok);
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
    record(&mut i);
    for k in 0..(STOP / H).round() as usize {
        let t = k as f64 * H;
        assert_eq!(i.set_real(&in_vr, &inputs(t)), Status::Ok);
        assert_eq!(i.do_step(t, H, true), Status::Ok);
        record(&mut i);
    }
    res
}

#[test]
fn fmpy_validates_and_simulates_a_step_like_the_native_run() {
    let root = railrig_tests::workspace_root();
    let out = root.join("target/fmu-test/actuator_fmpy");
    railrig::package::package_selected(&root, &out, Some(&["rr_actuator"])).expect("packaging rr_actuator");
    let fmu = out.join("rr_actuator.fmu");
    let tmp = tempfile::tempdir().unwrap();
    let mut csv = format!("time,{}\n", INPUTS.join(","));
    for k in 0..=(STOP / H).round() as usize {
        let t = k as f64 * H;
        let row: Vec<String> = inputs(t).iter().map(|x| format!("{x:e}")).collect();
        csv += &format!("{t:e},{}\n", row.join(","));
    }
    let table = tmp.path().join("inputs.csv");
    std::fs::write(&table, csv).unwrap();
    // A non-default parameter travels through fmpy's start values too.
    let params = [("beta", 1.0e9), ("kp", 25.0)];
    let pjson = tmp.path().join("params.json");
    let pmap: serde_json::Map<String, serde_json::Value> =
        params.iter().map(|(n, x)| (n.to_string(), (*x).into())).collect();
    std::fs::write(&pjson, serde_json::Value::Object(pmap).to_string()).unwrap();

    let py = railrig_tests::require_python();
    let o = Command::new(py)
        .arg(root.join("tests/python/actuator_fmpy.py"))
        .arg(&fmu)
        .arg(&table)
        .arg(&pjson)
        .arg(H.to_string())
        .arg(STOP.to_string())
        .arg(OUTPUTS.join(","))
        .output()
        .expect("run python");
    assert!(o.status.success(), "actuator_fmpy.py failed:\n{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["problems"], serde_json::json!([]), "fmpy validate");

    let nat = native(&params);
    for name in OUTPUTS {
        let a: Vec<f64> = v[name].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
        let b = &nat[name];
        assert_eq!(a.len(), b.len(), "{name}: {} fmpy samples vs {} native", a.len(), b.len());
        let scale = b.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        assert!(scale > 0.0, "{name} is identically zero: the scenario does not exercise it");
        let worst = a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
        println!("{name}: max |fmpy - native| = {worst:e} (scale {scale:e})");
        assert!(worst <= 1e-6 * scale, "{name}: fmpy deviates by {worst} of {scale}");
    }
    // The step really moved the loop: the spool opened well off null.
    let xv = &nat["xv"];
    assert!(xv.iter().fold(0.0f64, |m, x| m.max(x.abs())) > 0.05);
}
