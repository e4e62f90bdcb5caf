//! Import strictness: a modelDescription that breaks a minor rule (a parameter's start value above its `max`)
//! is accepted by fmpy (validate_fmu finds nothing, simulate_fmu runs it) and by railrig with a warning naming
//! the rule; `--strict` refuses it. A broken major rule (two variables with one name) is refused either way.
mod support;
use railrig::coupling::InputApprox;
use railrig::execution::{AlgorithmChoice, Execution, Options};
use railrig::import::{Fmu, ImportError, Limits};
use railrig::system::SystemStructure;
use railrig::time::{Duration, Time};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::Command;
use support::{require_python, test_fmus};

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("railrig-strict-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Copies `fmu` to `out` with its modelDescription.xml passed through `edit`.
fn patched(fmu: &Path, out: &Path, edit: impl Fn(&str) -> String) {
    let mut z = zip::ZipArchive::new(std::fs::File::open(fmu).unwrap()).unwrap();
    let mut w = zip::ZipWriter::new(std::fs::File::create(out).unwrap());
    let o = zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    for i in 0..z.len() {
        let mut e = z.by_index(i).unwrap();
        let mut b = Vec::new();
        e.read_to_end(&mut b).unwrap();
        let name = e.name().to_string();
        if name == "modelDescription.xml" {
            let text = String::from_utf8(b).unwrap();
            let new = edit(&text);
            assert_ne!(new, text, "the patch did not apply");
            b = new.into_bytes();
        }
        w.start_file(name.as_str(), o).unwrap();
        w.write_all(&b).unwrap();
    }
    w.finish().unwrap();
}

const K_ELEMENT: &str = r#"causality="parameter" variability="fixed">
      <Real start="1.0"/>"#;

/// rr_gain with `k` declared `max="0.25"` while its start is 1.0: breaks the `bounds` rule only.
fn out_of_bounds_gain(dir: &Path) -> PathBuf {
    let p = dir.join("rr_gain_bounds.fmu");
    patched(&test_fmus().gain, &p, |x| x.replacen(K_ELEMENT, &K_ELEMENT.replace(r#"start="1.0""#, r#"start="1.0" max="0.25""#), 1));
    p
}

fn single(fmu: &Path, strict: bool) -> railrig::error::Result<Execution> {
    let mut sys = SystemStructure { name: "one".into(), ..Default::default() };
    sys.add_component("g", fmu).real("k", 0.2).real("b", 1.0);
    let mut o = Options::new(Time(0), Time(10_000_000), Duration(1_000_000), AlgorithmChoice::Jacobi(InputApprox::Hold));
    o.strict = strict;
    Execution::new(&sys, o)
}

#[test]
fn a_minor_rule_is_a_warning_unless_strict() {
    let d = scratch("minor");
    let fmu = out_of_bounds_gain(&d);
    let mut xml = Vec::new();
    zip::ZipArchive::new(std::fs::File::open(&fmu).unwrap()).unwrap().by_name("modelDescription.xml").unwrap().read_to_end(&mut xml).unwrap();
    let md = modeldesc::ModelDescription::parse_bytes(&xml).unwrap();
    let rules: Vec<&str> = md.check().iter().map(|v| v.rule.name()).collect();
    assert_eq!(rules, ["bounds"], "the patched description must break exactly the bounds rule");

    // fmpy accepts it: its validator finds nothing and it simulates (y = k·u + b with its defaults)
    let script = r#"
import sys
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu
problems = validate_fmu(sys.argv[1])
assert problems == [], problems
r = simulate_fmu(sys.argv[1], stop_time=0.01, output_interval=0.001, start_values={"k": 0.2, "b": 1.0})
print("FMPY_Y", float(r["y"][-1]))
"#;
    let out = Command::new(require_python()).args(["-c", script, fmu.to_str().unwrap()]).output().unwrap();
    assert!(out.status.success(), "fmpy refused it: {}", String::from_utf8_lossy(&out.stderr));
    let stdout = String::from_utf8_lossy(&out.stdout);
    let y_fmpy: f64 = stdout.lines().find_map(|l| l.strip_prefix("FMPY_Y ")).unwrap().trim().parse().unwrap();

    // railrig: accepted with the warning naming the rule and the variable
    let f = Fmu::open(&fmu).unwrap();
    assert_eq!(f.warnings.len(), 1, "{:?}", f.warnings);
    assert!(f.warnings[0].contains("[bounds]") && f.warnings[0].contains("\"k\""), "{}", f.warnings[0]);
    let mut ex = single(&fmu, false).unwrap();
    assert!(ex.import_warnings().iter().any(|w| w.starts_with("g (") && w.contains("[bounds]")), "{:?}", ex.import_warnings());
    ex.initialize().unwrap();
    for _ in 0..10 {
        ex.step().unwrap();
    }
    let y = ex.value(&ex.probe("g.y").unwrap().clone());
    assert_eq!(y, 1.0, "y = 0.2·0 + 1");
    assert_eq!(y, y_fmpy, "railrig and fmpy run the accepted FMU alike");

    // strict: refused, naming the rule
    let e = Fmu::open_opts(&fmu, Limits::default(), true).err().expect("strict import must refuse it");
    assert!(matches!(e, ImportError::Rules { strict: true, .. }), "{e}");
    assert!(e.to_string().contains("[bounds]") && e.to_string().contains("--strict"), "{e}");
    let e = single(&fmu, true).err().expect("strict execution must refuse it").to_string();
    assert!(e.contains("component g") && e.contains("[bounds]"), "{e}");
}

#[test]
fn a_major_rule_is_refused_even_without_strict() {
    let d = scratch("major");
    let p = d.join("rr_gain_dup.fmu");
    // parameter b renamed to k: two variables named k
    patched(&test_fmus().gain, &p, |x| x.replacen(r#"name="b""#, r#"name="k""#, 1));
    let e = Fmu::open(&p).err().expect("a duplicate name must be refused");
    let msg = e.to_string();
    assert!(matches!(e, ImportError::Rules { strict: false, .. }) && msg.contains("[duplicate-name]"), "{msg}");
}

#[test]
fn cli_inspect_and_simulate_follow_the_severities() {
    let d = scratch("cli");
    let fmu = out_of_bounds_gain(&d);
    let bin = env!("CARGO_BIN_EXE_railrig");
    let o = Command::new(bin).args(["inspect", fmu.to_str().unwrap()]).output().unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{text}");
    assert!(text.contains("1 warning(s)") && text.contains("[bounds]"), "{text}");
    let o = Command::new(bin).args(["inspect", "--strict", "--json", fmu.to_str().unwrap()]).output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["usable"], false);
    assert!(v["errors"][0].as_str().unwrap().contains("[bounds]"));

    let csv = d.join("r.csv");
    let o = Command::new(bin).args(["simulate", fmu.to_str().unwrap(), "--stop", "0.01", "--step", "0.001", "--out", csv.to_str().unwrap(), "--json"]).output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(v["warnings"][0].as_str().unwrap().contains("[bounds]"), "{v}");
    let o = Command::new(bin).args(["simulate", fmu.to_str().unwrap(), "--stop", "0.01", "--step", "0.001", "--out", csv.to_str().unwrap(), "--strict"]).output().unwrap();
    assert_ne!(o.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&o.stderr).contains("[bounds]"), "{}", String::from_utf8_lossy(&o.stderr));
}
