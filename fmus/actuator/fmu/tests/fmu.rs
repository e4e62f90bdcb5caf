//! The FMU through the export layer's instance API (what the C ABI calls): K and C against finite
//! differences of F, accuracy of the internal step, bit-exact FMU state, alarms, refusal of bad parameters and
//! non-finite inputs.
use fmi_export::{Call, Instance, Resources, Status};
use rr_actuator::{vr, Class, RrActuator, PARAMS};
use std::sync::{Arc, Mutex};

type Inst = Instance<RrActuator>;
/// Log lines a test collects: (status, message).
type Messages = Arc<Mutex<Vec<(Status, String)>>>;

fn instance(msgs: Option<Messages>) -> Inst {
    let sink: Option<fmi_export::log::LogSink> = msgs.map(|m| {
        Box::new(move |s: Status, _c: &str, t: &str| m.lock().unwrap().push((s, t.to_string())))
            as fmi_export::log::LogSink
    });
    Instance::<RrActuator>::new("act", None, Resources::none(), sink, true).expect("instantiate")
}

fn vr_of(name: &str) -> u32 {
    PARAMS.iter().find(|d| d.name == name).unwrap_or_else(|| panic!("no parameter {name}")).vr
}

/// Instantiates, applies `setup` (parameters, start inputs) and initialises.
fn initialised(setup: &dyn Fn(&mut Inst)) -> Inst {
    let mut i = instance(None);
    assert_eq!(i.setup_experiment(None, 0.0, None), Status::Ok);
    setup(&mut i);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    exit_init_checked(&mut i);
    i
}

/// fmi2ExitInitializationMode, checking its status: fmi2Warning exactly when the initial state raises an alarm
/// (logged as a warning), else fmi2OK.
fn exit_init_checked(i: &mut Inst) {
    let s = i.exit_initialization_mode();
    let mut a = [0];
    assert_eq!(i.get_integer(&[vr::ALARM], &mut a), Status::Ok);
    assert_eq!(s, if a[0] != 0 { Status::Warning } else { Status::Ok }, "exit initialization with alarm bits {}", a[0]);
}

fn get(i: &mut Inst, v: u32) -> f64 {
    let mut o = [0.0];
    assert_eq!(i.get_real(&[v], &mut o), Status::Ok);
    o[0]
}

fn set(i: &mut Inst, v: &[u32], x: &[f64]) {
    assert_eq!(i.set_real(v, x), Status::Ok);
}

const H: f64 = 2.5e-4;

/// fmi2DoStep, checking its status: fmi2Warning exactly when an alarm bit rises in the step (the model logs a
/// warning then, and the layer returns the warning status), else fmi2OK.
fn step_checked(i: &mut Inst, t: f64, h: f64) {
    let (mut a0, mut a1) = ([0], [0]);
    assert_eq!(i.get_integer(&[vr::ALARM], &mut a0), Status::Ok);
    let s = i.do_step(t, h, true);
    assert_eq!(i.get_integer(&[vr::ALARM], &mut a1), Status::Ok);
    let want = if a1[0] & !a0[0] != 0 { Status::Warning } else { Status::Ok };
    assert_eq!(s, want, "doStep at t = {t}: alarm bits {} -> {}", a0[0], a1[0]);
}

/// Drives the instance for n steps along a rod motion x(t) with command cmd(t); returns the end time.
fn drive(i: &mut Inst, t0: f64, n: usize, x: &dyn Fn(f64) -> (f64, f64), cmd: &dyn Fn(f64) -> f64) -> f64 {
    let mut t = t0;
    for _ in 0..n {
        let (p, v) = x(t);
        set(i, &[vr::CMD, vr::ROD_X, vr::ROD_V], &[cmd(t), p, v]);
        step_checked(i, t, H);
        t += H;
    }
    t
}

/// F after a step of `h` from the saved state with rod inputs (x, v).
fn f_after(i: &mut Inst, blob: &[u8], t: f64, h: f64, cmd: f64, x: f64, v: f64) -> (f64, f64, f64) {
    assert_eq!(i.restore_state(blob), Status::Ok);
    set(i, &[vr::CMD, vr::ROD_X, vr::ROD_V], &[cmd, x, v]);
    step_checked(i, t, h);
    (get(i, vr::F), get(i, vr::K), get(i, vr::C))
}

#[test]
fn k_and_c_match_finite_differences_of_f() {
    // Operating points: (label, start rod.x, rod motion after start, command offset).
    let s = 0.075;
    // `one_step`: also check K over a whole 0.25 ms step. Not where the valve is wide open: there its
    // pressure-flow coefficient relaxes a chamber-pressure disturbance with the rate β·K_c/V (≈ 400 1/s at
    // 0.3 m/s), so over 0.25 ms the column is ≈ 10 % softer than the instantaneous K — physics, printed.
    let cases: [(&str, f64, f64, f64, bool); 5] = [
        ("mid-stroke, moving 50 mm/s, loaded", 0.0, 0.05, 2e-3, true),
        ("mid-stroke, at rest (Coulomb slope)", 0.0, 0.0, 1e-3, true),
        ("off-centre +60 mm, moving -20 mm/s", 0.060, -0.02, -1e-3, true),
        ("off-centre -60 mm, moving 0.3 m/s (valve wide open)", -0.060, 0.3, 0.0, false),
        ("on the end stop, 0.5 mm beyond stroke", s + 5e-4, 0.0, 0.0, true),
    ];
    for (label, x0, v0, dcmd, one_step) in cases {
        let mut i = initialised(&|i| set(i, &[vr::ROD_X, vr::CMD], &[x0, x0]));
        // 40 steps with the rod moving at v0 and the command leading it: pressures and spool off null.
        let x = move |t: f64| (x0 + v0 * t, v0);
        let t = drive(&mut i, 0.0, 40, &x, &|t| x0 + v0 * t + dcmd);
        let blob = i.save_state(Call::GetFmuState).unwrap();
        let (xb, vb) = x(t);
        let cmd = xb + dcmd;
        // Instantaneous (a 0.1 µs step): the output map F(rod.x, rod.v) that the coupling linearises.
        let hq = 1e-7;
        let (f0, k, c) = f_after(&mut i, &blob, t, hq, cmd, xb, vb);
        let (dx, dv) = (1e-7, 1e-6);
        let fxp = f_after(&mut i, &blob, t, hq, cmd, xb + dx, vb).0;
        let fxm = f_after(&mut i, &blob, t, hq, cmd, xb - dx, vb).0;
        let fvp = f_after(&mut i, &blob, t, hq, cmd, xb, vb + dv).0;
        let fvm = f_after(&mut i, &blob, t, hq, cmd, xb, vb - dv).0;
        let k_fd = -(fxp - fxm) / (2.0 * dx);
        // The position moves by v·hq over the step: remove that stiffness part from the velocity difference.
        let c_fd = -(fvp - fvm) / (2.0 * dv) - k * hq;
        // Over a full 0.25 ms communication step (valve and controller act meanwhile).
        let fsp = f_after(&mut i, &blob, t, H, cmd, xb + dx, vb).0;
        let fsm = f_after(&mut i, &blob, t, H, cmd, xb - dx, vb).0;
        let k_step = -(fsp - fsm) / (2.0 * dx);
        eprintln!("{label}: F={f0:.0} N  K={k:.4e} fd {k_fd:.4e} step {k_step:.4e}  C={c:.4e} fd {c_fd:.4e}");
        assert!(k > 0.0 && c > 0.0);
        assert!(((k_fd - k) / k).abs() < 0.02, "{label}: K {k} vs fd {k_fd}");
        if one_step {
            assert!(((k_step - k) / k).abs() < 0.02, "{label}: K {k} vs one-step fd {k_step}");
        }
        assert!(((c_fd - c) / c).abs() < 0.02, "{label}: C {c} vs fd {c_fd}");
    }
}

#[test]
fn internal_step_makes_a_quarter_millisecond_step_accurate() {
    // Rod following a 10 Hz, 5 mm motion under a command 1 mm ahead: F with the default h_int against a
    // 1 µs-substep reference, sampled at the 0.25 ms communication points.
    let run = |h_int: f64| {
        let mut i = initialised(&|i| set(i, &[vr_of("h_int")], &[h_int]));
        let w = 2.0 * std::f64::consts::PI * 10.0;
        let mut out = Vec::new();
        let mut t = 0.0;
        for _ in 0..800 {
            let (x, v) = (5e-3 * (w * t).sin(), 5e-3 * w * (w * t).cos());
            set(&mut i, &[vr::CMD, vr::ROD_X, vr::ROD_V], &[x + 1e-3, x, v]);
            step_checked(&mut i, t, H);
            out.push(get(&mut i, vr::F));
            t += H;
        }
        out
    };
    let (a, r) = (run(Class::Vertical.params().h_int), run(1e-6));
    let amp = r.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let err = a.iter().zip(&r).fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    eprintln!(
        "F amplitude {amp:.0} N, max |F(h_int default) - F(1 µs)| = {err:.3e} N ({:.2e} of amplitude)",
        err / amp
    );
    assert!(amp > 1e4);
    assert!(err / amp < 1e-4, "internal-step error {err} N of {amp} N");
}

#[test]
fn fmu_state_reproduces_steps_bit_for_bit() {
    let mut i = initialised(&|_| {});
    let w = 2.0 * std::f64::consts::PI * 7.0;
    let x = move |t: f64| (1e-3 * (w * t).sin(), 1e-3 * w * (w * t).cos());
    let t = drive(&mut i, 0.0, 100, &x, &|t| 2e-3 * (w * t).cos());
    let blob = i.save_state(Call::GetFmuState).unwrap();
    let outs = [vr::F, vr::K, vr::C, vr::X_MEAS, vr::DP, vr::XV, vr::P1, vr::P2];
    let record = |i: &mut Inst| {
        let mut rec = Vec::new();
        let mut tt = t;
        for _ in 0..50 {
            let (p, v) = x(tt);
            set(i, &[vr::CMD, vr::ROD_X, vr::ROD_V], &[2e-3 * (w * tt).cos(), p, v]);
            step_checked(i, tt, H);
            let mut o = [0.0; 8];
            assert_eq!(i.get_real(&outs, &mut o), Status::Ok);
            rec.push(o.map(f64::to_bits));
            tt += H;
        }
        rec
    };
    let first = record(&mut i);
    assert_eq!(i.restore_state(&blob), Status::Ok);
    let again = record(&mut i);
    assert_eq!(first, again, "same instance, restored state");
    // A fresh instance restored from the blob continues identically.
    let mut j = initialised(&|_| {});
    assert_eq!(j.restore_state(&blob), Status::Ok);
    assert_eq!(record(&mut j), first, "fresh instance from the serialized state");
}

#[test]
fn travel_and_force_alarms_raise_bits_and_log_a_warning() {
    let msgs = Arc::new(Mutex::new(Vec::new()));
    let mut i = instance(Some(msgs.clone()));
    assert_eq!(i.setup_experiment(None, 0.0, None), Status::Ok);
    set(&mut i, &[vr_of("F_limit"), vr::ROD_X], &[100e3, 0.072]);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    // the rod starts beyond x_limit: the travel alarm is raised (and logged) at initialization already
    exit_init_checked(&mut i);
    assert_eq!(i.set_debug_logging(true, &[]), Status::Ok);
    let mut a = [0];
    // Rod held at 72 mm (beyond x_limit = 71.25 mm, inside the stroke), command at 0: the loop pushes hard.
    let mut t = 0.0;
    for _ in 0..400 {
        set(&mut i, &[vr::CMD, vr::ROD_X, vr::ROD_V], &[0.0, 0.072, 0.0]);
        step_checked(&mut i, t, H);
        t += H;
    }
    assert_eq!(i.get_integer(&[vr::ALARM], &mut a), Status::Ok);
    let f = get(&mut i, vr::F);
    eprintln!("alarm bits {} with F = {f:.0} N", a[0]);
    assert_eq!(a[0], rr_actuator::alarm::TRAVEL | rr_actuator::alarm::FORCE);
    let log: Vec<String> = msgs.lock().unwrap().iter().map(|m| m.1.clone()).filter(|m| m.contains("alarm")).collect();
    eprintln!("{log:?}");
    // Held against the rod the loop saturates at -(p_s - p_t)·A: both limits, each logged once (rising edge).
    assert!(f < -0.99 * 20.7e6 * 0.03, "F = {f}");
    assert_eq!(log.len(), 2, "{log:?}");
    assert!(log.iter().any(|m| m.contains("travel limit")) && log.iter().any(|m| m.contains("force limit")));
    // On the end stop: bit 4, and the stop pushes back (F < 0 beyond +stroke) however the rod got there.
    set(&mut i, &[vr::CMD, vr::ROD_X, vr::ROD_V], &[0.0755, 0.0765, 0.0]);
    step_checked(&mut i, t, H);
    assert_eq!(i.get_integer(&[vr::ALARM], &mut a), Status::Ok);
    assert!(a[0] & rr_actuator::alarm::END_STOP != 0);
    assert!(msgs.lock().unwrap().iter().any(|m| m.1.contains("end stop")));
}

fn refused_at_init(name: &str, value: f64) -> String {
    let msgs = Arc::new(Mutex::new(Vec::new()));
    let mut i = instance(Some(msgs.clone()));
    assert_eq!(i.setup_experiment(None, 0.0, None), Status::Ok);
    set(&mut i, &[vr_of(name)], &[value]);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    assert_eq!(i.exit_initialization_mode(), Status::Error, "{name} = {value} accepted");
    let m = msgs.lock().unwrap();
    assert!(m.iter().any(|(s, _)| *s == Status::Error));
    m.iter().map(|x| x.1.clone()).collect::<Vec<_>>().join("\n")
}

#[test]
fn bad_parameters_are_refused_naming_the_culprit() {
    for (name, value) in
        [("A", -0.03), ("beta", 0.0), ("stroke", 0.0), ("stroke", -0.075), ("V_dead", 0.0), ("h_int", 0.0)]
            .into_iter()
            // above the declared ceilings
            .chain([("A", 200.0), ("beta", 2e12), ("h_int", 2.0), ("kvf", 11.0)])
    {
        let log = refused_at_init(name, value);
        eprintln!("{name} = {value}: {log}");
        assert!(log.contains(&format!("'{name}'")), "message does not name {name}: {log}");
    }
    // p_s below p_t, and an unknown control mode.
    assert!(refused_at_init("p_s", 0.2e6).contains("'p_s'"));
    let msgs = Arc::new(Mutex::new(Vec::new()));
    let mut i = instance(Some(msgs.clone()));
    assert_eq!(i.set_integer(&[vr::CONTROL], &[7]), Status::Ok);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    assert_eq!(i.exit_initialization_mode(), Status::Error);
    assert!(msgs.lock().unwrap().iter().any(|m| m.1.contains("'control'")));
}

#[test]
fn non_finite_inputs_are_refused() {
    for (v, name) in [(vr::CMD, "cmd"), (vr::ROD_X, "rod.x"), (vr::ROD_V, "rod.v")] {
        for bad in [f64::NAN, f64::INFINITY] {
            let msgs = Arc::new(Mutex::new(Vec::new()));
            let mut i = instance(Some(msgs.clone()));
            assert_eq!(i.enter_initialization_mode(), Status::Ok);
            assert_eq!(i.exit_initialization_mode(), Status::Ok);
            assert_eq!(i.set_real(&[v], &[bad]), Status::Error, "{name} = {bad} accepted");
            let log = msgs.lock().unwrap().iter().map(|m| m.1.clone()).collect::<Vec<_>>().join("\n");
            eprintln!("{name} = {bad}: {log}");
            // The export layer refuses non-finite reals at fmi2SetReal and names the value reference.
            assert!(log.contains(&format!("value reference {v}")) || log.contains(name), "{log}");
        }
    }
}

#[test]
fn input_derivatives_move_the_rod_along_the_polynomial() {
    // der(rod.v, 1) = a: over the step the rod follows x + v τ + a τ²/2, so x_meas = x + v h + a h²/2 and the
    // oil column sees that displacement.
    let (x, v, a) = (1e-3, 0.05, 20.0);
    let mut i = initialised(&|_| {});
    let blob = i.save_state(Call::GetFmuState).unwrap();
    set(&mut i, &[vr::CMD, vr::ROD_X, vr::ROD_V], &[0.0, x, v]);
    step_checked(&mut i, 0.0, H);
    let (f0, k, c) = (get(&mut i, vr::F), get(&mut i, vr::K), get(&mut i, vr::C));
    assert_eq!(i.restore_state(&blob), Status::Ok);
    set(&mut i, &[vr::CMD, vr::ROD_X, vr::ROD_V], &[0.0, x, v]);
    assert_eq!(i.set_real_input_derivatives(&[vr::ROD_V], &[1], &[a]), Status::Ok);
    step_checked(&mut i, 0.0, H);
    let xm = get(&mut i, vr::X_MEAS);
    let f1 = get(&mut i, vr::F);
    let expect = x + v * H + 0.5 * a * H * H;
    assert!((xm - expect).abs() < 1e-15, "x_meas {xm} vs {expect}");
    // The extra ½ a h² = 0.625 µm compresses the column and the extra a h = 5 mm/s of end velocity meets the
    // viscous friction: ΔF ≈ −K·a h²/2 − C·a h.
    let df = f1 - f0;
    let pred = -k * 0.5 * a * H * H - c * a * H;
    eprintln!("ΔF from the acceleration derivative: {df:.1} N, −K·a h²/2 − C·a h = {pred:.1} N");
    assert!(((df - pred) / pred).abs() < 0.02, "{df} vs {pred}");
}

#[test]
fn presets_are_valid_and_follow_table_1() {
    for c in Class::ALL {
        let p = c.params();
        let (f, s) = c.rating();
        let a = rr_actuator::Actuator::new(p).unwrap_or_else(|e| panic!("{}: {e}", c.name()));
        assert_eq!(p.stroke, s);
        assert!(((p.area * p.p_s - f) / f).abs() < 1e-12, "{}: A = F/p_s", c.name());
        assert!(((a.f_max() - (p.p_s - p.p_t) * p.area) / a.f_max()).abs() < 1e-12);
        assert_eq!(p.f_limit, f);
        // 0–30 Hz: the valve's 90° point at least 3× the band (Moog's valve selection rule).
        assert!(p.f_valve >= 3.0 * 25.0, "{}: f_valve {}", c.name(), p.f_valve);
        assert_eq!(c.values().len(), PARAMS.len() + 1);
    }
    // The FMU's declared start values are the vertical preset (binary defaults = XML starts).
    let vars = fmi_export::describe::variables::<RrActuator>(&Resources::none()).unwrap();
    let d = Class::Vertical.params();
    for p in PARAMS {
        let v = vars.iter().find(|v| v.name == p.name).unwrap();
        assert_eq!(v.start, Some(fmi_export::Value::Real((p.get)(&d))), "{}", p.name);
    }
}
