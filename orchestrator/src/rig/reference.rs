//! The rig's reference solution (docs/rig.md "Reference solution"): the same FMUs co-simulated at a small step
//! with an implicit interface, so the co-simulation error of any algorithm and step can be measured.
//!
//! Each reference step saves every FMU state, then sweeps the members in Gauss-Seidel order with every input
//! interpolated linearly between its source's value at the step start and the source's newest value at the
//! step end; the FMUs are rolled back and the sweep repeated until no connected output changes by more than
//! `rtol·(|y| + max |y| so far) + atol` between sweeps. The converged step has no coupling delay: every input
//! is consistent with its source at both ends of the step, which is what an in-process monolithic integration
//! of the same libraries would give up to the FMUs' own time discretisation, and that shrinks with the step.
//! Why not a monolithic integration: each FMU's step holds more than its library's equations (contact and
//! friction sub-steps, the draft gear's algebraic balance, the actuators' RK4 sub-steps); rebuilding that outside
//! the FMUs would be a second implementation of the rig, not a reference for this one.
use super::RigError;
use cosim::algorithm::{Algorithm, GaussSeidel};
use cosim::coupling::{Coupling, DriveSignal, InputApprox, InputSource};
use cosim::error::{MasterError, Result as MasterResult};
use cosim::execution::{AlgorithmChoice, Execution, Options};
use cosim::slave::StepResult;
use cosim::system::SystemStructure;
use cosim::time::{Duration, Time};
use std::cell::RefCell;
use std::rc::Rc;

/// How the reference is computed.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ReferenceSettings {
    /// Reference step \[s\]: 15.625 µs is 1/16 of 0.25 ms and 1/4 of 0.0625 ms, the finest step of the table
    /// (docs/rig.md); it must be a whole number of nanoseconds and divide the sampling interval.
    pub step: f64,
    /// Sweeps stop when every connected output moved by at most `rtol·(|y| + max |y| so far) + atol·c`, with
    /// `c` the rig's characteristic magnitude of the output's unit (`unit_magnitude`: 1 kN, 1 mm, ...).
    pub rtol: f64,
    pub atol: f64,
    /// Sweeps allowed per step. Non-smooth laws (friction stick/slip, the draft gear's loading and unloading
    /// branches) can leave a sweep flipping between two states by a tiny amount; a step that reaches the limit
    /// is accepted if its last change is within `limit_rtol·(|y| + max |y|) + limit_atol·c`, and counted
    /// ([`SweepStats::limited`]); beyond that the reference fails.
    pub max_sweeps: usize,
    pub limit_rtol: f64,
    pub limit_atol: f64,
}

impl Default for ReferenceSettings {
    fn default() -> Self {
        ReferenceSettings {
            step: 15.625e-6,
            rtol: 1e-9,
            atol: 1e-9,
            max_sweeps: 20,
            limit_rtol: 1e-6,
            limit_atol: 1e-6,
        }
    }
}

/// What a value of this unit typically is on the rig (the scale of the sweeps' absolute tolerance): 1 kN of
/// force, 1 mm of travel, 1 cm/s, 1 m/s², a rim's 1e8 N/m, an actuator's 1e5 N·s/m; 1 otherwise.
pub(crate) fn unit_magnitude(unit: &str) -> f64 {
    match unit {
        "N" => 1e3,
        "m" | "rad" => 1e-3,
        "m/s" | "rad/s" => 1e-2,
        "N/m" => 1e8,
        "N.s/m" => 1e5,
        _ => 1.0,
    }
}

/// Sweeps per step of a reference run.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct SweepStats {
    pub steps: u64,
    pub sweeps: u64,
    pub max_sweeps: usize,
    /// Steps accepted at the sweep limit, and their largest last change relative to `rtol`/`atol`.
    pub limited: u64,
    pub limited_change: f64,
}

/// Gauss-Seidel iterated to convergence within each step, with rollback: the reference's interface solve.
pub(crate) struct IteratedGaussSeidel {
    settings: ReferenceSettings,
    order: Vec<usize>,
    /// Connected outputs (member, index into its exposed outputs), the values the sweeps must settle.
    sources: Vec<(usize, usize)>,
    /// Their values after the previous sweep, and the largest magnitude seen so far.
    last: Vec<f64>,
    scale: Vec<f64>,
    /// Characteristic magnitude of each source's unit, and the units by `component.variable`.
    magnitude: Vec<f64>,
    units: std::collections::HashMap<String, String>,
    stats: Rc<RefCell<SweepStats>>,
}

impl IteratedGaussSeidel {
    /// The algorithm and a handle on its sweep counts (the execution owns the algorithm); `units` gives the
    /// unit of each connected output, `component.variable` → unit ([`units_of`]).
    pub(crate) fn new(
        settings: ReferenceSettings,
        units: std::collections::HashMap<String, String>,
    ) -> (IteratedGaussSeidel, Rc<RefCell<SweepStats>>) {
        let stats = Rc::new(RefCell::new(SweepStats::default()));
        let a = IteratedGaussSeidel {
            settings,
            order: Vec::new(),
            sources: Vec::new(),
            last: Vec::new(),
            scale: Vec::new(),
            magnitude: Vec::new(),
            units,
            stats: stats.clone(),
        };
        (a, stats)
    }

    /// Largest change of a connected output since the previous sweep, scaled by its tolerance (and by the
    /// sweep limit's), with where; remembers the values for the next sweep.
    fn change(&mut self, c: &Coupling) -> (f64, f64, usize) {
        let st = self.settings;
        let mut worst = (0.0f64, 0.0f64, 0);
        for (k, &(j, o)) in self.sources.iter().enumerate() {
            let y = c.members[j].fresh[o];
            self.scale[k] = self.scale[k].max(y.abs());
            let size = y.abs() + self.scale[k];
            let d = (y - self.last[k]).abs();
            let c = self.magnitude[k];
            let e = d / (st.rtol * size + st.atol * c);
            let el = d / (st.limit_rtol * size + st.limit_atol * c);
            if !(e <= worst.0) {
                worst.0 = e;
                worst.2 = k;
            }
            if !(el <= worst.1) {
                worst.1 = el;
            }
            self.last[k] = y;
        }
        worst
    }
}

impl Algorithm for IteratedGaussSeidel {
    fn name(&self) -> &'static str {
        "iterated-gauss-seidel"
    }

    fn order(&self) -> Option<&[usize]> {
        Some(&self.order)
    }

    fn setup(&mut self, c: &Coupling) -> MasterResult<()> {
        let lacking: Vec<&str> = c.members.iter().filter(|m| !m.caps.get_set_state).map(|m| m.name.as_str()).collect();
        if !lacking.is_empty() {
            return Err(MasterError::Unsupported(format!(
                "the reference solution rolls steps back, but these FMUs cannot get and set their state: {}",
                lacking.join(", ")
            )));
        }
        if let Some(m) = c.members.iter().find(|m| m.multiple != 1) {
            return Err(MasterError::Unsupported(format!(
                "the reference solution steps every FMU at its step; {} has step multiple {}",
                m.name, m.multiple
            )));
        }
        let mut gs = GaussSeidel::new(InputApprox::Linear);
        gs.setup(c)?;
        self.order = gs.order().to_vec();
        let mut sources = Vec::new();
        for m in &c.members {
            for s in &m.in_src {
                if let InputSource::Output { member, index, .. } = *s {
                    if !sources.contains(&(member, index)) {
                        sources.push((member, index));
                    }
                }
            }
        }
        self.last = vec![0.0; sources.len()];
        self.scale = sources.iter().map(|&(j, o)| c.members[j].out[o].abs()).collect();
        self.magnitude = sources
            .iter()
            .map(|&(j, o)| {
                let name = format!("{}.{}", c.members[j].name, c.members[j].out_names[o]);
                self.units.get(&name).map_or(1.0, |u| unit_magnitude(u))
            })
            .collect();
        self.sources = sources;
        Ok(())
    }

    fn step(&mut self, c: &mut Coupling, t: Time, limit: Time) -> MasterResult<Time> {
        let end = t.after(c.step).min(limit);
        let dt = end.since(t);
        c.transfer_discrete()?;
        for m in &mut c.members {
            m.saved = Some(m.slave.save_state(m.saved)?);
        }
        for (k, &(j, o)) in self.sources.iter().enumerate() {
            self.last[k] = c.members[j].out[o];
        }
        let mut sweep = 0;
        loop {
            sweep += 1;
            if sweep > 1 {
                for m in &mut c.members {
                    let id = m.saved.expect("saved above");
                    m.slave.restore_state(id)?;
                }
            }
            for i in 0..self.order.len() {
                let j = self.order[i];
                // after the first sweep every source has a fresh value at `end`: the input is the line from its
                // published value at `t` to it (sources already stepped in this sweep give their newest)
                c.set_inputs(j, t, InputApprox::Linear, true)?;
                if c.step_member(j, t, dt)? == StepResult::Discarded {
                    let m = &mut c.members[j];
                    let log: Vec<String> = m.slave.take_log().iter().map(|l| format!("\n    {l}")).collect();
                    return Err(MasterError::Discarded { component: m.name.clone(), t: t.secs(), log: log.concat() });
                }
            }
            let (e, e_limit, k) = self.change(c);
            // the first sweep's change is against the step start, not a previous sweep: always sweep twice
            if sweep > 1 && e <= 1.0 {
                break;
            }
            if sweep >= self.settings.max_sweeps && e_limit <= 1.0 {
                let mut s = self.stats.borrow_mut();
                s.limited += 1;
                s.limited_change = s.limited_change.max(e);
                break;
            }
            if sweep >= self.settings.max_sweeps || !e.is_finite() {
                let (j, o) = self.sources[k];
                return Err(MasterError::Unsupported(format!(
                    "reference solution: the interface did not converge in {sweep} sweeps at t = {} s ({}.{} still moves by {e:.3e} of its tolerance)",
                    t.secs(),
                    c.members[j].name,
                    c.members[j].out_names[o]
                )));
            }
        }
        for j in 0..c.members.len() {
            c.publish(j);
        }
        let mut s = self.stats.borrow_mut();
        s.steps += 1;
        s.sweeps += sweep as u64;
        s.max_sweeps = s.max_sweeps.max(sweep);
        Ok(end)
    }
}

/// The unit of every Real output of every component, `component.variable` → unit (from the FMUs' model
/// descriptions: the variable's own unit, else its declared type's).
pub(crate) fn units_of(sys: &SystemStructure) -> Result<std::collections::HashMap<String, String>, RigError> {
    let mut out = std::collections::HashMap::new();
    let mut opened: std::collections::HashMap<&std::path::Path, std::sync::Arc<cosim::import::Fmu>> =
        std::collections::HashMap::new();
    for c in &sys.components {
        if !opened.contains_key(c.source.as_path()) {
            let f = cosim::import::Fmu::open(&c.source)
                .map_err(|e| RigError::Setup(format!("{}: {e}", c.source.display())))?;
            opened.insert(c.source.as_path(), f);
        }
        let md = &opened[c.source.as_path()].md;
        for v in &md.model_variables {
            let modeldesc::VariableValue::Real(r) = &v.value else { continue };
            let unit = r.attrs.unit.clone().or_else(|| {
                let t = md.type_definitions.iter().find(|t| Some(&t.name) == r.declared_type.as_ref())?;
                match &t.kind {
                    modeldesc::TypeKind::Real(rt) => rt.unit.clone(),
                    _ => None,
                }
            });
            if let Some(u) = unit {
                out.insert(format!("{}.{}", c.name, v.name), u);
            }
        }
    }
    Ok(out)
}

/// Which master a record is taken with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Master {
    /// One of the master's fixed-step algorithms at a communication step \[s\].
    CoSim {
        algorithm: AlgorithmChoice,
        step: f64,
    },
    Reference(ReferenceSettings),
}

impl Master {
    pub fn step(&self) -> f64 {
        match self {
            Master::CoSim { step, .. } => *step,
            Master::Reference(r) => r.step,
        }
    }
}

/// Sampled variables of one run: `rows[k]` at t = k·dt (t = 0 included).
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    pub(crate) names: Vec<String>,
    pub(crate) dt: f64,
    pub rows: Vec<Vec<f64>>,
}

/// The car body's measuring points in `sys`: its Real outputs `acc.*` and `stress.*` (the modal file's
/// points and gauges), as `car.<variable>`.
pub fn measuring_points(sys: &SystemStructure) -> Result<Vec<String>, RigError> {
    let c = sys
        .components
        .iter()
        .find(|c| c.name == super::CARBODY)
        .ok_or_else(|| RigError::Setup(format!("the system has no component '{}'", super::CARBODY)))?;
    let fmu =
        cosim::import::Fmu::open(&c.source).map_err(|e| RigError::Setup(format!("{}: {e}", c.source.display())))?;
    let pts: Vec<String> = fmu
        .md
        .model_variables
        .iter()
        .filter(|v| v.causality == Some(modeldesc::Causality::Output))
        .filter(|v| matches!(v.value, modeldesc::VariableValue::Real(_)))
        .filter(|v| v.name.starts_with("acc.") || v.name.starts_with("stress."))
        .map(|v| format!("{}.{}", super::CARBODY, v.name))
        .collect();
    if pts.is_empty() {
        return Err(RigError::Setup(format!("{}: no acc.* or stress.* outputs", c.source.display())));
    }
    Ok(pts)
}

/// The identification noise at its levels (the `[noise]` defaults: 0.5 mm RMS per drive, white + pink,
/// band-limited to the control band 0.5–30 Hz), `duration` seconds on the six drives `u1..u6`, with cosine
/// ramps of `ramp` seconds so the rig starts from rest.
pub fn identification_noise(duration: f64, ramp: f64, seed: u64) -> Result<DriveSignal, RigError> {
    let case = crate::twr::case::TwrCase::default();
    let mut s = case.noise_settings().map_err(RigError::Setup)?;
    s.duration_s = duration;
    s.ramp_s = ramp;
    s.seed = seed;
    let names = case.drive_names().map_err(RigError::Setup)?;
    let limits = case.drive_limits(names.len(), &[]).map_err(RigError::Setup)?;
    let ex = ::twr::excitation::noise(&s, Some(&limits)).map_err(|e| RigError::Setup(format!("noise: {e}")))?;
    Ok(DriveSignal { t0: 0.0, dt: s.dt, names, data: ex.drives })
}

/// Runs `sys` from its rest state with `drive` to `stop` seconds and samples `watch` every `sample_dt` seconds
/// (a multiple of the master's step). The reference also returns its sweep counts.
pub fn record(
    sys: &SystemStructure,
    master: Master,
    drive: Option<&DriveSignal>,
    stop: f64,
    sample_dt: f64,
    watch: &[String],
    progress: &mut dyn FnMut(f64),
) -> Result<(Record, Option<SweepStats>), RigError> {
    let h = Duration::from_secs("step", master.step()).map_err(|e| RigError::Setup(e.to_string()))?;
    let every = Duration::from_secs("sample interval", sample_dt).map_err(|e| RigError::Setup(e.to_string()))?;
    if every.0 % h.0 != 0 {
        return Err(RigError::Setup(format!(
            "sample interval {sample_dt} s is not a multiple of the step {} s",
            master.step()
        )));
    }
    let stop_t = Time::from_secs("stop", stop).map_err(|e| RigError::Setup(e.to_string()))?;
    let algorithm = match master {
        Master::CoSim { algorithm, .. } => algorithm,
        Master::Reference(_) => AlgorithmChoice::GaussSeidel(InputApprox::Linear),
    };
    let mut o = Options::new(Time(0), stop_t, h, algorithm);
    o.drive = drive.cloned();
    o.observe = watch.to_vec();
    let mut s = sys.clone();
    s.step_size = Some(master.step());
    let (mut ex, stats) = match master {
        Master::CoSim { .. } => (Execution::new(&s, o)?, None),
        Master::Reference(r) => {
            let (a, stats) = IteratedGaussSeidel::new(r, units_of(sys)?);
            (Execution::with_algorithm(&s, o, Box::new(a))?, Some(stats))
        }
    };
    ex.initialize()?;
    let probes: Vec<_> = watch
        .iter()
        .map(|n| ex.probe(n).cloned().ok_or_else(|| RigError::Setup(format!("no variable {n} in the system"))))
        .collect::<Result<_, _>>()?;
    let mut rows = vec![probes.iter().map(|p| ex.value(p)).collect::<Vec<_>>()];
    while ex.time() < ex.stop() {
        let t = ex.step()?;
        if t.0 % every.0 == 0 {
            let row: Vec<f64> = probes.iter().map(|p| ex.value(p)).collect();
            if let Some(k) = row.iter().position(|x| !x.is_finite()) {
                return Err(RigError::Setup(format!("{} is not finite at t = {} s", watch[k], t.secs())));
            }
            rows.push(row);
            progress(t.secs());
        }
    }
    let stats = stats.map(|s| *s.borrow());
    Ok((Record { names: watch.to_vec(), dt: sample_dt, rows }, stats))
}

/// Per variable: the RMS of `run − reference` over the common samples, relative to the RMS of the reference's
/// fluctuation about its mean (so a stress gauge's static part does not hide its dynamic error).
pub fn rms_error(run: &Record, reference: &Record) -> Vec<f64> {
    let n = run.rows.len().min(reference.rows.len());
    (0..reference.names.len())
        .map(|k| {
            let mean = reference.rows[..n].iter().map(|r| r[k]).sum::<f64>() / n as f64;
            let (mut d2, mut r2) = (0.0, 0.0);
            for i in 0..n {
                d2 += (run.rows[i][k] - reference.rows[i][k]).powi(2);
                r2 += (reference.rows[i][k] - mean).powi(2);
            }
            (d2 / r2).sqrt()
        })
        .collect()
}

/// One master's error against the reference on every measuring point.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Cell {
    pub algorithm: String,
    pub inputs: String,
    pub step_s: f64,
    /// RMS error per measuring point relative to the reference's RMS fluctuation (None: the run failed).
    pub errors: Option<Vec<f64>>,
    /// Why the run failed (diverged, a non-finite value).
    pub failure: Option<String>,
}

impl Cell {
    /// The largest error and its point.
    pub fn worst<'a>(&self, points: &'a [String]) -> Option<(f64, &'a str)> {
        let e = self.errors.as_ref()?;
        e.iter().zip(points).fold(None, |w, (&x, n)| match w {
            Some((m, _)) if m >= x => w,
            _ => Some((x, n.as_str())),
        })
    }
}

/// The co-simulation error of the rig under the identification noise.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ErrorReport {
    pub record_s: f64,
    pub(crate) ramp_s: f64,
    pub seed: u64,
    pub(crate) sample_s: f64,
    pub reference: ReferenceSettings,
    pub sweeps: SweepStats,
    pub points: Vec<String>,
    /// RMS of each point's fluctuation in the reference (its unit: m/s², MPa).
    pub reference_rms: Vec<f64>,
    pub cells: Vec<Cell>,
}

/// Plays `seed`'s identification noise (`record` seconds, `ramp` second ramps) into the rig once with the
/// reference and once per `(algorithm, step)`, and returns every measuring point's RMS error. `progress`
/// hears which run is going and the simulated time reached.
pub fn measure(
    rig: &super::Rig,
    reference: ReferenceSettings,
    masters: &[(AlgorithmChoice, f64)],
    record_s: f64,
    ramp_s: f64,
    seed: u64,
    progress: &mut dyn FnMut(&str, f64),
) -> Result<ErrorReport, RigError> {
    // 2 kHz: a multiple of every step of the table and of the reference's, and 60 samples per period at 30 Hz
    let sample_s = masters.iter().map(|m| m.1).chain([reference.step, 5e-4]).fold(0.0, f64::max);
    let points = measuring_points(&rig.system)?;
    let drive = identification_noise(record_s + sample_s, ramp_s, seed)?;
    let (refr, stats) =
        record(&rig.system, Master::Reference(reference), Some(&drive), record_s, sample_s, &points, &mut |t| {
            progress("reference", t)
        })?;
    let n = refr.rows.len() as f64;
    let reference_rms = (0..points.len())
        .map(|k| {
            let mean = refr.rows.iter().map(|r| r[k]).sum::<f64>() / n;
            (refr.rows.iter().map(|r| (r[k] - mean).powi(2)).sum::<f64>() / n).sqrt()
        })
        .collect();
    let mut cells = Vec::new();
    for &(algorithm, step) in masters {
        let label = format!("{} {} ms", algorithm.name().as_str(), step * 1e3);
        let m = Master::CoSim { algorithm, step };
        let run = record(&rig.system, m, Some(&drive), record_s, sample_s, &points, &mut |t| progress(&label, t));
        let (errors, failure) = match run {
            Ok((r, _)) => (Some(rms_error(&r, &refr)), None),
            Err(e) => (None, Some(e.to_string())),
        };
        cells.push(Cell {
            algorithm: algorithm.name().as_str().into(),
            inputs: algorithm.inputs().as_str().into(),
            step_s: step,
            errors,
            failure,
        });
    }
    Ok(ErrorReport {
        record_s,
        ramp_s,
        seed,
        sample_s,
        reference,
        sweeps: stats.unwrap_or_default(),
        points,
        reference_rms,
        cells,
    })
}

/// [`rms_error`] within the band `[f_lo, f_hi]` Hz (zero-phase FFT band-pass with cosine edges of `edge_hz`,
/// `signals::preprocess::BandPass`): the difference and the reference both filtered, so only the error at
/// the frequencies the drive puts in counts.
pub fn rms_error_in_band(run: &Record, reference: &Record, f_lo: f64, f_hi: f64, edge_hz: f64) -> Vec<f64> {
    let n = run.rows.len().min(reference.rows.len());
    let mut bp = signals::preprocess::BandPass::new(n, reference.dt, f_lo, f_hi, edge_hz);
    (0..reference.names.len())
        .map(|k| {
            let mut d: Vec<f64> = (0..n).map(|i| run.rows[i][k] - reference.rows[i][k]).collect();
            let mut r: Vec<f64> = (0..n).map(|i| reference.rows[i][k]).collect();
            // the means first: the band's lower cosine edge reaches 0 Hz, so a gauge's static stress would leak
            for x in [&mut d, &mut r] {
                let m = x.iter().sum::<f64>() / n as f64;
                x.iter_mut().for_each(|v| *v -= m);
                bp.apply(x);
            }
            (d.iter().map(|x| x * x).sum::<f64>() / r.iter().map(|x| x * x).sum::<f64>()).sqrt()
        })
        .collect()
}

/// Richardson extrapolation of two references at steps h (`fine`) and 2h (`coarse`), for an error first order
/// in the step (what the rig shows, docs/rig.md): 2·fine − coarse, the h → 0 limit to second order.
pub fn extrapolated(fine: &Record, coarse: &Record) -> Record {
    let n = fine.rows.len().min(coarse.rows.len());
    let rows = (0..n).map(|i| fine.rows[i].iter().zip(&coarse.rows[i]).map(|(f, c)| 2.0 * f - c).collect()).collect();
    Record { names: fine.names.clone(), dt: fine.dt, rows }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rec(f: impl Fn(f64) -> f64) -> Record {
        let dt = 1e-3;
        Record { names: vec!["x".into()], dt, rows: (0..2000).map(|i| vec![f(i as f64 * dt)]).collect() }
    }

    #[test]
    fn rms_error_is_relative_to_the_fluctuation() {
        let w = 2.0 * std::f64::consts::PI * 10.0;
        // a static offset of 100 does not count in the denominator: 1 % of a unit sine is 1 %
        let r = rec(|t| 100.0 + (w * t).sin());
        let run = rec(|t| 100.0 + 1.01 * (w * t).sin());
        let e = rms_error(&run, &r)[0];
        assert!((e - 0.01).abs() < 1e-9, "{e}");
        // a 100 Hz error outside the 0.5-30 Hz band leaves the in-band error at the 10 Hz part (a cosine: no
        // slope jump at the record's ends for the FFT filter's even extension)
        let run2 = rec(|t| 100.0 + 1.01 * (w * t).sin() + 0.5 * (10.0 * w * t).cos());
        let full = rms_error(&run2, &r)[0];
        let band = rms_error_in_band(&run2, &r, 0.5, 30.0, 1.0)[0];
        assert!(full > 0.3 && (band - 0.01).abs() < 1e-3, "full {full}, in band {band}");
    }

    #[test]
    fn extrapolation_removes_a_first_order_error() {
        // y(h) = y0 + c·h: 2·y(h) − y(2h) = y0
        let (h, c) = (1.0, 0.3);
        let exact = rec(|t| (7.0 * t).sin());
        let fine = rec(|t| (7.0 * t).sin() + c * h * t);
        let coarse = rec(|t| (7.0 * t).sin() + c * 2.0 * h * t);
        let x = extrapolated(&fine, &coarse);
        assert!(x.rows.iter().zip(&exact.rows).all(|(a, b)| (a[0] - b[0]).abs() < 1e-12));
    }

    #[test]
    fn unit_scales() {
        assert_eq!(unit_magnitude("N"), 1e3);
        assert_eq!(unit_magnitude("m"), 1e-3);
        assert_eq!(unit_magnitude("MPa"), 1.0);
    }
}
