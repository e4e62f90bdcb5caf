//! rr_twr with rr_linplant in one fmpy co-simulation (tests/python/twr_fmpy.py): both FMUs pass
//! `fmpy validate`; the linear plant's FRF rebuilt by scipy (cont2discrete) from docs/ports.md equals
//! `linplant::Plant::frf`; the run — identification, then the iteration passes — ends with the same
//! per-channel RMS errors as the `twr` library run natively on the same plant, target and settings, and
//! plays the target's coupler channel as u7.
use linplant::{Params, Plant as LinPlant};
use rand::{rngs::StdRng, SeedableRng};
use rand_distr::{Distribution, Normal};
use serde_json::{json, Value};
use signals::{ChannelInfo, TimeHistory};
use std::process::Command;
use twr::excitation::{noise, NoiseSettings};
use twr::frf::{estimate, Estimator, WelchSettings, Window};
use twr::inverse::{invert, InverseSettings, Regularisation};
use twr::iterate::{DriveLimits, IterSettings, Iteration, Plant};
use twr::plant::{ModalPlant, PlantState};
use twr::TwrError;

const H: f64 = 0.01;
const SETTLE_S: f64 = 5.0;
const NOISE_S: f64 = 410.0;
const TARGET_S: f64 = 60.0;
const PASSES: usize = 4;

fn plant_params() -> Params {
    Params { seed: 11, n_modes: 8, f1: 2.0, f2: 25.0, zeta: 0.05 }
}

/// The rig as the co-simulation sees it: the plant's state runs on through every segment, each drive
/// followed by `settle` zeros; response sample k is the plant output at the end of step k.
struct Rig {
    p: ModalPlant,
    st: PlantState,
    settle: usize,
}

impl Plant for Rig {
    fn play(&mut self, d: &[Vec<f64>], _dt: f64) -> Result<Vec<Vec<f64>>, TwrError> {
        let n = d[0].len();
        let mut y = vec![vec![0.0; n]; self.p.n_out()];
        let mut yk = vec![0.0; self.p.n_out()];
        for k in 0..n + self.settle {
            let u: Vec<f64> = d.iter().map(|c| if k < n { c[k] } else { 0.0 }).collect();
            self.st.step_end(&self.p, &u, &mut yk);
            if k < n {
                for (c, v) in y.iter_mut().zip(&yk) {
                    c[k] = *v;
                }
            }
        }
        Ok(y)
    }
}

/// Reachable target: the plant's response to a band-limited random drive, plus a coupler force channel.
fn write_target(path: &std::path::Path, p: &LinPlant) {
    let n = (TARGET_S / H).round() as usize;
    let mut rng = StdRng::seed_from_u64(77);
    let nd = Normal::new(0.0, 1.0).unwrap();
    let mut bp = signals::preprocess::BandPass::new(n, H, 0.5, 15.0, 0.5);
    let r = twr_ramp(n, (2.0 / H) as usize);
    let u: Vec<Vec<f64>> = (0..6)
        .map(|_| {
            let mut x: Vec<f64> = (0..n).map(|_| nd.sample(&mut rng)).collect();
            bp.apply(&mut x);
            let s = (x.iter().map(|v| v * v).sum::<f64>() / n as f64).sqrt();
            x.iter().zip(&r).map(|(v, w)| v / s * 1e-3 * w).collect()
        })
        .collect();
    let mut data = p.simulate(&u);
    let mut ch: Vec<ChannelInfo> = (1..=12).map(|i| ChannelInfo::new(format!("y{i}"), "m/s^2")).collect();
    data.push((0..n).map(|k| 2e5 * (2.0 * std::f64::consts::PI * 0.7 * k as f64 * H).sin() * r[k]).collect());
    ch.push(ChannelInfo::new("FC", "N"));
    TimeHistory::new(H, ch, data).unwrap().write(path).unwrap();
}

fn twr_ramp(n: usize, nr: usize) -> Vec<f64> {
    (0..n)
        .map(|i| {
            let d = i.min(n - 1 - i);
            if d >= nr {
                1.0
            } else {
                0.5 * (1.0 - (std::f64::consts::PI * d as f64 / nr as f64).cos())
            }
        })
        .collect()
}

fn settings() -> (NoiseSettings, WelchSettings, InverseSettings, IterSettings) {
    let ns = NoiseSettings {
        dt: H,
        duration_s: NOISE_S,
        rms: vec![1e-3; 6],
        f_lo: 0.3,
        f_hi: 40.0,
        edge_hz: 2.0,
        pink_fraction: 0.5,
        ramp_s: 2.0,
        seed: 3,
    };
    let mut w = WelchSettings::for_resolution(H, 0.05, 2.0);
    w.overlap = 0.5;
    w.window = Window::Hann;
    w.estimator = Estimator::H1;
    let inv = InverseSettings {
        reg: Regularisation::Tikhonov { eps: 1e-4 },
        f_lo: 0.5,
        f_hi: 30.0,
        taper_hz: 0.5,
        weights: vec![],
    };
    let limits = DriveLimits { disp: vec![0.075; 6], vel: vec![0.5; 6], force: vec![] };
    let it = IterSettings {
        alpha: 0.7,
        beta: 1.0,
        passes: PASSES,
        tol: 0.002,
        backoff: true,
        backoff_factor: 0.5,
        min_beta: 0.02,
        ramp_s: 2.0,
        weights: vec![],
        limits: Some(limits),
        band: twr::ControlBand { f_lo: inv.f_lo, f_hi: inv.f_hi, edge_hz: inv.taper_hz },
        per_channel: false,
    };
    (ns, w, inv, it)
}

/// The same parameters for the FMU (docs/ports.md names).
fn twr_params(target: &std::path::Path) -> Value {
    json!({
        "target": target.to_str().unwrap(), "coupler_channel": "FC", "settle": SETTLE_S,
        "noise.duration": NOISE_S, "noise.rms": 1e-3, "noise.f_lo": 0.3, "noise.f_hi": 40.0, "noise.edge": 2.0,
        "noise.pink": 0.5, "noise.ramp": 2.0, "noise.seed": 3,
        "frf.zeta": 0.05, "frf.f_min": 2.0, "frf.overlap": 0.5, "frf.nfft": 0, "frf.estimator": 1,
        "inv.reg": 1, "inv.eps": 1e-4, "inv.f_lo": 0.5, "inv.f_hi": 30.0, "inv.taper": 0.5,
        "iter.alpha": 0.7, "iter.beta": 1.0, "iter.passes": PASSES, "iter.tol": 0.002, "iter.backoff": true,
        "iter.backoff_factor": 0.5, "iter.min_beta": 0.02, "iter.ramp": 2.0, "limit.disp": 0.075, "limit.vel": 0.5
    })
}

#[test]
fn rr_twr_on_rr_linplant_in_fmpy_matches_the_native_library_run() {
    let root = railrig_tests::workspace_root();
    let out = root.join("target/fmu-test/twr_fmpy");
    railrig::package::package_selected(&root, &out, Some(&["rr_twr", "rr_linplant"]))
        .expect("packaging rr_twr, rr_linplant");
    let tmp = tempfile::tempdir().unwrap();
    let pp = plant_params();
    let lin = LinPlant::new(pp, H).unwrap();
    let target_path = tmp.path().join("target.csv");
    write_target(&target_path, &lin);

    // Native: the twr library on the same plant, target file and settings.
    let target = TimeHistory::read(&target_path).unwrap();
    let fc = target.data[12].clone();
    let responses = TimeHistory::new(target.dt, target.channels[..12].to_vec(), target.data[..12].to_vec()).unwrap();
    let (ns, w, inv_s, it_s) = settings();
    let settle = (SETTLE_S / H).round() as usize;
    let mut rig = Rig { p: lin.modal.clone(), st: PlantState::new(&lin.modal), settle };
    let u = noise(&ns, it_s.limits.as_ref()).unwrap().drives;
    let y = rig.play(&u, H).unwrap();
    let frf = estimate(&u, &y, H, &w).unwrap();
    let inv = invert(&frf, &inv_s).unwrap();
    let mut it = Iteration::new(&inv, &responses, it_s).unwrap();
    let stop = it
        .run(&mut rig, |r| {
            eprintln!("native pass {}: worst RMS error {:.6} ({:?})", r.pass, r.worst_rms_error, r.action)
        })
        .unwrap();
    let native_last = it.history.last().unwrap().clone();
    let native_err: Vec<f64> = native_last.metrics.as_ref().unwrap().iter().map(|m| m.rms_error).collect();
    eprintln!("native: {stop:?} after {} passes, errors {native_err:?}", it.history.len());

    let n_id = (NOISE_S / H).round() as usize;
    let n_t = fc.len();
    let total = n_id + settle + it.history.len() * (n_t + settle);
    let freqs = [0.5, 2.0, 5.3, 12.0, 24.9];
    let cfg = json!({
        "h": H, "stop": (total + 50) as f64 * H, "twr": twr_params(&target_path),
        "plant": {"seed": pp.seed, "n_modes": pp.n_modes, "f1": pp.f1, "f2": pp.f2, "zeta": pp.zeta},
        "frf_freqs": freqs,
    });
    let cfg_path = tmp.path().join("settings.json");
    std::fs::write(&cfg_path, cfg.to_string()).unwrap();
    let py = railrig_tests::require_python();
    let o = Command::new(py)
        .arg(root.join("tests/python/twr_fmpy.py"))
        .arg(out.join("rr_twr.fmu"))
        .arg(out.join("rr_linplant.fmu"))
        .arg(&cfg_path)
        .output()
        .unwrap();
    assert!(o.status.success(), "twr_fmpy.py failed:\n{}", String::from_utf8_lossy(&o.stderr));
    let r: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(r["problems_twr"], json!([]), "fmpy validate rr_twr");
    assert_eq!(r["problems_plant"], json!([]), "fmpy validate rr_linplant");

    // The analytic FRF: scipy's ZOH discretisation of the documented model vs the Rust closed form.
    let py_h: Vec<(f64, f64)> =
        r["frf"].as_array().unwrap().iter().map(|p| (p[0].as_f64().unwrap(), p[1].as_f64().unwrap())).collect();
    for (fi, f) in freqs.iter().enumerate() {
        let hr = lin.frf(*f);
        let norm = hr.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
        let diff = hr
            .iter()
            .enumerate()
            .map(|(e, z)| (z - twr::C64::new(py_h[fi * 72 + e].0, py_h[fi * 72 + e].1)).norm_sqr())
            .sum::<f64>()
            .sqrt();
        assert!(diff < 1e-9 * norm, "FRF at {f} Hz: scipy and rr_linplant differ by {:.2e} (relative)", diff / norm);
    }

    // Same iteration in the FMU run as natively.
    let fin = &r["final"];
    assert_eq!(fin["phase"], 3, "rr_twr not done at the end: {fin}");
    assert_eq!(fin["iteration"].as_u64().unwrap() as usize, it.history.len(), "{fin}");
    let mut worst = 0.0f64;
    for (i, e) in native_err.iter().enumerate() {
        let f = fin[format!("err{}", i + 1)].as_f64().unwrap();
        eprintln!("err{}: fmpy {f:.8}, native {e:.8}", i + 1);
        worst = worst.max((f - e).abs() / e);
    }
    assert!(worst < 1e-9, "per-channel errors differ by {worst:.2e} (relative)");
    assert!(
        (fin["err_max"].as_f64().unwrap() - native_last.worst_rms_error).abs() < 1e-9 * native_last.worst_rms_error
    );
    assert!(fin["err13"].as_f64().unwrap() == 0.0, "only 12 responses are targets");
    // A sanity bound that the run converges (measured: 30.5 %, 2.7 %, 1.5 %, 1.13 % over the 4 passes with
    // this short 410 s identification); "< 1 % in ≤ 4 passes" is tested with a full one in twr/tests/iterate.rs.
    assert!(native_last.worst_rms_error < 0.02, "native worst RMS error {}", native_last.worst_rms_error);

    // u7 plays the coupler channel during every pass, 0 during identification.
    let u7: Vec<f64> = r["u7"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    let phase: Vec<i64> = r["phase"].as_array().unwrap().iter().map(|v| v.as_i64().unwrap()).collect();
    let s1 = n_id + settle;
    assert!(u7[..s1].iter().all(|v| *v == 0.0));
    assert_eq!((phase[s1 - 1], phase[s1]), (1, 2));
    for j in 0..n_t {
        assert!((u7[s1 + j] - fc[j]).abs() <= 1e-9 * 2e5, "u7 at pass-1 sample {j}: {} vs {}", u7[s1 + j], fc[j]);
    }
}
