//! `railrig inspect` (library side): reads packaged FMUs and bare XML, reports variables, capabilities and the
//! rule checker's verdict, and refuses unreadable input with a clear message.
mod fmi_common;
use railrig::package::inspect::inspect;
use std::io::Write;

#[test]
fn inspect_reports_the_packaged_test_fmu() {
    let r = inspect(&fmi_common::msd_fmu()).unwrap();
    assert!(r.valid, "{:?}", r.problems);
    assert_eq!(r.model_name, "rr_msd");
    assert_eq!(r.variables.len(), 14);
    let f = r.variables.iter().find(|v| v.name == "F").unwrap();
    assert_eq!((f.causality.as_str(), f.unit.as_deref(), f.start.as_deref()), ("input", Some("N"), Some("0")));
    let k = r.variables.iter().find(|v| v.name == "k").unwrap();
    assert_eq!((k.causality.as_str(), k.start.as_deref()), ("parameter", Some("800")));
    let cs = r.co_simulation.as_ref().unwrap();
    assert!(cs.can_interpolate_inputs && cs.can_get_and_set_fmu_state && cs.can_serialize_fmu_state);
    assert_eq!(cs.max_output_derivative_order, 2);
    assert!(r.entries.as_ref().unwrap().contains(&"binaries/linux64/rr_msd.so".to_string()));
    let text = r.to_text();
    assert!(text.contains("rule check: valid"), "{text}");
    assert!(text.contains("canInterpolateInputs"));
    let json = serde_json::to_value(&r).unwrap();
    assert_eq!(json["variables"][1]["name"], "F");
    assert_eq!(json["valid"], true);
}

#[test]
fn inspect_finds_rule_violations_and_archive_problems() {
    let (_tmp, dir) = fmi_common::extract(&fmi_common::msd_fmu(), "x");
    let xml = std::fs::read_to_string(dir.join("modelDescription.xml")).unwrap();
    // an output without its ModelStructure entry, as bare XML
    // (x declares no feedthrough: its Outputs entry is the first `index="9"` with `dependencies=""`)
    let broken = xml.replacen("<Unknown index=\"9\" dependencies=\"\"/>", "", 1);
    assert_ne!(broken, xml, "the test needs the Outputs entry of x");
    let p = dir.join("broken.xml");
    std::fs::write(&p, &broken).unwrap();
    let r = inspect(&p).unwrap();
    assert!(!r.valid);
    assert!(r.problems.iter().any(|m| m.contains("Outputs")), "{:?}", r.problems);
    assert!(r.entries.is_none());
    // an archive without its binary
    let fmu = dir.join("nobinary.fmu");
    let mut z = zip::ZipWriter::new(std::fs::File::create(&fmu).unwrap());
    z.start_file("modelDescription.xml", zip::write::SimpleFileOptions::default()).unwrap();
    z.write_all(xml.as_bytes()).unwrap();
    z.finish().unwrap();
    let r = inspect(&fmu).unwrap();
    assert!(r.problems.iter().any(|m| m.contains("binaries/linux64/rr_msd.so is missing")), "{:?}", r.problems);
}

#[test]
fn inspect_refuses_unreadable_files_clearly() {
    let tmp = tempfile::tempdir().unwrap();
    let missing = tmp.path().join("nope.fmu");
    assert!(format!("{:#}", inspect(&missing).unwrap_err()).contains("reading"));
    let bad_xml = tmp.path().join("bad.xml");
    std::fs::write(&bad_xml, "<fmiModelDescription fmiVersion=\"2.0\">\n  <ModelVariables>\n</fmiModelDescription>\n").unwrap();
    let e = format!("{:#}", inspect(&bad_xml).unwrap_err());
    assert!(e.contains("line 3"), "{e}");
    let no_md = tmp.path().join("empty.fmu");
    let mut z = zip::ZipWriter::new(std::fs::File::create(&no_md).unwrap());
    z.start_file("other.txt", zip::write::SimpleFileOptions::default()).unwrap();
    z.finish().unwrap();
    assert!(format!("{:#}", inspect(&no_md).unwrap_err()).contains("no modelDescription.xml"));
    let truncated = tmp.path().join("trunc.fmu");
    let bytes = std::fs::read(fmi_common::msd_fmu()).unwrap();
    std::fs::write(&truncated, &bytes[..bytes.len() / 2]).unwrap();
    assert!(inspect(&truncated).is_err());
}
