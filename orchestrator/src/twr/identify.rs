//! FRF identification: play the noise drives on the rig (or take a measured drive/response pair) and
//! estimate the MIMO FRF with the `twr` library's Welch estimator.
use super::rig::SystemRig;
use super::TwrRunError;
use ::twr::{DriveLimits, Frf, WelchSettings};
use signals::TimeHistory;

/// Frame length, unless given: the `twr` rule `Δf ≤ ζ·f_min/2` ([`WelchSettings::for_resolution`]), cut to
/// the longest power of two that still gives at least `min_averages` frames (50 % overlap) from `len`
/// samples. Returns the settings and a note when the record length limited the resolution.
pub fn welch_for(dt: f64, len: usize, zeta: f64, f_min: f64, min_averages: usize) -> (WelchSettings, Option<String>) {
    let mut w = WelchSettings::for_resolution(dt, zeta, f_min);
    let want = w.nfft;
    // frames with 50 % overlap: 2·len/nfft − 1 ≥ min_averages
    let cap = 2 * len / (min_averages + 1);
    let mut note = None;
    if w.nfft > cap && cap >= 16 {
        w.nfft = 1usize << (usize::BITS - 1 - cap.leading_zeros());
        note = Some(format!(
            "frame length cut from {want} to {} samples (Δf {:.4} Hz instead of {:.4} Hz) to average at least {min_averages} frames; a longer noise record gives the full resolution",
            w.nfft,
            1.0 / (w.nfft as f64 * dt),
            1.0 / (want as f64 * dt)
        ));
    }
    (w, note)
}

/// Plays the noise and estimates the FRF between the drive channels and the rig's response channels.
pub fn identify_system(
    rig: &mut SystemRig,
    noise: &TimeHistory,
    limits: Option<&DriveLimits>,
    w: &WelchSettings,
) -> Result<(Frf, Vec<String>), TwrRunError> {
    let names: Vec<String> = noise.channels.iter().map(|c| c.name.clone()).collect();
    let played = rig.play(&names, &noise.data, noise.dt, limits)?;
    let mut notes = Vec::new();
    if let Some(f) = &played.failure {
        // the Welch estimator skips the frames holding the NaN tail; say why they are missing
        notes.push(format!("noise run ended early ({f}); frames after that are skipped"));
    }
    let mut frf = match ::twr::frf::estimate(&noise.data, &played.y, noise.dt, w) {
        Ok(f) => f,
        // every frame NaN: say why (a diverged rig), not only that the frames were bad
        Err(e) => {
            return Err(match &played.failure {
                Some(f) => TwrRunError::Input(format!("{f}; no FRF can be estimated ({e})")),
                None => e.into(),
            })
        }
    };
    frf.in_names = names;
    frf.out_names = rig.response_names().to_vec();
    if frf.skipped > 0 {
        notes.push(format!(
            "{} of {} frames skipped (NaN or infinite responses)",
            frf.skipped,
            frf.skipped + frf.averages
        ));
    }
    Ok((frf, notes))
}

/// Estimates the FRF from a measured drive file and response file (a physical rig's noise run). Both must
/// have the same sample interval and length; `responses` selects response channels by name (empty = all).
pub fn identify_records(
    drive: &TimeHistory,
    response: &TimeHistory,
    responses: &[String],
    w: &WelchSettings,
) -> Result<(Frf, Vec<String>), TwrRunError> {
    if (drive.dt - response.dt).abs() > 1e-9 * drive.dt {
        return Err(TwrRunError::Input(format!(
            "the drive is sampled at {:.6} Hz, the response at {:.6} Hz; resample one of them (they must be recorded together)",
            1.0 / drive.dt,
            1.0 / response.dt
        )));
    }
    if drive.len() != response.len() {
        return Err(TwrRunError::Input(format!(
            "the drive has {} samples, the response {}; they must cover the same run",
            drive.len(),
            response.len()
        )));
    }
    let idx: Vec<usize> = if responses.is_empty() {
        (0..response.channels.len()).collect()
    } else {
        responses
            .iter()
            .map(|n| {
                response
                    .channel_index(n)
                    .ok_or_else(|| TwrRunError::Input(format!("the response file has no channel '{n}'")))
            })
            .collect::<Result<_, _>>()?
    };
    let y: Vec<Vec<f64>> = idx.iter().map(|&i| response.data[i].clone()).collect();
    let mut frf = ::twr::frf::estimate(&drive.data, &y, drive.dt, w)?;
    frf.in_names = drive.channels.iter().map(|c| c.name.clone()).collect();
    frf.out_names = idx.iter().map(|&i| response.channels[i].name.clone()).collect();
    let mut notes = Vec::new();
    if frf.skipped > 0 {
        notes.push(format!(
            "{} of {} frames skipped (NaN or infinite samples)",
            frf.skipped,
            frf.skipped + frf.averages
        ));
    }
    Ok((frf, notes))
}

/// Mean multiple coherence below which a channel is warned about, per sub-band: γ² = 0.6 leaves 40 % of the
/// output power uncorrelated with the drives, where the linear inverse steers by noise and nonlinearity.
pub const COHERENCE_WARN: f64 = 0.6;

/// Sub-bands of `[lo, hi]`: split at 2 and 10 Hz where inside.
pub fn sub_bands(lo: f64, hi: f64) -> Vec<(f64, f64)> {
    let mut edges = vec![lo];
    edges.extend([2.0, 10.0].into_iter().filter(|&e| e > lo && e < hi));
    edges.push(hi);
    edges.windows(2).map(|w| (w[0], w[1])).collect()
}

/// Warnings for every response channel whose mean coherence in a sub-band of `[lo, hi]` is below
/// [`COHERENCE_WARN`], and the sub-band summaries.
pub(crate) fn coherence_warnings(frf: &Frf, lo: f64, hi: f64) -> (Vec<BandSummary>, Vec<String>) {
    let subs: Vec<BandSummary> = sub_bands(lo, hi).into_iter().map(|(l, h)| band_summary(frf, l, h)).collect();
    let mut notes = Vec::new();
    for b in &subs {
        for (o, c) in b.coherence_mean.iter().enumerate() {
            if b.lines > 0 && *c < COHERENCE_WARN {
                let name = frf.out_names.get(o).cloned().unwrap_or_else(|| format!("y{}", o + 1));
                notes.push(format!(
                    "warning: {name}: mean coherence {c:.3} in {}–{} Hz is below {COHERENCE_WARN}; the inverse there follows noise or nonlinearity",
                    b.f_lo, b.f_hi
                ));
            }
        }
    }
    (subs, notes)
}

/// Per-output summary over the lines of a band: worst and mean multiple coherence, and the worst and median
/// condition number of the lines in it (for the report and `--json`).
#[derive(Debug, Clone, serde::Serialize)]
pub struct BandSummary {
    pub f_lo: f64,
    pub f_hi: f64,
    pub lines: usize,
    pub coherence_min: Vec<f64>,
    pub coherence_mean: Vec<f64>,
    /// Lines (all outputs) with coherence below 0.6, the notes' warning level.
    pub low_coherence_lines: usize,
    pub cond_max: f64,
    pub cond_median: f64,
}

pub fn band_summary(frf: &Frf, f_lo: f64, f_hi: f64) -> BandSummary {
    let ks: Vec<usize> =
        (0..frf.n_lines()).filter(|&k| frf.excited[k] && frf.freq(k) >= f_lo && frf.freq(k) <= f_hi).collect();
    let mut cmin = vec![f64::INFINITY; frf.n_out];
    let mut cmean = vec![0.0; frf.n_out];
    let mut low = 0;
    for &k in &ks {
        let mut bad = false;
        for o in 0..frf.n_out {
            let c = frf.coherence[k * frf.n_out + o];
            cmin[o] = cmin[o].min(c);
            cmean[o] += c / ks.len() as f64;
            bad |= c < 0.6;
        }
        low += bad as usize;
    }
    if ks.is_empty() {
        cmin.iter_mut().for_each(|c| *c = 0.0);
    }
    let mut conds: Vec<f64> = ks.iter().map(|&k| frf.cond[k]).collect();
    conds.sort_by(f64::total_cmp);
    BandSummary {
        f_lo,
        f_hi,
        lines: ks.len(),
        coherence_min: cmin,
        coherence_mean: cmean,
        low_coherence_lines: low,
        cond_max: conds.last().copied().unwrap_or(f64::NAN),
        cond_median: conds.get(conds.len() / 2).copied().unwrap_or(f64::NAN),
    }
}
