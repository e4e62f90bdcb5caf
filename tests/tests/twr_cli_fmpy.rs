//! rr_twr driving rr_linplant in one fmpy co-simulation (tests/python/twr_fmpy.py) against `railrig noise /
//! identify / iterate` on the same plant FMU, settings and seed: the last pass's per-channel RMS errors agree.
//!
//! What differs between the two runs, and why it is below the bound: the CLI plays every drive in a fresh
//! run of the plant from rest; rr_twr plays identification and passes back to back, each followed by
//! `settle` seconds of zero drive, so a pass starts from the residue of the previous segment,
//! ≈ e^(−ζ·ω₁·settle) of its response (ζ = 3 %, f₁ = 1.5 Hz: e^(−0.283·settle)); with settle = 90 s that
//! is ≈ 1e-11. The master's drive interpolation adds ≈ 1e-10 (twr_cli: drive-time rounding). Runs the
//! `railrig` binary of the same target dir (`cargo build -p railrig` first).
use serde_json::{json, Value};
use signals::{ChannelInfo, TimeHistory};
use std::path::{Path, PathBuf};
use std::process::Command;

const H: f64 = 0.005;
const SETTLE_S: f64 = 90.0;
const NOISE_S: f64 = 800.0;
const TARGET_S: f64 = 60.0;
const NFFT: usize = 8192;
const PASSES: usize = 4;

fn railrig_bin() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let p = exe.parent().and_then(|d| d.parent()).expect("target/<profile>").join("railrig");
    assert!(p.exists(), "{} missing: run `cargo build -p railrig` first", p.display());
    p
}

fn railrig(args: &[&str]) -> Value {
    let o = Command::new(railrig_bin()).args(args).output().unwrap();
    assert!(o.status.success(), "railrig {args:?}: {}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap_or_else(|e| panic!("railrig {args:?}: not JSON ({e})"))
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A reachable target: the plant's response to a seeded band-limited drive (2 s ramps), 12 channels.
fn write_target(path: &Path, p: &linplant::Plant) {
    use rand::SeedableRng;
    use rand_distr::Distribution;
    let n = (TARGET_S / H).round() as usize;
    let mut rng = rand::rngs::StdRng::seed_from_u64(5);
    let nd = rand_distr::Normal::new(0.0, 1.0).unwrap();
    let mut bp = signals::preprocess::BandPass::new(n, H, 0.5, 20.0, 0.5);
    let nr = (2.0 / H) as usize;
    let u: Vec<Vec<f64>> = (0..6)
        .map(|_| {
            let mut x: Vec<f64> = (0..n).map(|_| nd.sample(&mut rng)).collect();
            bp.apply(&mut x);
            let r = (x.iter().map(|v| v * v).sum::<f64>() / n as f64).sqrt();
            x.iter()
                .enumerate()
                .map(|(i, v)| {
                    let d = i.min(n - 1 - i);
                    let w =
                        if d >= nr { 1.0 } else { 0.5 * (1.0 - (std::f64::consts::PI * d as f64 / nr as f64).cos()) };
                    v / r * 1e-3 * w
                })
                .collect()
        })
        .collect();
    let ch = (1..=12).map(|i| ChannelInfo::new(format!("rr_linplant.y{i}"), "m/s^2")).collect();
    TimeHistory::new(H, ch, p.simulate(&u)).unwrap().write(path).unwrap();
}

#[test]
fn rr_twr_in_fmpy_ends_with_the_errors_of_railrig_iterate() {
    let root = railrig_tests::workspace_root();
    let out = root.join("target/fmu-test/twr_cli_fmpy");
    railrig::package::package_selected(&root, &out, Some(&["rr_twr", "rr_linplant"]))
        .expect("packaging rr_twr, rr_linplant");
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let lin = linplant::Plant::new(linplant::Params::default(), H).unwrap();
    let target = d.join("target.csv");
    write_target(&target, &lin);

    // The CLI: noise from the case (CSV: exact), FRF from a noise run of the plant FMU, then the passes.
    let case = d.join("case.toml");
    std::fs::write(&case, format!(
        "[noise]\ndt = {H}\nduration_s = {NOISE_S}\nrms_m = 1e-3\nf_lo = 0.3\nf_hi = 45.0\nedge_hz = 2.0\npink_fraction = 0.5\nramp_s = 2.0\nseed = 3\n\n[limits]\ndisp_m = 0.075\nvel_m_s = 0.5\n"
    )).unwrap();
    let noise = d.join("noise.csv");
    railrig(&["noise", "--case", s(&case), "--out", s(&noise), "--json"]);
    let plant_fmu = out.join("rr_linplant.fmu");
    let frf = d.join("h.frf");
    let nfft = NFFT.to_string();
    railrig(&[
        "identify",
        s(&plant_fmu),
        "--noise",
        s(&noise),
        "--nfft",
        &nfft,
        "--overlap",
        "0.5",
        "--estimator",
        "h1",
        "--case",
        s(&case),
        "--out",
        s(&frf),
        "--json",
    ]);
    let passes = PASSES.to_string();
    let drive = d.join("drive.csv");
    let r = railrig(&[
        "iterate",
        s(&plant_fmu),
        "--frf",
        s(&frf),
        "--target",
        s(&target),
        "--iterations",
        &passes,
        "--out",
        s(&drive),
        "--case",
        s(&case),
        "--alpha",
        "0.7",
        "--beta",
        "1.0",
        "--tol",
        "0.002",
        "--backoff-factor",
        "0.5",
        "--min-beta",
        "0.02",
        "--ramp",
        "2",
        "--band",
        "0.5,30",
        "--taper",
        "0.5",
        "--reg",
        "tikhonov:1e-4",
        "--worst-channel",
        "--json",
    ]);
    let cli_passes = r["passes"].as_array().unwrap();
    let cli_last: Vec<f64> = cli_passes.last().unwrap()["channels"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["rms_error"].as_f64().unwrap())
        .collect();
    let cli_series: Vec<f64> = cli_passes.iter().map(|p| p["worst_rms_error"].as_f64().unwrap()).collect();
    eprintln!("CLI: {} passes, worst RMS error per pass {cli_series:.6?}", cli_passes.len());

    // rr_twr with the same settings, identification included, in one fmpy run.
    let n_id = (NOISE_S / H).round() as usize;
    let settle = (SETTLE_S / H).round() as usize;
    let n_t = (TARGET_S / H).round() as usize;
    let total = n_id + settle + cli_passes.len() * (n_t + settle);
    let pp = linplant::Params::default();
    let cfg = json!({
        "h": H, "stop": (total + 10) as f64 * H,
        "twr": {
            "target": s(&target), "coupler_channel": "", "settle": SETTLE_S,
            "noise.duration": NOISE_S, "noise.rms": 1e-3, "noise.f_lo": 0.3, "noise.f_hi": 45.0, "noise.edge": 2.0,
            "noise.pink": 0.5, "noise.ramp": 2.0, "noise.seed": 3,
            "frf.overlap": 0.5, "frf.nfft": NFFT, "frf.estimator": 1,
            "inv.reg": 1, "inv.eps": 1e-4, "inv.f_lo": 0.5, "inv.f_hi": 30.0, "inv.taper": 0.5,
            "iter.alpha": 0.7, "iter.beta": 1.0, "iter.passes": PASSES, "iter.tol": 0.002, "iter.backoff": true,
            "iter.backoff_factor": 0.5, "iter.min_beta": 0.02, "iter.ramp": 2.0, "limit.disp": 0.075, "limit.vel": 0.5
        },
        "plant": {"seed": pp.seed, "n_modes": pp.n_modes, "f1": pp.f1, "f2": pp.f2, "zeta": pp.zeta},
        "frf_freqs": [],
    });
    let cfg_path = d.join("settings.json");
    std::fs::write(&cfg_path, cfg.to_string()).unwrap();
    let py = railrig_tests::require_python();
    let o = Command::new(py)
        .arg(root.join("tests/python/twr_fmpy.py"))
        .arg(out.join("rr_twr.fmu"))
        .arg(&plant_fmu)
        .arg(&cfg_path)
        .output()
        .unwrap();
    assert!(o.status.success(), "twr_fmpy.py failed:\n{}", String::from_utf8_lossy(&o.stderr));
    let f: Value = serde_json::from_slice(&o.stdout).unwrap();
    let fin = &f["final"];
    assert_eq!(fin["phase"], 3, "rr_twr not done at the end: {fin}");
    assert_eq!(fin["iteration"].as_u64().unwrap() as usize, cli_passes.len(), "passes: {fin}");
    let mut worst = 0.0f64;
    for (i, e) in cli_last.iter().enumerate() {
        let x = fin[format!("err{}", i + 1)].as_f64().unwrap();
        eprintln!("err{}: rr_twr in fmpy {x:.10}, railrig iterate {e:.10}", i + 1);
        worst = worst.max((x - e).abs() / e);
    }
    eprintln!(
        "rr_twr (fmpy) vs railrig iterate, last pass: worst relative difference of the per-channel errors {worst:.2e}"
    );
    // residue ≈ 1e-11 of the response and interpolation ≈ 1e-10 (module docs) enter the errors at that order
    assert!(worst < 1e-8, "per-channel errors differ by {worst:.2e} (relative)");
    assert!((fin["err_max"].as_f64().unwrap() - cli_series.last().unwrap()).abs() < 1e-8 * cli_series.last().unwrap());
}
