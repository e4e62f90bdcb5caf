//! Per-step cost of the export layer: one communication step of `rr_msd` through its C ABI (fmi2SetReal of 3
//! values, fmi2DoStep, fmi2GetReal of 3 values — what a master does per FMU and step) against the peers measured
//! in the same run: the same step as a direct Rust call of `Model::step` on an `Io` (no C boundary, no state
//! checks), and the closed-form solution alone (the model's arithmetic). The C symbols are `rr_msd`'s own
//! `export_fmu!` functions, linked in from its rlib (the `export` feature is on for this dev-dependency) and
//! driven through `fmi_export::testing`.
//!
//! `cargo bench -p fmi-export --bench c_abi -- --warm-up-time 1 --measurement-time 3`
use criterion::{black_box, criterion_group, criterion_main, Criterion};
use fmi_export::io::VarTable;
use fmi_export::testing::Fmu;
use fmi_export::{describe, Io, Log, Model, Resources};
use rr_msd::{vr, Msd, Params};
use std::sync::Arc;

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
    let api = fmi_export::linked_fmu!(rr_msd);
    let c_damping = 4.0;
    let mut g = c.benchmark_group("rr_msd step");

    g.bench_function("C ABI: SetReal 3, DoStep, GetReal 3", |b| {
        let mut fmu = Fmu::initialized::<Msd>(&api, Some(rr_msd::resources_dir().as_path()), |_| Ok(()))
            .expect("rr_msd initialised");
        let (mut n, mut out) = (0u64, [0.0f64; 3]);
        b.iter(|| {
            let f = force(n);
            let vals = [f, c_damping, f];
            let s = fmu.master_step(&SET, black_box(&vals), n as f64 * H, H, &GET, &mut out);
            n += 1;
            debug_assert_eq!(s, 0);
            black_box((s, out))
        });
        // the loop above must really have stepped: a failed call would have frozen x
        assert_eq!(fmu.get_real(&GET, &mut out), 0);
        assert!(out.iter().all(|x| x.is_finite()));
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
