//! Co-simulation algorithms behind one interface (libcosim's split): the [`crate::execution::Execution`] owns
//! the [`Coupling`] and asks the algorithm to advance it.
//!
//! Call order (contract): [`Algorithm::setup`] once, after the coupling is built and before initialization;
//! then [`Algorithm::step`] repeatedly from the start time, each call starting where the last one ended.
//! After an error the coupling is in an undefined state (the execution terminates the slaves).
mod gauss_seidel;
mod jacobi;
mod variable;

pub use gauss_seidel::GaussSeidel;
pub(crate) use jacobi::Jacobi;
pub use variable::{VariableStep, VariableStepOptions};

use crate::coupling::{Coupling, InputApprox};
use crate::error::{MasterError, Result};
use crate::slave::StepResult;
use crate::time::{Duration, Time};

pub trait Algorithm {
    fn name(&self) -> &'static str;
    /// Checks that the system suits the algorithm (capabilities, step multiples, loops).
    fn setup(&mut self, c: &Coupling) -> Result<()>;
    /// Advances every member from `t` (a communication point) to at most `limit`; returns the time reached,
    /// where every member's outputs are published.
    fn step(&mut self, c: &mut Coupling, t: Time, limit: Time) -> Result<Time>;
    /// The stepping order (member indices) of a sequential algorithm; `None` when members step independently.
    fn order(&self) -> Option<&[usize]> {
        None
    }
    /// Rejected (rolled back) steps so far; 0 for algorithms without rollback.
    fn rejected_steps(&self) -> u64 {
        0
    }
}

/// An FMU that ended the simulation during a pass: the member, where it got (its fmi2LastSuccessfulTime) and
/// whether that is the end of the step it was asked to take.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Ended {
    pub(crate) member: usize,
    pub(crate) reached: Time,
    pub(crate) whole_step: bool,
}

/// Turns a discarded step into an error naming the component (fixed-step algorithms cannot retry). A step
/// whose FMU ended the simulation is kept aside in `ended` (the pass goes on, [`finish_pass`] decides); of
/// several, the one that fell short of its step, then the earliest.
pub(crate) fn require_complete(
    c: &mut Coupling,
    j: usize,
    t: Time,
    dt: Duration,
    r: StepResult,
    ended: &mut Option<Ended>,
) -> Result<()> {
    match r {
        StepResult::Complete => Ok(()),
        StepResult::Discarded => {
            let m = &mut c.members[j];
            Err(MasterError::Discarded { component: m.name.clone(), t: t.secs(), log: log_text(m.slave.as_mut()) })
        }
        StepResult::Terminated { reached } => {
            let e = Ended { member: j, reached, whole_step: reached == t.after(dt) };
            if ended.is_none_or(|o| (e.whole_step, e.reached) < (o.whole_step, o.reached)) {
                *ended = Some(e);
            }
            Ok(())
        }
    }
}

/// Whether a pass stands: no FMU ended the simulation short of its step (then the caller publishes).
pub(crate) fn reaches(ended: Option<Ended>) -> bool {
    ended.is_none_or(|e| e.whole_step)
}

/// After a pass from `t` to `end`: when an FMU ended the simulation, the run stops at `end` if the pass stands
/// ([`reaches`]), else at `t`, reported as [`MasterError::Terminated`].
pub(crate) fn finish_pass(c: &mut Coupling, t: Time, end: Time, ended: Option<Ended>) -> Result<Time> {
    let Some(e) = ended else { return Ok(end) };
    let at = if reaches(ended) { end } else { t };
    let m = &mut c.members[e.member];
    Err(MasterError::Terminated { component: m.name.clone(), at, log: log_text(m.slave.as_mut()) })
}

fn log_text(s: &mut dyn crate::slave::Slave) -> String {
    s.take_log().iter().map(|l| format!("\n    {l}")).collect::<Vec<_>>().concat()
}

/// One fixed base step from `t` (at most to `limit`) of the members in `order`: each member due at this base step
/// (per its step multiple) takes its inputs (`fresh`: its sources' newest values, else the published ones),
/// steps, and must complete; then every member whose step ends here publishes. Returns the time reached.
/// Jacobi and Gauss-Seidel differ only in `order` and `fresh`.
pub(crate) fn fixed_step(
    c: &mut Coupling,
    t: Time,
    limit: Time,
    order: impl IntoIterator<Item = usize>,
    approx: InputApprox,
    fresh: bool,
) -> Result<Time> {
    let h = c.step;
    let n = t.since(c.start).0 / h.0;
    let end = t.after(h).min(limit);
    c.transfer_discrete()?;
    let mut ended = None;
    for j in order {
        let multiple = c.members[j].multiple;
        if n % multiple != 0 {
            continue;
        }
        let dt = t.after(h.times(multiple)).min(limit).since(t);
        c.set_inputs(j, t, approx, fresh)?;
        let r = c.step_member(j, t, dt)?;
        require_complete(c, j, t, dt, r, &mut ended)?;
    }
    if reaches(ended) {
        for j in 0..c.members.len() {
            if c.members[j].fresh_time == end && c.members[j].out_time < end {
                c.publish(j);
            }
        }
    }
    finish_pass(c, t, end, ended)
}
