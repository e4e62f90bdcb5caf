//! SSP round trip and cross-master agreement: the same `.ssp` in libcosimpy (fixed-step Jacobi) and in the
//! master's Jacobi agree to 1e-9 relative (1e-12 absolute near zero); fmpy's `simulate_ssp`, with its documented differences matched (connections start at 0.0 without an
//! initial exchange, SSD bindings ignored — passed as its parameter_set instead —, LinearTransformation
//! ignored, rows stamped with the step start), agrees to 1e-9.
mod support;
use cosim::coupling::InputApprox;
use cosim::execution::{AlgorithmChoice, Execution, Options};
use cosim::system::StartValue;
use cosim::time::{Duration, Time};
use support::probe_system::{agree, ours, system, STEPS, STEP_NS, VARS};
use support::{scratch, test_fmus};

#[test]
fn ssp_round_trip_keeps_the_system() {
    let sys = system();
    let path = scratch("round-trip").join("two_mass.ssp");
    cosim::ssp::write_ssp(&sys, &path).unwrap();
    // written through a temporary file renamed into place: nothing else is left beside the archive
    let beside: Vec<String> = std::fs::read_dir(path.parent().unwrap())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(beside, ["two_mass.ssp"], "files beside the archive");
    let back = cosim::ssp::read(&path).unwrap();
    let s = &back.structure;
    assert_eq!(s.components.len(), 3);
    assert_eq!(s.connections, sys.connections);
    for (a, b) in s.components.iter().zip(&sys.components) {
        assert_eq!(a.name, b.name);
        assert_eq!(a.parameters, b.parameters);
        assert!(a.source.exists(), "{}", a.source.display());
    }
    assert_eq!(s.step_size, sys.step_size);
    assert_eq!(s.stop_time, sys.stop_time);
    // connectors declared with kind and type from the FMUs
    assert!(s.declared.iter().any(|d| d.component == "spring"
        && d.name == "x1"
        && d.kind == "input"
        && d.type_name.as_deref() == Some("Real")));
    // and the run from the archive equals the run from the structure built in code, bit for bit
    let a = ours(&sys, false, &VARS);
    let b = ours(s, false, &VARS);
    assert_eq!(a, b);
}

#[test]
fn libcosim_and_fmpy_agree_with_railrig_jacobi() {
    let sys = system();
    let path = scratch("peers").join("two_mass.ssp");
    cosim::ssp::write_ssp(&sys, &path).unwrap();
    let mut params = serde_json::Map::new();
    for c in &sys.components {
        for (k, v) in &c.parameters {
            if let StartValue::Real(x) = v {
                params.insert(format!("{}.{k}", c.name), serde_json::json!(x));
            }
        }
    }
    let fmpy_vars = ["mass.x", "mass.v", "spring.F", "probe.u"];
    let mut args = vec![
        path.display().to_string(),
        STEP_NS.to_string(),
        STEPS.to_string(),
        serde_json::Value::Object(params).to_string(),
    ];
    args.extend(VARS.iter().map(|s| s.to_string()));
    args.push("probe.u".into());
    let v = support::python_json("master_libcosim.py", &args);
    let col = |tool: &str, name: &str| -> Vec<f64> {
        v[tool][name]
            .as_array()
            .unwrap_or_else(|| panic!("{tool} lacks {name}"))
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };

    // libcosim: same SSP (bindings, initial exchange, LinearTransformation), same step
    let r = ours(&sys, false, &VARS);
    for (k, name) in VARS.iter().enumerate() {
        agree(&format!("libcosim {name}"), &r[k], &col("libcosim", name));
    }

    // fmpy: zero initial connections, its parameter_set for the bindings, rows k = post-step values of step k+1
    let mut fsys = sys.clone();
    fsys.connections.retain(|c| c.transform.is_none()); // fmpy ignores LinearTransformation:
    fsys.connect("mass.x", "probe.u"); //                  it copies the value unchanged
    let r = ours(&fsys, true, &fmpy_vars);
    let t = col("fmpy", "time");
    assert!(t.len() >= STEPS, "fmpy ran {} steps", t.len());
    assert!((t[1] - STEP_NS as f64 * 1e-9).abs() < 1e-15 && t[0] == 0.0, "fmpy stamps rows with the step start");
    for (k, name) in fmpy_vars.iter().enumerate() {
        let f = col("fmpy", name);
        if *name == "probe.u" {
            // an input connector's row holds the value just copied for the *next* step
            agree(&format!("fmpy {name}"), &r[k][1..], &f[..STEPS - 1]);
        } else {
            agree(&format!("fmpy {name}"), &r[k], &f[..STEPS]);
        }
    }
}

#[test]
fn ssd_with_ssv_bindings_system_connectors_and_errors() {
    let f = test_fmus();
    let dir = scratch("ssd");
    std::fs::create_dir_all(dir.join("resources")).unwrap();
    std::fs::copy(&f.gain, dir.join("resources/gain.fmu")).unwrap();
    std::fs::write(
        dir.join("resources/gains.ssv"),
        r#"<?xml version="1.0" encoding="UTF-8"?>
<ssv:ParameterSet xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="p">
  <ssv:Parameters>
    <ssv:Parameter name="g.k"><ssv:Real value="4"/></ssv:Parameter>
  </ssv:Parameters>
</ssv:ParameterSet>"#,
    )
    .unwrap();
    let ssd = r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="s">
  <ssd:System name="s">
    <ssd:Connectors><ssd:Connector name="drive" kind="input"><ssc:Real/></ssd:Connector></ssd:Connectors>
    <ssd:Elements>
      <ssd:Component name="g" source="resources/gain.fmu">
        <ssd:Connectors><ssd:Connector name="u" kind="input"><ssc:Real/></ssd:Connector></ssd:Connectors>
        <ssd:ParameterBindings><ssd:ParameterBinding source="resources/gains.ssv" prefix="g."/></ssd:ParameterBindings>
      </ssd:Component>
      <ssd:Component name="h" source="resources/gain.fmu"/>
    </ssd:Elements>
    <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>
      <ssv:ParameterSet version="1.0" name="sys"><ssv:Parameters>
        <ssv:Parameter name="h.b"><ssv:Real value="0.5"/></ssv:Parameter>
      </ssv:Parameters></ssv:ParameterSet>
    </ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>
    <ssd:Connections>
      <ssd:Connection startConnector="drive" endElement="g" endConnector="u"><ssc:LinearTransformation factor="2" offset="0"/></ssd:Connection>
      <ssd:Connection startElement="g" startConnector="y" endElement="h" endConnector="u"/>
    </ssd:Connections>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="0.1"/>
</ssd:SystemStructureDescription>"#;
    std::fs::write(dir.join("s.ssd"), ssd).unwrap();
    let l = cosim::ssp::read(&dir.join("s.ssd")).unwrap();
    let s = &l.structure;
    assert_eq!(s.components[0].parameters, vec![("k".to_string(), StartValue::Real(4.0))]);
    assert_eq!(s.components[1].parameters, vec![("b".to_string(), StartValue::Real(0.5))]);
    assert_eq!(s.stop_time, Some(0.1));
    // drive 1.5 → g.u = 3 → g.y = 12 → h.y = 12.5 (after the one-step Jacobi delay)
    let mut opts =
        Options::new(Time(0), Time(100_000_000), Duration(10_000_000), AlgorithmChoice::Jacobi(InputApprox::Hold));
    opts.drive = Some(cosim::coupling::DriveSignal {
        t0: 0.0,
        dt: 1.0,
        names: vec!["drive".into()],
        data: vec![vec![1.5, 1.5]],
    });
    let mut ex = Execution::new(s, opts).unwrap();
    ex.run(&mut [], |_| {}).unwrap();
    assert_eq!(ex.value(&ex.probe("g.y").unwrap().clone()), 12.0);
    assert_eq!(ex.value(&ex.probe("h.y").unwrap().clone()), 12.5);
    // errors name file and line
    std::fs::write(
        dir.join("bad.ssd"),
        ssd.replace(
            "<ssd:Component name=\"h\" source=\"resources/gain.fmu\"/>",
            "<ssd:SignalDictionaryReference name=\"d\" dictionary=\"x\"/>",
        ),
    )
    .unwrap();
    let msg = cosim::ssp::read(&dir.join("bad.ssd")).unwrap_err().to_string();
    assert!(msg.contains("bad.ssd line 11") && msg.contains("signal dictionaries are not supported"), "{msg}");
    std::fs::write(dir.join("trunc.ssd"), &ssd[..300]).unwrap();
    let msg = cosim::ssp::read(&dir.join("trunc.ssd")).unwrap_err().to_string();
    assert!(msg.contains("trunc.ssd line") && msg.contains("malformed XML"), "{msg}");
}
