//! The HTML pages of `railrig compare --html` and `railrig fatigue --html` render in headless
//! Chromium: the DOM Chromium builds holds every plot (`<svg>` elements counted with --dump-dom)
//! and the screenshot is not blank (pixel variance of the PNG). Chromium is Debian's `chromium`;
//! when it is missing and the test runs as root it is installed with apt, otherwise the test fails
//! saying how to install it.
use signals::{ChannelInfo, TimeHistory};
use std::path::{Path, PathBuf};
use std::process::Command;

fn dir(name: &str) -> PathBuf {
    let d = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("railrig_render_{name}"));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn chromium() -> PathBuf {
    let find = || {
        ["chromium", "chromium-browser"].iter().find_map(|b| {
            let o = Command::new("sh").args(["-c", &format!("command -v {b}")]).output().ok()?;
            o.status.success().then(|| PathBuf::from(String::from_utf8_lossy(&o.stdout).trim()))
        })
    };
    if let Some(p) = find() {
        return p;
    }
    let root = Command::new("id")
        .arg("-u")
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim() == "0")
        .unwrap_or(false);
    assert!(root, "headless Chromium is needed to render the report: install it with `apt-get update && apt-get install -y chromium` (scripts/test.sh does)");
    let st = Command::new("sh")
        .args(["-c", "apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium"])
        .status()
        .expect("apt-get runs");
    assert!(st.success(), "installing chromium with apt-get failed; install it by hand: apt-get install -y chromium");
    find().expect("chromium on the PATH after installing it")
}

fn headless(html: &Path, extra: &[String]) -> std::process::Output {
    let profile = tempdir_for(html);
    let mut c = Command::new(chromium());
    c.args([
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--no-first-run",
        &format!("--user-data-dir={}", profile.display()),
    ]);
    c.args(extra);
    c.arg(format!("file://{}", html.canonicalize().unwrap().display()));
    let o = c.output().expect("chromium runs");
    assert!(o.status.success(), "chromium failed: {}", String::from_utf8_lossy(&o.stderr));
    o
}

/// A fresh Chromium profile directory beside the page for every run.
fn tempdir_for(html: &Path) -> PathBuf {
    static RUN: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let d = html.with_extension(format!("profile{}", RUN.fetch_add(1, std::sync::atomic::Ordering::Relaxed)));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// (plots in the DOM Chromium built, luminance variance and non-white share of the screenshot).
fn render(html: &Path) -> (usize, f64, f64) {
    let dom = String::from_utf8_lossy(&headless(html, &["--dump-dom".into()]).stdout).into_owned();
    let svgs = dom.matches("<svg").count();
    let png = html.with_extension("png");
    headless(
        html,
        &[format!("--screenshot={}", png.display()), "--window-size=1200,2400".into(), "--hide-scrollbars".into()],
    );
    let dec =
        png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&png).expect("chromium wrote the screenshot")));
    let mut reader = dec.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    let ch = info.color_type.samples();
    let lum: Vec<f64> = buf[..info.buffer_size()]
        .chunks(ch)
        .map(|p| if ch >= 3 { 0.299 * p[0] as f64 + 0.587 * p[1] as f64 + 0.114 * p[2] as f64 } else { p[0] as f64 })
        .collect();
    let mean = lum.iter().sum::<f64>() / lum.len() as f64;
    let var = lum.iter().map(|l| (l - mean).powi(2)).sum::<f64>() / lum.len() as f64;
    let ink = lum.iter().filter(|l| **l < 200.0).count() as f64 / lum.len() as f64;
    (svgs, var, ink)
}

fn railrig(args: &[&str]) {
    let o = Command::new(env!("CARGO_BIN_EXE_railrig")).args(args).output().unwrap();
    assert!(o.status.success(), "railrig {args:?}: {}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn compare_and_fatigue_pages_render_with_every_plot() {
    let d = dir("pages");
    let dt = 0.005;
    let w = 2.0 * std::f64::consts::PI;
    let mk = |g: f64, ph: f64| -> TimeHistory {
        let sz: Vec<f64> = (0..6000)
            .map(|i| i as f64 * dt)
            .map(|t| 10.0 + g * (40.0 * (w * 1.3 * t + ph).sin() + 15.0 * (w * 8.0 * t).sin()))
            .collect();
        let az: Vec<f64> = (0..6000).map(|i| i as f64 * dt).map(|t| g * 0.5 * (w * 4.0 * t + ph).sin()).collect();
        TimeHistory::new(dt, vec![ChannelInfo::new("SZ121", "MPa"), ChannelInfo::new("AZN11", "m/s^2")], vec![sz, az])
            .unwrap()
    };
    let (a, b) = (d.join("target.rsp"), d.join("response.rsp"));
    mk(1.0, 0.0).write(&a).unwrap();
    mk(0.95, 0.05).write(&b).unwrap();
    let page = d.join("compare.html");
    railrig(&["compare", a.to_str().unwrap(), b.to_str().unwrap(), "--html", page.to_str().unwrap()]);
    let html = std::fs::read_to_string(&page).unwrap();
    // One RMS-error bar plot, and per channel a time-history and a PSD overlay.
    assert_eq!(html.matches("<svg").count(), 5);
    assert!(!html.contains("<script"));
    let (svgs, var, ink) = render(&page);
    assert_eq!(svgs, 5, "plots in Chromium's DOM");
    assert!(var > 100.0 && ink > 0.01, "blank screenshot? luminance variance {var}, dark share {ink}");

    let line = d.join("line.rsp");
    mk(1.0, 0.0).write(&line).unwrap();
    let page = d.join("fatigue.html");
    railrig(&[
        "fatigue",
        b.to_str().unwrap(),
        line.to_str().unwrap(),
        "--sn",
        "en1993:56",
        "--speed-kmh",
        "80",
        "--html",
        page.to_str().unwrap(),
    ]);
    let html = std::fs::read_to_string(&page).unwrap();
    assert_eq!(html.matches("<svg").count(), 1, "damage per gauge");
    let (svgs, var, ink) = render(&page);
    assert_eq!(svgs, 1);
    assert!(var > 100.0 && ink > 0.005, "blank screenshot? luminance variance {var}, dark share {ink}");
}
