//! Target against response, channel by channel (`railrig compare`, docs/fatigue.md "compare"):
//! RMS error over the full band and over the control band, both with the mean removed, the
//! damage ratio on each S-N curve, and the PSDs and time histories for the overlay plots.
//!
//! With `a` the reference (target) and `b` the response of one channel:
//!
//! * full band: ε = rms((b − b̄) − (a − ā)) / rms(a − ā)
//! * control band [f_lo, f_hi]: ε_band = rms(P(b) − P(a)) / rms(P(a)), P the zero-phase FFT band
//!   mask (which removes the mean too)
//! * damage ratio: D(b) / D(a) on each curve (rainflow, residue as the options say)
//!
//! So b = g·a gives ε = ε_band = |g − 1| and, on a single-slope Basquin curve of slope m, a damage
//! ratio of g^m.
use super::spectrum::{frame_for, welch, Psd};
use signals::rainflow::{Counter, Residue};
use signals::sn::{Damage, SnCurve};
use signals::TimeHistory;

/// Settings of a comparison.
#[derive(Debug, Clone)]
pub struct Options {
    /// Control band \[Hz\].
    pub band: (f64, f64),
    /// Width of the band mask's cosine edges \[Hz\] (0: ideal mask).
    pub edge_hz: f64,
    /// (spec, curve) pairs the damage ratio is computed on.
    pub curves: Vec<(String, SnCurve)>,
    pub residue: Residue,
    /// PSD frame length \[samples\]; None: from the record length (at most 8192).
    pub nfft: Option<usize>,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            band: (0.5, 30.0),
            edge_hz: 0.0,
            curves: ["basquin:1,1,3", "basquin:1,1,5"]
                .iter()
                .map(|s| (s.to_string(), SnCurve::parse(s).expect("valid spec")))
                .collect(),
            residue: Residue::Half,
            nfft: None,
        }
    }
}

/// Damage of both records on one curve.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct DamageRatio {
    pub(crate) sn: String,
    pub(crate) damage_a: f64,
    pub(crate) damage_b: f64,
    /// damage_b / damage_a.
    pub ratio: f64,
}

/// One channel's figures.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ChannelResult {
    pub name: String,
    pub unit: String,
    /// RMS with the mean removed [unit].
    pub(crate) rms_a: f64,
    pub(crate) rms_b: f64,
    /// Full-band RMS error, mean removed.
    pub rms_error: f64,
    /// RMS error in the control band.
    pub rms_error_band: f64,
    /// max |b − a| / max |a| (means removed).
    pub peak_error: f64,
    /// rms_b / rms_a.
    pub rms_ratio: f64,
    pub damage: Vec<DamageRatio>,
    #[serde(skip)]
    pub(crate) psd_a: Option<Psd>,
    #[serde(skip)]
    pub(crate) psd_b: Option<Psd>,
}

/// A whole comparison.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Comparison {
    pub dt: f64,
    /// Samples compared (the shorter record's length).
    pub samples: usize,
    pub samples_a: usize,
    pub samples_b: usize,
    pub band: (f64, f64),
    pub residue: Residue,
    /// PSD frame [samples] and resolution [Hz].
    pub(crate) nfft: usize,
    pub(crate) df: f64,
    pub channels: Vec<ChannelResult>,
    /// Worst channel's full-band and band RMS error.
    pub worst_rms_error: f64,
    pub worst_rms_error_band: f64,
}

fn demean(x: &[f64]) -> Vec<f64> {
    let m = x.iter().sum::<f64>() / x.len() as f64;
    x.iter().map(|v| v - m).collect()
}

fn rms(x: &[f64]) -> f64 {
    (x.iter().map(|v| v * v).sum::<f64>() / x.len().max(1) as f64).sqrt()
}

fn peak(x: &[f64]) -> f64 {
    x.iter().fold(0.0f64, |m, v| m.max(v.abs()))
}

/// Damage of `x` on every curve.
fn damages(x: &[f64], curves: &[(String, SnCurve)], residue: Residue) -> Vec<f64> {
    let mut sinks: Vec<Damage> = curves.iter().map(|(_, c)| Damage::new(c.clone(), None)).collect();
    struct All<'a>(&'a mut [Damage]);
    impl signals::rainflow::CycleSink for All<'_> {
        fn cycle(&mut self, c: signals::rainflow::Cycle) {
            for d in self.0.iter_mut() {
                d.cycle(c);
            }
        }
    }
    let mut ctr = Counter::new(0.0);
    ctr.push(x, &mut All(&mut sinks));
    ctr.finish(residue, &mut All(&mut sinks));
    sinks.iter().map(Damage::total).collect()
}

/// The channels compared: `names`, or every channel of `a` that `b` has (by name).
pub fn channel_pairs(
    a: &TimeHistory,
    b: &TimeHistory,
    names: &[String],
    a_name: &str,
    b_name: &str,
) -> Result<Vec<(usize, usize)>, String> {
    let list = |t: &TimeHistory| t.channels.iter().map(|c| c.name.as_str()).collect::<Vec<_>>().join(", ");
    if names.is_empty() {
        let p: Vec<(usize, usize)> =
            a.channels.iter().enumerate().filter_map(|(i, c)| b.channel_index(&c.name).map(|j| (i, j))).collect();
        if p.is_empty() {
            return Err(format!(
                "{a_name} and {b_name} share no channel name ({a_name}: {}; {b_name}: {})",
                list(a),
                list(b)
            ));
        }
        return Ok(p);
    }
    names
        .iter()
        .map(|n| {
            let i = a
                .channel_index(n)
                .ok_or_else(|| format!("{a_name}: no channel named '{n}' (channels: {})", list(a)))?;
            let j = b
                .channel_index(n)
                .ok_or_else(|| format!("{b_name}: no channel named '{n}' (channels: {})", list(b)))?;
            Ok((i, j))
        })
        .collect()
}

/// Compares `b` against the reference `a` on the channel pairs (index in a, index in b).
pub fn compare(
    a: &TimeHistory,
    b: &TimeHistory,
    pairs: &[(usize, usize)],
    opts: &Options,
) -> Result<Comparison, String> {
    if ((a.dt - b.dt) / a.dt).abs() > 1e-9 {
        return Err(format!("sample intervals differ: {} s and {} s (resample one record first)", a.dt, b.dt));
    }
    let n = a.len().min(b.len());
    if n < 16 {
        return Err(format!("{n} common samples: too short to compare"));
    }
    let (lo, hi) = opts.band;
    if !(lo >= 0.0 && hi > lo) {
        return Err(format!("control band {lo}–{hi} Hz: need 0 ≤ lo < hi"));
    }
    let nfft = opts.nfft.unwrap_or_else(|| frame_for(n, 8192)).min(n);
    let mut bp = signals::preprocess::BandPass::new(n, a.dt, lo, hi, opts.edge_hz);
    let mut channels = Vec::new();
    for &(i, j) in pairs {
        let (xa, xb) = (&a.data[i][..n], &b.data[j][..n]);
        let name = &a.channels[i].name;
        if let Some(k) = xa.iter().chain(xb).position(|v| !v.is_finite()) {
            return Err(format!(
                "channel {name}: non-finite sample {} of {}",
                k % n,
                if k < n { "the reference" } else { "the response" }
            ));
        }
        let (da, db) = (demean(xa), demean(xb));
        let e: Vec<f64> = db.iter().zip(&da).map(|(y, x)| y - x).collect();
        let (ra, rb) = (rms(&da), rms(&db));
        let (mut fa, mut fe) = (da.clone(), e.clone());
        bp.apply(&mut fa);
        bp.apply(&mut fe);
        let dmg_a = damages(xa, &opts.curves, opts.residue);
        let dmg_b = damages(xb, &opts.curves, opts.residue);
        channels.push(ChannelResult {
            name: name.clone(),
            unit: a.channels[i].unit.clone(),
            rms_a: ra,
            rms_b: rb,
            rms_error: rms(&e) / ra,
            rms_error_band: rms(&fe) / rms(&fa),
            peak_error: peak(&e) / peak(&da),
            rms_ratio: rb / ra,
            damage: opts
                .curves
                .iter()
                .zip(dmg_a.iter().zip(&dmg_b))
                .map(|((s, _), (x, y))| DamageRatio { sn: s.clone(), damage_a: *x, damage_b: *y, ratio: y / x })
                .collect(),
            psd_a: welch(xa, a.dt, nfft).ok(),
            psd_b: welch(xb, b.dt, nfft).ok(),
        });
    }
    let worst = |f: fn(&ChannelResult) -> f64| channels.iter().map(f).fold(f64::NAN, f64::max);
    Ok(Comparison {
        dt: a.dt,
        samples: n,
        samples_a: a.len(),
        samples_b: b.len(),
        band: opts.band,
        residue: opts.residue,
        nfft,
        df: 1.0 / (nfft as f64 * a.dt),
        worst_rms_error: worst(|c| c.rms_error),
        worst_rms_error_band: worst(|c| c.rms_error_band),
        channels,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use signals::ChannelInfo;

    fn signal(n: usize, dt: f64) -> Vec<f64> {
        // Three tones inside 0.5–30 Hz, one at 60 Hz outside it, and an offset.
        (0..n)
            .map(|i| {
                let t = i as f64 * dt;
                let w = 2.0 * std::f64::consts::PI;
                3.0 + 10.0 * (w * 1.3 * t).sin()
                    + 4.0 * (w * 7.1 * t + 0.4).sin()
                    + 2.0 * (w * 21.0 * t).cos()
                    + 1.5 * (w * 60.0 * (t + 0.5 * dt)).cos()
            })
            .collect()
    }

    fn th(x: Vec<f64>, dt: f64) -> TimeHistory {
        TimeHistory::new(dt, vec![ChannelInfo::new("SZ1", "MPa")], vec![x]).unwrap()
    }

    #[test]
    fn itself_and_a_gain() {
        let dt = 0.004;
        let a = th(signal(20_000, dt), dt);
        let same = compare(&a, &a, &[(0, 0)], &Options::default()).unwrap();
        let c = &same.channels[0];
        assert_eq!((c.rms_error, c.rms_error_band, c.peak_error), (0.0, 0.0, 0.0));
        assert!(c.damage.iter().all(|d| d.ratio == 1.0));
        let g = 1.07;
        // The response is g times the reference about its own mean (the offset differs on purpose).
        let b = th(a.data[0].iter().map(|v| g * (v - 3.0) - 1.0).collect(), dt);
        let r = compare(&a, &b, &[(0, 0)], &Options::default()).unwrap();
        let c = &r.channels[0];
        assert!((c.rms_error - (g - 1.0)).abs() < 1e-12, "{}", c.rms_error);
        assert!((c.rms_error_band - (g - 1.0)).abs() < 1e-9, "{}", c.rms_error_band);
        assert!((c.rms_ratio - g).abs() < 1e-12);
        for (d, m) in c.damage.iter().zip([3.0, 5.0]) {
            assert!((d.ratio - g.powf(m)).abs() < 1e-12 * g.powf(m), "{}: {} vs {}", d.sn, d.ratio, g.powf(m));
        }
    }

    #[test]
    fn the_band_error_ignores_what_is_outside_the_band() {
        let dt = 0.004;
        let x = signal(20_000, dt);
        // The response misses the 60 Hz tone entirely: a full-band error, none in 0.5–30 Hz. (Whole
        // periods, symmetric about the half sample where the mask's even extension mirrors the
        // record: the tone sits on one FFT line, so nothing of it leaks into the band.)
        let y: Vec<f64> = x
            .iter()
            .enumerate()
            .map(|(i, v)| v - 1.5 * (2.0 * std::f64::consts::PI * 60.0 * (i as f64 + 0.5) * dt).cos())
            .collect();
        let r = compare(&th(x, dt), &th(y, dt), &[(0, 0)], &Options::default()).unwrap();
        let c = &r.channels[0];
        assert!(c.rms_error > 0.1, "{}", c.rms_error);
        assert!(c.rms_error_band < 1e-9, "{}", c.rms_error_band);
    }

    #[test]
    fn mismatches_are_refused() {
        let a = th(vec![0.0; 100], 0.01);
        let b = th(vec![0.0; 100], 0.02);
        assert!(compare(&a, &b, &[(0, 0)], &Options::default()).unwrap_err().contains("sample intervals"));
        let c = TimeHistory::new(0.01, vec![ChannelInfo::new("X", "g")], vec![vec![0.0; 100]]).unwrap();
        assert!(channel_pairs(&a, &c, &[], "a.rsp", "c.rsp").unwrap_err().contains("share no channel"));
        assert!(channel_pairs(&a, &a, &["Q".into()], "a.rsp", "a.rsp").unwrap_err().contains("no channel named 'Q'"));
    }
}
