//! rr_carbody packaged and judged by fmpy 0.3.32: `validate_fmu` finds no problems; `simulate_fmu` with a force
//! impulse at a contact point gives the native in-process run's gauge stresses, accelerations and motions to
//! 1e-6 of their dynamic range; a corrupt or inconsistent modal file in the FMU makes fmi2Instantiate return
//! NULL with the reason logged.
use fmi_export::{Instance, Resources, Status};
use rr_carbody::CarBody;
use std::collections::HashMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

const H: f64 = 2.5e-4;
const STOP: f64 = 0.25;
const PULSE: f64 = 5.0e4;
const OUTPUTS: [&str; 8] =
    ["stress.SZ02", "stress.SZ121", "stress.SZ122", "stress.SH1", "acc.AZN11", "acc.AYN1", "a.cp1.z", "coupler.x"];

/// a.cp1.Fz at communication point k: its start value plus a one-step pulse at k = 40.
fn cp1(k: usize, start: f64) -> f64 {
    start + if k == 40 { PULSE } else { 0.0 }
}

fn native() -> (HashMap<String, Vec<f64>>, f64) {
    let res = railrig_tests::workspace_root().join("fmus/carbody/fmu/resources");
    let mut i = Instance::<CarBody>::new("native", None, Resources::at(res), None, false).unwrap();
    let vr: HashMap<String, u32> = i.variables().iter().map(|v| (v.name.clone(), v.vr)).collect();
    let start = match i.variables().iter().find(|v| v.name == "a.cp1.Fz").unwrap().start {
        Some(fmi_export::Value::Real(x)) => x,
        _ => panic!("input without start"),
    };
    let out_vr: Vec<u32> = OUTPUTS.iter().map(|n| vr[*n]).collect();
    let mut out: HashMap<String, Vec<f64>> = HashMap::new();
    let mut record = |i: &mut Instance<CarBody>| {
        let mut y = vec![0.0; out_vr.len()];
        assert_eq!(i.get_real(&out_vr, &mut y), Status::Ok);
        for (n, x) in OUTPUTS.iter().zip(y) {
            out.entry(n.to_string()).or_default().push(x);
        }
    };
    assert_eq!(i.setup_experiment(None, 0.0, Some(STOP)), Status::Ok);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    assert_eq!(i.set_real(&[vr["a.cp1.Fz"]], &[cp1(0, start)]), Status::Ok);
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
    record(&mut i);
    let n = (STOP / H).round() as usize;
    for k in 0..n {
        assert_eq!(i.set_real(&[vr["a.cp1.Fz"]], &[cp1(k, start)]), Status::Ok);
        assert_eq!(i.do_step(k as f64 * H, H, true), Status::Ok);
        record(&mut i);
    }
    (out, start)
}

/// Packaged once per test binary: the tests run in parallel and share the archive.
fn package() -> PathBuf {
    static FMU: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    FMU.get_or_init(|| {
        let root = railrig_tests::workspace_root();
        let out = root.join("target/fmu-test/carbody_fmpy");
        railrig::package::package_selected(&root, &out, Some(&["rr_carbody"])).expect("packaging rr_carbody");
        out.join("rr_carbody.fmu")
    })
    .clone()
}

#[test]
fn fmpy_validates_and_simulates_the_impulse_like_the_native_run() {
    let fmu = package();
    let (nat, start) = native();
    let tmp = tempfile::tempdir().unwrap();
    let n = (STOP / H).round() as usize;
    let mut csv = String::from("time,a.cp1.Fz\n");
    for k in 0..=n {
        csv += &format!("{:e},{:e}\n", k as f64 * H, cp1(k, start));
    }
    let table = tmp.path().join("inputs.csv");
    std::fs::write(&table, csv).unwrap();
    let pjson = tmp.path().join("params.json");
    std::fs::write(&pjson, "{}").unwrap();
    let py = railrig_tests::require_python();
    let script = railrig_tests::workspace_root().join("tests/python/carbody_fmpy.py");
    let o = Command::new(py)
        .args([script.as_os_str(), "simulate".as_ref(), fmu.as_os_str(), table.as_os_str(), pjson.as_os_str()])
        .arg(H.to_string())
        .arg(STOP.to_string())
        .arg(OUTPUTS.join(","))
        .output()
        .expect("run python");
    assert!(o.status.success(), "carbody_fmpy.py failed:\n{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap_or_else(|e| {
        panic!("{e}: {}", String::from_utf8_lossy(&o.stdout).chars().take(2000).collect::<String>())
    });
    assert_eq!(v["problems"], serde_json::json!([]), "fmpy validate");
    for name in OUTPUTS {
        let a: Vec<f64> = v[name].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
        let b = &nat[name];
        assert_eq!(a.len(), b.len(), "{name}: {} fmpy samples vs {} native", a.len(), b.len());
        // the dynamic part: the static weight stress is an offset the impulse rides on
        let range = b.iter().fold(f64::NEG_INFINITY, |m, x| m.max(*x)) - b.iter().fold(f64::INFINITY, |m, x| m.min(*x));
        assert!(range > 0.0, "{name} does not respond to the impulse");
        let worst = a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
        println!("{name}: range {range:.4e}, max |fmpy − native| = {worst:.2e} ({:.1e} of the range)", worst / range);
        assert!(worst <= 1e-6 * range, "{name}: fmpy deviates by {worst} of {range}");
    }
}

/// Writes a copy of the extracted FMU with `modal` as resources/modal.json and asks fmpy to instantiate it.
fn instantiate_with(extracted: &Path, guid: &str, modal: &str) -> serde_json::Value {
    let dir = tempfile::tempdir().unwrap();
    for sub in ["binaries/linux64", "resources"] {
        std::fs::create_dir_all(dir.path().join(sub)).unwrap();
    }
    std::fs::copy(extracted.join("binaries/linux64/rr_carbody.so"), dir.path().join("binaries/linux64/rr_carbody.so"))
        .unwrap();
    std::fs::copy(extracted.join("modelDescription.xml"), dir.path().join("modelDescription.xml")).unwrap();
    std::fs::File::create(dir.path().join("resources/modal.json")).unwrap().write_all(modal.as_bytes()).unwrap();
    let py = railrig_tests::require_python();
    let script = railrig_tests::workspace_root().join("tests/python/carbody_fmpy.py");
    let o = Command::new(py).arg(script).arg("instantiate").arg(dir.path()).arg(guid).output().expect("run python");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

#[test]
fn corrupt_or_inconsistent_modal_file_makes_instantiate_return_null_with_the_reason() {
    let fmu = package();
    let x = tempfile::tempdir().unwrap();
    zip::ZipArchive::new(std::fs::File::open(&fmu).unwrap()).unwrap().extract(x.path()).unwrap();
    let md =
        modeldesc::ModelDescription::parse(&std::fs::read_to_string(x.path().join("modelDescription.xml")).unwrap())
            .unwrap();
    let good = std::fs::read_to_string(x.path().join("resources/modal.json")).unwrap();
    let ok = instantiate_with(x.path(), &md.guid, &good);
    assert_eq!(ok["instantiated"], true, "the intact copy instantiates: {ok}");
    let mut inconsistent: serde_json::Value = serde_json::from_str(&good).unwrap();
    inconsistent["provenance"]["sha256"] = "".into();
    let m = inconsistent["rigid_body"]["mass"].as_f64().unwrap();
    inconsistent["rigid_body"]["mass"] = (0.8 * m).into();
    for (modal, reason) in
        [(good[..good.len() / 3].to_string(), "not valid"), (inconsistent.to_string(), "inconsistent")]
    {
        let r = instantiate_with(x.path(), &md.guid, &modal);
        assert_eq!(r["instantiated"], false, "instantiated although {reason}");
        let msgs = r["messages"].as_array().unwrap();
        println!("{reason}: {msgs:?}");
        assert!(
            msgs.iter().any(|m| m[0] == 3 && m[2].as_str().unwrap().contains(reason)),
            "no fmi2Error message naming '{reason}': {msgs:?}"
        );
    }
}

/// `railrig package --modal FILE`: the FMU's variables are the given file's (here the default file without the
/// SH1 gauge and with AYN1 read in all three axes), and the file travels in the archive.
#[test]
fn package_with_a_users_modal_file_generates_its_variables() {
    let root = railrig_tests::workspace_root();
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(root.join("fmus/carbody/fmu/resources/modal.json")).unwrap())
            .unwrap();
    v["provenance"]["sha256"] = "".into();
    v["gauges"].as_array_mut().unwrap().retain(|g| g["name"] != "SH1");
    for p in v["points"].as_array_mut().unwrap() {
        if p["name"] == "AYN1" {
            p.as_object_mut().unwrap().remove("direction");
        }
    }
    let tmp = tempfile::tempdir().unwrap();
    let mine = tmp.path().join("mine.json");
    std::fs::write(&mine, v.to_string()).unwrap();
    let out = tmp.path().join("fmu");
    let p = railrig::package::package_carbody_with_modal(&root, &out, &mine).expect("package --modal");
    let mut z = zip::ZipArchive::new(std::fs::File::open(&p.path).unwrap()).unwrap();
    let mut xml = String::new();
    std::io::Read::read_to_string(&mut z.by_name("modelDescription.xml").unwrap(), &mut xml).unwrap();
    let md = modeldesc::ModelDescription::parse(&xml).unwrap();
    let names: Vec<&str> = md.model_variables.iter().map(|v| v.name.as_str()).collect();
    assert!(names.contains(&"stress.SZ02") && !names.contains(&"stress.SH1"), "{names:?}");
    assert!(names.contains(&"acc.AYN1.x") && names.contains(&"acc.AYN1.z") && !names.contains(&"acc.AYN1"));
    let mut packed = String::new();
    std::io::Read::read_to_string(&mut z.by_name("resources/modal.json").unwrap(), &mut packed).unwrap();
    assert_eq!(packed, v.to_string());
    // a bad file is refused before anything is built
    std::fs::write(&mine, "{").unwrap();
    assert!(railrig::package::package_carbody_with_modal(&root, &out, &mine).is_err());
}
