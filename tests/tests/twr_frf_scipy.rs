//! twr's Welch H1 and multiple coherence against the same estimate built from scipy.signal.csd
//! on the same records (6 noise drives, 12 responses of the reference modal plant with 2 % noise).
use rand::{rngs::StdRng, SeedableRng};
use rand_distr::{Distribution, Normal};
use std::process::Command;
use twr::excitation::{noise, NoiseSettings};
use twr::frf::{estimate, WelchSettings};
use twr::plant::ModalPlant;

fn write_f64(p: &std::path::Path, chans: &[Vec<f64>]) {
    std::fs::write(p, chans.iter().flatten().flat_map(|v| v.to_le_bytes()).collect::<Vec<u8>>()).unwrap();
}

#[test]
fn h1_matches_scipy_csd() {
    let py = railrig_tests::require_python();
    let dt = 1.0 / 200.0;
    let p = ModalPlant::random(dt, 6, 12, 10, 1.5, 30.0, 0.03, 7);
    let w = WelchSettings::for_resolution(dt, 0.03, 1.5);
    let s = NoiseSettings {
        dt,
        duration_s: 40.0 * w.nfft as f64 * dt / 2.0,
        rms: vec![1e-3; 6],
        f_lo: 0.3,
        f_hi: 45.0,
        edge_hz: 2.0,
        pink_fraction: 0.5,
        ramp_s: 2.0,
        seed: 77,
    };
    let u = noise(&s, None).unwrap().drives;
    let mut y = p.simulate(&u);
    let mut rng = StdRng::seed_from_u64(78);
    for c in y.iter_mut() {
        let r = (c.iter().map(|v| v * v).sum::<f64>() / c.len() as f64).sqrt();
        let nd = Normal::new(0.0, 0.02 * r).unwrap();
        c.iter_mut().for_each(|v| *v += nd.sample(&mut rng));
    }
    let frf = estimate(&u, &y, dt, &w).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let (up, yp, pp, op) =
        (dir.path().join("u.f64"), dir.path().join("y.f64"), dir.path().join("p.json"), dir.path().join("h.f64"));
    write_f64(&up, &u);
    write_f64(&yp, &y);
    let params = serde_json::json!({"m": 6, "n": 12, "len": u[0].len(), "fs": 1.0 / dt, "nperseg": w.nfft, "noverlap": w.noverlap()});
    std::fs::write(&pp, params.to_string()).unwrap();
    let script = railrig_tests::workspace_root().join("tests/python/twr_frf_scipy.py");
    let st = Command::new(&py).arg(&script).arg(&up).arg(&yp).arg(&pp).arg(&op).status().unwrap();
    assert!(st.success(), "python failed");
    let v: Vec<f64> =
        std::fs::read(&op).unwrap().chunks_exact(8).map(|b| f64::from_le_bytes(b.try_into().unwrap())).collect();
    let nl = frf.n_lines();
    assert_eq!(v.len(), nl * 12 * 6 * 2 + nl * 12);
    let (mut worst_h, mut worst_c, mut lines) = (0.0f64, 0.0f64, 0);
    for k in 0..nl {
        if !frf.excited[k] {
            continue;
        }
        lines += 1;
        for o in 0..12 {
            let row: Vec<twr::C64> = (0..6)
                .map(|i| {
                    let j = ((k * 12 + o) * 6 + i) * 2;
                    twr::C64::new(v[j], v[j + 1])
                })
                .collect();
            let norm = row.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
            for (i, z) in row.iter().enumerate() {
                worst_h = worst_h.max((frf.at(k, o, i) - z).norm() / norm);
            }
            let c = v[nl * 144 + k * 12 + o];
            worst_c = worst_c.max((frf.coherence[k * 12 + o] - c).abs());
        }
    }
    eprintln!(
        "H1 vs scipy: worst relative difference {worst_h:.3e}, coherence {worst_c:.3e}, {lines} lines, {} frames",
        frf.averages
    );
    assert!(lines > 1000);
    assert!(worst_h < 1e-6, "H1 differs from scipy by {worst_h}");
    assert!(worst_c < 1e-6, "coherence differs from scipy by {worst_c}");
}
