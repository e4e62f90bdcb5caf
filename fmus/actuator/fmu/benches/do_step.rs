//! One 0.25 ms fmi2DoStep of the vertical actuator through the C ABI (the `fmi2*` symbols this crate exports,
//! driven by `fmi_export::testing`), with the inputs a master sets every step, and the peer: the model's own
//! Rust step in the same run. Target: ≤ 0.5 µs.
//!
//!     cargo bench -p rr_actuator --bench do_step -- --warm-up-time 1 --measurement-time 3
use criterion::{criterion_group, criterion_main, Criterion};
use fmi_export::testing::{cpu_time, Fmu};
use rr_actuator::{vr, RrActuator};
use std::hint::black_box;

const H: f64 = 2.5e-4;

/// The master's inputs at step k: a 5 Hz, 2 mm command on a rod that follows it (states stay in the working
/// range for any number of iterations).
fn inputs(k: u64) -> [f64; 3] {
    let ph = 2.0 * std::f64::consts::PI * 5.0 * (k as f64) * H;
    [2e-3 * ph.sin(), 2e-3 * ph.sin(), 2e-3 * 31.4 * ph.cos()]
}

fn bench(c: &mut Criterion) {
    let api = fmi_export::linked_fmu!(rr_actuator);
    let mut fmu = Fmu::initialized::<RrActuator>(&api, None, |_| Ok(())).expect("rr_actuator initialised");
    let ins = [vr::CMD, vr::ROD_X, vr::ROD_V];
    let outs = [vr::F, vr::K, vr::C, vr::X_MEAS];
    let mut o = [0.0; 4];
    let mut k = 0u64;
    let mut one_step = || {
        let s = fmu.master_step(&ins, &inputs(k), k as f64 * H, H, &outs, &mut o);
        k += 1;
        black_box((s, o[0]));
    };
    c.bench_function("rr_actuator fmi2DoStep 0.25 ms (set 3 inputs, step, get 4 outputs), wall time", |b| {
        b.iter(&mut one_step)
    });
    c.bench_function("rr_actuator fmi2DoStep 0.25 ms (set 3 inputs, step, get 4 outputs), CPU time", |b| {
        b.iter_custom(|n| cpu_time(n, &mut one_step))
    });
    c.bench_function("rr_actuator fmi2DoStep alone, CPU time", |b| {
        b.iter_custom(|n| {
            cpu_time(n, || {
                black_box(fmu.do_step(k as f64 * H, H));
                k += 1;
            })
        })
    });
    // Every call above must have succeeded: a refused one would have left the instance in Error.
    assert_eq!(fmu.get_real(&outs, &mut o), 0, "rr_actuator still steps");
    assert!(o.iter().all(|x| x.is_finite()));
    drop(fmu);

    // Peer: the model's own Rust step at the same operating point (inputs built the same way, outputs
    // evaluated), without the FMI layer.
    let a = rr_actuator::Actuator::new(rr_actuator::Class::Vertical.params()).unwrap();
    let mut s = a.equilibrium(0.0, 0.0);
    let mut k = 0u64;
    c.bench_function("rr_actuator native advance 0.25 ms + outputs (model only, peer), CPU time", |b| {
        b.iter_custom(|n| {
            cpu_time(n, || {
                let [r, y, v] = inputs(k);
                let inp = rr_actuator::StepInputs { y, v, a: 0.0, r, rdot: 0.0 };
                s = a.advance(black_box(&s), &inp, H);
                let e = inp.at(H);
                black_box(a.outputs(&s, e.y, e.v).force);
                k += 1;
            })
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
