//! signals::preprocess against scipy: the whole-record FFT `resample` (scipy.signal.resample, even/odd
//! lengths, up and down), the streaming band-pass (kaiserord + firwin, zero-phase) and the streaming
//! resampling (scipy.signal.resample_poly).
use rand::{rngs::StdRng, SeedableRng};
use rand_distr::{Distribution, Normal};
use std::process::Command;

#[test]
fn resample_equals_scipy() {
    let py = railrig_tests::require_python();
    let script = railrig_tests::workspace_root().join("tests/python/signals_resample.py");
    let dir = tempfile::tempdir().unwrap();
    let mut rng = StdRng::seed_from_u64(9);
    let nd = Normal::new(0.0, 1.0).unwrap();
    let cases = [(1000, 400), (1001, 400), (1000, 401), (999, 333), (400, 1000), (401, 1000), (400, 1001), (512, 512)];
    let mut cmd = Command::new(&py);
    cmd.arg(&script);
    let mut inputs = Vec::new();
    for (k, &(n, m)) in cases.iter().enumerate() {
        let x: Vec<f64> = (0..n).map(|_| nd.sample(&mut rng)).collect();
        let fi = dir.path().join(format!("in{k}.f64"));
        std::fs::write(&fi, x.iter().flat_map(|v| v.to_le_bytes()).collect::<Vec<u8>>()).unwrap();
        cmd.arg(&fi).arg(m.to_string()).arg(dir.path().join(format!("out{k}.f64")));
        inputs.push(x);
    }
    assert!(cmd.status().unwrap().success());
    for (k, (&(n, m), x)) in cases.iter().zip(&inputs).enumerate() {
        let fo = dir.path().join(format!("out{k}.f64"));
        let want: Vec<f64> =
            std::fs::read(&fo).unwrap().chunks_exact(8).map(|b| f64::from_le_bytes(b.try_into().unwrap())).collect();
        let got = signals::preprocess::resample(x, m);
        assert_eq!(got.len(), want.len());
        let err = got.iter().zip(&want).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(err < 1e-12, "{n} -> {m}: max deviation {err}");
    }
}

fn write_f64(p: &std::path::Path, x: &[f64]) {
    std::fs::write(p, x.iter().flat_map(|v| v.to_le_bytes()).collect::<Vec<u8>>()).unwrap();
}
fn read_f64(p: &std::path::Path) -> Vec<f64> {
    std::fs::read(p).unwrap().chunks_exact(8).map(|b| f64::from_le_bytes(b.try_into().unwrap())).collect()
}

/// The streaming zero-phase band-pass (signals::preprocess, Steps::band) against scipy: the taps
/// equal kaiserord + firwin's, and the filtered seeded record equals scipy's direct convolution of
/// the symmetric-padded record within the rounding bound of an FFT convolution,
/// tol = 8·ε·log2(N)·‖h‖₁·‖x‖∞ (N the FFT block), computed per case.
#[test]
fn bandpass_equals_scipy() {
    let py = railrig_tests::require_python();
    let script = railrig_tests::workspace_root().join("tests/python/signals_fir.py");
    let dir = tempfile::tempdir().unwrap();
    let mut rng = StdRng::seed_from_u64(21);
    let nd = Normal::new(0.0, 1.0).unwrap();
    let n = 60_000;
    let fs = 500.0;
    // White noise plus a drift and a 50 Hz hum, so every band has something to pass and to stop.
    let x: Vec<f64> = (0..n)
        .map(|i| {
            let t = i as f64 / fs;
            nd.sample(&mut rng)
                + 5.0 * (std::f64::consts::TAU * 0.02 * t).sin()
                + (std::f64::consts::TAU * 50.0 * t).sin()
        })
        .collect();
    let fi = dir.path().join("x.f64");
    write_f64(&fi, &x);
    let th = signals::TimeHistory::new(1.0 / fs, vec![signals::ChannelInfo::new("x", "MPa")], vec![x.clone()]).unwrap();
    for &(lo, hi, edge) in &[(0.5, 40.0, 1.0), (0.0, 30.0, 2.0), (2.0, 250.0, 1.5), (5.0, 60.0, 4.0)] {
        let (ft, fy) = (dir.path().join("h.f64"), dir.path().join("y.f64"));
        let db = signals::preprocess::DESIGN_DB.to_string();
        let st = Command::new(&py)
            .arg(&script)
            .args(["band", fi.to_str().unwrap(), "500", &lo.to_string(), &hi.to_string(), &edge.to_string(), &db])
            .arg(&ft)
            .arg(&fy)
            .status()
            .unwrap();
        assert!(st.success());
        let (h_py, y_py) = (read_f64(&ft), read_f64(&fy));
        let (h, _) = signals::preprocess::design_band(1.0 / fs, lo, hi, edge).unwrap().unwrap();
        assert_eq!(h.len(), h_py.len(), "[{lo}, {hi}] edge {edge}: taps");
        let dh = h.iter().zip(&h_py).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(dh < 1e-15, "[{lo}, {hi}] edge {edge}: taps differ by {dh:e}");
        let steps = signals::preprocess::Steps { band: Some((lo, hi, edge)), ..Default::default() };
        let (y, rep) = steps.apply(&th).unwrap();
        assert_eq!(rep.band_taps, Some(h.len()));
        let nfft = (4 * h.len()).next_power_of_two().max(4096) as f64;
        let h1: f64 = h.iter().map(|v| v.abs()).sum();
        let xinf = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let tol = 8.0 * f64::EPSILON * nfft.log2() * h1 * xinf;
        let err = y.data[0].iter().zip(&y_py).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        println!("[{lo}, {hi}] edge {edge}: {} taps, max |Δh| {dh:.1e}, max |Δy| {err:.2e} (tol {tol:.2e})", h.len());
        assert_eq!(y.len(), y_py.len());
        assert!(err <= tol, "[{lo}, {hi}] edge {edge}: max deviation {err:e} > {tol:e}");
    }
}

/// Steps::resample_dt (streaming polyphase) against scipy.signal.resample_poly, up and down.
#[test]
fn resample_poly_equals_scipy() {
    let py = railrig_tests::require_python();
    let script = railrig_tests::workspace_root().join("tests/python/signals_fir.py");
    let dir = tempfile::tempdir().unwrap();
    let mut rng = StdRng::seed_from_u64(5);
    let nd = Normal::new(0.0, 1.0).unwrap();
    let x: Vec<f64> = (0..10_001).map(|_| nd.sample(&mut rng)).collect();
    let fi = dir.path().join("x.f64");
    write_f64(&fi, &x);
    for &(dt, dt2, up, down) in
        &[(0.002, 0.005, 2, 5), (0.002, 0.001, 2, 1), (0.002, 0.003, 2, 3), (0.001, 0.002, 1, 2), (0.004, 0.0025, 8, 5)]
    {
        let th = signals::TimeHistory::new(dt, vec![signals::ChannelInfo::new("x", "MPa")], vec![x.clone()]).unwrap();
        let (y, rep) = signals::preprocess::Steps { resample_dt: Some(dt2), ..Default::default() }.apply(&th).unwrap();
        assert_eq!(rep.resample, Some((up, down)));
        let fo = dir.path().join("y.f64");
        let st = Command::new(&py)
            .arg(&script)
            .args(["poly", fi.to_str().unwrap(), &up.to_string(), &down.to_string()])
            .arg(&fo)
            .status()
            .unwrap();
        assert!(st.success());
        let want = read_f64(&fo);
        assert_eq!(y.len(), want.len(), "{up}/{down}");
        let err = y.data[0].iter().zip(&want).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        println!("{up}/{down}: max |Δ| {err:.2e}");
        assert!(err < 1e-12, "{up}/{down}: max deviation {err:e}");
        assert!((y.dt - dt * down as f64 / up as f64).abs() < 1e-18);
    }
}
