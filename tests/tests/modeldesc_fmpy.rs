//! modeldesc against fmpy 0.3.32: the writer's output passes fmpy's XSD and rule validation, and on a table of
//! deliberately broken descriptions our rule checker and fmpy both reject (or, where fmpy does not check a rule,
//! the table says so and the test holds fmpy to that, so a change in either tool shows up here).
use modeldesc::{
    sample, Causality, DependencyKind, Initial, ModelDescription, NamingConvention, Rule, Unit, Unknown, Variability,
    VariableValue,
};
use std::collections::HashMap;
use std::path::PathBuf;
use std::process::Command;

/// Runs `tests/python/modeldesc_validate.py` once over all files; returns path -> fmpy's problems.
fn fmpy_validate(files: &[PathBuf]) -> HashMap<String, Vec<String>> {
    let py = railrig_tests::require_python();
    let script = railrig_tests::workspace_root().join("tests/python/modeldesc_validate.py");
    let out = Command::new(py).arg(script).args(files).output().expect("run python");
    assert!(out.status.success(), "fmpy script failed: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("fmpy script prints JSON")
}

fn real_mut<'a>(md: &'a mut ModelDescription, name: &str) -> &'a mut modeldesc::RealVariable {
    let v = md.model_variables.iter_mut().find(|v| v.name == name).unwrap();
    match &mut v.value {
        VariableValue::Real(r) => r,
        _ => panic!("{name} is not Real"),
    }
}

fn var_mut<'a>(md: &'a mut ModelDescription, name: &str) -> &'a mut modeldesc::ScalarVariable {
    md.model_variables.iter_mut().find(|v| v.name == name).unwrap()
}

fn index(md: &ModelDescription, name: &str) -> u32 {
    md.variable_by_name(name).unwrap().0
}

struct Case {
    name: &'static str,
    rule: Rule,
    /// What fmpy 0.3.32 says about it (a substring of one of its problems); `None` for rules fmpy does not check.
    fmpy: Option<&'static str>,
    mutate: fn(&mut ModelDescription),
}

fn cases() -> Vec<Case> {
    vec![
        Case {
            name: "fmi-version-3",
            rule: Rule::FmiVersion,
            fmpy: Some("not allowed"),
            mutate: |md| md.fmi_version = "3.0".into(),
        },
        Case {
            name: "no-interface",
            rule: Rule::MissingInterface,
            fmpy: None,
            mutate: |md| {
                md.model_exchange = None;
                md.co_simulation = None;
            },
        },
        Case {
            name: "model-identifier-dash",
            rule: Rule::ModelIdentifier,
            fmpy: None,
            mutate: |md| md.co_simulation.as_mut().unwrap().model_identifier = "rr-msd".into(),
        },
        Case {
            name: "no-variables",
            rule: Rule::NoVariables,
            fmpy: Some("Missing child element(s)"),
            mutate: |md| {
                md.model_variables.clear();
                md.model_structure = Default::default();
            },
        },
        Case {
            name: "duplicate-name",
            rule: Rule::DuplicateName,
            fmpy: Some("is not unique"),
            mutate: |md| var_mut(md, "m").name = "x".into(),
        },
        Case {
            name: "illegal-structured-name",
            rule: Rule::IllegalName,
            fmpy: Some("not a legal variable name"),
            mutate: |md| var_mut(md, "m").name = "1m".into(),
        },
        Case {
            name: "illegal-flat-name-tab",
            rule: Rule::IllegalName,
            fmpy: Some("illegal tab character"),
            mutate: |md| {
                md.variable_naming_convention = Some(NamingConvention::Flat);
                var_mut(md, "m").name = "m\tx".into();
            },
        },
        Case {
            name: "continuous-integer",
            rule: Rule::NonRealContinuous,
            fmpy: Some("must have variability"),
            mutate: |md| var_mut(md, "steps").variability = Some(Variability::Continuous),
        },
        Case {
            name: "continuous-parameter",
            rule: Rule::IllegalCausalityVariability,
            fmpy: Some("is not allowed"),
            mutate: |md| var_mut(md, "m").variability = Some(Variability::Continuous),
        },
        Case {
            name: "parameter-approx",
            rule: Rule::IllegalInitial,
            fmpy: Some("is not allowed"),
            mutate: |md| var_mut(md, "m").initial = Some(Initial::Approx),
        },
        // FMI 2.0 §2.2.7: "It is not allowed to provide a value for initial if causality = input or independent";
        // fmpy's table admits (input, *, exact).
        Case {
            name: "input-with-initial",
            rule: Rule::IllegalInitial,
            fmpy: None,
            mutate: |md| var_mut(md, "F_in").initial = Some(Initial::Exact),
        },
        Case {
            name: "input-without-start",
            rule: Rule::StartRequired,
            fmpy: Some("has no start value"),
            mutate: |md| real_mut(md, "F_in").start = None,
        },
        Case {
            name: "parameter-without-start",
            rule: Rule::StartRequired,
            fmpy: Some("has no start value"),
            mutate: |md| real_mut(md, "m").start = None,
        },
        Case {
            name: "calculated-with-start",
            rule: Rule::StartForbidden,
            fmpy: Some("initial=\"calculated\" but provides a start value"),
            mutate: |md| real_mut(md, "der(x)").start = Some(1.0),
        },
        Case {
            name: "independent-with-start",
            rule: Rule::StartForbidden,
            fmpy: Some("causality=\"independent\" but provides a start value"),
            mutate: |md| real_mut(md, "time").start = Some(0.5),
        },
        Case {
            name: "two-independents",
            rule: Rule::Independent,
            fmpy: None,
            mutate: |md| {
                let v = var_mut(md, "big");
                v.causality = Some(Causality::Independent);
                v.variability = Some(Variability::Continuous);
                v.initial = None;
                real_mut(md, "big").start = None;
            },
        },
        Case {
            name: "start-above-max",
            rule: Rule::Bounds,
            fmpy: None,
            mutate: |md| real_mut(md, "F_in").start = Some(1e6),
        },
        Case {
            name: "undefined-unit",
            rule: Rule::UndefinedUnit,
            fmpy: Some("The unit \"mm2\""),
            mutate: |md| real_mut(md, "x").attrs.unit = Some("mm2".into()),
        },
        Case {
            name: "undefined-display-unit",
            rule: Rule::UndefinedDisplayUnit,
            fmpy: Some("The display unit \"MN\""),
            mutate: |md| real_mut(md, "F_in").attrs.display_unit = Some("MN".into()),
        },
        Case {
            name: "undefined-declared-type",
            rule: Rule::DeclaredType,
            fmpy: Some("which has not been defined"),
            mutate: |md| real_mut(md, "F_in").declared_type = Some("Nope".into()),
        },
        Case {
            name: "declared-type-of-other-base-type",
            rule: Rule::DeclaredType,
            fmpy: None,
            mutate: |md| {
                if let VariableValue::Integer(i) = &mut var_mut(md, "steps").value {
                    i.declared_type = Some("Force".into());
                }
            },
        },
        Case {
            name: "unit-defined-twice",
            rule: Rule::DuplicateDefinition,
            fmpy: None,
            mutate: |md| md.unit_definitions.push(Unit { name: "1".into(), ..Default::default() }),
        },
        Case {
            name: "derivative-out-of-range",
            rule: Rule::DerivativeIndex,
            fmpy: Some("index 99 which does not exist"),
            mutate: |md| real_mut(md, "der(x)").derivative = Some(99),
        },
        Case {
            name: "multiple-set-on-output",
            rule: Rule::MultipleSetNotInput,
            fmpy: None,
            mutate: |md| var_mut(md, "x").can_handle_multiple_set_per_time_instant = Some(true),
        },
        Case {
            name: "unknown-index-out-of-range",
            rule: Rule::StructureIndex,
            fmpy: Some("IndexError"),
            mutate: |md| md.model_structure.outputs.push(Unknown { index: 99, ..Default::default() }),
        },
        Case {
            name: "output-missing-from-outputs",
            rule: Rule::Outputs,
            fmpy: Some("ModelStructure/Outputs"),
            mutate: |md| {
                md.model_structure.outputs.remove(1);
            },
        },
        Case {
            name: "parameter-in-outputs",
            rule: Rule::Outputs,
            fmpy: Some("ModelStructure/Outputs"),
            mutate: |md| {
                let i = index(md, "m");
                md.model_structure.outputs.push(Unknown { index: i, ..Default::default() })
            },
        },
        Case {
            name: "non-derivative-in-derivatives",
            rule: Rule::Derivatives,
            fmpy: Some("must have the attribute \"derivative\""),
            mutate: |md| {
                let i = index(md, "x");
                md.model_structure.derivatives.push(Unknown { index: i, ..Default::default() })
            },
        },
        Case {
            name: "initial-unknown-missing",
            rule: Rule::InitialUnknowns,
            fmpy: Some("InitialUnknowns does not contain the expected set"),
            mutate: |md| {
                md.model_structure.initial_unknowns.pop();
            },
        },
        Case {
            name: "parameter-in-initial-unknowns",
            rule: Rule::InitialUnknowns,
            fmpy: Some("InitialUnknowns does not contain the expected set"),
            mutate: |md| {
                let i = index(md, "m");
                let ius = &mut md.model_structure.initial_unknowns;
                ius.push(Unknown { index: i, ..Default::default() });
                ius.sort_by_key(|u| u.index);
            },
        },
        Case {
            name: "dependencies-kind-length",
            rule: Rule::Dependencies,
            fmpy: Some("do not match"),
            mutate: |md| md.model_structure.outputs[0].dependencies_kind = Some(vec![DependencyKind::Dependent]),
        },
        Case {
            name: "output-depends-on-output",
            rule: Rule::Dependencies,
            fmpy: None,
            mutate: |md| {
                let i = index(md, "steps");
                md.model_structure.outputs[0].dependencies = Some(vec![i]);
                md.model_structure.outputs[0].dependencies_kind = None;
            },
        },
        Case {
            name: "start-after-stop",
            rule: Rule::DefaultExperiment,
            fmpy: None,
            mutate: |md| md.default_experiment.as_mut().unwrap().start_time = Some(20.0),
        },
    ]
}

#[test]
fn writer_output_and_broken_table_agree_with_fmpy() {
    let dir = tempfile::tempdir().unwrap();
    let mut files = Vec::new();
    let write = |name: &str, xml: String, files: &mut Vec<PathBuf>| {
        let p = dir.path().join(format!("{name}.xml"));
        std::fs::write(&p, xml).unwrap();
        files.push(p.clone());
        p
    };
    // Valid descriptions: the sample and the hand-written files, re-serialised by our writer.
    let valid = vec![
        ("sample", sample::every_attribute()),
        ("reference_style", ModelDescription::parse(&read_data("reference_style_me_cs.xml")).unwrap()),
        ("vendor_style", ModelDescription::parse(&read_data("vendor_style.xml")).unwrap()),
    ];
    let valid_paths: Vec<_> = valid.iter().map(|(n, md)| (n.to_string(), write(n, md.to_xml(), &mut files))).collect();

    let cases = cases();
    let mut ours = Vec::new();
    for c in &cases {
        let mut md = sample::every_attribute();
        (c.mutate)(&mut md);
        let violations = md.check();
        assert!(
            violations.iter().any(|v| v.rule == c.rule),
            "case {}: our checker did not report rule {:?}; it reported {:?}",
            c.name,
            c.rule,
            violations
        );
        ours.push(write(c.name, md.to_xml(), &mut files));
    }

    let fmpy = fmpy_validate(&files);
    for (name, p) in &valid_paths {
        let problems = &fmpy[&p.display().to_string()];
        assert!(problems.is_empty(), "fmpy rejects our writer's output for {name}: {problems:?}");
    }
    let mut mismatches = Vec::new();
    for (c, p) in cases.iter().zip(&ours) {
        let problems = &fmpy[&p.display().to_string()];
        if std::env::var_os("RAILRIG_SHOW_FMPY").is_some() {
            eprintln!("{}: {problems:?}", c.name);
        }
        let agrees = match c.fmpy {
            Some(says) => problems.iter().any(|p| p.contains(says)),
            None => problems.is_empty(),
        };
        if !agrees {
            mismatches.push(format!("case {}: expected fmpy to say {:?}; fmpy said {problems:?}", c.name, c.fmpy));
        }
    }
    assert!(mismatches.is_empty(), "{}", mismatches.join("\n"));
    // Every rule of the checker appears at least once in the table.
    let all = [
        Rule::FmiVersion,
        Rule::MissingInterface,
        Rule::ModelIdentifier,
        Rule::NoVariables,
        Rule::DuplicateName,
        Rule::IllegalName,
        Rule::NonRealContinuous,
        Rule::IllegalCausalityVariability,
        Rule::IllegalInitial,
        Rule::StartRequired,
        Rule::StartForbidden,
        Rule::Independent,
        Rule::Bounds,
        Rule::UndefinedUnit,
        Rule::UndefinedDisplayUnit,
        Rule::DeclaredType,
        Rule::DuplicateDefinition,
        Rule::DerivativeIndex,
        Rule::MultipleSetNotInput,
        Rule::StructureIndex,
        Rule::Outputs,
        Rule::Derivatives,
        Rule::InitialUnknowns,
        Rule::Dependencies,
        Rule::DefaultExperiment,
    ];
    for r in all {
        assert!(cases.iter().any(|c| c.rule == r), "rule {r:?} has no broken case");
    }
}

fn read_data(name: &str) -> String {
    std::fs::read_to_string(railrig_tests::workspace_root().join("modeldesc/tests/data").join(name)).unwrap()
}
