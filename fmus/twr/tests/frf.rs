//! Identification on the exact 6 × 12 modal plant: H1 / H2 / Hv (Welch) and the LPM against the
//! analytic FRF, by the acceptance criterion (|Ĥ| within 2 % where the coherence is > 0.95) as far as a
//! finite record can deliver it ([`twr::accuracy`]): on every coherent element whose predicted random
//! error allows 2 % (k·σ/|Ĥ| ≤ 2 %, k the 1 %-family-wise normal quantile for all N elements), none may
//! be over 2 %; on all of them the normalised error z = (|Ĥ| − |H|)/σ must be standard normal, so the
//! split is the estimate's own error and not a tolerance. The elements it excludes are those this record
//! cannot resolve to 2 %: mostly ones weaker than a quarter of the strongest element of their row
//! (an element's relative error grows as Σⱼ|H_oj|²/|H_oi|², without bound at its own anti-resonance,
//! while the row's coherence stays high). Measured figures: docs/twr.md, "FRF accuracy".
mod common;
use common::*;
use std::sync::OnceLock;
use twr::accuracy::{compare, Accuracy};
use twr::frf::{estimate, Estimator, WelchSettings};

/// The acceptance criterion on the applicable elements and the calibration that makes the split honest
/// ([`Accuracy::verdict`]), plus a floor on the number of elements.
fn criterion(name: &str, a: &Accuracy) -> Vec<String> {
    eprintln!("{name}: {}", a.summary());
    let mut f: Vec<String> = a.verdict().into_iter().map(|v| format!("{name}: {v}")).collect();
    if a.n < 200_000 {
        f.push(format!("{name}: only {} coherent elements", a.n));
    }
    f
}

/// One 8274 s record (201 Welch frames of 16384 at 50 %), its exact response and a copy with 1 % output noise.
fn records() -> &'static (Vec<Vec<f64>>, Vec<Vec<f64>>, Vec<Vec<f64>>) {
    static R: OnceLock<(Vec<Vec<f64>>, Vec<Vec<f64>>, Vec<Vec<f64>>)> = OnceLock::new();
    R.get_or_init(|| {
        let (u, y) = noise_records(&plant(), 200, 1e-3, 0.0, 11);
        let mut yn = y.clone();
        add_noise(&mut yn, 0.01, 1011);
        (u, y, yn)
    })
}

#[test]
fn frame_length_meets_resolution_rule() {
    let w = welch();
    let df = FS / w.nfft as f64;
    assert!(
        df <= ZETA * F_MIN / 2.0 && 2.0 * df > ZETA * F_MIN / 2.0,
        "shortest power of two with Δf ≤ ζ·f_min/2: Δf = {df}"
    );
}

/// H1, H2, Hv and the LPM on the same record, noise-free and (H1, LPM) with 1 % output noise; one test so
/// the 0.4 GB of records and the estimates are not held by parallel tests at once.
#[test]
fn estimates_meet_the_two_percent_criterion_where_the_record_resolves_it() {
    let p = plant();
    let (u, y, yn) = records();
    let mut fails = Vec::new();
    let acc = |est: Estimator, y: &[Vec<f64>]| {
        let frf = estimate(u, y, DT, &WelchSettings { estimator: est, ..welch() }).unwrap();
        compare(&frf, |f| p.frf(f), 0.5, 40.0, 0.95, 0.02, 0.01)
    };
    let run = |fails: &mut Vec<String>, name: &str, est: Estimator, y: &[Vec<f64>]| {
        let a = acc(est, y);
        fails.extend(criterion(name, &a));
        a
    };
    let h1 = run(&mut fails, "H1, noise-free", Estimator::H1, y);
    // H2 and Hv carry H1's predicted error, but the uncorrelated output part (here the leakage) biases
    // them upwards (SISO: |H2| = |H1|/γ²): measured z mean +0.068 (H2), +0.059 (Hv), so the calibration
    // is not theirs to meet; the 2 % on the applicable elements is.
    for (name, est) in [("H2, noise-free", Estimator::H2), ("Hv, noise-free", Estimator::Hv)] {
        let a = acc(est, y);
        eprintln!("{name}: {}", a.summary());
        if a.applicable_over > 0 || a.n < 200_000 || a.z_mean <= 0.0 {
            fails.push(format!("{name}: {}", a.summary()));
        }
    }
    let lpm = run(&mut fails, "LPM, noise-free", Estimator::Lpm, y);
    run(&mut fails, "H1, 1 % output noise", Estimator::H1, yn);
    run(&mut fails, "LPM, 1 % output noise", Estimator::Lpm, yn);
    // Noise-free, the LPM removes the leakage the Welch frames carry: every coherent element is within 2 %
    // (the criterion as written, no exclusion), while H1 has elements over it.
    if lpm.over > 0 {
        fails.push(format!("LPM, noise-free: {} of {} coherent elements over 2 %", lpm.over, lpm.n));
    }
    if h1.over == 0 {
        fails.push("H1, noise-free: no element over 2 % — the LPM comparison is void".into());
    }
    assert!(fails.is_empty(), "{}", fails.join("\n"));
}

#[test]
fn condition_number_matches_analytic() {
    let p = plant();
    let frf = identify(&p, 60, 0.0, 5);
    let exact = twr::Frf::from_fn(DT, frf.nfft, 6, 12, |f| p.frf(f));
    let mut worst = 0.0f64;
    for k in 0..frf.n_lines() {
        let f = frf.freq(k);
        if (0.5..=40.0).contains(&f) {
            worst = worst.max((frf.cond[k] / exact.cond[k] - 1.0).abs());
        }
    }
    eprintln!("cond: worst relative difference {worst:.4}");
    assert!(worst < 0.05, "cond differs by {worst}");
}
