//! Benchmarks: one drive update, 6 drives × 16 responses × 650 k samples (≤ 1 s), and
//! the FRF estimate from a 30-min 500 Hz noise record, 6 × 16 (≤ 2 s). Single thread.
//! Each is quoted as a ratio to a peer measured in the same run: for the FRF, the windowed FFTs of every
//! Welch frame of the 22 channels alone (the part no Welch estimator can skip); for the drive update, one
//! forward + inverse whole-record FFT of the 16 responses (what the simplest FFT filter would cost).
//! Run on one core: taskset -c 0 cargo bench -p twr --bench speed -- --warm-up-time 1 --measurement-time 3
use criterion::{criterion_group, criterion_main, Criterion};
use rustfft::{num_complex::Complex, FftPlanner};
use std::time::Duration;
use twr::excitation::{noise, NoiseSettings};
use twr::frf::{estimate, WelchSettings};
use twr::inverse::{invert, Applier, InverseSettings};
use twr::plant::ModalPlant;

fn setup() -> (ModalPlant, Vec<Vec<f64>>, Vec<Vec<f64>>, f64) {
    let dt = 1.0 / 500.0;
    let p = ModalPlant::random(dt, 6, 16, 12, 1.5, 40.0, 0.03, 1);
    let s = NoiseSettings {
        dt,
        duration_s: 1800.0,
        rms: vec![1e-3; 6],
        f_lo: 0.3,
        f_hi: 60.0,
        edge_hz: 2.0,
        pink_fraction: 0.5,
        ramp_s: 2.0,
        seed: 5,
    };
    let u = noise(&s, None).unwrap().drives;
    let y = p.simulate(&u);
    (p, u, y, dt)
}

fn benches(c: &mut Criterion) {
    let (_p, u, y, dt) = setup();
    let w = WelchSettings::for_resolution(dt, 0.03, 1.5);
    let mut g = c.benchmark_group("twr");
    g.sample_size(10).measurement_time(Duration::from_secs(3));
    g.bench_function("frf_h1_6x16_30min_500Hz", |b| b.iter(|| estimate(&u, &y, dt, &w).unwrap()));
    // Peer: the frame FFTs alone (two real channels per complex FFT, as the estimator does).
    let fft = FftPlanner::<f64>::new().plan_fft_forward(w.nfft);
    let step = w.nfft - w.noverlap();
    let frames = (u[0].len() - w.noverlap()) / step;
    let chans: Vec<&Vec<f64>> = u.iter().chain(&y).collect();
    let mut buf = vec![Complex::new(0.0, 0.0); w.nfft];
    g.bench_function("peer_frame_ffts_22ch_30min_500Hz", |b| {
        b.iter(|| {
            for f in 0..frames {
                for pair in chans.chunks(2) {
                    for (t, z) in buf.iter_mut().enumerate() {
                        *z = Complex::new(pair[0][f * step + t], pair.get(1).map_or(0.0, |c| c[f * step + t]));
                    }
                    fft.process(&mut buf);
                }
            }
            buf[1]
        })
    });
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
    // Peer: forward + inverse whole-record FFT of the 16 responses.
    let mut pl = FftPlanner::<f64>::new();
    let (f1, f2) = (pl.plan_fft_forward(n), pl.plan_fft_inverse(n));
    let mut big = vec![Complex::new(0.0, 0.0); n];
    g.bench_function("peer_whole_record_fft_16x650k", |b| {
        b.iter(|| {
            for c in &e {
                for (z, v) in big.iter_mut().zip(c) {
                    *z = Complex::new(*v, 0.0);
                }
                f1.process(&mut big);
                f2.process(&mut big);
            }
            big[1]
        })
    });
    g.finish();
}

criterion_group!(twr, benches);
criterion_main!(twr);
