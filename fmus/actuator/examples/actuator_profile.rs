//! A fixed workload for instruction-count profiling (`valgrind --tool=callgrind`), which is repeatable on a
//! loaded machine where wall time is not: N communication steps of 0.25 ms of the vertical actuator's model
//! core along a 5 Hz, 2 mm rod motion under a command 1 mm ahead (the bench's operating point).
//!
//!     cargo build --release -p actuator --example actuator_profile
//!     valgrind --tool=callgrind target/release/examples/actuator_profile 20000
use actuator::{Actuator, Class, StepInputs};
use std::hint::black_box;

fn main() {
    let n: usize = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(20_000);
    let class = match std::env::args().nth(2).as_deref() {
        Some("coupler") => Class::Coupler,
        _ => Class::Vertical,
    };
    let a = Actuator::new(class.params()).unwrap();
    let h = 2.5e-4;
    let mut s = a.equilibrium(0.0, 0.0);
    let mut f = 0.0;
    for k in 0..n {
        let w = 2.0 * std::f64::consts::PI * 5.0;
        let t = k as f64 * h;
        let inp = StepInputs {
            y: 2e-3 * (w * t).sin(),
            v: 2e-3 * w * (w * t).cos(),
            a: 0.0,
            r: 2e-3 * (w * t).sin() + 1e-3,
            rdot: 0.0,
        };
        s = a.advance(black_box(&s), &inp, h);
        let e = inp.at(h);
        f += a.outputs(&s, e.y, e.v).force;
    }
    println!("{n} steps, mean F = {:.3} N", f / n as f64);
}
