//! The format-neutral system structure: what SSP (or a single `.fmu`, or code) describes, before any FMU is
//! loaded. Names, not value references; [`crate::execution::Execution::new`] resolves and checks them against
//! the FMUs.
use std::path::PathBuf;

/// A start value or parameter binding.
#[derive(Debug, Clone, PartialEq)]
pub enum StartValue {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    String(String),
}

impl StartValue {
    pub(crate) fn type_name(&self) -> &'static str {
        match self {
            StartValue::Real(_) => "Real",
            StartValue::Integer(_) => "Integer",
            StartValue::Boolean(_) => "Boolean",
            StartValue::String(_) => "String",
        }
    }
}

/// One FMU instance in the system.
#[derive(Debug, Clone, PartialEq)]
pub struct Component {
    pub name: String,
    /// The `.fmu` file.
    pub source: PathBuf,
    /// Start values / parameter bindings by variable name, applied before initialization (later entries win).
    pub parameters: Vec<(String, StartValue)>,
    /// The component steps every `step_multiple` base steps (libcosim's decimation factor); 1 = every step.
    pub step_multiple: u32,
}

/// `component.variable`, or a system-level connector (`component` = `None`).
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct Endpoint {
    pub component: Option<String>,
    pub variable: String,
}

impl Endpoint {
    pub fn new(component: &str, variable: &str) -> Endpoint {
        Endpoint { component: Some(component.into()), variable: variable.into() }
    }
    pub fn system(connector: &str) -> Endpoint {
        Endpoint { component: None, variable: connector.into() }
    }
}

impl std::fmt::Display for Endpoint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.component {
            Some(c) => write!(f, "{c}.{}", self.variable),
            None => write!(f, "{}", self.variable),
        }
    }
}

/// `end = factor·start + offset` (SSP LinearTransformation; identity by default).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Linear {
    pub factor: f64,
    pub offset: f64,
}

impl Default for Linear {
    fn default() -> Self {
        Linear { factor: 1.0, offset: 0.0 }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Connection {
    pub start: Endpoint,
    pub end: Endpoint,
    pub transform: Option<Linear>,
}

/// Direction of a system-level connector.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ConnectorKind {
    Input,
    Output,
}

/// A system-level connector (Real only): inputs are played from a drive file, outputs are observable names.
#[derive(Debug, Clone, PartialEq)]
pub struct SystemConnector {
    pub name: String,
    pub kind: ConnectorKind,
}

#[derive(Debug, Clone, PartialEq, Default)]
pub struct SystemStructure {
    pub name: String,
    pub components: Vec<Component>,
    pub connections: Vec<Connection>,
    pub connectors: Vec<SystemConnector>,
    pub start_time: Option<f64>,
    pub stop_time: Option<f64>,
    /// Base step (from an annotation or the FMU's DefaultExperiment), if the file says.
    pub step_size: Option<f64>,
    /// The master algorithm the system was written for (`jacobi`, `gauss-seidel`, `variable`) and its input
    /// approximation (`hold`, `linear`), as the project's SSP annotation carries them (docs/master.md);
    /// names as `execution::AlgorithmName` and `coupling::InputApprox` parse them.
    pub algorithm: Option<String>,
    pub input_approximation: Option<String>,
    /// Connectors a system file declares on its components, checked against the FMUs' variables.
    pub declared: Vec<DeclaredConnector>,
}

/// An SSD component connector: name, kind (`input`, `output`, `parameter`, ...), type (`Real`, ...).
#[derive(Debug, Clone, PartialEq)]
pub struct DeclaredConnector {
    pub component: String,
    pub name: String,
    pub kind: String,
    pub type_name: Option<String>,
}

impl SystemStructure {
    /// A system of one FMU: every input is an open input (a drive file can feed it by name).
    pub fn single_fmu(source: PathBuf, instance: &str) -> SystemStructure {
        SystemStructure {
            name: instance.to_string(),
            components: vec![Component { name: instance.into(), source, parameters: Vec::new(), step_multiple: 1 }],
            ..Default::default()
        }
    }

    pub fn add_component(&mut self, name: &str, source: impl Into<PathBuf>) -> &mut Component {
        self.components.push(Component {
            name: name.into(),
            source: source.into(),
            parameters: Vec::new(),
            step_multiple: 1,
        });
        self.components.last_mut().unwrap()
    }

    pub fn connect(&mut self, from: &str, to: &str) {
        let (start, end) = (self.resolve_endpoint(from), self.resolve_endpoint(to));
        self.connections.push(Connection { start, end, transform: None });
    }

    pub fn component_mut(&mut self, name: &str) -> Option<&mut Component> {
        self.components.iter_mut().find(|c| c.name == name)
    }

    /// `"comp.var"` against this system's component names: the longest component name followed by a dot
    /// wins, so the components of a flattened nested system (`"sub.gain"`, see `ssp`) resolve as well as
    /// FMI structured variable names (`"gain.der(x)"`, `"a.b[1]"`); no match → `parse_endpoint`.
    pub fn resolve_endpoint(&self, s: &str) -> Endpoint {
        let owner = self
            .components
            .iter()
            .filter(|c| {
                s.len() > c.name.len() + 1 && s.starts_with(c.name.as_str()) && s.as_bytes()[c.name.len()] == b'.'
            })
            .max_by_key(|c| c.name.len());
        match owner {
            Some(c) => Endpoint::new(&c.name, &s[c.name.len() + 1..]),
            None => parse_endpoint(s),
        }
    }
}

/// `"a.x"` → component `a`, variable `x` (the first dot splits; FMI structured names keep their dots);
/// no dot → system connector.
pub(crate) fn parse_endpoint(s: &str) -> Endpoint {
    match s.split_once('.') {
        Some((c, v)) => Endpoint::new(c, v),
        None => Endpoint::system(s),
    }
}

impl Component {
    pub fn set(&mut self, name: &str, v: StartValue) -> &mut Component {
        self.parameters.push((name.into(), v));
        self
    }
    pub fn real(&mut self, name: &str, v: f64) -> &mut Component {
        self.set(name, StartValue::Real(v))
    }
}
