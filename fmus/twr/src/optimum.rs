//! The best any drive can do on an unreachable target: the per-line least-squares optimum.
//!
//! For a linear plant with FRF `H(f)` (n_out × n_in, n_out > n_in) and a target `Y`, the drive that
//! minimises the error energy solves, on every DFT line of the whole record, `min_u ‖Y_k − H(f_k)·u‖₂`;
//! its residual `E_k = (I − H H⁺)·Y_k` is the smallest error of every channel *jointly* (in the summed
//! energy; no drive makes every channel better at once). The RMS of its inverse DFT per channel,
//! relative to the target channel's RMS, is what an iteration on an independent random target should
//! approach (within 5 % of the least-squares optimum). Used by the tests of the library and
//! of `railrig iterate`; exact for the analytic `H`, so it is a reference independent of any estimate.
use crate::error::{input, TwrError};
use crate::la;
use crate::C64;
use rustfft::FftPlanner;

/// Relative RMS of the least-squares residual per target channel (`RMS(e_c)/RMS(y_c)`).
///
/// `y[channel][sample]` at interval `dt`; `h(f)` returns the row-major `n_out × n_in` FRF at `f` Hz
/// (`n_out = y.len()`). Solved per line with an SVD pseudo-inverse (singular values below 1e-12·s_max
/// dropped, so a rank-deficient line still has its minimum-norm optimum).
pub fn ls_residual(y: &[Vec<f64>], dt: f64, n_in: usize, h: impl Fn(f64) -> Vec<C64>) -> Result<Vec<f64>, TwrError> {
    let n_out = y.len();
    let len = y.first().map_or(0, Vec::len);
    if n_out == 0 || len < 2 || n_in == 0 {
        return input("least-squares optimum: need at least one channel of two samples and one drive");
    }
    if y.iter().any(|c| c.len() != len) {
        return input("least-squares optimum: target channels differ in length");
    }
    if y.iter().any(|c| c.iter().any(|v| !v.is_finite())) {
        return Err(TwrError::NonFinite("least-squares optimum: the target holds NaN or infinite samples".into()));
    }
    let mut pl = FftPlanner::new();
    let fwd = pl.plan_fft_forward(len);
    let inv = pl.plan_fft_inverse(len);
    let mut spec: Vec<Vec<C64>> = y.iter().map(|c| c.iter().map(|&v| C64::new(v, 0.0)).collect()).collect();
    spec.iter_mut().for_each(|s| fwd.process(s));
    let mut res = vec![vec![C64::default(); len]; n_out];
    for k in 0..=len / 2 {
        let f = k as f64 / (len as f64 * dt);
        let hk = h(f);
        if hk.len() != n_out * n_in {
            return input(format!(
                "least-squares optimum: H({f} Hz) has {} entries, expected {n_out}×{n_in}",
                hk.len()
            ));
        }
        let (pinv, _) =
            la::pinv(&hk, n_out, n_in, 1e-12).ok_or_else(|| TwrError::Linalg { f_hz: f, what: "SVD of H".into() })?;
        let yk: Vec<C64> = spec.iter().map(|s| s[k]).collect();
        let u: Vec<C64> = (0..n_in).map(|i| (0..n_out).map(|o| pinv[i * n_out + o] * yk[o]).sum()).collect();
        for o in 0..n_out {
            let e = yk[o] - (0..n_in).map(|i| hk[o * n_in + i] * u[i]).sum::<C64>();
            res[o][k] = e;
            if k != 0 && k != len - k {
                res[o][len - k] = e.conj();
            }
        }
    }
    let rms = |x: &mut dyn Iterator<Item = f64>| -> f64 {
        let (s, n) = x.fold((0.0, 0usize), |(s, n), v| (s + v * v, n + 1));
        (s / n as f64).sqrt()
    };
    Ok(res
        .iter_mut()
        .zip(y)
        .map(|(r, c)| {
            inv.process(r);
            rms(&mut r.iter().map(|z| z.re / len as f64)) / rms(&mut c.iter().copied())
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A square, invertible H reaches any target: residual 0. A 2×1 H = [1, 1]ᵀ with target (a, −a)
    /// is orthogonal to H's range: residual = the whole target.
    #[test]
    fn square_is_exact_and_orthogonal_is_unreachable() {
        let n = 256;
        let a: Vec<f64> = (0..n).map(|k| (0.3 * k as f64).sin() + 0.1 * (k % 7) as f64).collect();
        let b: Vec<f64> = (0..n).map(|k| (0.05 * k as f64).cos()).collect();
        let sq = ls_residual(&[a.clone(), b], 0.01, 2, |f| {
            vec![C64::new(1.0, f), C64::new(0.5, 0.0), C64::new(0.0, 0.2), C64::new(2.0, -f)]
        })
        .unwrap();
        assert!(sq.iter().all(|r| *r < 1e-12), "{sq:?}");
        let neg: Vec<f64> = a.iter().map(|v| -v).collect();
        let orth = ls_residual(&[a, neg], 0.01, 1, |_| vec![C64::new(1.0, 0.0); 2]).unwrap();
        assert!(orth.iter().all(|r| (r - 1.0).abs() < 1e-12), "{orth:?}");
        assert!(ls_residual(&[vec![f64::NAN; 4]], 0.01, 1, |_| vec![C64::new(1.0, 0.0)]).is_err());
    }
}
