//! One 0.25 ms fmi2DoStep of the car body with the default modal file (248 modes: 6 rigid, 170 elastic ≤ 200 Hz,
//! 72 attachment — 22 at the contacts, 50 at the cargo interfaces; the label prints the count) through the C ABI (this crate's `fmi2*` symbols), with what a master does every step: set the
//! 21 contact/coupler forces, step, get the 42 contact-point motions, 6 accelerations and 4 gauge stresses.
//! Peers in the same run: the model's step alone (`carbody::dynamics::Body::step`, no FMI layer) and one
//! n × n matrix–vector product (n modes, plain iterator sum) (what a coupled, non-diagonal discretisation would cost at the least).
//! Target: ≤ 3 µs per doStep. Driven by `fmi_export::testing` (the shared C-ABI bench harness).
//!
//!     cargo bench -p rr_carbody --bench do_step -- --warm-up-time 1 --measurement-time 3
use criterion::{criterion_group, criterion_main, Criterion};
use fmi_export::testing::{cpu_time, Fmu};
use fmi_export::{describe, Resources};
use rr_carbody::{vr, CarBody};
use std::hint::black_box;
use std::sync::Arc;

fn bench(c: &mut Criterion) {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("resources");
    let vars = describe::variables::<CarBody>(&Resources::at(&dir)).expect("declarations");
    let n_in = carbody::ports::force_ports().len() as u32;
    let ins: Vec<u32> = (0..n_in).map(|k| vr::IN0 + k).collect();
    let n_motion = carbody::ports::motion_ports().len() as u32;
    let n_acc = vars.iter().filter(|v| v.name.starts_with("acc.")).count() as u32;
    let n_g = vars.iter().filter(|v| v.name.starts_with("stress.")).count() as u32;
    let outs: Vec<u32> = (0..n_motion)
        .map(|i| vr::OUT0 + i)
        .chain((0..n_acc).map(|a| vr::ACC0 + a))
        .chain((0..n_g).map(|g| vr::STRESS0 + g))
        .collect();
    let h = 2.5e-4;
    let file = carbody::ModalFile::read(&dir.join(rr_carbody::MODAL_RESOURCE)).expect("default modal file");
    let n_modes = file.n_modes();
    let start: Vec<f64> = vars
        .iter()
        .filter(|v| v.vr >= vr::IN0 && v.vr < vr::IN0 + n_in && v.causality == fmi_export::modeldesc::Causality::Input)
        .map(|v| match v.start {
            Some(fmi_export::Value::Real(x)) => x,
            _ => 0.0,
        })
        .collect();
    // The start forces (the body at rest on its rim points) plus 10 kN, 5 Hz on every port.
    let drive = |k: u64| -> Vec<f64> {
        let ph = 2.0 * std::f64::consts::PI * 5.0 * (k as f64) * h;
        start.iter().enumerate().map(|(i, s)| s + 1e4 * (ph + i as f64).sin()).collect()
    };
    let inputs: Vec<Vec<f64>> = (0..64).map(drive).collect();
    {
        let api = fmi_export::linked_fmu!(rr_carbody);
        let mut fmu = Fmu::initialized::<CarBody>(&api, Some(&dir), |_| Ok(())).expect("rr_carbody initialised");
        let mut o = vec![0.0; outs.len()];
        let mut k = 0u64;
        let mut one_step = || {
            let s = fmu.master_step(&ins, &inputs[(k % 64) as usize], k as f64 * h, h, &outs, &mut o);
            k += 1;
            black_box((s, o[0]));
        };
        let label = format!(
            "rr_carbody fmi2DoStep 0.25 ms, {n_modes} modes (set {} inputs, step, get {} outputs), CPU time",
            ins.len(),
            outs.len()
        );
        c.bench_function(&label, |b| b.iter_custom(|n| cpu_time(n, &mut one_step)));
        c.bench_function(&format!("rr_carbody fmi2DoStep alone, {n_modes} modes, CPU time"), |b| {
            b.iter_custom(|n| {
                cpu_time(n, || {
                    black_box(fmu.do_step(k as f64 * h, h));
                    k += 1;
                })
            })
        });
    }
    let sys = Arc::new(carbody::dynamics::System::new(&file, &carbody::dynamics::Settings::default()).expect("system"));
    let mut body = carbody::dynamics::Body::new(sys);
    body.rest(&inputs[0]).expect("rest");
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
