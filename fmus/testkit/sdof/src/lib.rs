//! The exact step of `m·x'' + c·x' + k·x = f0 + f1·τ` shared by the master test FMUs `rr_mass` and
//! `rr_coupler`. A plain library crate: an FMU crate must not depend on another FMU crate (their `fmi2*`
//! symbols would meet in one link once Cargo unifies features; docs/fmi-export.md).
/// Exact solution of `m x'' + c x' + k x = f0 + f1·τ` from `(x0, v0)` after time `t`; `m > 0`, `k > 0`, `c >= 0`.
///
/// Particular solution `A + Bτ` (`B = f1/k`, `A = (f0 − cB)/k`); the homogeneous part `y = x − x_p` solves
/// `y'' + 2αy' + ω0²y = 0` as `y = e^{−αt}(y0·C + (y0' + αy0)·S)` with `C'' = ΔC`, `S'' = ΔS`, `Δ = α² − ω0²`
/// (cos/sin, cosh/sinh, or their series near critical damping).
#[allow(clippy::too_many_arguments)]
pub fn affine(m: f64, c: f64, k: f64, x0: f64, v0: f64, f0: f64, f1: f64, t: f64) -> (f64, f64) {
    let b = f1 / k;
    let a = (f0 - c * b) / k;
    let y0 = x0 - a;
    let yd0 = v0 - b;
    let alpha = c / (2.0 * m);
    let w0sq = k / m;
    let delta = alpha * alpha - w0sq;
    let z = delta * t * t;
    let (cc, ss) = if z.abs() < 1e-6 {
        (1.0 + z / 2.0 + z * z / 24.0 + z * z * z / 720.0, t * (1.0 + z / 6.0 + z * z / 120.0 + z * z * z / 5040.0))
    } else if delta < 0.0 {
        let wd = (-delta).sqrt();
        ((wd * t).cos(), (wd * t).sin() / wd)
    } else {
        let l = delta.sqrt();
        ((l * t).cosh(), (l * t).sinh() / l)
    };
    let e = (-alpha * t).exp();
    let y = e * (y0 * cc + (yd0 + alpha * y0) * ss);
    let yd = e * (yd0 * cc - (alpha * yd0 + w0sq * y0) * ss);
    (y + a + b * t, yd + b)
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn matches_the_ode() {
        // residual of m x'' + c x' + k x − f(t) by central differences of the closed form
        let (m, c, k, f0, f1) = (2.0, 0.7, 300.0, 1.5, -4.0);
        let x = |t: f64| affine(m, c, k, 0.01, -0.2, f0, f1, t);
        for &t in &[0.01, 0.1, 0.37] {
            let h = 1e-4;
            let (xm, _) = x(t - h);
            let (x0, v0) = x(t);
            let (xp, _) = x(t + h);
            let acc = (xp - 2.0 * x0 + xm) / (h * h);
            let r = m * acc + c * v0 + k * x0 - (f0 + f1 * t);
            assert!(r.abs() < 1e-4, "residual {r} at t={t}");
            assert!(((xp - xm) / (2.0 * h) - v0).abs() < 1e-6);
        }
        assert_eq!(x(0.0), (0.01, -0.2));
    }
}
