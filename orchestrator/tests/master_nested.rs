//! Nested SSP systems and SSM parameter mappings: a two-level system tree flattened into components
//! `outer.g`, `outer.inner.g`, connections resolved through the sub-systems' connectors with their
//! LinearTransformations composed, parameters renamed and transformed by an `.ssm`, system-level bindings
//! relative to their system; the run through the library and `railrig simulate` gives the chain's exact values;
//! a dangling system connector, a mis-directed one and a bad mapping are refused naming the culprit.
mod support;
use railrig::coupling::{Drive, InputApprox};
use railrig::execution::{AlgorithmChoice, Execution, Options};
use railrig::system::{Connection, Endpoint, Linear, Value};
use railrig::time::{Duration, Time};
use std::path::{Path, PathBuf};
use support::test_fmus;

const SSV: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<ssv:ParameterSet xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="src">
  <ssv:Parameters>
    <ssv:Parameter name="src.gain_factor"><ssv:Real value="0.5"/></ssv:Parameter>
    <ssv:Parameter name="src.b"><ssv:Real value="0.25"/></ssv:Parameter>
  </ssv:Parameters>
</ssv:ParameterSet>"#;

// k = 4·gain_factor (a source name the FMU does not have, renamed and scaled); b passes unmapped
const SSM: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<ssm:ParameterMapping xmlns:ssm="http://ssp-standard.org/SSP1/SystemStructureParameterMapping"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" version="1.0">
  <ssm:MappingEntry source="gain_factor" target="k"><ssc:LinearTransformation factor="4" offset="0"/></ssm:MappingEntry>
</ssm:ParameterMapping>"#;

/// An SSP system with one Real input and one Real output connector around its elements, its own parameter
/// bindings and its connections: the shape all three levels of the rig share.
fn system(name: &str, (input, output): (&str, &str), elements: &str, bindings: &str, connections: &str) -> String {
    format!(
        r#"<ssd:System name="{name}">
<ssd:Connectors>
  <ssd:Connector name="{input}" kind="input"><ssc:Real/></ssd:Connector>
  <ssd:Connector name="{output}" kind="output"><ssc:Real/></ssd:Connector>
</ssd:Connectors>
<ssd:Elements>
{elements}
</ssd:Elements>
{bindings}
<ssd:Connections>
{connections}
</ssd:Connections>
</ssd:System>"#
    )
}

/// Inline Real parameter values as the ParameterBindings of a component or system, followed inside the
/// binding by `mapping` (an inline ParameterMapping, or "").
fn values(set: &str, params: &[(&str, f64)], mapping: &str) -> String {
    let p: String = params.iter().map(|(n, v)| format!(r#"<ssv:Parameter name="{n}"><ssv:Real value="{v}"/></ssv:Parameter>"#)).collect();
    format!(
        r#"<ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>
  <ssv:ParameterSet version="1.0" name="{set}"><ssv:Parameters>{p}</ssv:Parameters></ssv:ParameterSet>
</ssd:ParameterValues>{mapping}</ssd:ParameterBinding></ssd:ParameterBindings>"#
    )
}

/// drive → src (k = 2, b = 0.25 from .ssv + .ssm) → ×2+3 → outer [ g (k = 3) → inner [ ×10+1 → g (k = 5) ] ×0.5 ] → out,
/// with `outer_bindings` the outer system's own bindings (which set inner.g.k).
fn rig(outer_bindings: &str) -> String {
    let inner = system(
        "inner",
        ("u", "y"),
        r#"<ssd:Component name="g" source="resources/gain.fmu"/>"#,
        "",
        r#"<ssd:Connection startConnector="u" endElement="g" endConnector="u"><ssc:LinearTransformation factor="10" offset="1"/></ssd:Connection>
<ssd:Connection startElement="g" startConnector="y" endConnector="y"/>"#,
    );
    let outer = system(
        "outer",
        ("in", "y"),
        &format!(r#"<ssd:Component name="g" source="resources/gain.fmu">{}</ssd:Component>
{inner}"#, values("g", &[("k", 3.0)], "")),
        outer_bindings,
        r#"<ssd:Connection startConnector="in" endElement="g" endConnector="u"/>
<ssd:Connection startElement="g" startConnector="y" endElement="inner" endConnector="u"/>
<ssd:Connection startElement="inner" startConnector="y" endConnector="y"><ssc:LinearTransformation factor="0.5" offset="0"/></ssd:Connection>"#,
    );
    let root = system(
        "rig",
        ("drive", "out"),
        &format!(
            r#"<ssd:Component name="src" source="resources/gain.fmu">
  <ssd:ParameterBindings>
    <ssd:ParameterBinding source="resources/src.ssv" prefix="src.">
      <ssd:ParameterMapping source="resources/src.ssm"/>
    </ssd:ParameterBinding>
  </ssd:ParameterBindings>
</ssd:Component>
{outer}"#
        ),
        "",
        r#"<ssd:Connection startConnector="drive" endElement="src" endConnector="u"/>
<ssd:Connection startElement="src" startConnector="y" endElement="outer" endConnector="in"><ssc:LinearTransformation factor="2" offset="3"/></ssd:Connection>
<ssd:Connection startElement="outer" startConnector="y" endConnector="out"/>"#,
    );
    format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"
    version="1.0" name="rig">
{root}
<ssd:DefaultExperiment startTime="0" stopTime="0.05"/>
</ssd:SystemStructureDescription>"#
    )
}

/// The rig with outer's binding inner.g.k = 5.
fn ssd() -> String {
    rig(&values("outer", &[("inner.g.k", 5.0)], ""))
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("railrig-nested-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(d.join("resources")).unwrap();
    std::fs::copy(&test_fmus().gain, d.join("resources/gain.fmu")).unwrap();
    std::fs::write(d.join("resources/src.ssv"), SSV).unwrap();
    std::fs::write(d.join("resources/src.ssm"), SSM).unwrap();
    d
}

fn write(dir: &Path, name: &str, ssd: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, ssd).unwrap();
    p
}

fn err(dir: &Path, name: &str, ssd: &str) -> String {
    railrig::ssp::read(&write(dir, name, ssd)).unwrap_err().to_string()
}

#[test]
fn a_two_level_system_is_flattened_with_its_connectors_resolved_and_mapped_bindings() {
    let d = scratch("flat");
    let l = railrig::ssp::read(&write(&d, "rig.ssd", &ssd())).unwrap();
    let s = &l.structure;
    let names: Vec<&str> = s.components.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["src", "outer.g", "outer.inner.g"]);
    let params = |c: usize| s.components[c].parameters.clone();
    // .ssv through the prefix, then the .ssm: gain_factor 0.5 → k = 4·0.5; b unmapped
    assert_eq!(params(0), vec![("k".to_string(), Value::Real(2.0)), ("b".to_string(), Value::Real(0.25))]);
    assert_eq!(params(1), vec![("k".to_string(), Value::Real(3.0))]);
    // outer's binding "inner.g.k" names outer.inner.g
    assert_eq!(params(2), vec![("k".to_string(), Value::Real(5.0))]);
    let lin = |factor, offset| Some(Linear { factor, offset });
    let want = vec![
        Connection { start: Endpoint::system("drive"), end: Endpoint::new("src", "u"), transform: None },
        Connection { start: Endpoint::new("src", "y"), end: Endpoint::new("outer.g", "u"), transform: lin(2.0, 3.0) },
        Connection { start: Endpoint::new("outer.g", "y"), end: Endpoint::new("outer.inner.g", "u"), transform: lin(10.0, 1.0) },
        // inner.g.y → inner.y → ×0.5 → outer.y → out
        Connection { start: Endpoint::new("outer.inner.g", "y"), end: Endpoint::system("out"), transform: lin(0.5, 0.0) },
    ];
    let mut got = s.connections.clone();
    got.sort_by_key(|c| c.end.to_string());
    let mut want_sorted = want.clone();
    want_sorted.sort_by_key(|c| c.end.to_string());
    assert_eq!(got, want_sorted);

    // run: drive 1.5 → src.y = 2·1.5 + 0.25 = 3.25 → outer.g.u = 2·3.25 + 3 = 9.5 → outer.g.y = 28.5
    //      → outer.inner.g.u = 10·28.5 + 1 = 286 → outer.inner.g.y = 5·286 = 1430 (all exact in binary)
    let mut opts = Options::new(Time(0), Time(50_000_000), Duration(10_000_000), AlgorithmChoice::Jacobi(InputApprox::Hold));
    opts.drive = Some(Drive { t0: 0.0, dt: 1.0, names: vec!["drive".into()], data: vec![vec![1.5, 1.5]] });
    opts.observe = vec!["outer.inner.g.u".into()];
    let mut ex = Execution::new(s, opts).unwrap();
    ex.run(&mut [], |_| {}).unwrap();
    for (name, v) in [("src.y", 3.25), ("outer.g.y", 28.5), ("outer.inner.g.u", 286.0), ("outer.inner.g.y", 1430.0)] {
        let p = ex.probe(name).unwrap_or_else(|| panic!("no probe {name}")).clone();
        assert_eq!(ex.value(&p), v, "{name}");
    }
}

#[test]
fn railrig_simulate_runs_the_nested_system_by_its_flattened_names() {
    let d = scratch("cli");
    let ssd = write(&d, "rig.ssd", &ssd());
    let mut csv = String::from("time,drive\n");
    for i in 0..=10 {
        csv.push_str(&format!("{},1.5\n", i as f64 * 0.01));
    }
    std::fs::write(d.join("drive.csv"), csv).unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_railrig"))
        .args(["simulate", ssd.to_str().unwrap(), "--step", "0.01", "--drive", d.join("drive.csv").to_str().unwrap(), "--set", "outer.inner.g.b=0.5"])
        .args(["--var", "outer.inner.g.y", "--var", "outer.inner.g.u", "--out", d.join("r.csv").to_str().unwrap(), "--json"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(j["macro_steps"], 5);
    // --set reaches outer.inner.g by its flattened name: y = 5·286 + 0.5
    assert_eq!(j["final_values"]["outer.inner.g.y"].as_f64(), Some(1430.5));
    let text = std::fs::read_to_string(d.join("r.csv")).unwrap();
    assert_eq!(text.lines().next().unwrap(), "time,outer.inner.g.y,outer.inner.g.u");
    assert_eq!(text.lines().last().unwrap(), "0.05,1430.5,286");
}

#[test]
fn dangling_or_misdirected_system_connectors_and_bad_mappings_are_refused() {
    let d = scratch("errors");
    // nothing feeds outer.in
    let msg = err(&d, "dangling.ssd", &ssd().replace(r#"<ssd:Connection startElement="src" startConnector="y" endElement="outer" endConnector="in"><ssc:LinearTransformation factor="2" offset="3"/></ssd:Connection>"#, ""));
    assert!(msg.contains("dangling.ssd line") && msg.contains("system connector outer.in is dangling") && msg.contains("outer.g.u"), "{msg}");
    // nothing inside inner feeds inner.y
    let msg = err(&d, "dangling_out.ssd", &ssd().replace(r#"<ssd:Connection startElement="g" startConnector="y" endConnector="y"/>"#, ""));
    assert!(msg.contains("system connector outer.inner.y is dangling"), "{msg}");
    // a connector the sub-system does not declare
    let msg = err(&d, "undeclared.ssd", &ssd().replace(r#"endElement="inner" endConnector="u""#, r#"endElement="inner" endConnector="w""#));
    assert!(msg.contains("system 'outer.inner' has no connector 'w'"), "{msg}");
    // into a sub-system through its output
    let msg = err(&d, "direction.ssd", &ssd().replace(r#"endElement="outer" endConnector="in""#, r#"endElement="outer" endConnector="y""#));
    assert!(msg.contains("outer.y is an output connector of system 'outer'") && msg.contains("can end only at an input"), "{msg}");
    // a sub-system connector fed twice
    let msg = err(&d, "twice.ssd", &ssd().replace(r#"<ssd:Connection startConnector="drive" endElement="src" endConnector="u"/>"#, r#"<ssd:Connection startConnector="drive" endElement="src" endConnector="u"/><ssd:Connection startConnector="drive" endElement="outer" endConnector="in"/>"#));
    assert!(msg.contains("system connector outer.in is already fed by"), "{msg}");
    // flattened name clash: a root component named "outer.g"
    let msg = err(&d, "clash.ssd", &ssd().replace(r#"<ssd:Component name="src" source="resources/gain.fmu">"#, r#"<ssd:Component name="outer.g" source="resources/gain.fmu"/><ssd:Component name="src" source="resources/gain.fmu">"#));
    assert!(msg.contains("element name 'outer.g' is already used"), "{msg}");
    // a mapping entry for a parameter the .ssv does not have, with the .ssm's file and line
    std::fs::write(d.join("resources/src.ssm"), SSM.replace(r#"source="gain_factor""#, r#"source="gain_fctor""#)).unwrap();
    let msg = err(&d, "map.ssd", &ssd());
    assert!(msg.contains("(resources/src.ssm) line 4") && msg.contains("no parameter 'gain_fctor'"), "{msg}");
    // a LinearTransformation on a non-Real parameter
    std::fs::write(d.join("resources/src.ssv"), SSV.replace(r#"<ssv:Real value="0.5"/>"#, r#"<ssv:Integer value="2"/>"#)).unwrap();
    std::fs::write(d.join("resources/src.ssm"), SSM).unwrap();
    let msg = err(&d, "map_int.ssd", &ssd());
    assert!(msg.contains("needs a Real parameter, this one is Integer"), "{msg}");
    // a mapping file that is not there
    std::fs::remove_file(d.join("resources/src.ssm")).unwrap();
    let msg = err(&d, "map_missing.ssd", &ssd());
    assert!(msg.contains("parameter mapping file 'resources/src.ssm'"), "{msg}");
}

#[test]
fn an_inline_mapping_renames_a_system_level_binding() {
    let d = scratch("inline");
    // outer's binding names "inner.g.gain" → mapped to "inner.g.k" with ×2 + 1: k = 2·2 + 1 = 5
    let ssd = rig(&values(
        "outer",
        &[("inner.g.gain", 2.0)],
        r#"<ssd:ParameterMapping><ssm:ParameterMapping xmlns:ssm="http://ssp-standard.org/SSP1/SystemStructureParameterMapping" version="1.0">
  <ssm:MappingEntry source="inner.g.gain" target="inner.g.k"><ssc:LinearTransformation factor="2" offset="1"/></ssm:MappingEntry>
</ssm:ParameterMapping></ssd:ParameterMapping>"#,
    ));
    assert!(ssd.contains("inner.g.gain"));
    let l = railrig::ssp::read(&write(&d, "inline.ssd", &ssd)).unwrap();
    let g = l.structure.components.iter().find(|c| c.name == "outer.inner.g").unwrap();
    assert_eq!(g.parameters, vec![("k".to_string(), Value::Real(5.0))]);
}
