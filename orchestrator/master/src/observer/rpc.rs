//! RPC III results through the `signals` crate's streaming writer: equidistant samples only (fixed-step
//! algorithms), float32 (Integer outputs exact up to |n| = 2^24, Boolean ones as 0 and 1). One group of
//! samples is held in memory; full groups go to a temporary file next to the destination, and finish writes
//! the last group, patches the header's FRAMES and gives the file its name — at the end of a run, also after
//! a failed or interrupted one, with every recorded step. Memory does not grow with the run.
use super::{Observer, Selection};
use crate::error::{MasterError, Result};
use crate::view::{ExecutionView, Probe};
use signals::rpc3::{Rpc3Writer, WriteOptions};
use signals::ChannelInfo;
use std::path::PathBuf;

pub struct Rpc3Observer {
    path: PathBuf,
    selection: Selection,
    probes: Vec<Probe>,
    /// The first point, held until the second gives the sample interval the header needs.
    first: Option<(f64, Vec<f64>)>,
    writer: Option<Rpc3Writer>,
    last_t: f64,
    dt: f64,
    row: Vec<f64>,
    count: u64,
}

impl Rpc3Observer {
    pub fn new(path: impl Into<PathBuf>, selection: Selection) -> Rpc3Observer {
        Rpc3Observer {
            path: path.into(),
            selection,
            probes: Vec::new(),
            first: None,
            writer: None,
            last_t: 0.0,
            dt: 0.0,
            row: Vec::new(),
            count: 0,
        }
    }
    fn err(&self, message: String) -> MasterError {
        MasterError::Io { what: format!("results file {}", self.path.display()), message }
    }

    /// Samples per channel recorded so far.
    #[cfg(test)]
    pub(crate) fn samples(&self) -> u64 {
        match (&self.writer, &self.first) {
            (Some(w), _) => w.samples(),
            (None, Some(_)) => 1,
            (None, None) => 0,
        }
    }

    fn write(&mut self, t: f64) -> Result<()> {
        if let Some(w) = &mut self.writer {
            let dt = t - self.last_t;
            if ((dt - self.dt).abs()) > 1e-9 * self.dt {
                return Err(self.err(format!(
                    "RPC III needs equidistant samples; recorded points {} s and {t} s break the interval {} s (use CSV for variable-step runs)",
                    self.last_t, self.dt
                )));
            }
            w.write_row(&self.row).map_err(|e| self.err(e.to_string()))?;
        } else if let Some((t0, first)) = self.first.take() {
            let dt = t - t0;
            let channels: Vec<ChannelInfo> = self.probes.iter().map(|p| ChannelInfo::new(p.name.clone(), "")).collect();
            let mut w = Rpc3Writer::create(&self.path, &channels, dt, WriteOptions::float32(), None)
                .map_err(|e| self.err(e.to_string()))?;
            w.write_row(&first).map_err(|e| self.err(e.to_string()))?;
            w.write_row(&self.row).map_err(|e| self.err(e.to_string()))?;
            self.dt = dt;
            self.writer = Some(w);
        } else {
            self.first = Some((t, self.row.clone()));
        }
        self.last_t = t;
        Ok(())
    }
}

impl Observer for Rpc3Observer {
    fn start(&mut self, ex: &dyn ExecutionView) -> Result<()> {
        self.probes = self.selection.resolve(ex)?;
        self.row = vec![0.0; self.probes.len()];
        Ok(())
    }

    fn record(&mut self, ex: &dyn ExecutionView) -> Result<()> {
        // RPC III has one sample interval: the last point is kept only where the decimation lands on it (a
        // shortened last step could not be stored)
        let record = self.count % self.selection.decimation.max(1) == 0;
        self.count += 1;
        if !record {
            return Ok(());
        }
        for (v, p) in self.row.iter_mut().zip(&self.probes) {
            *v = ex.value(p);
        }
        self.write(ex.time().secs())
    }

    fn watched(&self) -> Option<Vec<Probe>> {
        Some(self.probes.clone())
    }

    fn finish(&mut self) -> Result<()> {
        match self.writer.take() {
            Some(w) => w.finish().map_err(|e| self.err(e.to_string())),
            None => Err(self.err("fewer than two recorded points: nothing to write as RPC III".into())),
        }
    }
}
