//! The iteration-history directory (`railrig iterate --history DIR`, format in docs/twr.md "Iteration
//! history"): the FRF used, the target as iterated, and per pass the drive played, the response
//! measured and its errors, written as each pass ends, so a run can be inspected while it runs, resumed
//! from its last drive and rolled back to any pass (`railrig iterate --drive DIR/pass-NNN/drive.csv
//! --response DIR/pass-NNN/response.csv` is the offline step from that pass). A physical rig writes the
//! same layout, pass by pass: `railrig iterate --history DIR --response R` rebuilds the iteration from the
//! directory ([`HistoryDir::rebuild`]: the FRF, the target, the settings and every stored response
//! recorded again, so the state is bit for bit the one the run had), checks that R fits
//! ([`HistoryDir::fit_response`]), records it as the next pass ([`HistoryDir::record_pass`]) and writes the
//! next drive. [`HistoryDir::roll_back`] sets passes aside to go on from an earlier one;
//! [`HistoryDir::branch`] starts a new directory from one pass with other settings.
use super::TwrRunError;
use ::twr::inverse::InverseSettings;
use ::twr::iterate::{Action, PassRecord, Stop};
use ::twr::{Frf, IterSettings, Iteration};
use signals::{ChannelInfo, TimeHistory};
use std::path::{Path, PathBuf};

/// Format tag of `manifest.json`; a reader refuses any other.
pub(crate) const FORMAT: &str = "railrig-twr-run 1";

/// One pass in the manifest.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct PassEntry {
    pub pass: usize,
    /// Sub-directory with `drive.csv`, `response.csv`, `pass.json`.
    pub dir: String,
    /// Worst weighted RMS error in the control band (null: failed pass).
    pub worst_rms_error: Option<f64>,
    pub score: Option<f64>,
    pub action: ::twr::iterate::Action,
    pub next_beta: f64,
    /// Per-channel gains the next update uses.
    pub channel_gains: Vec<f64>,
    /// The file the response was read from (offline passes; null when the master recorded it).
    #[serde(default)]
    pub response_source: Option<String>,
}

/// Where a branch started: the parent directory and the pass whose drive and response are its pass 1.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Parent {
    pub history: String,
    pub pass: usize,
}

/// Passes set aside by a roll-back, kept in `dir` (`rolled-back-K/pass-NNN/…`).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct RolledBack {
    /// The pass the run went on from.
    pub after_pass: usize,
    pub dir: String,
    pub passes: Vec<PassEntry>,
}

/// `manifest.json`.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Manifest {
    pub(crate) format: String,
    pub system: String,
    /// Master algorithm and step the passes were played with.
    pub master: String,
    pub master_step_s: f64,
    pub dt: f64,
    pub drives: Vec<String>,
    pub responses: Vec<String>,
    /// The FRF file inside the directory (a copy of the one used).
    pub frf: String,
    pub frf_source: String,
    pub(crate) target: String,
    pub target_source: String,
    pub inverse: InverseSettings,
    pub settings: IterSettings,
    pub passes: Vec<PassEntry>,
    /// The drive the iteration would play next (the resume point), when it did not stop.
    pub next_drive: Option<String>,
    pub stop: Option<Stop>,
    pub best_pass: Option<usize>,
    pub notes: Vec<String>,
    /// Unit per response channel ("" = not known yet: taken from the first response file that has one).
    #[serde(default)]
    pub(crate) response_units: Vec<String>,
    /// A branch's origin: its pass 1 is the parent's pass (drive and response), scored with this run's settings.
    #[serde(default)]
    pub parent: Option<Parent>,
    #[serde(default)]
    pub rolled_back: Vec<RolledBack>,
    /// The passes update the FRF they invert (`twr::ModelUpdate`); absent = the identified FRF throughout.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) model_update: Option<::twr::ModelUpdate>,
    /// The update is split into frequency bands with their own gains (`twr::iterate::BandGains`); absent = one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub band_gains: Option<::twr::iterate::BandGains>,
}

pub struct HistoryDir {
    dir: PathBuf,
    pub manifest: Manifest,
}

fn io(p: &Path, e: impl std::fmt::Display) -> TwrRunError {
    TwrRunError::Input(format!("iteration history {}: {e}", p.display()))
}

fn write_th(p: &Path, dt: f64, names: &[String], unit: &str, data: &[Vec<f64>]) -> Result<(), TwrRunError> {
    write_th_units(p, dt, names, &vec![unit.to_string(); names.len()], data)
}

fn write_th_units(p: &Path, dt: f64, names: &[String], units: &[String], data: &[Vec<f64>]) -> Result<(), TwrRunError> {
    let units = |i: usize| units.get(i).cloned().unwrap_or_default();
    let chans = names.iter().enumerate().map(|(i, n)| ChannelInfo::new(n.clone(), units(i))).collect();
    let th = TimeHistory::new(dt, chans, data.to_vec()).map_err(|e| io(p, e))?;
    th.write(p).map_err(|e| io(p, e))
}

fn read_th(p: &Path) -> Result<TimeHistory, TwrRunError> {
    TimeHistory::read(p).map_err(|e| io(p, e))
}

/// The manifest of a run with no pass yet.
fn fresh_manifest(
    system: &str,
    master: (&str, f64),
    frf: &Frf,
    frf_source: &str,
    target_source: &str,
    inverse: &InverseSettings,
    settings: &IterSettings,
) -> Manifest {
    let drives = if frf.in_names.len() == frf.n_in {
        frf.in_names.clone()
    } else {
        (1..=frf.n_in).map(|j| format!("u{j}")).collect()
    };
    let responses = if frf.out_names.len() == frf.n_out {
        frf.out_names.clone()
    } else {
        (1..=frf.n_out).map(|i| format!("y{i}")).collect()
    };
    Manifest {
        format: FORMAT.into(),
        system: system.into(),
        master: master.0.into(),
        master_step_s: master.1,
        dt: frf.dt,
        drives,
        responses,
        frf: "frf.frf".into(),
        frf_source: frf_source.into(),
        target: "target.csv".into(),
        target_source: target_source.into(),
        inverse: inverse.clone(),
        settings: settings.clone(),
        passes: Vec::new(),
        next_drive: None,
        stop: None,
        best_pass: None,
        notes: Vec::new(),
        response_units: Vec::new(),
        parent: None,
        rolled_back: Vec::new(),
        model_update: None,
        band_gains: None,
    }
}

/// The pass (1-based) whose drive is the result: the last improved pass with the best score.
pub fn best_pass(it: &Iteration) -> Option<usize> {
    let best = it.best_score()?;
    it.history.iter().filter(|p| p.score == best && p.action == Action::Improved).map(|p| p.pass).next_back()
}

impl HistoryDir {
    /// Creates `dir` (it must not hold a manifest already: a history is never overwritten) with the FRF
    /// and the target, and writes the manifest of a run with no pass yet.
    #[allow(clippy::too_many_arguments)]
    pub fn create(
        dir: &Path,
        system: &str,
        master: (&str, f64),
        frf: &Frf,
        frf_source: &str,
        target: &[Vec<f64>],
        target_source: &str,
        inverse: &InverseSettings,
        settings: &IterSettings,
    ) -> Result<HistoryDir, TwrRunError> {
        if dir.join("manifest.json").exists() {
            return Err(io(
                dir,
                "already holds a history (manifest.json): continue it offline (`railrig iterate --history DIR --response R`), branch it (--branch NEWDIR), or give a new directory",
            ));
        }
        std::fs::create_dir_all(dir).map_err(|e| io(dir, e))?;
        let manifest = fresh_manifest(system, master, frf, frf_source, target_source, inverse, settings);
        ::twr::files::write_frf(&dir.join(&manifest.frf), frf)?;
        write_th(&dir.join(&manifest.target), frf.dt, &manifest.responses, "", target)?;
        let h = HistoryDir { dir: dir.to_path_buf(), manifest };
        h.write_manifest()?;
        Ok(h)
    }

    /// Opens `dir`'s unfinished history to go on with it in place: the one this same run started and was
    /// stopped (killed, interrupted) before it ended — same system, master, FRF, target, inverse, settings
    /// (the pass limit and tolerance may differ), model update and band gains. The iteration is rebuilt
    /// after its last stored pass ([`HistoryDir::rebuild`], bit for bit). Anything else is refused with what
    /// differs.
    #[allow(clippy::too_many_arguments)]
    pub fn resume(
        dir: &Path,
        system: &str,
        master: (&str, f64),
        frf: &Frf,
        target: &[Vec<f64>],
        inverse: &InverseSettings,
        settings: &IterSettings,
        model_update: Option<::twr::ModelUpdate>,
        band_gains: Option<&::twr::iterate::BandGains>,
    ) -> Result<(HistoryDir, Iteration), TwrRunError> {
        let h = HistoryDir::open(dir)?;
        let m = &h.manifest;
        let elsewhere = "give a new directory, or continue it offline (`railrig iterate --history DIR --response R`)";
        if let Some(stop) = m.stop {
            return Err(io(
                dir,
                format!(
                    "holds a finished history (stopped: {stop:?}): branch it (--branch NEWDIR) or give a new directory"
                ),
            ));
        }
        if m.parent.is_some() || !m.rolled_back.is_empty() || m.passes.iter().any(|p| p.response_source.is_some()) {
            return Err(io(dir, format!("holds a branched, rolled-back or offline history: {elsewhere}")));
        }
        let mut want = fresh_manifest(system, master, frf, "", "", inverse, settings);
        want.model_update = model_update;
        want.band_gains = band_gains.cloned();
        want.settings.passes = m.settings.passes;
        want.settings.tol = m.settings.tol;
        let (a, b) = (serde_json::to_value(&want), serde_json::to_value(m));
        let (Ok(a), Ok(b)) = (a, b) else { return Err(io(dir, "manifest.json cannot be compared")) };
        for key in [
            "system",
            "master",
            "master_step_s",
            "dt",
            "drives",
            "responses",
            "inverse",
            "settings",
            "model_update",
            "band_gains",
        ] {
            if a.get(key) != b.get(key) {
                return Err(io(
                    dir,
                    format!("holds a history of another run (its {key} differs from this command's): {elsewhere}"),
                ));
            }
        }
        let stored = std::fs::read(dir.join(&m.frf)).map_err(|e| io(dir, e))?;
        if stored != ::twr::files::frf_to_bytes(frf) {
            return Err(io(dir, format!("holds a history made with another FRF: {elsewhere}")));
        }
        if h.target()?.data != target {
            return Err(io(dir, format!("holds a history made with another target: {elsewhere}")));
        }
        let it = h.rebuild(settings.passes, settings.tol, m.passes.len())?;
        Ok((h, it))
    }

    /// Records that the passes of this history update the FRF (before the first pass), so a rebuild
    /// replays the same updates.
    pub fn set_model_update(&mut self, u: ::twr::ModelUpdate) -> Result<(), TwrRunError> {
        if !self.manifest.passes.is_empty() {
            return Err(io(&self.dir, "the model update is set before the first pass"));
        }
        self.manifest.model_update = Some(u);
        self.write_manifest()
    }

    /// Records the band gains the passes of this history are made with (before the first pass), so a rebuild
    /// makes the same drives.
    pub fn set_band_gains(&mut self, b: ::twr::iterate::BandGains) -> Result<(), TwrRunError> {
        if !self.manifest.passes.is_empty() {
            return Err(io(&self.dir, "the band gains are set before the first pass"));
        }
        self.manifest.band_gains = Some(b);
        self.write_manifest()
    }

    fn write_manifest(&self) -> Result<(), TwrRunError> {
        let p = self.dir.join("manifest.json");
        // non-finite numbers are written as null (failed passes)
        let s = serde_json::to_string_pretty(&self.manifest).map_err(|e| io(&p, e))?;
        signals::file::atomic::write_atomic(&p, s.as_bytes()).map_err(|e| io(&p, e))
    }

    /// Records one pass: its drive, response and record; the manifest then names the next drive.
    pub fn pass(
        &mut self,
        p: &PassRecord,
        it: &Iteration,
        drive: &[Vec<f64>],
        response: &[Vec<f64>],
    ) -> Result<(), TwrRunError> {
        let name = format!("pass-{:03}", p.pass);
        let d = self.dir.join(&name);
        std::fs::create_dir_all(&d).map_err(|e| io(&d, e))?;
        let m = &self.manifest;
        write_th(&d.join("drive.csv"), m.dt, &m.drives, "m", drive)?;
        write_th_units(&d.join("response.csv"), m.dt, &m.responses, &m.response_units, response)?;
        let rec =
            serde_json::to_string_pretty(&serde_json::json!({ "record": p, "channel_gains": it.channel_gains() }))
                .map_err(|e| io(&d, e))?;
        signals::file::atomic::write_atomic(&d.join("pass.json"), rec.as_bytes()).map_err(|e| io(&d, e))?;
        let fin = |x: f64| x.is_finite().then_some(x);
        self.manifest.passes.push(PassEntry {
            pass: p.pass,
            dir: name,
            worst_rms_error: fin(p.worst_rms_error),
            score: fin(p.score),
            action: p.action,
            next_beta: p.next_beta,
            channel_gains: it.channel_gains().to_vec(),
            response_source: None,
        });
        self.set_next_drive(it)
    }

    /// The run's end: stop reason, best pass, notes.
    pub fn finish(&mut self, stop: Stop, best_pass: usize, notes: &[String]) -> Result<(), TwrRunError> {
        self.manifest.stop = Some(stop);
        self.manifest.best_pass = Some(best_pass);
        self.manifest.notes = notes.to_vec();
        self.write_manifest()
    }
}

/// What a response file must match to be recorded as a pass: the history's rate, length, channel set
/// and units.
pub struct Fitted {
    /// The response in the history's response order.
    pub(crate) data: Vec<Vec<f64>>,
    /// Units the file gave to channels whose unit the history did not know yet.
    pub(crate) units: Vec<String>,
    /// Channels of the file the history does not use, and name matches that were not exact.
    pub notes: Vec<String>,
}

impl HistoryDir {
    /// Opens an existing history (format checked) to rebuild, extend, roll back or branch.
    pub fn open(dir: &Path) -> Result<HistoryDir, TwrRunError> {
        Ok(HistoryDir { dir: dir.to_path_buf(), manifest: read_manifest(dir)? })
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The FRF the run uses (`frf.frf`).
    pub fn frf(&self) -> Result<Frf, TwrRunError> {
        Ok(::twr::files::read_frf(&self.dir.join(&self.manifest.frf))?)
    }

    /// The target as iterated (FRF order and rate).
    pub(crate) fn target(&self) -> Result<TimeHistory, TwrRunError> {
        read_th(&self.dir.join(&self.manifest.target))
    }

    /// Pass `pass`'s drive and response as stored.
    pub(crate) fn pass_files(&self, pass: usize) -> Result<(TimeHistory, TimeHistory), TwrRunError> {
        let e =
            self.manifest.passes.iter().find(|p| p.pass == pass).ok_or_else(|| {
                io(&self.dir, format!("has no pass {pass} (passes 1..={})", self.manifest.passes.len()))
            })?;
        let d = self.dir.join(&e.dir);
        Ok((read_th(&d.join("drive.csv"))?, read_th(&d.join("response.csv"))?))
    }

    /// Records the unit of every response channel whose unit was not known.
    pub fn set_response_units(&mut self, units: &[String]) -> Result<(), TwrRunError> {
        let n = self.manifest.responses.len();
        self.manifest.response_units.resize(n, String::new());
        for (have, u) in self.manifest.response_units.iter_mut().zip(units) {
            if have.is_empty() {
                have.clone_from(u);
            }
        }
        self.write_manifest()
    }

    /// Checks a measured response against the history: the FRF's sample rate, the target's length, every
    /// response channel present (by full name, or by the part after the last `.` when that is unique; in file
    /// order only when the history's channels have no names of their own) and the same units. Each
    /// mismatch is an error naming what differs.
    pub fn fit_response(&self, th: &TimeHistory, what: &str) -> Result<Fitted, TwrRunError> {
        let m = &self.manifest;
        let bad = |msg: String| TwrRunError::Input(format!("{what}: {msg}"));
        if (th.dt - m.dt).abs() > 1e-9 * m.dt {
            return Err(bad(format!(
                "sampled at {:.6} Hz (dt {} s), the history's responses at {:.6} Hz (dt {} s)",
                1.0 / th.dt,
                th.dt,
                1.0 / m.dt,
                m.dt
            )));
        }
        let len = self.target_len()?;
        if th.len() != len {
            return Err(bad(format!(
                "{} samples ({:.4} s), the history's target has {len} ({:.4} s): record the response to the whole drive",
                th.len(),
                th.len() as f64 * th.dt,
                len as f64 * m.dt
            )));
        }
        let short = |s: &str| s.rsplit('.').next().unwrap_or(s).to_string();
        let generic = m.responses.iter().enumerate().all(|(i, n)| *n == format!("y{}", i + 1));
        let mut notes = Vec::new();
        let idx: Vec<Option<usize>> = m
            .responses
            .iter()
            .enumerate()
            .map(|(i, r)| {
                th.channel_index(r).or_else(|| {
                    let hits: Vec<usize> = th
                        .channels
                        .iter()
                        .enumerate()
                        .filter(|(_, c)| short(&c.name) == short(r))
                        .map(|(j, _)| j)
                        .collect();
                    match hits[..] {
                        [j] => {
                            notes.push(format!("{what}: channel {} taken for {r}", th.channels[j].name));
                            Some(j)
                        }
                        _ if generic && th.channels.len() == m.responses.len() => Some(i),
                        _ => None,
                    }
                })
            })
            .collect();
        let missing: Vec<&str> =
            m.responses.iter().zip(&idx).filter(|(_, j)| j.is_none()).map(|(r, _)| r.as_str()).collect();
        if !missing.is_empty() {
            return Err(bad(format!(
                "no channel {} of the history's responses (the file has {})",
                missing.join(", "),
                th.channels.iter().map(|c| c.name.as_str()).collect::<Vec<_>>().join(", ")
            )));
        }
        let idx: Vec<usize> = idx.into_iter().flatten().collect();
        let mut units = Vec::new();
        for (i, &j) in idx.iter().enumerate() {
            let (have, got) = (m.response_units.get(i).map_or("", String::as_str), th.channels[j].unit.trim());
            if !have.is_empty() && !got.is_empty() && have != got {
                return Err(bad(format!(
                    "channel {} is in {got}, the history's {} is in {have}",
                    th.channels[j].name, m.responses[i]
                )));
            }
            units.push(got.to_string());
        }
        let unused: Vec<&str> =
            (0..th.channels.len()).filter(|j| !idx.contains(j)).map(|j| th.channels[j].name.as_str()).collect();
        if !unused.is_empty() {
            notes.push(format!("{what}: channels not iterated, left out: {}", unused.join(", ")));
        }
        Ok(Fitted { data: idx.iter().map(|&j| th.data[j].clone()).collect(), units, notes })
    }

    fn target_len(&self) -> Result<usize, TwrRunError> {
        Ok(self.target()?.len())
    }

    /// The iteration as it stood after the first `upto` passes: built from the stored FRF, target and
    /// settings (with at most `passes` passes and convergence under `tol`), then every stored response
    /// recorded again in order. Each stored drive is checked to be the one the rebuilt iteration plays
    /// (bit for bit: the files hold every digit), so an edited or foreign directory is refused, not
    /// silently continued.
    pub fn rebuild(&self, passes: usize, tol: f64, upto: usize) -> Result<Iteration, TwrRunError> {
        let m = &self.manifest;
        if upto > m.passes.len() {
            return Err(io(&self.dir, format!("has {} passes, not {upto}", m.passes.len())));
        }
        let frf = self.frf()?;
        let target = self.target()?;
        let inverse = ::twr::inverse::invert(&frf, &m.inverse)?;
        let s = IterSettings { passes, tol, ..m.settings.clone() };
        let mut it = match &m.parent {
            Some(_) => {
                let (d, _) = self.pass_files(1)?;
                ::twr::Iteration::from_drive(&inverse, &target, s, d.data)?
            }
            None => ::twr::Iteration::new(&inverse, &target, s)?,
        };
        it.set_force_model(&frf)?;
        if let Some(u) = m.model_update {
            it.set_model_update(&frf, &m.inverse, u)?;
        }
        if let Some(b) = &m.band_gains {
            it.set_band_gains(b.clone())?;
        }
        for e in &m.passes[..upto] {
            if let Some(stop) = it.finished() {
                return Err(io(
                    &self.dir,
                    format!("holds pass {} after the iteration stopped ({stop:?}) at pass {}", e.pass, e.pass - 1),
                ));
            }
            let (d, r) = self.pass_files(e.pass)?;
            let diff = d
                .data
                .iter()
                .zip(it.drive())
                .map(|(a, b)| a.iter().zip(b).fold(0.0f64, |x, (u, v)| x.max((u - v).abs())))
                .fold(0.0f64, f64::max);
            if d.data.len() != it.drive().len() || d.len() != it.drive()[0].len() || diff != 0.0 {
                return Err(io(
                    &self.dir.join(&e.dir),
                    format!(
                        "drive.csv is not the drive the history's FRF, target, settings and earlier responses give (differs by up to {diff:.3e} m): the directory was edited or written with other settings"
                    ),
                ));
            }
            it.record(&r.data).map_err(|x| TwrRunError::from(x).context(format!("rebuilding pass {}", e.pass)))?;
        }
        Ok(it)
    }

    /// Records a measured response (already [`HistoryDir::fit_response`]-ed) as the next pass: the drive
    /// played is the iteration's current one. Writes the pass, the next drive (or the stop) and the manifest.
    pub fn record_pass(
        &mut self,
        it: &mut Iteration,
        response: &Fitted,
        source: &str,
    ) -> Result<Option<Stop>, TwrRunError> {
        if let Some(stop) = it.finished() {
            return Err(TwrRunError::Input(format!(
                "the iteration has stopped ({stop:?}); nothing to record (raise --iterations after MaxPasses, or --branch)"
            )));
        }
        self.set_response_units(&response.units)?;
        let drive = it.drive().to_vec();
        let stop = it.record(&response.data)?;
        let p = it.history.last().cloned().expect("a pass was recorded");
        self.pass(&p, it, &drive, &response.data)?;
        if let Some(e) = self.manifest.passes.last_mut() {
            e.response_source = Some(source.to_string());
        }
        match stop {
            Some(s) => self.finish(s, best_pass(it).unwrap_or(1), &it.notes),
            None => self.write_manifest(),
        }?;
        Ok(stop)
    }

    /// Writes the iteration's current drive as `next_drive.csv` (the resume point), or clears it once the
    /// iteration has stopped; the manifest's stop and best pass follow the iteration.
    pub fn set_next_drive(&mut self, it: &Iteration) -> Result<(), TwrRunError> {
        self.manifest.next_drive = None;
        self.manifest.stop = it.finished();
        self.manifest.best_pass = best_pass(it);
        if it.finished().is_none() {
            let m = &self.manifest;
            write_th(&self.dir.join("next_drive.csv"), m.dt, &m.drives, "m", it.drive())?;
            self.manifest.next_drive = Some("next_drive.csv".into());
        } else {
            // a stopped run has no next drive: leave no stale one to be played
            let p = self.dir.join("next_drive.csv");
            if p.exists() {
                std::fs::remove_file(&p).map_err(|e| io(&p, e))?;
            }
        }
        self.write_manifest()
    }

    /// Sets the passes after `pass` aside (moved to `rolled-back-K/`, listed in the manifest's
    /// `rolled_back`), so the run goes on from the state after `pass` (0: from the first drive).
    pub fn roll_back(&mut self, pass: usize) -> Result<(), TwrRunError> {
        let n = self.manifest.passes.len();
        if pass > n {
            return Err(io(&self.dir, format!("cannot roll back to pass {pass}: it has {n} passes")));
        }
        if pass == n {
            return Ok(());
        }
        if pass == 0 && self.manifest.parent.is_some() {
            return Err(io(
                &self.dir,
                "is a branch: it starts at its pass 1 (its parent's pass); roll back to 1 at the earliest",
            ));
        }
        let k = self.manifest.rolled_back.len() + 1;
        let aside = format!("rolled-back-{k}");
        let to = self.dir.join(&aside);
        std::fs::create_dir_all(&to).map_err(|e| io(&to, e))?;
        let moved: Vec<PassEntry> = self.manifest.passes.split_off(pass);
        for e in &moved {
            let from = self.dir.join(&e.dir);
            std::fs::rename(&from, to.join(&e.dir)).map_err(|x| io(&from, x))?;
        }
        self.manifest.rolled_back.push(RolledBack { after_pass: pass, dir: aside, passes: moved });
        self.manifest.stop = None;
        self.manifest.best_pass = None;
        self.manifest.next_drive = None;
        self.manifest.notes.push(format!("rolled back to pass {pass}; passes after it kept in rolled-back-{k}"));
        self.write_manifest()
    }

    /// A new history in `dir` whose pass 1 is this history's pass `pass` (its drive and response), scored
    /// with `frf`, `inverse` and `settings`: the branch starts with no back-off state (β, best drive,
    /// channel gains) of its parent, exactly like one offline step from that drive
    /// ([`::twr::Iteration::from_drive`]). Returns it with its iteration, whose next drive is written.
    #[allow(clippy::too_many_arguments)]
    pub fn branch(
        &self,
        dir: &Path,
        pass: usize,
        frf: &Frf,
        frf_source: &str,
        inverse: &InverseSettings,
        settings: &IterSettings,
    ) -> Result<(HistoryDir, Iteration), TwrRunError> {
        let (d, r) = self.pass_files(pass)?;
        let target = self.target()?;
        let inv = ::twr::inverse::invert(frf, inverse)?;
        let mut it = ::twr::Iteration::from_drive(&inv, &target, settings.clone(), d.data)?;
        it.set_force_model(frf)?;
        let m = &self.manifest;
        let tsrc = format!("{} ({})", self.dir.join(&m.target).display(), m.target_source);
        let mut b = HistoryDir::create(
            dir,
            &m.system,
            (&m.master, m.master_step_s),
            frf,
            frf_source,
            it.target(),
            &tsrc,
            inverse,
            settings,
        )?;
        b.manifest.parent = Some(Parent { history: self.dir.display().to_string(), pass });
        b.manifest.response_units = m.response_units.clone();
        let what = format!("{} pass {pass} response", self.dir.display());
        let fitted = b.fit_response(&r, &what)?;
        let src = self.dir.join(&m.passes[pass - 1].dir).join("response.csv");
        b.record_pass(&mut it, &fitted, &src.display().to_string())?;
        b.set_next_drive(&it)?;
        Ok((b, it))
    }
}

/// Reads a history directory's manifest (format checked).
pub fn read_manifest(dir: &Path) -> Result<Manifest, TwrRunError> {
    let p = dir.join("manifest.json");
    let s = std::fs::read_to_string(&p).map_err(|e| io(&p, e))?;
    let v: serde_json::Value = serde_json::from_str(&s).map_err(|e| io(&p, format!("JSON: {e}")))?;
    if v.get("format").and_then(|f| f.as_str()) != Some(FORMAT) {
        return Err(io(&p, format!("not a {FORMAT} manifest")));
    }
    serde_json::from_value(v).map_err(|e| io(&p, format!("JSON: {e}")))
}
