//! Fixed-step Jacobi: every due member steps from the same published values, then all publish. Per-member step
//! multiples (libcosim's decimation): member `j` steps `multiple·h` every `multiple` base steps and publishes
//! when the base clock reaches the end of its step; its consumers see its values held (or extrapolated)
//! in between.
use super::{fixed_step, Algorithm};
use crate::coupling::{Coupling, InputApprox};
use crate::error::Result;
use crate::time::Time;

pub(crate) struct Jacobi {
    pub(crate) approx: InputApprox,
}

impl Jacobi {
    pub(crate) fn new(approx: InputApprox) -> Jacobi {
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
        // Inputs come from published values only, which change after the pass: stepping in any order is Jacobi.
        let n = c.members.len();
        fixed_step(c, t, limit, 0..n, self.approx, false)
    }
}
