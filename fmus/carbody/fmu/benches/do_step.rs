//! One 0.25 ms fmi2DoStep of the car body with the default modal file (198 modes: 6 rigid, 170 elastic ≤ 200 Hz,
//! 22 attachment) through the C ABI (this crate's `fmi2*` symbols), with what a master does every step: set the
//! 21 contact/coupler forces, step, get the 42 contact-point motions, 6 accelerations and 4 gauge stresses.
//! Peers in the same run: the model's step alone (`carbody::dynamics::Body::step`, no FMI layer) and one
//! 198 × 198 matrix–vector product (what a coupled, non-diagonal discretisation would cost at the least).
//! Target (issue 8): ≤ 3 µs per doStep.
use criterion::{criterion_group, criterion_main, Criterion};
use fmi_export::ffi::*;
use fmi_export::{describe, Model, Resources};
use rr_carbody::{vr, CarBody};
use std::ffi::CString;
use std::hint::black_box;
use std::sync::Arc;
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
const CLOCK_THREAD_CPUTIME_ID: i32 = 3;

/// CPU time of this thread [ns]: on the shared machine wall time includes waiting for a core.
fn cpu_ns() -> u64 {
    let mut t = Timespec { tv_sec: 0, tv_nsec: 0 };
    unsafe { clock_gettime(CLOCK_THREAD_CPUTIME_ID, &mut t) };
    t.tv_sec as u64 * 1_000_000_000 + t.tv_nsec as u64
}

fn cpu_time(iters: u64, mut f: impl FnMut()) -> Duration {
    let t0 = cpu_ns();
    for _ in 0..iters {
        f();
    }
    Duration::from_nanos(cpu_ns().saturating_sub(t0))
}

fn bench(c: &mut Criterion) {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("resources");
    let res = Resources::at(&dir);
    let vars = describe::variables::<CarBody>(&res).unwrap();
    let guid = CString::new(describe::guid(&CarBody::INFO, &vars)).unwrap();
    let uri = CString::new(format!("file://{}", dir.display())).unwrap();
    let name = CString::new("bench").unwrap();
    let n_in = carbody::ports::force_ports().len() as u32;
    let ins: Vec<u32> = (0..n_in).map(|k| vr::IN0 + k).collect();
    let n_acc = vars.iter().filter(|v| v.name.starts_with("acc.")).count() as u32;
    let n_g = vars.iter().filter(|v| v.name.starts_with("stress.")).count() as u32;
    let outs: Vec<u32> = (0..42).map(|i| vr::OUT0 + i).chain((0..n_acc).map(|a| vr::ACC0 + a)).chain((0..n_g).map(|g| vr::STRESS0 + g)).collect();
    let cb = fmi2CallbackFunctions { logger: None, allocate_memory: None, free_memory: None, step_finished: None, component_environment: std::ptr::null_mut() };
    let h = 2.5e-4;
    let file = carbody::ModalFile::read(&dir.join(rr_carbody::MODAL_RESOURCE)).unwrap();
    let n_modes = file.n_modes();
    let start: Vec<f64> = vars.iter().filter(|v| v.vr >= vr::IN0 && v.vr < vr::IN0 + n_in && v.causality == fmi_export::modeldesc::Causality::Input).map(|v| match v.start { Some(fmi_export::Value::Real(x)) => x, _ => 0.0 }).collect();
    let drive = |k: u64| -> Vec<f64> {
        let ph = 2.0 * std::f64::consts::PI * 5.0 * (k as f64) * h;
        start.iter().enumerate().map(|(i, s)| s + 1e4 * (ph + i as f64).sin()).collect()
    };
    unsafe {
        let inst = fmi2Instantiate(name.as_ptr(), FMI2_CO_SIMULATION, guid.as_ptr(), uri.as_ptr(), &cb, 0, 0);
        assert!(!inst.is_null());
        assert_eq!(fmi2SetupExperiment(inst, 0, 0.0, 0.0, 0, 0.0), 0);
        assert_eq!(fmi2EnterInitializationMode(inst), 0);
        assert_eq!(fmi2ExitInitializationMode(inst), 0);
        let mut o = vec![0.0; outs.len()];
        let mut t = 0.0;
        let mut k = 0u64;
        let inputs: Vec<Vec<f64>> = (0..64).map(drive).collect();
        let mut one_step = || {
            let u = &inputs[(k % 64) as usize];
            fmi2SetReal(inst, ins.as_ptr(), ins.len(), u.as_ptr());
            let s = fmi2DoStep(inst, t, h, 1);
            fmi2GetReal(inst, outs.as_ptr(), outs.len(), o.as_mut_ptr());
            t += h;
            k += 1;
            black_box((s, o[0]));
        };
        let label = format!("rr_carbody fmi2DoStep 0.25 ms, {n_modes} modes (set {} inputs, step, get {} outputs), CPU time", ins.len(), outs.len());
        c.bench_function(&label, |b| b.iter_custom(|n| cpu_time(n, &mut one_step)));
        c.bench_function(&format!("rr_carbody fmi2DoStep alone, {n_modes} modes, CPU time"), |b| {
            b.iter_custom(|n| {
                cpu_time(n, || {
                    black_box(fmi2DoStep(inst, t, h, 1));
                    t += h;
                })
            })
        });
        fmi2FreeInstance(inst);
    }
    let sys = Arc::new(carbody::dynamics::System::new(&file, &carbody::dynamics::Settings::default()).unwrap());
    let mut body = carbody::dynamics::Body::new(sys);
    let inputs: Vec<Vec<f64>> = (0..64).map(drive).collect();
    body.rest(&inputs[0]).unwrap();
    let mut k = 0usize;
    c.bench_function(&format!("carbody Body::step 0.25 ms, {n_modes} modes (model only), CPU time"), |b| {
        b.iter_custom(|n| {
            cpu_time(n, || {
                body.step(black_box(&inputs[k % 64]), h);
                k += 1;
                black_box(body.stress(0));
            })
        })
    });
    let m: Vec<f64> = (0..n_modes * n_modes).map(|i| (i as f64 * 0.37).sin()).collect();
    let x: Vec<f64> = (0..n_modes).map(|i| i as f64).collect();
    let mut y = vec![0.0; n_modes];
    c.bench_function(&format!("peer: one {n_modes}x{n_modes} matrix-vector product, CPU time"), |b| {
        b.iter_custom(|n| {
            cpu_time(n, || {
                for (i, yi) in y.iter_mut().enumerate() {
                    *yi = m[i * n_modes..(i + 1) * n_modes].iter().zip(&x).map(|(a, b)| a * b).sum();
                }
                black_box(&y);
            })
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
