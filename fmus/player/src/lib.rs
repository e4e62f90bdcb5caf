//! `rr_player`: the drive player. Plays a time history (RPC III or CSV) onto one output per channel, named as
//! the channel, so that any FMI tool can run the rig with a drive file: hold or linear interpolation, an
//! offset and a scale per channel, a start time and repeats (fatigue runs play the drive many times).
//!
//! The channels (and so the outputs) come from the packaged file `resources/drive.{drv,rsp,csv}`; the
//! parameter `file` plays another file that has those channels in the same units. Ports: docs/ports.md.
mod playback;

pub use playback::{Interpolation, Position, Schedule};

use fmi_export::{DefaultExperiment, Io, Log, Model, ModelError, ModelInfo, Resources, StepOutcome, Var};
use signals::{ChannelInfo, TimeHistory};
use std::path::{Path, PathBuf};

pub mod vr {
    pub const TIME: u32 = 0;
    pub const FILE: u32 = 1;
    pub const INTERPOLATION: u32 = 2;
    pub const REPEATS: u32 = 3;
    pub const START: u32 = 4;
    pub const PASS: u32 = 5;
    pub const FINISHED: u32 = 6;
    pub const PASS_LENGTH: u32 = 7;
    pub const DT: u32 = 8;
    /// Output of channel c: `OUT0 + c`; its scale `SCALE0 + 2c`, its offset `SCALE0 + 2c + 1`.
    pub const OUT0: u32 = 100;
    pub const SCALE0: u32 = 1_000_000;
}

/// Names of the packaged drive, in the order they are looked for.
/// Largest `repeats`: one below the Integer's limit, so the `pass` output (repeats + 1 after the last pass)
/// stays representable.
pub const REPEATS_MAX: i32 = i32::MAX - 1;
pub const RESOURCE_NAMES: [&str; 4] = ["drive.drv", "drive.rsp", "drive.tim", "drive.csv"];
const RESERVED: [&str; 9] =
    ["time", "file", "interpolation", "repeats", "start", "pass", "finished", "record.length", "record.dt"];

/// The packaged drive file in `res`.
fn resource_file(res: &Resources) -> Result<PathBuf, ModelError> {
    let found: Vec<PathBuf> = RESOURCE_NAMES.iter().filter_map(|n| res.path(n).ok()).filter(|p| p.is_file()).collect();
    match found.as_slice() {
        [one] => Ok(one.clone()),
        [] => Err(ModelError(format!(
            "rr_player: no drive in the FMU's resources (expected one of {})",
            RESOURCE_NAMES.join(", ")
        ))),
        _ => Err(ModelError(format!("rr_player: more than one drive in the FMU's resources: {found:?}"))),
    }
}

fn read(path: &Path) -> Result<TimeHistory, ModelError> {
    let th = TimeHistory::read(path).map_err(|e| ModelError(format!("rr_player: {e}")))?;
    if th.is_empty() {
        return Err(ModelError(format!("rr_player: {} holds no samples", path.display())));
    }
    for (c, d) in th.data.iter().enumerate() {
        if let Some(i) = d.iter().position(|x| !x.is_finite()) {
            return Err(ModelError(format!(
                "rr_player: {}: channel '{}' sample {i} is {} (a drive must be finite)",
                path.display(),
                th.channels[c].name,
                d[i]
            )));
        }
    }
    Ok(th)
}

/// The packaged file's channels, checked to make valid, distinct output names.
fn channels(path: &Path) -> Result<Vec<ChannelInfo>, ModelError> {
    let th = read(path)?;
    for (i, c) in th.channels.iter().enumerate() {
        let bad = c.name.is_empty()
            || c.name.contains(['\0', '\n'])
            || RESERVED.contains(&c.name.as_str())
            || c.name.ends_with(".scale")
            || c.name.ends_with(".offset");
        if bad || th.channels[..i].iter().any(|o| o.name == c.name) {
            return Err(ModelError(format!(
                "rr_player: {}: channel name '{}' cannot name an output (empty, reserved or repeated)",
                path.display(),
                c.name
            )));
        }
    }
    Ok(th.channels)
}

pub struct Player {
    resource: PathBuf,
    /// The `file` parameter the record was read for ("" = the resource).
    loaded_for: String,
    channels: Vec<ChannelInfo>,
    /// `record[c]`: the samples of output channel c.
    record: Vec<Vec<f64>>,
    dt: f64,
}

impl Player {
    fn load(resource: PathBuf, channels: Vec<ChannelInfo>, file: &str) -> Result<Player, ModelError> {
        let path = if file.is_empty() { resource.clone() } else { PathBuf::from(file) };
        let mut th = read(&path)?;
        let mut record = Vec::with_capacity(channels.len());
        for c in &channels {
            let k = th.channel_index(&c.name).ok_or_else(|| {
                let have: Vec<&str> = th.channels.iter().map(|c| c.name.as_str()).collect();
                ModelError(format!("rr_player: parameter 'file' = '{file}': no channel '{}' (it has {have:?})", c.name))
            })?;
            let unit = &th.channels[k].unit;
            if !c.unit.is_empty() && !unit.is_empty() && *unit != c.unit {
                return Err(ModelError(format!(
                    "rr_player: parameter 'file' = '{file}': channel '{}' is in '{unit}', the FMU plays it in '{}'",
                    c.name, c.unit
                )));
            }
            record.push(std::mem::take(&mut th.data[k]));
        }
        Ok(Player { resource, loaded_for: file.to_string(), channels, record, dt: th.dt })
    }

    fn schedule(&self, io: &Io) -> Schedule {
        Schedule {
            dt: self.dt,
            samples: self.record[0].len(),
            start: io.real(vr::START),
            repeats: io.integer(vr::REPEATS).max(0) as u64,
        }
    }

    /// Re-reads the record when `file` names another file than the one loaded (set before initialization, or a
    /// restored FMU state of another setting).
    fn reload_if_changed(&mut self, io: &Io) -> Result<(), ModelError> {
        if io.string(vr::FILE) != self.loaded_for {
            *self = Player::load(self.resource.clone(), std::mem::take(&mut self.channels), io.string(vr::FILE))?;
        }
        Ok(())
    }

    fn write_outputs(&self, io: &mut Io, t: f64) -> Result<(), ModelError> {
        let sched = self.schedule(io);
        let how = Interpolation::from_code(io.integer(vr::INTERPOLATION)).ok_or_else(|| {
            ModelError(format!(
                "rr_player: parameter 'interpolation' = {} (0 hold, 1 linear)",
                io.integer(vr::INTERPOLATION)
            ))
        })?;
        for (c, rec) in self.record.iter().enumerate() {
            let (scale, offset) = (io.real(vr::SCALE0 + 2 * c as u32), io.real(vr::SCALE0 + 2 * c as u32 + 1));
            let y = scale * sched.value(rec, t, how) + offset;
            if !y.is_finite() {
                return Err(ModelError(format!(
                    "rr_player: output '{}' would be {y} at t = {t} s (scale {scale}, offset {offset})",
                    self.channels[c].name
                )));
            }
            io.set_real(vr::OUT0 + c as u32, y);
        }
        let p = sched.position(t);
        io.set_integer(vr::PASS, p.pass.min(i32::MAX as u64) as i32);
        io.set_boolean(vr::FINISHED, sched.end().is_some_and(|end| t >= end));
        Ok(())
    }
}

impl Model for Player {
    const INFO: ModelInfo = ModelInfo {
        identifier: "rr_player",
        name: "rr_player",
        description: "RailRig drive player: plays a time history (RPC III or CSV) onto one output per channel",
        author: "RailRig",
        version: env!("CARGO_PKG_VERSION"),
        variable_step: true,
        input_derivative_order: 0,
        max_output_derivative_order: 0,
        needs_resources: true,
        default_experiment: Some(DefaultExperiment {
            start_time: 0.0,
            stop_time: 1.0,
            tolerance: None,
            step_size: Some(2.5e-4),
        }),
        log_categories: &[("logModel", "Initialization: the file played, its channels and length")],
    };

    fn variables(res: &Resources) -> Result<Vec<Var>, ModelError> {
        let channels = channels(&resource_file(res)?)?;
        let mut v = vec![
            Var::time(vr::TIME),
            Var::string("file", vr::FILE).parameter("").describe("Path of another time-history file (RPC III or .csv) with the packaged channels in the same units (empty: the packaged drive)"),
            Var::integer("interpolation", vr::INTERPOLATION).parameter(1).min(0.0).max(1.0).describe("Between samples: 0 hold the last sample, 1 linear"),
            Var::integer("repeats", vr::REPEATS).parameter(1).min(0.0).max(REPEATS_MAX as f64).describe("Passes of the record to play (0: without end); after the last pass its last sample is held"),
            Var::real("start", vr::START).parameter(0.0).unit("s").min(-1e9).max(1e9).describe("Time at which the record's first sample plays (held before)"),
            Var::integer("pass", vr::PASS).output().no_feedthrough().describe("Pass being played (1-based); repeats + 1 once the last pass has ended"),
            Var::boolean("finished", vr::FINISHED).output().no_feedthrough().describe("True once the last sample of the last pass is reached"),
            Var::real("record.length", vr::PASS_LENGTH).calculated_parameter().unit("s").describe("Duration of one pass: samples x sample interval"),
            Var::real("record.dt", vr::DT).calculated_parameter().unit("s").describe("Sample interval of the file played"),
        ];
        for (c, ch) in channels.iter().enumerate() {
            let c = c as u32;
            let mut out = Var::real(&ch.name, vr::OUT0 + c)
                .output()
                .no_feedthrough()
                .describe(&format!("Channel '{}' of the drive, scaled and offset", ch.name));
            let mut offset = Var::real(&format!("{}.offset", ch.name), vr::SCALE0 + 2 * c + 1)
                .parameter(0.0)
                .min(-1e12)
                .max(1e12)
                .describe(&format!("Added to channel '{}' after scaling", ch.name));
            if !ch.unit.is_empty() {
                out = out.unit(&ch.unit);
                offset = offset.unit(&ch.unit);
            }
            v.push(out);
            v.push(
                Var::real(&format!("{}.scale", ch.name), vr::SCALE0 + 2 * c)
                    .parameter(1.0)
                    .min(-1e6)
                    .max(1e6)
                    .describe(&format!("Factor on channel '{}'", ch.name)),
            );
            v.push(offset);
        }
        Ok(v)
    }

    fn new(res: &Resources, io: &Io) -> Result<Self, ModelError> {
        let resource = resource_file(res)?;
        let channels = channels(&resource)?;
        Player::load(resource, channels, io.string(vr::FILE))
    }

    fn initialize(&mut self, io: &mut Io, log: &mut dyn Log) -> Result<(), ModelError> {
        self.reload_if_changed(io)?;
        if !io.real(vr::START).is_finite() {
            return Err(ModelError(format!("rr_player: parameter 'start' = {} is not finite", io.real(vr::START))));
        }
        if !(0..=REPEATS_MAX).contains(&io.integer(vr::REPEATS)) {
            return Err(ModelError(format!(
                "rr_player: parameter 'repeats' = {} (0: without end, else the number of passes, at most {REPEATS_MAX})",
                io.integer(vr::REPEATS)
            )));
        }
        let sched = self.schedule(io);
        io.set_real(vr::PASS_LENGTH, sched.pass_length());
        io.set_real(vr::DT, self.dt);
        self.write_outputs(io, io.time())?;
        if log.enabled("logModel") {
            let file =
                if self.loaded_for.is_empty() { self.resource.display().to_string() } else { self.loaded_for.clone() };
            log.log(
                "logModel",
                &format!(
                    "{file}: {} channels, {} samples at {} s ({} s per pass)",
                    self.channels.len(),
                    sched.samples,
                    self.dt,
                    sched.pass_length()
                ),
            );
        }
        Ok(())
    }

    fn step(&mut self, io: &mut Io, h: f64, _log: &mut dyn Log) -> Result<StepOutcome, ModelError> {
        self.reload_if_changed(io)?;
        self.write_outputs(io, io.time() + h)?;
        Ok(StepOutcome::Done)
    }
}

fmi_export::export_fmu!(Player);
