//! A fixed workload through the C ABI for instruction-count profiling (`valgrind --tool=callgrind`), the
//! counterpart of `actuator_profile` (model core only): N master steps of 0.25 ms on the `fmi2*` symbols of
//! this crate, at the operating point of `benches/do_step.rs` (5 Hz, 2 mm command on a rod that follows it).
//! The per-step cost is the difference of two runs, (I(2N) − I(N)) / N, which cancels start-up and
//! instantiation.
//!
//!     cargo build --release -p rr_actuator --example abi_profile
//!     valgrind --tool=callgrind target/release/examples/abi_profile 20000 [master|step]
//!
//! `master` (default): fmi2SetReal of cmd, rod.x, rod.v + fmi2DoStep + fmi2GetReal of F, K, C, x_meas.
//! `step`: the inputs once, then fmi2DoStep alone.
use fmi_export::testing::{check, Fmu};
use rr_actuator::{vr, RrActuator};
use std::hint::black_box;

fn main() -> Result<(), String> {
    let n: u64 = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(20_000);
    let master = std::env::args().nth(2).as_deref() != Some("step");
    let api = fmi_export::linked_fmu!(rr_actuator);
    let mut fmu = Fmu::initialized::<RrActuator>(&api, None, |_| Ok(()))?;
    let h = 2.5e-4;
    let ins = [vr::CMD, vr::ROD_X, vr::ROD_V];
    let outs = [vr::F, vr::K, vr::C, vr::X_MEAS];
    let mut o = [0.0; 4];
    let mut worst = 0;
    for k in 0..n {
        let t = k as f64 * h;
        if master || k == 0 {
            let ph = 2.0 * std::f64::consts::PI * 5.0 * t;
            let v = [2e-3 * ph.sin(), 2e-3 * ph.sin(), 2e-3 * 31.4 * ph.cos()];
            worst = worst.max(fmu.master_step(&ins, &v, t, h, &outs, &mut o));
        } else {
            worst = worst.max(fmu.do_step(t, h));
        }
        black_box(o[0]);
    }
    check(worst, "a step")?;
    check(fmu.get_real(&outs, &mut o), "fmi2GetReal")?;
    println!("{n} steps ({}), F = {:.3} N", if master { "master" } else { "doStep alone" }, o[0]);
    Ok(())
}
