//! TWR on a co-simulated system (issue 9, the master's half): the `twr` library computes (noise, Welch FRF,
//! regularised inverse, drive updates with metrics, back-off, limits and ramps); this module plays the
//! drives on a system whose drive inputs are open, through the master's drive-input mechanism, and records
//! the responses with an observer.
//!
//! | module | what |
//! |---|---|
//! | [`rig`] | [`rig::SystemRig`]: one drive → one fresh run of the system → responses; limits checked before playing |
//! | [`identify`] | noise run → FRF; or a measured drive/response pair → FRF; band summary |
//! | [`run`] | the iteration loop over passes, failed runs handled as rejected passes |
//! | [`case`] | the `[noise]` and `[limits]` tables of a case file |
//!
//! Measured through the CLI (`orchestrator/tests/twr_cli.rs`, 6 drives × 12 responses, 200 Hz, 10 modes
//! 1.5–30 Hz, ζ = 3 %, 16384-sample frames, 60 averages):
//! - identify on `rr_linplant` = the `twr` library on the same records to 1.1e-10 of max |H| (drive-time
//!   rounding); H1 vs analytic by `twr::accuracy` (library study on the same 2478 s record: 78.8 % of the
//!   elements with γ² > 0.95 resolved to 2 % by their predicted error, none of them over 2 %; the rest is
//!   Welch leakage the record cannot average out, docs/twr.md "FRF accuracy");
//! - reachable target: worst RMS error 30.1 %, 1.36 %, 0.85 % → converged in 3 passes;
//! - unreachable target (independent noise): every channel within 1.3 % of the per-line least-squares optimum;
//! - `rr_clearance` (±0.2 mm free play, FRF at 30 % level), worst RMS error per pass:
//!   fixed β = 1: 38.9, 28.8, 29.7, 32.1, 36.1, 43.0, 57.9, 87.1, 146, 274, 559, 1217 % (diverges);
//!   back-off: 38.9, 28.8, 29.7 → revert, 15.6, 8.9, 5.1, 3.0, 1.8, 1.18, 0.90, 0.75, 0.65 % (converges).
pub mod case;
pub mod identify;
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
    pub fn context(self, c: String) -> TwrRunError {
        if c.is_empty() {
            self
        } else {
            TwrRunError::Context { error: Box::new(self), context: c }
        }
    }
}
