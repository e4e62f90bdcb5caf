//! Stopping a run on request (the command-line tool asks on SIGINT and SIGTERM): a running
//! [`crate::execution::Execution::run`] stops at its next communication point with
//! [`crate::error::MasterError::Interrupted`], and its observers write what they recorded, as after any other
//! error. A request stays: every later run stops at once too.
//!
//! The library installs no signal handler; an application asks through [`request_stop`], which also tells it
//! whether a run will answer (if none is running, the application ends the process itself, after
//! [`crate::import::unzip::remove_extract_dirs`]).
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

static REQUESTED: AtomicBool = AtomicBool::new(false);
static RUNNING: AtomicUsize = AtomicUsize::new(0);

/// Asks every run to stop. `true`: a run is going on and will stop by itself at its next communication point;
/// `false`: none is, or a stop was already asked for (a second request) — nothing will answer, so the caller
/// should end the process.
pub fn request_stop() -> bool {
    let again = REQUESTED.swap(true, Ordering::SeqCst);
    !again && RUNNING.load(Ordering::SeqCst) > 0
}

/// Whether a stop was asked for.
pub(crate) fn stop_requested() -> bool {
    REQUESTED.load(Ordering::Relaxed)
}

/// Marks a run as going on (one that checks [`stop_requested`] at every communication point) while it lives.
pub(crate) struct Running;

impl Running {
    pub(crate) fn new() -> Running {
        RUNNING.fetch_add(1, Ordering::SeqCst);
        Running
    }
}

impl Drop for Running {
    fn drop(&mut self) {
        RUNNING.fetch_sub(1, Ordering::SeqCst);
    }
}
