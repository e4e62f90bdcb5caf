//! Nested SSP systems and SSM parameter mappings: a two-level system tree flattened into components
//! `outer.g`, `outer.inner.g`, connections resolved through the sub-systems' connectors with their
//! LinearTransformations composed, parameters renamed and transformed by an `.ssm`, system-level bindings
//! relative to their system; the run through the library gives the chain's exact values;
//! a dangling system connector, a mis-directed one and a bad mapping are refused naming the culprit.
mod support;
use cosim::coupling::{DriveSignal, InputApprox};
use cosim::execution::{AlgorithmChoice, Execution, Options};
use cosim::system::{Connection, Endpoint, Linear, StartValue};
use cosim::time::{Duration, Time};
use std::path::Path;
use support::nested::{rig, scratch, ssd, values, write, SSM, SSV};

fn err(dir: &Path, name: &str, ssd: &str) -> String {
    cosim::ssp::read(&write(dir, name, ssd)).unwrap_err().to_string()
}

#[test]
fn a_two_level_system_is_flattened_with_its_connectors_resolved_and_mapped_bindings() {
    let d = scratch("flat");
    let l = cosim::ssp::read(&write(&d, "rig.ssd", &ssd())).unwrap();
    let s = &l.structure;
    let names: Vec<&str> = s.components.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["src", "outer.g", "outer.inner.g"]);
    let params = |c: usize| s.components[c].parameters.clone();
    // .ssv through the prefix, then the .ssm: gain_factor 0.5 → k = 4·0.5; b unmapped
    assert_eq!(params(0), vec![("k".to_string(), StartValue::Real(2.0)), ("b".to_string(), StartValue::Real(0.25))]);
    assert_eq!(params(1), vec![("k".to_string(), StartValue::Real(3.0))]);
    // outer's binding "inner.g.k" names outer.inner.g
    assert_eq!(params(2), vec![("k".to_string(), StartValue::Real(5.0))]);
    let lin = |factor, offset| Some(Linear { factor, offset });
    let want = vec![
        Connection { start: Endpoint::system("drive"), end: Endpoint::new("src", "u"), transform: None },
        Connection { start: Endpoint::new("src", "y"), end: Endpoint::new("outer.g", "u"), transform: lin(2.0, 3.0) },
        Connection {
            start: Endpoint::new("outer.g", "y"),
            end: Endpoint::new("outer.inner.g", "u"),
            transform: lin(10.0, 1.0),
        },
        // inner.g.y → inner.y → ×0.5 → outer.y → out
        Connection {
            start: Endpoint::new("outer.inner.g", "y"),
            end: Endpoint::system("out"),
            transform: lin(0.5, 0.0),
        },
    ];
    let mut got = s.connections.clone();
    got.sort_by_key(|c| c.end.to_string());
    let mut want_sorted = want.clone();
    want_sorted.sort_by_key(|c| c.end.to_string());
    assert_eq!(got, want_sorted);

    // run: drive 1.5 → src.y = 2·1.5 + 0.25 = 3.25 → outer.g.u = 2·3.25 + 3 = 9.5 → outer.g.y = 28.5
    //      → outer.inner.g.u = 10·28.5 + 1 = 286 → outer.inner.g.y = 5·286 = 1430 (all exact in binary)
    let mut opts =
        Options::new(Time(0), Time(50_000_000), Duration(10_000_000), AlgorithmChoice::Jacobi(InputApprox::Hold));
    opts.drive = Some(DriveSignal { t0: 0.0, dt: 1.0, names: vec!["drive".into()], data: vec![vec![1.5, 1.5]] });
    opts.observe = vec!["outer.inner.g.u".into()];
    let mut ex = Execution::new(s, opts).unwrap();
    ex.run(&mut [], |_| {}).unwrap();
    for (name, v) in [("src.y", 3.25), ("outer.g.y", 28.5), ("outer.inner.g.u", 286.0), ("outer.inner.g.y", 1430.0)] {
        let p = ex.probe(name).unwrap_or_else(|| panic!("no probe {name}")).clone();
        assert_eq!(ex.value(&p), v, "{name}");
    }
}

#[test]
fn dangling_or_misdirected_system_connectors_and_bad_mappings_are_refused() {
    let d = scratch("errors");
    // nothing feeds outer.in
    let msg = err(&d, "dangling.ssd", &ssd().replace(r#"<ssd:Connection startElement="src" startConnector="y" endElement="outer" endConnector="in"><ssc:LinearTransformation factor="2" offset="3"/></ssd:Connection>"#, ""));
    assert!(
        msg.contains("dangling.ssd line")
            && msg.contains("system connector outer.in is dangling")
            && msg.contains("outer.g.u"),
        "{msg}"
    );
    // nothing inside inner feeds inner.y
    let msg = err(
        &d,
        "dangling_out.ssd",
        &ssd().replace(r#"<ssd:Connection startElement="g" startConnector="y" endConnector="y"/>"#, ""),
    );
    assert!(msg.contains("system connector outer.inner.y is dangling"), "{msg}");
    // a connector the sub-system does not declare
    let msg = err(
        &d,
        "undeclared.ssd",
        &ssd().replace(r#"endElement="inner" endConnector="u""#, r#"endElement="inner" endConnector="w""#),
    );
    assert!(msg.contains("system 'outer.inner' has no connector 'w'"), "{msg}");
    // into a sub-system through its output
    let msg = err(
        &d,
        "direction.ssd",
        &ssd().replace(r#"endElement="outer" endConnector="in""#, r#"endElement="outer" endConnector="y""#),
    );
    assert!(
        msg.contains("outer.y is an output connector of system 'outer'") && msg.contains("can end only at an input"),
        "{msg}"
    );
    // a sub-system connector fed twice
    let msg = err(&d, "twice.ssd", &ssd().replace(r#"<ssd:Connection startConnector="drive" endElement="src" endConnector="u"/>"#, r#"<ssd:Connection startConnector="drive" endElement="src" endConnector="u"/><ssd:Connection startConnector="drive" endElement="outer" endConnector="in"/>"#));
    assert!(msg.contains("system connector outer.in is already fed by"), "{msg}");
    // flattened name clash: a root component named "outer.g"
    let msg = err(&d, "clash.ssd", &ssd().replace(r#"<ssd:Component name="src" source="resources/gain.fmu">"#, r#"<ssd:Component name="outer.g" source="resources/gain.fmu"/><ssd:Component name="src" source="resources/gain.fmu">"#));
    assert!(msg.contains("element name 'outer.g' is already used"), "{msg}");
    // a mapping entry for a parameter the .ssv does not have, with the .ssm's file and line
    std::fs::write(d.join("resources/src.ssm"), SSM.replace(r#"source="gain_factor""#, r#"source="gain_fctor""#))
        .unwrap();
    let msg = err(&d, "map.ssd", &ssd());
    assert!(msg.contains("(resources/src.ssm) line 4") && msg.contains("no parameter 'gain_fctor'"), "{msg}");
    // a LinearTransformation on a non-Real parameter
    std::fs::write(
        d.join("resources/src.ssv"),
        SSV.replace(r#"<ssv:Real value="0.5"/>"#, r#"<ssv:Integer value="2"/>"#),
    )
    .unwrap();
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
    let l = cosim::ssp::read(&write(&d, "inline.ssd", &ssd)).unwrap();
    let g = l.structure.components.iter().find(|c| c.name == "outer.inner.g").unwrap();
    assert_eq!(g.parameters, vec![("k".to_string(), StartValue::Real(5.0))]);
}
