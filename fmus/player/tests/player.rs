//! rr_player through its exported C symbols and its instance layer: the packaged drive played exactly at the
//! sample instants, linear/hold between them, repeats, scale and offset, another file by parameter, and every
//! bad file or setting as fmi2Error with a message naming the file or parameter.
use fmi_export::log::LogSink;
use fmi_export::testing::Fmu;
use fmi_export::{Instance, Resources, Status};
use rr_player::{vr, Player};
use signals::TimeHistory;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

fn resources() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("resources")
}

fn packaged() -> TimeHistory {
    TimeHistory::read(&resources().join("drive.csv")).unwrap()
}

#[test]
fn the_c_abi_plays_the_packaged_drive_sample_for_sample_and_linear_between() {
    let api = fmi_export::linked_fmu!(rr_player);
    let th = packaged();
    let n_ch = th.channels.len();
    let out_vr: Vec<u32> = (0..n_ch as u32).map(|c| vr::OUT0 + c).collect();
    let mut fmu = Fmu::initialized::<Player>(&api, Some(&resources()), |_| Ok(())).expect("rr_player initialised");
    // Half the sample interval: every other communication point is a sample instant, the rest midpoints.
    let h = th.dt / 2.0;
    let mut y = vec![0.0; n_ch];
    let peak = th.data.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(peak > 0.0);
    for k in 0..2 * (th.len() - 1) {
        assert_eq!(fmu.master_step(&[], &[], k as f64 * h, h, &out_vr, &mut y), 0, "step {k}");
        let m = k + 1; // the time reached is m·h = (m/2)·dt
        for c in 0..n_ch {
            let d = &th.data[c];
            let want = if m % 2 == 0 { d[m / 2] } else { 0.5 * (d[(m - 1) / 2] + d[(m + 1) / 2]) };
            assert!((y[c] - want).abs() <= 1e-12 * peak, "{} after step {k}: {} vs {want}", th.channels[c].name, y[c]);
        }
    }
}

type Captured = Arc<Mutex<Vec<(Status, String, String)>>>;

fn instance() -> (Instance<Player>, Captured) {
    let got: Captured = Arc::default();
    let g = got.clone();
    let sink: LogSink = Box::new(move |s, c, m| g.lock().unwrap().push((s, c.to_string(), m.to_string())));
    let i = Instance::<Player>::new("p", None, Resources::at(resources()), Some(sink), false).expect("instantiated");
    (i, got)
}

/// Initialises with `set` applied in initialization mode; returns the exit status.
fn init(i: &mut Instance<Player>, set: impl FnOnce(&mut Instance<Player>)) -> Status {
    assert_eq!(i.setup_experiment(None, 0.0, None), Status::Ok);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    set(i);
    i.exit_initialization_mode()
}

fn errors(got: &Captured) -> String {
    got.lock().unwrap().iter().filter(|m| m.0 == Status::Error).map(|m| m.2.clone()).collect::<Vec<_>>().join("\n")
}

#[test]
fn repeats_hold_scale_and_offset() {
    let th = packaged();
    let n = th.len();
    let (mut i, got) = instance();
    let u1 = vr::OUT0;
    let status = init(&mut i, |i| {
        assert_eq!(i.set_integer(&[vr::REPEATS, vr::INTERPOLATION], &[2, 0]), Status::Ok);
        assert_eq!(i.set_real(&[vr::SCALE0, vr::SCALE0 + 1], &[-3.0, 0.25]), Status::Ok);
    });
    assert_eq!(status, Status::Ok, "{}", errors(&got));
    let mut len = [0.0];
    i.get_real(&[vr::PASS_LENGTH], &mut len);
    assert!((len[0] - n as f64 * th.dt).abs() < 1e-12);
    // Step with h = 0.3 dt (not a divisor): hold means the sample at or before each time.
    let h = 0.3 * th.dt;
    let mut t = 0.0;
    let (mut y, mut pass, mut finished) = ([0.0], [0], [false]);
    let mut seen_pass_2 = false;
    while t < 2.5 * n as f64 * th.dt {
        assert_eq!(i.do_step(t, h, true), Status::Ok);
        t += h;
        i.get_real(&[u1], &mut y);
        i.get_integer(&[vr::PASS], &mut pass);
        i.get_boolean(&[vr::FINISHED], &mut finished);
        let end = (2 * n - 1) as f64 * th.dt;
        let k = ((t / th.dt) + 1e-9).floor() as usize;
        let sample = if t >= end - 1e-9 { th.data[0][n - 1] } else { th.data[0][k % n] };
        assert!((y[0] - (-3.0 * sample + 0.25)).abs() < 1e-12, "t = {t}: {} vs {}", y[0], -3.0 * sample + 0.25);
        assert_eq!(finished[0], t >= end - 1e-9, "t = {t}");
        seen_pass_2 |= pass[0] == 2;
    }
    assert!(seen_pass_2);
    assert_eq!(pass[0], 3, "after the last pass");
}

#[test]
fn another_file_with_the_same_channels_plays_by_parameter() {
    let mut th = packaged();
    for d in &mut th.data {
        d.iter_mut().for_each(|x| *x *= 2.0);
    }
    th.dt *= 2.0;
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("other.drv");
    th.write(&path).unwrap();
    let (mut i, got) = instance();
    let status = init(&mut i, |i| assert_eq!(i.set_string(&[vr::FILE], &[path.to_str().unwrap()]), Status::Ok));
    assert_eq!(status, Status::Ok, "{}", errors(&got));
    let mut dt = [0.0];
    i.get_real(&[vr::DT], &mut dt);
    assert_eq!(dt[0], th.dt);
    assert_eq!(i.do_step(0.0, 3.0 * th.dt, true), Status::Ok);
    let mut y = vec![0.0; 7];
    i.get_real(&(0..7).map(|c| vr::OUT0 + c).collect::<Vec<_>>(), &mut y);
    for c in 0..7 {
        // float32 file: equal to its rounding
        assert!(
            (y[c] - th.data[c][3]).abs() <= 1e-6 * th.data[c][3].abs().max(1e-9),
            "channel {c}: {} vs {}",
            y[c],
            th.data[c][3]
        );
    }
}

#[test]
fn bad_files_and_settings_are_fmi2error_naming_the_cause() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("nowhere.csv");
    let corrupt = dir.path().join("corrupt.drv");
    std::fs::write(&corrupt, b"not an RPC III file at all").unwrap();
    let fewer = dir.path().join("fewer.csv");
    std::fs::write(&fewer, "time [s],u1 [m]\n0,1\n0.002,2\n").unwrap();
    let unit = dir.path().join("unit.csv");
    let mut th = packaged();
    th.channels[2].unit = "mm".into();
    th.write(&unit).unwrap();
    let nan = dir.path().join("nan.csv");
    std::fs::write(
        &nan,
        "time [s],u1 [m],u2 [m],u3 [m],u4 [m],u5 [m],u6 [m],u7 [N]\n0,1,1,1,1,1,1,1\n0.002,1,NaN,1,1,1,1,1\n",
    )
    .unwrap();
    for (path, want) in [
        (&missing, "nowhere.csv"),
        (&corrupt, "corrupt.drv"),
        (&fewer, "no channel 'u2'"),
        (&unit, "channel 'u3' is in 'mm'"),
        (&nan, "channel 'u2' sample 1 is NaN"),
    ] {
        let (mut i, got) = instance();
        let status = init(&mut i, |i| assert_eq!(i.set_string(&[vr::FILE], &[path.to_str().unwrap()]), Status::Ok));
        assert_eq!(status, Status::Error, "{}", path.display());
        let msg = errors(&got);
        assert!(msg.contains(want), "{}: message {msg:?} should name {want:?}", path.display());
    }
    // Out-of-range settings: refused where they are set (the declared min/max) or at initialization, with the
    // parameter named either way.
    type Set = Box<dyn FnOnce(&mut Instance<Player>) -> Status>;
    let cases: Vec<(Set, &str)> = vec![
        (Box::new(|i| i.set_integer(&[vr::INTERPOLATION], &[7])), "interpolation"),
        (Box::new(|i| i.set_integer(&[vr::REPEATS], &[-1])), "repeats"),
        (Box::new(|i| i.set_real(&[vr::START], &[f64::NAN])), "start"),
        (Box::new(|i| i.set_real(&[vr::SCALE0], &[f64::INFINITY])), "scale"),
    ];
    for (set, want) in cases {
        let (mut i, got) = instance();
        let mut set_status = Status::Ok;
        let status = init(&mut i, |i| set_status = set(i));
        assert!(set_status == Status::Error || status == Status::Error, "{want}: set {set_status:?}, init {status:?}");
        assert!(errors(&got).contains(want), "{want}: {}", errors(&got));
    }
}

#[test]
fn no_packaged_drive_refuses_instantiation_with_a_reason() {
    let dir = tempfile::tempdir().unwrap();
    let err = Instance::<Player>::new("p", None, Resources::at(dir.path()), None, false).err().expect("refused");
    assert!(err.contains("no drive in the FMU's resources"), "{err}");
}
