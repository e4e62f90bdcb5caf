//! The generated irregularity has the documented spectrum: one-sided Welch PSD (≥ 20 averages), mean of
//! 5 seeds, integrated over each octave band of wavelength 2–50 m, within 10 % of the target's integral.
mod common;
use line::spectra::Spectrum;
use line::track::{Irregularity, TrackSettings};
use std::f64::consts::PI;

fn check(spectrum: Spectrum) {
    let s = TrackSettings::default();
    let dx = s.dx_m;
    // 48 km per seed: three synthesis segments, so the joints between segments are in the estimate.
    let n = 192_000;
    let seg = 4096; // 1024 m: resolves the 50 m end with 20 bins per octave there
    let bands = [(2.0, 4.0), (4.0, 8.0), (8.0, 16.0), (16.0, 32.0), (32.0, 50.0)];
    for comp in 0..4 {
        let mut mean_psd: Vec<f64> = Vec::new();
        let mut freqs = Vec::new();
        for seed in 1..=5u64 {
            let mut g = Irregularity::new(spectrum, comp, seed, &s);
            let mut x = Vec::with_capacity(n);
            g.produce(n, &mut x);
            let (f, p, avg) = common::welch(&x, dx, seg);
            assert!(avg >= 20, "{avg} Welch averages");
            if mean_psd.is_empty() {
                mean_psd = vec![0.0; p.len()];
                freqs = f;
            }
            mean_psd.iter_mut().zip(&p).for_each(|(m, v)| *m += v / 5.0);
        }
        let c = spectrum.components()[comp];
        for (l_lo, l_hi) in bands {
            let (f_lo, f_hi) = (1.0 / l_hi, 1.0 / l_lo);
            let df = freqs[1];
            // Estimate: PSD per cycle/m summed over the bins in the band; target: S(Ω) integrated over Ω at
            // the same bins (S_f = 2π S_Ω, dΩ = 2π df).
            let (mut est, mut tgt) = (0.0, 0.0);
            for (k, &f) in freqs.iter().enumerate() {
                if f >= f_lo && f < f_hi {
                    est += mean_psd[k] * df;
                    tgt += spectrum.psd(c, 2.0 * PI * f) * 2.0 * PI * df;
                }
            }
            let ratio = est / tgt;
            assert!(
                (ratio - 1.0).abs() < 0.10,
                "{spectrum:?} {c:?} band {l_lo}–{l_hi} m: estimate / target = {ratio:.4}"
            );
        }
    }
}

#[test]
fn fra_class_4_spectrum() {
    check(Spectrum::Fra4);
}

/// Each rail z = v ± c/2 has the FRA profile spectrum S_v.
fn check_rail(spectrum: Spectrum) {
    let s = TrackSettings::default();
    let n = 192_000;
    let seg = 4096;
    let mut mean_psd: Vec<f64> = Vec::new();
    let mut freqs = Vec::new();
    for seed in 11..=15u64 {
        let (mut v, mut c) = (Vec::new(), Vec::new());
        Irregularity::new(spectrum, 0, seed, &s).produce(n, &mut v);
        Irregularity::new(spectrum, 2, seed, &s).produce(n, &mut c);
        for sign in [1.0, -1.0] {
            let rail: Vec<f64> = v.iter().zip(&c).map(|(a, b)| a + sign * 0.5 * b).collect();
            let (f, p, _) = common::welch(&rail, s.dx_m, seg);
            if mean_psd.is_empty() {
                mean_psd = vec![0.0; p.len()];
                freqs = f;
            }
            mean_psd.iter_mut().zip(&p).for_each(|(m, x)| *m += x / 10.0);
        }
    }
    for (l_lo, l_hi) in [(2.0, 4.0), (4.0, 8.0), (8.0, 16.0), (16.0, 32.0), (32.0, 50.0)] {
        let (mut est, mut tgt) = (0.0, 0.0);
        for (k, &f) in freqs.iter().enumerate() {
            if f >= 1.0 / l_hi && f < 1.0 / l_lo {
                est += mean_psd[k] * freqs[1];
                tgt += spectrum.psd(line::spectra::Component::RailVertical, 2.0 * PI * f) * 2.0 * PI * freqs[1];
            }
        }
        assert!((est / tgt - 1.0).abs() < 0.10, "{spectrum:?} rail profile band {l_lo}–{l_hi} m: {:.4}", est / tgt);
    }
}

#[test]
fn fra_rails_have_the_profile_spectrum() {
    check_rail(Spectrum::Fra4);
    check_rail(Spectrum::Fra5);
}

#[test]
fn fra_class_5_spectrum() {
    check(Spectrum::Fra5);
}

#[test]
fn chinese_main_line_spectrum() {
    check(Spectrum::China);
}

/// The Chinese per-rail fit against hand calculations from the published coefficients (Luo & Wei, China
/// Academy of Railway Sciences 1999; Journal of Traffic and Transportation Engineering 2002 (3), Table 1) in S(f) = A (f² + B f + C)/(f⁴ + D f³ + E f² + F f + G), mm²/(1/m):
/// left vertical (A…G = 0.1270, −2.1531, 1.5503, 4.9835, 1.3891, −0.0327, 0.0018) at
/// - λ = 10 m (f = 0.1): 0.1270 · 1.34499 / 0.0175045 = 9.75828,
/// - λ = 2 m (f = 0.5): 0.1270 · 0.72375 / 1.018125 = 0.0902766,
/// - λ = 50 m (f = 0.02): 0.1270 · 1.507638 / 0.00174167 = 109.935;
/// right alignment (0.1595, −1.3853, 0.6671, 2.3331, 0.2561, 0.0928, −0.0016) at λ = 20 m (f = 0.05):
/// 0.1595 · 0.600335 / 0.00397814 = 24.0699.
#[test]
fn chinese_fit_equals_the_hand_calculation_and_is_a_spectrum_over_its_band() {
    use line::spectra::Component;
    let per_cycle = |c: Component, lambda: f64| {
        // m²/(rad/m) back to mm²/(1/m): S_f = 2π S_Ω.
        Spectrum::China.psd(c, 2.0 * PI / lambda) * 2.0 * PI * 1e6
    };
    for (c, lambda, hand) in [
        (Component::LeftVertical, 10.0, 9.75828),
        (Component::LeftVertical, 2.0, 0.0902766),
        (Component::LeftVertical, 50.0, 109.935),
        (Component::RightAlignment, 20.0, 24.0699),
    ] {
        let v = per_cycle(c, lambda);
        assert!((v / hand - 1.0).abs() < 1e-4, "{c:?} at {lambda} m: {v} vs {hand}");
    }
    // The default settings (1–150 m) are clipped to the fit's range and accepted.
    let s = TrackSettings { spectrum: "china".into(), ..TrackSettings::default() };
    s.check().expect("the fit is a spectrum over 1–50 m");
    assert_eq!(s.band_m(Spectrum::China), (1.0, 50.0));
    // Beyond it the fit has a pole (the right vertical's denominator vanishes at 66 m): refused.
    Spectrum::China.check_band(2.0 * PI / 70.0, 2.0 * PI / 1.0).expect_err("pole above 50 m");
}

#[test]
fn fra_class_4_rms_over_the_band_matches_the_integral() {
    // σ² = ∫ S dΩ over the generated band, for the synthesised vertical profile (deterministic amplitudes:
    // the segment variance equals the sum of A_k²/2 exactly, away from the joints).
    let s = TrackSettings::default();
    let mut g = Irregularity::new(Spectrum::Fra4, 0, 7, &s);
    let mut x = Vec::new();
    g.produce(s.segment_points - s.overlap_points, &mut x);
    let var = x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64;
    let n = s.segment_points;
    let dw = 2.0 * PI / (n as f64 * s.dx_m);
    let (lo, hi) = (2.0 * PI / s.wavelength_max_m, 2.0 * PI / s.wavelength_min_m);
    let target: f64 = (1..n / 2)
        .map(|k| k as f64 * dw)
        .filter(|w| *w >= lo && *w <= hi)
        .map(|w| Spectrum::Fra4.psd(line::spectra::Component::Vertical, w) * dw)
        .sum();
    // The part of one segment's record is not a whole period: allow the leakage of the longest waves.
    assert!((var / target - 1.0).abs() < 0.05, "variance {var:.4e} vs {target:.4e}");
}

/// The FRA formulas against a hand calculation (class 4: A_v = 0.5376 cm²·rad/m, Ω_c = 0.8245, Ω_s = 1.1312
/// rad/m, k = 0.25; S in cm²/(rad/m), 1 cm² = 1e-4 m²). At λ = 10 m, Ω = 2π/10 = 0.628319 rad/m:
/// k A_v Ω_c² = 0.25 · 0.5376 · 0.679800 = 0.0913652;
/// - rail profile S_v = 0.0913652 / (0.394784 · (0.394784 + 0.679800)) = 0.215368 cm²/(rad/m);
/// - cross level S_c = 4 · 0.0913652 / ((0.394784 + 0.679800)(0.394784 + 1.279613)) = 0.203115;
/// - centre line S_v − S_c/4 = 0.164589.
///
/// At λ = 2 m (Ω = 3.141593, Ω² = 9.869604): S_v = 8.77512e-4, S_c = 3.10719e-3; at λ = 30 m (Ω² =
/// 0.0438649): S_v = 2.87823, S_c = 0.381580. Alignment (A_a = 0.3027) at 10 m: 0.215368 · 0.3027/0.5376 =
/// 0.121264.
#[test]
fn fra_class_4_formulas_equal_the_hand_calculation() {
    use line::spectra::Component;
    let cm2 = |c: Component, lambda: f64| Spectrum::Fra4.psd(c, 2.0 * PI / lambda) * 1e4;
    for (c, lambda, hand) in [
        (Component::RailVertical, 10.0, 0.215368),
        (Component::CrossLevel, 10.0, 0.203115),
        (Component::Vertical, 10.0, 0.164589),
        (Component::Alignment, 10.0, 0.121264),
        (Component::RailVertical, 2.0, 8.77512e-4),
        (Component::CrossLevel, 2.0, 3.10719e-3),
        (Component::RailVertical, 30.0, 2.87823),
        (Component::CrossLevel, 30.0, 0.381580),
    ] {
        let v = cm2(c, lambda);
        assert!((v / hand - 1.0).abs() < 1e-5, "{c:?} at {lambda} m: {v} vs {hand} cm²/(rad/m)");
    }
}

/// What the vehicle sees: a rail sampled at speed V every dt (the track's linear interpolation between its
/// 0.25 m grid points, as `Track::at` gives it to the wheels) has the one-sided time spectrum
/// S_t(f) = 2π S_Ω(2πf/V) / V per Hz, whose integral over a band of f is that of S_Ω over Ω = 2πf/V.
/// FRA class 4, left rail z = v + c/2, events off, V = 25 m/s, 500 Hz, 3 seeds of 48 km each (Welch, 8192
/// points, 233 averages per seed); octave bands 0.5–8 Hz (wavelengths 50–3.1 m), within 10 %.
#[test]
fn a_rail_sampled_at_speed_has_the_time_spectrum() {
    use line::spectra::Component;
    use line::track::Track;
    let s = TrackSettings { joint_depth_m: 0.0, switch_lateral_m: 0.0, switch_dip_m: 0.0, ..TrackSettings::default() };
    let (v, dt) = (25.0, 0.002);
    let n = 960_000;
    let x0 = 300.0; // past the fade-in
    let seg = 8192;
    let mut mean_psd: Vec<f64> = Vec::new();
    let mut freqs = Vec::new();
    for seed in 21..=23u64 {
        let mut track = Track::new(&s, seed).expect("track");
        let mut z = Vec::with_capacity(n);
        for i in 0..n {
            let x = x0 + v * dt * i as f64;
            track.cover(x - 1.0, x + 1.0);
            z.push(track.at(x).0[0]);
        }
        let (f, p, avg) = common::welch(&z, dt, seg);
        assert!(avg >= 200, "{avg} Welch averages");
        if mean_psd.is_empty() {
            mean_psd = vec![0.0; p.len()];
            freqs = f;
        }
        mean_psd.iter_mut().zip(&p).for_each(|(m, x)| *m += x / 3.0);
    }
    let df = freqs[1];
    for (f_lo, f_hi) in [(0.5, 1.0), (1.0, 2.0), (2.0, 4.0), (4.0, 8.0)] {
        let (mut est, mut tgt) = (0.0, 0.0);
        for (k, &f) in freqs.iter().enumerate() {
            if f >= f_lo && f < f_hi {
                est += mean_psd[k] * df;
                tgt += 2.0 * PI * Spectrum::Fra4.psd(Component::RailVertical, 2.0 * PI * f / v) / v * df;
            }
        }
        println!("band {f_lo}–{f_hi} Hz: estimate / target = {:.4}", est / tgt);
        assert!(
            (est / tgt - 1.0).abs() < 0.10,
            "band {f_lo}–{f_hi} Hz at {v} m/s: estimate / target = {:.4}",
            est / tgt
        );
    }
}
