//! Refusals: bad parameters at initialization and bad inputs at set or step time end in fmi2Error with a
//! message naming the culprit; the instance then sits in the Error state. Plus the FMU state round trip.
mod common;
use common::*;
use fmi_export::{Call, Instance, Resources, State, Status};
use rr_bolster::{vr, Bolster};
use std::sync::{Arc, Mutex};

fn logged() -> (Instance<Bolster>, Arc<Mutex<Vec<String>>>) {
    let log = Arc::new(Mutex::new(Vec::new()));
    let sink = log.clone();
    let inst = Instance::<Bolster>::new(
        "bad",
        None,
        Resources::none(),
        Some(Box::new(move |_st, _cat, msg: &str| sink.lock().unwrap().push(msg.to_string()))),
        true,
    )
    .unwrap();
    (inst, log)
}

fn vr_of(inst: &Instance<Bolster>, name: &str) -> u32 {
    inst.variables().iter().find(|v| v.name == name).unwrap().vr
}

fn refused_at_init(name: &str, value: f64, culprit: &str) {
    let (mut i, log) = logged();
    let v = vr_of(&i, name);
    assert_eq!(i.set_real(&[v], &[value]), Status::Ok);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    assert_eq!(i.exit_initialization_mode(), Status::Error, "{name} = {value} accepted");
    assert_eq!(i.state(), State::Error);
    let msgs = log.lock().unwrap().join("\n");
    assert!(msgs.contains(&format!("'{culprit}'")), "{name} = {value}: log does not name '{culprit}':\n{msgs}");
}

#[test]
fn bad_parameters_are_refused_by_name() {
    refused_at_init("cp.k", -1.0, "cp.k");
    refused_at_init("sb.k1", -2.2e6, "sb.k1");
    refused_at_init("air.k", 0.0, "air.k");
    refused_at_init("cp.clearance", -1e-4, "cp.clearance");
    refused_at_init("mass", 0.0, "mass");
    refused_at_init("load", -5.0, "load");
    refused_at_init("sb.k2", 1e6, "sb.k2"); // below sb.k1
    refused_at_init("solver.omega_h", 3.0, "solver.omega_h");
    refused_at_init("cp.mu", 1.5, "cp.mu");
    refused_at_init("sb.mu", -0.1, "sb.mu");
    refused_at_init("cp.kt", 0.0, "cp.kt");
    refused_at_init("friction.v_reg", 0.0, "friction.v_reg");
    refused_at_init("sb.travel", 0.0, "sb.travel");
    refused_at_init("sb.preload", 2.1e5, "sb.preload"); // two of them above the load
                                                        // above the declared ceilings
    refused_at_init("mass", 2e7, "mass");
    refused_at_init("cp.clearance", 0.2, "cp.clearance");
    refused_at_init("air.z", -11.0, "air.z");
}

#[test]
fn bad_end_is_refused_by_name() {
    let (mut i, log) = logged();
    assert_eq!(i.set_string(&[vr::END], &["C"]), Status::Ok);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    assert_eq!(i.exit_initialization_mode(), Status::Error);
    assert!(log.lock().unwrap().join("\n").contains("'end'"));
}

#[test]
fn end_b_is_at_minus_truck_center() {
    let (mut i, _) = logged();
    assert_eq!(i.set_string(&[vr::END], &["B"]), Status::Ok);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
    let mut x = [0.0];
    assert_eq!(i.get_real(&[vr_of(&i, "x_center")], &mut x), Status::Ok);
    assert_eq!(x[0], -4.605);
}

#[test]
fn nan_inputs_are_refused() {
    for name in ["act.zl.F", "body.cp3.z", "body.cp.vy", "body.sbr.vx"] {
        let mut r = Rig::new(&[]);
        let v = r.vr(name);
        // the export layer refuses non-finite values at fmi2SetReal, naming the value reference
        assert_eq!(r.inst.set_real(&[v], &[f64::NAN]), Status::Error, "{name}");
        assert_eq!(r.inst.state(), State::Error);
        assert_eq!(r.inst.do_step(0.0, H, true), Status::Error);
    }
    let (mut i, log) = logged();
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
    let v = vr_of(&i, "body.cp2.z");
    assert_eq!(i.set_real(&[v], &[f64::INFINITY]), Status::Error);
    assert!(log.lock().unwrap().join("\n").contains(&format!("value reference {v}")));
}

#[test]
fn negative_actuator_stiffness_is_refused_by_name_at_the_step() {
    let (mut i, log) = logged();
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
    assert_eq!(i.do_step(0.0, H, true), Status::Ok);
    assert_eq!(i.set_real(&[vr_of(&i, "act.y.K")], &[-1e8]), Status::Ok);
    assert_eq!(i.do_step(H, H, true), Status::Error);
    assert!(log.lock().unwrap().join("\n").contains("'act.y.K'"));
}

#[test]
fn fmu_state_round_trip_repeats_a_rattle_exactly() {
    let mut r = Rig::new(&[("cp.clearance", 2e-3)]);
    let run = |r: &mut Rig, n: usize| {
        let mut out = vec![];
        for k in 0..n {
            r.set("act.y.F", 3e4 * (2.0 * std::f64::consts::PI * 5.0 * r.t).sin());
            r.set("act.zl.F", if k % 7 == 0 { -2e4 } else { 0.0 });
            r.step();
            out.push([r.get("cp.Fy"), r.get("cp4.Fz"), r.get("acc.zl"), r.get("energy")]);
        }
        out
    };
    run(&mut r, 800);
    let blob = r.inst.save_state(Call::GetFmuState).unwrap();
    let t = r.t;
    let first = run(&mut r, 800);
    assert!(first.iter().any(|s| s[0] != 0.0), "no rim contact in the replayed window");
    // restore into a fresh instance that was never initialized with these parameters
    let mut fresh = Rig::instantiate();
    assert_eq!(fresh.inst.enter_initialization_mode(), Status::Ok);
    assert_eq!(fresh.inst.exit_initialization_mode(), Status::Ok);
    assert_eq!(fresh.inst.restore_state(&blob), Status::Ok);
    fresh.t = t;
    assert_eq!(run(&mut fresh, 800), first);
}

#[test]
fn friction_and_side_bearing_parameters_are_declared_with_unit_and_range() {
    let vars = fmi_export::describe::variables::<Bolster>(&fmi_export::Resources::none()).unwrap();
    let find = |n: &str| vars.iter().find(|v| v.name == n).unwrap_or_else(|| panic!("no variable {n}"));
    for (name, vr, unit, default, min, max) in [
        ("sb.travel", 15, "m", Some(4.0e-3), Some(0.0), Some(0.1)),
        ("sb.preload", 19, "N", Some(4500.0 * 4.448_221_615), Some(0.0), Some(1e8)),
        ("cp.mu", 32, "1", Some(0.15), Some(0.0), Some(1.0)),
        ("cp.kt", 33, "N/m", Some(0.824 * 1e9), Some(0.0), Some(1e12)),
        ("sb.mu", 34, "1", Some(0.15), Some(0.0), Some(1.0)),
        ("sb.ky", 35, "N/m", Some(3.5e6), Some(0.0), Some(1e10)),
        ("friction.v_reg", 36, "m/s", Some(1e-5), Some(0.0), Some(0.01)),
    ] {
        let v = find(name);
        assert_eq!(v.vr, vr, "{name}");
        assert_eq!(v.unit.as_deref(), Some(unit), "{name}");
        let start = match v.start {
            Some(fmi_export::Value::Real(x)) => Some(x),
            _ => None,
        };
        assert!((start.unwrap() - default.unwrap()).abs() <= 1e-12 * default.unwrap(), "{name} start {start:?}");
        assert_eq!((v.min, v.max), (min, max), "{name}");
    }
    for name in ["sbl.Fy", "sbr.Fy", "friction.work", "sbl.travel", "sbr.travel", "sb.d_knee", "rest.sb.d", "sb.d0"] {
        find(name);
    }
}
