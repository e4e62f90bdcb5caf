//! How close an identified FRF is to a known one, judged against the estimate's own predicted error.
//!
//! The acceptance criterion is "|Ĥ| within 2 % of |H| where the coherence is > 0.95". Per element that
//! cannot hold from a finite record: the random error of `|Ĥ_oi|` is `std_err` ([`crate::frf::std_err_h1`]),
//! and *relative* to `|H_oi|` it grows as `Σ_j |H_oj|² / |H_oi|²` — without bound at an element's own
//! anti-resonance (|H_oi| → 0) while the output's multiple coherence stays high, and large for any element
//! much weaker than the strongest one of its row. So the check splits the coherent elements:
//! - *applicable*: `k·std_err/|Ĥ| ≤ tol`, with `k` the normal quantile at which all N coherent elements stay
//!   within ±k·σ together with probability 1 − α ([`crate::frf::family_quantile`]). The tolerance must
//!   hold on every one of them.
//! - *excluded*: the others — this record cannot resolve them to `tol`. Their errors must still be what
//!   the prediction says: the number over `tol` is compared with its expectation `Σ P(|z| > tol·|H|/σ)`.
//!
//! Over all coherent elements, `z = (|Ĥ| − |H|)/std_err` must be standard normal (RMS ≈ 1, max ≤ k): an
//! estimator bias (leakage, frame resolution) or a wrong prediction shows up there. Everything is
//! decided from the estimate (σ/|Ĥ|, coherence), never from the exact answer.
use crate::frf::{erfc, family_quantile, Frf};
use crate::C64;

#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Accuracy {
    /// Coherent elements checked (lines in the band, outputs with coherence > the threshold).
    pub n: usize,
    /// Of them over `tol`.
    pub over: usize,
    /// The family quantile used.
    pub k: f64,
    /// Elements with `k·σ/|Ĥ| ≤ tol`, those of them over `tol`, and their worst relative error.
    pub applicable: usize,
    pub applicable_over: usize,
    pub applicable_worst: f64,
    /// Elements over `tol` expected from the predicted errors (all coherent elements).
    pub expected_over: f64,
    /// RMS and largest |z| over all coherent elements.
    pub z_rms: f64,
    pub z_max: f64,
    /// Mean z (a bias shows as a mean ≠ 0).
    pub z_mean: f64,
    /// Excluded elements, and of them those weaker than a quarter of their row's strongest element.
    pub excluded: usize,
    pub excluded_weak: usize,
}

/// One coherent element of an estimate beside the exact answer: what [`compare`] judges, and the rows the
/// FRF studies (examples/frf_study, examples/frf_noise_study) print.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Element {
    /// Frequency line of the estimate and its frequency [Hz].
    pub line: usize,
    pub f: f64,
    /// Output and input index.
    pub o: usize,
    pub i: usize,
    /// `|H|` (exact), `|Ĥ|` (estimated) and the estimate's predicted standard error of `|Ĥ|`.
    pub exact: f64,
    pub estimate: f64,
    pub std_err: f64,
    /// The largest exact `|H|` of this output's row at this line.
    pub row_max: f64,
    /// The output's multiple coherence at this line.
    pub coherence: f64,
}

/// Every element of `frf` on the excited lines in `[f_lo, f_hi]` and the outputs with coherence >
/// `coherence_min`, beside the exact `h(f)` (row-major n_out × n_in), line by line, output-major.
pub fn coherent_elements(
    frf: &Frf,
    h: impl Fn(f64) -> Vec<C64>,
    f_lo: f64,
    f_hi: f64,
    coherence_min: f64,
) -> Vec<Element> {
    let (n_in, n_out) = (frf.n_in, frf.n_out);
    let mut out = Vec::new();
    for k in 0..frf.n_lines() {
        let f = frf.freq(k);
        if f < f_lo || f > f_hi || !frf.excited[k] {
            continue;
        }
        let hk = h(f);
        for o in 0..n_out {
            let coherence = frf.coherence[k * n_out + o];
            if !(coherence > coherence_min) {
                continue;
            }
            let row_max = (0..n_in).map(|i| hk[o * n_in + i].norm()).fold(0.0, f64::max);
            for i in 0..n_in {
                let (exact, estimate) = (hk[o * n_in + i].norm(), frf.at(k, o, i).norm());
                let std_err = frf.std_err[(k * n_out + o) * n_in + i];
                out.push(Element { line: k, f, o, i, exact, estimate, std_err, row_max, coherence });
            }
        }
    }
    out
}

/// Compares `frf` with the exact `h(f)` (row-major n_out × n_in) on the excited lines in `[f_lo, f_hi]` and the
/// outputs with coherence > `coherence_min`; `tol` is the relative accuracy asked (0.02), `alpha` the
/// family-wise false-alarm probability (0.01).
pub fn compare(
    frf: &Frf,
    h: impl Fn(f64) -> Vec<C64>,
    f_lo: f64,
    f_hi: f64,
    coherence_min: f64,
    tol: f64,
    alpha: f64,
) -> Accuracy {
    // (relative error, z, σ/|Ĥ|, weak, σ/|H|)
    let rows: Vec<(f64, f64, f64, bool, f64)> = coherent_elements(frf, h, f_lo, f_hi, coherence_min)
        .iter()
        .map(|el| {
            let (a, e, sd) = (el.exact, el.estimate, el.std_err);
            let z = if sd > 0.0 {
                (e - a) / sd
            } else if e == a {
                0.0
            } else {
                f64::INFINITY
            };
            ((e - a) / a, z, if e > 0.0 { sd / e } else { f64::INFINITY }, a < 0.25 * el.row_max, sd / a)
        })
        .collect();
    let n = rows.len();
    let kq = family_quantile(n, alpha);
    let mut acc = Accuracy {
        n,
        over: 0,
        k: kq,
        applicable: 0,
        applicable_over: 0,
        applicable_worst: 0.0,
        expected_over: 0.0,
        z_rms: 0.0,
        z_max: 0.0,
        z_mean: 0.0,
        excluded: 0,
        excluded_weak: 0,
    };
    let (mut z2, mut zs) = (0.0, 0.0);
    for &(rel, z, sr, weak, sa) in &rows {
        acc.over += (rel.abs() > tol) as usize;
        z2 += z * z;
        zs += z;
        acc.z_max = acc.z_max.max(z.abs());
        // P(|N(0, σ)| > tol·|H|), σ relative to the exact |H| here: it is an expectation, not a decision
        acc.expected_over += if sa > 0.0 { erfc(tol / sa / std::f64::consts::SQRT_2) } else { 0.0 };
        if kq * sr <= tol {
            acc.applicable += 1;
            acc.applicable_over += (rel.abs() > tol) as usize;
            acc.applicable_worst = acc.applicable_worst.max(rel.abs());
        } else {
            acc.excluded += 1;
            acc.excluded_weak += weak as usize;
        }
    }
    if n > 0 {
        acc.z_rms = (z2 / n as f64).sqrt();
        acc.z_mean = zs / n as f64;
    }
    acc
}

impl Accuracy {
    /// One line with every figure.
    pub fn summary(&self) -> String {
        format!(
            "{} coherent elements, {} over tol (expected {:.0}); applicable {} ({:.1} %): {} over tol, worst {:.4}; z rms {:.3}, mean {:.4}, max {:.2} (k {:.2}); excluded {} ({} weaker than ¼ of their row)",
            self.n,
            self.over,
            self.expected_over,
            self.applicable,
            100.0 * self.applicable as f64 / self.n.max(1) as f64,
            self.applicable_over,
            self.applicable_worst,
            self.z_rms,
            self.z_mean,
            self.z_max,
            self.k,
            self.excluded,
            self.excluded_weak
        )
    }

    /// What fails the criterion (empty: met). The tolerance on every applicable element; z standard normal —
    /// RMS in [0.85, 1.1), |mean| ≤ 0.05, max ≤ k. The RMS is bounded below as well: an over-predicted σ would
    /// exclude elements that could be checked (measured: 0.91 noise-free, where the error is leakage and not
    /// independent from frame to frame; 0.98–1.005 with 1 % output noise). And at least half of the elements
    /// applicable, else the split says little (a sanity bound, not the criterion).
    pub fn verdict(&self) -> Vec<String> {
        let mut f = Vec::new();
        if self.applicable_over > 0 {
            f.push(format!(
                "{} applicable elements over the tolerance (worst {:.4})",
                self.applicable_over, self.applicable_worst
            ));
        }
        if !(0.85..1.1).contains(&self.z_rms) || self.z_max > self.k || self.z_mean.abs() > 0.05 {
            f.push(format!(
                "predicted error not calibrated: z rms {:.3}, mean {:.4}, max {:.2} (k {:.2})",
                self.z_rms, self.z_mean, self.z_max, self.k
            ));
        }
        if 2 * self.applicable < self.n {
            f.push(format!("only {} of {} elements applicable", self.applicable, self.n));
        }
        f
    }
}
