//! The master's errors. Each names its culprit: the file, the component, the connection, the loop.
use crate::slave::SlaveError;

#[derive(Debug, thiserror::Error)]
pub enum MasterError {
    #[error(transparent)]
    Import(#[from] crate::import::ImportError),
    #[error(transparent)]
    Slave(#[from] SlaveError),
    #[error(transparent)]
    Time(#[from] crate::time::TimeError),
    #[error(transparent)]
    Ssp(#[from] crate::ssp::SspError),
    /// The system description is inconsistent with the FMUs (unknown name, wrong causality or type, ...).
    #[error("{0}")]
    Structure(String),
    /// The chosen algorithm cannot run this system.
    #[error("{0}")]
    Unsupported(String),
    #[error("algebraic loop with no delay: {cycle} (every FMU in it feeds its input straight through to the output; Gauss-Seidel needs one FMU in the loop whose outputs do not depend directly on its inputs — use the Jacobi algorithm, which delays every connection by one step)")]
    AlgebraicLoop { cycle: String },
    #[error("initialization did not converge after {iterations} exchanges of initial values; the loop: {cycle} (largest change in the last exchange: {change:e} at {culprit})")]
    InitLoop { iterations: usize, cycle: String, change: f64, culprit: String },
    #[error("variable step: the error estimate {error:.3} still exceeds 1 at the minimum step {min_step} s at t = {t} s (connection {culprit})")]
    StepTooSmall { t: f64, min_step: f64, error: f64, culprit: String },
    #[error("{component} discarded the step from t = {t} s (fmi2Discard){log}")]
    Discarded { component: String, t: f64, log: String },
    /// Not a failure: an FMU ended the simulation (fmi2Discard with fmi2Terminated), the run stops at `at`.
    /// [`crate::execution::Execution::step`] turns it into the run's end; an algorithm driven directly sees it
    /// as this error.
    #[error("{component} ended the simulation at t = {} s (fmi2Terminated){log}", .at.secs())]
    Terminated { component: String, at: crate::time::Time, log: String },
    #[error("{what}: {message}")]
    Io { what: String, message: String },
    /// The application asked the run to stop ([`crate::interrupt::request_stop`]); it stopped at `at` \[s\],
    /// after its observers recorded that point.
    #[error("stopped on request at t = {at} s")]
    Interrupted { at: f64 },
}

pub type Result<T> = std::result::Result<T, MasterError>;
