//! Error-controlled variable step with rollback (OMSimulator `mav` style): save every FMU state, take a Jacobi
//! step with linearly extrapolated inputs, and compare, on every Real connection, the input the consumer was
//! given for the end of the step with the output the source actually produced there. The scaled error
//! `max |u_end − y_end| / (atol + rtol·|y_end|)` must be ≤ 1, else every FMU is restored and the step retried
//! smaller. The extrapolation error is O(h²), so the step scales with `err^(-1/2)` (safety 0.9, change limited
//! to [0.2, 2]). Offered only when every FMU can get and set its state and handle a variable step.
use super::{finish_pass, reaches, require_complete, Algorithm};
use crate::coupling::{Coupling, InputApprox, InputSource, Snapshot};
use crate::error::{MasterError, Result};
use crate::time::{Duration, Time};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VariableStepOptions {
    pub rtol: f64,
    pub atol: f64,
    pub min_step: Duration,
    pub max_step: Duration,
}

pub struct VariableStep {
    pub(crate) opts: VariableStepOptions,
    h: Duration,
    rejected: u64,
    snap: Snapshot,
}

impl VariableStep {
    pub(crate) fn new(opts: VariableStepOptions, initial: Duration) -> VariableStep {
        VariableStep { opts, h: initial, rejected: 0, snap: Snapshot::default() }
    }
}

impl VariableStep {
    /// Scaled coupling error of the step just taken (fresh values vs extrapolated inputs), and where.
    fn error(&self, c: &Coupling, end: Time) -> (f64, String) {
        let mut worst = (0.0f64, String::new());
        for m in &c.members {
            for (k, s) in m.in_src.iter().enumerate() {
                let InputSource::Output { member, index, factor, offset } = *s else { continue };
                let src = &c.members[member];
                let y_end = factor * src.fresh[index] + offset;
                // what the consumer was given: published value extrapolated to `end` (held if it cannot interpolate)
                let y0 = src.out[index];
                let slope = if m.caps.interpolate_inputs && src.out_time > src.prev_time {
                    (src.out[index] - src.prev[index]) / src.out_time.since(src.prev_time).secs()
                } else {
                    0.0
                };
                let u_end = factor * (y0 + slope * end.since(src.out_time).secs()) + offset;
                let e = (u_end - y_end).abs() / (self.opts.atol + self.opts.rtol * y_end.abs());
                if e > worst.0 || !e.is_finite() {
                    worst = (e, format!("{}.{} → {}.{}", src.name, src.out_names[index], m.name, m.in_names[k]));
                }
            }
        }
        worst
    }
}

impl Algorithm for VariableStep {
    fn name(&self) -> &'static str {
        "variable"
    }

    fn setup(&mut self, c: &Coupling) -> Result<()> {
        let lacking: Vec<&str> = c.members.iter().filter(|m| !m.caps.get_set_state).map(|m| m.name.as_str()).collect();
        if !lacking.is_empty() {
            return Err(MasterError::Unsupported(format!(
                "variable step needs rollback, but these FMUs cannot get and set their state (canGetAndSetFMUstate): {}",
                lacking.join(", ")
            )));
        }
        let lacking: Vec<&str> = c.members.iter().filter(|m| !m.caps.variable_step).map(|m| m.name.as_str()).collect();
        if !lacking.is_empty() {
            return Err(MasterError::Unsupported(format!(
                "variable step: these FMUs cannot handle a variable communication step (canHandleVariableCommunicationStepSize): {}",
                lacking.join(", ")
            )));
        }
        if self.opts.min_step.0 <= 0 || self.opts.min_step > self.opts.max_step {
            return Err(MasterError::Unsupported(format!(
                "variable step: need 0 < min step ({} s) <= max step ({} s)",
                self.opts.min_step.secs(),
                self.opts.max_step.secs()
            )));
        }
        self.h = self.h.clamp(self.opts.min_step, self.opts.max_step);
        Ok(())
    }

    fn step(&mut self, c: &mut Coupling, t: Time, limit: Time) -> Result<Time> {
        c.save_into(&mut self.snap)?;
        c.transfer_discrete()?;
        loop {
            let end = t.after(self.h).min(limit);
            let dt = end.since(t);
            let mut ended = None;
            for j in 0..c.members.len() {
                c.set_inputs(j, t, InputApprox::Linear, false)?;
                let r = c.step_member(j, t, dt)?;
                require_complete(c, j, t, dt, r, &mut ended)?;
            }
            if let Some(e) = ended {
                if !e.whole_step && e.reached > t {
                    // it ended inside the step: roll back and step to where it ended, so the run ends there
                    self.rejected += 1;
                    c.restore_all(&self.snap)?;
                    self.h = e.reached.since(t);
                    continue;
                }
                // an FMU that ended the simulation is not asked to redo the step for accuracy: it stands
                if reaches(ended) {
                    for j in 0..c.members.len() {
                        c.publish(j);
                    }
                }
                return finish_pass(c, t, end, ended);
            }
            let (err, culprit) = self.error(c, end);
            let factor = if err > 0.0 { (0.9 * err.powf(-0.5)).clamp(0.2, 2.0) } else { 2.0 };
            let scaled = |h: Duration, f: f64| Duration(((h.0 as f64) * f).round() as i64);
            if err <= 1.0 {
                for j in 0..c.members.len() {
                    c.publish(j);
                }
                // a step shortened by the limit says nothing about the next one: grow from the planned step
                let base = if dt < self.h { self.h } else { dt };
                self.h = scaled(base, factor).clamp(self.opts.min_step, self.opts.max_step);
                return Ok(end);
            }
            if dt <= self.opts.min_step {
                return Err(MasterError::StepTooSmall {
                    t: t.secs(),
                    min_step: self.opts.min_step.secs(),
                    error: err,
                    culprit,
                });
            }
            self.rejected += 1;
            c.restore_all(&self.snap)?;
            self.h = scaled(dt, factor.min(0.9)).clamp(self.opts.min_step, self.opts.max_step);
        }
    }

    fn rejected_steps(&self) -> u64 {
        self.rejected
    }
}
