//! An execution: a system structure resolved against its FMUs, initialized, and stepped by an algorithm with
//! observers watching.
//!
//! Call order (contract): [`Execution::new`] (loads, instantiates, checks every connection, applies parameter
//! bindings) → [`Execution::initialize`] (iterated initial-value exchange) → [`Execution::step`] /
//! [`Execution::run`] → [`Execution::terminate`] (also called by `Drop`). After any error the execution can only
//! be terminated.
//!
//! An FMU may end the simulation before the stop time (fmi2Discard with fmi2Terminated = true, FMI 2.0
//! §4.2.3): that is the run's normal end, not an error. The run stops at the last communication point every
//! FMU reached, the observers keep what they recorded, and `RunSummary::ended_by` says who stopped it and
//! when; stepping on from there is an error.
use crate::algorithm::{Algorithm, GaussSeidel, Jacobi, VariableStep, VariableStepOptions};
use crate::coupling::{Coupling, DiscreteLink, DriveSignal, InputApprox, InputSource, Member};
use crate::discrete::DiscreteOutputs;
use crate::error::{MasterError, Result};
use crate::import::{Fmu, ImportError};
use crate::observer::Observer;
use crate::slave::Slave;
use crate::system::{ConnectorKind, StartValue, SystemStructure};
use crate::time::{Duration, Time};
use crate::view::{ExecutionView, Probe, ProbeKind};
use modeldesc::{BaseType, Causality, ScalarVariable, Variability};
use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::Arc;

/// One of the master's own algorithms, with its settings; [`Execution::with_algorithm`] takes any other.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AlgorithmChoice {
    Jacobi(InputApprox),
    GaussSeidel(InputApprox),
    Variable(VariableStepOptions),
}

/// The master's algorithms by the names files and command lines use.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AlgorithmName {
    Jacobi,
    GaussSeidel,
    Variable,
}

impl AlgorithmName {
    pub fn as_str(self) -> &'static str {
        match self {
            AlgorithmName::Jacobi => "jacobi",
            AlgorithmName::GaussSeidel => "gauss-seidel",
            AlgorithmName::Variable => "variable",
        }
    }

    /// The input approximation unless told otherwise: held for Jacobi, the fresh values interpolated for
    /// Gauss-Seidel (the stable pairing on stiff couplings, docs/master.md); the variable step always
    /// extrapolates.
    pub(crate) fn default_inputs(self) -> InputApprox {
        match self {
            AlgorithmName::GaussSeidel | AlgorithmName::Variable => InputApprox::Linear,
            AlgorithmName::Jacobi => InputApprox::Hold,
        }
    }
}

impl std::str::FromStr for AlgorithmName {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<AlgorithmName, String> {
        match s {
            "jacobi" => Ok(AlgorithmName::Jacobi),
            "gauss-seidel" => Ok(AlgorithmName::GaussSeidel),
            "variable" => Ok(AlgorithmName::Variable),
            _ => Err(format!("algorithm '{s}': must be \"jacobi\", \"gauss-seidel\" or \"variable\"")),
        }
    }
}

impl AlgorithmChoice {
    /// A fixed-step algorithm by name, with `inputs` or the name's default; the variable step needs its
    /// tolerances ([`AlgorithmChoice::Variable`]).
    pub fn fixed_step(
        name: AlgorithmName,
        inputs: Option<InputApprox>,
    ) -> std::result::Result<AlgorithmChoice, String> {
        let inputs = inputs.unwrap_or(name.default_inputs());
        match name {
            AlgorithmName::Jacobi => Ok(AlgorithmChoice::Jacobi(inputs)),
            AlgorithmName::GaussSeidel => Ok(AlgorithmChoice::GaussSeidel(inputs)),
            AlgorithmName::Variable => Err("the variable step is not a fixed-step algorithm".into()),
        }
    }

    pub fn name(&self) -> AlgorithmName {
        match self {
            AlgorithmChoice::Jacobi(_) => AlgorithmName::Jacobi,
            AlgorithmChoice::GaussSeidel(_) => AlgorithmName::GaussSeidel,
            AlgorithmChoice::Variable(_) => AlgorithmName::Variable,
        }
    }

    pub fn inputs(&self) -> InputApprox {
        match self {
            AlgorithmChoice::Jacobi(i) | AlgorithmChoice::GaussSeidel(i) => *i,
            AlgorithmChoice::Variable(_) => InputApprox::Linear,
        }
    }

    /// The algorithm, starting from the communication step `step` (the variable step's first try).
    pub fn build(self, step: Duration) -> Box<dyn Algorithm> {
        match self {
            AlgorithmChoice::Jacobi(a) => Box::new(Jacobi::new(a)),
            AlgorithmChoice::GaussSeidel(a) => Box::new(GaussSeidel::new(a)),
            AlgorithmChoice::Variable(v) => Box::new(VariableStep::new(v, step)),
        }
    }
}

#[derive(Debug, Clone)]
pub struct Options {
    pub(crate) start: Time,
    pub(crate) stop: Time,
    pub(crate) step: Duration,
    pub algorithm: AlgorithmChoice,
    /// Drive file played into system inputs or open FMU inputs.
    pub drive: Option<DriveSignal>,
    /// Drive channel → input, by name (`channel=component.input` or `channel=systemInput`); unmapped channels
    /// go to the input with the same name, then to open inputs in order.
    pub drive_map: Vec<(String, String)>,
    /// Extra variables to expose (for observers), as `component.variable`: Real, Integer, Enumeration or
    /// Boolean.
    pub observe: Vec<String>,
    /// Initial-value exchange: at most this many rounds, converged when no value changes by more than
    /// `init_tolerance·(1 + |v|)`.
    pub(crate) init_max_iterations: usize,
    pub(crate) init_tolerance: f64,
    /// fmpy `simulate_ssp` compatibility: no initial-value exchange, every connection starts at 0.0.
    pub zero_initial_connections: bool,
    /// Refuse FMUs that break any FMI rule, minor ones included (`--strict`); default: minor ones are
    /// warnings ([`Execution::import_warnings`]).
    pub strict: bool,
}

impl Options {
    pub fn new(start: Time, stop: Time, step: Duration, algorithm: AlgorithmChoice) -> Options {
        Options {
            start,
            stop,
            step,
            algorithm,
            drive: None,
            drive_map: Vec::new(),
            observe: Vec::new(),
            init_max_iterations: 100,
            init_tolerance: 1e-12,
            zero_initial_connections: false,
            strict: false,
        }
    }
}

/// Summary of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSummary {
    pub macro_steps: u64,
    pub fmu_steps: u64,
    pub rejected_steps: u64,
    pub end_time: f64,
    /// Set when an FMU ended the run before the stop time.
    pub ended_by: Option<EarlyEnd>,
}

/// An FMU ended the simulation (fmi2Terminated) before the stop time.
#[derive(Debug, Clone, PartialEq)]
pub struct EarlyEnd {
    pub(crate) component: String,
    /// Where the run stopped [s]: the last communication point every FMU reached.
    pub(crate) at: f64,
    /// What the FMU logged with it, one `\n    [status] category: message` per line.
    pub(crate) log: String,
}

impl std::fmt::Display for EarlyEnd {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} ended the simulation at t = {} s (fmi2Terminated){}", self.component, self.at, self.log)
    }
}

pub struct Execution {
    pub coupling: Coupling,
    algorithm: Box<dyn Algorithm>,
    opts: Options,
    /// Every exposed variable, `component.variable`.
    probes: Vec<Probe>,
    /// The exposed Integer and Boolean variables' values.
    discrete: DiscreteOutputs,
    /// Per member: component's parameters (name, vr, value) to apply at init.
    bindings: Vec<Vec<(ScalarVariable, StartValue)>>,
    /// Per member: how many exposed outputs feed connections (they come first and are always read).
    connected_outputs: Vec<usize>,
    /// Minor FMI rule violations of the FMUs, accepted: `component: [rule] ...`.
    warnings: Vec<String>,
    time: Time,
    macro_steps: u64,
    initialized: bool,
    terminated: bool,
    ended: Option<EarlyEnd>,
}

fn structure<T>(msg: String) -> Result<T> {
    Err(MasterError::Structure(msg))
}

fn variable<'a>(fmu: &'a Fmu, comp: &str, name: &str) -> Result<&'a ScalarVariable> {
    fmu.variable(name).ok_or_else(|| {
        let mut near: Vec<&str> = fmu
            .md
            .model_variables
            .iter()
            .map(|v| v.name.as_str())
            .filter(|n| n.eq_ignore_ascii_case(name) || n.contains(name))
            .collect();
        near.truncate(5);
        let hint = if near.is_empty() { String::new() } else { format!(" (did you mean {}?)", near.join(", ")) };
        MasterError::Structure(format!("component {comp} ({}) has no variable '{name}'{hint}", fmu.source.display()))
    })
}

impl Execution {
    /// Loads and instantiates every component, resolves and checks every connection and binding; steps with
    /// the algorithm `opts.algorithm` names.
    pub fn new(sys: &SystemStructure, opts: Options) -> Result<Execution> {
        let algorithm = opts.algorithm.build(opts.step);
        Execution::with_algorithm(sys, opts, algorithm)
    }

    /// As [`Execution::new`], stepped by `algorithm` (`opts.algorithm` is not used): an algorithm from outside
    /// the crate works on the same [`Coupling`] as the master's own.
    pub fn with_algorithm(
        sys: &SystemStructure,
        opts: Options,
        mut algorithm: Box<dyn Algorithm>,
    ) -> Result<Execution> {
        if opts.step.0 <= 0 {
            return structure(format!("step size must be positive, got {} s", opts.step.secs()));
        }
        if opts.stop < opts.start {
            return structure(format!("stop time {} s is before start time {} s", opts.stop.secs(), opts.start.secs()));
        }
        let mut names = HashMap::new();
        for (i, c) in sys.components.iter().enumerate() {
            if names.insert(c.name.as_str(), i).is_some() {
                return structure(format!("component name '{}' is used twice", c.name));
            }
            if c.step_multiple == 0 {
                return structure(format!("component {}: step multiple must be at least 1", c.name));
            }
        }
        // one load per FMU file
        let mut cache: HashMap<PathBuf, Arc<Fmu>> = HashMap::new();
        let mut fmus = Vec::new();
        for c in &sys.components {
            let fmu = match cache.get(&c.source) {
                Some(f) => f.clone(),
                None => {
                    let f =
                        Fmu::open_opts(&c.source, crate::import::Limits::default(), opts.strict).map_err(
                            |e| match e {
                                ImportError::Unzip(_) | ImportError::TempDir { .. } => MasterError::Import(e),
                                other => MasterError::Structure(format!("component {}: {other}", c.name)),
                            },
                        )?;
                    cache.insert(c.source.clone(), f.clone());
                    f
                }
            };
            fmus.push(fmu);
        }
        let mut warnings = Vec::new();
        for (c, fmu) in sys.components.iter().zip(&fmus) {
            warnings.extend(fmu.warnings.iter().map(|w| format!("{} ({}): {w}", c.name, fmu.source.display())));
        }
        let mut members = Vec::new();
        let mut bindings = Vec::new();
        for (c, fmu) in sys.components.iter().zip(&fmus) {
            let slave = fmu.instantiate(&c.name)?;
            let mut b = Vec::new();
            for (name, value) in &c.parameters {
                let v = variable(fmu, &c.name, name)?;
                check_binding(&c.name, v, value)?;
                b.push((v.clone(), value.clone()));
            }
            bindings.push(b);
            members.push(Member::new(c.name.clone(), Box::new(slave), fmu.capabilities(), c.step_multiple as i64));
        }

        for d in &sys.declared {
            check_declared(d, &names, &fmus)?;
        }
        // connections
        let sys_inputs: Vec<&str> =
            sys.connectors.iter().filter(|k| k.kind == ConnectorKind::Input).map(|k| k.name.as_str()).collect();
        let mut drive_targets: Vec<(String, usize, u32, String, f64, f64)> = Vec::new(); // (system input, member, vr, var name, factor, offset)
        let mut connected_inputs: HashMap<(usize, u32), String> = HashMap::new();
        let mut feedthrough_pairs: Vec<(usize, String, String)> = Vec::new(); // (member, output, input)
        let mut link_list: Vec<(usize, String, usize, String)> = Vec::new();
        for conn in &sys.connections {
            let what = format!("connection {} → {}", conn.start, conn.end);
            let (factor, offset) = conn.transform.map(|l| (l.factor, l.offset)).unwrap_or((1.0, 0.0));
            let end_comp = conn.end.component.as_deref();
            let Some(ec) = end_comp else {
                // to a system output: only an observable alias
                if !sys.connectors.iter().any(|k| k.name == conn.end.variable && k.kind == ConnectorKind::Output) {
                    return structure(format!("{what}: '{}' is not a system output connector", conn.end.variable));
                }
                continue;
            };
            let &ej =
                names.get(ec).ok_or_else(|| MasterError::Structure(format!("{what}: no component named '{ec}'")))?;
            let ev = variable(&fmus[ej], ec, &conn.end.variable)?;
            if ev.causality() != Causality::Input {
                return structure(format!(
                    "{what}: {} is {} (causality {}), a connection must end at an input",
                    conn.end,
                    kind_text(ev),
                    ev.causality().as_str()
                ));
            }
            if let Some(prev) = connected_inputs.insert((ej, ev.value_reference), conn.start.to_string()) {
                return structure(format!("{what}: input {} is already connected from {prev}", conn.end));
            }
            match conn.start.component.as_deref() {
                None => {
                    if !sys_inputs.contains(&conn.start.variable.as_str()) {
                        return structure(format!("{what}: '{}' is not a system input connector", conn.start.variable));
                    }
                    if ev.value.base_type() != BaseType::Real {
                        return structure(format!("{what}: system inputs are Real, {} is {}", conn.end, type_of(ev)));
                    }
                    drive_targets.push((
                        conn.start.variable.clone(),
                        ej,
                        ev.value_reference,
                        ev.name.clone(),
                        factor,
                        offset,
                    ));
                }
                Some(sc) => {
                    let &si = names
                        .get(sc)
                        .ok_or_else(|| MasterError::Structure(format!("{what}: no component named '{sc}'")))?;
                    let sv = variable(&fmus[si], sc, &conn.start.variable)?;
                    if sv.causality() != Causality::Output {
                        return structure(format!(
                            "{what}: {} has causality {}, a connection must start at an output",
                            conn.start,
                            sv.causality().as_str()
                        ));
                    }
                    if sv.value.base_type() != ev.value.base_type() {
                        return structure(format!(
                            "{what}: incompatible types: {} is {}, {} is {}",
                            conn.start,
                            type_of(sv),
                            conn.end,
                            type_of(ev)
                        ));
                    }
                    match sv.value.base_type() {
                        BaseType::Real => {
                            let index = members[si].expose(sv.value_reference, &sv.name);
                            members[ej].add_input(
                                ev.value_reference,
                                &ev.name,
                                InputSource::Output { member: si, index, factor, offset },
                            );
                            link_list.push((si, sv.name.clone(), ej, ev.name.clone()));
                        }
                        other => {
                            if conn.transform.is_some() {
                                return structure(format!(
                                    "{what}: a LinearTransformation needs Real connectors, these are {}",
                                    type_of(sv)
                                ));
                            }
                            let l = DiscreteLink {
                                from_member: si,
                                from_vr: sv.value_reference,
                                to_vr: ev.value_reference,
                            };
                            match other {
                                BaseType::Boolean => members[ej].bool_links.push(l),
                                BaseType::String => members[ej].string_links.push(l),
                                _ => members[ej].int_links.push(l),
                            }
                        }
                    }
                }
            }
        }
        let connected_outputs: Vec<usize> = members.iter().map(|m| m.out_vr.len()).collect();
        // feedthrough per member (for GS ordering and loop reports): a connected output depending on a connected input
        for (j, fmu) in fmus.iter().enumerate() {
            let outs: Vec<String> = link_list.iter().filter(|l| l.0 == j).map(|l| l.1.clone()).collect();
            let ins: Vec<String> = members[j].in_names.clone();
            for o in &outs {
                for i in &ins {
                    if fmu.output_depends_on(o, i) {
                        feedthrough_pairs.push((j, o.clone(), i.clone()));
                    }
                }
            }
        }

        // drive
        let mut drive = opts.drive.clone();
        if let Some(d) = &drive {
            map_drive(d, &opts.drive_map, sys, &fmus, &names, &mut members, &drive_targets, &connected_inputs)?;
        }
        if drive.as_ref().is_some_and(|d| d.names.is_empty()) {
            drive = None;
        }

        // observed variables: every Real output by default, plus the requested ones
        let mut requested: Vec<(usize, String)> = Vec::new();
        for spec in &opts.observe {
            let ep = sys.resolve_endpoint(spec);
            let Some(c) = ep.component else {
                return structure(format!("observed variable '{spec}': write it as component.variable"));
            };
            let &j = names.get(c.as_str()).ok_or_else(|| {
                MasterError::Structure(format!("observed variable '{spec}': no component named '{c}'"))
            })?;
            let v = variable(&fmus[j], &c, &ep.variable)?;
            if v.value.base_type() == BaseType::String {
                return structure(format!(
                    "observed variable '{spec}' is {}; Real, Integer, Enumeration and Boolean variables are recorded",
                    type_of(v)
                ));
            }
            requested.push((j, v.name.clone()));
        }
        for (j, fmu) in fmus.iter().enumerate() {
            for v in &fmu.md.model_variables {
                if v.causality() == Causality::Output && v.value.base_type() == BaseType::Real {
                    members[j].expose(v.value_reference, &v.name);
                }
            }
        }
        for (j, name) in &requested {
            let v = fmus[*j].variable(name).unwrap();
            if v.value.base_type() == BaseType::Real {
                members[*j].expose(v.value_reference, &v.name);
            }
        }
        let mut probes = Vec::new();
        for (j, m) in members.iter().enumerate() {
            for (k, n) in m.out_names.iter().enumerate() {
                probes.push(Probe { name: format!("{}.{n}", m.name), member: j, index: k, kind: ProbeKind::Real });
            }
        }
        // Integer and Boolean outputs, then the requested ones, after every Real
        let mut discrete = DiscreteOutputs::default();
        let outputs = fmus.iter().enumerate().flat_map(|(j, f)| {
            f.md.model_variables.iter().filter(|v| v.causality() == Causality::Output).map(move |v| (j, v))
        });
        let extras = requested.iter().map(|(j, n)| (*j, fmus[*j].variable(n).unwrap()));
        for (j, v) in outputs.chain(extras) {
            let kind = match v.value.base_type() {
                BaseType::Integer | BaseType::Enumeration => ProbeKind::Integer,
                BaseType::Boolean => ProbeKind::Boolean,
                BaseType::Real | BaseType::String => continue,
            };
            let name = format!("{}.{}", members[j].name, v.name);
            if probes.iter().any(|p| p.name == name) {
                continue;
            }
            let index = discrete.expose(j, v.value_reference, kind);
            probes.push(Probe { name, member: j, index, kind });
        }
        for (j, o, i) in &feedthrough_pairs {
            let oi = members[*j].out_names.iter().position(|n| n == o).unwrap();
            let ii = members[*j].in_names.iter().position(|n| n == i).unwrap();
            members[*j].feedthrough.push((oi, ii));
        }

        let coupling = Coupling::new(members, drive, opts.start, opts.step);
        algorithm.setup(&coupling)?;
        let time = opts.start;
        Ok(Execution {
            coupling,
            algorithm,
            opts,
            probes,
            discrete,
            bindings,
            connected_outputs,
            warnings,
            time,
            macro_steps: 0,
            initialized: false,
            terminated: false,
            ended: None,
        })
    }

    /// Minor FMI rule violations found in the FMUs and accepted (empty under `strict`, which refuses them).
    pub fn import_warnings(&self) -> &[String] {
        &self.warnings
    }

    /// The algorithm's stepping order (Gauss-Seidel), as member indices.
    pub fn algorithm_order(&self) -> Option<&[usize]> {
        self.algorithm.order()
    }

    pub fn algorithm_name(&self) -> &'static str {
        self.algorithm.name()
    }

    /// Every exposed variable: Real outputs of all components, then the requested Real extras, then the
    /// Integer and Boolean outputs and extras.
    pub fn probes(&self) -> &[Probe] {
        &self.probes
    }

    pub fn probe(&self, name: &str) -> Option<&Probe> {
        self.probes.iter().find(|p| p.name == name)
    }

    /// Current published value of a probe (see [`Execution::is_current`]).
    pub fn value(&self, p: &Probe) -> f64 {
        match p.kind {
            ProbeKind::Real => self.coupling.members[p.member].out[p.index],
            ProbeKind::Integer | ProbeKind::Boolean => self.discrete.values[p.index],
        }
    }

    /// Whether the probe is read after every step: always, except during and after [`Execution::run`] with
    /// observers that watch only some variables, for the variables none of them watches and no connection uses.
    pub fn is_current(&self, p: &Probe) -> bool {
        match p.kind {
            ProbeKind::Real => p.index < self.coupling.members[p.member].live,
            ProbeKind::Integer | ProbeKind::Boolean => self.discrete.live[p.index],
        }
    }

    pub fn time(&self) -> Time {
        self.time
    }

    pub fn stop(&self) -> Time {
        self.opts.stop
    }

    /// Applies bindings, enters initialization, iterates the exchange of initial values until consistent,
    /// exits initialization and publishes the outputs at the start time.
    pub fn initialize(&mut self) -> Result<()> {
        let start = self.opts.start;
        for (j, b) in self.bindings.iter().enumerate() {
            let s = &mut self.coupling.members[j].slave;
            for (v, value) in b {
                apply(s.as_mut(), v, value)?;
            }
        }
        for m in &mut self.coupling.members {
            m.slave.enter_initialization(start, Some(self.opts.stop), None)?;
        }
        if self.opts.zero_initial_connections {
            for m in &mut self.coupling.members {
                m.slave.exit_initialization()?;
            }
            self.coupling.read_all(start)?;
            self.discrete.read(&mut self.coupling.members, true)?;
            // what a connected input sees first: 0.0, as fmpy's connector values
            for m in &mut self.coupling.members {
                m.out.iter_mut().chain(m.prev.iter_mut()).for_each(|x| *x = 0.0);
            }
            self.initialized = true;
            return Ok(());
        }
        let (max_it, tol) = (self.opts.init_max_iterations.max(1), self.opts.init_tolerance);
        let mut last_inputs: Vec<Vec<f64>> =
            self.coupling.members.iter().map(|m| vec![f64::NAN; m.in_vr.len()]).collect();
        let mut converged = false;
        let mut worst = (0.0, String::new());
        for _ in 0..max_it {
            self.coupling.read_all(start)?;
            self.coupling.transfer_discrete()?;
            worst = (0.0, String::new());
            let mut changed = false;
            for j in 0..self.coupling.members.len() {
                self.coupling.set_inputs(j, start, InputApprox::Hold, false)?;
                let now = self.coupling_inputs(j);
                for (k, (&a, &b)) in now.iter().zip(&last_inputs[j]).enumerate() {
                    let d = (a - b).abs();
                    if !(d <= tol * (1.0 + a.abs())) {
                        changed = true;
                        if !(d <= worst.0) || worst.1.is_empty() {
                            worst = (
                                d,
                                format!("{}.{}", self.coupling.members[j].name, self.coupling.members[j].in_names[k]),
                            );
                        }
                    }
                }
                last_inputs[j] = now;
            }
            if !changed {
                converged = true;
                break;
            }
        }
        if !converged {
            return Err(MasterError::InitLoop {
                iterations: max_it,
                cycle: self.init_cycle(),
                change: worst.0,
                culprit: worst.1,
            });
        }
        for m in &mut self.coupling.members {
            m.slave.exit_initialization()?;
        }
        self.coupling.read_all(start)?;
        self.discrete.read(&mut self.coupling.members, true)?;
        self.initialized = true;
        Ok(())
    }

    fn coupling_inputs(&mut self, j: usize) -> Vec<f64> {
        let m = &self.coupling.members[j];
        // the values just set, recomputed from the sources (no extrapolation in initialization)
        m.in_src
            .iter()
            .map(|s| match *s {
                InputSource::Output { member, index, factor, offset } => {
                    factor * self.coupling.members[member].out[index] + offset
                }
                InputSource::Drive { channel, factor, offset } => {
                    factor * self.coupling.drive.as_ref().map_or(0.0, |d| d.at(channel, self.opts.start.secs()).0)
                        + offset
                }
            })
            .collect()
    }

    /// A cycle of direct dependencies (output → connected input → output of the same FMU depending on it).
    fn init_cycle(&self) -> String {
        // nodes: (member, exposed output index); edge (i,o) → (j,o2) if o feeds input k of j and o2 depends on k
        let mut edges: HashMap<(usize, usize), Vec<(usize, usize, usize)>> = HashMap::new();
        for (j, m) in self.coupling.members.iter().enumerate() {
            for (k, s) in m.in_src.iter().enumerate() {
                if let InputSource::Output { member, index, .. } = *s {
                    for &(o2, ki) in &m.feedthrough {
                        if ki == k {
                            edges.entry((member, index)).or_default().push((j, o2, k));
                        }
                    }
                }
            }
        }
        let name_out = |(m, o): (usize, usize)| {
            format!("{}.{}", self.coupling.members[m].name, self.coupling.members[m].out_names[o])
        };
        let name_in =
            |m: usize, k: usize| format!("{}.{}", self.coupling.members[m].name, self.coupling.members[m].in_names[k]);
        let mut starts: Vec<(usize, usize)> = edges.keys().copied().collect();
        starts.sort();
        for s in starts {
            // depth-first search for a path back to s
            let mut stack = vec![(s, Vec::<String>::new())];
            let mut seen = std::collections::HashSet::new();
            while let Some((node, path)) = stack.pop() {
                for &(j, o2, k) in edges.get(&node).map(|v| v.as_slice()).unwrap_or(&[]) {
                    let mut p = path.clone();
                    p.push(format!("{} → {}", name_out(node), name_in(j, k)));
                    if (j, o2) == s {
                        p.push(name_out(s));
                        return p.join(" ⇒ ");
                    }
                    if seen.insert((j, o2)) {
                        stack.push(((j, o2), p));
                    }
                }
            }
        }
        "no direct-feedthrough cycle found in the model structures; the FMUs' initial values do not settle".into()
    }

    /// One macro step (as the algorithm defines it), up to the stop time. A step in which an FMU ends the
    /// simulation returns where the run stopped (`RunSummary::ended_by`); a step after that is an error.
    pub fn step(&mut self) -> Result<Time> {
        if !self.initialized {
            return Err(MasterError::Unsupported("Execution::step before initialize".into()));
        }
        if let Some(e) = &self.ended {
            return Err(MasterError::Terminated { component: e.component.clone(), at: self.time, log: String::new() });
        }
        let t = match self.algorithm.step(&mut self.coupling, self.time, self.opts.stop) {
            Ok(t) => t,
            Err(MasterError::Terminated { component, at, log }) => {
                self.ended = Some(EarlyEnd { component, at: at.secs(), log });
                if at == self.time {
                    return Ok(at);
                }
                at
            }
            Err(e) => return Err(e),
        };
        self.time = t;
        self.macro_steps += 1;
        self.discrete.read(&mut self.coupling.members, false)?;
        Ok(t)
    }

    /// Steps to the stop time, telling the observers after initialization and after every macro step; then
    /// finishes them. On an error the observers are finished too (results so far are flushed) and the error
    /// is returned.
    pub fn run(&mut self, observers: &mut [&mut dyn Observer], mut progress: impl FnMut(Time)) -> Result<RunSummary> {
        let r = self.run_inner(observers, &mut progress);
        let mut finish_err = None;
        for o in observers.iter_mut() {
            if let Err(e) = o.finish() {
                finish_err.get_or_insert(e);
            }
        }
        let summary = r?;
        if let Some(e) = finish_err {
            return Err(e);
        }
        Ok(summary)
    }

    fn run_inner(&mut self, observers: &mut [&mut dyn Observer], progress: &mut dyn FnMut(Time)) -> Result<RunSummary> {
        let _running = crate::interrupt::Running::new();
        if !self.initialized {
            self.initialize()?;
        }
        for o in observers.iter_mut() {
            o.start(self)?;
        }
        self.watch(observers);
        for o in observers.iter_mut() {
            o.record(self)?;
        }
        while self.time < self.opts.stop && self.ended.is_none() {
            if crate::interrupt::stop_requested() {
                return Err(MasterError::Interrupted { at: self.time.secs() });
            }
            let before = self.time;
            self.step()?;
            // a step that an FMU ended short of its end adds no communication point
            if self.time > before {
                for o in observers.iter_mut() {
                    o.record(self)?;
                }
            }
            progress(self.time);
        }
        Ok(self.summary())
    }

    /// Reads after each step only the connected outputs and what the observers watch (all exposed
    /// variables if one of them does not say). Without a run every exposed variable is read, so
    /// [`Execution::value`] is current for every probe after [`Execution::step`].
    fn watch(&mut self, observers: &[&mut dyn Observer]) {
        let mut all = false;
        let (mut watched, mut discrete) = (Vec::new(), Vec::new());
        for o in observers {
            match o.watched() {
                Some(p) => {
                    for p in p {
                        match p.kind {
                            ProbeKind::Real => watched.push((p.member, p.index)),
                            ProbeKind::Integer | ProbeKind::Boolean => discrete.push(p.index),
                        }
                    }
                }
                None => all = true,
            }
        }
        self.coupling.watch(if all { None } else { Some(&watched) }, &self.connected_outputs);
        self.discrete.watch(if all { None } else { Some(&discrete) });
    }

    pub fn summary(&self) -> RunSummary {
        RunSummary {
            macro_steps: self.macro_steps,
            fmu_steps: self.coupling.fmu_steps(),
            rejected_steps: self.algorithm.rejected_steps(),
            end_time: self.time.secs(),
            ended_by: self.ended.clone(),
        }
    }

    /// Saves the whole system (every FMU state and the master's published values) for [`Self::restore`].
    pub fn save(&mut self) -> Result<(crate::coupling::Snapshot, Time, u64)> {
        Ok((self.coupling.save_all()?, self.time, self.macro_steps))
    }

    pub fn restore(&mut self, s: &(crate::coupling::Snapshot, Time, u64)) -> Result<()> {
        self.coupling.restore_all(&s.0)?;
        self.discrete.read(&mut self.coupling.members, true)?;
        self.time = s.1;
        self.macro_steps = s.2;
        // the FMUs are back where they were saved, before any of them ended the simulation
        self.ended = None;
        Ok(())
    }

    /// fmi2Terminate on every slave (idempotent); the instances are freed on drop.
    pub fn terminate(&mut self) -> Result<()> {
        if self.terminated {
            return Ok(());
        }
        self.terminated = true;
        let mut first = None;
        for m in &mut self.coupling.members {
            if let Err(e) = m.slave.terminate() {
                first.get_or_insert(e);
            }
        }
        first.map_or(Ok(()), |e| Err(e.into()))
    }
}

/// What observers get: the same time, probes and values as the execution's own accessors.
impl ExecutionView for Execution {
    fn time(&self) -> Time {
        Execution::time(self)
    }
    fn stop(&self) -> Time {
        Execution::stop(self)
    }
    fn probes(&self) -> &[Probe] {
        Execution::probes(self)
    }
    fn value(&self, p: &Probe) -> f64 {
        Execution::value(self, p)
    }
    fn probe(&self, name: &str) -> Option<&Probe> {
        Execution::probe(self, name)
    }
}

impl Drop for Execution {
    fn drop(&mut self) {
        let _ = self.terminate();
    }
}

/// An SSD connector must name a variable of the FMU with a matching causality and type.
fn check_declared(d: &crate::system::DeclaredConnector, names: &HashMap<&str, usize>, fmus: &[Arc<Fmu>]) -> Result<()> {
    let &j = names.get(d.component.as_str()).ok_or_else(|| {
        MasterError::Structure(format!("connector {}.{}: no component named '{}'", d.component, d.name, d.component))
    })?;
    let v = variable(&fmus[j], &d.component, &d.name)?;
    let causality = v.causality().as_str();
    let ok = match d.kind.as_str() {
        "input" => causality == "input",
        "output" => causality == "output",
        "parameter" => causality == "parameter",
        "calculatedParameter" => causality == "calculatedParameter",
        "inout" => false,
        _ => true,
    };
    if !ok {
        return structure(format!(
            "connector {}.{} is declared kind=\"{}\" but the FMU's variable has causality {causality}",
            d.component, d.name, d.kind
        ));
    }
    if let Some(t) = &d.type_name {
        if t != type_of(v) {
            return structure(format!(
                "connector {}.{} is declared {t} but the FMU's variable is {}",
                d.component,
                d.name,
                type_of(v)
            ));
        }
    }
    Ok(())
}

fn kind_text(v: &ScalarVariable) -> String {
    format!("a {} {}", type_of(v), v.causality().as_str())
}

fn type_of(v: &ScalarVariable) -> &'static str {
    v.value.base_type().as_str()
}

fn check_binding(comp: &str, v: &ScalarVariable, value: &StartValue) -> Result<()> {
    let ok = matches!(
        (v.value.base_type(), value),
        (BaseType::Real, StartValue::Real(_))
            | (BaseType::Real, StartValue::Integer(_))
            | (BaseType::Integer | BaseType::Enumeration, StartValue::Integer(_))
            | (BaseType::Boolean, StartValue::Boolean(_))
            | (BaseType::String, StartValue::String(_))
    );
    if !ok {
        return structure(format!("binding {comp}.{} = {value:?}: the variable is {}", v.name, type_of(v)));
    }
    if v.variability() == Variability::Constant || v.causality() == Causality::Independent {
        return structure(format!(
            "binding {comp}.{}: a {} variable cannot be set",
            v.name,
            if v.causality() == Causality::Independent { "independent" } else { "constant" }
        ));
    }
    if v.effective_initial() == Some(modeldesc::Initial::Calculated) {
        return structure(format!(
            "binding {comp}.{}: the variable is calculated (initial=\"calculated\") and cannot be set",
            v.name
        ));
    }
    Ok(())
}

fn apply(s: &mut dyn Slave, v: &ScalarVariable, value: &StartValue) -> Result<()> {
    let vr = [v.value_reference];
    match value {
        StartValue::Real(x) => s.set_real(&vr, &[*x])?,
        StartValue::Integer(i) if v.value.base_type() == BaseType::Real => s.set_real(&vr, &[*i as f64])?,
        StartValue::Integer(i) => s.set_integer(&vr, &[*i])?,
        StartValue::Boolean(b) => s.set_boolean(&vr, &[*b])?,
        StartValue::String(x) => s.set_string(&vr, std::slice::from_ref(x))?,
    }
    Ok(())
}

/// Wires drive channels to inputs: explicit map, then system inputs of the same name, then open inputs of the
/// same name (`component.input` or bare `input` when unique), then open inputs in order.
#[allow(clippy::too_many_arguments)]
fn map_drive(
    d: &DriveSignal,
    map: &[(String, String)],
    sys: &SystemStructure,
    fmus: &[Arc<Fmu>],
    names: &HashMap<&str, usize>,
    members: &mut [Member],
    drive_targets: &[(String, usize, u32, String, f64, f64)],
    connected: &HashMap<(usize, u32), String>,
) -> Result<()> {
    // open Real inputs (not connected), in component then variable order
    let mut open: Vec<(usize, u32, String)> = Vec::new();
    for (j, fmu) in fmus.iter().enumerate() {
        for v in &fmu.md.model_variables {
            if v.causality() == Causality::Input
                && v.value.base_type() == BaseType::Real
                && !connected.contains_key(&(j, v.value_reference))
            {
                open.push((j, v.value_reference, v.name.clone()));
            }
        }
    }
    let mut used_open = vec![false; open.len()];
    let sys_inputs: Vec<&str> =
        sys.connectors.iter().filter(|k| k.kind == ConnectorKind::Input).map(|k| k.name.as_str()).collect();
    for (c, channel) in d.names.iter().enumerate() {
        let target = map.iter().find(|(ch, _)| ch == channel).map(|(_, t)| t.as_str());
        let name = target.unwrap_or(channel);
        if sys_inputs.contains(&name) {
            for (_, j, vr, var, f, o) in drive_targets.iter().filter(|t| t.0 == name) {
                members[*j].add_input(*vr, var, InputSource::Drive { channel: c, factor: *f, offset: *o });
            }
            continue;
        }
        let ep = sys.resolve_endpoint(name);
        let found = open.iter().enumerate().position(|(k, (j, _, v))| {
            !used_open[k]
                && match &ep.component {
                    Some(comp) => names.get(comp.as_str()) == Some(j) && *v == ep.variable,
                    None => *v == ep.variable,
                }
        });
        let k = match (found, target) {
            (Some(k), _) => k,
            (None, Some(t)) => {
                return structure(format!(
                    "drive channel '{channel}' is mapped to '{t}', which is not a system input or an open Real input"
                ))
            }
            (None, None) => match used_open.iter().position(|u| !u) {
                Some(k) => k,
                None => return structure(format!("drive channel '{channel}': no open input left to play it into")),
            },
        };
        used_open[k] = true;
        let (j, vr, var) = &open[k];
        members[*j].add_input(*vr, var, InputSource::Drive { channel: c, factor: 1.0, offset: 0.0 });
    }
    Ok(())
}
