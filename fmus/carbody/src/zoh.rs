//! Exact zero-order-hold discretisation of one modal equation q̈ + c q̇ + ω² q = f with f held over the step:
//! `[q, v](t + h) = Φ [q, v](t) + Γ f`. Φ and Γ are the blocks of exp(A h) for the augmented system
//! [q, v, f]' = [[0, 1, 0], [−ω², −c, 1], [0, 0, 0]] [q, v, f], computed by scaling and squaring of its Taylor
//! series. One formula for every regime (rigid ω = 0, under-, critically and over-damped, ωh ≫ 1) without the
//! cancellation of the closed form (1 − Φ₁₁)/ω² at small ωh.

/// Φ (row-major 2×2) and Γ (2) of one step of size `h`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Zoh {
    pub phi: [[f64; 2]; 2],
    pub gamma: [f64; 2],
}

type M3 = [[f64; 3]; 3];

fn mul(a: &M3, b: &M3) -> M3 {
    let mut c = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            c[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
        }
    }
    c
}

fn expm(a: &M3) -> M3 {
    let norm = a.iter().map(|r| r.iter().map(|x| x.abs()).sum::<f64>()).fold(0.0, f64::max);
    // Scale to ‖A/2^s‖ ≤ 1/2: 20 Taylor terms then leave a remainder below 1e-25.
    let s = if norm > 0.5 { (norm / 0.5).log2().ceil() as i32 } else { 0 };
    let scale = 0.5f64.powi(s);
    let b: M3 = std::array::from_fn(|i| std::array::from_fn(|j| a[i][j] * scale));
    let mut e: M3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let mut term = e;
    for k in 1..=20 {
        term = mul(&term, &b);
        for i in 0..3 {
            for j in 0..3 {
                term[i][j] /= k as f64;
                e[i][j] += term[i][j];
            }
        }
    }
    for _ in 0..s {
        e = mul(&e, &e);
    }
    e
}

impl Zoh {
    /// `omega2` = ω² ≥ 0 (rad²/s²), `c` = 2ζω ≥ 0 (1/s), `h` > 0 (s).
    pub fn new(omega2: f64, c: f64, h: f64) -> Zoh {
        if omega2 > 0.0 {
            // Balanced variables (ωq, v, f/ω) keep the entries of A h of order ωh, so squaring loses nothing
            // to the spread between ω²h and h.
            let w = omega2.sqrt();
            let a = [[0.0, w * h, 0.0], [-w * h, -c * h, w * h], [0.0, 0.0, 0.0]];
            let e = expm(&a);
            Zoh { phi: [[e[0][0], e[0][1] / w], [e[1][0] * w, e[1][1]]], gamma: [e[0][2] / omega2, e[1][2] / w] }
        } else {
            let a = [[0.0, h, 0.0], [0.0, -c * h, h], [0.0, 0.0, 0.0]];
            let e = expm(&a);
            Zoh { phi: [[e[0][0], e[0][1]], [e[1][0], e[1][1]]], gamma: [e[0][2], e[1][2]] }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Closed-form under-damped response from (q0, v0) under constant f.
    fn analytic(w2: f64, zeta: f64, q0: f64, v0: f64, f: f64, t: f64) -> (f64, f64) {
        let w = w2.sqrt();
        let s = zeta * w;
        let wd = w * (1.0 - zeta * zeta).sqrt();
        let (x0, qs) = (q0 - f / w2, f / w2);
        let e = (-s * t).exp();
        let (sn, cs) = (wd * t).sin_cos();
        let q = qs + e * (x0 * cs + (v0 + s * x0) / wd * sn);
        let v = e * (v0 * cs - (w2 * x0 + s * v0) / wd * sn);
        (q, v)
    }

    #[test]
    fn matches_the_closed_form_across_regimes() {
        for (f_hz, zeta, h) in
            [(2.7, 0.02, 2.5e-4), (200.0, 0.01, 2.5e-4), (5000.0, 0.01, 2.5e-4), (20.0, 0.3, 1e-2), (0.5, 0.0, 1e-3)]
        {
            let w2 = (2.0 * std::f64::consts::PI * f_hz as f64).powi(2);
            let z = Zoh::new(w2, 2.0 * zeta * w2.sqrt(), h);
            let (q0, v0, f) = (1e-3, -0.2, 3.0);
            let (q, v) = analytic(w2, zeta, q0, v0, f, h);
            let qn = z.phi[0][0] * q0 + z.phi[0][1] * v0 + z.gamma[0] * f;
            let vn = z.phi[1][0] * q0 + z.phi[1][1] * v0 + z.gamma[1] * f;
            let scale_q = q0.abs() + v0.abs() / w2.sqrt() + f / w2;
            let scale_v = v0.abs() + q0.abs() * w2.sqrt() + f / w2.sqrt();
            assert!((qn - q).abs() <= 1e-13 * scale_q, "{f_hz} Hz: q {qn} vs {q}");
            assert!((vn - v).abs() <= 1e-13 * scale_v, "{f_hz} Hz: v {vn} vs {v}");
        }
    }

    #[test]
    fn rigid_mode_is_the_exact_double_integrator() {
        let h = 2.5e-4;
        let z = Zoh::new(0.0, 0.0, h);
        assert_eq!(z.phi, [[1.0, h], [0.0, 1.0]]);
        assert!((z.gamma[0] - h * h / 2.0).abs() <= 1e-20 && (z.gamma[1] - h).abs() <= 1e-19);
        // With a dashpot only: v(h) = f/c (1 − e^{−ch}).
        let c = 3.0;
        let z = Zoh::new(0.0, c, 0.1);
        assert!((z.gamma[1] - (1.0 - (-c * 0.1f64).exp()) / c).abs() < 1e-16);
    }

    #[test]
    fn tiny_omega_has_no_cancellation() {
        // ω h = 1e-8: the closed form (1 − Φ₁₁)/ω² would lose all digits.
        let h = 2.5e-4;
        let w = 1e-8 / h;
        let z = Zoh::new(w * w, 0.0, h);
        assert!((z.gamma[0] / (h * h / 2.0) - 1.0).abs() < 1e-14, "{}", z.gamma[0]);
    }
}
