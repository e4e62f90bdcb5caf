//! Per-step cost of the export layer: one communication step of `rr_msd` through its C ABI (fmi2SetReal of 3
//! values, fmi2DoStep, fmi2GetReal of 3 values — what a master does per FMU and step) against the peers measured
//! in the same run: the same step as a direct Rust call of `Model::step` on an `Io` (no C boundary, no state
//! checks), and the closed-form solution alone (the model's arithmetic). The C symbols are `rr_msd`'s own
//! `export_fmu!` functions, linked in from its rlib (the `export` feature is on for this dev-dependency).
//!
//! `cargo bench -p fmi-export --bench c_abi -- --warm-up-time 1 --measurement-time 3`
use criterion::{black_box, criterion_group, criterion_main, Criterion};
use fmi_export::ffi::*;
use fmi_export::io::VarTable;
use fmi_export::{describe, Io, Log, Model, Resources};
use rr_msd::{vr, Msd, Params};
use std::ffi::CString;
use std::sync::Arc;

// rr_msd's exported functions (FMI 2.0 signatures).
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
    fn fmi2FreeInstance(c: fmi2Component);
    fn fmi2SetupExperiment(c: fmi2Component, td: fmi2Boolean, tol: f64, t0: f64, sd: fmi2Boolean, t1: f64) -> fmi2Status;
    fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status;
    fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status;
    fn fmi2SetReal(c: fmi2Component, vr: *const u32, n: usize, v: *const f64) -> fmi2Status;
    fn fmi2GetReal(c: fmi2Component, vr: *const u32, n: usize, v: *mut f64) -> fmi2Status;
    fn fmi2DoStep(c: fmi2Component, t: f64, h: f64, no_prior: fmi2Boolean) -> fmi2Status;
}

const H: f64 = 1e-3;
/// Inputs set per step: the force, the tunable damping, and the force again (a master writing every connected
/// input of a three-input FMU; rr_msd has one input and one tunable parameter).
const SET: [u32; 3] = [vr::F, vr::C, vr::F];
const GET: [u32; 3] = [vr::X, vr::V, vr::A];

/// Alternating ±1 N: keeps the damped oscillator bounded for any number of iterations.
fn force(n: u64) -> f64 {
    if n % 2 == 0 {
        1.0
    } else {
        -1.0
    }
}

struct NoLog;
impl Log for NoLog {
    fn log(&mut self, _: &str, _: &str) {}
    fn enabled(&self, _: &str) -> bool {
        false
    }
}

fn bench(c: &mut Criterion) {
    let res = Resources::at(rr_msd::resources_dir());
    let vars = describe::variables::<Msd>(&res).expect("rr_msd declarations");
    let guid = CString::new(describe::guid(&Msd::INFO, &vars)).unwrap();
    let uri = CString::new(format!("file://{}", rr_msd::resources_dir().display())).unwrap();
    let c_damping = 4.0;
    let mut g = c.benchmark_group("rr_msd step");

    g.bench_function("C ABI: SetReal 3, DoStep, GetReal 3", |b| unsafe {
        let name = c"bench";
        let comp = fmi2Instantiate(name.as_ptr(), FMI2_CO_SIMULATION, guid.as_ptr(), uri.as_ptr(), std::ptr::null(), 0, 0);
        assert!(!comp.is_null(), "fmi2Instantiate");
        assert_eq!(fmi2SetupExperiment(comp, 0, 0.0, 0.0, 0, 0.0), 0);
        assert_eq!(fmi2EnterInitializationMode(comp), 0);
        assert_eq!(fmi2ExitInitializationMode(comp), 0);
        let (mut n, mut out) = (0u64, [0.0f64; 3]);
        b.iter(|| {
            let f = force(n);
            let vals = [f, c_damping, f];
            let t = n as f64 * H;
            let s1 = fmi2SetReal(comp, SET.as_ptr(), 3, black_box(vals.as_ptr()));
            let s2 = fmi2DoStep(comp, t, H, 1);
            let s3 = fmi2GetReal(comp, GET.as_ptr(), 3, out.as_mut_ptr());
            n += 1;
            debug_assert_eq!((s1, s2, s3), (0, 0, 0));
            black_box((s1 | s2 | s3, out))
        });
        // the loop above must really have stepped: a failed call would have frozen x
        assert_eq!(fmi2GetReal(comp, GET.as_ptr(), 3, out.as_mut_ptr()), 0);
        assert!(out.iter().all(|x| x.is_finite()));
        fmi2FreeInstance(comp);
    });

    g.bench_function("Rust: Model::step on an Io", |b| {
        let mut io = Io::from_starts(Arc::new(VarTable::new(vars.clone())), Msd::INFO.input_derivative_order as usize);
        let mut m = Msd::new(&res, &io).unwrap();
        m.initialize(&mut io, &mut NoLog).unwrap();
        let mut n = 0u64;
        b.iter(|| {
            let f = force(n);
            let vals = black_box([f, c_damping, f]);
            for (&r, &x) in SET.iter().zip(&vals) {
                io.set_real(r, x);
            }
            let s = m.step(&mut io, H, &mut NoLog);
            n += 1;
            black_box((s.is_ok(), io.real(vr::X), io.real(vr::V), io.real(vr::A)))
        });
    });

    g.bench_function("closed form alone (rr_msd::response)", |b| {
        let p = Params { m: 2.0, k: 800.0, c: c_damping };
        let (mut x, mut v, mut n) = (0.01, 0.0, 0u64);
        b.iter(|| {
            (x, v) = rr_msd::response(black_box(&p), x, v, force(n), 0.0, H);
            n += 1;
            black_box((x, v))
        });
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
