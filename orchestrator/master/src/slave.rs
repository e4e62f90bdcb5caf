//! The master's view of one FMU instance.
//!
//! Everything goes through value references and plain slices, never pointers, so a slave living in another
//! process (one batched message per call) can implement the same trait later. Batched get/set over lists the
//! master fixes up front keeps the per-step cost to one call per type and direction.
//!
//! Call order (the master keeps it; an implementation may rely on it, FMI 2.0 CS state machine):
//! 1. `set_*` of start values and parameters;
//! 2. [`Slave::enter_initialization`];
//! 3. any `set_*` / `get_*` (initial value exchange);
//! 4. [`Slave::exit_initialization`];
//! 5. per communication step: `set_*` inputs, optionally [`Slave::set_real_input_derivatives`],
//!    [`Slave::do_step`], `get_*` outputs; [`Slave::save_state`] / [`Slave::restore_state`] between steps;
//! 6. [`Slave::terminate`] (also after a failed step); dropping frees the instance.
use crate::time::{Duration, Time};

/// What an FMU said through its logger: status, category, message.
#[derive(Debug, Clone, PartialEq)]
pub struct LogLine {
    pub(crate) status: Status,
    pub category: String,
    pub message: String,
}

impl std::fmt::Display for LogLine {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "[{:?}] {}: {}", self.status, self.category, self.message)
    }
}

/// fmi2Status.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Status {
    Ok,
    Warning,
    Discard,
    Error,
    Fatal,
    Pending,
}

impl Status {
    pub(crate) fn from_raw(s: i32) -> Status {
        match s {
            0 => Status::Ok,
            1 => Status::Warning,
            2 => Status::Discard,
            3 => Status::Error,
            4 => Status::Fatal,
            _ => Status::Pending,
        }
    }
}

/// Outcome of a communication step that did not fail.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepResult {
    Complete,
    /// fmi2Discard: the FMU refused the step.
    Discarded,
    /// fmi2Discard with fmi2Terminated = true (FMI 2.0 §4.2.3): the FMU ended the simulation, its normal way to
    /// stop; `reached` is its fmi2LastSuccessfulTime (the step's start if it does not say).
    Terminated {
        reached: Time,
    },
}

/// A failed FMI call, with what the FMU logged since the previous call.
#[derive(Debug, Clone, thiserror::Error)]
#[error("{instance}: {call} returned {status:?}{}", log_suffix(.log))]
pub struct SlaveError {
    pub(crate) instance: String,
    pub(crate) call: &'static str,
    pub(crate) status: Status,
    pub log: Vec<LogLine>,
}

fn log_suffix(log: &[LogLine]) -> String {
    if log.is_empty() {
        "; the FMU logged nothing".to_string()
    } else {
        let lines: Vec<String> = log.iter().map(|l| format!("\n    {l}")).collect();
        format!("; the FMU logged:{}", lines.concat())
    }
}

/// Handle of a saved FMU state within one slave.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StateId(pub usize);

pub(crate) type SlaveResult<T> = Result<T, SlaveError>;

/// One co-simulation slave. See the module documentation for the call order.
pub trait Slave {
    fn instance_name(&self) -> &str;
    /// fmi2SetupExperiment + fmi2EnterInitializationMode.
    fn enter_initialization(&mut self, start: Time, stop: Option<Time>, tolerance: Option<f64>) -> SlaveResult<()>;
    fn exit_initialization(&mut self) -> SlaveResult<()>;
    fn get_real(&mut self, vr: &[u32], out: &mut [f64]) -> SlaveResult<()>;
    fn set_real(&mut self, vr: &[u32], values: &[f64]) -> SlaveResult<()>;
    fn get_integer(&mut self, vr: &[u32], out: &mut [i32]) -> SlaveResult<()>;
    fn set_integer(&mut self, vr: &[u32], values: &[i32]) -> SlaveResult<()>;
    fn get_boolean(&mut self, vr: &[u32], out: &mut [bool]) -> SlaveResult<()>;
    fn set_boolean(&mut self, vr: &[u32], values: &[bool]) -> SlaveResult<()>;
    /// Strings are copied into `out` (reusing its Strings' memory).
    fn get_string(&mut self, vr: &[u32], out: &mut [String]) -> SlaveResult<()>;
    fn set_string(&mut self, vr: &[u32], values: &[String]) -> SlaveResult<()>;
    /// First-order input derivatives (only for FMUs with canInterpolateInputs).
    fn set_real_input_derivatives(&mut self, vr: &[u32], values: &[f64]) -> SlaveResult<()>;
    fn do_step(&mut self, t: Time, dt: Duration) -> SlaveResult<StepResult>;
    /// Saves the FMU state; `reuse` overwrites a state saved before (no new allocation).
    fn save_state(&mut self, reuse: Option<StateId>) -> SlaveResult<StateId>;
    fn restore_state(&mut self, id: StateId) -> SlaveResult<()>;
    fn terminate(&mut self) -> SlaveResult<()>;
    /// Messages logged since the last call (drained).
    fn take_log(&mut self) -> Vec<LogLine>;
}
