//! The rig with the TWR controller inside (docs/rig.md, "TWR inside"): `rr_twr`'s drives `u1..u6` feed the
//! drive inputs' actuators, `u7` the coupler actuator, and the rig's outputs named by the target's channels feed
//! `y1..yn`, so identification and iteration run in any FMI tool that runs the archive.
use super::{Rig, RigError, DRIVES};
use cosim::system::{Connection, Endpoint, Linear, SystemStructure};
use std::path::Path;

/// Component name of the TWR controller in the rig.
pub const TWR: &str = "twr";

/// What the rig takes from the controller's target: the response channels (rig outputs `component.variable`,
/// in the target's order without the coupler channel) and how long the run lasts.
#[derive(Debug, Clone, PartialEq)]
pub struct TwrTarget {
    pub(crate) responses: Vec<String>,
    /// One pass of the target \[s\] (samples × interval).
    pub length: f64,
}

impl TwrTarget {
    /// The target's channels without `coupler_channel`; each must name a component of `sys` as
    /// `component.variable`. `file` names the target in errors.
    pub fn of(
        th: &signals::TimeHistory,
        coupler_channel: &str,
        sys: &SystemStructure,
        file: &str,
    ) -> Result<TwrTarget, RigError> {
        let mut responses = Vec::new();
        for c in th.channels.iter().filter(|c| c.name != coupler_channel) {
            let comp = c.name.split_once('.').map(|(comp, _)| comp);
            if !comp.is_some_and(|comp| sys.components.iter().any(|k| k.name == comp)) {
                return Err(RigError::Setup(format!(
                    "TWR target {file}: channel '{}' does not name a rig output as component.variable (e.g. \
                     car.acc.AZN11)",
                    c.name
                )));
            }
            responses.push(c.name.clone());
        }
        if responses.is_empty() || responses.len() > 16 {
            return Err(RigError::Setup(format!(
                "TWR target {file}: {} response channels; rr_twr takes 1 to 16",
                responses.len()
            )));
        }
        Ok(TwrTarget { responses, length: th.len() as f64 * th.dt })
    }
}

impl Rig {
    /// The rig with `twr` (an rr_twr FMU) connected: its drive `u<k>` plays into drive input k's actuator (the
    /// vertical ones offset to the bolster's rest height by an SSP LinearTransformation, as the drive inputs
    /// are), `u7` into the coupler actuator, and `target`'s responses into `y1..`. The DefaultExperiment stops after `duration` \[s\].
    pub fn with_twr(&self, twr: &Path, target: &TwrTarget, duration: f64) -> SystemStructure {
        let mut s = self.without_drive_inputs();
        let h = &self.rest.heights;
        s.add_component(TWR, twr);
        for (k, (_, comp)) in DRIVES.iter().enumerate() {
            let offset = match *comp {
                "a_zl" | "a_zr" => h.bolster_z[0],
                "b_zl" | "b_zr" => h.bolster_z[1],
                _ => 0.0,
            };
            s.connections.push(Connection {
                start: Endpoint::new(TWR, &format!("u{}", k + 1)),
                end: Endpoint::new(comp, "cmd"),
                transform: (offset != 0.0).then_some(Linear { factor: 1.0, offset }),
            });
        }
        for (i, r) in target.responses.iter().enumerate() {
            let (comp, var) = r.split_once('.').expect("checked by TwrTarget::of");
            s.connections.push(Connection {
                start: Endpoint::new(comp, var),
                end: Endpoint::new(TWR, &format!("y{}", i + 1)),
                transform: None,
            });
        }
        s.stop_time = Some(duration);
        s
    }
}
