//! The iteration-history directory (`railrig iterate --history DIR`, format in docs/twr.md "Iteration
//! history"): the FRF used, the target as iterated, and per pass the drive played, the response
//! measured and its errors, written as each pass ends, so a run can be inspected while it runs, resumed
//! from its last drive and rolled back to any pass (`railrig iterate --drive DIR/pass-NNN/drive.csv
//! --response DIR/pass-NNN/response.csv` is the offline step from that pass). A physical rig writes the
//! same layout, pass by pass.
use super::TwrRunError;
use ::twr::inverse::InverseSettings;
use ::twr::iterate::{PassRecord, Stop};
use ::twr::{Frf, IterSettings, Iteration};
use signals::{ChannelInfo, TimeHistory};
use std::path::{Path, PathBuf};

/// Format tag of `manifest.json`; a reader refuses any other.
pub const FORMAT: &str = "railrig-twr-run 1";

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
}

/// `manifest.json`.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Manifest {
    pub format: String,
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
    pub target: String,
    pub target_source: String,
    pub inverse: InverseSettings,
    pub settings: IterSettings,
    pub passes: Vec<PassEntry>,
    /// The drive the iteration would play next (the resume point), when it did not stop.
    pub next_drive: Option<String>,
    pub stop: Option<Stop>,
    pub best_pass: Option<usize>,
    pub notes: Vec<String>,
}

pub struct HistoryDir {
    dir: PathBuf,
    pub manifest: Manifest,
}

fn io(p: &Path, e: impl std::fmt::Display) -> TwrRunError {
    TwrRunError::Input(format!("iteration history {}: {e}", p.display()))
}

fn write_th(p: &Path, dt: f64, names: &[String], unit: &str, data: &[Vec<f64>]) -> Result<(), TwrRunError> {
    let th = TimeHistory::new(dt, names.iter().map(|n| ChannelInfo::new(n.clone(), unit)).collect(), data.to_vec())
        .map_err(|e| io(p, e))?;
    th.write(p).map_err(|e| io(p, e))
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
            return Err(io(dir, "already holds a history (manifest.json); give a new directory"));
        }
        std::fs::create_dir_all(dir).map_err(|e| io(dir, e))?;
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
        ::twr::files::write_frf(&dir.join("frf.frf"), frf)?;
        write_th(&dir.join("target.csv"), frf.dt, &responses, "", target)?;
        let manifest = Manifest {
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
        };
        let h = HistoryDir { dir: dir.to_path_buf(), manifest };
        h.write_manifest()?;
        Ok(h)
    }

    fn write_manifest(&self) -> Result<(), TwrRunError> {
        let p = self.dir.join("manifest.json");
        // non-finite numbers are written as null (failed passes)
        let s = serde_json::to_string_pretty(&self.manifest).map_err(|e| io(&p, e))?;
        std::fs::write(&p, s).map_err(|e| io(&p, e))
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
        write_th(&d.join("response.csv"), m.dt, &m.responses, "", response)?;
        let rec =
            serde_json::to_string_pretty(&serde_json::json!({ "record": p, "channel_gains": it.channel_gains() }))
                .map_err(|e| io(&d, e))?;
        std::fs::write(d.join("pass.json"), rec).map_err(|e| io(&d, e))?;
        let fin = |x: f64| x.is_finite().then_some(x);
        self.manifest.passes.push(PassEntry {
            pass: p.pass,
            dir: name,
            worst_rms_error: fin(p.worst_rms_error),
            score: fin(p.score),
            action: p.action,
            next_beta: p.next_beta,
            channel_gains: it.channel_gains().to_vec(),
        });
        self.manifest.stop = it.finished();
        self.manifest.next_drive = None;
        if it.finished().is_none() {
            let m = &self.manifest;
            write_th(&self.dir.join("next_drive.csv"), m.dt, &m.drives, "m", it.drive())?;
            self.manifest.next_drive = Some("next_drive.csv".into());
        }
        self.write_manifest()
    }

    /// The run's end: stop reason, best pass, notes.
    pub fn finish(&mut self, stop: Stop, best_pass: usize, notes: &[String]) -> Result<(), TwrRunError> {
        self.manifest.stop = Some(stop);
        self.manifest.best_pass = Some(best_pass);
        self.manifest.notes = notes.to_vec();
        self.write_manifest()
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
