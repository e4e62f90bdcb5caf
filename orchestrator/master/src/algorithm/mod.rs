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
pub use jacobi::Jacobi;
pub use variable::{VariableStep, VariableStepOptions};

use crate::coupling::{Coupling, InputApprox};
use crate::error::Result;
use crate::time::Time;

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

/// Turns a discarded step into an error naming the component (fixed-step algorithms cannot retry).
pub(crate) fn require_complete(c: &mut Coupling, j: usize, t: Time, r: crate::slave::StepResult) -> Result<()> {
    if r == crate::slave::StepResult::Discarded {
        let m = &mut c.members[j];
        let log: Vec<String> = m.slave.take_log().iter().map(|l| format!("\n    {l}")).collect();
        return Err(crate::error::MasterError::Discarded { component: m.name.clone(), t: t.secs(), log: log.concat() });
    }
    Ok(())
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
    for j in order {
        let multiple = c.members[j].multiple;
        if n % multiple != 0 {
            continue;
        }
        let dt = t.after(h.times(multiple)).min(limit).since(t);
        c.set_inputs(j, t, approx, fresh)?;
        let r = c.step_member(j, t, dt)?;
        require_complete(c, j, t, r)?;
    }
    for j in 0..c.members.len() {
        if c.members[j].fresh_time == end && c.members[j].out_time < end {
            c.publish(j);
        }
    }
    Ok(end)
}
