//! `railrig noise / identify / iterate` end to end on packaged FMUs, against answers computed here:
//! the analytic FRF of the plant, the `twr` library run natively on the same records, the per-line
//! least-squares optimum of an unreachable target, and clear errors for bad inputs.
//!
//! Plants: `rr_linplant` (fmus/testkit/linplant; 6 drives, 12 accelerations, 10 modes 1.5–30 Hz, ζ = 3 %,
//! run at 200 Hz), whose sampled response is `linplant::Plant::simulate` and whose FRF is
//! `linplant::Plant::frf` (both end-of-step, as the master reads it); `rr_clearance`
//! (fmus/testkit/clearance): the twr reference plant behind a free play of ±gap on every drive.
use signals::preprocess::BandPass;
use signals::{ChannelInfo, TimeHistory};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;
use twr::plant::{ClearancePlant, ModalPlant};
use twr::C64;

const DT: f64 = 0.005;
const NFFT: usize = 16384;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap().to_path_buf()
}

fn target_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR").map(PathBuf::from).unwrap_or_else(|| root().join("target"))
}

struct Fmus {
    linplant: PathBuf,
    clearance: PathBuf,
    gain: PathBuf,
}

fn fmus() -> &'static Fmus {
    static F: OnceLock<Fmus> = OnceLock::new();
    F.get_or_init(|| {
        let dir = target_dir().join("twr-cli-test-fmus");
        railrig::package::package_selected(&root(), &dir, Some(&["rr_linplant", "rr_clearance", "rr_gain"]))
            .unwrap_or_else(|e| panic!("packaging: {e:#}"));
        Fmus {
            linplant: dir.join("rr_linplant.fmu"),
            clearance: dir.join("rr_clearance.fmu"),
            gain: dir.join("rr_gain.fmu"),
        }
    })
}

/// A fresh scratch folder per test.
fn scratch(name: &str) -> PathBuf {
    let d = target_dir().join("twr-cli-tests").join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// rr_linplant at its default parameters, stepped at DT.
fn linplant() -> linplant::Plant {
    linplant::Plant::new(linplant::Params::default(), DT).unwrap()
}

/// The linear plant inside rr_clearance at its default parameters (`rr_clearance::plant`; built here from
/// the `twr` library, since a test binary links at most one FMU crate — docs/fmi-export.md).
fn clearance_linear() -> ModalPlant {
    ModalPlant::random(DT, 6, 12, 10, 1.5, 30.0, 0.03, 7)
}

/// rr_clearance natively: the free play on every drive, then the linear plant (end-of-step outputs).
fn clearance_simulate(gap: f64, u: &[Vec<f64>]) -> Vec<Vec<f64>> {
    ClearancePlant { linear: clearance_linear(), gap }.simulate_end(u)
}

/// Which FMU a test runs: the file, its instance name (the file stem) and `--set` overrides.
struct Sys {
    fmu: PathBuf,
    sets: Vec<String>,
}

impl Sys {
    fn linplant() -> Sys {
        Sys { fmu: fmus().linplant.clone(), sets: vec![] }
    }
    fn clearance(gap: f64) -> Sys {
        Sys { fmu: fmus().clearance.clone(), sets: vec![format!("rr_clearance.gap={gap}")] }
    }
    fn inst(&self) -> String {
        self.fmu.file_stem().unwrap().to_string_lossy().into_owned()
    }
    fn args(&self) -> Vec<String> {
        let mut a = vec![s(&self.fmu).to_string()];
        for x in &self.sets {
            a.push("--set".into());
            a.push(x.clone());
        }
        a
    }
}

struct Out {
    code: i32,
    stdout: String,
    stderr: String,
}

fn railrig(args: &[&str]) -> Out {
    let o = Command::new(env!("CARGO_BIN_EXE_railrig")).args(args).output().expect("run railrig");
    let r = Out {
        code: o.status.code().unwrap_or(-1),
        stdout: String::from_utf8_lossy(&o.stdout).into(),
        stderr: String::from_utf8_lossy(&o.stderr).into(),
    };
    eprintln!("railrig {}\n  exit {}\n  stderr: {}", args.join(" "), r.code, r.stderr.trim());
    r
}

fn json(o: &Out) -> serde_json::Value {
    assert_eq!(o.code, 0, "railrig failed: {}", o.stderr);
    serde_json::from_str(&o.stdout).unwrap_or_else(|e| panic!("not JSON ({e}): {}", o.stdout))
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Noise case: 6 drives at 1 mm RMS (or `rms`), white + pink over 0.3–45 Hz, enough for `averages` frames.
fn noise_case(dir: &Path, averages: usize, rms: f64, seed: u64) -> PathBuf {
    let dur = (averages + 1) as f64 * (NFFT / 2) as f64 * DT;
    let p = dir.join("case.toml");
    std::fs::write(
        &p,
        format!("[noise]\ndt = {DT}\nduration_s = {dur}\nrms_m = {rms}\nf_lo = 0.3\nf_hi = 45.0\nedge_hz = 2.0\npink_fraction = 0.5\nramp_s = 2.0\nseed = {seed}\n\n[limits]\ndisp_m = 0.075\nvel_m_s = 0.4\n"),
    )
    .unwrap();
    p
}

/// Identifies the system through the CLI from a noise file made by `railrig noise`.
fn identify(dir: &Path, sys: &Sys, averages: usize, rms: f64) -> (PathBuf, PathBuf, serde_json::Value) {
    let case = noise_case(dir, averages, rms, 11);
    let noise = dir.join("noise.drv");
    let n = json(&railrig(&["noise", "--case", s(&case), "--out", s(&noise), "--json"]));
    assert_eq!(n["channels"].as_array().unwrap().len(), 6);
    let frf = dir.join("h.frf");
    let nfft = NFFT.to_string();
    let mut args: Vec<String> = vec!["identify".into()];
    args.extend(sys.args());
    for a in ["--noise", s(&noise), "--nfft", &nfft, "--out", s(&frf), "--json"] {
        args.push(a.to_string());
    }
    let r = json(&railrig(&args.iter().map(String::as_str).collect::<Vec<_>>()));
    (frf, noise, r)
}

/// Seeded Gaussian signals band-passed to [f_lo, f_hi], RMS `rms`, cosine ramps of `ramp_s`.
fn band_noise(ch: usize, n: usize, f_lo: f64, f_hi: f64, rms: f64, ramp_s: f64, seed: u64) -> Vec<Vec<f64>> {
    use rand::SeedableRng;
    use rand_distr::Distribution;
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let nd = rand_distr::Normal::new(0.0, 1.0).unwrap();
    let mut bp = BandPass::new(n, DT, f_lo, f_hi, 0.5);
    let nr = (ramp_s / DT) as usize;
    (0..ch)
        .map(|_| {
            let mut x: Vec<f64> = (0..n).map(|_| nd.sample(&mut rng)).collect();
            bp.apply(&mut x);
            let r = rms_of(&x);
            for (i, v) in x.iter_mut().enumerate() {
                let d = i.min(n - 1 - i);
                let w = if d >= nr { 1.0 } else { 0.5 * (1.0 - (std::f64::consts::PI * d as f64 / nr as f64).cos()) };
                *v *= rms / r * w;
            }
            x
        })
        .collect()
}

fn rms_of(x: &[f64]) -> f64 {
    (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt()
}

fn write_target(path: &Path, inst: &str, y: Vec<Vec<f64>>, dt: f64) {
    let ch = (0..y.len()).map(|i| ChannelInfo::new(format!("{inst}.y{}", i + 1), "m/s^2")).collect();
    TimeHistory::new(dt, ch, y).unwrap().write(path).unwrap();
}

#[test]
fn identify_matches_the_library_and_the_analytic_frf() {
    let dir = scratch("identify");
    let (frf_path, noise_path, rep) = identify(&dir, &Sys::linplant(), 60, 1e-3);
    let frf = twr::files::read_frf(&frf_path).unwrap();
    assert_eq!((frf.n_in, frf.n_out, frf.nfft), (6, 12, NFFT));
    assert_eq!(rep["averages"].as_u64().unwrap() as usize, frf.averages);
    assert_eq!(frf.out_names[0], "rr_linplant.y1");

    // 1. the CLI path (noise file → master drive input → FMU → observer) is the library on the same records
    let noise = TimeHistory::read(&noise_path).unwrap();
    let y = linplant().simulate(&noise.data);
    let w = twr::WelchSettings { nfft: NFFT, overlap: 0.5, window: twr::Window::Hann, estimator: twr::Estimator::H1 };
    let lib = twr::frf::estimate(&noise.data, &y, DT, &w).unwrap();
    let scale = lib.h.iter().map(|z| z.norm()).fold(0.0, f64::max);
    let diff = frf.h.iter().zip(&lib.h).map(|(a, b)| (a - b).norm()).fold(0.0, f64::max) / scale;
    eprintln!("CLI FRF vs library on the same records: max |ΔH| / max |H| = {diff:.3e}");
    // not bit-exact: the master places drive sample k at (t_k − t0)/dt, which for k ≈ 5e5 rounds to within
    // ~k·1e-16 of an integer, so the interpolated input differs by ≲ 1e-10 of a sample step (measured 1.1e-10)
    assert!(diff < 1e-9, "CLI FRF differs from the library's: {diff:e}");

    // 2. against the analytic FRF: the criterion (|Ĥ| within 2 % where γ² > 0.95) on every element
    // the record resolves to 2 % by its own predicted error, which must be calibrated (twr::accuracy; the
    // predicted errors travel in the FRF file)
    let p = linplant();
    let a = twr::accuracy::compare(&frf, |f| p.frf(f), 0.5, 40.0, 0.95, 0.02, 0.01);
    eprintln!("H1 through the CLI vs analytic: {}", a.summary());
    assert!(a.n > 6 * 12 * 1000, "too few coherent lines: {}", a.n);
    let v = a.verdict();
    assert!(v.is_empty(), "H1 through the CLI: {}", v.join("; "));
}

/// Iterates on the system through the CLI; returns the JSON report.
fn iterate(dir: &Path, sys: &Sys, frf: &Path, target: &Path, passes: usize, extra: &[&str]) -> serde_json::Value {
    let out = dir.join("drive.drv");
    let n = passes.to_string();
    let mut args: Vec<String> = vec!["iterate".into()];
    args.extend(sys.args());
    for a in
        ["--frf", s(frf), "--target", s(target), "--iterations", &n, "--out", s(&out), "--json"].iter().chain(extra)
    {
        args.push(a.to_string());
    }
    json(&railrig(&args.iter().map(String::as_str).collect::<Vec<_>>()))
}

fn worst_series(r: &serde_json::Value) -> Vec<f64> {
    r["passes"].as_array().unwrap().iter().map(|p| p["worst_rms_error"].as_f64().unwrap_or(f64::INFINITY)).collect()
}

#[test]
fn reachable_target_below_one_percent_in_four_passes() {
    let dir = scratch("reachable");
    let sys = Sys::linplant();
    let (frf, _, _) = identify(&dir, &sys, 60, 1e-3);
    let n = (300.0 / DT) as usize;
    let u_ref = band_noise(6, n, 0.5, 20.0, 1e-3, 2.0, 99);
    let yt = linplant().simulate(&u_ref);
    let target = dir.join("target.rsp");
    write_target(&target, &sys.inst(), yt.clone(), DT);
    let hist = dir.join("history");
    let _ = std::fs::remove_dir_all(&hist);
    let r = iterate(
        &dir,
        &sys,
        &frf,
        &target,
        4,
        &["--beta", "1.0", "--reg", "tikhonov:1e-4", "--ramp", "2", "--history", s(&hist)],
    );
    eprintln!("worst RMS error per pass: {:?}", worst_series(&r));
    assert_eq!(r["stop"], "Converged");
    let passes = r["passes"].as_array().unwrap();
    assert!(passes.len() <= 4);
    // the history directory: every pass's drive and response, the errors the report gave, the FRF used
    let m = railrig::twr::history::read_manifest(&hist).unwrap();
    assert_eq!(
        (m.passes.len(), m.stop.map(|s| format!("{s:?}")), m.best_pass),
        (passes.len(), Some("Converged".to_string()), r["best_pass"].as_u64().map(|b| b as usize))
    );
    for (e, p) in m.passes.iter().zip(passes) {
        assert_eq!(e.worst_rms_error, p["worst_rms_error"].as_f64());
        let d = TimeHistory::read(&hist.join(&e.dir).join("drive.csv")).unwrap();
        let y = TimeHistory::read(&hist.join(&e.dir).join("response.csv")).unwrap();
        assert_eq!((d.data.len(), d.len(), y.data.len(), y.len()), (6, n, 12, n));
        // the response file is the plant's response to the drive file (CSV round trip)
        let yn = linplant().simulate(&d.data);
        let dev =
            yn.iter().zip(&y.data).flat_map(|(a, b)| a.iter().zip(b).map(|(x, z)| (x - z).abs())).fold(0.0, f64::max);
        assert!(
            dev < 1e-6 * yn.iter().flatten().fold(0.0f64, |a, v| a.max(v.abs())),
            "pass {}: response file off by {dev}",
            e.pass
        );
    }
    let used = twr::files::read_frf(&hist.join("frf.frf")).unwrap();
    assert_eq!((used.n_in, used.n_out, used.nfft), (6, 12, twr::files::read_frf(&frf).unwrap().nfft));
    assert!(
        railrig::twr::history::HistoryDir::create(
            &hist,
            "x",
            ("x", 1.0),
            &used,
            "x",
            &[],
            "x",
            &Default::default(),
            &Default::default()
        )
        .is_err(),
        "an existing history is never overwritten"
    );
    for (c, m) in r["best"].as_array().unwrap().iter().enumerate() {
        assert!(m["rms_error"].as_f64().unwrap() < 0.01, "channel {c}: {m}");
    }
    // the written drive, replayed natively on the plant, reproduces the target as the report says
    let d = TimeHistory::read(&dir.join("drive.drv")).unwrap();
    assert_eq!((d.data.len(), d.len(), d.dt), (6, n, DT));
    let y = linplant().simulate(&d.data);
    for (c, (a, b)) in yt.iter().zip(&y).enumerate() {
        let e: Vec<f64> = a.iter().zip(b).map(|(x, z)| x - z).collect();
        let err = rms_of(&e) / rms_of(a);
        let said = r["best"][c]["rms_error"].as_f64().unwrap();
        assert!(err < 0.01 && (err - said).abs() < 1e-4, "channel {c}: replayed {err} vs reported {said}");
    }
}

#[test]
fn unreachable_target_reaches_the_least_squares_optimum() {
    let dir = scratch("unreachable");
    let sys = Sys::linplant();
    let (frf, _, _) = identify(&dir, &sys, 60, 1e-3);
    let n = (300.0 / DT) as usize;
    let yt = band_noise(12, n, 0.5, 20.0, 1.0, 2.0, 4242);
    let lp = linplant();
    let opt = twr::optimum::ls_residual(&yt, DT, 6, |f| lp.frf(f)).unwrap();
    let target = dir.join("target.rsp");
    write_target(&target, &sys.inst(), yt, DT);
    let r = iterate(&dir, &sys, &frf, &target, 10, &["--tol", "0", "--reg", "tikhonov:1e-4", "--ramp", "2"]);
    eprintln!("worst RMS error per pass: {:?}", worst_series(&r));
    for (c, (m, o)) in r["best"].as_array().unwrap().iter().zip(&opt).enumerate() {
        let e = m["rms_error"].as_f64().unwrap();
        eprintln!("channel {c}: iterated {e:.4}, least-squares optimum {o:.4}");
        assert!((e / o - 1.0).abs() < 0.05, "channel {c}: {e} vs optimum {o}");
    }
}

#[test]
fn clearance_fixed_gain_diverges_backoff_converges() {
    let dir = scratch("clearance");
    // identified at 30 % of the operating level (0.3 mm vs 1 mm RMS): the classic mismatch
    let sys = Sys::clearance(2e-4);
    let (frf, _, _) = identify(&dir, &sys, 30, 3e-4);
    let n = (300.0 / DT) as usize;
    let target = dir.join("target.rsp");
    write_target(&target, &sys.inst(), clearance_simulate(2e-4, &band_noise(6, n, 0.5, 20.0, 1e-3, 2.0, 9)), DT);
    // the paper's laws: one gain, judged by the worst channel (per-channel gains keep the fixed-gain run from
    // diverging here: 0.388 → 0.071 in 12 passes, docs/twr.md)
    let common = ["--beta", "1.0", "--tol", "0", "--reg", "tikhonov:1e-4", "--ramp", "2", "--worst-channel"];
    let mut fixed_args = common.to_vec();
    fixed_args.push("--no-backoff");
    let fixed = worst_series(&iterate(&dir, &sys, &frf, &target, 12, &fixed_args));
    let backed_r = iterate(&dir, &sys, &frf, &target, 12, &common);
    let backed = worst_series(&backed_r);
    eprintln!("fixed β = 1: {fixed:.4?}\nback-off:    {backed:.4?}");
    let best_fixed = fixed.iter().cloned().fold(f64::INFINITY, f64::min);
    assert!(best_fixed > 0.05, "fixed β = 1 reached {best_fixed}: it should stall above 5 %");
    assert!(*fixed.last().unwrap() > 3.0 * best_fixed, "fixed β = 1 did not diverge: {fixed:?}");
    let best = backed.iter().cloned().fold(f64::INFINITY, f64::min);
    assert!(best < 0.01, "back-off reached only {best}");
    assert!(backed_r["passes"].as_array().unwrap().iter().any(|p| p["action"] == "Reverted"), "back-off never engaged");
}

fn fails_with(o: &Out, words: &[&str]) {
    assert_eq!(o.code, 2, "expected a clean failure (exit 2), got {}: {}", o.code, o.stderr);
    assert!(!o.stderr.contains("panicked"), "panic: {}", o.stderr);
    for w in words {
        assert!(o.stderr.contains(w), "error does not say '{w}': {}", o.stderr);
    }
}

#[test]
fn bad_inputs_give_clear_errors() {
    let dir = scratch("bad");
    let sys = Sys::linplant();
    // a quick FRF: 120 s of noise, 1024-sample frames
    let case = dir.join("case.toml");
    std::fs::write(
        &case,
        format!("[noise]\ndt = {DT}\nduration_s = 120\nrms_m = 1e-3\nf_lo = 0.3\nf_hi = 45\nedge_hz = 2\n"),
    )
    .unwrap();
    let noise = dir.join("noise.drv");
    json(&railrig(&["noise", "--case", s(&case), "--out", s(&noise), "--json"]));
    let frf = dir.join("h.frf");
    let mut a: Vec<String> = vec!["identify".into()];
    a.extend(sys.args());
    a.extend(["--noise", s(&noise), "--nfft", "1024", "--out", s(&frf), "--json"].map(String::from));
    json(&railrig(&a.iter().map(String::as_str).collect::<Vec<_>>()));
    let n = (60.0 / DT) as usize;
    let yt = linplant().simulate(&band_noise(6, n, 0.5, 20.0, 1e-3, 2.0, 5));
    let drive = dir.join("drive.drv");
    let run = |target: &Path, frf: &Path, extra: &[&str]| {
        let mut a: Vec<String> = vec!["iterate".into()];
        a.extend(sys.args());
        a.extend(
            ["--frf", s(frf), "--target", s(target), "--iterations", "2", "--out", s(&drive), "--json"]
                .map(String::from),
        );
        a.extend(extra.iter().map(|x| x.to_string()));
        railrig(&a.iter().map(String::as_str).collect::<Vec<_>>())
    };

    // a target with another channel count
    let t11 = dir.join("t11.rsp");
    write_target(&t11, "rr_linplant", yt[..11].to_vec(), DT);
    fails_with(&run(&t11, &frf, &[]), &["11 channels", "12 responses"]);

    // a target at another rate is resampled to the FRF's, and the report says so
    let t100 = dir.join("t100.rsp");
    let half: Vec<Vec<f64>> = yt.iter().map(|c| signals::preprocess::resample(c, c.len() / 2)).collect();
    write_target(&t100, "rr_linplant", half, 2.0 * DT);
    let r = json(&run(&t100, &frf, &[]));
    assert!(r["notes"].as_array().unwrap().iter().any(|n| n.as_str().unwrap().contains("resampled")), "{}", r["notes"]);
    assert_eq!(r["samples"].as_u64().unwrap() as usize, 2 * (n / 2));

    // a singular FRF (drives 1 and 2 act identically) with no regularisation
    let h = linplant();
    let sing = twr::Frf::from_fn(DT, 1024, 6, 12, |f| {
        let mut m = h.frf(f);
        for o in 0..12 {
            m[o * 6 + 1] = m[o * 6];
        }
        m
    });
    let sing_path = dir.join("singular.frf");
    twr::files::write_frf(&sing_path, &sing).unwrap();
    let t12 = dir.join("t12.rsp");
    write_target(&t12, "rr_linplant", yt.clone(), DT);
    fails_with(&run(&t12, &sing_path, &["--reg", "none"]), &["singular"]);

    // a first drive over the displacement limit is refused before it is played
    let lim = dir.join("limits.toml");
    std::fs::write(&lim, "[limits]\ndisp_m = 1e-6\n").unwrap();
    fails_with(&run(&t12, &frf, &["--case", s(&lim)]), &["limit", "lower α"]);

    // measured files: different rates, NaN responses
    let resp = dir.join("resp.rsp");
    let nd = TimeHistory::read(&noise).unwrap();
    let y = linplant().simulate(&nd.data);
    write_target(&resp, "m", y.clone(), DT);
    let mfrf = dir.join("m.frf");
    let m = json(&railrig(&[
        "identify",
        "--drive",
        s(&noise),
        "--response",
        s(&resp),
        "--nfft",
        "1024",
        "--out",
        s(&mfrf),
        "--json",
    ]));
    assert_eq!(m["skipped"], 0);
    // the measured-file FRF is the system run's FRF (same records)
    let (fa, fb) = (twr::files::read_frf(&mfrf).unwrap(), twr::files::read_frf(&frf).unwrap());
    let d = fa.h.iter().zip(&fb.h).map(|(a, b)| (a - b).norm()).fold(0.0, f64::max);
    let scale = fb.h.iter().map(|z| z.norm()).fold(0.0, f64::max);
    assert!(d < 1e-5 * scale, "measured-file FRF vs system FRF: {d:e}");
    let resp50 = dir.join("resp50.rsp");
    write_target(&resp50, "m", y.iter().map(|c| signals::preprocess::resample(c, c.len() / 2)).collect(), 2.0 * DT);
    fails_with(
        &railrig(&["identify", "--drive", s(&noise), "--response", s(&resp50), "--nfft", "1024", "--out", s(&mfrf)]),
        &["sampled at"],
    );
    let mut ynan = y.clone();
    for v in &mut ynan[3][1000..1100] {
        *v = f64::NAN;
    }
    write_target(&resp, "m", ynan, DT);
    let m = json(&railrig(&[
        "identify",
        "--drive",
        s(&noise),
        "--response",
        s(&resp),
        "--nfft",
        "1024",
        "--out",
        s(&mfrf),
        "--json",
    ]));
    assert!(m["skipped"].as_u64().unwrap() >= 1, "NaN frames not skipped: {m}");
    write_target(&resp, "m", y.iter().map(|c| vec![f64::NAN; c.len()]).collect(), DT);
    fails_with(
        &railrig(&["identify", "--drive", s(&noise), "--response", s(&resp), "--nfft", "1024", "--out", s(&mfrf)]),
        &["NaN"],
    );
}

#[test]
fn nan_response_of_a_system_is_a_clear_error() {
    let dir = scratch("nan");
    // rr_gain (y = k·u): identify H = 1 with one drive, then iterate with k = NaN
    let case = dir.join("case.toml");
    std::fs::write(
        &case,
        format!("[noise]\ndt = {DT}\nduration_s = 60\nrms_m = [1e-3]\nf_lo = 0.3\nf_hi = 45\nedge_hz = 2\n"),
    )
    .unwrap();
    let noise = dir.join("noise.drv");
    json(&railrig(&["noise", "--case", s(&case), "--out", s(&noise), "--json"]));
    let frf = dir.join("g.frf");
    let g = s(&fmus().gain);
    json(&railrig(&["identify", g, "--noise", s(&noise), "--nfft", "512", "--out", s(&frf), "--json"]));
    let f = twr::files::read_frf(&frf).unwrap();
    for k in (0..f.n_lines()).filter(|&k| (1.0..40.0).contains(&f.freq(k))) {
        assert!((f.at(k, 0, 0) - C64::new(1.0, 0.0)).norm() < 1e-9, "gain FRF at {} Hz: {}", f.freq(k), f.at(k, 0, 0));
    }
    let target = dir.join("t.rsp");
    let u = band_noise(1, (20.0 / DT) as usize, 0.5, 20.0, 1e-3, 1.0, 3);
    TimeHistory::new(DT, vec![ChannelInfo::new("rr_gain.y", "")], u).unwrap().write(&target).unwrap();
    let out = dir.join("d.drv");
    fails_with(
        &railrig(&[
            "iterate",
            g,
            "--set",
            "rr_gain.k=NaN",
            "--frf",
            s(&frf),
            "--target",
            s(&target),
            "--iterations",
            "3",
            "--out",
            s(&out),
        ]),
        &["NaN"],
    );
    assert!(!out.exists(), "no drive may be written when no pass succeeded");
    // with k = 1 the same target is replicated (band edges and ramps aside)
    let r = json(&railrig(&[
        "iterate",
        g,
        "--frf",
        s(&frf),
        "--target",
        s(&target),
        "--iterations",
        "3",
        "--alpha",
        "1",
        "--out",
        s(&out),
        "--json",
    ]));
    assert!(r["best_worst_rms_error"].as_f64().unwrap() < 0.05, "{}", r["best_worst_rms_error"]);
    assert!(out.exists());
}

/// The leakage-free LPM estimator (window scaled to the record) through the CLI, noise-free, by the same
/// criterion as H1. On this 2478 s record it resolves 99.9 % of the coherent elements, all within 2 %; the
/// 138 it cannot resolve are all weaker than ¼ of their row (anti-resonances), and 44 of them are over 2 %
/// where their predicted errors expect 45 (measured 14:52). On the 8274 s record of fmus/twr/tests/frf.rs
/// it meets the criterion as written (no element over 2 %).
#[test]
fn identify_lpm_meets_two_percent_per_element() {
    let dir = scratch("identify-lpm");
    let (_, noise_path, _) = identify(&dir, &Sys::linplant(), 60, 1e-3);
    let p = linplant();
    let lpm_path = dir.join("lpm.frf");
    let nfft = NFFT.to_string();
    json(&railrig(&[
        "identify",
        s(&fmus().linplant),
        "--noise",
        s(&noise_path),
        "--nfft",
        &nfft,
        "--estimator",
        "lpm",
        "--out",
        s(&lpm_path),
        "--json",
    ]));
    let l = twr::files::read_frf(&lpm_path).unwrap();
    let a = twr::accuracy::compare(&l, |f| p.frf(f), 0.5, 40.0, 0.95, 0.02, 0.01);
    eprintln!("LPM through the CLI vs analytic: {}", a.summary());
    assert!(a.n > 6 * 12 * 1000, "too few coherent lines: {}", a.n);
    assert!(
        a.over as f64 <= a.expected_over + 4.0 * a.expected_over.sqrt(),
        "LPM: {} elements over 2 %, {:.0} expected",
        a.over,
        a.expected_over
    );
    let v = a.verdict();
    assert!(v.is_empty(), "LPM through the CLI: {}", v.join("; "));
}

/// One offline step (`railrig iterate --frf --target --drive --response`, no system) is the library's update:
/// the drive a physical rig played first (U₁ = α·H⁺·Y_t) and its measured response in, the next drive
/// `U₁ + β·ramp·H⁺·(Y_t − Y₁)` and the per-channel errors of Y₁ out — equal to `twr::Iteration` on the same
/// files (CSV, exact), and the next drive played on the plant is closer to the target.
#[test]
fn offline_step_is_the_library_update() {
    use twr::inverse::{invert, InverseSettings, Regularisation};
    let dir = scratch("offline");
    let (frf_path, _, _) = identify(&dir, &Sys::linplant(), 30, 1e-3);
    let n = (60.0 / DT) as usize;
    let lp = linplant();
    let target = dir.join("target.csv");
    write_target(&target, "rr_linplant", lp.simulate(&band_noise(6, n, 0.5, 20.0, 1e-3, 2.0, 31)), DT);
    let t = TimeHistory::read(&target).unwrap();
    let frf = twr::files::read_frf(&frf_path).unwrap();
    let inv = invert(
        &frf,
        &InverseSettings {
            reg: Regularisation::Tikhonov { eps: 1e-4 },
            f_lo: 0.5,
            f_hi: 30.0,
            taper_hz: 0.5,
            weights: vec![],
        },
    )
    .unwrap();
    let limits = twr::DriveLimits { disp: vec![0.075; 6], vel: vec![0.4; 6], force: vec![] };
    // the CLI's defaults: control band 0.5–30 Hz for the inverse and the errors, per-channel gains
    let st = twr::IterSettings {
        alpha: 0.7,
        beta: 0.8,
        passes: 2,
        tol: 0.0,
        ramp_s: 2.0,
        limits: Some(limits),
        per_channel: true,
        ..Default::default()
    };
    // the "rig": pass 1 played on the plant, recorded to files
    let mut it = twr::Iteration::new(&inv, &t, st).unwrap();
    let d1 = it.drive().to_vec();
    let names: Vec<ChannelInfo> = frf.in_names.iter().map(|c| ChannelInfo::new(c.clone(), "m")).collect();
    let drive = dir.join("d1.csv");
    TimeHistory::new(DT, names, d1.clone()).unwrap().write(&drive).unwrap();
    let response = dir.join("r1.csv");
    write_target(&response, "rr_linplant", lp.simulate(&d1), DT);
    let r1 = TimeHistory::read(&response).unwrap();
    it.record(&r1.data).unwrap();
    let lib_next = it.drive().to_vec();
    let lib_err: Vec<f64> = it.history[0].metrics.as_ref().unwrap().iter().map(|m| m.rms_error).collect();

    let out = dir.join("d2.csv");
    let lim = dir.join("limits.toml");
    std::fs::write(&lim, "[limits]\ndisp_m = 0.075\nvel_m_s = 0.4\n").unwrap();
    let r = json(&railrig(&[
        "iterate",
        "--frf",
        s(&frf_path),
        "--target",
        s(&target),
        "--drive",
        s(&drive),
        "--response",
        s(&response),
        "--out",
        s(&out),
        "--beta",
        "0.8",
        "--reg",
        "tikhonov:1e-4",
        "--ramp",
        "2",
        "--case",
        s(&lim),
        "--json",
    ]));
    assert_eq!(r["mode"], "offline step");
    let cli_err: Vec<f64> =
        r["channels"].as_array().unwrap().iter().map(|c| c["rms_error"].as_f64().unwrap()).collect();
    for (c, (a, b)) in cli_err.iter().zip(&lib_err).enumerate() {
        assert!((a - b).abs() <= 1e-12 * b, "channel {c}: CLI error {a} vs library {b}");
    }
    let d2 = TimeHistory::read(&out).unwrap();
    assert_eq!((d2.data.len(), d2.len()), (6, n));
    let peak = lib_next.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    let diff = d2.data.iter().flatten().zip(lib_next.iter().flatten()).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    eprintln!(
        "offline step: next drive vs library max |Δ| / peak = {:.2e}; errors of the measured pass {cli_err:.4?}",
        diff / peak
    );
    assert!(diff <= 1e-12 * peak, "next drive differs from the library's by {diff:e} (peak {peak:e})");
    // the step helps: pass 2 played on the plant
    let y2 = lp.simulate(&d2.data);
    let worst2 = t
        .data
        .iter()
        .zip(&y2)
        .map(|(a, b)| rms_of(&a.iter().zip(b).map(|(x, z)| x - z).collect::<Vec<_>>()) / rms_of(a))
        .fold(0.0, f64::max);
    let worst1 = cli_err.iter().cloned().fold(0.0, f64::max);
    eprintln!("worst RMS error: measured pass {worst1:.4}, after the offline step {worst2:.4}");
    assert!(worst2 < 0.25 * worst1, "the offline step did not improve: {worst1} → {worst2}");

    // bad inputs: a response of another length, a drive at another rate, no system and no files
    let short = dir.join("short.csv");
    write_target(&short, "rr_linplant", r1.data.iter().map(|c| c[..n - 10].to_vec()).collect(), DT);
    fails_with(
        &railrig(&[
            "iterate",
            "--frf",
            s(&frf_path),
            "--target",
            s(&target),
            "--drive",
            s(&drive),
            "--response",
            s(&short),
            "--out",
            s(&out),
        ]),
        &["samples"],
    );
    let slow = dir.join("slow.csv");
    TimeHistory::new(2.0 * DT, (1..=6).map(|j| ChannelInfo::new(format!("u{j}"), "m")).collect(), d1.clone())
        .unwrap()
        .write(&slow)
        .unwrap();
    fails_with(
        &railrig(&[
            "iterate",
            "--frf",
            s(&frf_path),
            "--target",
            s(&target),
            "--drive",
            s(&slow),
            "--response",
            s(&response),
            "--out",
            s(&out),
        ]),
        &["sampled at"],
    );
    fails_with(&railrig(&["iterate", "--frf", s(&frf_path), "--target", s(&target), "--out", s(&out)]), &["SYSTEM"]);
}

/// `--model-update` (the FRF updated from every pass's own drive and response) on the clearance plant identified
/// at 30 % of its operating level: the history manifest records the update, and the best pass is below a
/// quarter of the same run's on the fixed FRF (measured: worst error per pass 38.8 10.8 3.9 2.0 1.3 % against
/// 38.8 22.0 16.1 12.5 10.4 %).
#[test]
fn model_update_learns_the_operating_level() {
    let dir = scratch("model_update");
    let sys = Sys::clearance(2e-4);
    let (frf, _, _) = identify(&dir, &sys, 30, 3e-4);
    let n = (300.0 / DT) as usize;
    let target = dir.join("target.rsp");
    write_target(&target, &sys.inst(), clearance_simulate(2e-4, &band_noise(6, n, 0.5, 20.0, 1e-3, 2.0, 9)), DT);
    let common = ["--tol", "0", "--reg", "tikhonov:1e-4", "--ramp", "2"];
    let fixed = worst_series(&iterate(&dir, &sys, &frf, &target, 5, &common));
    let hist = dir.join("history");
    let _ = std::fs::remove_dir_all(&hist);
    let mut args = common.to_vec();
    args.extend(["--model-update", "--history", s(&hist)]);
    let updated = worst_series(&iterate(&dir, &sys, &frf, &target, 5, &args));
    eprintln!("fixed FRF:    {fixed:.4?}\nmodel update: {updated:.4?}");
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(hist.join("manifest.json")).unwrap()).unwrap();
    assert!(manifest["model_update"].is_object(), "{}", manifest["model_update"]);
    let best = |v: &[f64]| v.iter().cloned().fold(f64::INFINITY, f64::min);
    assert!(best(&updated) < 0.25 * best(&fixed), "model update {updated:?} vs fixed FRF {fixed:?}");
    // offline it has nothing to learn from
    fails_with(
        &railrig(&[
            "iterate",
            "--frf",
            s(&frf),
            "--target",
            s(&target),
            "--out",
            s(&dir.join("x.drv")),
            "--model-update",
        ]),
        &["--model-update", "SYSTEM"],
    );
}

#[test]
fn coupler_needs_a_system_and_a_target_channel_in_newtons() {
    let dir = scratch("coupler_refused");
    let sys = Sys::linplant();
    let (frf, _, _) = identify(&dir, &sys, 30, 1e-3);
    let n = (20.0 / DT) as usize;
    let target = dir.join("target.rsp");
    write_target(&target, &sys.inst(), linplant().simulate(&band_noise(6, n, 0.5, 20.0, 1e-3, 2.0, 3)), DT);
    let out = dir.join("x.drv");
    let offline = ["iterate", "--frf", s(&frf), "--target", s(&target), "--out", s(&out), "--coupler", "FC"];
    fails_with(&railrig(&offline), &["--coupler", "SYSTEM"]);
    let mut args: Vec<String> = vec!["iterate".into()];
    args.extend(sys.args());
    for a in ["--frf", s(&frf), "--target", s(&target), "--out", s(&out), "--coupler", "FC"] {
        args.push(a.to_string());
    }
    fails_with(&railrig(&args.iter().map(String::as_str).collect::<Vec<_>>()), &["--coupler FC", "no such channel"]);
    assert!(!out.exists(), "a refused run wrote {}", out.display());
}

#[test]
fn band_edges_split_the_update_without_changing_it_while_no_band_backs_off() {
    // the bands' weights sum to 1 at every frequency: with every band gain at 1 the split update is the whole
    // one, so on a linear plant the passes are the same to rounding; the history records the bands
    let dir = scratch("band_edges");
    let sys = Sys::linplant();
    let (frf, _, _) = identify(&dir, &sys, 60, 1e-3);
    let n = (120.0 / DT) as usize;
    let target = dir.join("target.rsp");
    write_target(&target, &sys.inst(), linplant().simulate(&band_noise(6, n, 0.5, 20.0, 1e-3, 2.0, 5)), DT);
    let common = ["--tol", "0", "--reg", "tikhonov:1e-4", "--ramp", "2"];
    let whole = worst_series(&iterate(&dir, &sys, &frf, &target, 3, &common));
    let hist = dir.join("history");
    let _ = std::fs::remove_dir_all(&hist);
    let mut args = common.to_vec();
    args.extend(["--band-edges", "2,10", "--history", s(&hist)]);
    let split = worst_series(&iterate(&dir, &sys, &frf, &target, 3, &args));
    eprintln!("worst RMS error per pass: one band {whole:?}, three {split:?}");
    assert_eq!(whole.len(), split.len());
    assert!(whole.windows(2).all(|w| w[1] < w[0]), "every pass improves: {whole:?}");
    for (a, b) in whole.iter().zip(&split) {
        assert!((a - b).abs() <= 1e-9 * a, "one band {a} vs three {b}");
    }
    let m = railrig::twr::history::read_manifest(&hist).unwrap();
    assert_eq!(m.band_gains.map(|b| b.edges_hz), Some(vec![2.0, 10.0]));
    // edges that do not ascend are refused before anything is played
    let mut bad: Vec<String> = vec!["iterate".into()];
    bad.extend(sys.args());
    for a in ["--frf", s(&frf), "--target", s(&target), "--out", s(&dir.join("x.drv")), "--band-edges", "10,2"] {
        bad.push(a.to_string());
    }
    fails_with(&railrig(&bad.iter().map(String::as_str).collect::<Vec<_>>()), &["band gains", "edges"]);
}

/// `railrig` with its extraction folders in `tmp` (so the test sees what a run leaves), stdout and stderr
/// captured.
fn spawn_railrig(tmp: &Path, args: &[String]) -> std::process::Child {
    Command::new(env!("CARGO_BIN_EXE_railrig"))
        .args(args)
        .env("TMPDIR", tmp)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("run railrig")
}

/// Waits at most `secs` for the child to end; its output (the child is killed first if it has not ended).
fn ended_within(mut c: std::process::Child, secs: u64) -> std::process::Output {
    let t0 = std::time::Instant::now();
    while c.try_wait().unwrap().is_none() && t0.elapsed().as_secs() < secs {
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    let ended = c.try_wait().unwrap().is_some();
    if !ended {
        let _ = c.kill();
    }
    let o = c.wait_with_output().unwrap();
    assert!(ended, "still running after {secs} s: {}", String::from_utf8_lossy(&o.stderr));
    o
}

/// Every file and folder under `dir`, relative.
fn tree(dir: &Path) -> Vec<String> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            out.push(p.strip_prefix(dir).unwrap().display().to_string());
            if p.is_dir() {
                stack.push(p);
            }
        }
    }
    out.sort();
    out
}

fn sigterm(c: &std::process::Child) {
    // SAFETY: kill(2) on the child's pid, which stays ours until the child is waited for
    assert_eq!(unsafe { libc::kill(c.id() as i32, libc::SIGTERM) }, 0);
}

/// SIGTERM during `identify` (as soon as it has unpacked the FMU, so either before its run starts or while it
/// plays) and during `iterate --history` (once a pass is recorded): each ends with 128 + 15 and leaves no
/// temporary folder and no half-written file; the killed iteration's history keeps its finished passes, and
/// the same command run again continues it to the drive and report of an uninterrupted run.
#[test]
fn sigterm_keeps_finished_passes_and_the_same_command_continues_the_history() {
    let dir = scratch("sigterm");
    let tmp = dir.join("tmp");
    std::fs::create_dir_all(&tmp).unwrap();
    let sys = Sys::linplant();
    let case = dir.join("case.toml");
    std::fs::write(&case, format!("[noise]\ndt = {DT}\nduration_s = 600\nrms_m = 1e-3\nf_lo = 0.3\nf_hi = 45\n"))
        .unwrap();
    let noise = dir.join("noise.drv");
    json(&railrig(&["noise", "--case", s(&case), "--out", s(&noise), "--json"]));
    let frf = dir.join("id.frf");
    let mut id: Vec<String> = vec!["identify".into()];
    id.extend(sys.args());
    id.extend(["--noise", s(&noise), "--nfft", "1024", "--out", s(&frf), "--json"].map(String::from));

    let child = spawn_railrig(&tmp, &id);
    let t0 = std::time::Instant::now();
    while tree(&tmp).is_empty() && t0.elapsed().as_secs() < 60 {
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    sigterm(&child);
    let o = ended_within(child, 60);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(128 + 15), "{stderr}");
    assert!(stderr.contains("SIGTERM"), "{stderr}");
    assert!(!frf.exists(), "a killed identification wrote its FRF");
    assert_eq!(tree(&tmp), Vec::<String>::new(), "temporary folders left behind");
    assert!(!tree(&dir).iter().any(|n| n.contains("railrig-tmp")), "{:?}", tree(&dir));
    json(&railrig(&id.iter().map(String::as_str).collect::<Vec<_>>()));

    // a 400 s target: each pass takes a while, so the kill lands after pass 1 and before the run ends
    let yt = linplant().simulate(&band_noise(6, (400.0 / DT) as usize, 0.5, 20.0, 1e-3, 2.0, 5));
    let target = dir.join("target.rsp");
    write_target(&target, "rr_linplant", yt, DT);
    let iterate = |history: &Path, out: &Path| -> Vec<String> {
        let mut a: Vec<String> = vec!["iterate".into()];
        a.extend(sys.args());
        a.extend(
            ["--frf", s(&frf), "--target", s(&target), "--iterations", "4", "--history", s(history), "--out", s(out)]
                .map(String::from),
        );
        a.push("--json".into());
        a
    };
    let (killed, whole) = (dir.join("killed"), dir.join("whole"));
    let (killed_drive, whole_drive) = (dir.join("killed.drv"), dir.join("whole.drv"));
    let passes_in = |h: &Path| -> usize {
        std::fs::read(h.join("manifest.json"))
            .ok()
            .and_then(|b| serde_json::from_slice::<serde_json::Value>(&b).ok())
            .map_or(0, |m| m["passes"].as_array().map_or(0, Vec::len))
    };
    let child = spawn_railrig(&tmp, &iterate(&killed, &killed_drive));
    let t0 = std::time::Instant::now();
    while passes_in(&killed) == 0 && t0.elapsed().as_secs() < 300 {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    sigterm(&child);
    let o = ended_within(child, 60);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(128 + 15), "{stderr}");
    let kept = passes_in(&killed);
    assert!((1..4).contains(&kept), "{kept} passes recorded before SIGTERM: {stderr}");
    assert!(!killed_drive.exists(), "a killed iteration wrote its result drive");
    assert_eq!(tree(&tmp), Vec::<String>::new(), "temporary folders left behind");
    assert!(!tree(&dir).iter().any(|n| n.contains("railrig-tmp")), "{:?}", tree(&dir));
    let m: serde_json::Value = serde_json::from_slice(&std::fs::read(killed.join("manifest.json")).unwrap()).unwrap();
    assert!(m["stop"].is_null(), "{}", m["stop"]);

    // another run's settings are refused on that history; the same command continues it
    let mut other = iterate(&killed, &killed_drive);
    other.extend(["--beta".into(), "0.5".into()]);
    fails_with(&railrig(&other.iter().map(String::as_str).collect::<Vec<_>>()), &["another run", "settings"]);
    let resumed = json(&railrig(&iterate(&killed, &killed_drive).iter().map(String::as_str).collect::<Vec<_>>()));
    let uninterrupted = json(&railrig(&iterate(&whole, &whole_drive).iter().map(String::as_str).collect::<Vec<_>>()));
    assert_eq!(std::fs::read(&killed_drive).unwrap(), std::fs::read(&whole_drive).unwrap(), "result drives differ");
    for key in ["passes", "best_pass", "stop", "notes"] {
        assert_eq!(resumed[key], uninterrupted[key], "{key}");
    }
    assert_eq!(passes_in(&killed), passes_in(&whole));
    assert_eq!(tree(&tmp), Vec::<String>::new());
}
