//! FRF accuracy with output noise on the reference 6 × 12 plant (10 modes 1.5–30 Hz, ζ = 3 %, 200 Hz):
//! for an estimator, frame length and record length, every element of every line in 0.5–40 Hz whose
//! output coherence is > 0.95 is compared with the analytic FRF, and its error is divided by the
//! estimate's own predicted error (`Frf::std_err`). Prints the share over 2 %, the RMS and max of the
//! normalised error z (≈ 1 and ≈ the Gaussian extreme if the prediction is right), and how many elements
//! the 2 % can apply to (k·σ/|Ĥ| ≤ 2 %, k the two-sided 1 %-family-wise normal quantile for N elements).
//! Run: cargo run --release -p twr --example frf_noise_study -- [h1|lpm] NFFT RECORD_S NOISE [SEED]
use rand::{rngs::StdRng, SeedableRng};
use rand_distr::{Distribution, Normal};
use twr::excitation::{noise, NoiseSettings};
use twr::frf::{estimate, Estimator, WelchSettings, Window};
use twr::plant::ModalPlant;

fn main() {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let est = if a[0] == "lpm" { Estimator::Lpm } else { Estimator::H1 };
    let nfft: usize = a[1].parse().unwrap();
    let dur: f64 = a[2].parse().unwrap();
    let rel: f64 = a[3].parse().unwrap();
    let seed: u64 = a.get(4).map_or(11, |s| s.parse().unwrap());
    let dt = 1.0 / 200.0;
    let p = ModalPlant::random(dt, 6, 12, 10, 1.5, 30.0, 0.03, 7);
    let s = NoiseSettings {
        dt,
        duration_s: dur,
        rms: vec![1e-3; 6],
        f_lo: 0.3,
        f_hi: 45.0,
        edge_hz: 2.0,
        pink_fraction: 0.5,
        ramp_s: 2.0,
        seed,
    };
    let u = noise(&s, None).unwrap().drives;
    let mut y = p.simulate(&u);
    let mut rng = StdRng::seed_from_u64(seed + 1000);
    for c in y.iter_mut() {
        let r = (c.iter().map(|v| v * v).sum::<f64>() / c.len() as f64).sqrt();
        let nd = Normal::new(0.0, rel * r).unwrap();
        c.iter_mut().for_each(|v| *v += nd.sample(&mut rng));
    }
    let t = std::time::Instant::now();
    let w = WelchSettings { nfft, overlap: 0.5, window: Window::Hann, estimator: est };
    let frf = estimate(&u, &y, dt, &w).unwrap();
    eprintln!("estimate: {:.2} s, {} averages", t.elapsed().as_secs_f64(), frf.averages);
    let acc = twr::accuracy::compare(&frf, |f| p.frf(f), 0.5, 40.0, 0.95, 0.02, 0.01);
    println!("{est:?} nfft {nfft} record {dur} s noise {rel}: {acc:?}");
    // (f, o, i, relative error, z, σ/|Ĥ|, |H|/row max, γ²)
    let rows: Vec<_> = twr::accuracy::coherent_elements(&frf, |f| p.frf(f), 0.5, 40.0, 0.95)
        .iter()
        .map(|el| {
            let (a, e, sd) = (el.exact, el.estimate, el.std_err);
            (el.f, el.o, el.i, (e - a) / a, (e - a) / sd, sd / e, a / el.row_max, el.coherence)
        })
        .collect();
    // z by |H|/row-max band (bias would show at the strong elements)
    for (lo, hi) in [(0.0, 0.05), (0.05, 0.25), (0.25, 1.01)] {
        let b: Vec<_> = rows.iter().filter(|r| r.6 >= lo && r.6 < hi).collect();
        let zr = (b.iter().map(|r| r.4 * r.4).sum::<f64>() / b.len().max(1) as f64).sqrt();
        let zm = b.iter().map(|r| r.4).sum::<f64>() / b.len().max(1) as f64;
        println!("  |H|/max in [{lo}, {hi}): {} elements, z rms {zr:.3}, z mean {zm:.3}", b.len());
    }
    let mut worst: Vec<_> = rows.iter().filter(|r| r.4.abs() > 4.0).collect();
    worst.sort_by(|a, b| b.4.abs().total_cmp(&a.4.abs()));
    for r in worst.iter().take(8) {
        println!(
            "  f {:.4} o {} i {} err {:.4} z {:.2} σ/|Ĥ| {:.4} |H|/max {:.3} γ² {:.5}",
            r.0, r.1, r.2, r.3, r.4, r.5, r.6, r.7
        );
    }
}
