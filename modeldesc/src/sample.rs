//! A valid description that sets every element and attribute this crate models, for round-trip and
//! cross-validation tests (here and in the workspace's `tests/` crate).
use crate::*;

/// Every element and every attribute, valid under the standard's rules.
#[doc(hidden)]
pub fn every_attribute() -> ModelDescription {
    let real = |_vr: u32, start: Option<f64>| RealVariable { start, ..Default::default() };
    let mut vars = vec![
        ScalarVariable::new("time", 0, VariableValue::Real(real(0, None))).with_causality(Causality::Independent),
        ScalarVariable {
            can_handle_multiple_set_per_time_instant: Some(false),
            ..ScalarVariable::new(
                "F_in",
                1,
                VariableValue::Real(RealVariable {
                    declared_type: Some("Force".into()),
                    attrs: RealType {
                        quantity: Some("Force".into()),
                        unit: Some("N".into()),
                        display_unit: Some("kN".into()),
                        relative_quantity: Some(false),
                        min: Some(-6.3e5),
                        max: Some(6.3e5),
                        nominal: Some(1e4),
                        unbounded: Some(false),
                    },
                    start: Some(0.0),
                    derivative: None,
                    reinit: None,
                }),
            )
            .with_causality(Causality::Input)
            .with_variability(Variability::Continuous)
            .with_description("force on the mass, \"positive up\" & <along z>\nsecond line\ttabbed")
        },
        ScalarVariable::new(
            "x",
            2,
            VariableValue::Real(RealVariable {
                attrs: RealType { unit: Some("m".into()), ..Default::default() },
                ..real(2, Some(0.001))
            }),
        )
        .with_causality(Causality::Output)
        .with_initial(Initial::Exact),
        ScalarVariable::new("der(x)", 3, VariableValue::Real(RealVariable { derivative: Some(3), ..real(3, None) }))
            .with_causality(Causality::Local),
        ScalarVariable::new(
            "v",
            4,
            VariableValue::Real(RealVariable { reinit: Some(true), ..real(4, Some(-1.5e-300)) }),
        )
        .with_causality(Causality::Output)
        .with_initial(Initial::Approx),
        ScalarVariable::new("der(v)", 5, VariableValue::Real(RealVariable { derivative: Some(5), ..real(5, None) })),
        ScalarVariable::new("m", 6, VariableValue::Real(real(6, Some(25_000.0))))
            .with_causality(Causality::Parameter)
            .with_variability(Variability::Fixed)
            .with_initial(Initial::Exact),
        ScalarVariable::new("omega_n", 7, VariableValue::Real(real(7, None)))
            .with_causality(Causality::CalculatedParameter)
            .with_variability(Variability::Tunable),
        ScalarVariable::new(
            "mode",
            8,
            VariableValue::Enumeration(EnumerationVariable {
                declared_type: "Mode".into(),
                quantity: Some("mode".into()),
                min: Some(1),
                max: Some(2),
                start: Some(1),
            }),
        )
        .with_causality(Causality::Parameter)
        .with_variability(Variability::Fixed),
        ScalarVariable::new(
            "steps",
            9,
            VariableValue::Integer(IntegerVariable {
                declared_type: Some("Count".into()),
                attrs: IntegerType { quantity: Some("count".into()), min: Some(0), max: Some(i32::MAX) },
                start: None,
            }),
        )
        .with_causality(Causality::Output)
        .with_variability(Variability::Discrete),
        ScalarVariable::new(
            "enabled",
            10,
            VariableValue::Boolean(BooleanVariable { declared_type: Some("Flag".into()), start: Some(true) }),
        )
        .with_causality(Causality::Parameter)
        .with_variability(Variability::Tunable),
        ScalarVariable::new(
            "label",
            11,
            VariableValue::String(StringVariable {
                declared_type: Some("Label".into()),
                start: Some("A end <left> & \"quoted\"".into()),
            }),
        )
        .with_causality(Causality::Parameter)
        .with_variability(Variability::Fixed),
        ScalarVariable::new("pi", 12, VariableValue::Real(real(12, Some(std::f64::consts::PI))))
            .with_variability(Variability::Constant),
        ScalarVariable::new("big", 13, VariableValue::Real(real(13, Some(f64::INFINITY))))
            .with_causality(Causality::Local)
            .with_variability(Variability::Discrete)
            .with_initial(Initial::Exact),
    ];
    vars[12].annotations.push(ToolAnnotation { name: "railrig".into(), content: "<Note text=\"constant\"/>".into() });
    let mut ms = ModelStructure::derive(&vars);
    ms.set_output_dependencies(3, vec![2, 3]);
    ms.outputs[0].dependencies_kind = Some(vec![DependencyKind::Dependent, DependencyKind::Dependent]);
    ms.derivatives[0].dependencies = Some(vec![5]);
    ms.derivatives[0].dependencies_kind = Some(vec![DependencyKind::Constant]);
    ModelDescription {
        fmi_version: "2.0".into(),
        model_name: "Every attribute".into(),
        guid: "{7d3e5a44-0c0b-4f7e-9a55-3f1f0f7b9e21}".into(),
        description: Some("sets every element & attribute".into()),
        author: Some("RailRig".into()),
        version: Some("0.1.0".into()),
        copyright: Some("(c) RailRig authors".into()),
        license: Some("MIT OR Apache-2.0".into()),
        generation_tool: Some("railrig modeldesc".into()),
        generation_date_and_time: Some("2026-12-12T07:00:00Z".into()),
        variable_naming_convention: Some(NamingConvention::Structured),
        number_of_event_indicators: Some(0),
        model_exchange: Some(ModelExchange {
            attributes: vec![
                ("modelIdentifier".into(), "every_me".into()),
                ("completedIntegratorStepNotNeeded".into(), "true".into()),
            ],
            source_files: vec!["me.c".into()],
        }),
        co_simulation: Some(CoSimulation {
            model_identifier: "every".into(),
            needs_execution_tool: Some(false),
            can_be_instantiated_only_once_per_process: Some(false),
            can_not_use_memory_management_functions: Some(true),
            can_get_and_set_fmu_state: Some(true),
            can_serialize_fmu_state: Some(true),
            provides_directional_derivative: Some(false),
            can_handle_variable_communication_step_size: Some(true),
            can_interpolate_inputs: Some(true),
            max_output_derivative_order: Some(1),
            can_run_asynchronuously: Some(false),
            source_files: vec!["cs.c".into(), "model.c".into()],
        }),
        unit_definitions: vec![
            Unit {
                name: "N".into(),
                base_unit: Some(BaseUnit { kg: Some(1), m: Some(1), s: Some(-2), ..Default::default() }),
                display_units: vec![DisplayUnit { name: "kN".into(), factor: Some(1e-3), offset: None }],
            },
            Unit {
                name: "m".into(),
                base_unit: Some(BaseUnit {
                    kg: Some(0),
                    m: Some(1),
                    s: Some(0),
                    a: Some(0),
                    k: Some(0),
                    mol: Some(0),
                    cd: Some(0),
                    rad: Some(0),
                    factor: Some(1.0),
                    offset: Some(0.0),
                }),
                display_units: vec![
                    DisplayUnit { name: "mm".into(), factor: Some(1000.0), offset: Some(0.0) },
                    DisplayUnit { name: "km".into(), factor: Some(0.001), offset: None },
                ],
            },
            Unit { name: "1".into(), base_unit: None, display_units: vec![] },
        ],
        type_definitions: vec![
            SimpleType {
                name: "Force".into(),
                description: Some("force in N".into()),
                kind: TypeKind::Real(RealType {
                    quantity: Some("Force".into()),
                    unit: Some("N".into()),
                    display_unit: Some("kN".into()),
                    relative_quantity: Some(false),
                    min: Some(-1e7),
                    max: Some(1e7),
                    nominal: Some(1e3),
                    unbounded: Some(false),
                }),
            },
            SimpleType {
                name: "Count".into(),
                description: None,
                kind: TypeKind::Integer(IntegerType { quantity: Some("count".into()), min: Some(0), max: None }),
            },
            SimpleType { name: "Flag".into(), description: None, kind: TypeKind::Boolean },
            SimpleType { name: "Label".into(), description: None, kind: TypeKind::String },
            SimpleType {
                name: "Mode".into(),
                description: Some("control mode".into()),
                kind: TypeKind::Enumeration(EnumerationType {
                    quantity: Some("mode".into()),
                    items: vec![
                        EnumerationItem { name: "displacement".into(), value: 1, description: Some("cmd in m".into()) },
                        EnumerationItem { name: "force".into(), value: 2, description: None },
                    ],
                }),
            },
        ],
        log_categories: vec![
            LogCategory { name: "logStatusError".into(), description: Some("errors".into()) },
            LogCategory { name: "logAll".into(), description: None },
        ],
        default_experiment: Some(DefaultExperiment {
            start_time: Some(0.0),
            stop_time: Some(10.0),
            tolerance: Some(1e-6),
            step_size: Some(2.5e-4),
        }),
        vendor_annotations: vec![
            ToolAnnotation { name: "railrig".into(), content: "\n      <Build profile=\"release\"/>\n    ".into() },
            ToolAnnotation { name: "empty".into(), content: String::new() },
        ],
        model_variables: vars,
        model_structure: ms,
    }
}
