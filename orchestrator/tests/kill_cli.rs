//! `railrig simulate` stopped by SIGTERM mid-run: the results file (CSV and RPC III) is there and readable with
//! every step up to where the run stopped, equal to an uninterrupted run's over the same steps; the command
//! says where it stopped and ends with 128 + 15; no extraction folder or unfinished output file stays behind,
//! and the folders a killed process left behind (its pid gone) are removed when the next run starts.
#[path = "../master/tests/support/mod.rs"]
mod support;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use support::{scratch, test_fmus, two_mass};

const STEP: f64 = 1e-4;
/// Recorded: the two bodies' displacements and the coupling force.
const VARS: [&str; 3] = ["mass.x", "spring.x", "spring.F"];

fn railrig(tmp: &Path) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_railrig"));
    // the child's extraction folders go here, so the test sees exactly what it leaves
    c.env("TMPDIR", tmp);
    c
}

fn simulate_args(ssp: &Path, stop: f64, out: &Path) -> Vec<String> {
    let mut a: Vec<String> = vec![
        "simulate".into(),
        ssp.display().to_string(),
        "--stop".into(),
        stop.to_string(),
        "--step".into(),
        STEP.to_string(),
        "--out".into(),
        out.display().to_string(),
        "--json".into(),
    ];
    for v in VARS {
        a.push("--var".into());
        a.push(v.into());
    }
    a
}

/// A child process that is killed if the test fails before it ends (a run to 1e6 s must not outlive it).
struct Child(Option<std::process::Child>);

impl Child {
    fn spawn(mut cmd: Command) -> Child {
        Child(Some(cmd.spawn().unwrap()))
    }
    fn id(&self) -> i32 {
        self.0.as_ref().unwrap().id() as i32
    }
    fn terminate(&self) {
        // SAFETY: kill(2) on the child's pid, which stays ours until the child is waited for
        assert_eq!(unsafe { libc::kill(self.id(), libc::SIGTERM) }, 0);
    }
    /// Waits at most `limit` for the child to end; its output.
    fn output(mut self, limit: Duration) -> std::process::Output {
        let ended = wait_for(limit, || self.0.as_mut().unwrap().try_wait().unwrap().is_some());
        assert!(ended, "the run did not end within {limit:?}");
        self.0.take().unwrap().wait_with_output().unwrap()
    }
}

impl Drop for Child {
    fn drop(&mut self) {
        if let Some(c) = &mut self.0 {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> =
        std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    v.sort();
    v
}

/// Waits until `pred` holds (polling), at most `limit`.
fn wait_for(limit: Duration, mut pred: impl FnMut() -> bool) -> bool {
    let t0 = Instant::now();
    while t0.elapsed() < limit {
        if pred() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    false
}

fn two_mass_ssp(dir: &Path) -> PathBuf {
    let (sys, _) = two_mass(test_fmus(), 1e4, 0.05, 0.01);
    let path = dir.join("two_mass.ssp");
    cosim::ssp::write_ssp(&sys, &path).unwrap();
    path
}

fn killed_run_keeps_every_step(ext: &str) {
    let d = scratch(&format!("kill-{ext}"));
    let tmp = d.join("tmp");
    std::fs::create_dir_all(&tmp).unwrap();
    // leftovers of a killed process: pid 0 never names a user process
    const STALE: [&str; 2] = ["railrig-fmu-0-0-1a", "railrig-ssp-0-1-2b"];
    for stale in STALE {
        std::fs::create_dir_all(tmp.join(stale).join("binaries")).unwrap();
    }
    let ssp = two_mass_ssp(&d);
    let out = d.join(format!("r.{ext}"));
    let mut cmd = railrig(&tmp);
    cmd.args(simulate_args(&ssp, 1e6, &out)).stdout(Stdio::piped()).stderr(Stdio::piped());
    let child = Child::spawn(cmd);
    // running: the results stream into a temporary file next to the destination
    let started = wait_for(Duration::from_secs(60), || names(&d).iter().any(|n| n.contains(".railrig-tmp-")));
    assert!(started, "no results being written after 60 s: {:?}", names(&d));
    std::thread::sleep(Duration::from_secs(2));
    let during = names(&tmp);
    assert!(during.iter().any(|n| n.starts_with("railrig-ssp-")), "{during:?}");
    assert!(during.iter().any(|n| n.starts_with("railrig-fmu-")), "{during:?}");
    // whole names: a live run's random suffix may contain any short pattern
    assert!(!during.iter().any(|n| STALE.contains(&n.as_str())), "stale folders stay: {during:?}");
    child.terminate();
    let o = child.output(Duration::from_secs(30));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(128 + 15), "{stderr}");
    assert!(stderr.contains("SIGTERM"), "{stderr}");
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(j["status"], "error");
    let end = j["end_time"].as_f64().unwrap();
    let steps = j["macro_steps"].as_u64().unwrap();
    assert!(j["error"].as_str().unwrap().contains(&format!("stopped on request at t = {end} s")), "{j}");
    assert!(steps > 1000, "only {steps} steps before SIGTERM");
    assert!((end - steps as f64 * STEP).abs() < 1e-6 * end, "{end} s after {steps} steps");

    assert_eq!(names(&tmp), Vec::<String>::new(), "temporary folders left behind");
    assert_eq!(names(&d), vec!["r.".to_string() + ext, "tmp".into(), "two_mass.ssp".into()]);
    let th = signals::TimeHistory::read(&out).unwrap_or_else(|e| panic!("{e}"));
    let channels: Vec<&str> = th.channels.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(channels, VARS);
    assert_eq!(th.len() as u64, steps + 1, "the start point and every step");
    assert!((th.dt - STEP).abs() < 1e-12);

    // the same steps run to their end: equal sample for sample (the first 2 s of them, to keep it short)
    let prefix = (2.0f64).min(end);
    let reference = d.join(format!("ref.{ext}"));
    let o = railrig(&tmp).args(simulate_args(&ssp, prefix, &reference)).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r = signals::TimeHistory::read(&reference).unwrap();
    let n = r.len();
    assert_eq!(n as f64, (prefix / STEP).round() + 1.0);
    for c in 0..VARS.len() {
        assert_eq!(&th.data[c][..n], &r.data[c][..], "{}", VARS[c]);
    }
    assert_eq!(names(&tmp), Vec::<String>::new());
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn sigterm_leaves_a_readable_csv_with_every_step_and_no_temporary_folder() {
    killed_run_keeps_every_step("csv");
}

#[test]
fn sigterm_leaves_a_readable_rpc3_with_every_step_and_no_temporary_folder() {
    killed_run_keeps_every_step("rsp");
}

/// Before any run has started (the FMUs are being loaded) or at a second signal, nothing answers a request:
/// the process ends at once, with the same exit status and without its temporary folders.
#[test]
fn a_second_sigterm_ends_the_process_at_once_without_temporary_folders() {
    let d = scratch("kill-twice");
    let tmp = d.join("tmp");
    std::fs::create_dir_all(&tmp).unwrap();
    let ssp = two_mass_ssp(&d);
    let out = d.join("r.rsp");
    let mut cmd = railrig(&tmp);
    cmd.args(simulate_args(&ssp, 1e6, &out)).stdout(Stdio::null()).stderr(Stdio::piped());
    let child = Child::spawn(cmd);
    let started = wait_for(Duration::from_secs(60), || names(&d).iter().any(|n| n.contains(".railrig-tmp-")));
    assert!(started, "no results being written after 60 s");
    // the first asks the run to stop; the second, sent before the run could answer, ends it at once
    child.terminate();
    child.terminate();
    let o = child.output(Duration::from_secs(30));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(128 + 15), "{stderr}");
    assert_eq!(names(&tmp), Vec::<String>::new(), "temporary folders left behind: {stderr}");
    // either the run answered the first signal (a complete file) or the process ended at once (no file at
    // all): never a half-written one
    let left: Vec<String> = names(&d).into_iter().filter(|n| n.contains("railrig-tmp")).collect();
    assert!(left.is_empty(), "{left:?}");
    if out.exists() {
        signals::TimeHistory::read(&out).unwrap_or_else(|e| panic!("{e}"));
    }
    std::fs::remove_dir_all(&d).unwrap();
}
