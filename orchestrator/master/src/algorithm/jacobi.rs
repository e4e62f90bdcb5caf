//! Fixed-step Jacobi: every due member steps from the same published values, then all publish. Per-member step
//! multiples (libcosim's decimation): member `j` steps `multiple·h` every `multiple` base steps and publishes
//! when the base clock reaches the end of its step; its consumers see its values held (or extrapolated)
//! in between.
use super::{require_complete, Algorithm};
use crate::coupling::{Coupling, InputApprox};
use crate::error::Result;
use crate::time::Time;

pub struct Jacobi {
    pub approx: InputApprox,
}

impl Jacobi {
    pub fn new(approx: InputApprox) -> Jacobi {
        Jacobi { approx }
    }
}

impl Algorithm for Jacobi {
    fn name(&self) -> &'static str {
        "jacobi"
    }

    fn setup(&mut self, _c: &Coupling) -> Result<()> {
        Ok(())
    }

    fn step(&mut self, c: &mut Coupling, t: Time, limit: Time) -> Result<Time> {
        let h = c.step;
        let n = t.since(c.start).0 / h.0;
        let end = t.after(h).min(limit);
        c.transfer_discrete()?;
        // Inputs come from published values only, which change after the loop: stepping in any order is Jacobi.
        for j in 0..c.members.len() {
            let multiple = c.members[j].multiple;
            if n % multiple != 0 {
                continue;
            }
            let dt = t.after(h.times(multiple)).min(limit).since(t);
            c.set_inputs(j, t, self.approx, false)?;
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
}
