//! One 0.25 ms fmi2DoStep of the vertical actuator through the C ABI (the `fmi2*` symbols this crate exports),
//! with the inputs a master sets every step, and the peer: the model's own Rust step in the same run. Target
//! (issue 6): ≤ 0.5 µs.
//!
//!     cargo bench -p rr_actuator --bench do_step -- --warm-up-time 1 --measurement-time 3
use criterion::{criterion_group, criterion_main, Criterion};
use fmi_export::ffi::*;
use fmi_export::{describe, Model, Resources};
use rr_actuator::{vr, RrActuator};
use std::ffi::CString;
use std::hint::black_box;
use std::time::Duration;

unsafe extern "C" {
    fn fmi2Instantiate(
        name: fmi2String,
        ty: fmi2Type,
        guid: fmi2String,
        res: fmi2String,
        functions: *const fmi2CallbackFunctions,
        visible: fmi2Boolean,
        logging_on: fmi2Boolean,
    ) -> fmi2Component;
    fn fmi2SetupExperiment(c: fmi2Component, td: fmi2Boolean, tol: f64, t0: f64, sd: fmi2Boolean, t1: f64) -> fmi2Status;
    fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status;
    fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status;
    fn fmi2SetReal(c: fmi2Component, vr: *const u32, n: usize, v: *const f64) -> fmi2Status;
    fn fmi2GetReal(c: fmi2Component, vr: *const u32, n: usize, v: *mut f64) -> fmi2Status;
    fn fmi2DoStep(c: fmi2Component, t: f64, h: f64, no_prior: fmi2Boolean) -> fmi2Status;
    fn fmi2FreeInstance(c: fmi2Component);
}

#[repr(C)]
struct Timespec {
    tv_sec: i64,
    tv_nsec: i64,
}
unsafe extern "C" {
    fn clock_gettime(clock: i32, tp: *mut Timespec) -> i32;
}
/// Linux `CLOCK_THREAD_CPUTIME_ID`.
const CLOCK_THREAD_CPUTIME_ID: i32 = 3;

/// CPU time of this thread [ns]: on a machine shared with other builds the wall time includes the time the
/// thread waits for a core, CPU time does not.
fn cpu_ns() -> u64 {
    let mut t = Timespec { tv_sec: 0, tv_nsec: 0 };
    unsafe { clock_gettime(CLOCK_THREAD_CPUTIME_ID, &mut t) };
    t.tv_sec as u64 * 1_000_000_000 + t.tv_nsec as u64
}

/// Runs `f` `iters` times and reports the CPU time it took.
fn cpu_time(iters: u64, mut f: impl FnMut()) -> Duration {
    let t0 = cpu_ns();
    for _ in 0..iters {
        f();
    }
    Duration::from_nanos(cpu_ns().saturating_sub(t0))
}

fn bench(c: &mut Criterion) {
    let vars = describe::variables::<RrActuator>(&Resources::none()).unwrap();
    let guid = CString::new(describe::guid(&RrActuator::INFO, &vars)).unwrap();
    let name = CString::new("bench").unwrap();
    let cb = fmi2CallbackFunctions {
        logger: None,
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: std::ptr::null_mut(),
    };
    let h = 2.5e-4;
    unsafe {
        let inst = fmi2Instantiate(name.as_ptr(), FMI2_CO_SIMULATION, guid.as_ptr(), std::ptr::null(), &cb, 0, 0);
        assert!(!inst.is_null());
        assert_eq!(fmi2SetupExperiment(inst, 0, 0.0, 0.0, 0, 0.0), 0);
        assert_eq!(fmi2EnterInitializationMode(inst), 0);
        assert_eq!(fmi2ExitInitializationMode(inst), 0);
        let ins = [vr::CMD, vr::ROD_X, vr::ROD_V];
        let outs = [vr::F, vr::K, vr::C, vr::X_MEAS];
        let mut o = [0.0; 4];
        let mut t = 0.0;
        let mut k = 0u64;
        let mut one_step = || {
            // A 5 Hz, 2 mm command on a rod that follows it; states stay in the working range.
            let ph = 2.0 * std::f64::consts::PI * 5.0 * (k as f64) * h;
            let v = [2e-3 * ph.sin(), 2e-3 * ph.sin(), 2e-3 * 31.4 * ph.cos()];
            fmi2SetReal(inst, ins.as_ptr(), 3, v.as_ptr());
            let s = fmi2DoStep(inst, t, h, 1);
            fmi2GetReal(inst, outs.as_ptr(), 4, o.as_mut_ptr());
            t += h;
            k += 1;
            black_box((s, o[0]));
        };
        c.bench_function("rr_actuator fmi2DoStep 0.25 ms (set 3 inputs, step, get 4 outputs), wall time", |b| b.iter(&mut one_step));
        c.bench_function("rr_actuator fmi2DoStep 0.25 ms (set 3 inputs, step, get 4 outputs), CPU time", |b| {
            b.iter_custom(|n| cpu_time(n, &mut one_step))
        });
        c.bench_function("rr_actuator fmi2DoStep alone, CPU time", |b| {
            b.iter_custom(|n| {
                cpu_time(n, || {
                    black_box(fmi2DoStep(inst, t, h, 1));
                    t += h;
                })
            })
        });
        // Peer: the model's own Rust step at the same operating point (inputs built the same way, outputs
        // evaluated), without the FMI layer.
        let a = rr_actuator::Actuator::new(rr_actuator::Class::Vertical.params()).unwrap();
        let mut s = a.equilibrium(0.0, 0.0);
        let mut k = 0u64;
        c.bench_function("rr_actuator native advance 0.25 ms + outputs (model only, peer), CPU time", |b| {
            b.iter_custom(|n| {
                cpu_time(n, || {
                    let ph = 2.0 * std::f64::consts::PI * 5.0 * (k as f64) * h;
                    let inp = rr_actuator::StepInputs { y: 2e-3 * ph.sin(), v: 2e-3 * 31.4 * ph.cos(), a: 0.0, r: 2e-3 * ph.sin(), rdot: 0.0 };
                    s = a.advance(black_box(&s), &inp, h);
                    let e = inp.at(h);
                    black_box(a.outputs(&s, e.y, e.v).force);
                    k += 1;
                })
            })
        });
        fmi2FreeInstance(inst);
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
