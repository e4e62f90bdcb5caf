//! TWR on a co-simulated system (the master's half): the `twr` library computes (noise, Welch FRF,
//! regularised inverse, drive updates with metrics, back-off, limits and ramps); this module plays the
//! drives on a system whose drive inputs are open, through the master's drive-input mechanism, and records
//! the responses with an observer.
//!
//! | module | what |
//! |---|---|
//! | [`rig`] | [`rig::SystemRig`]: one drive → one fresh run of the system → responses; limits checked before playing |
//! | [`history`] | the iteration-history directory: FRF, target, every pass's drive, response and errors |
//! | [`identify`] | noise run → FRF; or a measured drive/response pair → FRF; band summary |
//! | `level` | identification noise whose level and spectrum per drive follow the first drive |
//! | [`run`] | the iteration loop over passes, failed runs handled as rejected passes |
//! | [`case`] | the `[noise]` and `[limits]` tables of a case file |
//!
//! Measured figures of the CLI tests (`orchestrator/tests/twr_cli.rs`): docs/twr.md, "Status".
pub mod case;
pub mod history;
pub mod identify;
pub(crate) mod level;
pub mod rig;
pub mod run;

pub use rig::{RigOptions, SystemRig};

/// What can stop a TWR run; each says what to change.
#[derive(Debug, thiserror::Error)]
pub enum TwrRunError {
    #[error(transparent)]
    Master(#[from] cosim::error::MasterError),
    #[error(transparent)]
    Twr(#[from] ::twr::TwrError),
    #[error("{0}")]
    Input(String),
    /// A drive over an actuator limit: it was not played.
    #[error("drive limit: {0}; the drive was not played")]
    Limit(String),
    #[error("{error} ({context})")]
    Context { error: Box<TwrRunError>, context: String },
}

impl TwrRunError {
    /// Adds what was going on (empty = unchanged).
    pub(crate) fn context(self, c: String) -> TwrRunError {
        if c.is_empty() {
            self
        } else {
            TwrRunError::Context { error: Box::new(self), context: c }
        }
    }
}
