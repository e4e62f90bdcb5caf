//! Write -> read -> equal, hand-written files in other exporters' styles, and line numbers of malformed files.
use modeldesc::*;

fn data(name: &str) -> String {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(name);
    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

#[test]
fn every_attribute_is_valid_and_round_trips() {
    let md = sample::every_attribute();
    assert_eq!(md.check(), vec![], "the sample must satisfy every rule");
    let xml = md.to_xml();
    let back = ModelDescription::parse(&xml).unwrap_or_else(|e| panic!("{e}\n{xml}"));
    assert_eq!(back, md);
    // Writing again gives the same bytes: the writer is a function of the data alone.
    assert_eq!(back.to_xml(), xml);
}

#[test]
fn writer_emits_xsd_element_order() {
    let xml = sample::every_attribute().to_xml();
    let order = [
        "<ModelExchange",
        "<CoSimulation",
        "<UnitDefinitions>",
        "<TypeDefinitions>",
        "<LogCategories>",
        "<DefaultExperiment",
        "<VendorAnnotations>",
        "<ModelVariables>",
        "<ModelStructure>",
    ];
    let pos: Vec<usize> = order.iter().map(|t| xml.find(t).unwrap_or_else(|| panic!("{t} missing"))).collect();
    assert!(pos.windows(2).all(|w| w[0] < w[1]), "elements out of XSD order: {pos:?}");
    let ms = &xml[xml.find("<ModelStructure>").unwrap()..];
    let (o, d, i) =
        (ms.find("<Outputs>").unwrap(), ms.find("<Derivatives>").unwrap(), ms.find("<InitialUnknowns>").unwrap());
    assert!(o < d && d < i);
    // Indented: every element on its own line.
    assert!(xml.lines().count() > 60);
    assert!(xml.contains("\n  <CoSimulation"));
}

#[test]
fn reference_style_me_and_cs_read_without_loss() {
    let src = data("reference_style_me_cs.xml");
    let md = ModelDescription::parse(&src).unwrap();
    assert_eq!(md.check(), vec![]);
    assert_eq!(md.model_exchange.as_ref().unwrap().model_identifier(), Some("BouncingBall"));
    assert_eq!(md.model_exchange.as_ref().unwrap().source_files, vec!["all.c".to_string()]);
    let cs = md.co_simulation.as_ref().unwrap();
    assert_eq!(cs.can_handle_variable_communication_step_size, Some(true));
    assert_eq!(cs.can_interpolate_inputs, None);
    assert_eq!(md.unit_definitions.len(), 4);
    assert_eq!(md.unit_definitions[1].display_units[0].factor, Some(3.6));
    assert_eq!(md.unit_definitions[3].base_unit.as_ref().unwrap().offset, Some(273.15));
    assert_eq!(md.model_variables.len(), 9);
    let (idx, v) = md.variable_by_name("der(v)").unwrap();
    assert_eq!(idx, 5);
    let VariableValue::Real(r) = &v.value else { panic!() };
    assert_eq!(r.derivative, Some(4));
    assert_eq!(md.model_structure.derivatives[1].dependencies, Some(vec![]));
    assert_eq!(md.model_structure.initial_unknowns[1].dependencies_kind, Some(vec![DependencyKind::Dependent]));
    assert_eq!(md.default_experiment.as_ref().unwrap().step_size, Some(0.01));
    assert_eq!(ModelDescription::parse(&md.to_xml()).unwrap(), md);
}

#[test]
fn vendor_style_reads_without_loss() {
    let src = data("vendor_style.xml");
    let md = ModelDescription::parse(&src).unwrap();
    assert_eq!(md.check(), vec![]);
    assert_eq!(md.variable_naming_convention, Some(NamingConvention::Structured));
    assert_eq!(md.description.as_deref(), Some("Quarter car with an enumerated mode, \"quoted\" & escaped text"));
    let me = md.model_exchange.as_ref().unwrap();
    assert_eq!(me.model_identifier(), Some("Vehicle_Suspension_me"));
    assert!(me.attributes.contains(&("completedIntegratorStepNotNeeded".into(), "true".into())));
    let cs = md.co_simulation.as_ref().unwrap();
    assert_eq!(cs.model_identifier, "Vehicle_Suspension");
    assert_eq!(cs.can_handle_variable_communication_step_size, Some(true)); // written as "1"
    assert_eq!(cs.max_output_derivative_order, Some(1));
    assert_eq!(cs.can_run_asynchronuously, Some(false));
    // Vendor annotations are kept verbatim, comments and entity references included.
    let tool = &md.vendor_annotations[0];
    assert_eq!(tool.name, "SomeTool");
    assert!(tool.content.contains("<st:Option key=\"a &amp; b\">value with &lt;markup&gt;</st:Option>"));
    assert!(tool.content.contains("<!-- a comment the reader must keep -->"));
    assert_eq!(md.vendor_annotations[1], ToolAnnotation { name: "Empty".into(), content: String::new() });
    let (_, road) = md.variable_by_name("road.z").unwrap();
    assert_eq!(road.can_handle_multiple_set_per_time_instant, Some(true));
    let (_, mode) = md.variable_by_name("mode").unwrap();
    assert_eq!(
        mode.value,
        VariableValue::Enumeration(EnumerationVariable {
            declared_type: "Modes".into(),
            quantity: None,
            min: Some(1),
            max: Some(3),
            start: Some(2)
        })
    );
    let TypeKind::Enumeration(e) = &md.type_definitions[1].kind else { panic!() };
    assert_eq!(
        e.items.iter().map(|i| (i.name.as_str(), i.value)).collect::<Vec<_>>(),
        [("off", 1), ("passive", 2), ("active", 3)]
    );
    let (_, label) = md.variable_by_name("label").unwrap();
    assert_eq!(
        label.value,
        VariableValue::String(StringVariable {
            declared_type: Some("Label".into()),
            start: Some("front <left>".into())
        })
    );
    let (_, ws) = md.variable_by_name("'wheel speed'[1]").unwrap();
    assert_eq!(ws.annotations[0].content, "<Hint plot=\"true\"/>");
    let (_, lum) = md.variable_by_name("lum").unwrap();
    let VariableValue::Real(r) = &lum.value else { panic!() };
    assert_eq!(r.start, Some(f64::INFINITY));
    let TypeKind::Real(force) = &md.type_definitions[0].kind else { panic!() };
    assert_eq!((force.min, force.max, force.display_unit.as_deref()), (Some(-1e7), Some(1e7), Some("kN")));
    assert_eq!(
        md.model_structure.outputs[0].dependencies_kind,
        Some(vec![DependencyKind::Dependent, DependencyKind::Fixed])
    );
    assert_eq!(ModelDescription::parse(&md.to_xml()).unwrap(), md);
}

#[test]
fn malformed_files_report_their_line() {
    let src = data("reference_style_me_cs.xml");
    // Unclosed tag on a known line.
    let mut lines: Vec<&str> = src.lines().collect();
    let target = lines.iter().position(|l| l.contains("name=\"v_min\"")).unwrap();
    let broken = lines[target].replace("description=", "description");
    lines[target] = &broken;
    let e = ModelDescription::parse(&lines.join("\n")).unwrap_err();
    assert_eq!(e.line as usize, target + 1, "{e}");

    // A value of the wrong type is reported at its element.
    let bad = src.replace("valueReference=\"6\"", "valueReference=\"six\"");
    let e = ModelDescription::parse(&bad).unwrap_err();
    let line = src.lines().position(|l| l.contains("valueReference=\"6\"")).unwrap() + 1;
    assert_eq!(e.line as usize, line, "{e}");
    assert!(e.message.contains("valueReference") && e.message.contains("six"), "{e}");

    // Missing required attribute.
    let bad = src.replace("name=\"g\" ", "");
    let e = ModelDescription::parse(&bad).unwrap_err();
    assert!(e.message.contains("required attribute name"), "{e}");

    // Truncated file.
    let e = ModelDescription::parse(&src[..src.len() / 2]).unwrap_err();
    assert!(e.line > 1, "{e}");
    assert!(ModelDescription::parse_bytes(b"<a>\xff</a>").unwrap_err().message.contains("UTF-8"));
    assert!(ModelDescription::parse("<fmiModelDescription fmiVersion=\"3.0\" modelName=\"a\" guid=\"g\"/>").is_err());
}

#[test]
fn derived_structure_is_what_the_rules_expect() {
    let mut md = sample::every_attribute();
    md.model_structure = ModelStructure::derive(&md.model_variables);
    assert_eq!(md.check(), vec![]);
    let names = |l: &[Unknown]| l.iter().map(|u| md.variable_at(u.index).unwrap().name.clone()).collect::<Vec<_>>();
    assert_eq!(names(&md.model_structure.outputs), ["x", "v", "steps"]);
    assert_eq!(names(&md.model_structure.derivatives), ["der(x)", "der(v)"]);
    assert_eq!(names(&md.model_structure.initial_unknowns), ["der(x)", "v", "der(v)", "omega_n", "steps"]);
}

#[test]
fn unit_comes_from_the_variable_or_its_declared_type() {
    let md = ModelDescription::parse(&data("reference_style_me_cs.xml")).unwrap();
    let unit = |n: &str| md.unit_of(md.variable_by_name(n).unwrap().1);
    assert_eq!(unit("h"), Some("m")); // declaredType Position
    assert_eq!(unit("der(v)"), Some("m/s2")); // declaredType Acceleration
    assert_eq!(unit("T_ambient"), Some("degC")); // own unit
    assert_eq!(unit("e"), None);
}
