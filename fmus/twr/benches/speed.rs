//! Benchmarks (notes §9): one drive update, 6 drives × 16 responses × 650 k samples (≤ 1 s), and
//! the FRF estimate from a 30-min 500 Hz noise record, 6 × 16 (≤ 2 s). Single thread.
//! Run: CARGO_TARGET_DIR=/work/target-twr cargo bench -p twr --bench speed
use criterion::{criterion_group, criterion_main, Criterion};
use twr::excitation::{noise, NoiseSettings};
use twr::frf::{estimate, WelchSettings};
use twr::inverse::{invert, Applier, InverseSettings};
use twr::plant::ModalPlant;
use std::time::Duration;

fn setup() -> (ModalPlant, Vec<Vec<f64>>, Vec<Vec<f64>>, f64) {
    let dt = 1.0 / 500.0;
    let p = ModalPlant::random(dt, 6, 16, 12, 1.5, 40.0, 0.03, 1);
    let s = NoiseSettings { dt, duration_s: 1800.0, rms: vec![1e-3; 6], f_lo: 0.3, f_hi: 60.0, edge_hz: 2.0, pink_fraction: 0.5, ramp_s: 2.0, seed: 5 };
    let u = noise(&s, None).unwrap().drives;
    let y = p.simulate(&u);
    (p, u, y, dt)
}

fn benches(c: &mut Criterion) {
    let (_p, u, y, dt) = setup();
    let w = WelchSettings::for_resolution(dt, 0.03, 1.5);
    let mut g = c.benchmark_group("twr");
    g.sample_size(10).measurement_time(Duration::from_secs(10));
    g.bench_function("frf_h1_6x16_30min_500Hz", |b| b.iter(|| estimate(&u, &y, dt, &w).unwrap()));
    let frf = estimate(&u, &y, dt, &w).unwrap();
    let inv = invert(&frf, &InverseSettings::default()).unwrap();
    let mut ap = Applier::new(&inv);
    let n = 650_000;
    let e: Vec<Vec<f64>> = y.iter().map(|c| c[..n].to_vec()).collect();
    let mut drive: Vec<Vec<f64>> = vec![vec![0.0; n]; 6];
    let mut delta = vec![Vec::new(); 6];
    // One update: ΔU = H⁺·E by overlap-save, then U ← U + β·ΔU.
    g.bench_function("drive_update_6x16_650k", |b| {
        b.iter(|| {
            ap.apply(&e, &mut delta).unwrap();
            for (d, x) in drive.iter_mut().zip(&delta) {
                for (v, dx) in d.iter_mut().zip(x) {
                    *v += 0.8 * dx;
                }
            }
        })
    });
    g.finish();
}

criterion_group!(twr, benches);
criterion_main!(twr);
