//! Contact laws: pure functions of penetration `d` (positive = compressed) and its rate.
//!
//! Every unilateral law is exactly zero for `d <= 0` (so free play is free, not "almost free") and reaches its
//! nominal stiffness exactly at `d = eps`: in between, a quadratic knee makes the force C¹ and the stiffness
//! continuous, which keeps the explicit sub-steps accurate when a contact opens or closes. Each elastic law has
//! its potential so the energy can be audited.

/// Elastic unilateral spring with a C¹ knee over `eps`: 0 (d ≤ 0), k·d²/(2ε) (0 < d < ε), k·(d − ε/2) beyond.
#[inline]
pub fn knee(k: f64, eps: f64, d: f64) -> f64 {
    if d <= 0.0 {
        0.0
    } else if d < eps {
        0.5 * k * d * d / eps
    } else {
        k * (d - 0.5 * eps)
    }
}

/// Potential of [`knee`] (its integral from 0 to `d`).
pub fn knee_potential(k: f64, eps: f64, d: f64) -> f64 {
    if d <= 0.0 {
        0.0
    } else if d < eps {
        k * d * d * d / (6.0 * eps)
    } else {
        k * (0.5 * d * d - 0.5 * eps * d + eps * eps / 6.0)
    }
}

/// Smooth 0→1 contact indicator over `[0, eps]` (smoothstep): scales damping and side-bearing shear so they
/// vanish continuously at lift-off.
#[inline]
pub fn ramp(eps: f64, d: f64) -> f64 {
    if d <= 0.0 {
        0.0
    } else if d >= eps {
        1.0
    } else {
        let t = d / eps;
        t * t * (3.0 - 2.0 * t)
    }
}

/// Unilateral contact: knee spring plus damping that is faded in with the contact and clipped so the total
/// never pulls (no sticky contact on separation).
#[inline]
pub fn contact(k: f64, c: f64, eps: f64, d: f64, d_rate: f64) -> f64 {
    if d <= 0.0 {
        return 0.0;
    }
    (knee(k, eps, d) + c * d_rate * ramp(eps, d)).max(0.0)
}

/// Constant-contact side bearing, vertical elastic law: slope `k1` from lift-off to `d_knee`, then `k2` (rollers
/// touch); the lift-off corner is smoothed over `eps`, the roller knee over `w`.
#[inline]
pub fn side_bearing(k1: f64, k2: f64, d_knee: f64, eps: f64, w: f64, d: f64) -> f64 {
    knee(k1, eps, d) + knee(k2 - k1, w, d - d_knee)
}

/// Potential of [`side_bearing`].
pub fn side_bearing_potential(k1: f64, k2: f64, d_knee: f64, eps: f64, w: f64, d: f64) -> f64 {
    knee_potential(k1, eps, d) + knee_potential(k2 - k1, w, d - d_knee)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn knee_is_zero_open_c1_at_both_corners_and_exact_beyond() {
        let (k, e) = (2e8, 2e-5);
        assert_eq!(knee(k, e, -1e-3), 0.0);
        assert_eq!(knee(k, e, 0.0), 0.0);
        // C¹ at ε: value and slope from both sides
        let h = 1e-12;
        assert!((knee(k, e, e - h) - knee(k, e, e + h)).abs() < 1e-3);
        let s_lo = (knee(k, e, e - h) - knee(k, e, e - 2.0 * h)) / h;
        let s_hi = (knee(k, e, e + 2.0 * h) - knee(k, e, e + h)) / h;
        assert!((s_lo - k).abs() < 1e-3 * k && (s_hi - k).abs() < 1e-3 * k);
        assert_eq!(knee(k, e, 1e-3) - knee(k, e, 0.5e-3), k * 0.5e-3);
    }

    #[test]
    fn potentials_differentiate_to_the_forces() {
        for d in [-1e-4, 1e-6, 1.5e-5, 2.5e-5, 3e-3, 4.02e-3, 6e-3] {
            let h = 1e-9;
            let f = (side_bearing_potential(2.2e6, 4e8, 4e-3, 2e-5, 5e-5, d + h)
                - side_bearing_potential(2.2e6, 4e8, 4e-3, 2e-5, 5e-5, d - h))
                / (2.0 * h);
            let g = side_bearing(2.2e6, 4e8, 4e-3, 2e-5, 5e-5, d);
            assert!((f - g).abs() <= 1e-5 * g.abs().max(1.0), "d={d}: {f} vs {g}");
        }
    }

    #[test]
    fn damping_never_pulls() {
        assert_eq!(contact(1e8, 1e6, 2e-5, 1e-5, -10.0), 0.0);
        assert!(contact(1e8, 1e6, 2e-5, 1e-5, 10.0) > knee(1e8, 2e-5, 1e-5));
        assert_eq!(contact(1e8, 1e6, 2e-5, -1e-5, 10.0), 0.0);
    }
}
