//! A system with open drive inputs as a TWR rig: one drive (all channels, one rate) is played through the
//! master's drive-input mechanism ([`cosim::coupling::DriveSignal`]) from a fresh instantiation, so every pass starts
//! from the FMUs' initial equilibrium, and the response channels are recorded by an observer.
//!
//! Sampling: the master steps at `h` (the system file's base step unless given; the rig's 0.125 ms), the
//! drive at `dt = per·h`. The responses are recorded at every master step and decimated by `per` with an
//! anti-alias low-pass ([`::twr::decimate`]): taking every `per`-th sample would fold the rim and bar
//! impacts' content far above the drive band into it.
//!
//! Sample alignment (the one place it is applied): drive sample `k` is the input held (or interpolated)
//! over `[t_k, t_{k+1})`; the master samples recorded are the outputs at `t_1, t_2, …` (after each step),
//! and response sample `k` is the filtered response centred on `t_k + h`, one master step after drive
//! sample `k` starts. A co-simulation FMU can only show its response to an input at the end of the step
//! that received it, so with `per = 1` a pure feedthrough `y = g·u` gives `H = g` with no delay. A
//! `railrig simulate` record has its row k at `t_k`: `h` earlier (docs/twr.md "Timeline on a system").
use super::TwrRunError;
use ::twr::DriveLimits;
use cosim::coupling::{DriveSignal, InputApprox};
use cosim::error::MasterError;
use cosim::execution::{AlgorithmChoice, Execution, Options};
use cosim::observer::Observer;
use cosim::system::SystemStructure;
use cosim::time::{Duration, Time};
use cosim::view::{ExecutionView, Probe};
use std::path::Path;

/// How the rig system is run.
#[derive(Debug, Clone)]
pub struct RigOptions {
    /// Master algorithm (a fixed-step one: the responses are sampled at the drive rate).
    pub algorithm: AlgorithmChoice,
    /// Communication step \[s\]; `None` = the drive's sample interval. Must divide the drive interval.
    pub step: Option<f64>,
    /// Drive channel → input (`channel=component.input` or a system input), as `railrig simulate --map`.
    pub drive_map: Vec<(String, String)>,
    /// Response channels (`component.variable`); empty = every Real output of the system.
    pub responses: Vec<String>,
    /// Parameter overrides `(component, variable, value)` applied to the system before each pass.
    pub sets: Vec<(String, String, f64)>,
}

impl Default for RigOptions {
    fn default() -> Self {
        RigOptions {
            algorithm: AlgorithmChoice::GaussSeidel(InputApprox::Linear),
            step: None,
            drive_map: Vec::new(),
            responses: Vec::new(),
            sets: Vec::new(),
        }
    }
}

/// The system, ready to play drives.
pub struct SystemRig {
    sys: SystemStructure,
    opts: RigOptions,
    /// Names of the recorded response channels, resolved on the first pass.
    names: Vec<String>,
    /// Drives played so far (passes, noise runs).
    pub(crate) runs: usize,
    /// Inputs played beside every drive and not steered by it ([`SystemRig::set_fixed_drive`]).
    fixed: Vec<(String, Vec<f64>)>,
    /// Keeps an extracted `.ssp` alive while the rig runs.
    _loaded: Option<cosim::ssp::LoadedSystem>,
}

/// Reads a system file: an `.ssp`, an `.ssd` (FMUs relative to it) or a single `.fmu` (every input open).
pub fn load_system(path: &Path) -> Result<(SystemStructure, Option<cosim::ssp::LoadedSystem>), TwrRunError> {
    let ext = path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase()).unwrap_or_default();
    match ext.as_str() {
        "fmu" => {
            let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "fmu".into());
            Ok((SystemStructure::single_fmu(path.to_path_buf(), &stem), None))
        }
        "ssp" | "ssd" => {
            let l = cosim::ssp::read(path).map_err(MasterError::from)?;
            Ok((l.structure.clone(), Some(l)))
        }
        _ => Err(TwrRunError::Input(format!("{}: expected an .ssp, .ssd or .fmu system", path.display()))),
    }
}

/// What a run produced: the responses, or the reason it stopped early (an FMU error mid-run).
pub struct Played {
    /// `[channel][sample]`, `drive length` samples; samples after a mid-run failure are NaN.
    pub y: Vec<Vec<f64>>,
    /// The FMU or master error that ended the run early, with the time reached.
    pub failure: Option<String>,
}

impl SystemRig {
    pub fn new(mut sys: SystemStructure, opts: RigOptions) -> Result<SystemRig, TwrRunError> {
        for (c, v, x) in &opts.sets {
            sys.component_mut(c)
                .ok_or_else(|| TwrRunError::Input(format!("parameter override {c}.{v}: no component named '{c}'")))?
                .real(v, *x);
        }
        Ok(SystemRig { sys, names: opts.responses.clone(), opts, runs: 0, fixed: Vec::new(), _loaded: None })
    }

    /// Opens a system file ([`load_system`]) as a rig.
    pub fn open(path: &Path, opts: RigOptions) -> Result<SystemRig, TwrRunError> {
        let (sys, loaded) = load_system(path)?;
        let mut rig = SystemRig::new(sys, opts)?;
        rig._loaded = loaded;
        Ok(rig)
    }

    /// The master step used for drives at `dt`: the given one, else the system file's base step (the
    /// `.ssp` of `railrig rig` carries 0.125 ms), else `dt`.
    pub fn step(&self, dt: f64) -> f64 {
        self.opts.step.or(self.sys.step_size).unwrap_or(dt)
    }

    /// Where the step came from, for the report.
    pub fn step_source(&self) -> &'static str {
        if self.opts.step.is_some() {
            "given"
        } else if self.sys.step_size.is_some() {
            "the system file"
        } else {
            "the drive interval"
        }
    }

    pub fn algorithm_name(&self) -> &'static str {
        match self.opts.algorithm {
            AlgorithmChoice::GaussSeidel(InputApprox::Linear) => "Gauss-Seidel, linear inputs",
            AlgorithmChoice::GaussSeidel(_) => "Gauss-Seidel, held inputs",
            AlgorithmChoice::Jacobi(InputApprox::Linear) => "Jacobi, linear inputs",
            AlgorithmChoice::Jacobi(_) => "Jacobi, held inputs",
            _ => "variable step",
        }
    }

    /// Response channel names (known after the first run if none were given).
    pub(crate) fn response_names(&self) -> &[String] {
        &self.names
    }

    /// Plays `samples` onto the input `name` in every later run, beside the drive given to
    /// [`SystemRig::play`] and at its interval, as long as it: a load the iteration does not steer (the
    /// coupler force of a line record, which the coupler actuator plays as it was measured).
    pub fn set_fixed_drive(&mut self, name: &str, samples: Vec<f64>) -> Result<(), TwrRunError> {
        if let Some(i) = samples.iter().position(|v| !v.is_finite()) {
            return Err(TwrRunError::Input(format!("fixed drive {name}: sample {i} is NaN or infinite")));
        }
        self.fixed.retain(|(n, _)| n != name);
        self.fixed.push((name.to_string(), samples));
        Ok(())
    }

    /// Plays `drive` (`[channel][sample]` at `dt`, channels named `names`) from the system's initial state.
    /// The limits are checked before anything runs; a drive over a limit is never played. Errors while
    /// loading or initializing the system are returned; an error while stepping ends the run and is reported
    /// in [`Played::failure`] (the TWR iteration then treats the pass as failed).
    pub fn play(
        &mut self,
        names: &[String],
        drive: &[Vec<f64>],
        dt: f64,
        limits: Option<&DriveLimits>,
    ) -> Result<Played, TwrRunError> {
        let len = drive.first().map_or(0, Vec::len);
        if drive.is_empty() || len < 2 || drive.iter().any(|d| d.len() != len) || names.len() != drive.len() {
            return Err(TwrRunError::Input(format!(
                "drive: {} named channels, {} data channels, need equal lengths ≥ 2 samples",
                names.len(),
                drive.len()
            )));
        }
        if let Some((c, _)) = drive.iter().enumerate().find(|(_, d)| d.iter().any(|v| !v.is_finite())) {
            return Err(TwrRunError::Input(format!(
                "drive channel {} ({}) holds NaN or infinite samples; not played",
                c + 1,
                names[c]
            )));
        }
        if let Some(l) = limits {
            check_limits(drive, dt, l).map_err(TwrRunError::Limit)?;
        }
        let h = self.step(dt);
        let per = (dt / h).round();
        if !(per >= 1.0 && ((per * h - dt).abs() <= 1e-9 * dt)) {
            return Err(TwrRunError::Input(format!(
                "communication step {h} s does not divide the drive interval {dt} s"
            )));
        }
        let per = per as u64;
        let start = self.sys.start_time.unwrap_or(0.0);
        let step = Duration::from_secs("step", h).map_err(MasterError::from)?;
        let t0 = Time::from_secs("start", start).map_err(MasterError::from)?;
        let stop = t0.after(step.times(per as i64 * len as i64));
        let (mut names, mut data) = (names.to_vec(), drive.to_vec());
        for (n, x) in &self.fixed {
            if x.len() != len {
                return Err(TwrRunError::Input(format!("fixed drive {n} has {} samples, the drive {len}", x.len())));
            }
            names.push(n.clone());
            data.push(x.clone());
        }
        let mut o = Options::new(t0, stop, step, self.opts.algorithm);
        o.drive = Some(DriveSignal { t0: start, dt, names, data });
        o.drive_map = self.opts.drive_map.clone();
        o.observe = self.names.clone();
        let mut ex = Execution::new(&self.sys, o)?;
        ex.initialize()?;
        let mut rec = ResponseRecorder::new(self.names.clone(), per, len);
        let result = {
            let mut obs: Vec<&mut dyn Observer> = vec![&mut rec];
            ex.run(&mut obs, |_| {})
        };
        let reached = ex.time().secs();
        let _ = ex.terminate();
        self.runs += 1;
        if self.names.is_empty() {
            self.names = rec.probes.iter().map(|p| p.name.clone()).collect();
        }
        if rec.probes.is_empty() {
            return Err(TwrRunError::Input("the system has no Real outputs to record as responses".into()));
        }
        let failure = match result {
            Ok(_) => None,
            // a response channel that cannot be resolved is a setup error, not a failed pass; a stop on request
            // ends the whole command
            Err(e @ (MasterError::Structure(_) | MasterError::Interrupted { .. })) => return Err(e.into()),
            Err(e) => Some(format!("the run stopped at t = {reached} s: {e}")),
        };
        let diverged_at = (rec.finite_until < rec.pushed).then(|| start + (rec.finite_until + 1) as f64 * h);
        let y = rec.take();
        let failure = failure.or_else(|| {
            diverged_at.map(|t| format!("the rig diverged: its responses turned NaN or infinite at t = {t} s (master step {h} s, {}); try a smaller --step or Gauss-Seidel", self.algorithm_name()))
        });
        Ok(Played { y, failure })
    }
}

/// Peak displacement and velocity of every drive against its limits; the first violation, named.
pub(crate) fn check_limits(drive: &[Vec<f64>], dt: f64, l: &DriveLimits) -> Result<(), String> {
    if l.disp.len() != drive.len() || l.vel.len() != drive.len() {
        return Err(format!(
            "limits given for {}/{} drives, the drive has {} channels",
            l.disp.len(),
            l.vel.len(),
            drive.len()
        ));
    }
    for (j, x) in drive.iter().enumerate() {
        let p = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let v = x.windows(2).fold(0.0f64, |m, w| m.max((w[1] - w[0]).abs())) / dt;
        if p > l.disp[j] {
            return Err(format!("drive {} peaks at {p:.4e} m, over its limit {:.4e} m", j + 1, l.disp[j]));
        }
        if v > l.vel[j] {
            return Err(format!("drive {} reaches {v:.4e} m/s, over its limit {:.4e} m/s", j + 1, l.vel[j]));
        }
    }
    Ok(())
}

/// Records the response channels at every macro step from the start point on (`per·len` samples) and
/// decimates them by `per` with the anti-alias filter of [`::twr::decimate`], so sample k is the
/// response at the instant of drive sample k (see the module docs).
struct ResponseRecorder {
    names: Vec<String>,
    probes: Vec<Probe>,
    per: u64,
    count: u64,
    len: usize,
    dec: Option<::twr::decimate::Decimator>,
    row: Vec<f64>,
    /// Recorded master samples, and how many of the first ones were all finite (a diverging rig turns
    /// NaN before any FMU error).
    pushed: u64,
    finite_until: u64,
}

impl ResponseRecorder {
    fn new(names: Vec<String>, per: u64, len: usize) -> Self {
        ResponseRecorder {
            names,
            probes: Vec::new(),
            per,
            count: 0,
            len,
            dec: None,
            row: Vec::new(),
            pushed: 0,
            finite_until: 0,
        }
    }

    /// The decimated record, `len` samples per channel; samples whose filter window reaches a
    /// non-finite master sample, or past the end of the run, are NaN.
    fn take(&mut self) -> Vec<Vec<f64>> {
        let mut y = self.dec.as_mut().map(|d| d.finish()).unwrap_or_default();
        let good_master = self.finite_until;
        // output m's window reaches master sample m·per + 10·per (the filter's half length)
        let half = if self.per > 1 { 10 * self.per } else { 0 };
        let good = if good_master == self.per * self.len as u64 {
            self.len
        } else {
            (good_master.saturating_sub(half + 1) / self.per) as usize
        };
        for c in &mut y {
            c.truncate(good.min(self.len));
            c.resize(self.len, f64::NAN);
        }
        y
    }
}

impl Observer for ResponseRecorder {
    fn start(&mut self, ex: &dyn ExecutionView) -> cosim::error::Result<()> {
        self.probes = if self.names.is_empty() {
            ex.probes().iter().filter(|p| p.kind == cosim::view::ProbeKind::Real).cloned().collect()
        } else {
            self.names
                .iter()
                .map(|n| ex.probe(n).cloned().ok_or_else(|| MasterError::Structure(format!("response channel '{n}' is not a Real variable of the system (write it as component.variable)"))))
                .collect::<cosim::error::Result<_>>()?
        };
        self.dec = Some(::twr::decimate::Decimator::new(self.per as usize, self.probes.len()));
        self.row = vec![0.0; self.probes.len()];
        Ok(())
    }

    fn record(&mut self, ex: &dyn ExecutionView) -> cosim::error::Result<()> {
        let k = self.count;
        self.count += 1;
        // the start point is the state before any drive sample; then one sample per master step
        if k == 0 || self.pushed >= self.per * self.len as u64 {
            return Ok(());
        }
        for (v, p) in self.row.iter_mut().zip(&self.probes) {
            *v = ex.value(p);
        }
        if self.finite_until == self.pushed && self.row.iter().all(|v| v.is_finite()) {
            self.finite_until += 1;
        }
        self.pushed += 1;
        if let Some(d) = self.dec.as_mut() {
            d.push(&self.row);
        }
        Ok(())
    }

    fn finish(&mut self) -> cosim::error::Result<()> {
        Ok(())
    }
}
