//! Rainflow throughput against the Python `rainflow` (3.2.0) and fatpack (0.7.8) packages, timed in
//! the same run on the same 10⁷-sample signals (white Gaussian, and low-passed at 30 Hz at
//! 500 Hz). Needs the project venv (`bash scripts/setup-venv.sh`).
//!
//!     cargo bench -p signals --bench vs_python
//!
//! Prints samples/s per tool and the ratio Rust / tool. Single thread everywhere. Each figure is
//! the best of several runs, in CPU time (the scheduler's account of the thread or process:
//! `/proc/thread-self/schedstat`, Python's `time.process_time`) and in wall time; on a loaded
//! machine the wall figures swing with the load, the CPU figures much less, and the ratios are
//! taken from the CPU figures.
use rand::{rngs::StdRng, SeedableRng};
use rand_distr::{Distribution, Normal};
use signals::preprocess::BandPass;
use signals::rainflow::{Counter, Cycle, Residue};
use std::path::Path;
use std::process::Command;
use std::time::Instant;

const PY: &str = r#"
import sys, time, numpy as np, rainflow, fatpack
x = np.fromfile(sys.argv[1], dtype="<f8"); s = x.tolist()
def best(f, k):
    c, w = [], []
    for _ in range(k):
        c0, w0 = time.process_time(), time.perf_counter(); f()
        c.append(time.process_time() - c0); w.append(time.perf_counter() - w0)
    return min(c), min(w)
r = best(lambda: list(rainflow.extract_cycles(s)), 2)
f = best(lambda: fatpack.find_rainflow_ranges(x, k=64), 2)
print(r[0], f[0], r[1], f[1])
"#;

/// This thread's CPU time [s].
fn cpu_s() -> f64 {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").unwrap_or_default();
    s.split_whitespace().next().and_then(|v| v.parse::<f64>().ok()).map_or(f64::NAN, |ns| ns * 1e-9)
}

/// Best (CPU, wall) time of `k` runs of `f`.
fn best<R>(k: usize, mut f: impl FnMut() -> R) -> (f64, f64) {
    let (mut c, mut w) = (f64::INFINITY, f64::INFINITY);
    for _ in 0..k {
        let (c0, w0) = (cpu_s(), Instant::now());
        std::hint::black_box(f());
        c = c.min(cpu_s() - c0);
        w = w.min(w0.elapsed().as_secs_f64());
    }
    (c, w)
}

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap().to_path_buf();
    let py = root.join(".venv/bin/python");
    let n = 10_000_000;
    let mut rng = StdRng::seed_from_u64(12345);
    let nd = Normal::new(0.0, 30.0).unwrap();
    let white: Vec<f64> = (0..n).map(|_| nd.sample(&mut rng)).collect();
    let mut low = white.clone();
    BandPass::new(n, 1.0 / 500.0, 0.0, 30.0, 2.0).apply(&mut low);
    println!(
        "{:<10} {:>9} {:>9} {:>9} {:>9} {:>10} {:>10}   (M samples/s, CPU time; wall in brackets)",
        "signal", "rust", "rust dmg", "rainflow", "fatpack", "×rainflow", "×fatpack"
    );
    for (name, x) in [("white", &white), ("lowpass30", &low)] {
        // Rust: cycles collected in a Vec (as the Python tools return lists/arrays), and damage
        // accumulated without a table.
        let mut ncyc = 0;
        let (tc, tw) = best(7, || {
            let mut out: Vec<Cycle> = Vec::new();
            let mut k = Counter::new(0.0);
            k.push(x, &mut out);
            k.finish(Residue::Half, &mut out);
            ncyc = out.len();
        });
        let (dc, dw) = best(7, || {
            let mut d = signals::sn::Damage::new(signals::sn::SnCurve::en1993(71.0), None);
            let mut k = Counter::new(0.0);
            k.push(x, &mut d);
            k.finish(Residue::Half, &mut d);
            d.total()
        });
        let py_t = if py.exists() {
            let f = std::env::temp_dir().join(format!("rr-bench-{name}-{}.f64", std::process::id()));
            std::fs::write(&f, x.iter().flat_map(|v| v.to_le_bytes()).collect::<Vec<u8>>()).unwrap();
            let o = Command::new(&py).arg("-c").arg(PY).arg(&f).output().expect("run python");
            let _ = std::fs::remove_file(&f);
            let s = String::from_utf8_lossy(&o.stdout);
            let v: Vec<f64> = s.split_whitespace().filter_map(|t| t.parse().ok()).collect();
            if v.len() == 4 {
                [v[0], v[1], v[2], v[3]]
            } else {
                [f64::NAN; 4]
            }
        } else {
            eprintln!("no venv at {}: Python tools not timed", py.display());
            [f64::NAN; 4]
        };
        let m = |t: f64| n as f64 / t / 1e6;
        let both = |c: f64, w: f64| format!("{:.1} [{:.1}]", m(c), m(w));
        println!(
            "{:<10} {:>14} {:>14} {:>12} {:>12} {:>10.0} {:>10.0}   ({} cycles)",
            name,
            both(tc, tw),
            both(dc, dw),
            both(py_t[0], py_t[2]),
            both(py_t[1], py_t[3]),
            py_t[0] / tc,
            py_t[1] / tc,
            ncyc
        );
    }
}
