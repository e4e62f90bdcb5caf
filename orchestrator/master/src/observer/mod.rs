//! Observers: told after initialization and after every macro step, finished at the end of a run (also after
//! a failed one, so results so far are flushed).
//!
//! Call order (contract): [`Observer::start`] once, [`Observer::record`] at the start time and after every
//! macro step, [`Observer::finish`] once.
mod csv;
mod power_bond;
mod rpc;

pub use self::csv::CsvObserver;
pub use power_bond::{PowerBond, PowerBondObserver, PowerBondReport};
pub use rpc::Rpc3Observer;

use crate::error::{MasterError, Result};
use crate::execution::{Execution, Probe};

pub trait Observer {
    fn start(&mut self, ex: &Execution) -> Result<()>;
    fn record(&mut self, ex: &Execution) -> Result<()>;
    fn finish(&mut self) -> Result<()>;
    /// The variables `record` reads, known after `start`; `None` (the default) means any of them. A run reads
    /// after each step only the connected outputs and what its observers watch, so an observer of a few
    /// variables does not pay for fetching every output of a large FMU.
    fn watched(&self) -> Option<Vec<Probe>> {
        None
    }
}

/// Variables to record and how often.
#[derive(Debug, Clone, Default)]
pub struct Selection {
    /// `component.variable`; empty = every exposed variable (all Real outputs and requested extras).
    pub variables: Vec<String>,
    /// Record every n-th macro step (1 = all); the start and the last point are always recorded.
    pub decimation: u64,
}

impl Selection {
    /// Reads a selection file: one `component.variable` per line, `#` comments, an optional line
    /// `decimation = N`.
    pub fn read(path: &std::path::Path) -> Result<Selection> {
        let text = std::fs::read_to_string(path).map_err(|e| MasterError::Io {
            what: format!("selection file {}", path.display()),
            message: e.to_string(),
        })?;
        let mut s = Selection { variables: Vec::new(), decimation: 1 };
        for (i, line) in text.lines().enumerate() {
            let line = line.split('#').next().unwrap_or("").trim();
            if line.is_empty() {
                continue;
            }
            if let Some(v) = line.strip_prefix("decimation") {
                let v = v.trim().trim_start_matches('=').trim();
                s.decimation = v.parse().ok().filter(|&n: &u64| n >= 1).ok_or_else(|| MasterError::Io {
                    what: format!("selection file {} line {}", path.display(), i + 1),
                    message: format!("decimation must be a whole number >= 1, got '{v}'"),
                })?;
            } else {
                s.variables.push(line.to_string());
            }
        }
        Ok(s)
    }

    /// Resolves the names against the execution's probes.
    pub fn resolve(&self, ex: &Execution) -> Result<Vec<Probe>> {
        if self.variables.is_empty() {
            return Ok(ex.probes().to_vec());
        }
        self.variables
            .iter()
            .map(|n| {
                ex.probe(n).cloned().ok_or_else(|| {
                    MasterError::Structure(format!("recorded variable '{n}' is not exposed: name it with --observe (or in the selection) as component.variable"))
                })
            })
            .collect()
    }
}

/// Should the step just completed be recorded?
fn due(count: u64, decimation: u64, ex: &Execution) -> bool {
    count % decimation.max(1) == 0 || ex.time() >= ex.stop()
}
