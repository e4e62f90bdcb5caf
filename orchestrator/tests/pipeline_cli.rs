//! `railrig pipeline` end to end on a tiny case (20 s of line data, 40 s of noise, 2 passes on the virtual
//! rig): its summary agrees with the single commands run by hand on the same files; a run stopped after a
//! stage, then killed mid-iteration and resumed ends with the same summary as an uninterrupted one without
//! recomputing the finished stages and passes; a changed case table redoes exactly the stages that read it;
//! a bad case key is named with the file.
mod cli;

use cli::{dir, json, railrig};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap().to_path_buf()
}

/// The rig's three FMUs, packaged once for this test binary.
fn fmus() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let d = root().join("target/pipeline-test-fmus");
        railrig::package::package_selected(&root(), &d, Some(&["rr_actuator", "rr_bolster", "rr_carbody"]))
            .expect("packaging the rig's FMUs");
        d
    })
}

const TINY: &str = r#"
[pipeline]
hours = 0.0055556
passes = 2
goal_passes = 2
probe_s = 20.0
band_edges = [2.0, 10.0]   # the resumed iteration rebuilds its band gains from the history

[defaults]
sn = "en1993:71"

[noise]
duration_s = 40.0
seed = 3

[fatigue]
distance_channel = "distance"
target_km = 1.0e6
"#;

fn write_case(d: &Path, name: &str, text: &str) -> PathBuf {
    let p = d.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn pipeline(case: &Path, out: &Path, extra: &[&str]) -> Value {
    let mut args = vec!["pipeline", case.to_str().unwrap(), "--out", out.to_str().unwrap()];
    args.extend(["--fmus", fmus().to_str().unwrap(), "--json"]);
    args.extend(extra);
    json(&args)
}

fn mtime(p: &Path) -> std::time::SystemTime {
    std::fs::metadata(p).and_then(|m| m.modified()).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// The summary without what differs between runs of the same case (wall times, the run's stage log, paths).
fn stable(mut s: Value) -> Value {
    for k in ["wall_s", "stages", "run", "dir", "case"] {
        s.as_object_mut().unwrap().remove(k);
    }
    s
}

fn actions(out: &Path, run: u64) -> Vec<(String, String)> {
    let st: Value = serde_json::from_str(&std::fs::read_to_string(out.join("state.json")).unwrap()).unwrap();
    st["log"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|e| e["run"].as_u64() == Some(run))
        .map(|e| (e["stage"].as_str().unwrap().to_string(), e["action"].as_str().unwrap().to_string()))
        .collect()
}

#[test]
fn end_to_end_agrees_with_the_commands_and_resumes() {
    let d = dir("pipeline", "e2e");
    let case = write_case(&d, "tiny.toml", TINY);
    let a = d.join("a");
    let _ = std::fs::remove_dir_all(&a);
    let s = pipeline(&case, &a, &[]);
    for f in [
        "line.rsp",
        "target.rsp",
        "probe.drv",
        "frf_probe.frf",
        "noise.drv",
        "frf.frf",
        "drive.drv",
        "response.rsp",
        "summary.json",
        "report.html",
    ] {
        assert!(a.join(f).is_file(), "{f} missing");
    }
    let passes = s["iteration"]["passes"].as_array().unwrap();
    assert!(!passes.is_empty() && passes.len() <= 2, "{} passes", passes.len());
    for p in passes {
        assert!(a.join(format!("iterate/pass-{:03}/drive.csv", p["pass"].as_u64().unwrap())).is_file());
        assert!(a.join(format!("iterate/pass-{:03}/response.csv", p["pass"].as_u64().unwrap())).is_file());
    }

    // the verdict is the passes' figures against the goals, whatever they are
    let conv = &s["convergence"];
    let (tg, vg) = (conv["target_goal"].as_f64().unwrap(), conv["validation_goal"].as_f64().unwrap());
    let met = passes.iter().any(|p| {
        p["pass"].as_u64().unwrap() <= 2
            && p["channels"].as_array().is_some_and(|c| {
                c.iter().all(|c| {
                    let e = c["rms_error"].as_f64().unwrap_or(f64::INFINITY);
                    e < if c["role"] == "target" { tg } else { vg }
                })
            })
    });
    assert_eq!(conv["met"].as_bool().unwrap(), met, "{conv}");
    assert!(conv["statement"].as_str().unwrap().contains(if met { "met at pass" } else { "NOT met" }), "{conv}");
    let html = std::fs::read_to_string(a.join("report.html")).unwrap();
    assert!(html.contains(conv["statement"].as_str().unwrap().split(':').next().unwrap()));
    assert!(html.matches("<svg").count() >= 4 + 2 * 10, "plots: {}", html.matches("<svg").count());

    // compression: what `railrig compress` says on the same record with the same case
    let c = json(&["compress", a.join("line.rsp").to_str().unwrap(), "--case", case.to_str().unwrap(), "--json"]);
    assert_eq!(c["ratio"], s["compression"]["ratio"]);
    assert_eq!(c["samples_after"], s["compression"]["samples_after"]);
    assert_eq!(c["channels"], s["compression"]["channels"]);
    // fatigue: what `railrig fatigue` says on the pipeline's response, line record and target
    let f = json(&[
        "fatigue",
        a.join("response.rsp").to_str().unwrap(),
        a.join("line.rsp").to_str().unwrap(),
        "--target",
        a.join("target.rsp").to_str().unwrap(),
        "--case",
        case.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(f["points"], s["fatigue"]["points"]);
    assert_eq!(f["min_equivalent_km"], s["fatigue"]["min_equivalent_km"]);
    assert!(f["points"]
        .as_array()
        .unwrap()
        .iter()
        .any(|p| p["kind"] == "miner" && p["test_damage"].as_f64().unwrap() > 0.0));
    // the history's best response is the file the evaluation read
    let best = s["iteration"]["best_pass"].as_u64().unwrap();
    let r = signals::TimeHistory::read(&a.join("response.rsp")).unwrap();
    let h = signals::TimeHistory::read(&a.join(format!("iterate/pass-{best:03}/response.csv"))).unwrap();
    assert_eq!((r.len(), r.channels.len()), (h.len(), h.channels.len()));
    for (x, y) in r.data.iter().zip(&h.data) {
        let scale = y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(
            x.iter().zip(y).all(|(a, b)| (a - b).abs() <= 1e-6 * scale),
            "response.rsp is not pass {best}'s response"
        );
    }

    // stopped after compress, then killed mid-iteration, then resumed: the finished stages and passes are
    // kept, the result is the uninterrupted one
    let b = d.join("b");
    let _ = std::fs::remove_dir_all(&b);
    let stopped = pipeline(&case, &b, &["--stop-after", "compress"]);
    assert_eq!(stopped["stopped"], true);
    assert!(!b.join("summary.json").exists() && !b.join("frf.frf").exists());
    assert_eq!(actions(&b, 1), [("line".to_string(), "ran".to_string()), ("compress".into(), "ran".into())]);
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_railrig"))
        .args(["pipeline", case.to_str().unwrap(), "--out", b.to_str().unwrap(), "--fmus", fmus().to_str().unwrap()])
        .args(["--json"])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let manifest = b.join("iterate/manifest.json");
    let t0 = std::time::Instant::now();
    let passes_done = || -> usize {
        std::fs::read_to_string(&manifest)
            .ok()
            .and_then(|t| serde_json::from_str::<Value>(&t).ok())
            .and_then(|m| m["passes"].as_array().map(Vec::len))
            .unwrap_or(0)
    };
    while passes_done() < 1 {
        assert!(t0.elapsed().as_secs() < 150, "no pass recorded in 150 s");
        assert!(child.try_wait().unwrap().is_none(), "the pipeline ended before it could be killed");
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let recorded = passes_done();
    assert!(!b.join("summary.json").exists(), "killed after the end");
    let kept: Vec<(PathBuf, std::time::SystemTime)> =
        ["line.rsp", "target.rsp", "frf.frf", "iterate/pass-001/drive.csv", "iterate/pass-001/response.csv"]
            .iter()
            .map(|f| (b.join(f), mtime(&b.join(f))))
            .collect();
    let resumed = pipeline(&case, &b, &[]);
    assert_eq!(
        actions(&b, 3).iter().map(|(s, a)| format!("{s}:{a}")).collect::<Vec<_>>(),
        ["line:kept", "compress:kept", "identify:kept", "iterate:ran", "fatigue:ran", "report:ran"]
    );
    for (p, t) in &kept {
        assert_eq!(mtime(p), *t, "{} was rewritten ({recorded} passes recorded before the kill)", p.display());
    }
    assert_eq!(stable(resumed.clone()), stable(s.clone()), "resumed run differs from the uninterrupted one");

    // a changed [fatigue] table redoes only the fatigue evaluation (and the report)
    let case2 = write_case(&d, "tiny2.toml", &TINY.replace("target_km = 1.0e6", "target_km = 2.0e6"));
    let iter_mtime = mtime(&b.join("response.rsp"));
    let again = pipeline(&case2, &b, &[]);
    let acts = actions(&b, 4);
    assert_eq!(
        acts.iter().map(|(s, a)| format!("{s}:{a}")).collect::<Vec<_>>(),
        ["line:kept", "compress:kept", "identify:kept", "iterate:kept", "fatigue:ran", "report:ran"]
    );
    assert_eq!(mtime(&b.join("response.rsp")), iter_mtime);
    assert_eq!(again["fatigue"]["target_km"].as_f64(), Some(2.0e6));
    assert_eq!(again["iteration"], s["iteration"]);

    // changed band edges redo the iteration (its history records them) and what follows it
    let case3 = write_case(&d, "tiny3.toml", &TINY.replace("band_edges = [2.0, 10.0]", "band_edges = [3.0]"));
    pipeline(&case3, &b, &[]);
    let acts = actions(&b, 5);
    assert_eq!(
        acts.iter().map(|(s, a)| format!("{s}:{a}")).collect::<Vec<_>>(),
        ["line:kept", "compress:kept", "identify:kept", "iterate:ran", "fatigue:ran", "report:ran"]
    );
    let m: Value = serde_json::from_str(&std::fs::read_to_string(b.join("iterate/manifest.json")).unwrap()).unwrap();
    assert_eq!(m["band_gains"]["edges_hz"], serde_json::json!([3.0]));
}

#[test]
fn bad_case_keys_are_named_with_the_file() {
    let d = dir("pipeline", "bad");
    let out = d.join("out");
    for (text, key) in [
        ("[pipeline]\npases = 3\n", "pases"),
        ("[pipeline]\nhours = \"long\"\n", "hours"),
        ("[pipeline]\npasses = 0\n", "passes"),
        ("[pipelin]\n", "[pipelin]"),
        ("[noise]\nduraton_s = 3\n", "duraton_s"),
        ("[pipeline]\nvalidation = [\"FC\"]\n", "FC"),
    ] {
        let case = write_case(&d, "bad.toml", text);
        let (ok, _, err) =
            railrig(&["pipeline", case.to_str().unwrap(), "--out", out.to_str().unwrap(), "--fmus", "/nonexistent"]);
        assert!(!ok, "{text}: accepted");
        assert!(err.contains("bad.toml") && err.contains(key), "{text}: {err}");
    }
}

#[test]
fn a_users_csv_record_is_copied_checked_and_keyed_by_its_contents() {
    let d = dir("pipeline", "csv");
    let rec = d.join("user.csv");
    let (ok, _, err) = railrig(&["line", "--hours", "0.003", "--out", rec.to_str().unwrap(), "--json"]);
    assert!(ok, "{err}");
    let case = write_case(&d, "user.toml", &TINY.replace("hours = 0.0055556", "line = \"user.csv\""));
    let out = d.join("out");
    let _ = std::fs::remove_dir_all(&out);
    let s = pipeline(&case, &out, &["--stop-after", "compress"]);
    assert_eq!(s["stopped"], true);
    assert_eq!(std::fs::read(out.join("line.csv")).unwrap(), std::fs::read(&rec).unwrap());
    let rec_json: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("stages/compress.json")).unwrap()).unwrap();
    let c = json(&["compress", rec.to_str().unwrap(), "--case", case.to_str().unwrap(), "--json"]);
    assert_eq!(c["ratio"], rec_json["ratio"]);
    assert_eq!(c["channels"], rec_json["channels"]);
    // same contents: kept; changed contents (one sample): both stages redone
    pipeline(&case, &out, &["--stop-after", "compress"]);
    assert_eq!(actions(&out, 2), [("line".to_string(), "kept".to_string()), ("compress".into(), "kept".into())]);
    let text = std::fs::read_to_string(&rec).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let k = lines.len() / 2;
    let mut cells: Vec<String> = lines[k].split(',').map(String::from).collect();
    cells[7] = format!("{}", cells[7].parse::<f64>().unwrap() + 0.5);
    lines[k] = cells.join(",");
    std::fs::write(&rec, lines.join("\n") + "\n").unwrap();
    pipeline(&case, &out, &["--stop-after", "compress"]);
    assert_eq!(actions(&out, 3), [("line".to_string(), "ran".to_string()), ("compress".into(), "ran".into())]);
    // a row the reader refuses is named with the user's file
    let mut cells: Vec<String> = lines[k + 1].split(',').map(String::from).collect();
    cells[3] = "abc".into();
    lines[k + 1] = cells.join(",");
    std::fs::write(&rec, lines.join("\n") + "\n").unwrap();
    let (ok, _, err) = railrig(&[
        "pipeline",
        case.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--fmus",
        fmus().to_str().unwrap(),
        "--stop-after",
        "compress",
    ]);
    assert!(!ok && err.contains("user.csv"), "{err}");
}
