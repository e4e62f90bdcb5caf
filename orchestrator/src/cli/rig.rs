//! `railrig rig [--case CASE] --out RIG.ssp`: write the assembled virtual rig (docs/rig.md) as an SSP archive
//! that `railrig simulate RIG.ssp --drive D.drv` runs.
use anyhow::{anyhow, bail, Context, Result};
use cosim::execution::AlgorithmChoice;
use railrig::package;
use railrig::rig::{self, Fmus, LoadCase, RigSettings};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(clap::Args)]
pub(crate) struct Args {
    /// Case file (TOML) with a `[rig]` table (docs/case.md); without it the defaults: 1 mm gap, loaded, 0.125 ms, Gauss-Seidel with linear inputs.
    #[arg(long)]
    pub(crate) case: Option<PathBuf>,
    /// The SSP archive to write.
    #[arg(long, required_unless_present_any = ["modes", "reference"])]
    pub(crate) out: Option<PathBuf>,
    /// Print the rig-supported modes below 60 Hz beside the car body's free-free ones (the rig linearised about
    /// its rest state, docs/rig.md "Rig-supported modes") instead of writing the archive.
    #[arg(long)]
    pub(crate) modes: bool,
    /// Measure the co-simulation error against the reference solution under the identification noise, per
    /// algorithm and step (docs/rig.md "Reference solution"), instead of writing the archive.
    #[arg(long)]
    pub(crate) reference: bool,
    /// Length of the noise record of --reference [s].
    #[arg(long, default_value_t = 1.0, requires = "reference")]
    pub(crate) reference_s: f64,
    /// Folder holding rr_actuator.fmu, rr_bolster.fmu and rr_carbody.fmu (the car body with the case's modal
    /// file), and rr_player.fmu for --drive. Default: $RAILRIG_FMUS; else, inside the RailRig source tree,
    /// packaged from it into target/fmu (empty case: target/fmu/empty); else the folder `fmu` next to the
    /// railrig binary, then `../share/railrig/fmu` from it (docs/rig.md, "Where the FMUs come from").
    #[arg(long)]
    pub(crate) fmus: Option<PathBuf>,
    /// Workspace root for packaging (default: the Cargo workspace containing the current directory).
    #[arg(long)]
    pub(crate) workspace: Option<PathBuf>,
    /// Leave out the drive inputs u1..u7 (commands stay at rest): for masters that cannot read SSP system-level
    /// connectors (libcosim).
    #[arg(long, conflicts_with = "drive")]
    pub(crate) no_drive_inputs: bool,
    /// Play this drive file (RPC III or .csv, channels among u1..u7) into the rig through rr_player, packaged
    /// with the file in its resources: the archive then runs as it stands in any FMI tool, to the drive's end
    /// (docs/rig.md, "Playing a drive").
    #[arg(long, value_name = "FILE")]
    pub(crate) drive: Option<PathBuf>,
    /// Put the TWR controller rr_twr inside the rig (its drives into the actuators, the rig's outputs named by
    /// its target's channels into its responses), so identification and iteration run in any FMI tool
    /// (docs/rig.md, "TWR inside"). The archive stops when the controller's default run has played.
    #[arg(long, conflicts_with_all = ["drive", "no_drive_inputs"])]
    pub(crate) twr: bool,
    /// With --twr: the target (RPC III or .csv, channels named as rig outputs, e.g. car.acc.AZN11, plus the
    /// optional coupler channel FC), packaged into rr_twr's resources in place of its bundled one.
    #[arg(long, value_name = "FILE", requires = "twr")]
    pub(crate) twr_target: Option<PathBuf>,
    /// Print the rest state as JSON (docs/rig.md, "--json").
    #[arg(long)]
    pub(crate) json: bool,
}

/// The FMUs of the rig proper, and what else a run needs.
const RIG_FMUS: [&str; 3] = ["rr_actuator", "rr_bolster", "rr_carbody"];

/// Packages the three FMUs; the empty case builds the empty car's modal file and a car body FMU around it.
pub(crate) fn package_fmus(root: &Path, load: LoadCase) -> Result<Fmus> {
    package_fmus_with(root, load, &[]).map(|(f, _)| f)
}

/// As [`package_fmus`], with `extra` FMU crates packaged alongside; returns the folder too.
fn package_fmus_with(root: &Path, load: LoadCase, extra: &[&str]) -> Result<(Fmus, PathBuf)> {
    let dir = root.join("target/fmu");
    let names: Vec<&str> = RIG_FMUS.iter().chain(extra).copied().collect();
    package::package_selected(root, &dir, Some(&names))?;
    let mut f = Fmus::in_dir(&dir);
    if load == LoadCase::Empty {
        let empty = dir.join("empty");
        let modal = empty_modal(&empty)?;
        f.carbody = package::package_carbody_with_modal(root, &empty, &modal)?.path;
    }
    Ok((f, dir))
}

/// The empty car's modal file in `dir`, built there when missing.
fn empty_modal(dir: &Path) -> Result<PathBuf> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let modal = dir.join("c70e_empty.json");
    if !modal.is_file() {
        eprintln!("building the empty car's modal file ...");
        let b = carbody::build_modal(&carbody::BuildOptions::for_case(carbody::Case::Empty), &mut |_: &str| {})
            .context("building the empty modal model")?;
        b.file.write(&modal).with_context(|| format!("writing {}", modal.display()))?;
    }
    Ok(modal)
}

/// The installed locations searched when neither --fmus nor a source tree gives the FMUs: `fmu` next to the
/// binary, then `../share/railrig/fmu` from the binary's folder.
pub(crate) fn installed_fmu_dirs() -> Vec<PathBuf> {
    let Some(bin) = std::env::current_exe().ok().and_then(|e| e.parent().map(Path::to_path_buf)) else {
        return Vec::new();
    };
    vec![bin.join("fmu"), bin.join("../share/railrig/fmu")]
}

/// The RailRig source tree `start` is in, if any (a Cargo workspace with the FMU crates).
fn source_tree(start: &Path) -> Option<PathBuf> {
    package::find_workspace_root(start).filter(|r| r.join("fmus/actuator").is_dir() && r.join("orchestrator").is_dir())
}

/// Finds the rig's FMUs (and `extra` ones, e.g. rr_player) as documented on `--fmus`, with their folder and
/// whether it is an installed location; an error names every missing file and where it was looked for.
fn locate_fmus(
    flag: Option<&Path>,
    workspace: Option<&Path>,
    load: LoadCase,
    extra: &[&str],
) -> Result<(Fmus, PathBuf, bool)> {
    let named = flag.map(Path::to_path_buf).or_else(|| std::env::var_os("RAILRIG_FMUS").map(PathBuf::from));
    let (dir, installed) = match (named, workspace) {
        (Some(d), _) => (d, false),
        (None, Some(w)) => return package_fmus_with(w, load, extra).map(|(f, d)| (f, d, false)),
        (None, None) => {
            let cwd = std::env::current_dir()?;
            if let Some(root) = source_tree(&cwd) {
                return package_fmus_with(&root, load, extra).map(|(f, d)| (f, d, false));
            }
            let tried = installed_fmu_dirs();
            match tried.iter().find(|d| d.join("rr_actuator.fmu").is_file()) {
                Some(d) => (d.clone(), true),
                None => bail!(
                    "no FMUs for the rig: not inside the RailRig source tree ({}), and no rr_actuator.fmu in {}; \
                     pass --fmus DIR (a folder `railrig package --out DIR` wrote) or install the FMUs there",
                    cwd.display(),
                    tried.iter().map(|d| d.display().to_string()).collect::<Vec<_>>().join(" or ")
                ),
            }
        }
    };
    let missing: Vec<String> = RIG_FMUS
        .iter()
        .chain(extra)
        .map(|n| dir.join(format!("{n}.fmu")))
        .filter(|p| !p.is_file())
        .map(|p| p.display().to_string())
        .collect();
    if !missing.is_empty() {
        bail!(
            "missing FMU{}: {} (`railrig package --out {}` writes them from the source tree)",
            if missing.len() > 1 { "s" } else { "" },
            missing.join(", "),
            dir.display()
        );
    }
    Ok((Fmus::in_dir(&dir), dir, installed))
}

/// A temporary folder removed on drop (the FMUs packaged for one archive: the SSP carries copies).
struct Scratch(PathBuf);

impl Scratch {
    fn new(what: &str) -> Result<Scratch> {
        static SEQ: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
        let n = SEQ.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let d = std::env::temp_dir().join(format!("railrig-{what}-{}-{n}", std::process::id()));
        std::fs::create_dir_all(&d).with_context(|| format!("creating {}", d.display()))?;
        Ok(Scratch(d))
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// rr_player packaged with `drive` as its `resources/drive.<ext>` (the FMU's shipped drive left out), into
/// `out`; the drive read and checked against the rig's inputs first, so a bad file fails here, named.
fn player_with_drive(player: &Path, drive: &Path, out: &Path) -> Result<(PathBuf, rig::Drive)> {
    let th = signals::TimeHistory::read(drive).with_context(|| format!("drive file {}", drive.display()))?;
    let d = rig::Drive::of(&th, &drive.display().to_string())?;
    let ext = drive.extension().map(|e| e.to_string_lossy().to_ascii_lowercase()).unwrap_or_default();
    let name = match ext.as_str() {
        "csv" => "drive.csv",
        "rsp" => "drive.rsp",
        "tim" => "drive.tim",
        _ => "drive.drv",
    };
    let bytes = std::fs::read(drive).with_context(|| format!("reading {}", drive.display()))?;
    let keep = |r: &str| !r.starts_with("drive.");
    let p = package::repackage_with_resources(player, &keep, &[(name.to_string(), bytes)], out)
        .with_context(|| format!("packaging rr_player with {}", drive.display()))?;
    Ok((p.path, d))
}

/// A file of an FMU archive.
fn fmu_entry(fmu: &Path, name: &str) -> Result<Vec<u8>> {
    let f = std::fs::File::open(fmu).with_context(|| format!("opening {}", fmu.display()))?;
    let mut z = zip::ZipArchive::new(f).with_context(|| format!("{}: not an FMU (zip) archive", fmu.display()))?;
    let mut e = z.by_name(name).map_err(|_| anyhow!("{}: no {name}", fmu.display()))?;
    let mut b = Vec::new();
    std::io::Read::read_to_end(&mut e, &mut b).with_context(|| format!("{}: reading {name}", fmu.display()))?;
    Ok(b)
}

/// rr_twr for the rig: as packaged (its bundled target), or repackaged with `target` as its resources'
/// target; the target's responses checked against the rig, and the length of the controller's default run
/// (noise, settle, then every pass of the target with its settle) from its declared start values.
fn twr_fmu(fmu: &Path, target: Option<&Path>, r: &rig::Rig, out: &Path) -> Result<(PathBuf, rig::TwrTarget, f64)> {
    let md = modeldesc::ModelDescription::parse_bytes(&fmu_entry(fmu, "modelDescription.xml")?)
        .map_err(|e| anyhow!("{}: modelDescription.xml: {e}", fmu.display()))?;
    let start = |name: &str| -> Result<String> {
        md.model_variables
            .iter()
            .find(|v| v.name == name)
            .and_then(|v| match &v.value {
                modeldesc::VariableValue::Real(r) => r.start.map(|x| x.to_string()),
                modeldesc::VariableValue::Integer(i) => i.start.map(|x| x.to_string()),
                modeldesc::VariableValue::String(s) => s.start.clone(),
                _ => None,
            })
            .ok_or_else(|| anyhow!("{}: no start value of '{name}' (not rr_twr?)", fmu.display()))
    };
    let num = |name: &str| -> Result<f64> {
        start(name)?.parse().map_err(|_| anyhow!("{}: '{name}' has no numeric start value", fmu.display()))
    };
    let (fmu, file) = match target {
        Some(t) => {
            let ext = t.extension().map(|e| e.to_string_lossy().to_ascii_lowercase()).unwrap_or_default();
            let name = format!("target.{}", if ext.is_empty() { "csv".into() } else { ext });
            let bytes = std::fs::read(t).with_context(|| format!("reading {}", t.display()))?;
            // the default `target` parameter names resources/target.csv: another extension replaces the default
            if name != "target.csv" {
                bail!(
                    "--twr-target {}: give the target as .csv (rr_twr's default target is resources/target.csv)",
                    t.display()
                );
            }
            let keep = |r: &str| r != "target.csv";
            let p = package::repackage_with_resources(fmu, &keep, &[(name, bytes)], out)
                .with_context(|| format!("packaging rr_twr with {}", t.display()))?;
            (p.path, t.to_path_buf())
        }
        None => (fmu.to_path_buf(), PathBuf::from(format!("{}:resources/{}", fmu.display(), start("target")?))),
    };
    let target_file = start("target")?;
    let th = {
        let stage = out.join("target");
        std::fs::create_dir_all(&stage).with_context(|| format!("creating {}", stage.display()))?;
        let p = stage.join(&target_file);
        std::fs::write(&p, fmu_entry(&fmu, &format!("resources/{target_file}"))?)?;
        signals::TimeHistory::read(&p).with_context(|| format!("TWR target {}", file.display()))?
    };
    let t = rig::TwrTarget::of(&th, &start("coupler_channel")?, &r.system, &file.display().to_string())?;
    let passes = num("iter.passes")?;
    let duration = num("noise.duration")? + num("settle")? + passes * (t.length + num("settle")?);
    Ok((fmu, t, duration))
}

fn algorithm_flag(a: AlgorithmChoice) -> String {
    match a {
        AlgorithmChoice::Variable(_) => "--algorithm variable".into(),
        fixed => format!("--algorithm {} --inputs {}", fixed.name().as_str(), fixed.inputs().as_str()),
    }
}

pub(crate) fn run(a: Args) -> Result<ExitCode> {
    let settings: RigSettings = match &a.case {
        Some(p) => {
            let c = railrig::case::CaseFile::read(p).map_err(|e| anyhow!(e))?;
            c.rig.unwrap_or_default().settings().map_err(|e| anyhow!("case file {}: {e}", p.display()))?
        }
        None => RigSettings::default(),
    };
    let extra: &[&str] = match (&a.drive, a.twr) {
        (Some(_), _) => &["rr_player"],
        (None, true) => &["rr_twr"],
        (None, false) => &[],
    };
    let (mut fmus, dir, installed) = locate_fmus(a.fmus.as_deref(), a.workspace.as_deref(), settings.load, extra)?;
    let scratch = Scratch::new("rig")?;
    if settings.load == LoadCase::Empty && installed {
        // installed FMUs carry the loaded car: the empty one is the same binary around the empty modal file
        let modal = empty_modal(&scratch.0.join("modal"))?;
        let bytes = std::fs::read(&modal).with_context(|| format!("reading {}", modal.display()))?;
        let keep = |r: &str| r != "modal.json";
        let empty = scratch.0.join("empty");
        fmus.carbody =
            package::repackage_with_resources(&fmus.carbody, &keep, &[("modal.json".into(), bytes)], &empty)?.path;
    }
    let fmus = rig::with_body_factors(&fmus, &settings, &scratch.0.join("body"))?;
    let quiet = a.json;
    let r = rig::build(&fmus, &settings, &mut |m| {
        if !quiet {
            eprintln!("{m}");
        }
    })?;
    if a.reference {
        return super::rig_reference::run(&r, a.reference_s, a.json);
    }
    if a.modes {
        return print_modes(&fmus, &r, a.json);
    }
    let out = a.out.as_ref().ok_or_else(|| anyhow!("--out is required"))?;
    let system = match &a.drive {
        Some(d) => {
            let (player, drive) = player_with_drive(&dir.join("rr_player.fmu"), d, &scratch.0)?;
            r.with_player(&player, &drive)
        }
        None if a.twr => {
            let (twr, target, duration) = twr_fmu(&dir.join("rr_twr.fmu"), a.twr_target.as_deref(), &r, &scratch.0)?;
            r.with_twr(&twr, &target, duration)
        }
        None if a.no_drive_inputs => r.without_drive_inputs(),
        None => r.system.clone(),
    };
    cosim::ssp::write_ssp(&system, out).with_context(|| format!("writing {}", out.display()))?;
    // the player and TWR rigs play their own drive and carry their algorithm, step and stop time
    let run_line = if a.drive.is_some() || a.twr {
        format!("railrig simulate {}", out.display())
    } else {
        format!("railrig simulate {} {} --drive DRIVE", out.display(), algorithm_flag(settings.algorithm))
    };
    if a.json {
        let v = serde_json::json!({
            "out": out.display().to_string(),
            "gap_m": settings.gap,
            "load": settings.load.name(),
            "step_s": settings.step,
            "simulate": run_line,
            "drives": rig::DRIVES.iter().map(|(u, c)| serde_json::json!({"input": u, "actuator": c})).collect::<Vec<_>>(),
            "rest": r.rest,
        });
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        let s = &r.rest;
        eprintln!(
            "rig: {} components, {} connections; car body {:.1} kg, loads A/B {:.1} / {:.1} N, bolster heights {:.4e} / {:.4e} m, contact residual {:.1e} / {:.1e}",
            r.system.components.len(),
            r.system.connections.len(),
            s.mass,
            s.load[0],
            s.load[1],
            s.bolster_z[0],
            s.bolster_z[1],
            s.residual[0],
            s.residual[1]
        );
        println!("{}", out.display());
        let channels = if a.drive.is_some() || a.twr { "" } else { " (channels u1..u7, docs/rig.md)" };
        eprintln!("run it: {run_line}{channels}");
    }
    Ok(ExitCode::SUCCESS)
}

fn print_modes(fmus: &Fmus, r: &rig::Rig, json: bool) -> Result<ExitCode> {
    let m = rig::rig_modes(fmus, r, 60.0)?;
    if json {
        println!("{}", serde_json::to_string_pretty(&m)?);
        return Ok(ExitCode::SUCCESS);
    }
    println!(
        "rig-supported modes (linearised about rest, {} states, rest acceleration {:.1e}):",
        m.n_states, m.rest_acceleration
    );
    println!(
        "{:>8} {:>7} {:>22} {:>9}  shape at {}",
        "f [Hz]",
        "zeta",
        "free-free (share)",
        "bolsters",
        m.points.join(" ")
    );
    for md in &m.modes {
        let ff = match md.body_mode {
            Some(i) => format!("{i} {:.2} Hz ({:.0} %)", r_freq(&m, i), 100.0 * md.body_share),
            None => "-".into(),
        };
        let sh: Vec<String> = md.shape.iter().map(|x| format!("{x:+.2}")).collect();
        println!(
            "{:8.3} {:7.4} {:>22} {:8.0} %  {}",
            md.frequency_hz,
            md.damping,
            ff,
            100.0 * md.bolster_share,
            sh.join(" ")
        );
    }
    println!("free-free modes of the car body:");
    for f in &m.free_free {
        let sh: Vec<String> = f.shape.iter().map(|x| format!("{x:+.2}")).collect();
        println!("{:4} {:8.3} Hz {:7}  {}", f.index, f.frequency_hz, if f.rigid { "rigid" } else { "" }, sh.join(" "));
    }
    Ok(ExitCode::SUCCESS)
}

fn r_freq(m: &rig::RigModes, i: usize) -> f64 {
    m.free_free.iter().find(|f| f.index == i).map_or(f64::NAN, |f| f.frequency_hz)
}
