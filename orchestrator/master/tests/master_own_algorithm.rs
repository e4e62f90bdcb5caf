//! An algorithm from outside the crate: the execution takes any `Box<dyn Algorithm>` and the algorithm works
//! on the public coupling. "Every member in index order, each seeing its sources' fresh values" on a chain
//! `drive → a → b` of rr_gain FMUs (y = k·u + b, the input set at the step start) gives b the value a
//! produced in the same step, one step ahead of Jacobi.
mod support;
use cosim::algorithm::Algorithm;
use cosim::coupling::{Coupling, DriveSignal, InputApprox};
use cosim::error::{MasterError, Result};
use cosim::execution::{AlgorithmChoice, Execution, Options};
use cosim::slave::StepResult;
use cosim::system::SystemStructure;
use cosim::time::{Duration, Time};
use support::test_fmus;

/// Fixed step; members step in index order, each from its sources' newest values; all publish at the end.
struct InIndexOrder;

impl Algorithm for InIndexOrder {
    fn name(&self) -> &'static str {
        "in-index-order"
    }

    fn setup(&mut self, _c: &Coupling) -> Result<()> {
        Ok(())
    }

    fn step(&mut self, c: &mut Coupling, t: Time, limit: Time) -> Result<Time> {
        let end = t.after(c.step).min(limit);
        let dt = end.since(t);
        c.transfer_discrete()?;
        for j in 0..c.members.len() {
            c.set_inputs(j, t, InputApprox::Hold, true)?;
            if c.step_member(j, t, dt)? == StepResult::Discarded {
                return Err(MasterError::Unsupported(format!(
                    "{} discarded the step at t = {} s",
                    c.members[j].name,
                    t.secs()
                )));
            }
        }
        for j in 0..c.members.len() {
            c.publish(j);
        }
        Ok(end)
    }
}

const H_NS: i64 = 10_000_000;
const STEPS: i64 = 20;

/// d(t_n) = 0.5·n at t_n = n·h.
fn drive() -> DriveSignal {
    DriveSignal {
        t0: 0.0,
        dt: H_NS as f64 * 1e-9,
        names: vec!["u".into()],
        data: vec![(0..=STEPS).map(|n| 0.5 * n as f64).collect()],
    }
}

/// a.y and b.y after each step of the chain drive → a (k = 1) → b (k = 2).
fn run(algorithm: Box<dyn Algorithm>) -> Vec<(f64, f64)> {
    let f = test_fmus();
    let mut s = SystemStructure::default();
    s.add_component("a", &f.gain).real("k", 1.0);
    s.add_component("b", &f.gain).real("k", 2.0);
    s.connect("a.y", "b.u");
    let mut opts =
        Options::new(Time(0), Time(STEPS * H_NS), Duration(H_NS), AlgorithmChoice::Jacobi(InputApprox::Hold));
    opts.drive = Some(drive());
    opts.drive_map = vec![("u".into(), "a.u".into())];
    let mut ex = Execution::with_algorithm(&s, opts, algorithm).unwrap();
    ex.initialize().unwrap();
    let (pa, pb) = (ex.probe("a.y").unwrap().clone(), ex.probe("b.y").unwrap().clone());
    (0..STEPS)
        .map(|_| {
            ex.step().unwrap();
            (ex.value(&pa), ex.value(&pb))
        })
        .collect()
}

#[test]
fn an_outside_algorithm_steps_the_chain_in_index_order() {
    let ours = run(Box::new(InIndexOrder));
    let jacobi = run(AlgorithmChoice::Jacobi(InputApprox::Hold).build(Duration(H_NS)));
    for (n, (&(a, b), &(_, b_jacobi))) in ours.iter().zip(&jacobi).enumerate() {
        // step n runs from t_n: a holds d(t_n) = 0.5·n; b, stepping after a, already has it
        let d = 0.5 * n as f64;
        assert!((a - d).abs() <= 1e-12, "a.y step {}: {a} vs {d}", n + 1);
        assert!((b - 2.0 * d).abs() <= 1e-12, "b.y step {}: {b} vs {}", n + 1, 2.0 * d);
        // Jacobi gives b the value a published at t_n: d(t_{n-1}) (initialization's d(0) at n = 0)
        let d_prev = 0.5 * n.saturating_sub(1) as f64;
        assert!((b_jacobi - 2.0 * d_prev).abs() <= 1e-12, "Jacobi b.y step {}: {b_jacobi} vs {}", n + 1, 2.0 * d_prev);
    }
}
