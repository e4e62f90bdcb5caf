//! rr_player packaged and judged by fmpy: `validate_fmu` finds no problems, and `simulate_fmu` plays the
//! packaged drive, and a user's file named by the `file` parameter (scaled, repeated), matching the files'
//! values at every sample instant and the linear interpolation between them.
use signals::TimeHistory;
use std::process::Command;

const CHANNELS: [&str; 7] = ["u1", "u2", "u3", "u4", "u5", "u6", "u7"];

fn fmpy(fmu: &std::path::Path, params: serde_json::Value, step: f64, stop: f64) -> serde_json::Value {
    let tmp = tempfile::tempdir().unwrap();
    let pjson = tmp.path().join("params.json");
    std::fs::write(&pjson, params.to_string()).unwrap();
    let root = railrig_tests::workspace_root();
    let o = Command::new(railrig_tests::require_python())
        .arg(root.join("tests/python/player_fmpy.py"))
        .arg(fmu)
        .arg(&pjson)
        .arg(step.to_string())
        .arg(stop.to_string())
        .arg(CHANNELS.join(",") + ",pass")
        .output()
        .expect("run python");
    assert!(o.status.success(), "player_fmpy.py failed:\n{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

/// The value the file defines at time t for `repeats` passes of `scale`·x: sample k at k·dt, linear between,
/// the last sample held after the last pass.
fn expected(th: &TimeHistory, c: usize, t: f64, repeats: usize, scale: f64) -> f64 {
    let n = th.len();
    let s = t / th.dt;
    let k = (s + 1e-9).floor() as usize;
    let f = (s - k as f64).max(0.0);
    if k >= repeats * n - 1 {
        return scale * th.data[c][n - 1];
    }
    let (a, b) = (th.data[c][k % n], th.data[c][(k + 1) % n]);
    scale * (a + if f > 1e-9 { f * (b - a) } else { 0.0 })
}

fn compare(v: &serde_json::Value, th: &TimeHistory, repeats: usize, scale: f64) {
    let time: Vec<f64> = v["time"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    for (c, name) in CHANNELS.iter().enumerate() {
        let got: Vec<f64> = v[name].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
        assert_eq!(got.len(), time.len());
        let range = th.data[c].iter().fold(0.0f64, |m, x| m.max(x.abs())) * scale.abs();
        assert!(range > 0.0);
        let worst =
            time.iter().zip(&got).map(|(&t, &y)| (y - expected(th, c, t, repeats, scale)).abs()).fold(0.0, f64::max);
        assert!(worst <= 1e-9 * range, "{name}: fmpy deviates from the file by {worst:e} of {range:e}");
    }
}

#[test]
fn fmpy_validates_and_plays_the_packaged_and_a_users_file() {
    let root = railrig_tests::workspace_root();
    let out = root.join("target/fmu-test/player_fmpy");
    railrig::package::package_selected(&root, &out, Some(&["rr_player"])).expect("packaging rr_player");
    let fmu = out.join("rr_player.fmu");

    // The packaged drive (2 s at 2 ms) at half its sample interval, one pass and a bit beyond.
    let th = TimeHistory::read(&root.join("fmus/player/resources/drive.csv")).unwrap();
    let v = fmpy(&fmu, serde_json::json!({}), th.dt / 2.0, 2.2);
    assert_eq!(v["problems"], serde_json::json!([]), "fmpy validate");
    compare(&v, &th, 1, 1.0);

    // A user's RPC III file with the same channels at 5 ms, scaled on every channel, two passes.
    let tmp = tempfile::tempdir().unwrap();
    let mut user = th.clone();
    user.dt = 0.005;
    for d in &mut user.data {
        d.truncate(200);
        d.iter_mut().enumerate().for_each(|(i, x)| *x = (*x * 3.0).round_ties_even() + (i % 7) as f64);
        // exact in float32
    }
    let path = tmp.path().join("user.drv");
    user.write(&path).unwrap();
    let mut params = serde_json::json!({"file": path.to_str().unwrap(), "repeats": 2});
    for c in CHANNELS {
        params[format!("{c}.scale")] = 0.5.into();
    }
    let v = fmpy(&fmu, params, 0.002, 2.5);
    compare(&v, &user, 2, 0.5);
    let pass: Vec<i64> = v["pass"].as_array().unwrap().iter().map(|x| x.as_i64().unwrap()).collect();
    assert_eq!((pass[0], pass[pass.len() / 2], *pass.last().unwrap()), (1, 2, 3), "passes over 2 x 1 s and after");
}
