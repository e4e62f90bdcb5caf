//! The two-mass system with a probe FMU behind a LinearTransformation, run by the master's Jacobi: the
//! system of the cross-master SSP agreement tests (library and CLI).
use super::{test_fmus, two_mass};
use cosim::coupling::InputApprox;
use cosim::execution::{AlgorithmChoice, Execution, Options};
use cosim::system::{Linear, SystemStructure};
use cosim::time::{Duration, Time};

pub const STEP_NS: i64 = 100_000;
pub const STEPS: usize = 2000;
pub const VARS: [&str; 5] = ["mass.x", "mass.v", "spring.F", "spring.x", "probe.y"];

pub fn system() -> SystemStructure {
    let f = test_fmus();
    let (mut sys, _) = two_mass(f, 1e4, 0.1, 0.01);
    // a transformed connection: probe.u = 1000·mass.x + 1 (m → mm, offset), probe.y = 2·probe.u
    sys.add_component("probe", &f.gain).real("k", 2.0);
    sys.connections.push(cosim::system::Connection {
        start: cosim::system::Endpoint::new("mass", "x"),
        end: cosim::system::Endpoint::new("probe", "u"),
        transform: Some(Linear { factor: 1000.0, offset: 1.0 }),
    });
    sys.start_time = Some(0.0);
    sys.stop_time = Some(STEP_NS as f64 * 1e-9 * STEPS as f64);
    sys.step_size = Some(STEP_NS as f64 * 1e-9);
    sys
}

pub fn ours(sys: &SystemStructure, zero_init: bool, vars: &[&str]) -> Vec<Vec<f64>> {
    let mut opts = Options::new(
        Time(0),
        Time(STEP_NS * STEPS as i64),
        Duration(STEP_NS),
        AlgorithmChoice::Jacobi(InputApprox::Hold),
    );
    opts.zero_initial_connections = zero_init;
    opts.observe = vars.iter().map(|v| v.to_string()).collect();
    let mut ex = Execution::new(sys, opts).unwrap();
    ex.initialize().unwrap();
    let probes: Vec<_> = vars.iter().map(|v| ex.probe(v).unwrap_or_else(|| panic!("{v}")).clone()).collect();
    let mut rows = vec![Vec::new(); vars.len()];
    for _ in 0..STEPS {
        ex.step().unwrap();
        for (r, p) in rows.iter_mut().zip(&probes) {
            r.push(ex.value(p));
        }
    }
    rows
}

pub fn agree(label: &str, a: &[f64], b: &[f64]) {
    assert_eq!(a.len(), b.len(), "{label}: lengths");
    let mut worst = 0.0f64;
    for (i, (&x, &y)) in a.iter().zip(b).enumerate() {
        let d = (x - y).abs();
        assert!(
            d <= 1e-12 || d <= 1e-9 * x.abs().max(y.abs()),
            "{label} step {}: railrig {x} vs {y} (diff {d:e})",
            i + 1
        );
        worst = worst.max(d / x.abs().max(y.abs()).max(1e-300));
    }
    let peak = a.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    assert!(peak > 1e-6, "{label}: the signal is trivially zero (peak {peak})");
    eprintln!("{label}: {} steps agree, worst relative difference {worst:.2e}", a.len());
}
