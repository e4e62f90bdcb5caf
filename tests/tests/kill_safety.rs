//! Results of the assembled rig with every output (253 channels at 8 kHz) to RPC III: the observer streams, so
//! a 60 s run peaks at the same resident memory as a 5 s one (held in memory, 60 s would need ≈ 1 GB), and a
//! run stopped by SIGTERM after a few seconds leaves a readable file with every step it completed and no
//! extraction folder. The rig is built as `railrig rig` builds it (the FMUs packaged from this tree).
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn railrig() -> PathBuf {
    let exe = std::env::current_exe().expect("test binary path");
    let p = exe.parent().and_then(|d| d.parent()).expect("target/<profile>").join("railrig");
    assert!(p.exists(), "{} missing: run `cargo build -p railrig` (cargo test --workspace builds it)", p.display());
    p
}

/// A scratch folder with its own temp directory (`tmp`, the children's TMPDIR) and the rig's archive.
fn rig(name: &str) -> (PathBuf, PathBuf, PathBuf) {
    let root = railrig_tests::workspace_root();
    let fmus = root.join("target/fmu-test/kill_safety");
    railrig::package::package_selected(&root, &fmus, Some(&["rr_actuator", "rr_bolster", "rr_carbody"]))
        .expect("packaging");
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("railrig-kill-safety-{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    let tmp = dir.join("tmp");
    std::fs::create_dir_all(&tmp).unwrap();
    let ssp = dir.join("rig.ssp");
    let o = Command::new(railrig())
        .args(["rig", "--fmus", fmus.to_str().unwrap(), "--no-drive-inputs", "--out", ssp.to_str().unwrap()])
        .env("TMPDIR", &tmp)
        .output()
        .unwrap();
    assert!(o.status.success(), "railrig rig: {}", String::from_utf8_lossy(&o.stderr));
    (dir, tmp, ssp)
}

fn simulate(ssp: &Path, tmp: &Path, stop: f64, out: &Path) -> Command {
    let mut c = Command::new(railrig());
    c.args(["simulate", ssp.to_str().unwrap(), "--stop", &stop.to_string(), "--out", out.to_str().unwrap(), "--json"])
        .env("TMPDIR", tmp);
    c
}

/// A child process that is killed if the test fails before it ends (a run to 3600 s must not outlive it).
struct Child(Option<std::process::Child>);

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

/// Runs the command to its end; its exit status and peak resident set size [bytes]: the child's VmHWM, read
/// from /proc while it runs (a value of its own image: exec starts a new one, where wait4's ru_maxrss would
/// count the test process's pages the child had between fork and exec).
fn peak_rss(mut cmd: Command) -> (i32, u64) {
    let mut child = Child(Some(cmd.stdout(Stdio::null()).stderr(Stdio::null()).spawn().unwrap()));
    let status = format!("/proc/{}/status", child.0.as_ref().unwrap().id());
    let mut peak = 0u64;
    let code = loop {
        if let Some(kb) = std::fs::read_to_string(&status).ok().and_then(|s| {
            s.lines()
                .find_map(|l| l.strip_prefix("VmHWM:"))
                .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok())
        }) {
            peak = peak.max(kb * 1024);
        }
        if let Some(st) = child.0.as_mut().unwrap().try_wait().unwrap() {
            child.0 = None;
            break st.code().expect("ended by a signal");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    assert!(peak > 0, "no VmHWM read from {status}");
    (code, peak)
}

#[test]
fn peak_memory_of_a_60_s_rig_run_with_every_output_is_that_of_a_5_s_run() {
    let (dir, tmp, ssp) = rig("memory");
    let mut peaks = Vec::new();
    for stop in [5.0, 60.0] {
        let out = dir.join(format!("r{stop}.rsp"));
        let (code, peak) = peak_rss(simulate(&ssp, &tmp, stop, &out));
        assert_eq!(code, 0, "{stop} s run failed");
        let th = signals::rpc3::Rpc3Reader::open(&out).unwrap();
        let (channels, samples) = (th.layout.channels.len(), th.layout.samples);
        eprintln!("{stop} s: {channels} channels × {samples} samples, peak resident {:.1} MB", peak as f64 / 1e6);
        assert!(channels > 200, "every output: {channels}");
        assert_eq!(samples, (stop * 8000.0) as u64 + 1);
        std::fs::remove_file(&out).unwrap();
        peaks.push(peak as f64);
    }
    let ratio = peaks[1] / peaks[0];
    eprintln!("peak resident 60 s / 5 s = {ratio:.3}");
    assert!(ratio <= 1.2, "60 s run peaks at {ratio:.3}× the 5 s run's resident memory");
    assert_eq!(names(&tmp), Vec::<String>::new());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_rig_run_stopped_by_sigterm_keeps_every_complete_step_and_no_temporary_folder() {
    let (dir, tmp, ssp) = rig("sigterm");
    let out = dir.join("r.rsp");
    let mut cmd = simulate(&ssp, &tmp, 3600.0, &out);
    let mut child = Child(Some(cmd.stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap()));
    let pid = child.0.as_ref().unwrap().id() as i32;
    let t0 = Instant::now();
    while !names(&dir).iter().any(|n| n.contains(".railrig-tmp-")) {
        assert!(t0.elapsed() < Duration::from_secs(60), "no results being written after 60 s");
        std::thread::sleep(Duration::from_millis(50));
    }
    std::thread::sleep(Duration::from_secs(3));
    assert!(names(&tmp).iter().any(|n| n.starts_with("railrig-fmu-")), "{:?}", names(&tmp));
    // SAFETY: kill(2) on the child's pid, which stays ours until the child is waited for
    assert_eq!(unsafe { libc::kill(pid, libc::SIGTERM) }, 0);
    let t1 = Instant::now();
    while child.0.as_mut().unwrap().try_wait().unwrap().is_none() {
        assert!(t1.elapsed() < Duration::from_secs(30), "no end within 30 s of SIGTERM");
        std::thread::sleep(Duration::from_millis(50));
    }
    let o = child.0.take().unwrap().wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(143), "{stderr}");
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let steps = j["macro_steps"].as_u64().unwrap();
    let end = j["end_time"].as_f64().unwrap();
    assert!(j["error"].as_str().unwrap().contains("stopped on request"), "{j}");
    assert!(steps >= 100, "{steps} steps before SIGTERM");
    assert_eq!(names(&tmp), Vec::<String>::new(), "temporary folders left behind");
    assert_eq!(names(&dir), vec!["r.rsp", "rig.ssp", "tmp"]);
    let th = signals::TimeHistory::read(&out).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(th.len() as u64, steps + 1, "the start point and every step to t = {end} s");
    assert!(th.channels.len() > 200);
    assert!((th.dt - 1.25e-4).abs() < 1e-12);
    assert!(th.data.iter().all(|c| c.iter().all(|x| x.is_finite())));
    std::fs::remove_dir_all(&dir).unwrap();
}
