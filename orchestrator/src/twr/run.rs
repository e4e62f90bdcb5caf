//! Drive iteration on a rig: the `twr` library's [`Iteration`] makes each drive (Eq. 3–5, β back-off,
//! limits, ramps) and scores each response; this loop plays the drives on the system. A pass whose run
//! fails mid-way (an FMU error, e.g. an unstable coupling) is handed to the iteration as a non-finite
//! response, so it is rejected and backed off like a diverging one.
use super::rig::SystemRig;
use super::TwrRunError;
use ::twr::inverse::{invert, InverseSettings};
use ::twr::iterate::{PassRecord, Stop};
use ::twr::{Frf, IterSettings, Iteration};
use signals::TimeHistory;

/// The outcome of an iteration run.
pub struct Outcome {
    pub iteration: Iteration,
    pub stop: Stop,
    /// Pass (1-based) whose drive is the result (the best one).
    pub best_pass: usize,
    /// Conditions handled on the way (target reordered or resampled, failed runs).
    pub notes: Vec<String>,
}

impl Outcome {
    /// The drive to keep: the best one played.
    pub fn drive(&self) -> &[Vec<f64>] {
        self.iteration.best_drive().expect("an outcome has at least one successful pass")
    }
}

/// Puts the target's channels in the FRF's response order when the names allow it; checks the count.
pub fn align_target(frf: &Frf, target: &TimeHistory) -> Result<(TimeHistory, Option<String>), TwrRunError> {
    if target.channels.len() != frf.n_out {
        return Err(TwrRunError::Input(format!(
            "the target has {} channels, the FRF has {} responses ({}); give one target channel per response",
            target.channels.len(),
            frf.n_out,
            frf.out_names.join(", ")
        )));
    }
    let names: Vec<&str> = target.channels.iter().map(|c| c.name.as_str()).collect();
    if frf.out_names.is_empty() || names.iter().zip(&frf.out_names).all(|(a, b)| *a == b) {
        return Ok((target.clone(), None));
    }
    // match by full name, else by the variable part of component.variable
    let short = |s: &str| s.rsplit('.').next().unwrap_or(s).to_string();
    let find = |o: &String| {
        names.iter().position(|n| n == o).or_else(|| {
            let hits: Vec<usize> =
                names.iter().enumerate().filter(|(_, n)| short(n) == short(o)).map(|(i, _)| i).collect();
            (hits.len() == 1).then(|| hits[0])
        })
    };
    let perm: Option<Vec<usize>> = frf.out_names.iter().map(find).collect();
    match perm {
        Some(p)
            if {
                let mut s = p.clone();
                s.sort();
                s.dedup();
                s.len() == p.len()
            } =>
        {
            let identity = p.iter().enumerate().all(|(i, &j)| i == j);
            let th = TimeHistory {
                dt: target.dt,
                channels: p.iter().map(|&j| target.channels[j].clone()).collect(),
                data: p.iter().map(|&j| target.data[j].clone()).collect(),
            };
            Ok((th, (!identity).then(|| "target channels reordered by name to the FRF's response order".to_string())))
        }
        _ => Ok((
            target.clone(),
            Some(format!(
                "target channel names ({}) do not match the FRF's responses; taken in file order",
                names.join(", ")
            )),
        )),
    }
}

/// The rig's coupler actuator force command (the seventh drive channel), which plays a recorded coupler force.
pub const COUPLER_INPUT: &str = crate::rig::DRIVES[6].0;
/// Width of the raised-cosine crossovers between the bands of a band-gain split [Hz].
pub(crate) const BAND_CROSSOVER_HZ: f64 = 0.5;

/// Band gains at `edges_hz` with every gain 1 and the rig's crossover width (each (channel, band) cell then
/// backs off on its own); the edges are checked by the iteration before the first pass.
pub fn band_split(edges_hz: Vec<f64>) -> ::twr::iterate::BandGains {
    ::twr::iterate::BandGains { edges_hz, beta: Vec::new(), crossover_hz: BAND_CROSSOVER_HZ }
}

/// Channel `name` of `th` as the coupler actuator's drive (`fixed_drive` at `dt` with the drives' ramp):
/// an error naming the channel when `th` lacks it or holds it in a unit other than N (or none).
pub fn coupler_drive(th: &TimeHistory, name: &str, dt: f64, ramp_s: f64) -> Result<Vec<f64>, String> {
    let i = th.channel_index(name).ok_or_else(|| format!("channel {name}: no such channel"))?;
    let unit = th.channels[i].unit.as_str();
    if !matches!(unit, "N" | "") {
        return Err(format!("channel {name} is in {unit}, the coupler actuator ({COUPLER_INPUT}) plays N"));
    }
    Ok(fixed_drive(th, i, dt, ramp_s))
}

/// Channel `i` of `th` as a drive played beside the iterated ones ([`SystemRig::set_fixed_drive`]): at the
/// iteration's interval `dt` (resampled as [`Iteration::new`] resamples its target, so it is as long as the
/// drives) and faded in and out with the drives' ramp.
pub(crate) fn fixed_drive(th: &TimeHistory, i: usize, dt: f64, ramp_s: f64) -> Vec<f64> {
    let x = if (th.dt - dt).abs() > 1e-9 * dt {
        signals::preprocess::resample(&th.data[i], (th.len() as f64 * th.dt / dt).round() as usize)
    } else {
        th.data[i].clone()
    };
    let ramp = ::twr::excitation::ramp(x.len(), (ramp_s / dt).round() as usize);
    x.iter().zip(&ramp).map(|(v, r)| v * r).collect()
}

/// Inverts the FRF and iterates the drive on the rig until the iteration stops, with the model update from
/// the passes when `update` is given and the update split into bands with their own gains when `bands` is.
/// `progress` sees every pass: its record, the iteration (whose drive is already the next one), the drive
/// played and the response.
#[allow(clippy::too_many_arguments)]
pub fn iterate_system(
    rig: &mut SystemRig,
    frf: &Frf,
    target: &TimeHistory,
    inv: &InverseSettings,
    s: IterSettings,
    update: Option<::twr::ModelUpdate>,
    bands: Option<::twr::iterate::BandGains>,
    progress: impl FnMut(&PassRecord, &Iteration, &[Vec<f64>], &[Vec<f64>]),
) -> Result<Outcome, TwrRunError> {
    let (target, note) = align_target(frf, target)?;
    let notes: Vec<String> = note.into_iter().collect();
    let inverse = invert(frf, inv)?;
    let limits = s.limits.clone();
    let mut it = Iteration::new(&inverse, &target, s)?;
    // force limits predicted from the FRF's force rows before every drive is played (no-op without them)
    it.set_force_model(frf)?;
    if let Some(u) = update {
        it.set_model_update(frf, inv, u)?;
    }
    if let Some(b) = bands {
        it.set_band_gains(b)?;
    }
    play_passes(rig, frf, it, limits.as_ref(), notes, progress)
}

/// Plays the iteration's drives on the rig until it stops: a new one ([`iterate_system`]) or one rebuilt
/// from a history after its last pass ([`super::history::HistoryDir::resume`]). `notes` are carried into
/// the outcome.
pub fn play_passes(
    rig: &mut SystemRig,
    frf: &Frf,
    mut it: Iteration,
    limits: Option<&::twr::DriveLimits>,
    mut notes: Vec<String>,
    mut progress: impl FnMut(&PassRecord, &Iteration, &[Vec<f64>], &[Vec<f64>]),
) -> Result<Outcome, TwrRunError> {
    let names: Vec<String> = if frf.in_names.len() == frf.n_in {
        frf.in_names.clone()
    } else {
        (1..=frf.n_in).map(|j| format!("u{j}")).collect()
    };
    if let Some(stop) = it.finished() {
        return Ok(outcome(it, stop, notes));
    }
    let stop = loop {
        let drive = it.drive().to_vec();
        let played = rig.play(&names, &drive, it.dt(), limits)?;
        if let Some(f) = &played.failure {
            notes.push(format!("pass {}: {f}; rejected", it.history.len() + 1));
        }
        let mut y = played.y;
        if played.failure.is_some() {
            // make sure the iteration sees the failure even if the recorded part happened to be finite
            y.iter_mut().for_each(|c| c.iter_mut().for_each(|v| *v = f64::NAN));
        }
        let r = it.record(&y);
        let st = match r {
            Ok(st) => st,
            Err(e) => {
                let why = notes.last().cloned().unwrap_or_default();
                return Err(TwrRunError::Twr(e).context(if why.is_empty() { String::new() } else { why }));
            }
        };
        if let Some(p) = it.history.last() {
            progress(p, &it, &drive, &y);
        }
        if let Some(s) = st {
            break s;
        }
    };
    Ok(outcome(it, stop, notes))
}

fn outcome(it: Iteration, stop: Stop, mut notes: Vec<String>) -> Outcome {
    let best = it.best_score().unwrap_or(f64::INFINITY);
    let best_pass = it
        .history
        .iter()
        .filter(|p| p.score == best && p.action == ::twr::iterate::Action::Improved)
        .map(|p| p.pass)
        .next_back()
        .unwrap_or(1);
    notes.extend(it.notes.iter().cloned());
    Outcome { iteration: it, stop, best_pass, notes }
}
