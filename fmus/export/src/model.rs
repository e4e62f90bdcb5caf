//! What a model is: its static information, its variables (possibly from data in its resources), and its
//! equations. A model only ever sees [`Io`] (values by value reference) and [`Resources`]; no pointers.
use crate::io::Io;
use crate::resources::Resources;
use crate::var::Var;

/// Capability flags and metadata that do not depend on data.
#[derive(Debug, Clone, Copy)]
pub struct ModelInfo {
    /// `modelIdentifier`: the shared library's file name and the prefix of nothing (FMI 2 symbols are unprefixed).
    pub identifier: &'static str,
    pub name: &'static str,
    pub description: &'static str,
    pub author: &'static str,
    pub version: &'static str,
    /// `canHandleVariableCommunicationStepSize`.
    pub variable_step: bool,
    /// Highest input derivative order the model uses (0: `canInterpolateInputs="false"`).
    pub input_derivative_order: u32,
    /// `maxOutputDerivativeOrder`.
    pub max_output_derivative_order: u32,
    /// Instantiation refuses a missing resource location when true.
    pub needs_resources: bool,
    /// `DefaultExperiment`: start, stop, tolerance, step size.
    pub default_experiment: Option<DefaultExperiment>,
    /// Model-specific log categories `(name, description)`, in addition to the layer's.
    pub log_categories: &'static [(&'static str, &'static str)],
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DefaultExperiment {
    pub start_time: f64,
    pub stop_time: f64,
    pub tolerance: Option<f64>,
    pub step_size: Option<f64>,
}

/// What a step or an initialisation can report besides success.
#[derive(Debug, Clone, PartialEq)]
pub enum StepOutcome {
    /// The step reached the communication point.
    Done,
    /// The model asks to end the simulation (e.g. a limit was reached): `fmi2Discard`, the host can read
    /// `fmi2Terminated` = true and `fmi2LastSuccessfulTime`. The values at the end of the step are kept.
    Terminate(String),
}

/// A model failure: becomes `fmi2Error` with this message logged.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelError(pub String);

impl<S: Into<String>> From<S> for ModelError {
    fn from(s: S) -> Self {
        ModelError(s.into())
    }
}

/// Where a model logs: `log(category, message)` goes to the host logger when that category is enabled.
///
/// The status the host's logger receives follows the category: `logStatusWarning` → fmi2Warning,
/// `logStatusError` → fmi2Error, any other (the model's own, e.g. `logModel`) → fmi2OK. A warning also makes
/// the call that ran the model (fmi2DoStep, fmi2ExitInitializationMode, a getter in initialization mode)
/// return fmi2Warning (FMI 2.0 §2.1.3: "things are not quite right, but the computation can continue"); an
/// error logged by a model that then returns `Ok` makes the call fail with fmi2Error (the host was told the
/// instance is in error). To fail a call, return `Err(ModelError)`; `error` is for detail lines before that.
pub trait Log {
    fn log(&mut self, category: &str, message: &str);
    fn enabled(&self, category: &str) -> bool;
    /// A warning: category `logStatusWarning`, status fmi2Warning.
    fn warning(&mut self, message: &str) {
        self.log("logStatusWarning", message)
    }
    /// An error: category `logStatusError`, status fmi2Error.
    fn error(&mut self, message: &str) {
        self.log("logStatusError", message)
    }
}

/// A model of an FMI 2.0 co-simulation FMU.
///
/// Call order, enforced by the layer (the model can rely on it):
/// 1. [`Model::variables`] (also at packaging time, with the crate's `resources/` folder), then [`Model::new`].
/// 2. Host sets start values; [`Model::initialize`] at `fmi2ExitInitializationMode` (and before a read in
///    initialization mode after a write, so reads there see consistent values). Must be idempotent.
/// 3. [`Model::step`] per `fmi2DoStep`, from `io.time()` over `h`; input derivatives are available in `io` for
///    this step only.
/// 4. `fmi2Reset` drops the model and calls `new` again on fresh start values.
pub trait Model: Sized + Send + 'static {
    const INFO: ModelInfo;

    /// The variables, declared once. May depend on data in the resources (read at packaging time to write the
    /// XML, and again at instantiation: the GUID is a hash of this list, so binary and XML always agree).
    fn variables(resources: &Resources) -> Result<Vec<Var>, ModelError>;

    /// A new instance at its start values.
    fn new(resources: &Resources, io: &Io) -> Result<Self, ModelError>;

    /// Compute calculated parameters, initial states and outputs from parameters and inputs at `io.time()`.
    fn initialize(&mut self, io: &mut Io, log: &mut dyn Log) -> Result<(), ModelError>;

    /// Advance from `io.time()` by `h` (> 0); the layer sets `io.time()` to the end of the step afterwards.
    fn step(&mut self, io: &mut Io, h: f64, log: &mut dyn Log) -> Result<StepOutcome, ModelError>;

    /// Derivative of order `order` (1..=max_output_derivative_order) of output `vr` at the current time.
    fn output_derivative(&self, _io: &Io, _vr: u32, _order: u32) -> Option<f64> {
        None
    }

    /// Model state kept outside `Io` (everything in `Io` is saved by the layer). Default: none.
    fn save(&self, _out: &mut Vec<u8>) {}

    /// Restore what [`Model::save`] wrote; the layer has already checked the blob's integrity.
    fn load(&mut self, bytes: &[u8]) -> Result<(), ModelError> {
        if bytes.is_empty() {
            Ok(())
        } else {
            Err(ModelError(format!("model keeps no extra state but the blob carries {} bytes", bytes.len())))
        }
    }
}
