//! The FMI 2.0 modelDescription as plain Rust data.
//!
//! Field order follows the XSD (`fmi2ModelDescription.xsd`) so the writer can emit elements in that order.
//! Optional XML attributes are `Option`s so a file read and written again keeps what it said; where the spec gives a
//! default (causality, variability) the accessor methods apply it.

/// `<fmiModelDescription>`: the root element.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ModelDescription {
    /// `fmiVersion`, always "2.0" for this crate's writer; the reader accepts "2.0" and "2.0.x".
    pub fmi_version: String,
    pub model_name: String,
    pub guid: String,
    pub description: Option<String>,
    pub author: Option<String>,
    pub version: Option<String>,
    pub copyright: Option<String>,
    pub license: Option<String>,
    pub generation_tool: Option<String>,
    pub generation_date_and_time: Option<String>,
    pub variable_naming_convention: Option<NamingConvention>,
    pub number_of_event_indicators: Option<u32>,
    /// Model Exchange interface: read and kept, not interpreted.
    pub model_exchange: Option<ModelExchange>,
    pub co_simulation: Option<CoSimulation>,
    pub unit_definitions: Vec<Unit>,
    pub type_definitions: Vec<SimpleType>,
    pub log_categories: Vec<LogCategory>,
    pub default_experiment: Option<DefaultExperiment>,
    /// `<VendorAnnotations>`: each `<Tool>` kept with its inner XML verbatim.
    pub vendor_annotations: Vec<ToolAnnotation>,
    pub model_variables: Vec<ScalarVariable>,
    pub model_structure: ModelStructure,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NamingConvention {
    Flat,
    Structured,
}

impl NamingConvention {
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Flat => "flat",
            Self::Structured => "structured",
        }
    }
}

/// `<ModelExchange>`: attributes in document order and the listed source files; not interpreted.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ModelExchange {
    pub attributes: Vec<(String, String)>,
    pub source_files: Vec<String>,
}

impl ModelExchange {
    pub fn model_identifier(&self) -> Option<&str> {
        self.attributes.iter().find(|(k, _)| k == "modelIdentifier").map(|(_, v)| v.as_str())
    }
}

/// `<CoSimulation>` with every capability flag of FMI 2.0 (the spec's own spelling `canRunAsynchronuously`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CoSimulation {
    pub model_identifier: String,
    pub needs_execution_tool: Option<bool>,
    pub can_be_instantiated_only_once_per_process: Option<bool>,
    pub can_not_use_memory_management_functions: Option<bool>,
    pub can_get_and_set_fmu_state: Option<bool>,
    pub can_serialize_fmu_state: Option<bool>,
    pub provides_directional_derivative: Option<bool>,
    pub can_handle_variable_communication_step_size: Option<bool>,
    pub can_interpolate_inputs: Option<bool>,
    pub max_output_derivative_order: Option<u32>,
    /// XML attribute `canRunAsynchronuously` (sic, as in the standard).
    pub can_run_asynchronuously: Option<bool>,
    /// `<SourceFiles><File name=.../>`.
    pub source_files: Vec<String>,
}

/// `<Unit>` of `<UnitDefinitions>`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Unit {
    pub name: String,
    pub base_unit: Option<BaseUnit>,
    pub display_units: Vec<DisplayUnit>,
}

/// `<BaseUnit>`: SI exponents, factor and offset (all optional in the XML; exponents default 0, factor 1, offset 0).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct BaseUnit {
    pub kg: Option<i32>,
    pub m: Option<i32>,
    pub s: Option<i32>,
    pub a: Option<i32>,
    pub k: Option<i32>,
    pub mol: Option<i32>,
    pub cd: Option<i32>,
    pub rad: Option<i32>,
    pub factor: Option<f64>,
    pub offset: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Default)]
pub struct DisplayUnit {
    pub name: String,
    pub factor: Option<f64>,
    pub offset: Option<f64>,
}

/// `<SimpleType>` of `<TypeDefinitions>`.
#[derive(Debug, Clone, PartialEq)]
pub struct SimpleType {
    pub name: String,
    pub description: Option<String>,
    pub kind: TypeKind,
}

#[derive(Debug, Clone, PartialEq)]
pub enum TypeKind {
    Real(RealType),
    Integer(IntegerType),
    Boolean,
    String,
    Enumeration(EnumerationType),
}

/// Attributes shared by a Real `<SimpleType>` and a Real variable.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RealType {
    pub quantity: Option<String>,
    pub unit: Option<String>,
    pub display_unit: Option<String>,
    pub relative_quantity: Option<bool>,
    pub min: Option<f64>,
    pub max: Option<f64>,
    pub nominal: Option<f64>,
    pub unbounded: Option<bool>,
}

#[derive(Debug, Clone, PartialEq, Default)]
pub struct IntegerType {
    pub quantity: Option<String>,
    pub min: Option<i32>,
    pub max: Option<i32>,
}

#[derive(Debug, Clone, PartialEq, Default)]
pub struct EnumerationType {
    pub quantity: Option<String>,
    pub items: Vec<EnumerationItem>,
}

#[derive(Debug, Clone, PartialEq, Default)]
pub struct EnumerationItem {
    pub name: String,
    pub value: i32,
    pub description: Option<String>,
}

#[derive(Debug, Clone, PartialEq, Default)]
pub struct LogCategory {
    pub name: String,
    pub description: Option<String>,
}

#[derive(Debug, Clone, PartialEq, Default)]
pub struct DefaultExperiment {
    pub start_time: Option<f64>,
    pub stop_time: Option<f64>,
    pub tolerance: Option<f64>,
    pub step_size: Option<f64>,
}

/// `<Tool name=...>` inside `<VendorAnnotations>` (or a variable's `<Annotations>`); `content` is its inner XML,
/// byte for byte as read, written back unchanged.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ToolAnnotation {
    pub name: String,
    pub content: String,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    Local,
    Independent,
}

impl Causality {
    pub const ALL: [Causality; 6] =
        [Self::Parameter, Self::CalculatedParameter, Self::Input, Self::Output, Self::Local, Self::Independent];
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Parameter => "parameter",
            Self::CalculatedParameter => "calculatedParameter",
            Self::Input => "input",
            Self::Output => "output",
            Self::Local => "local",
            Self::Independent => "independent",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Variability {
    Constant,
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

impl Variability {
    pub const ALL: [Variability; 5] = [Self::Constant, Self::Fixed, Self::Tunable, Self::Discrete, Self::Continuous];
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Constant => "constant",
            Self::Fixed => "fixed",
            Self::Tunable => "tunable",
            Self::Discrete => "discrete",
            Self::Continuous => "continuous",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Initial {
    Exact,
    Approx,
    Calculated,
}

impl Initial {
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Exact => "exact",
            Self::Approx => "approx",
            Self::Calculated => "calculated",
        }
    }
}

/// `<ScalarVariable>`.
#[derive(Debug, Clone, PartialEq)]
pub struct ScalarVariable {
    pub name: String,
    pub value_reference: u32,
    pub description: Option<String>,
    /// Absent in the XML means `local`.
    pub causality: Option<Causality>,
    /// Absent in the XML means `continuous`.
    pub variability: Option<Variability>,
    pub initial: Option<Initial>,
    pub can_handle_multiple_set_per_time_instant: Option<bool>,
    pub value: VariableValue,
    /// `<Annotations><Tool .../>...</Annotations>` of the variable, kept verbatim.
    pub annotations: Vec<ToolAnnotation>,
}

/// The type element of a variable (`<Real>`, `<Integer>`, ...) with its attributes.
#[derive(Debug, Clone, PartialEq)]
pub enum VariableValue {
    Real(RealVariable),
    Integer(IntegerVariable),
    Boolean(BooleanVariable),
    String(StringVariable),
    Enumeration(EnumerationVariable),
}

#[derive(Debug, Clone, PartialEq, Default)]
pub struct RealVariable {
    pub declared_type: Option<String>,
    pub attrs: RealType,
    pub start: Option<f64>,
    /// 1-based index of the variable this one is the derivative of.
    pub derivative: Option<u32>,
    pub reinit: Option<bool>,
}

#[derive(Debug, Clone, PartialEq, Default)]
pub struct IntegerVariable {
    pub declared_type: Option<String>,
    pub attrs: IntegerType,
    pub start: Option<i32>,
}

#[derive(Debug, Clone, PartialEq, Default)]
pub struct BooleanVariable {
    pub declared_type: Option<String>,
    pub start: Option<bool>,
}

#[derive(Debug, Clone, PartialEq, Default)]
pub struct StringVariable {
    pub declared_type: Option<String>,
    pub start: Option<String>,
}

#[derive(Debug, Clone, PartialEq, Default)]
pub struct EnumerationVariable {
    /// Required for enumerations.
    pub declared_type: String,
    pub quantity: Option<String>,
    pub min: Option<i32>,
    pub max: Option<i32>,
    pub start: Option<i32>,
}

/// Which of the five base types a variable has.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum BaseType {
    Real,
    Integer,
    Boolean,
    String,
    Enumeration,
}

impl BaseType {
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Real => "Real",
            Self::Integer => "Integer",
            Self::Boolean => "Boolean",
            Self::String => "String",
            Self::Enumeration => "Enumeration",
        }
    }
}

impl VariableValue {
    pub fn base_type(&self) -> BaseType {
        match self {
            Self::Real(_) => BaseType::Real,
            Self::Integer(_) => BaseType::Integer,
            Self::Boolean(_) => BaseType::Boolean,
            Self::String(_) => BaseType::String,
            Self::Enumeration(_) => BaseType::Enumeration,
        }
    }
    pub fn declared_type(&self) -> Option<&str> {
        match self {
            Self::Real(v) => v.declared_type.as_deref(),
            Self::Integer(v) => v.declared_type.as_deref(),
            Self::Boolean(v) => v.declared_type.as_deref(),
            Self::String(v) => v.declared_type.as_deref(),
            Self::Enumeration(v) => Some(v.declared_type.as_str()),
        }
    }
    pub fn has_start(&self) -> bool {
        match self {
            Self::Real(v) => v.start.is_some(),
            Self::Integer(v) => v.start.is_some(),
            Self::Boolean(v) => v.start.is_some(),
            Self::String(v) => v.start.is_some(),
            Self::Enumeration(v) => v.start.is_some(),
        }
    }
}

impl ScalarVariable {
    /// A variable with no optional attribute set; use the builder methods to fill it in.
    pub fn new(name: impl Into<String>, value_reference: u32, value: VariableValue) -> Self {
        Self {
            name: name.into(),
            value_reference,
            description: None,
            causality: None,
            variability: None,
            initial: None,
            can_handle_multiple_set_per_time_instant: None,
            value,
            annotations: Vec::new(),
        }
    }
    /// Effective causality (`local` when absent).
    pub fn causality(&self) -> Causality {
        self.causality.unwrap_or(Causality::Local)
    }
    /// Effective variability (`continuous` when absent).
    pub fn variability(&self) -> Variability {
        self.variability.unwrap_or(Variability::Continuous)
    }
    /// Effective `initial`: the given one, or the spec's default for this causality/variability (FMI 2.0 §2.2.7,
    /// table of `initial` defaults). `None` where `initial` is not allowed at all (inputs, independent).
    pub fn effective_initial(&self) -> Option<Initial> {
        self.initial.or_else(|| crate::rules::default_initial(self.causality(), self.variability()))
    }
    pub fn with_description(mut self, d: impl Into<String>) -> Self {
        self.description = Some(d.into());
        self
    }
    pub fn with_causality(mut self, c: Causality) -> Self {
        self.causality = Some(c);
        self
    }
    pub fn with_variability(mut self, v: Variability) -> Self {
        self.variability = Some(v);
        self
    }
    pub fn with_initial(mut self, i: Initial) -> Self {
        self.initial = Some(i);
        self
    }
}

impl RealVariable {
    pub fn with_start(start: f64) -> Self {
        Self { start: Some(start), ..Default::default() }
    }
}

/// `<ModelStructure>`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ModelStructure {
    pub outputs: Vec<Unknown>,
    pub derivatives: Vec<Unknown>,
    pub initial_unknowns: Vec<Unknown>,
}

/// `<Unknown index=... dependencies=... dependenciesKind=...>`; `index` is 1-based into ModelVariables.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Unknown {
    pub index: u32,
    /// `None`: attribute absent (depends on everything); `Some(vec![])`: depends on nothing.
    pub dependencies: Option<Vec<u32>>,
    pub dependencies_kind: Option<Vec<DependencyKind>>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum DependencyKind {
    Dependent,
    Constant,
    Fixed,
    Tunable,
    Discrete,
}

impl DependencyKind {
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Dependent => "dependent",
            Self::Constant => "constant",
            Self::Fixed => "fixed",
            Self::Tunable => "tunable",
            Self::Discrete => "discrete",
        }
    }
}

impl ModelDescription {
    /// The variable with this name, and its 1-based index.
    pub fn variable_by_name(&self, name: &str) -> Option<(u32, &ScalarVariable)> {
        self.model_variables.iter().enumerate().find(|(_, v)| v.name == name).map(|(i, v)| (i as u32 + 1, v))
    }
    /// The unit of a Real variable: its own `unit`, else its declared type's; `None` for other types.
    pub fn unit_of<'a>(&'a self, v: &'a ScalarVariable) -> Option<&'a str> {
        let VariableValue::Real(r) = &v.value else { return None };
        r.attrs.unit.as_deref().or_else(|| {
            let ty = self.type_definitions.iter().find(|t| Some(t.name.as_str()) == r.declared_type.as_deref())?;
            match &ty.kind {
                TypeKind::Real(rt) => rt.unit.as_deref(),
                _ => None,
            }
        })
    }
    /// The variable at a 1-based index, as ModelStructure and `derivative` use.
    pub fn variable_at(&self, index: u32) -> Option<&ScalarVariable> {
        index.checked_sub(1).and_then(|i| self.model_variables.get(i as usize))
    }
}
