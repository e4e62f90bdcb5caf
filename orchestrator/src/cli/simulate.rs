//! `railrig simulate SYSTEM`: run an `.ssp`, an `.ssd` or a single `.fmu` with the chosen master algorithm.
use anyhow::{bail, Context, Result};
use cosim::coupling::{DriveSignal, InputApprox};
use cosim::error::MasterError;
use cosim::execution::{AlgorithmChoice, AlgorithmName, Execution, Options};
use cosim::observer::{CsvObserver, Observer, PowerBond, PowerBondObserver, Rpc3Observer, Selection};
use cosim::system::SystemStructure;
use cosim::time::{Duration, Time};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(clap::Args, Debug)]
pub(crate) struct Args {
    /// The system: an .ssp archive, an .ssd file (FMUs relative to it) or one .fmu.
    pub(crate) system: PathBuf,
    /// Stop time [s] (default: with --drive the drive's last sample, else the system's DefaultExperiment, else
    /// the FMU's, else 1).
    #[arg(long)]
    pub(crate) stop: Option<f64>,
    /// Start time [s] (default: the system's, else 0).
    #[arg(long)]
    pub(crate) start: Option<f64>,
    /// Base communication step [s] (default: the system's annotation, else the FMU's DefaultExperiment, else
    /// stop/1000). With --algorithm variable: the initial step.
    #[arg(long)]
    pub(crate) step: Option<f64>,
    /// jacobi, gauss-seidel or variable (default: the algorithm the system's SSP annotation names, else jacobi).
    #[arg(long)]
    pub(crate) algorithm: Option<AlgorithmName>,
    /// Input approximation over a step: hold (zero-order) or linear (extrapolation / interpolation through
    /// fmi2SetRealInputDerivatives, for FMUs with canInterpolateInputs). Default: the SSP annotation's when it
    /// names the algorithm used, else hold for jacobi, linear for gauss-seidel.
    #[arg(long)]
    pub(crate) inputs: Option<InputApprox>,
    /// Variable step: relative and absolute tolerance of the coupling error, minimum and maximum step [s].
    #[arg(long, default_value_t = 1e-4)]
    pub(crate) rtol: f64,
    #[arg(long, default_value_t = 1e-8)]
    pub(crate) atol: f64,
    #[arg(long)]
    pub(crate) min_step: Option<f64>,
    #[arg(long)]
    pub(crate) max_step: Option<f64>,
    /// Time history (.csv or RPC III) played into the system's inputs (channel → input by name, else in order).
    #[arg(long)]
    pub(crate) drive: Option<PathBuf>,
    /// Drive mapping `CHANNEL=component.input` (or `=systemInput`); repeatable.
    #[arg(long = "map", value_name = "CHANNEL=INPUT")]
    pub(crate) map: Vec<String>,
    /// Results file: .csv (default results.csv) or an RPC III extension (.rsp, .drv, ...).
    #[arg(long)]
    pub(crate) out: Option<PathBuf>,
    /// Record only these variables (component.variable), repeatable; default: every output (Real, Integer, Boolean).
    #[arg(long = "var")]
    pub(crate) vars: Vec<String>,
    /// Selection file: one component.variable per line, optional `decimation = N`.
    #[arg(long)]
    pub(crate) vars_file: Option<PathBuf>,
    /// Record every N-th communication point.
    #[arg(long)]
    pub(crate) decimation: Option<u64>,
    /// Power bond `NAME=a_in,a_out,b_in,b_out` (four component.variable names): energy residual reported.
    #[arg(long = "power-bond")]
    pub(crate) power_bonds: Vec<String>,
    /// Component step multiple `component=N` (Jacobi multirate), repeatable.
    #[arg(long = "multiple")]
    pub(crate) multiples: Vec<String>,
    /// Parameter override `component.variable=value` (Real), repeatable.
    #[arg(long = "set")]
    pub(crate) sets: Vec<String>,
    /// Refuse FMUs that break any FMI 2.0 rule; by default minor ones (bounds, units, InitialUnknowns, ...)
    /// are reported as warnings and accepted (docs/master.md, "Import").
    #[arg(long)]
    pub(crate) strict: bool,
    /// Print the run summary as JSON (docs/json.md).
    #[arg(long)]
    pub(crate) json: bool,
}

/// What the JSON output says (docs/json.md, "simulate").
#[derive(serde::Serialize)]
struct Report {
    system: String,
    algorithm: &'static str,
    inputs: &'static str,
    start: f64,
    stop: f64,
    step: f64,
    status: &'static str,
    error: Option<String>,
    /// Set when an FMU ended the run before the stop time (fmi2Terminated): its message.
    ended_by: Option<String>,
    end_time: f64,
    macro_steps: u64,
    fmu_steps: u64,
    rejected_steps: u64,
    out: String,
    rows: Option<u64>,
    wall_seconds: f64,
    final_values: serde_json::Map<String, serde_json::Value>,
    power_bonds: Vec<cosim::observer::PowerBondReport>,
    /// Minor FMI rule violations accepted (without --strict).
    warnings: Vec<String>,
}

/// Loads the system; the returned guard keeps an extracted `.ssp` alive.
fn load(path: &Path) -> Result<(SystemStructure, Option<cosim::ssp::LoadedSystem>)> {
    let ext = path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase()).unwrap_or_default();
    match ext.as_str() {
        "fmu" => {
            let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "fmu".into());
            Ok((SystemStructure::single_fmu(path.to_path_buf(), &stem), None))
        }
        "ssp" | "ssd" => {
            let l = cosim::ssp::read(path)?;
            Ok((l.structure.clone(), Some(l)))
        }
        _ => bail!("{}: expected an .ssp, .ssd or .fmu file", path.display()),
    }
}

fn default_experiment(sys: &SystemStructure) -> (Option<f64>, Option<f64>, Option<f64>) {
    if sys.components.len() != 1 {
        return (None, None, None);
    }
    // a single FMU: its own DefaultExperiment
    match cosim::import::Fmu::open(&sys.components[0].source) {
        Ok(f) => match &f.md.default_experiment {
            Some(d) => (d.start_time, d.stop_time, d.step_size),
            None => (None, None, None),
        },
        Err(_) => (None, None, None),
    }
}

pub(crate) fn run(a: Args) -> Result<ExitCode> {
    let (mut sys, loaded) = load(&a.system)?;
    // messages name an .ssp's files by their path in the archive, not by the folder it was unpacked into
    let in_archive = |text: String| loaded.as_ref().map_or_else(|| text.clone(), |l| l.in_archive(&text));
    let (fs, fe, fh) = default_experiment(&sys);
    let start = a.start.or(sys.start_time).or(fs).unwrap_or(0.0);
    let drive = match &a.drive {
        Some(d) => Some(signals::TimeHistory::read(d).with_context(|| format!("drive file {}", d.display()))?),
        None => None,
    };
    // a drive plays from `start`: the run ends at its last sample unless told otherwise
    let drive_end = drive.as_ref().map(|th| start + th.len().saturating_sub(1) as f64 * th.dt);
    let stop = a.stop.or(drive_end).or(sys.stop_time).or(fe).unwrap_or(start + 1.0);
    let step = a.step.or(sys.step_size).or(fh).unwrap_or((stop - start) / 1000.0);
    for m in &a.multiples {
        let (c, n) = m.split_once('=').with_context(|| format!("--multiple '{m}': expected component=N"))?;
        let n: u32 = n.parse().with_context(|| format!("--multiple '{m}': N must be a whole number"))?;
        sys.component_mut(c).with_context(|| format!("--multiple '{m}': no component named '{c}'"))?.step_multiple = n;
    }
    for s in &a.sets {
        let (name, v) = s.split_once('=').with_context(|| format!("--set '{s}': expected component.variable=value"))?;
        let ep = sys.resolve_endpoint(name);
        let c = ep.component.with_context(|| format!("--set '{s}': expected component.variable=value"))?;
        let x: f64 = v.parse().with_context(|| format!("--set '{s}': '{v}' is not a number"))?;
        sys.component_mut(&c).with_context(|| format!("--set '{s}': no component named '{c}'"))?.real(&ep.variable, x);
    }
    let h = Duration::from_secs("--step", step)?;
    let (name, inputs) = chosen_algorithm(a.algorithm, a.inputs, &sys)?;
    let algorithm = match name {
        AlgorithmName::Variable => AlgorithmChoice::Variable(cosim::algorithm::VariableStepOptions {
            rtol: a.rtol,
            atol: a.atol,
            min_step: Duration::from_secs("--min-step", a.min_step.unwrap_or(step / 1000.0).max(1e-9))?,
            max_step: Duration::from_secs("--max-step", a.max_step.unwrap_or((stop - start).max(step)))?,
        }),
        fixed => AlgorithmChoice::fixed_step(fixed, inputs).map_err(anyhow::Error::msg)?,
    };
    let mut opts = Options::new(Time::from_secs("--start", start)?, Time::from_secs("--stop", stop)?, h, algorithm);
    opts.strict = a.strict;
    if let Some(th) = drive {
        opts.drive = Some(DriveSignal {
            t0: start,
            dt: th.dt,
            names: th.channels.iter().map(|c| c.name.clone()).collect(),
            data: th.data,
        });
    }
    for m in &a.map {
        let (c, t) = m.split_once('=').with_context(|| format!("--map '{m}': expected CHANNEL=INPUT"))?;
        opts.drive_map.push((c.to_string(), t.to_string()));
    }
    let mut bonds = Vec::new();
    for b in &a.power_bonds {
        let (name, rest) =
            b.split_once('=').with_context(|| format!("--power-bond '{b}': expected NAME=a_in,a_out,b_in,b_out"))?;
        let v: Vec<&str> = rest.split(',').map(str::trim).collect();
        if v.len() != 4 {
            bail!("--power-bond '{b}': expected four component.variable names, got {}", v.len());
        }
        for n in &v {
            opts.observe.push(n.to_string());
        }
        bonds.push(PowerBond {
            name: name.into(),
            input_a: v[0].into(),
            output_a: v[1].into(),
            input_b: v[2].into(),
            output_b: v[3].into(),
        });
    }
    let mut selection = match &a.vars_file {
        Some(f) => Selection::read(f)?,
        None => Selection { variables: Vec::new(), decimation: 1 },
    };
    selection.variables.extend(a.vars.iter().cloned());
    if let Some(d) = a.decimation {
        if d == 0 {
            bail!("--decimation must be at least 1");
        }
        selection.decimation = d;
    }
    // recorded non-output variables must be exposed
    opts.observe.extend(selection.variables.iter().cloned());

    let out = a.out.clone().unwrap_or_else(|| PathBuf::from("results.csv"));
    let is_csv = out.extension().is_some_and(|e| e.eq_ignore_ascii_case("csv"));
    let wall = std::time::Instant::now();
    let mut ex = Execution::new(&sys, opts.clone()).map_err(|e| {
        let hint = if matches!(e, MasterError::AlgebraicLoop { .. }) { " [--algorithm jacobi]" } else { "" };
        anyhow::anyhow!("{}{hint}", in_archive(format!("{:#}", anyhow::Error::from(e))))
    })?;
    let warnings: Vec<String> = ex.import_warnings().iter().map(|w| in_archive(w.clone())).collect();
    if !a.json {
        for w in &warnings {
            eprintln!("warning: {w} (accepted; --strict refuses it)");
        }
    }
    let mut csv = CsvObserver::new(&out, selection.clone());
    let mut rpc = Rpc3Observer::new(&out, selection);
    let mut pb = PowerBondObserver::new(bonds);
    let total = (stop - start).max(0.0);
    let bar = if !a.json && std::io::IsTerminal::is_terminal(&std::io::stderr()) {
        let b = indicatif::ProgressBar::new(1000);
        b.set_style(
            indicatif::ProgressStyle::with_template("{bar:40} {percent:>3}% t={msg} s  eta {eta}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        Some(b)
    } else {
        None
    };
    let mut last_tick = std::time::Instant::now();
    let result = {
        let mut observers: Vec<&mut dyn Observer> = vec![if is_csv { &mut csv } else { &mut rpc }, &mut pb];
        ex.run(&mut observers, |t| {
            if let Some(b) = &bar {
                if last_tick.elapsed().as_millis() >= 100 {
                    last_tick = std::time::Instant::now();
                    b.set_position(((t.secs() - start) / total.max(f64::MIN_POSITIVE) * 1000.0) as u64);
                    b.set_message(format!("{:.4}", t.secs()));
                }
            }
        })
    };
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let summary = ex.summary();
    let mut final_values = serde_json::Map::new();
    // the variables read every step: connected and recorded ones (others were not fetched during the run)
    for p in ex.probes().iter().filter(|p| ex.is_current(p)) {
        final_values.insert(p.name.clone(), serde_json::json!(ex.value(p)));
    }
    let _ = ex.terminate();
    let report = Report {
        system: a.system.display().to_string(),
        algorithm: ex.algorithm_name(),
        inputs: opts.algorithm.inputs().as_str(),
        start,
        stop,
        step,
        status: if result.is_ok() { "ok" } else { "error" },
        error: result.as_ref().err().map(|e| in_archive(e.to_string())),
        ended_by: summary.ended_by.as_ref().map(|e| e.to_string()),
        end_time: summary.end_time,
        macro_steps: summary.macro_steps,
        fmu_steps: summary.fmu_steps,
        rejected_steps: summary.rejected_steps,
        out: out.display().to_string(),
        rows: is_csv.then_some(csv.rows),
        wall_seconds: wall.elapsed().as_secs_f64(),
        final_values,
        power_bonds: pb.reports(),
        warnings,
    };
    if a.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        eprintln!(
            "{}: {} to t = {} s, {} macro steps, {} FMU steps{}, results in {}",
            report.system,
            report.algorithm,
            report.end_time,
            report.macro_steps,
            report.fmu_steps,
            if report.rejected_steps > 0 { format!(" ({} rejected)", report.rejected_steps) } else { String::new() },
            report.out
        );
        if let Some(e) = &report.ended_by {
            eprintln!("{e}: the run ended there, before the stop time {stop} s, as the FMU asked");
        }
        for b in &report.power_bonds {
            eprintln!(
                "power bond {}: energy residual {:e} J ({:.3e} of {:e} J transmitted)",
                b.name, b.energy_residual, b.relative_residual, b.transmitted
            );
        }
    }
    match result {
        Ok(_) => Ok(ExitCode::SUCCESS),
        Err(e) => {
            if !a.json {
                let e = in_archive(e.to_string());
                eprintln!("error: {e} (results up to t = {} s are in {})", summary.end_time, report.out);
            }
            Ok(ExitCode::from(1))
        }
    }
}

/// The algorithm to run: the command line's, else the one the system file names (its inputs with it, unless
/// `--inputs` says), else Jacobi. A name in the file that does not parse is an error naming it.
fn chosen_algorithm(
    flag: Option<AlgorithmName>,
    inputs: Option<InputApprox>,
    sys: &SystemStructure,
) -> anyhow::Result<(AlgorithmName, Option<InputApprox>)> {
    if let Some(name) = flag {
        return Ok((name, inputs));
    }
    let Some(named) = &sys.algorithm else { return Ok((AlgorithmName::Jacobi, inputs)) };
    let name: AlgorithmName =
        named.parse().map_err(|e: String| anyhow::anyhow!("the system's master annotation: {e}"))?;
    let file_inputs = match (&sys.input_approximation, inputs) {
        (_, Some(i)) => Some(i),
        (Some(i), None) => Some(i.parse().map_err(|e: String| anyhow::anyhow!("the system's master annotation: {e}"))?),
        (None, None) => None,
    };
    Ok((name, file_inputs))
}
