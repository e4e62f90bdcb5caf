//! modelDescription.xml from a model's declarations: the one source for the XML the packager writes, the GUID
//! the binary checks, and the documentation page.
use crate::blob::fnv1a64;
use crate::model::{Model, ModelError, ModelInfo};
use crate::resources::Resources;
use crate::var::{validate, Var};
use modeldesc::{
    BaseUnit, CoSimulation, DefaultExperiment, LogCategory, ModelDescription, ModelStructure, NamingConvention, Unit,
};

/// Log categories every FMU built on this layer has, before the model's own.
pub const LAYER_LOG_CATEGORIES: [(&str, &str); 3] = [
    ("logStatusWarning", "Warnings: a call succeeded with a caveat"),
    ("logStatusError", "Errors: refused calls (illegal sequence, bad argument) and model failures"),
    ("logCalls", "Every fmi2 call with its arguments"),
];

/// The declared variables, validated.
pub fn variables<M: Model>(resources: &Resources) -> Result<Vec<Var>, ModelError> {
    let vars = M::variables(resources)?;
    validate(&vars).map_err(|e| ModelError(format!("{}: invalid variable declarations: {e}", M::INFO.identifier)))?;
    Ok(vars)
}

/// The GUID: a hash of everything the XML says about the model's interface, formatted as a UUID. Data-driven
/// variable sets thus get a new GUID when their data changes, and an FMU whose resources do not match its XML
/// is refused at instantiation.
pub fn guid(info: &ModelInfo, vars: &[Var]) -> String {
    let canon = format!("{info:?}\n{vars:?}");
    let a = fnv1a64(canon.as_bytes());
    let b = fnv1a64(format!("railrig/{}\n{canon}", canon.len()).as_bytes());
    format!(
        "{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}",
        (a >> 32) as u32,
        (a >> 16) as u16,
        a as u16,
        (b >> 48) as u16,
        b & 0xffff_ffff_ffff
    )
}

/// SI base-unit exponents (kg, m, s) and factor of the unit names RailRig uses; others get no BaseUnit.
fn base_unit(name: &str) -> Option<BaseUnit> {
    let (kg, m, s, factor) = match name {
        "s" => (0, 0, 1, 1.0),
        "m" => (0, 1, 0, 1.0),
        "mm" => (0, 1, 0, 1e-3),
        "kg" => (1, 0, 0, 1.0),
        "m/s" => (0, 1, -1, 1.0),
        "m/s2" => (0, 1, -2, 1.0),
        "N" => (1, 1, -2, 1.0),
        "kN" => (1, 1, -2, 1e3),
        "N/m" => (1, 0, -2, 1.0),
        "N.s/m" => (1, 0, -1, 1.0),
        "Pa" => (1, -1, -2, 1.0),
        "MPa" => (1, -1, -2, 1e6),
        "J" => (1, 2, -2, 1.0),
        "Hz" => (0, 0, -1, 1.0),
        _ => return None,
    };
    let nz = |x: i32| (x != 0).then_some(x);
    Some(BaseUnit { kg: nz(kg), m: nz(m), s: nz(s), factor: (factor != 1.0).then_some(factor), ..Default::default() })
}

/// The full model description for a model whose variables were read with `resources`.
pub fn model_description<M: Model>(resources: &Resources) -> Result<ModelDescription, ModelError> {
    let info = &M::INFO;
    let vars = variables::<M>(resources)?;
    let mut units: Vec<String> = vars.iter().filter_map(|v| v.unit.clone()).collect();
    units.sort();
    units.dedup();
    let model_variables: Vec<_> = vars.iter().map(Var::to_scalar_variable).collect();
    let model_structure = model_structure(&vars, &model_variables);
    let mut log_categories: Vec<LogCategory> = LAYER_LOG_CATEGORIES
        .iter()
        .chain(info.log_categories.iter())
        .map(|(n, d)| LogCategory { name: n.to_string(), description: Some(d.to_string()) })
        .collect();
    log_categories.dedup_by(|a, b| a.name == b.name);
    Ok(ModelDescription {
        fmi_version: "2.0".into(),
        model_name: info.name.into(),
        guid: guid(info, &vars),
        description: Some(info.description.into()),
        author: (!info.author.is_empty()).then(|| info.author.into()),
        version: Some(info.version.into()),
        copyright: None,
        license: None,
        generation_tool: Some(format!("RailRig fmi-export {}", env!("CARGO_PKG_VERSION"))),
        // No date: identical inputs must give identical archives.
        generation_date_and_time: None,
        variable_naming_convention: Some(NamingConvention::Structured),
        number_of_event_indicators: Some(0),
        model_exchange: None,
        co_simulation: Some(CoSimulation {
            model_identifier: info.identifier.into(),
            needs_execution_tool: Some(false),
            can_be_instantiated_only_once_per_process: Some(false),
            can_not_use_memory_management_functions: Some(true),
            can_get_and_set_fmu_state: Some(true),
            can_serialize_fmu_state: Some(true),
            provides_directional_derivative: Some(false),
            can_handle_variable_communication_step_size: Some(info.variable_step),
            can_interpolate_inputs: Some(info.input_derivative_order > 0),
            max_output_derivative_order: Some(info.max_output_derivative_order),
            can_run_asynchronuously: Some(false),
            source_files: Vec::new(),
        }),
        unit_definitions: units
            .into_iter()
            .map(|n| Unit { base_unit: base_unit(&n), name: n, display_units: vec![] })
            .collect(),
        type_definitions: Vec::new(),
        log_categories,
        default_experiment: info.default_experiment.map(|d| DefaultExperiment {
            start_time: Some(d.start_time),
            stop_time: Some(d.stop_time),
            tolerance: d.tolerance,
            step_size: d.step_size,
        }),
        vendor_annotations: Vec::new(),
        model_variables,
        model_structure,
    })
}

/// ModelStructure as the standard requires it for these variables, with each variable's declared
/// dependencies (`Var::depends_on` & co.) as 1-based variable indices in ascending order (§2.2.8). Undeclared
/// lists stay absent ("depends on all knowns"). `vars` has passed `validate`, so every known resolves.
fn model_structure(vars: &[Var], model_variables: &[modeldesc::ScalarVariable]) -> ModelStructure {
    use std::collections::HashMap;
    let index: HashMap<(crate::var::Kind, u32), u32> =
        vars.iter().enumerate().map(|(i, v)| ((v.kind, v.vr), i as u32 + 1)).collect();
    let mut ms = ModelStructure::derive(model_variables);
    let encode = |list: &[crate::var::Dependency]| {
        let mut deps: Vec<(u32, Option<modeldesc::DependencyKind>)> =
            list.iter().map(|d| (index[&(d.on.kind, d.on.vr)], d.kind)).collect();
        deps.sort_by_key(|d| d.0);
        let kinds = deps.iter().map(|d| d.1).collect::<Option<Vec<_>>>().filter(|k| !k.is_empty());
        (deps.into_iter().map(|d| d.0).collect::<Vec<_>>(), kinds)
    };
    for (i, v) in vars.iter().enumerate() {
        let at = i as u32 + 1;
        for (list, unknowns) in
            [(&v.dependencies, &mut ms.outputs), (&v.initial_dependencies, &mut ms.initial_unknowns)]
        {
            let Some(list) = list else { continue };
            if let Some(u) = unknowns.iter_mut().find(|u| u.index == at) {
                let (deps, kinds) = encode(list);
                u.dependencies = Some(deps);
                u.dependencies_kind = kinds;
            }
        }
    }
    ms
}

/// All log category names of a model, layer's first.
pub fn log_category_names(info: &ModelInfo) -> Vec<&'static str> {
    let mut v: Vec<&'static str> = LAYER_LOG_CATEGORIES.iter().map(|c| c.0).collect();
    for (n, _) in info.log_categories {
        if !v.contains(n) {
            v.push(n);
        }
    }
    v
}
