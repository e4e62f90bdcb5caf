//! Two `rr_switch` FMUs linked by a Real and a String connection, fed by a sine drive (String connection
//! tests, library and CLI).
use super::switch_fmu;
use cosim::system::{ConnectorKind, SystemConnector, SystemStructure};

pub const H_NS: i64 = 1_000_000;
pub const STEPS: usize = 500;

/// d(t) = sin(2π·5·t), sampled at the step: 2.5 periods over the run, 4 sign changes inside it.
pub fn drive_samples() -> Vec<f64> {
    (0..=STEPS).map(|i| (2.0 * std::f64::consts::PI * 5.0 * i as f64 * H_NS as f64 * 1e-9).sin()).collect()
}

pub fn system() -> SystemStructure {
    let f = switch_fmu();
    let mut s = SystemStructure { name: "switches".into(), ..Default::default() };
    s.add_component("a", f).real("k", 1.0);
    s.add_component("b", f).real("k", 2.0);
    s.connectors.push(SystemConnector { name: "drive".into(), kind: ConnectorKind::Input });
    s.connect("drive", "a.u");
    s.connect("a.y", "b.u");
    s.connect("a.sign", "b.mode");
    s
}

pub fn sign_changes(a: &[f64]) -> usize {
    a.windows(2).filter(|w| (w[0] >= 0.0) != (w[1] >= 0.0)).count()
}
