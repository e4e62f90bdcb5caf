//! The rig with its drive played by `rr_player` (docs/rig.md, "Playing a drive"): the drive inputs `u1..u7`
//! become the player's outputs of the same names, so the archive has no open system inputs and any FMI tool
//! runs it as it stands (libcosim refuses SSP system-level connectors).
use super::{Rig, RigError, DRIVES};
use cosim::system::{Connection, Endpoint};
use std::path::Path;

/// Component name of the drive player in the rig.
pub const PLAYER: &str = "drive";

/// What the rig needs to know of a drive file: the channels it plays (a subset of `u1..u7`, file order) and the
/// time of its last sample \[s\] (the run's default stop time).
#[derive(Debug, Clone, PartialEq)]
pub struct Drive {
    pub(crate) channels: Vec<String>,
    pub(crate) end: f64,
}

/// The unit a drive channel must have when the file states one.
fn unit_of(input: &str) -> &'static str {
    if input == "u7" {
        "N"
    } else {
        "m"
    }
}

impl Drive {
    /// Checks the channels of a time history against the rig's drive inputs: each must be one of `u1..u7`, in
    /// the input's unit where the file states one; at least one. `file` names the file in errors.
    pub fn of(th: &signals::TimeHistory, file: &str) -> Result<Drive, RigError> {
        let mut channels = Vec::new();
        for c in &th.channels {
            if !DRIVES.iter().any(|(u, _)| *u == c.name) {
                return Err(RigError::Setup(format!(
                    "drive file {file}: channel '{}' is not a drive input of the rig (u1..u7, docs/rig.md)",
                    c.name
                )));
            }
            if !c.unit.is_empty() && c.unit != unit_of(&c.name) {
                return Err(RigError::Setup(format!(
                    "drive file {file}: channel '{}' is in '{}', the rig's input is in '{}'",
                    c.name,
                    c.unit,
                    unit_of(&c.name)
                )));
            }
            channels.push(c.name.clone());
        }
        let samples = th.data.first().map_or(0, Vec::len);
        if channels.is_empty() || samples == 0 {
            return Err(RigError::Setup(format!("drive file {file}: no channel or no sample to play")));
        }
        Ok(Drive { channels, end: (samples - 1) as f64 * th.dt })
    }
}

impl Rig {
    /// The rig with `player` (an rr_player FMU whose packaged drive has `drive`'s channels) feeding the drive
    /// inputs: each channel drives its actuator's command, the vertical ones offset to the bolster's rest
    /// height through the player's `<channel>.offset` (a parameter binding every tool applies, where an SSP
    /// LinearTransformation is not read by all). Inputs without a channel stay at their rest command. The
    /// DefaultExperiment stops at the drive's last sample.
    pub fn with_player(&self, player: &Path, drive: &Drive) -> cosim::system::SystemStructure {
        let mut s = self.without_drive_inputs();
        let h = &self.rest.heights;
        let p = s.add_component(PLAYER, player);
        for ch in &drive.channels {
            let offset = match DRIVES.iter().find(|(u, _)| u == ch).map(|(_, c)| *c) {
                Some("a_zl" | "a_zr") => h.bolster_z[0],
                Some("b_zl" | "b_zr") => h.bolster_z[1],
                _ => 0.0,
            };
            p.real(&format!("{ch}.offset"), offset);
        }
        for ch in &drive.channels {
            let (_, comp) = DRIVES.iter().find(|(u, _)| u == ch).expect("checked by Drive::of");
            s.connections.push(Connection {
                start: Endpoint::new(PLAYER, ch),
                end: Endpoint::new(comp, "cmd"),
                transform: None,
            });
        }
        s.stop_time = Some(drive.end);
        s
    }
}
