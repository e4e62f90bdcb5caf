//! The method end to end (`railrig pipeline CASE --out DIR`, docs/pipeline.md): line data → compression →
//! noise and identification on the virtual rig → drive iteration → fatigue evaluation → `summary.json` and
//! `report.html`, every stage in-process through the library functions the single commands use.
//!
//! State: after each stage its result is written to `DIR/stages/NAME.json` and its key to `DIR/state.json`.
//! A stage's key is a hash of the case tables it reads, of the files it reads from outside DIR (a user's line
//! record, the FMUs) and of the keys of the stages whose outputs it reads; a re-run with the same DIR keeps
//! every stage whose key and outputs are unchanged and redoes the others. The report stage always runs.
//!
//! | module | what |
//! |---|---|
//! | `case` | the `[pipeline]` table |
//! | `stages` | the stages |
//! | `html` | the report page |
pub(crate) mod case;
mod html;
mod stages;

use crate::case::CaseFile;
use crate::rig::{Fmus, LoadCase};
use anyhow::{anyhow, bail, Context, Result};
use case::PipelineCase;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The stages, in the order they run.
pub const STAGES: [&str; 6] = ["line", "compress", "identify", "iterate", "fatigue", "report"];

/// Format tags of `state.json` and `summary.json`.
pub(crate) const STATE_FORMAT: &str = "railrig-pipeline-state 1";
pub(crate) const SUMMARY_FORMAT: &str = "railrig-pipeline-summary 1";

/// What the pipeline tells its caller while it runs (the CLI draws one progress bar per stage).
#[derive(Debug, Clone)]
pub enum Event {
    /// A stage begins; `kept` = its saved result is reused, not recomputed.
    Stage {
        index: usize,
        name: &'static str,
        kept: bool,
    },
    /// Work units of the running stage (samples, passes), when known.
    Length(u64),
    Position(u64),
    Message(String),
    /// The running stage ended after `wall_s` seconds (0 when kept).
    Done {
        name: &'static str,
        wall_s: f64,
    },
}

/// The progress sink: shared, so the stages can hand it to streaming readers.
pub type Progress = Arc<dyn Fn(Event) + Send + Sync>;

/// Where the rig's FMUs come from (packaged on demand by the caller).
pub(crate) type FmuSource<'a> = dyn FnMut(LoadCase) -> Result<Fmus> + 'a;

/// How to run.
pub struct Options {
    /// Stop after this stage (its state saved), e.g. to resume later.
    pub stop_after: Option<String>,
}

/// The case file as the stages read it.
pub(crate) struct Case {
    pub(crate) path: PathBuf,
    /// Folder of the case file (relative paths in it are taken from here).
    pub(crate) base: PathBuf,
    pub(crate) raw: toml::Table,
    pub(crate) file: CaseFile,
    pub(crate) p: PipelineCase,
}

impl Case {
    pub(crate) fn read(path: &Path) -> Result<Case> {
        let text = std::fs::read_to_string(path).with_context(|| format!("case file {}", path.display()))?;
        let file = CaseFile::parse(&text).map_err(|e| anyhow!("case file {}: {e}", path.display()))?;
        let raw: toml::Table =
            text.parse().map_err(|e: toml::de::Error| anyhow!("case file {}: {e}", path.display()))?;
        let p = match raw.get("pipeline") {
            None => PipelineCase::default(),
            Some(v @ toml::Value::Table(_)) => {
                pipeline_table(v).map_err(|e| anyhow!("case file {}: {e}", path.display()))?
            }
            Some(_) => bail!("case file {}: `pipeline` must be a table ([pipeline])", path.display()),
        };
        p.check().map_err(|e| anyhow!("case file {}: {e}", path.display()))?;
        if file.fatigue.as_ref().is_some_and(|f| !f.duty.is_empty()) {
            bail!(
                "case file {}: [[fatigue.duty]]: the pipeline evaluates the record it iterates; a duty cycle of several records is `railrig fatigue --case` on the pipelines' results",
                path.display()
            );
        }
        let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Ok(Case { path: path.to_path_buf(), base, raw, file, p })
    }

    /// A table as canonical text for the stage keys ("" when absent).
    pub(crate) fn section(&self, name: &str) -> String {
        self.raw.get(name).map(|v| toml::to_string(v).unwrap_or_else(|_| format!("{v:?}"))).unwrap_or_default()
    }
}

/// `[pipeline]`; a wrong type is named with its key (the deserializer's message alone does not say which).
fn pipeline_table(v: &toml::Value) -> Result<PipelineCase, String> {
    v.clone().try_into().map_err(|e: toml::de::Error| {
        let culprit = v.as_table().and_then(|t| {
            t.iter()
                .find(|(k, x)| {
                    let mut one = toml::Table::new();
                    one.insert(k.to_string(), (*x).clone());
                    toml::Value::Table(one).try_into::<PipelineCase>().is_err()
                })
                .map(|(k, _)| k.clone())
        });
        match culprit {
            Some(k) if !e.message().contains(&format!("`{k}`")) => format!("[pipeline] {k}: {}", e.message()),
            _ => format!("[pipeline]: {}", e.message()),
        }
    })
}

/// FNV-1a, 64 bit: change detection of stage inputs (not a security hash).
#[derive(Clone)]
pub(crate) struct Key(u64);

impl Key {
    pub(crate) fn new(stage: &str) -> Key {
        let mut k = Key(0xcbf2_9ce4_8422_2325);
        k.text(stage);
        k
    }
    pub(crate) fn bytes(&mut self, b: &[u8]) -> &mut Self {
        for &x in b {
            self.0 ^= x as u64;
            self.0 = self.0.wrapping_mul(0x0100_0000_01b3);
        }
        // a separator, so ("ab", "c") and ("a", "bc") differ
        self.0 ^= 0xff;
        self.0 = self.0.wrapping_mul(0x0100_0000_01b3);
        self
    }
    pub(crate) fn text(&mut self, s: &str) -> &mut Self {
        self.bytes(s.as_bytes())
    }
    /// A file's contents (streamed).
    pub(crate) fn file(&mut self, p: &Path) -> Result<&mut Self> {
        use std::io::Read;
        let mut f = std::fs::File::open(p).with_context(|| format!("reading {}", p.display()))?;
        let mut buf = vec![0u8; 1 << 16];
        loop {
            let n = f.read(&mut buf).with_context(|| format!("reading {}", p.display()))?;
            if n == 0 {
                break;
            }
            for &x in &buf[..n] {
                self.0 ^= x as u64;
                self.0 = self.0.wrapping_mul(0x0100_0000_01b3);
            }
        }
        Ok(self.text(""))
    }
    pub(crate) fn hex(&self) -> String {
        format!("{:016x}", self.0)
    }
}

/// `state.json`.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
struct State {
    format: String,
    case: String,
    /// Per finished stage: its key, wall time and the Unix time it finished.
    stages: std::collections::BTreeMap<String, StageState>,
    /// Every stage of every run, in order: ran or kept.
    log: Vec<LogEntry>,
}

#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
struct StageState {
    key: String,
    wall_s: f64,
    finished_unix_s: u64,
}

#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
struct LogEntry {
    run: usize,
    stage: String,
    action: String,
    key: String,
    wall_s: f64,
}

impl State {
    fn read(dir: &Path, case: &Path) -> Result<State> {
        let p = dir.join("state.json");
        if !p.exists() {
            return Ok(State {
                format: STATE_FORMAT.into(),
                case: case.display().to_string(),
                stages: Default::default(),
                log: Vec::new(),
            });
        }
        let s = std::fs::read_to_string(&p).with_context(|| format!("reading {}", p.display()))?;
        let st: State = serde_json::from_str(&s).map_err(|e| anyhow!("{}: {e}", p.display()))?;
        if st.format != STATE_FORMAT {
            bail!("{}: not a {STATE_FORMAT} file (format {:?}); give another --out", p.display(), st.format);
        }
        Ok(st)
    }
    fn write(&self, dir: &Path) -> Result<()> {
        write_json(&dir.join("state.json"), &serde_json::to_value(self)?)
    }
}

/// Writes JSON through a temporary file and a rename, so a kill never leaves half a file.
pub(crate) fn write_json(p: &Path, v: &Value) -> Result<()> {
    signals::file::atomic::write_atomic(p, serde_json::to_string_pretty(v)?.as_bytes())
        .with_context(|| format!("writing {}", p.display()))
}

fn read_json(p: &Path) -> Option<Value> {
    serde_json::from_str(&std::fs::read_to_string(p).ok()?).ok()
}

/// Runs the pipeline on `case_path` into `dir`; returns the summary (also written to `DIR/summary.json`),
/// or `None` when stopped after an earlier stage by [`Options::stop_after`].
pub fn run(
    case_path: &Path,
    dir: &Path,
    opts: &Options,
    fmus: &mut FmuSource,
    progress: Progress,
) -> Result<Option<Value>> {
    if let Some(s) = &opts.stop_after {
        if !STAGES.contains(&s.as_str()) {
            bail!("--stop-after {s}: the stages are {}", STAGES.join(", "));
        }
    }
    let case = Case::read(case_path)?;
    std::fs::create_dir_all(dir.join("stages")).with_context(|| format!("creating {}", dir.display()))?;
    let mut state = State::read(dir, case_path)?;
    let run_no = state.log.iter().map(|l| l.run).max().unwrap_or(0) + 1;
    let t0 = std::time::Instant::now();
    let mut ctx =
        stages::Ctx { case: &case, dir, fmus, progress: progress.clone(), keys: Default::default(), loaded: None };
    let mut records = serde_json::Map::new();
    for (index, &name) in STAGES.iter().enumerate() {
        // the key may package the FMUs (identify): counted in the stage's wall time
        let ts = std::time::Instant::now();
        let key = stages::key(&mut ctx, name)?;
        let rec_path = dir.join("stages").join(format!("{name}.json"));
        let saved = (name != "report")
            .then(|| state.stages.get(name).filter(|s| s.key == key))
            .flatten()
            .and_then(|_| read_json(&rec_path))
            .filter(|r| stages::outputs_exist(dir, r));
        let kept = saved.is_some();
        progress(Event::Stage { index, name, kept });
        let rec = match saved {
            Some(r) => r,
            None => {
                state.stages.remove(name);
                state.write(dir)?;
                let r = stages::run(&mut ctx, name, &key, &records).with_context(|| format!("stage {name}"))?;
                write_json(&rec_path, &r)?;
                r
            }
        };
        let wall = if kept { 0.0 } else { ts.elapsed().as_secs_f64() };
        if !kept {
            let finished =
                std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs());
            state.stages.insert(name.into(), StageState { key: key.clone(), wall_s: wall, finished_unix_s: finished });
        }
        state.log.push(LogEntry {
            run: run_no,
            stage: name.into(),
            action: if kept { "kept" } else { "ran" }.into(),
            key: key.clone(),
            wall_s: wall,
        });
        state.write(dir)?;
        progress(Event::Done { name, wall_s: wall });
        ctx.keys.insert(name, key);
        records.insert(name.into(), rec);
        if opts.stop_after.as_deref() == Some(name) {
            return Ok(None);
        }
    }
    let summary = records.remove("report").ok_or_else(|| anyhow!("no report record"))?;
    let mut summary = summary;
    summary["wall_s"] = json!(t0.elapsed().as_secs_f64());
    summary["run"] = json!(run_no);
    summary["stages"] = Value::Array(
        state
            .log
            .iter()
            .filter(|l| l.run == run_no)
            .map(|l| json!({"stage": l.stage, "action": l.action, "key": l.key, "wall_s": l.wall_s}))
            .collect(),
    );
    write_json(&dir.join("summary.json"), &summary)?;
    Ok(Some(summary))
}
