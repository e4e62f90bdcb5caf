//! Power-bond observer: for a force–velocity connection pair, the power each side sees,
//! `P_a = input_a·output_a` and `P_b = input_b·output_b` (libcosim ECCO's definition), and the energy residual
//! `∫(P_a − P_b) dt` as a coupling-quality figure; exact coupling gives 0. Reported relative to the energy
//! transmitted, `∫|P_a| dt`.
use super::Observer;
use crate::error::{MasterError, Result};
use crate::view::{ExecutionView, Probe};

/// Four `component.variable` names: side a's input and output, side b's input and output.
#[derive(Debug, Clone, PartialEq)]
pub struct PowerBond {
    pub name: String,
    pub input_a: String,
    pub output_a: String,
    pub input_b: String,
    pub output_b: String,
}

#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PowerBondReport {
    pub name: String,
    /// ∫(P_a − P_b) dt \[J\].
    pub energy_residual: f64,
    /// ∫|P_a − P_b| dt \[J\].
    pub absolute_residual: f64,
    /// ∫|P_a| dt \[J\].
    pub transmitted: f64,
    /// absolute_residual / transmitted (0 when nothing was transmitted).
    pub relative_residual: f64,
}

pub struct PowerBondObserver {
    bonds: Vec<PowerBond>,
    probes: Vec<[Probe; 4]>,
    last_t: f64,
    acc: Vec<[f64; 3]>,
    started: bool,
}

impl PowerBondObserver {
    pub fn new(bonds: Vec<PowerBond>) -> PowerBondObserver {
        PowerBondObserver { bonds, probes: Vec::new(), last_t: 0.0, acc: Vec::new(), started: false }
    }

    pub fn reports(&self) -> Vec<PowerBondReport> {
        self.bonds
            .iter()
            .zip(&self.acc)
            .map(|(b, a)| PowerBondReport {
                name: b.name.clone(),
                energy_residual: a[0],
                absolute_residual: a[1],
                transmitted: a[2],
                relative_residual: if a[2] > 0.0 { a[1] / a[2] } else { 0.0 },
            })
            .collect()
    }
}

impl Observer for PowerBondObserver {
    fn start(&mut self, ex: &dyn ExecutionView) -> Result<()> {
        self.probes.clear();
        for b in &self.bonds {
            let get = |n: &str| {
                ex.probe(n).cloned().ok_or_else(|| {
                    MasterError::Structure(format!(
                        "power bond {}: '{n}' is not exposed (add it with --observe)",
                        b.name
                    ))
                })
            };
            self.probes.push([get(&b.input_a)?, get(&b.output_a)?, get(&b.input_b)?, get(&b.output_b)?]);
        }
        self.acc = vec![[0.0; 3]; self.bonds.len()];
        self.last_t = ex.time().secs();
        self.started = true;
        Ok(())
    }

    fn record(&mut self, ex: &dyn ExecutionView) -> Result<()> {
        let t = ex.time().secs();
        let dt = t - self.last_t;
        self.last_t = t;
        if dt <= 0.0 {
            return Ok(());
        }
        for (p, a) in self.probes.iter().zip(self.acc.iter_mut()) {
            let pa = ex.value(&p[0]) * ex.value(&p[1]);
            let pb = ex.value(&p[2]) * ex.value(&p[3]);
            a[0] += (pa - pb) * dt;
            a[1] += (pa - pb).abs() * dt;
            a[2] += pa.abs() * dt;
        }
        Ok(())
    }

    fn watched(&self) -> Option<Vec<Probe>> {
        Some(self.probes.iter().flatten().cloned().collect())
    }

    fn finish(&mut self) -> Result<()> {
        Ok(())
    }
}
