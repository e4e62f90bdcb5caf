//! rr_linplant through its exported C symbols (what a master calls after dlsym) against the `linplant`
//! library's own `Plant::simulate` at the same non-default parameters: the thin crate must export exactly the
//! library's model, parameters included, and its steps must be the exact ZOH discretisation.
use fmi_export::testing::{check, Fmu};
use linplant::{vr, LinPlant, Params, Plant, N_IN, N_OUT};

#[test]
fn exported_steps_equal_the_library_plant() {
    let api = fmi_export::linked_fmu!(rr_linplant);
    // Not the defaults, so a crate that ignored its parameters would fail.
    let p = Params { seed: 11, n_modes: 5, f1: 2.0, f2: 25.0, zeta: 0.05 };
    let h = 0.004;
    let n = 500;
    let mut fmu = Fmu::initialized::<LinPlant>(&api, None, |f| {
        check(f.set_integer(&[vr::SEED, vr::N_MODES], &[p.seed as i32, p.n_modes as i32]), "fmi2SetInteger")?;
        check(f.set_real(&[vr::F1, vr::F2, vr::ZETA], &[p.f1, p.f2, p.zeta]), "fmi2SetReal")
    })
    .expect("rr_linplant initialised");
    // Drives: a different sine per input (0.5..3 Hz, well inside the band), deterministic.
    let u: Vec<Vec<f64>> = (0..N_IN)
        .map(|j| {
            (0..n).map(|k| 1e-3 * (2.0 * std::f64::consts::PI * (0.5 + 0.5 * j as f64) * k as f64 * h).sin()).collect()
        })
        .collect();
    let want = Plant::new(p, h).unwrap().simulate(&u);
    let in_vr: Vec<u32> = (0..N_IN as u32).map(|j| vr::U1 + j).collect();
    let out_vr: Vec<u32> = (0..N_OUT as u32).map(|i| vr::Y1 + i).collect();
    // The drive excites the plant (a response of zero would make the comparison below empty).
    let peak = want.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(peak > 1e-4, "peak response {peak} m/s2");
    let mut y = vec![0.0; N_OUT];
    for k in 0..n {
        let uk: Vec<f64> = u.iter().map(|c| c[k]).collect();
        assert_eq!(fmu.master_step(&in_vr, &uk, k as f64 * h, h, &out_vr, &mut y), 0, "step {k}");
        for i in 0..N_OUT {
            // Same equations in the same order: equal to rounding of the largest value.
            assert!(
                (y[i] - want[i][k]).abs() <= 1e-12 * peak,
                "y{} after step {k}: FMU {} vs library {}",
                i + 1,
                y[i],
                want[i][k]
            );
        }
    }
}
