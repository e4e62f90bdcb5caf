//! Observers: told after initialization and after every macro step, finished at the end of a run (also after
//! a failed one, so results so far are flushed).
//!
//! Call order (contract): [`Observer::start`] once, [`Observer::record`] at the start time and after every
//! macro step, [`Observer::finish`] once. An observer sees the execution through [`ExecutionView`] only: it
//! reads, it cannot step.
mod csv;
mod power_bond;
mod rpc;

pub use self::csv::CsvObserver;
pub use power_bond::{PowerBond, PowerBondObserver, PowerBondReport};
pub use rpc::Rpc3Observer;

use crate::error::{MasterError, Result};
use crate::view::{ExecutionView, Probe};

pub trait Observer {
    fn start(&mut self, ex: &dyn ExecutionView) -> Result<()>;
    fn record(&mut self, ex: &dyn ExecutionView) -> Result<()>;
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
    pub(crate) fn resolve(&self, ex: &dyn ExecutionView) -> Result<Vec<Probe>> {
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
fn due(count: u64, decimation: u64, ex: &dyn ExecutionView) -> bool {
    count % decimation.max(1) == 0 || ex.time() >= ex.stop()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::time::Time;

    /// Values of two variables of one member, set by the test instead of stepped by an execution.
    struct Scripted {
        t: Time,
        stop: Time,
        probes: Vec<Probe>,
        values: Vec<f64>,
    }

    impl ExecutionView for Scripted {
        fn time(&self) -> Time {
            self.t
        }
        fn stop(&self) -> Time {
            self.stop
        }
        fn probes(&self) -> &[Probe] {
            &self.probes
        }
        fn value(&self, p: &Probe) -> f64 {
            self.values[p.index]
        }
    }

    #[test]
    fn an_observer_needs_only_a_view() {
        let probes = ["b.x", "b.y"].iter().enumerate().map(|(index, n)| Probe {
            name: n.to_string(),
            member: 0,
            index,
            kind: crate::view::ProbeKind::Real,
        });
        let mut view = Scripted { t: Time(0), stop: Time(500_000_000), probes: probes.collect(), values: vec![0.0; 2] };
        let path = std::env::temp_dir().join(format!("cosim-view-{}.csv", std::process::id()));
        let mut csv = CsvObserver::new(&path, Selection { variables: vec!["b.y".into()], decimation: 2 });
        csv.start(&view).unwrap();
        for n in 0..=5 {
            view.t = Time(n * 100_000_000);
            view.values = vec![-1.0, 1.5 * n as f64];
            csv.record(&view).unwrap();
        }
        csv.finish().unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        std::fs::remove_file(&path).unwrap();
        // every second point, and the stop time whatever the decimation
        assert_eq!(text, "time,b.y\n0,0\n0.2,3\n0.4,6\n0.5,7.5\n");
        assert_eq!(csv.rows, 4);

        let mut missing = CsvObserver::new(&path, Selection { variables: vec!["b.z".into()], decimation: 1 });
        let e = missing.start(&view).unwrap_err().to_string();
        assert!(e.contains("'b.z' is not exposed"), "{e}");
    }

    /// A Real, an Integer and a Boolean variable, `n` steps of 1 ms: x = sin, counter = 3·n − 40000, flag on
    /// odd steps.
    fn typed_view() -> Scripted {
        use crate::view::ProbeKind;
        let kinds = [("b.x", ProbeKind::Real), ("b.counter", ProbeKind::Integer), ("b.flag", ProbeKind::Boolean)];
        let probes =
            kinds.iter().enumerate().map(|(index, &(n, kind))| Probe { name: n.to_string(), member: 0, index, kind });
        Scripted { t: Time(0), stop: Time(10_000_000_000), probes: probes.collect(), values: vec![0.0; 3] }
    }

    fn set(view: &mut Scripted, n: i64) {
        view.t = Time(n * 1_000_000);
        view.values = vec![(n as f64 * 1e-3).sin(), (3 * n - 40_000) as f64, (n % 2) as f64];
    }

    fn temporaries(dir: &std::path::Path) -> Vec<std::path::PathBuf> {
        std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.to_string_lossy().contains(signals::file::atomic::TEMP_MARK))
            .collect()
    }

    #[test]
    fn rpc3_streams_to_disk_and_keeps_integers_and_booleans_exact() {
        let dir = std::env::temp_dir().join(format!("cosim-rpc-stream-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("out.rsp");
        let mut view = typed_view();
        let mut rpc = Rpc3Observer::new(&path, Selection { variables: Vec::new(), decimation: 1 });
        rpc.start(&view).unwrap();
        let n = 100_000;
        for k in 0..n {
            set(&mut view, k);
            rpc.record(&view).unwrap();
        }
        // the full groups (2048 points × 3 channels × 4 bytes) are on disk already, but for the 64 KiB write
        // buffer, in the temporary file; the destination is not there yet
        let tmp = temporaries(&dir);
        assert_eq!(tmp.len(), 1);
        let on_disk = std::fs::metadata(&tmp[0]).unwrap().len();
        let groups = (n as u64 / 2048) * 2048 * 3 * 4;
        assert!(on_disk + (1 << 16) >= groups, "{on_disk} bytes written before finish, {groups} in full groups");
        assert!(!path.exists());
        assert_eq!(rpc.samples(), n as u64);
        rpc.finish().unwrap();
        assert!(temporaries(&dir).is_empty());
        let th = signals::TimeHistory::read(&path).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        assert_eq!(th.len(), n as usize);
        assert!((th.dt - 1e-3).abs() < 1e-12);
        for k in 0..n as usize {
            assert_eq!(th.data[0][k], ((k as f64 * 1e-3).sin() as f32) as f64);
            assert_eq!(th.data[1][k], (3 * k as i64 - 40_000) as f64, "integer exact in float32 below 2^24");
            assert_eq!(th.data[2][k], (k % 2) as f64);
        }
    }

    #[test]
    fn csv_writes_integers_as_whole_numbers_and_appears_at_finish() {
        let dir = std::env::temp_dir().join(format!("cosim-csv-stream-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("out.csv");
        std::fs::write(&path, "previous results").unwrap();
        let mut view = typed_view();
        let mut csv = CsvObserver::new(&path, Selection { variables: Vec::new(), decimation: 1 });
        csv.start(&view).unwrap();
        for k in 0..3 {
            set(&mut view, k);
            csv.record(&view).unwrap();
        }
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "previous results");
        csv.finish().unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        let x = |k: i64| (k as f64 * 1e-3).sin();
        assert_eq!(
            text,
            format!("time,b.x,b.counter,b.flag\n0,0,-40000,0\n0.001,{},-39997,1\n0.002,{},-39994,0\n", x(1), x(2))
        );
    }
}
