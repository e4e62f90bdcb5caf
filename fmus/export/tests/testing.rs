//! The bench/test harness (`fmi_export::testing`) on rr_msd's linked C symbols: what it reports through the C
//! ABI is the analytic solution, input derivatives last one step, and failures come back as worded errors.
use fmi_export::testing::{check, cpu_time, file_uri, Api, Fmu};
use fmi_export::Model;
use rr_msd::{response, vr, Msd, Params};
use std::path::Path;

const P: Params = Params { m: 2.0, k: 800.0, c: 4.0 };
/// rr_msd's start state (resources/parameters.txt).
const X0: f64 = 0.01;

fn msd(api: &Api) -> Fmu<'_> {
    Fmu::initialized::<Msd>(api, Some(rr_msd::resources_dir().as_path()), |_| Ok(())).expect("rr_msd initialised")
}

#[test]
fn master_steps_through_the_c_abi_follow_the_exact_solution() {
    let api = fmi_export::linked_fmu!(rr_msd);
    let mut fmu = msd(&api);
    // Piecewise-constant force, changed every step: the exact solution chained step by step.
    let h = 1e-3;
    let (mut x, mut v) = (X0, 0.0);
    let mut out = [0.0; 2];
    for n in 0..500u32 {
        let f = (n as f64 * 0.05).sin() * 3.0;
        let s = fmu.master_step(&[vr::F], &[f], n as f64 * h, h, &[vr::X, vr::V], &mut out);
        assert_eq!(s, 0, "step {n}");
        (x, v) = response(&P, x, v, f, 0.0, h);
        assert!((out[0] - x).abs() <= 1e-12 * X0, "step {n}: x {} vs {x}", out[0]);
        assert!((out[1] - v).abs() <= 1e-10, "step {n}: v {} vs {v}", out[1]);
    }
    let mut steps = [0];
    assert_eq!(fmu.get_integer(&[vr::STEPS], &mut steps), 0);
    assert_eq!(steps[0], 500);
}

#[test]
fn an_input_derivative_applies_to_the_next_step_only() {
    let api = fmi_export::linked_fmu!(rr_msd);
    let mut fmu = msd(&api);
    let h = 0.01;
    let mut x = [0.0];
    // step 1: F = 2 + 50·τ; step 2: nothing set, so F holds its last set value 2 (not the ramp's 2.5)
    assert_eq!(fmu.set_real(&[vr::F], &[2.0]), 0);
    assert_eq!(fmu.set_real_input_derivatives(&[vr::F], &[1], &[50.0]), 0);
    assert_eq!(fmu.do_step(0.0, h), 0);
    assert_eq!(fmu.do_step(h, h), 0);
    assert_eq!(fmu.get_real(&[vr::X], &mut x), 0);
    let (x1, v1) = response(&P, X0, 0.0, 2.0, 50.0, h);
    let (x2, v2) = response(&P, x1, v1, 2.0, 0.0, h);
    assert!((x[0] - x2).abs() <= 1e-15, "{} vs {x2}", x[0]);
    // fmi2SetReal of the input drops a derivative set before it
    assert_eq!(fmu.set_real_input_derivatives(&[vr::F], &[1], &[50.0]), 0);
    assert_eq!(fmu.set_real(&[vr::F], &[2.0]), 0);
    assert_eq!(fmu.do_step(2.0 * h, h), 0);
    assert_eq!(fmu.get_real(&[vr::X], &mut x), 0);
    let (x3, _) = response(&P, x2, v2, 2.0, 0.0, h);
    assert!((x[0] - x3).abs() <= 1e-15, "{} vs {x3}", x[0]);
}

#[test]
fn refusals_come_back_worded() {
    let api = fmi_export::linked_fmu!(rr_msd);
    // rr_msd declares its variables from its resources: refused before the C call, with the reason
    let e = Fmu::instantiate::<Msd>(&api, None).err().expect("refused without resources");
    assert!(e.starts_with("rr_msd: declarations:") && e.contains("parameters.txt"), "{e}");
    // a refused call is an fmi2Error through `check`
    let mut fmu = msd(&api);
    let s = fmu.do_step(1.0, 1e-3); // not the instance's time
    assert_eq!(s, 3);
    assert_eq!(check(s, "fmi2DoStep").unwrap_err(), "fmi2DoStep returned fmi2Error");
    assert!(check(17, "x").unwrap_err().contains("not an fmi2Status"));
    // dlopen of a missing library names it
    let e = unsafe { Api::load(Path::new("/nonexistent/rr_none.so")) }.err().expect("no such file");
    assert!(e.contains("/nonexistent/rr_none.so"), "{e}");
    assert_eq!(Msd::INFO.identifier, "rr_msd");
}

#[test]
fn file_uri_round_trips_through_the_layers_parser() {
    let dir = Path::new("/tmp/a dir/with%percent/ü");
    let uri = file_uri(dir);
    assert_eq!(uri, "file:///tmp/a%20dir/with%25percent/%C3%BC");
    assert_eq!(fmi_export::resources::uri_to_path(&uri).unwrap(), dir);
}

#[test]
fn cpu_time_measures_work_done() {
    let mut acc = 0u64;
    let short = cpu_time(1_000, || acc = std::hint::black_box(acc.wrapping_mul(31).wrapping_add(7)));
    let long = cpu_time(10_000_000, || acc = std::hint::black_box(acc.wrapping_mul(31).wrapping_add(7)));
    assert!(long > short, "{long:?} vs {short:?}");
    assert!(long.as_nanos() > 1_000_000, "10 M dependent multiply-adds took {long:?}");
}
