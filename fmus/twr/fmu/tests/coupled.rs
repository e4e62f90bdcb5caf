//! rr_twr coupled in-process with rr_linplant (both through fmi_export::Instance, Jacobi exchange):
//! a complete run, the FMU state (save mid-pass, finish, restore, finish again: identical), and bad
//! inputs that must end in fmi2Error with a message, never a panic.
use fmi_export::{Call, Instance, Resources, Status};
use linplant::{LinPlant, Params, Plant};
use rand::{rngs::StdRng, SeedableRng};
use rand_distr::{Distribution, Normal};
use rr_twr::config::vr;
use rr_twr::TwrFmu;
use signals::{ChannelInfo, TimeHistory};
use std::sync::{Arc, Mutex};

const H: f64 = 0.02;

fn params() -> Params {
    Params { seed: 11, n_modes: 4, f1: 3.0, f2: 20.0, zeta: 0.08 }
}

/// A reachable 40 s target (the plant's response to a ramped random drive) with n_y responses.
fn target(dir: &std::path::Path, n_y: usize, name: &str) -> std::path::PathBuf {
    let p = Plant::new(params(), H).unwrap();
    let n = 2000;
    let mut rng = StdRng::seed_from_u64(5);
    let nd = Normal::new(0.0, 1e-3).unwrap();
    let mut bp = signals::preprocess::BandPass::new(n, H, 0.5, 12.0, 0.5);
    let u: Vec<Vec<f64>> = (0..6)
        .map(|_| {
            let mut x: Vec<f64> = (0..n).map(|_| nd.sample(&mut rng)).collect();
            bp.apply(&mut x);
            x.iter()
                .enumerate()
                .map(|(k, v)| v * (std::f64::consts::PI * k as f64 / (n - 1) as f64).sin().powi(2))
                .collect()
        })
        .collect();
    let mut y = p.simulate(&u);
    while y.len() < n_y {
        y.push(y[0].clone());
    }
    y.truncate(n_y);
    let ch = (0..n_y).map(|i| ChannelInfo::new(format!("y{}", i + 1), "m/s^2")).collect();
    let path = dir.join(name);
    TimeHistory::new(H, ch, y).unwrap().write(&path).unwrap();
    path
}

type Log = Arc<Mutex<Vec<String>>>;

fn twr_instance(target: &std::path::Path, log: &Log) -> Instance<TwrFmu> {
    let l = log.clone();
    let sink: fmi_export::log::LogSink = Box::new(move |_s, cat, msg| l.lock().unwrap().push(format!("{cat}: {msg}")));
    let mut t = Instance::<TwrFmu>::new("twr", None, Resources::none(), Some(sink), true).unwrap();
    assert_eq!(t.set_debug_logging(true, &["logTwr", "logStatusError"]), Status::Ok);
    assert_eq!(t.setup_experiment(None, 0.0, None), Status::Ok);
    assert_eq!(t.set_string(&[vr::TARGET], &[target.to_str().unwrap()]), Status::Ok);
    for (r, v) in [
        (vr::SETTLE, 3.0),
        (vr::NOISE_DURATION, 310.0),
        (vr::NOISE_F_HI, 20.0),
        (vr::FRF_ZETA, 0.08),
        (vr::FRF_F_MIN, 3.0),
        (vr::INV_F_HI, 18.0),
        (vr::INV_EPS, 1e-4),
        (vr::ITER_BETA, 1.0),
        (vr::ITER_TOL, 0.0),
    ] {
        assert_eq!(t.set_real(&[r], &[v]), Status::Ok);
    }
    assert_eq!(t.set_integer(&[vr::ITER_PASSES], &[3]), Status::Ok);
    t
}

fn plant_instance() -> Instance<LinPlant> {
    let mut p = Instance::<LinPlant>::new("plant", None, Resources::none(), None, false).unwrap();
    let pp = params();
    assert_eq!(p.setup_experiment(None, 0.0, None), Status::Ok);
    assert_eq!(
        p.set_integer(&[linplant::vr::SEED, linplant::vr::N_MODES], &[pp.seed as i32, pp.n_modes as i32]),
        Status::Ok
    );
    assert_eq!(
        p.set_real(&[linplant::vr::F1, linplant::vr::F2, linplant::vr::ZETA], &[pp.f1, pp.f2, pp.zeta]),
        Status::Ok
    );
    p
}

fn init(t: &mut Instance<TwrFmu>, p: &mut Instance<LinPlant>) -> Status {
    assert_eq!(p.enter_initialization_mode(), Status::Ok);
    assert_eq!(p.exit_initialization_mode(), Status::Ok);
    assert_eq!(t.enter_initialization_mode(), Status::Ok);
    t.exit_initialization_mode()
}

/// Jacobi steps k0..k1; returns the drives u1..u6 at every communication point and the last status.
fn run(
    t: &mut Instance<TwrFmu>,
    p: &mut Instance<LinPlant>,
    k0: usize,
    k1: usize,
    n_y: usize,
) -> (Vec<[f64; 7]>, Status) {
    let uv: Vec<u32> = (0..7).map(|j| vr::U1 + j).collect();
    let pu: Vec<u32> = (0..6).map(|j| linplant::vr::U1 + j).collect();
    let py: Vec<u32> = (0..12).map(|i| linplant::vr::Y1 + i).collect();
    let ty: Vec<u32> = (0..n_y as u32).map(|i| vr::Y1 + i).collect();
    let mut rec = Vec::new();
    for k in k0..k1 {
        let tk = k as f64 * H;
        let mut u = [0.0; 7];
        let mut y = [0.0; 12];
        t.get_real(&uv, &mut u);
        p.get_real(&py, &mut y);
        rec.push(u);
        p.set_real(&pu, &u[..6]);
        let yy: Vec<f64> = (0..n_y).map(|i| y[i % 12]).collect();
        t.set_real(&ty, &yy);
        assert_eq!(p.do_step(tk, H, true), Status::Ok);
        let s = t.do_step(tk, H, true);
        if s != Status::Ok {
            return (rec, s);
        }
    }
    (rec, Status::Ok)
}

fn errors(t: &mut Instance<TwrFmu>) -> (Vec<f64>, [i32; 2]) {
    let vrs: Vec<u32> = std::iter::once(vr::ERR_MAX).chain((0..16).map(|i| vr::ERR1 + i)).chain([vr::BETA]).collect();
    let mut e = vec![0.0; vrs.len()];
    assert_eq!(t.get_real(&vrs, &mut e), Status::Ok);
    let mut pi = [0; 2];
    assert_eq!(t.get_integer(&[vr::PHASE, vr::ITERATION], &mut pi), Status::Ok);
    (e, pi)
}

// Timeline of this set-up: 15 500 noise samples + 150 settle, then passes of 2000 + 150.
const S1: usize = 15_500 + 150;
const PASS: usize = 2000 + 150;

#[test]
fn a_run_identifies_iterates_and_its_state_restores_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let tp = target(dir.path(), 12, "t.csv");
    let log: Log = Default::default();
    let (mut t, mut p) = (twr_instance(&tp, &log), plant_instance());
    assert_eq!(init(&mut t, &mut p), Status::Ok);
    let mid = S1 + PASS + 700; // inside pass 2
    let (_, s) = run(&mut t, &mut p, 0, mid, 12);
    assert_eq!(s, Status::Ok, "{:?}", log.lock().unwrap());
    assert_eq!(errors(&mut t).1, [2, 2]);
    let (ts, ps) = (t.save_state(Call::GetFmuState).unwrap(), p.save_state(Call::GetFmuState).unwrap());
    let end = S1 + 3 * PASS + 10;
    let (u_a, s) = run(&mut t, &mut p, mid, end, 12);
    assert_eq!(s, Status::Ok);
    let (e_a, pi) = errors(&mut t);
    assert_eq!(pi, [3, 3], "done after 3 passes");
    let l = log.lock().unwrap().clone();
    eprintln!("{}", l.join("\n"));
    assert!(
        l.iter().any(|m| m.contains("FRF identified"))
            && l.iter().filter(|m| m.contains("worst RMS error")).count() >= 3
    );
    // Errors per response: below 2 % after three passes on this reachable target; unused ports 0.
    assert!(e_a[0] > 0.0 && e_a[0] < 0.02, "err_max {}", e_a[0]);
    assert!(e_a[1..13].iter().all(|e| *e > 0.0 && *e <= e_a[0]) && e_a[13..17].iter().all(|e| *e == 0.0), "{e_a:?}");
    // Restore (also through the serialized bytes) and finish again: the same drives and errors, bit for bit.
    assert_eq!(t.restore_state(&ts), Status::Ok);
    assert_eq!(p.restore_state(&ps), Status::Ok);
    let (u_b, s) = run(&mut t, &mut p, mid, end, 12);
    assert_eq!(s, Status::Ok);
    assert_eq!(u_a, u_b);
    assert_eq!(errors(&mut t).0, e_a);
    // Into a fresh instance pair.
    let (mut t2, mut p2) = (twr_instance(&tp, &log), plant_instance());
    assert_eq!(t2.restore_state(&ts), Status::Ok);
    assert_eq!(p2.restore_state(&ps), Status::Ok);
    let (u_c, _) = run(&mut t2, &mut p2, mid, end, 12);
    assert_eq!(u_a, u_c);
    assert_eq!(errors(&mut t2).0, e_a);
}

#[test]
fn bad_targets_are_errors_with_a_message() {
    let dir = tempfile::tempdir().unwrap();
    let log: Log = Default::default();
    // Missing file, empty parameter, 17 response channels: fmi2ExitInitializationMode fails, says why.
    let cases: [(std::path::PathBuf, &str); 3] = [
        (dir.path().join("missing.csv"), "target"),
        (std::path::PathBuf::new(), "'target' is empty"),
        (target(dir.path(), 17, "t17.csv"), "17 response channels"),
    ];
    for (path, want) in cases {
        let (mut t, mut p) = (twr_instance(&path, &log), plant_instance());
        assert_eq!(init(&mut t, &mut p), Status::Error);
        let l = log.lock().unwrap();
        assert!(l.last().is_some_and(|m| m.contains(want)), "{want}: {:?}", l.last());
    }
    // A noise record shorter than one Welch frame: the first step fails with the reason.
    let tp = target(dir.path(), 12, "t.csv");
    let (mut t, mut p) = (twr_instance(&tp, &log), plant_instance());
    assert_eq!(t.set_real(&[vr::NOISE_DURATION], &[2.0]), Status::Ok);
    assert_eq!(init(&mut t, &mut p), Status::Ok);
    let (_, s) = run(&mut t, &mut p, 0, 1, 12);
    assert_eq!(s, Status::Error);
    assert!(log.lock().unwrap().iter().any(|m| m.contains("less than one Welch frame")));
}

#[test]
fn a_nan_response_is_refused_at_the_boundary() {
    let dir = tempfile::tempdir().unwrap();
    let tp = target(dir.path(), 12, "t.csv");
    let log: Log = Default::default();
    let (mut t, mut p) = (twr_instance(&tp, &log), plant_instance());
    assert_eq!(init(&mut t, &mut p), Status::Ok);
    let (_, s) = run(&mut t, &mut p, 0, S1 + PASS + 500, 12);
    assert_eq!(s, Status::Ok);
    // A NaN response in pass 2 never reaches the model: fmi2SetReal refuses it (fmi2Error, logged); the
    // library's own NaN handling (a rejected, reverted pass) is tested in fmus/twr/tests/bad_inputs.rs.
    assert_eq!(t.set_real(&[vr::Y1 + 4], &[f64::NAN]), Status::Error);
    let l = log.lock().unwrap();
    assert!(l.last().is_some_and(|m| m.to_lowercase().contains("nan") || m.contains("finite")), "{:?}", l.last());
}

/// Force limits (`limit.force_channels`, Table 1 split vertical/lateral) are predicted from the FRF before a
/// drive is played: response y3 stands for drive 1's actuator force, its limit 0.8 of the target's peak.
/// U₁ (α = 0.7) is predicted at ≈ 0.7 of it and plays; the full update of pass 2 would reach ≈ 1, so it is
/// backed off before it is played (β 1 → 0.5 → 0.25), `alarm` rises to bit 4 with one fmi2Warning, and
/// the measured force stays under the limit in every pass. An unknown channel name fails initialisation.
#[test]
fn force_limits_back_off_a_drive_before_it_is_played_and_raise_the_alarm() {
    let dir = tempfile::tempdir().unwrap();
    let tp = target(dir.path(), 12, "t.csv");
    let th = TimeHistory::read(&tp).unwrap();
    let peak = th.data[2].iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let limit = 0.8 * peak;
    let log: Log = Default::default();
    let (mut t, mut p) = (twr_instance(&tp, &log), plant_instance());
    assert_eq!(t.set_debug_logging(true, &["logTwr", "logStatusError", "logStatusWarning"]), Status::Ok);
    assert_eq!(t.set_string(&[vr::LIMIT_FORCE_CHANNELS], &["y3"]), Status::Ok);
    assert_eq!(t.set_real(&[vr::LIMIT_FORCE_VERTICAL], &[limit]), Status::Ok);
    assert_eq!(init(&mut t, &mut p), Status::Ok);
    let uv: Vec<u32> = (0..6).map(|j| vr::U1 + j).collect();
    let pu: Vec<u32> = (0..6).map(|j| linplant::vr::U1 + j).collect();
    let py: Vec<u32> = (0..12).map(|i| linplant::vr::Y1 + i).collect();
    let ty: Vec<u32> = (0..12).map(|i| vr::Y1 + i).collect();
    let (mut warnings, mut y3_passes) = (0, 0.0f64);
    for k in 0..S1 + 3 * PASS + 10 {
        let (mut u, mut y, mut ph) = ([0.0; 6], [0.0; 12], [0; 1]);
        t.get_real(&uv, &mut u);
        p.get_real(&py, &mut y);
        t.get_integer(&[vr::PHASE], &mut ph);
        if ph[0] == 2 {
            y3_passes = y3_passes.max(y[2].abs());
        }
        p.set_real(&pu, &u);
        t.set_real(&ty, &y);
        assert_eq!(p.do_step(k as f64 * H, H, true), Status::Ok);
        match t.do_step(k as f64 * H, H, true) {
            Status::Ok => {}
            Status::Warning => warnings += 1,
            s => panic!("step {k}: {s:?}: {:?}", log.lock().unwrap().last()),
        }
    }
    let mut alarm = [0];
    t.get_integer(&[vr::ALARM], &mut alarm);
    let l = log.lock().unwrap().clone();
    let warn: Vec<&String> = l.iter().filter(|m| m.starts_with("logStatusWarning")).collect();
    eprintln!("limit {limit:.4e} (0.8 of the target peak {peak:.4e}); measured y3 peak over the passes {y3_passes:.4e}; warnings {warn:?}");
    assert_eq!(alarm[0], rr_twr::config::alarm::FORCE_PREDICTED, "alarm bits");
    assert_eq!((warnings, warn.len()), (1, 1), "one warning when the alarm rose");
    assert!(warn[0].contains("predicted force on response 2"), "{}", warn[0]);
    assert!(l.iter().any(|m| m.contains("force limits before every drive: y3")));
    // the prediction holds the played drives under the limit, and the limit did bind (0.7 of the peak is U₁'s)
    assert!(y3_passes < limit && y3_passes > 0.75 * peak, "measured y3 peak {y3_passes} vs limit {limit}");

    // an unknown force channel: fmi2ExitInitializationMode fails and says which
    let (mut t, mut p) = (twr_instance(&tp, &log), plant_instance());
    assert_eq!(t.set_string(&[vr::LIMIT_FORCE_CHANNELS], &["y1,F9"]), Status::Ok);
    assert_eq!(init(&mut t, &mut p), Status::Error);
    assert!(
        log.lock().unwrap().last().is_some_and(|m| m.contains("'F9' is not a response channel")),
        "{:?}",
        log.lock().unwrap().last()
    );
}
