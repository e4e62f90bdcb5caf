//! Closed-loop frequency responses against the linearised valve–cylinder–mass–controller model, derived here
//! by hand (Merritt's linearisation about null, mid-stroke): displacement control 0.5–30 Hz and force control
//! at 5 Hz on a stiff load.
mod common;
use actuator::{Class, Params};
use common::*;
use std::f64::consts::PI;

/// Quantities of the linear model shared by both loops.
struct Lin {
    s: Cx,
    gv: Cx,
    kq: f64,
    /// (V_t/(4β)) s + C_il: the oil column's compliance-plus-leakage admittance per unit load pressure.
    col: Cx,
}

fn lin(p: &Params, f: f64) -> Lin {
    let w = 2.0 * PI * f;
    let s = Cx(0.0, w);
    let wv = 2.0 * PI * p.f_valve;
    let gv = Cx::re(wv * wv) / (s * s + 2.0 * p.zeta_valve * wv * s + Cx::re(wv * wv));
    // Kv from the rating (Q_rated at dp_rated total, half per metering edge); flow gain at null with both
    // chambers at (p_s + p_t)/2.
    let kv = p.q_rated / (0.5 * p.dp_rated).sqrt();
    let pm = 0.5 * (p.p_s + p.p_t);
    let kq = kv * sqrt_s(p.p_s - pm, p.dp_eps);
    let v_t = 2.0 * (p.v_dead + p.area * p.stroke);
    let col = (v_t / (4.0 * p.beta)) * s + Cx::re(p.c_leak);
    Lin { s, gv, kq, col }
}

/// y/r of displacement control on a free mass m (Coulomb friction excluded: not linearisable at a sweep).
fn expected_displacement(p: &Params, m: f64, f: f64) -> Cx {
    let Lin { s, gv, kq, col } = lin(p, f);
    let a = p.area;
    let kv = p.q_rated / (0.5 * p.dp_rated).sqrt();
    let v_max = kv * (0.5 * (p.p_s - p.p_t)).sqrt() / a;
    let wd = 2.0 * PI * p.f_d;
    let whp = 2.0 * PI * p.f_hp;
    let one = Cx::re(1.0);
    let mech = m * (s * s) + p.b_visc * s; // m s² + b s
                                           // Y/Xv from  col·P_L = Kq X_v − A s Y  and  mech·Y = A P_L.
    let gh = Cx::re(kq * a) / (col * mech + (a * a) * s);
    let dfilt = wd * s / (s + Cx::re(wd));
    let c_pid = (1.0 / v_max) * (Cx::re(p.kp) + Cx::re(p.ki) / s + p.kd * dfilt);
    let c_ff = (p.kff / v_max) * dfilt;
    let c_dp = (p.kdp / (p.p_s - p.p_t)) * (s / (s + Cx::re(whp))) * ((1.0 / a) * mech);
    let l = gh * gv;
    l * (c_pid + c_ff) / (one + l * (c_pid + c_dp))
}

/// F/F_ref of force control on a mass m on a spring k to ground.
fn expected_force(p: &Params, m: f64, k: f64, f: f64) -> Cx {
    let Lin { s, gv, kq, col } = lin(p, f);
    let a = p.area;
    let f_max = (p.p_s - p.p_t) * a;
    let zl = m * (s * s) + Cx::re(k); // load: Z_L·Y = F
                                      // F = A P_L − b s Y, Y = F/Z_L, col·P_L = Kq X_v − A s Y, with the spool command
                                      // u = C(s)(F_ref − F) + kvf·sY/v_max (rod-velocity compensation, X_v = G_v U):
                                      // F·[(1 + b s/Z_L)·col + A² s (1 − ρ kvf G_v)/Z_L + A Kq G_v C] = A Kq G_v C F_ref, ρ = Kq/(A v_max) ≈ 1.
    let one = Cx::re(1.0);
    let kv = p.q_rated / (0.5 * p.dp_rated).sqrt();
    let v_max = kv * (0.5 * (p.p_s - p.p_t)).sqrt() / a;
    let rho = kq / (a * v_max);
    let gf = Cx::re(a * kq) / ((one + p.b_visc * s / zl) * col + (a * a) * s * (one - (rho * p.kvf) * gv) / zl);
    let c = (1.0 / f_max) * (Cx::re(p.kpf) + Cx::re(p.kif) / s);
    let l = gf * gv * c;
    l / (one + l)
}

/// Simulated steady-state response phasor out/in at f: sine of amplitude `amp` from rest, settle, then an
/// integer number of periods.
fn measure(rig: &mut Rig, f: f64, amp: f64, force_out: bool) -> Cx {
    let dt = 5e-5;
    let settle: f64 = if f < 5.0 { 6.0 } else { 3.0 };
    let periods = (1.0 * f).ceil().max(2.0);
    let n_settle = (settle / dt).round() as usize;
    let n_meas = (periods / f / dt).round() as usize;
    let w = 2.0 * PI * f;
    let r = move |t: f64| amp * (w * t).sin();
    let (mut rin, mut out) = (Vec::new(), Vec::new());
    for i in 0..n_settle + n_meas {
        if i >= n_settle {
            rin.push(r(rig.t));
            out.push(if force_out { rig.force() } else { rig.y });
        }
        rig.step(dt, &r);
    }
    phasor(&out, dt, f) / phasor(&rin, dt, f)
}

#[test]
fn displacement_loop_matches_linearised_closed_loop_0_5_to_30_hz() {
    let mut p = Class::Vertical.params();
    p.f_coulomb = 0.0;
    for (m, amp) in [(2_500.0, 2e-4), (25_000.0, 5e-5)] {
        for f in [0.5, 1.0, 2.0, 5.0, 10.0, 15.0, 20.0, 25.0, 30.0] {
            let mut rig = Rig::new(p, m, 0.0, 0.0);
            let h = measure(&mut rig, f, amp, false);
            let e = expected_displacement(&p, m, f);
            let (dg, dph) = (h.db() - e.db(), wrap(h.arg() - e.arg()).to_degrees());
            eprintln!(
                "m={m:>6} f={f:>4} Hz: sim {:+7.3} dB {:+8.2}°, linear {:+7.3} dB {:+8.2}° (Δ {dg:+.3} dB {dph:+.2}°)",
                h.db(),
                h.arg().to_degrees(),
                e.db(),
                e.arg().to_degrees()
            );
            assert!(dg.abs() < 0.5, "m={m} f={f}: gain differs by {dg} dB");
            assert!(dph.abs() < 5.0, "m={m} f={f}: phase differs by {dph}°");
        }
    }
}

#[test]
fn force_control_tracks_5hz_on_stiff_load() {
    // Coupler preset (the force-controlled actuator) pushing a stiff load: a 5e8 N/m spring to ground (the
    // load bar's order) through 200 kg of rod end and fixture; command ±1 MN at 5 Hz (≈ 30 % of the rating).
    // With a heavier load mass the mode of that mass between oil column and spring (170 Hz at 2 t) is
    // destabilised by these gains (docs/actuator.md, "Force control").
    let (m, k, amp, f) = (200.0, 5e8, 1.0e6, 5.0);
    let mut p = Class::Coupler.params();
    // With the default (Coulomb) friction: the stated tracking error.
    let mut rig = Rig::new(p, m, k, 0.0);
    let h = measure(&mut rig, f, amp, true);
    eprintln!(
        "force 5 Hz with friction: |F/F_ref| = {:+.3} dB, phase {:+.2}°, |1 - F/F_ref| = {:.3}",
        h.db(),
        h.arg().to_degrees(),
        (Cx::re(1.0) - h).abs()
    );
    // Stated error: amplitude within 1 dB and phase lag below 10°, i.e. |1 − F/F_ref| < 0.2.
    assert!(h.db().abs() < 1.0, "gain {} dB", h.db());
    assert!(h.arg().to_degrees().abs() < 10.0, "phase {}°", h.arg().to_degrees());
    assert!((Cx::re(1.0) - h).abs() < 0.2);
    // Without Coulomb friction and at small amplitude (±50 kN: load pressure ≪ p_s, where the linearisation
    // about null holds) the simulated loop is the linearised one.
    p.f_coulomb = 0.0;
    for f in [1.0, 2.0, 5.0, 10.0] {
        let mut rig = Rig::new(p, m, k, 0.0);
        let h = measure(&mut rig, f, 5e4, true);
        let e = expected_force(&p, m, k, f);
        let (dg, dph) = (h.db() - e.db(), wrap(h.arg() - e.arg()).to_degrees());
        eprintln!(
            "force f={f} Hz: sim {:+.3} dB {:+.2}°, linear {:+.3} dB {:+.2}°",
            h.db(),
            h.arg().to_degrees(),
            e.db(),
            e.arg().to_degrees()
        );
        assert!(dg.abs() < 0.5 && dph.abs() < 5.0, "f={f}: Δ {dg} dB {dph}°");
    }
}

/// RMS residual of F after removing its 5 Hz component (and mean), as a fraction of `amp`, over the windows
/// 1.2–1.6 s and 1.6–2.0 s of a run of the coupler's force loop with the command `amp·sin(2π·5 t)` on a mass m on
/// a spring k to ground (m = 1e30: the rod is blocked). A stable loop leaves a decaying transient and the
/// nonlinearity's harmonics; an unstable one a growing (then spool-limited) oscillation.
fn force_residual(p: Params, m: f64, k: f64, amp: f64) -> (f64, f64) {
    let w = 2.0 * PI * 5.0;
    let dt = 2.5e-5;
    let mut rig = Rig::new(p, m, k, 0.0);
    let r = move |t: f64| amp * (w * t).sin();
    let mut win: [(Vec<f64>, Vec<f64>); 2] = Default::default();
    while rig.t < 2.0 {
        rig.step(dt, &r);
        if rig.t >= 1.2 {
            let i = usize::from(rig.t >= 1.6);
            win[i].0.push(rig.t);
            win[i].1.push(rig.force());
        }
    }
    let fit = |ts: &[f64], fs: &[f64]| {
        // Least squares on [sin, cos, 1] (normal equations, 3×3 by Cramer's rule).
        let basis = |t: f64| [(w * t).sin(), (w * t).cos(), 1.0];
        let mut a = [[0.0; 3]; 3];
        let mut b = [0.0; 3];
        for (&t, &y) in ts.iter().zip(fs) {
            let e = basis(t);
            for i in 0..3 {
                b[i] += e[i] * y;
                for j in 0..3 {
                    a[i][j] += e[i] * e[j];
                }
            }
        }
        let det = |m: &[[f64; 3]; 3]| {
            m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
                + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
        };
        let d = det(&a);
        let c: Vec<f64> = (0..3)
            .map(|k| {
                let mut m = a;
                for i in 0..3 {
                    m[i][k] = b[i];
                }
                det(&m) / d
            })
            .collect();
        let ss: f64 = ts
            .iter()
            .zip(fs)
            .map(|(&t, &y)| {
                let e = basis(t);
                let r = y - (c[0] * e[0] + c[1] * e[1] + c[2] * e[2]);
                r * r
            })
            .sum();
        (ss / ts.len() as f64).sqrt() / amp
    };
    (fit(&win[0].0, &win[0].1), fit(&win[1].0, &win[1].1))
}

/// Stable: the residual is still decaying (by ≥ 20 % over 0.4 s), or it is steady (the periodic harmonics of
/// the flow law's nonlinearity) and below 1 % of the amplitude.
fn decaying((early, late): (f64, f64)) -> bool {
    late < 0.8 * early || (late < 0.01 && late <= 1.05 * early)
}

#[test]
fn coupler_force_loop_is_stable_with_gain_margin_on_stiff_loads() {
    // Loads the coupler can see (docs/actuator.md "Force loop"): the 2 t / 5e8 N/m case that limit-cycled at
    // 170 Hz with the former gains, the 450 kg draft gear on 1e9 N/m, the loaded body (85 t) on the
    // compliance of body and load bar (4.5e8 N/m), and a blocked rod. The linear analysis of the preset
    // (fmus/actuator/tools/force_loop_margin.py) gives a gain margin of 2.4, the least on the blocked rod and 85 t. Checked here on the
    // nonlinear model with Coulomb friction off (the analysis leaves it out; it only adds damping): stable at
    // the preset gains and with kpf and kif doubled, unstable on the blocked rod at 3×, and the former gains
    // unstable on 2 t / 5e8 N/m. ±100 kN keeps the load pressure near null, where the analysis holds. Window
    // 1.2–2.0 s, the transient of the 85 t mode (11.6 Hz, ζ ≈ 0.035) decays slowly: stable = still decaying.
    let mut p = Class::Coupler.params();
    p.f_coulomb = 0.0;
    let amp = 1e5;
    let scaled = |g: f64| {
        let mut q = p;
        q.kpf *= g;
        q.kif *= g;
        q
    };
    let loads: [(&str, f64, f64); 4] = [
        ("2 t on 5e8 N/m", 2000.0, 5e8),
        ("450 kg on 1e9 N/m", 450.0, 1e9),
        ("85 t on 4.5e8 N/m", 85_000.0, 4.5e8),
        ("blocked rod", 1e30, 0.0),
    ];
    for (label, m, k) in loads {
        for g in [1.0, 2.0] {
            let res = force_residual(scaled(g), m, k, amp);
            eprintln!(
                "coupler force loop, {label}, gains ×{g}: residual {:.2e} → {:.2e} of the 5 Hz amplitude",
                res.0, res.1
            );
            assert!(decaying(res), "{label}, gains ×{g}: residual {res:?} (not decaying: unstable)");
        }
    }
    let res = force_residual(scaled(3.0), 1e30, 0.0, amp).1;
    eprintln!("coupler force loop, blocked rod, gains ×3 (beyond the 2.4 margin): residual {res:.2e}");
    assert!(res > 0.1, "the linear analysis predicts instability at 3× on a blocked rod: residual {res}");
    let mut old = p;
    (old.kpf, old.kif, old.kvf) = (20.0, 200.0, 0.0);
    let res = force_residual(old, 2000.0, 5e8, amp).1;
    eprintln!("former coupler gains (kpf 20, kif 200, no compensation) on 2 t / 5e8 N/m: residual {res:.2e}");
    assert!(res > 0.1, "the former gains are unstable here (gain margin 0.2): residual {res}");
    // With Coulomb friction (preset): still stable at the preset gains; what remains are the harmonics of the
    // friction reversal at each velocity zero crossing (F_c = 10.5 kN against the ±100 kN command).
    for (label, m, k) in loads {
        let res = force_residual(Class::Coupler.params(), m, k, amp).1;
        eprintln!("coupler force loop with Coulomb friction, {label}: residual {res:.2e}");
        assert!(res < 0.05, "{label} with friction: residual {res}");
    }
}
