//! Read-only caches of parsed modal files and built systems, shared by the instances of one process.
//!
//! Why: the export layer calls `Model::new` at fmi2Instantiate, fmi2Reset and every fmi2SetFMUstate, and
//! `Model::variables` at every fmi2Instantiate. Parsing and validating the default modal file (a few MB of JSON,
//! N × N orthonormality checks, N = 248 modes for the default) and solving the load-bar eigenproblem take tens of milliseconds, which
//! would make a rollback per step unusable. The cached values are immutable (`Arc`), keyed by the file's path,
//! length and modification time (and the parameters, for systems), so an edited file is read again; instances
//! stay independent.
use carbody::dynamics::{Settings, System};
use carbody::ModalFile;
use fmi_export::ModelError;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::SystemTime;

const KEEP: usize = 4;

#[derive(Clone, Debug, PartialEq)]
struct FileKey {
    path: PathBuf,
    len: u64,
    modified: Option<SystemTime>,
}

fn key(path: &Path) -> Result<FileKey, ModelError> {
    let meta =
        std::fs::metadata(path).map_err(|e| ModelError(format!("cannot read modal file {}: {e}", path.display())))?;
    Ok(FileKey { path: path.to_path_buf(), len: meta.len(), modified: meta.modified().ok() })
}

type Files = Vec<(FileKey, Arc<ModalFile>)>;
type Systems = Vec<((FileKey, String), Arc<System>)>;
static FILES: Mutex<Files> = Mutex::new(Vec::new());
static SYSTEMS: Mutex<Systems> = Mutex::new(Vec::new());

fn remember<K, V>(list: &mut Vec<(K, V)>, k: K, v: V) {
    if list.len() >= KEEP {
        list.remove(0);
    }
    list.push((k, v));
}

/// The validated modal file at `path`; errors name the file and the offending field.
pub fn file(path: &Path) -> Result<Arc<ModalFile>, ModelError> {
    let k = key(path)?;
    // A poisoned lock only means another thread panicked while holding it; the list itself is always whole.
    if let Some((_, f)) = FILES.lock().unwrap_or_else(|e| e.into_inner()).iter().find(|(c, _)| *c == k) {
        return Ok(f.clone());
    }
    let f = Arc::new(ModalFile::read(path).map_err(|e| ModelError(format!("modal file {}: {e}", path.display())))?);
    carbody::ports::check_points(&f).map_err(|e| ModelError(format!("{}: {e}", path.display())))?;
    remember(&mut FILES.lock().unwrap_or_else(|e| e.into_inner()), k, f.clone());
    Ok(f)
}

/// The system for `file` (read from `path`) with `settings`.
pub fn system(path: &Path, file: &ModalFile, settings: &Settings) -> Result<Arc<System>, ModelError> {
    // f64's Debug form round-trips, so equal strings mean equal parameters.
    let k = (key(path)?, format!("{settings:?}"));
    if let Some((_, s)) = SYSTEMS.lock().unwrap_or_else(|e| e.into_inner()).iter().find(|(c, _)| *c == k) {
        return Ok(s.clone());
    }
    let s = Arc::new(System::new(file, settings).map_err(|e| ModelError(format!("{}: {e}", path.display())))?);
    remember(&mut SYSTEMS.lock().unwrap_or_else(|e| e.into_inner()), k, s.clone());
    Ok(s)
}
