//! FRF accuracy study on the reference 6 × 12 plant (10 modes 1.5–30 Hz, ζ = 3 %, 200 Hz): for each
//! estimator, frame length and number of averages, the identified |Ĥ| against the analytic FRF on every
//! element of every line in 0.5–40 Hz whose output coherence is > 0.95 (the acceptance criterion as
//! written), noise-free. Prints the worst element error, the share of elements over 2 % and the
//! median coherence, so the error's cause (bias vs random leakage) can be read off its scaling.
//! Run: cargo run --release -p twr --example frf_study
use twr::accuracy::coherent_elements;
use twr::excitation::{noise, NoiseSettings};
use twr::frf::{estimate, Estimator, WelchSettings, Window};
use twr::plant::ModalPlant;

fn main() {
    let dt = 1.0 / 200.0;
    let p = ModalPlant::random(dt, 6, 12, 10, 1.5, 30.0, 0.03, 7);
    let args: Vec<String> = std::env::args().skip(1).collect();
    let cases: Vec<(usize, usize)> = if args.is_empty() {
        vec![(8192, 200), (16384, 100), (16384, 200), (16384, 400), (32768, 100), (32768, 200)]
    } else {
        args.chunks(2).map(|c| (c[0].parse().unwrap(), c[1].parse().unwrap())).collect()
    };
    for (nfft, avg) in cases {
        let dur = ((avg + 1) * nfft / 2) as f64 * dt;
        let s = NoiseSettings {
            dt,
            duration_s: dur,
            rms: vec![1e-3; 6],
            f_lo: 0.3,
            f_hi: 45.0,
            edge_hz: 2.0,
            pink_fraction: 0.5,
            ramp_s: 2.0,
            seed: 21,
        };
        let u = noise(&s, None).unwrap().drives;
        let y = p.simulate(&u);
        for est in [Estimator::H1, Estimator::H2, Estimator::Hv, Estimator::Lpm] {
            let w = WelchSettings { nfft, overlap: 0.5, window: Window::Hann, estimator: est };
            let frf = estimate(&u, &y, dt, &w).unwrap();
            let (mut worst, mut n, mut over, mut worst_f) = (0.0f64, 0usize, 0usize, 0.0);
            // The same restricted to elements carrying ≥ 25 % of their row's largest magnitude.
            let (mut worst25, mut n25, mut over25) = (0.0f64, 0usize, 0usize);
            // Every output's coherence (one per line and output), the judged elements only above 0.95.
            let all = coherent_elements(&frf, |f| p.frf(f), 0.5, 40.0, f64::NEG_INFINITY);
            let mut coh: Vec<f64> = all.iter().filter(|el| el.i == 0).map(|el| el.coherence).collect();
            for el in all.iter().filter(|el| el.coherence > 0.95) {
                let e = (el.estimate - el.exact).abs() / el.exact;
                if e > worst {
                    worst = e;
                    worst_f = el.f;
                }
                n += 1;
                over += (e > 0.02) as usize;
                if el.exact >= 0.25 * el.row_max {
                    worst25 = worst25.max(e);
                    n25 += 1;
                    over25 += (e > 0.02) as usize;
                }
            }
            coh.sort_by(|a, b| a.partial_cmp(b).unwrap());
            println!(
                "nfft {nfft:6} avg {:4} {est:?}: all: worst {:.4} at {worst_f:.3} Hz, {over}/{n} over 2 % ({:.3} %); ≥25 %: worst {:.4}, {over25}/{n25} ({:.3} %); coherence median {:.5} p1 {:.4}",
                frf.averages,
                worst,
                100.0 * over as f64 / n as f64,
                worst25,
                100.0 * over25 as f64 / n25 as f64,
                coh[coh.len() / 2],
                coh[coh.len() / 100]
            );
        }
    }
}
