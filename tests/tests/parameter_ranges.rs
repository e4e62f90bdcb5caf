//! Every shipped FMU declares a range for each of its Real and Integer parameters, and enforces it. For each
//! FMU packaged from the workspace: every such parameter has `min` and `max` in the modelDescription with
//! `min ≤ start ≤ max`; and every parameter set just outside its range (above `max`, below `min`, wherever the
//! next value is representable) is refused with fmi2Error at fmi2ExitInitializationMode, logged as an error
//! naming the parameter — never a crash, never accepted.
mod fmi_common;
use fmi_common::*;
use modeldesc::{Causality, ModelDescription, ScalarVariable, VariableValue};
use std::path::PathBuf;

const OK: i32 = 0;
const ERROR: i32 = 3;

/// Every FMU crate of the workspace, packaged as `railrig package` does.
fn packaged() -> Vec<PathBuf> {
    let root = railrig_tests::workspace_root();
    let out = root.join("target/fmu-test/parameter_ranges");
    let written = railrig::package::package_all(&root, &out).expect("packaging every FMU crate");
    written.into_iter().map(|p| p.path).collect()
}

fn model_description(fmu: &std::path::Path) -> ModelDescription {
    let (_tmp, dir) = extract(fmu, "md");
    ModelDescription::parse(&std::fs::read_to_string(dir.join("modelDescription.xml")).unwrap()).unwrap()
}

/// A Real or Integer parameter as `(name, value reference, is_integer, min, start, max)`.
type Ranged = (String, u32, bool, Option<f64>, Option<f64>, Option<f64>);

fn ranged_parameters(md: &ModelDescription) -> Vec<Ranged> {
    let row = |v: &ScalarVariable| -> Option<Ranged> {
        if v.causality != Some(Causality::Parameter) {
            return None;
        }
        let (n, vr) = (v.name.clone(), v.value_reference);
        match &v.value {
            VariableValue::Real(r) => Some((n, vr, false, r.attrs.min, r.start, r.attrs.max)),
            VariableValue::Integer(i) => {
                Some((n, vr, true, i.attrs.min.map(f64::from), i.start.map(f64::from), i.attrs.max.map(f64::from)))
            }
            _ => None,
        }
    };
    md.model_variables.iter().filter_map(row).collect()
}

/// Values just outside `[min, max]` that the type can hold (none beyond ±f64::MAX or the i32 limits).
fn just_outside(integer: bool, min: f64, max: f64) -> Vec<f64> {
    let mut out = Vec::new();
    if integer {
        if max < i32::MAX as f64 {
            out.push(max + 1.0);
        }
        if min > i32::MIN as f64 {
            out.push(min - 1.0);
        }
    } else {
        let up = if max > 0.0 { max * (1.0 + 1e-9) } else { max + 1e-9 * (1.0 + max.abs()) };
        let down = if min < 0.0 { min * (1.0 + 1e-9) } else { min - 1e-9 * (1.0 + min.abs()) };
        for x in [up, down] {
            if x.is_finite() && !(min..=max).contains(&x) {
                out.push(x);
            }
        }
    }
    out
}

#[test]
fn every_parameter_of_every_fmu_declares_a_range_and_out_of_range_values_are_refused() {
    let fmus = packaged();
    assert!(fmus.len() >= 12, "packaged {fmus:?}");
    let mut missing = Vec::new();
    for f in &fmus {
        let id = f.file_stem().unwrap().to_string_lossy().into_owned();
        let md = model_description(f);
        let params = ranged_parameters(&md);
        for (name, _, _, min, start, max) in &params {
            match (min, start, max) {
                (Some(lo), Some(x), Some(hi)) if lo <= x && x <= hi => {}
                _ => missing.push(format!("{id}.{name}: min {min:?}, start {start:?}, max {max:?}")),
            }
        }
        let fmu = Fmu::open(f, "run");
        let mut refused = 0;
        for (name, vr, integer, min, _, max) in &params {
            let (Some(lo), Some(hi)) = (*min, *max) else { continue };
            for x in just_outside(*integer, lo, hi) {
                let env = Env::default();
                let i = fmu.instantiate(&format!("{id}_{name}"), &env);
                assert_eq!(i.setup(None), OK, "{id}: fmi2SetupExperiment");
                let set = if *integer {
                    let v = x as i32;
                    unsafe { (i.api().SetInteger)(i.c, vr, 1, &v) }
                } else {
                    i.set_real(*vr, x)
                };
                let status = if set == OK {
                    assert_eq!(unsafe { (i.api().EnterInitializationMode)(i.c) }, OK, "{id}.{name}");
                    unsafe { (i.api().ExitInitializationMode)(i.c) }
                } else {
                    set
                };
                assert_eq!(
                    status, ERROR,
                    "{id}.{name} = {x:e} outside [{lo:e}, {hi:e}] was not refused with fmi2Error"
                );
                let named =
                    env.messages().iter().any(|m| m.status == ERROR && m.message.contains(&format!("'{name}'")));
                assert!(named, "{id}.{name} = {x:e}: no error naming the parameter in the log:\n{}", env.text());
                refused += 1;
            }
        }
        assert!(refused > 0, "{id}: no parameter could be probed outside its range");
        eprintln!("{id}: {} Real/Integer parameters, all ranged; {refused} out-of-range values refused", params.len());
    }
    assert!(missing.is_empty(), "parameters without a complete range:\n{}", missing.join("\n"));
}
