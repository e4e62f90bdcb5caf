//! Runs through the library: rollback bit for bit, variable step, step multiples and the power-bond observer
//! (the CLI's runs of the same FMUs: orchestrator/tests/simulate_cli.rs).
mod support;
use cosim::coupling::InputApprox;
use cosim::execution::{AlgorithmChoice, Execution, Options};
use cosim::system::SystemStructure;
use cosim::time::{Duration, Time};
use support::{test_fmus, two_mass};

#[test]
fn rollback_reproduces_a_step_bit_for_bit() {
    let (sys, _) = two_mass(test_fmus(), 1e4, 0.05, 0.01);
    let opts =
        Options::new(Time(0), Time(1_000_000_000), Duration(100_000), AlgorithmChoice::Jacobi(InputApprox::Linear));
    let mut ex = Execution::new(&sys, opts).unwrap();
    ex.initialize().unwrap();
    for _ in 0..137 {
        ex.step().unwrap();
    }
    let saved = ex.save().unwrap();
    let values = |ex: &Execution| ex.probes().iter().map(|p| ex.value(p).to_bits()).collect::<Vec<u64>>();
    let mut first = Vec::new();
    for _ in 0..25 {
        ex.step().unwrap();
        first.push(values(&ex));
    }
    ex.restore(&saved).unwrap();
    assert_eq!(ex.time(), Time(137 * 100_000));
    for (k, expected) in first.iter().enumerate() {
        ex.step().unwrap();
        assert_eq!(&values(&ex), expected, "step {} after restore differs", k + 1);
    }
}

#[test]
fn variable_step_rolls_back_and_meets_its_tolerance() {
    let (sys, wc) = two_mass(test_fmus(), 1e4, 0.05, 0.01);
    // initial step far beyond the Jacobi limit: the controller must reject and shrink it
    let h0 = Duration(((1.0 / wc) * 1e9) as i64);
    // the first step has no history to extrapolate from (held inputs, O(h) error): it needs a tiny step
    let v = cosim::algorithm::VariableStepOptions {
        rtol: 1e-3,
        atol: 1e-6,
        min_step: Duration(1),
        max_step: Duration(10_000_000),
    };
    let opts = Options::new(Time(0), Time(200_000_000), h0, AlgorithmChoice::Variable(v));
    let mut ex = Execution::new(&sys, opts).unwrap();
    let s = ex.run(&mut [], |_| {}).unwrap();
    assert!(s.rejected_steps > 0, "{s:?}");
    assert_eq!(s.end_time, 0.2);
    let x = ex.value(&ex.probe("mass.x").unwrap().clone());
    assert!(x.is_finite() && x.abs() < 0.02, "x = {x}");
    // the accepted steps grew far beyond the first one: fewer steps than a fixed step at the smallest size
    assert!(s.macro_steps < 20_000, "{s:?}");
}

#[test]
fn step_multiples_step_the_slow_member_less_often() {
    let f = test_fmus();
    let mut s = SystemStructure::default();
    s.add_component("src", &f.gain).real("b", 3.0);
    s.add_component("slow", &f.gain).step_multiple = 4;
    s.connect("src.y", "slow.u");
    let opts = Options::new(Time(0), Time(40_000_000), Duration(1_000_000), AlgorithmChoice::Jacobi(InputApprox::Hold));
    let mut ex = Execution::new(&s, opts).unwrap();
    let sum = ex.run(&mut [], |_| {}).unwrap();
    assert_eq!(sum.macro_steps, 40);
    assert_eq!(sum.fmu_steps, 40 + 10);
    assert_eq!(ex.value(&ex.probe("slow.y").unwrap().clone()), 3.0);
}

#[test]
fn power_bond_residual_shrinks_with_the_step() {
    let (sys, wc) = two_mass(test_fmus(), 1e4, 0.1, 0.01);
    let mut residual = Vec::new();
    for hw in [0.1, 0.05] {
        let h = Duration(((hw / wc) * 1e9).round() as i64);
        let mut opts = Options::new(Time(0), Time(100_000_000), h, AlgorithmChoice::Jacobi(InputApprox::Hold));
        opts.observe = vec!["mass.F".into(), "spring.v1".into()];
        let mut ex = Execution::new(&sys, opts).unwrap();
        let mut pb = cosim::observer::PowerBondObserver::new(vec![cosim::observer::PowerBond {
            name: "coupling".into(),
            input_a: "mass.F".into(),
            output_a: "mass.v".into(),
            input_b: "spring.v1".into(),
            output_b: "spring.F".into(),
        }]);
        ex.run(&mut [&mut pb], |_| {}).unwrap();
        let r = pb.reports()[0].clone();
        assert!(r.transmitted > 0.0 && r.relative_residual > 0.0);
        residual.push(r.absolute_residual);
    }
    // first-order coupling: halving the step roughly halves the energy residual
    let ratio = residual[0] / residual[1];
    assert!(ratio > 1.6 && ratio < 2.6, "residuals {residual:?}, ratio {ratio}");
}
