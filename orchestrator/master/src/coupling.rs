//! The connected slaves and the values that flow between them: what an [`crate::algorithm::Algorithm`] works on.
//!
//! Each member publishes its exposed Real outputs at its communication points (`out` at `out_time`, with the
//! previous point kept for extrapolation); a step's results wait in `fresh` until the algorithm publishes them.
//! Inputs are computed from published (or, for Gauss-Seidel, fresh) values through the connection's linear
//! transformation, optionally with a first-order derivative for `fmi2SetRealInputDerivatives`.
use crate::import::Capabilities;
use crate::slave::{Slave, SlaveError, StateId, StepResult};
use crate::time::{Duration, Time};

/// Where a Real input takes its value from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum InputSource {
    /// `member.out[index]`, transformed.
    Output { member: usize, index: usize, factor: f64, offset: f64 },
    /// Channel of the drive file, transformed.
    Drive { channel: usize, factor: f64, offset: f64 },
}

/// A non-Real connection (Integer, Boolean or String): copied at communication points, never extrapolated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct DiscreteLink {
    pub(crate) from_member: usize,
    pub(crate) from_vr: u32,
    pub(crate) to_vr: u32,
}

/// One slave with its exchange buffers.
pub struct Member {
    pub name: String,
    pub slave: Box<dyn Slave>,
    pub caps: Capabilities,
    /// Steps every `multiple` base steps.
    pub multiple: i64,
    /// Exposed Real variables (connected outputs first, then observed ones). The first `live` are read after
    /// every step; the rest only when someone watches them ([`Coupling::watch`]).
    pub(crate) out_vr: Vec<u32>,
    pub(crate) live: usize,
    pub out_names: Vec<String>,
    pub out: Vec<f64>,
    pub(crate) out_time: Time,
    pub(crate) prev: Vec<f64>,
    pub(crate) prev_time: Time,
    /// Values at the end of the step just taken, not yet published.
    pub fresh: Vec<f64>,
    pub(crate) fresh_time: Time,
    /// Real inputs set before each step.
    pub(crate) in_vr: Vec<u32>,
    pub(crate) in_names: Vec<String>,
    pub in_src: Vec<InputSource>,
    /// Direct dependencies (exposed output index, input index) between connected outputs and inputs fed by
    /// members, from the FMU's ModelStructure: what a sequential algorithm orders by.
    pub(crate) feedthrough: Vec<(usize, usize)>,
    in_val: Vec<f64>,
    in_der: Vec<f64>,
    /// Some input comes from the drive file (its slope is sent even when holding).
    has_drive: bool,
    pub(crate) int_links: Vec<DiscreteLink>,
    pub(crate) bool_links: Vec<DiscreteLink>,
    pub(crate) string_links: Vec<DiscreteLink>,
    /// Saved state for rollback.
    pub saved: Option<StateId>,
    pub(crate) steps: u64,
}

impl Member {
    pub(crate) fn new(name: String, slave: Box<dyn Slave>, caps: Capabilities, multiple: i64) -> Member {
        Member {
            name,
            slave,
            caps,
            multiple,
            out_vr: Vec::new(),
            live: 0,
            out_names: Vec::new(),
            out: Vec::new(),
            out_time: Time(0),
            prev: Vec::new(),
            prev_time: Time(0),
            fresh: Vec::new(),
            fresh_time: Time(0),
            in_vr: Vec::new(),
            in_names: Vec::new(),
            in_src: Vec::new(),
            feedthrough: Vec::new(),
            in_val: Vec::new(),
            in_der: Vec::new(),
            has_drive: false,
            int_links: Vec::new(),
            bool_links: Vec::new(),
            string_links: Vec::new(),
            saved: None,
            steps: 0,
        }
    }

    /// Index in `out` of an exposed variable, adding it if new.
    pub(crate) fn expose(&mut self, vr: u32, name: &str) -> usize {
        if let Some(i) = self.out_vr.iter().position(|&v| v == vr) {
            return i;
        }
        self.out_vr.push(vr);
        self.out_names.push(name.to_string());
        self.out.push(0.0);
        self.prev.push(0.0);
        self.fresh.push(0.0);
        self.live = self.out_vr.len();
        self.out_vr.len() - 1
    }

    pub(crate) fn add_input(&mut self, vr: u32, name: &str, src: InputSource) {
        self.in_vr.push(vr);
        self.in_names.push(name.to_string());
        self.has_drive |= matches!(src, InputSource::Drive { .. });
        self.in_src.push(src);
        self.in_val.push(0.0);
        self.in_der.push(0.0);
    }
}

/// How an input behaves over a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InputApprox {
    /// Zero-order hold of the last published value.
    Hold,
    /// First-order: extrapolated from the last two published values (or interpolated towards a fresh one in
    /// Gauss-Seidel), sent as an input derivative to FMUs that declare canInterpolateInputs; held otherwise.
    Linear,
}

impl InputApprox {
    /// The name files and command lines use: `hold` or `linear`.
    pub fn as_str(self) -> &'static str {
        match self {
            InputApprox::Hold => "hold",
            InputApprox::Linear => "linear",
        }
    }
}

impl std::str::FromStr for InputApprox {
    type Err = String;
    fn from_str(s: &str) -> Result<InputApprox, String> {
        match s {
            "hold" => Ok(InputApprox::Hold),
            "linear" => Ok(InputApprox::Linear),
            _ => Err(format!("input approximation '{s}': must be \"hold\" or \"linear\"")),
        }
    }
}

/// A drive file as a function of time: linear interpolation between samples, held beyond the ends.
#[derive(Debug, Clone)]
pub struct DriveSignal {
    pub t0: f64,
    pub dt: f64,
    pub names: Vec<String>,
    pub data: Vec<Vec<f64>>,
}

impl DriveSignal {
    /// Value and slope of channel `c` at `t` seconds.
    pub(crate) fn at(&self, c: usize, t: f64) -> (f64, f64) {
        let d = &self.data[c];
        if d.is_empty() {
            return (0.0, 0.0);
        }
        let x = (t - self.t0) / self.dt;
        if x <= 0.0 {
            return (d[0], 0.0);
        }
        let i = x.floor() as usize;
        if i + 1 >= d.len() {
            return (d[d.len() - 1], 0.0);
        }
        let w = x - i as f64;
        let slope = (d[i + 1] - d[i]) / self.dt;
        (d[i] + w * (d[i + 1] - d[i]), slope)
    }
}

/// Routing of one non-Real type, fixed when the coupling is built: per member the outputs to read (one get call)
/// and the inputs to set (one set call), with the source of each input as (member, index into its outputs).
/// Buffers are preallocated; a step only copies values.
#[derive(Debug, Default)]
struct Routes<T> {
    out_vr: Vec<Vec<u32>>,
    out: Vec<Vec<T>>,
    in_vr: Vec<Vec<u32>>,
    inp: Vec<Vec<T>>,
    src: Vec<Vec<(usize, usize)>>,
}

impl<T: Clone + Default> Routes<T> {
    fn build(members: &[Member], links: impl Fn(&Member) -> &[DiscreteLink]) -> Routes<T> {
        let n = members.len();
        let mut r = Routes {
            out_vr: vec![Vec::new(); n],
            out: vec![Vec::new(); n],
            in_vr: vec![Vec::new(); n],
            inp: vec![Vec::new(); n],
            src: vec![Vec::new(); n],
        };
        for (j, m) in members.iter().enumerate() {
            for l in links(m) {
                let i = l.from_member;
                let o = match r.out_vr[i].iter().position(|&v| v == l.from_vr) {
                    Some(o) => o,
                    None => {
                        r.out_vr[i].push(l.from_vr);
                        r.out[i].push(T::default());
                        r.out_vr[i].len() - 1
                    }
                };
                r.in_vr[j].push(l.to_vr);
                r.inp[j].push(T::default());
                r.src[j].push((i, o));
            }
        }
        r
    }

    fn is_empty(&self) -> bool {
        self.in_vr.iter().all(|v| v.is_empty())
    }

    /// Reads every routed output (one call per source), then sets every routed input (one call per consumer).
    #[allow(clippy::type_complexity)]
    fn transfer(
        &mut self,
        members: &mut [Member],
        get: fn(&mut dyn Slave, &[u32], &mut [T]) -> Result<(), SlaveError>,
        set: fn(&mut dyn Slave, &[u32], &[T]) -> Result<(), SlaveError>,
    ) -> Result<(), SlaveError> {
        for (i, m) in members.iter_mut().enumerate() {
            if !self.out_vr[i].is_empty() {
                get(m.slave.as_mut(), &self.out_vr[i], &mut self.out[i])?;
            }
        }
        for (j, m) in members.iter_mut().enumerate() {
            if self.in_vr[j].is_empty() {
                continue;
            }
            for (k, &(i, o)) in self.src[j].iter().enumerate() {
                // clone_from reuses the destination's memory (Strings): no allocation once sizes settle
                self.inp[j][k].clone_from(&self.out[i][o]);
            }
            set(m.slave.as_mut(), &self.in_vr[j], &self.inp[j])?;
        }
        Ok(())
    }
}

/// Integer (and Enumeration), Boolean and String connections.
#[derive(Debug, Default)]
struct DiscreteRoutes {
    ints: Routes<i32>,
    bools: Routes<bool>,
    strings: Routes<String>,
    empty: bool,
}

pub struct Coupling {
    pub members: Vec<Member>,
    pub(crate) drive: Option<DriveSignal>,
    pub(crate) start: Time,
    /// Base communication step.
    pub step: Duration,
    discrete: DiscreteRoutes,
}

impl Coupling {
    /// Fixes the routing of the members' connections (their inputs, exposed outputs and discrete links must be
    /// complete).
    pub(crate) fn new(members: Vec<Member>, drive: Option<DriveSignal>, start: Time, step: Duration) -> Coupling {
        let ints = Routes::build(&members, |m| &m.int_links);
        let bools = Routes::build(&members, |m| &m.bool_links);
        let strings = Routes::build(&members, |m| &m.string_links);
        let empty = ints.is_empty() && bools.is_empty() && strings.is_empty();
        Coupling { members, drive, start, step, discrete: DiscreteRoutes { ints, bools, strings, empty } }
    }

    /// Which exposed variables must be read after every step: the connected ones always; of the others only
    /// those in `watched` (`None`: all of them, the default). Unwatched values are refreshed only by
    /// [`Coupling::read_all`] (initialization).
    pub(crate) fn watch(&mut self, watched: Option<&[(usize, usize)]>, connected: &[usize]) {
        for (j, m) in self.members.iter_mut().enumerate() {
            m.live = match watched {
                None => m.out_vr.len(),
                Some(w) => w.iter().filter(|(mj, _)| *mj == j).map(|(_, k)| k + 1).fold(connected[j], usize::max),
            };
        }
    }

    /// Computes and sets member `j`'s Real inputs for a step starting at `t`.
    /// `use_fresh` (Gauss-Seidel): a source that has stepped beyond its published point (its `fresh` values
    /// are newer than `out`) is interpolated between the two (or its fresh value held); otherwise sources are
    /// held or extrapolated from their last two published points.
    pub fn set_inputs(&mut self, j: usize, t: Time, approx: InputApprox, use_fresh: bool) -> Result<(), SlaveError> {
        let linear = approx == InputApprox::Linear && self.members[j].caps.interpolate_inputs;
        let ts = t.secs();
        let n = self.members[j].in_src.len();
        for k in 0..n {
            let (v, d) = match self.members[j].in_src[k] {
                InputSource::Output { member, index, factor, offset } => {
                    let m = &self.members[member];
                    let fresh = use_fresh && m.fresh_time > m.out_time;
                    let (y, slope) = if fresh {
                        let h = m.fresh_time.since(m.out_time).secs();
                        if linear {
                            // interpolate between the published value at t and the fresh one at t+dt
                            let s = (m.fresh[index] - m.out[index]) / h;
                            (m.out[index] + s * t.since(m.out_time).secs(), s)
                        } else {
                            (m.fresh[index], 0.0)
                        }
                    } else if linear && m.out_time > m.prev_time {
                        let s = (m.out[index] - m.prev[index]) / m.out_time.since(m.prev_time).secs();
                        (m.out[index] + s * t.since(m.out_time).secs(), s)
                    } else {
                        (m.out[index], 0.0)
                    };
                    (factor * y + offset, factor * slope)
                }
                InputSource::Drive { channel, factor, offset } => {
                    let drive = self.drive.as_ref().expect("drive source without a drive");
                    let (y, s) = drive.at(channel, ts);
                    // the drive's slope is exact information over the step's first sample interval
                    let s = if self.members[j].caps.interpolate_inputs { s } else { 0.0 };
                    (factor * y + offset, factor * s)
                }
            };
            self.members[j].in_val[k] = v;
            self.members[j].in_der[k] = d;
        }
        let m = &mut self.members[j];
        if n > 0 {
            m.slave.set_real(&m.in_vr, &m.in_val)?;
            if (linear || m.has_drive) && m.caps.interpolate_inputs {
                m.slave.set_real_input_derivatives(&m.in_vr, &m.in_der)?;
            }
        }
        Ok(())
    }

    /// Copies every Integer, Boolean and String connection (values as they are now). Algorithms call it at a
    /// communication point before any member steps, so discrete values always lag one step (Jacobi).
    pub fn transfer_discrete(&mut self) -> Result<(), SlaveError> {
        if self.discrete.empty {
            return Ok(());
        }
        let d = &mut self.discrete;
        d.ints.transfer(&mut self.members, |s, vr, v| s.get_integer(vr, v), |s, vr, v| s.set_integer(vr, v))?;
        d.bools.transfer(&mut self.members, |s, vr, v| s.get_boolean(vr, v), |s, vr, v| s.set_boolean(vr, v))?;
        d.strings.transfer(&mut self.members, |s, vr, v| s.get_string(vr, v), |s, vr, v| s.set_string(vr, v))
    }

    /// Steps member `j` from `t` over `dt` and reads its exposed outputs into `fresh`.
    pub fn step_member(&mut self, j: usize, t: Time, dt: Duration) -> Result<StepResult, SlaveError> {
        let m = &mut self.members[j];
        let r = m.slave.do_step(t, dt)?;
        m.steps += 1;
        let live = m.live;
        m.slave.get_real(&m.out_vr[..live], &mut m.fresh[..live])?;
        m.fresh_time = t.after(dt);
        Ok(r)
    }

    /// Makes member `j`'s fresh values the published ones.
    pub fn publish(&mut self, j: usize) {
        let m = &mut self.members[j];
        // only the live values move: the others keep their last read value in `out`
        let live = m.live;
        m.prev[..live].copy_from_slice(&m.out[..live]);
        m.prev_time = m.out_time;
        m.out[..live].copy_from_slice(&m.fresh[..live]);
        m.out_time = m.fresh_time;
    }

    /// Reads all exposed outputs as the published values at `t` (after initialization), with no history.
    pub(crate) fn read_all(&mut self, t: Time) -> Result<(), SlaveError> {
        for m in &mut self.members {
            m.slave.get_real(&m.out_vr, &mut m.out)?;
            m.prev.copy_from_slice(&m.out);
            m.fresh.copy_from_slice(&m.out);
            m.out_time = t;
            m.prev_time = t;
            m.fresh_time = t;
        }
        Ok(())
    }

    /// Saves every member's FMU state (reusing the previous save's memory).
    pub(crate) fn save_all(&mut self) -> Result<Snapshot, SlaveError> {
        let mut s = Snapshot::default();
        self.save_into(&mut s)?;
        Ok(s)
    }

    /// [`Coupling::save_all`] into an existing snapshot, reusing its buffers (rollback every step allocates
    /// nothing once the sizes are known).
    pub(crate) fn save_into(&mut self, snap: &mut Snapshot) -> Result<(), SlaveError> {
        snap.published.resize_with(self.members.len(), Default::default);
        for (m, p) in self.members.iter_mut().zip(&mut snap.published) {
            m.saved = Some(m.slave.save_state(m.saved)?);
            p.out.clone_from(&m.out);
            p.prev.clone_from(&m.prev);
            p.fresh.clone_from(&m.fresh);
            p.times = [m.out_time, m.prev_time, m.fresh_time];
        }
        Ok(())
    }

    /// Restores what [`Coupling::save_all`] saved: FMU states and published values.
    pub(crate) fn restore_all(&mut self, snap: &Snapshot) -> Result<(), SlaveError> {
        for (m, p) in self.members.iter_mut().zip(&snap.published) {
            let Some(id) = m.saved else {
                return Err(SlaveError {
                    instance: m.name.clone(),
                    call: "fmi2SetFMUstate",
                    status: crate::slave::Status::Error,
                    log: vec![crate::slave::LogLine {
                        status: crate::slave::Status::Error,
                        category: "master".into(),
                        message: "restore without a saved state".into(),
                    }],
                });
            };
            m.slave.restore_state(id)?;
            m.out.copy_from_slice(&p.out);
            m.prev.copy_from_slice(&p.prev);
            m.fresh.copy_from_slice(&p.fresh);
            [m.out_time, m.prev_time, m.fresh_time] = p.times;
        }
        Ok(())
    }

    /// Total FMU steps taken so far (rejected ones included).
    pub(crate) fn fmu_steps(&self) -> u64 {
        self.members.iter().map(|m| m.steps).sum()
    }
}

/// The master-side part of a saved system state (FMU states live in the slaves).
#[derive(Debug, Clone, Default)]
pub struct Snapshot {
    published: Vec<Published>,
}

#[derive(Debug, Clone, Default)]
struct Published {
    out: Vec<f64>,
    prev: Vec<f64>,
    fresh: Vec<f64>,
    /// out, prev, fresh
    times: [Time; 3],
}
