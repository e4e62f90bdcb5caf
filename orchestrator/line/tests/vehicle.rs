//! The vehicle model against hand calculations: rest state, nest static deflection, bounce frequency,
//! wedge friction decrement, and the energy balance of a nest-and-wedge free decay.
mod common;
use line::params::{implicit_friction, nest_deflection, nest_force, wedge_friction, BogieParams};
use line::track::{Track, TrackSettings};
use line::vehicle::{Vehicle, VehicleSettings};
use std::f64::consts::PI;

fn ideal_track() -> Track {
    let s = TrackSettings {
        irregularity_scale: 0.0,
        joint_depth_m: 0.0,
        switch_dip_m: 0.0,
        switch_lateral_m: 0.0,
        ..TrackSettings::default()
    };
    Track::new(&s, 1).expect("track")
}

/// Runs the vehicle on ideal track at `v` for `seconds`, returning the body's rigid z at the A plate.
fn run(veh: &mut Vehicle, v: f64, seconds: f64, h: f64) -> Vec<f64> {
    let mut track = ideal_track();
    let mut z = Vec::new();
    let n = (seconds / h) as usize;
    for i in 0..n {
        let x = 10.0 + v * i as f64 * h;
        track.cover(x - 8.0, x + 8.0);
        veh.substep(h, x, v, &track, 0.0, 0.0);
        z.push(veh.body_plate_z(0));
    }
    z
}

fn rigid_settings() -> VehicleSettings {
    // Rigid body (no flexible modes integrated) without perturbation: the hand calculation's model.
    let mut s = VehicleSettings { max_mode_hz: 0.0, ..VehicleSettings::default() };
    s.perturbation.enabled = false;
    s
}

#[test]
fn nest_static_deflection_equals_the_two_stage_hand_calculation() {
    let veh = Vehicle::new(&rigid_settings()).expect("vehicle");
    let p = &veh.p;
    let g = 9.80665;
    let m_body = veh.body.mass;
    let load = (0.5 * m_body * g + p.bolster_mass * g) / 2.0;
    assert!(load > p.nest_outer_k * p.nest_inner_gap, "loaded car: both stages carry");
    let hand = p.nest_inner_gap + (load - p.nest_outer_k * p.nest_inner_gap) / (p.nest_outer_k + p.nest_inner_k);
    assert!((veh.rest.nest_deflection - hand).abs() < 1e-6, "rest {} vs hand {hand}", veh.rest.nest_deflection);
    assert!((veh.rest.nest_load - load).abs() < 1e-6 * load);
    // Loaded C70E (84.8 t body): ≈ 48 mm, the K6 loaded figure.
    assert!((0.040..0.056).contains(&hand), "{hand}");
    assert!((nest_force(p, nest_deflection(p, load)) - load).abs() < 1e-6 * load);
}

#[test]
fn vehicle_at_rest_on_ideal_track_stays_at_rest() {
    let mut s = VehicleSettings::default();
    s.max_mode_hz = 60.0;
    let mut veh = Vehicle::new(&s).expect("vehicle");
    let z = run(&mut veh, 25.0, 5.0, 4e-4);
    let worst = z.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(worst < 1e-9, "body moved {worst:e} m");
    let mut out = Vec::new();
    veh.outputs(2e-3, 0.0, &mut out);
    for (k, v) in out.iter().take(12).enumerate() {
        assert!(v.abs() < 1e-6, "channel {k}: acceleration {v:e}");
    }
}

#[test]
fn bounce_frequency_equals_the_hand_calculation() {
    let mut s = rigid_settings();
    s.bogie.wedge_relative_friction = 0.0;
    s.bogie.wedge_lateral_friction = 0.0;
    s.bogie.center_plate_friction = 0.0;
    let mut veh = Vehicle::new(&s).expect("vehicle");
    let p = veh.p.clone();
    // Sprung: body + bolsters on, per bogie, two nests (loaded stage) in series with four adapters and four
    // wheel–rail springs; plate rim (4 points) and side bearings in parallel above the nests, in series.
    let k_nest = 2.0 * (p.nest_outer_k + p.nest_inner_k);
    let k_top = 4.0 * p.center_plate_k + 2.0 * p.side_bearing_k;
    let k_bogie = 1.0 / (1.0 / k_top + 1.0 / k_nest + 1.0 / (4.0 * p.primary_kz) + 1.0 / (4.0 * veh.rest.contact_k));
    let m = veh.body.mass + 2.0 * p.bolster_mass;
    let f_hand = (2.0 * k_bogie / m).sqrt() / (2.0 * PI);
    veh.displace_body_z(-0.005);
    let h = 4e-4;
    let z = run(&mut veh, 25.0, 6.0, h);
    // Period from the upward zero crossings (linear interpolation).
    let mut cross = Vec::new();
    for i in 1..z.len() {
        if z[i - 1] < 0.0 && z[i] >= 0.0 {
            cross.push((i as f64 - 1.0 + z[i - 1] / (z[i - 1] - z[i])) * h);
        }
    }
    assert!(cross.len() >= 8, "{} crossings", cross.len());
    let f_sim = (cross.len() - 1) as f64 / (cross[cross.len() - 1] - cross[0]);
    assert!((f_sim / f_hand - 1.0).abs() < 0.01, "bounce {f_sim:.4} Hz vs hand {f_hand:.4} Hz");
    assert!((2.0..3.2).contains(&f_hand), "loaded bounce {f_hand} Hz");
}

#[test]
fn wedges_give_the_relative_friction_decrement() {
    // Coulomb damping of the bounce: per cycle the body's amplitude drops by 4 F_f / k_nest, F_f = φ · nest
    // load (energy: the friction works over the nest's share of the stroke; the nest-load variation ±k x
    // works in opposite senses in the two halves of a cycle and cancels).
    let mut s = rigid_settings();
    s.bogie.center_plate_friction = 0.0;
    s.bogie.primary_cz = 0.0;
    s.bogie.wheel_rail_c = 0.0;
    let mut veh = Vehicle::new(&s).expect("vehicle");
    let p = veh.p.clone();
    veh.displace_body_z(-0.025);
    let z = run(&mut veh, 25.0, 3.0, 2e-4);
    let mut peaks = Vec::new();
    for i in 1..z.len() - 1 {
        if (z[i] - z[i - 1]) * (z[i + 1] - z[i]) < 0.0 && z[i].abs() > 2e-3 {
            peaks.push(z[i].abs());
        }
    }
    peaks.insert(0, 0.025);
    assert!(peaks.len() >= 4, "{peaks:?}");
    let expected = 4.0 * p.wedge_relative_friction * veh.rest.nest_load / (p.nest_outer_k + p.nest_inner_k);
    for w in peaks.windows(3).take(2) {
        let d = w[0] - w[2];
        assert!((d / expected - 1.0).abs() < 0.03, "decrement per cycle {d:.5} m vs {expected:.5} m (peaks {peaks:?})");
    }
}

#[test]
fn nest_and_wedge_free_decay_balances_energy() {
    // A quarter car on one nest with its wedge, integrated with the vehicle's scheme (explicit elastic force,
    // implicit smoothed Coulomb): the mechanical energy lost equals the friction work to 0.5 % of E0.
    let p = BogieParams::default();
    let m = 21_500.0;
    let g = 9.80665;
    let load = m * g;
    let d0 = nest_deflection(&p, load);
    let energy_nest = |d: f64| {
        // ∫ F dδ from d0 (Simpson, 200 panels).
        let n = 200;
        let hh = (d - d0) / n as f64;
        (0..=n)
            .map(|i| {
                (if i == 0 || i == n {
                    1.0
                } else if i % 2 == 1 {
                    4.0
                } else {
                    2.0
                }) * nest_force(&p, d0 + i as f64 * hh)
            })
            .sum::<f64>()
            * hh
            / 3.0
    };
    let (mut x, mut v) = (0.02, 0.0); // x: compression beyond rest
    let e = |x: f64, v: f64| 0.5 * m * v * v + energy_nest(d0 + x) - load * x;
    let e0 = e(x, v);
    let h = 4e-4;
    let mut work = 0.0;
    for _ in 0..5000 {
        let f = -nest_force(&p, d0 + x) + load; // on the mass, compression positive downward
        v += h * f / m;
        let (fw, dfw) = wedge_friction(p.wedge_relative_friction, p.wedge_v0, nest_force(&p, d0 + x), v);
        let fi = implicit_friction(fw, dfw, h, 1.0 / m);
        v += h * fi / m;
        work += -fi * v * h;
        x += h * v;
    }
    let e1 = e(x, v);
    assert!(e0 - e1 > 0.5 * e0, "the wedge must take most of the energy: {e0} -> {e1}");
    let err = (e0 - e1 - work).abs() / e0;
    assert!(err < 5e-3, "energy balance: lost {:.3} J, friction work {work:.3} J (E0 {e0:.3} J)", e0 - e1);
}
