//! Random call sequences through the C ABI of the packaged rr_msd: whatever a host does, every call returns a
//! valid fmi2Status, nothing crashes or unwinds, every log line uses the "%s" format, and afterwards fmi2Reset
//! brings the instance back to exactly the behaviour of a fresh one.
mod fmi_common;
use fmi_common::*;
use fmi_export::ffi::*;
use proptest::prelude::*;
use rr_msd::vr;
use std::ffi::c_char;
use std::ptr::null_mut;

#[derive(Debug, Clone)]
enum Op {
    Setup {
        tol: Option<f64>,
        start: f64,
        stop: Option<f64>,
    },
    Enter,
    Exit,
    Terminate,
    Reset,
    /// `at_time`: use the time the test believes the instance is at; otherwise `t`.
    DoStep {
        at_time: bool,
        t: f64,
        h: f64,
    },
    SetReal {
        vr: u32,
        x: f64,
        null: bool,
    },
    GetReal {
        vr: u32,
        null: bool,
    },
    SetInteger {
        vr: u32,
        x: i32,
    },
    GetInteger {
        vr: u32,
    },
    SetBoolean {
        vr: u32,
        x: bool,
    },
    GetBoolean {
        vr: u32,
    },
    SetString {
        vr: u32,
        s: String,
    },
    GetString {
        vr: u32,
    },
    SetInputDerivative {
        vr: u32,
        order: i32,
        x: f64,
    },
    GetOutputDerivative {
        vr: u32,
        order: i32,
    },
    GetState,
    SetState {
        which: usize,
    },
    FreeState {
        which: usize,
    },
    RoundTrip {
        which: usize,
        cut: usize,
        flip: Option<usize>,
    },
    CancelStep,
    Status {
        kind: i32,
    },
    DebugLogging {
        on: bool,
        cat: Option<String>,
    },
    DirectionalDerivative,
}

fn real() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -10.0..10.0f64,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(0.0),
        1 => Just(1e300),
        1 => Just(-1e-300),
    ]
}

fn vr_any() -> impl Strategy<Value = u32> {
    prop_oneof![4 => 0u32..14, 1 => 14u32..100, 1 => Just(u32::MAX)]
}

fn op() -> impl Strategy<Value = Op> {
    prop_oneof![
        1 => (proptest::option::of(1e-8..1e-2f64), -1.0..1.0f64, proptest::option::of(-1.0..5.0f64))
            .prop_map(|(tol, start, stop)| Op::Setup { tol, start, stop }),
        2 => Just(Op::Enter),
        2 => Just(Op::Exit),
        1 => Just(Op::Terminate),
        1 => Just(Op::Reset),
        6 => (any::<bool>(), real(), prop_oneof![3 => 1e-4..0.1f64, 1 => real()])
            .prop_map(|(at_time, t, h)| Op::DoStep { at_time: at_time || t.is_nan(), t, h }),
        3 => (vr_any(), real(), proptest::bool::weighted(0.05)).prop_map(|(vr, x, null)| Op::SetReal { vr, x, null }),
        2 => (vr_any(), proptest::bool::weighted(0.05)).prop_map(|(vr, null)| Op::GetReal { vr, null }),
        1 => (vr_any(), any::<i32>()).prop_map(|(vr, x)| Op::SetInteger { vr, x }),
        1 => vr_any().prop_map(|vr| Op::GetInteger { vr }),
        1 => (vr_any(), any::<bool>()).prop_map(|(vr, x)| Op::SetBoolean { vr, x }),
        1 => vr_any().prop_map(|vr| Op::GetBoolean { vr }),
        1 => (vr_any(), prop_oneof![Just("x".to_string()), Just("%s%n".to_string()), Just(rr_msd::PANIC_LABEL.to_string())])
            .prop_map(|(vr, s)| Op::SetString { vr, s }),
        1 => vr_any().prop_map(|vr| Op::GetString { vr }),
        1 => (vr_any(), -1i32..4, real()).prop_map(|(vr, order, x)| Op::SetInputDerivative { vr, order, x }),
        1 => (vr_any(), -1i32..4).prop_map(|(vr, order)| Op::GetOutputDerivative { vr, order }),
        2 => Just(Op::GetState),
        2 => (0usize..4).prop_map(|which| Op::SetState { which }),
        1 => (0usize..4).prop_map(|which| Op::FreeState { which }),
        1 => (0usize..4, 0usize..400, proptest::option::of(0usize..400))
            .prop_map(|(which, cut, flip)| Op::RoundTrip { which, cut, flip }),
        1 => Just(Op::CancelStep),
        1 => (-1i32..5).prop_map(|kind| Op::Status { kind }),
        1 => (any::<bool>(), proptest::option::of(prop_oneof![Just("logCalls".to_string()), Just("nope".to_string())]))
            .prop_map(|(on, cat)| Op::DebugLogging { on, cat }),
        1 => Just(Op::DirectionalDerivative),
    ]
}

/// A clean run: setup, init, 50 steps with a force; the x trajectory.
fn clean_run(i: &Instance) -> Vec<f64> {
    assert_eq!(i.setup(Some(1.0)), 0);
    i.init();
    (0..50)
        .map(|n| {
            assert_eq!(i.set_real(vr::F, n as f64), 0);
            assert_eq!(i.step(n as f64 * 0.01, 0.01), 0);
            i.real(vr::X)
        })
        .collect()
}

fn apply(i: &Instance, op: &Op, time: &mut f64, states: &mut Vec<fmi2FMUstate>) -> i32 {
    let a = i.api();
    let c = i.c;
    unsafe {
        match op {
            Op::Setup { tol, start, stop } => {
                let s = (a.SetupExperiment)(
                    c,
                    tol.is_some() as i32,
                    tol.unwrap_or(0.0),
                    *start,
                    stop.is_some() as i32,
                    stop.unwrap_or(0.0),
                );
                if s == 0 {
                    *time = *start;
                }
                s
            }
            Op::Enter => (a.EnterInitializationMode)(c),
            Op::Exit => (a.ExitInitializationMode)(c),
            Op::Terminate => (a.Terminate)(c),
            Op::Reset => {
                let s = (a.Reset)(c);
                if s == 0 {
                    *time = 0.0;
                }
                s
            }
            Op::DoStep { at_time, t, h } => {
                let t = if *at_time { *time } else { *t };
                let s = (a.DoStep)(c, t, *h, 1);
                if s == 0 || s == 2 {
                    *time = t + h;
                }
                s
            }
            Op::SetReal { vr, x, null } => (a.SetReal)(c, vr, 1, if *null { std::ptr::null() } else { x }),
            Op::GetReal { vr, null } => {
                let mut x = 0.0;
                (a.GetReal)(c, vr, 1, if *null { null_mut() } else { &mut x })
            }
            Op::SetInteger { vr, x } => (a.SetInteger)(c, vr, 1, x),
            Op::GetInteger { vr } => {
                let mut x = 0;
                (a.GetInteger)(c, vr, 1, &mut x)
            }
            Op::SetBoolean { vr, x } => {
                let b = *x as i32;
                (a.SetBoolean)(c, vr, 1, &b)
            }
            Op::GetBoolean { vr } => {
                let mut x = 0;
                (a.GetBoolean)(c, vr, 1, &mut x)
            }
            Op::SetString { vr, s } => i.set_string(*vr, s),
            Op::GetString { vr } => {
                let mut p: fmi2String = std::ptr::null();
                let s = (a.GetString)(c, vr, 1, &mut p);
                if s == 0 {
                    assert!(!p.is_null());
                    let _ = std::ffi::CStr::from_ptr(p).to_bytes().len();
                }
                s
            }
            Op::SetInputDerivative { vr, order, x } => (a.SetRealInputDerivatives)(c, vr, 1, order, x),
            Op::GetOutputDerivative { vr, order } => {
                let mut x = 0.0;
                (a.GetRealOutputDerivatives)(c, vr, 1, order, &mut x)
            }
            Op::GetState => {
                let mut s: fmi2FMUstate = null_mut();
                let r = (a.GetFMUstate)(c, &mut s);
                if r == 0 {
                    assert!(!s.is_null());
                    states.push(s);
                } else {
                    assert!(s.is_null());
                }
                r
            }
            Op::SetState { which } => match states.get(*which) {
                Some(&s) => {
                    let r = (a.SetFMUstate)(c, s);
                    if r == 0 {
                        let mut t = 0.0;
                        // the restored time, when the state is one where it can be asked
                        if (a.GetRealStatus)(c, FMI2_LAST_SUCCESSFUL_TIME, &mut t) == 0 {
                            *time = t;
                        }
                    }
                    r
                }
                None => (a.SetFMUstate)(c, null_mut()),
            },
            Op::FreeState { which } => {
                if *which < states.len() {
                    let mut s = states[*which];
                    let r = (a.FreeFMUstate)(c, &mut s);
                    if r == 0 {
                        assert!(s.is_null());
                        states.remove(*which);
                    }
                    r
                } else {
                    let mut s: fmi2FMUstate = null_mut();
                    (a.FreeFMUstate)(c, &mut s)
                }
            }
            Op::RoundTrip { which, cut, flip } => {
                let Some(&s) = states.get(*which) else { return (a.SerializedFMUstateSize)(c, null_mut(), null_mut()) };
                let mut n = 0usize;
                let r = (a.SerializedFMUstateSize)(c, s, &mut n);
                if r != 0 {
                    return r;
                }
                let mut buf = vec![0u8; n];
                let r = (a.SerializeFMUstate)(c, s, buf.as_mut_ptr() as *mut c_char, n);
                if r != 0 {
                    return r;
                }
                let len = n - (*cut % (n + 1));
                if let Some(f) = flip {
                    if !buf.is_empty() {
                        let k = f % buf.len();
                        buf[k] ^= 0x10;
                    }
                }
                let mut out: fmi2FMUstate = null_mut();
                let r = (a.DeSerializeFMUstate)(c, buf.as_ptr() as *const c_char, len, &mut out);
                if r == 0 {
                    assert!(
                        len == n && flip.is_none(),
                        "a damaged blob ({len} of {n} bytes, flip {flip:?}) was accepted"
                    );
                    states.push(out);
                } else {
                    assert!(out.is_null());
                }
                r
            }
            Op::CancelStep => (a.CancelStep)(c),
            Op::Status { kind } => {
                let mut st = 0;
                let mut x = 0.0;
                let mut b = 0;
                let mut p: fmi2String = std::ptr::null();
                let r = [
                    (a.GetStatus)(c, *kind, &mut st),
                    (a.GetRealStatus)(c, *kind, &mut x),
                    (a.GetIntegerStatus)(c, *kind, &mut st),
                    (a.GetBooleanStatus)(c, *kind, &mut b),
                    (a.GetStringStatus)(c, *kind, &mut p),
                ];
                *r.iter().max().unwrap()
            }
            Op::DebugLogging { on, cat } => match cat {
                Some(cat) => i.set_debug_logging(*on, &[cat.as_str()]),
                None => (a.SetDebugLogging)(c, *on as i32, 0, std::ptr::null()),
            },
            Op::DirectionalDerivative => {
                let (u, k) = (vr::X, vr::F);
                let dk = 1.0;
                let mut du = 0.0;
                (a.GetDirectionalDerivative)(c, &u, 1, &k, 1, &dk, &mut du)
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, max_shrink_iters: 200, ..ProptestConfig::default() })]
    #[test]
    fn random_call_sequences_never_crash_and_reset_always_recovers(ops in proptest::collection::vec(op(), 1..48)) {
        let fmu = shared_fmu();
        let env = Env::default();
        let i = fmu.instantiate("prop", &env);
        let mut time = 0.0;
        let mut states = Vec::new();
        let mut fatal = false;
        for op in &ops {
            let s = apply(&i, op, &mut time, &mut states);
            prop_assert!((0..=4).contains(&s), "{op:?} returned {s}");
            fatal |= s == 4;
        }
        prop_assert!(env.messages().iter().all(|m| m.format == "%s" && m.instance == "prop"));
        // free what is left through a healthy instance of the same FMU
        let helper_env = Env::default();
        let helper = fmu.instantiate("helper", &helper_env);
        for mut s in states {
            prop_assert_eq!(unsafe { (helper.api().FreeFMUstate)(helper.c, &mut s) }, 0);
        }
        let r = unsafe { (i.api().Reset)(i.c) };
        if fatal {
            prop_assert_eq!(r, 3, "reset after fmi2Fatal must be refused");
        } else {
            prop_assert_eq!(r, 0, "reset failed: {}", env.text());
            let fresh_env = Env::default();
            let fresh = fmu.instantiate("fresh", &fresh_env);
            prop_assert_eq!(clean_run(&i), clean_run(&fresh));
        }
    }
}

fn shared_fmu() -> &'static Fmu {
    static FMU: std::sync::OnceLock<Fmu> = std::sync::OnceLock::new();
    FMU.get_or_init(Fmu::msd)
}
