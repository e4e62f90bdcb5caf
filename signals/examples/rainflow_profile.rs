//! Profiling target for the rainflow hot loop (callgrind / perf):
//!
//!     cargo build --release -p signals --example rainflow_profile
//!     valgrind --tool=callgrind target/release/examples/rainflow_profile white|lowpass30 [vec|damage|pseudo]
use rand::{rngs::StdRng, SeedableRng};
use rand_distr::{Distribution, Normal};
use signals::preprocess::BandPass;
use signals::rainflow::{Counter, Cycle, Residue};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let kind = args.get(1).map_or("white", String::as_str);
    let sink = args.get(2).map_or("vec", String::as_str);
    let n = 1_000_000;
    let mut rng = StdRng::seed_from_u64(12345);
    let nd = Normal::new(0.0, 30.0).unwrap();
    let mut x: Vec<f64> = (0..n).map(|_| nd.sample(&mut rng)).collect();
    if kind == "lowpass30" {
        BandPass::new(n, 1.0 / 500.0, 0.0, 30.0, 2.0).apply(&mut x);
    }
    let reps: usize = args.get(3).and_then(|a| a.parse().ok()).unwrap_or(1);
    let t0 = cpu_ns();
    for _ in 0..reps {
        count(&x, sink);
    }
    let t = (cpu_ns() - t0) as f64 / reps as f64;
    eprintln!("{kind}/{sink}: {:.1} M samples/s of CPU time ({:.2} ns/sample)", n as f64 / t * 1e3, t / n as f64);
}

/// This thread's CPU time [ns] (the scheduler's own account, so other processes on a loaded
/// machine do not inflate it the way they inflate wall time).
fn cpu_ns() -> u64 {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").unwrap_or_default();
    s.split_whitespace().next().and_then(|v| v.parse().ok()).unwrap_or(0)
}

fn count(x: &[f64], sink: &str) {
    let mut k = Counter::new(0.0);
    match sink {
        "damage" => {
            let mut d = signals::sn::Damage::new(signals::sn::SnCurve::en1993(71.0), None);
            k.push(x, &mut d);
            k.finish(Residue::Half, &mut d);
            std::hint::black_box(d.total());
        }
        _ => {
            let mut out: Vec<Cycle> = Vec::new();
            k.push(x, &mut out);
            k.finish(Residue::Half, &mut out);
            std::hint::black_box(out.len());
        }
    }
}
