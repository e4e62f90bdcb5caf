//! Profiling target for file-to-result rainflow statistics (callgrind / perf), the work of
//! `railrig rainflow FILE`:
//!
//!     cargo build --release -p signals --example file_rainflow
//!     file_rainflow write DIR N        # N samples of white noise as DIR/white.rsp and DIR/white.csv
//!     file_rainflow FILE [REPEATS]     # rainflow statistics of FILE (default bin, 20 largest)
//!     file_rainflow memory N [REPEATS] # the same statistics of the same signal in memory
//!     file_rainflow compare DIR N REPS # CPU time of the in-memory kernel and of DIR/white.rsp and
//!                                      # DIR/white.csv to the statistics, in one run, as ratios
use signals::fatigue::{rainflow, Bin, RainflowOptions};
use signals::history::MemorySource;
use signals::rainflow::{NoSink, Residue};
use signals::{BlockSource, ChannelInfo, FileError, TimeHistory};
use std::path::Path;

fn white(n: usize) -> TimeHistory {
    use rand::{rngs::StdRng, SeedableRng};
    use rand_distr::{Distribution, Normal};
    let mut rng = StdRng::seed_from_u64(7);
    let nd = Normal::new(0.0, 30.0).unwrap();
    // float32 values, so the RPC III file holds exactly the signal counted in memory.
    let x: Vec<f64> = (0..n).map(|_| nd.sample(&mut rng) as f32 as f64).collect();
    TimeHistory::new(0.002, vec![ChannelInfo::new("S", "MPa")], vec![x]).unwrap()
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let opts = RainflowOptions { gate: 0.0, residue: Residue::Half, bin: Bin::Auto, largest: 20 };
    match args.get(1).map(String::as_str) {
        Some("write") => {
            let dir = Path::new(&args[2]);
            let th = white(args[3].parse().unwrap());
            th.write(&dir.join("white.rsp")).unwrap();
            th.write(&dir.join("white.csv")).unwrap();
        }
        Some("compare") => {
            let dir = Path::new(&args[2]);
            let th = white(args[3].parse().unwrap());
            let reps: usize = args[4].parse().unwrap();
            let rate = |f: &mut dyn FnMut()| {
                let t0 = cpu_ns();
                for _ in 0..reps {
                    f();
                }
                th.len() as f64 / ((cpu_ns() - t0) as f64 / reps as f64) * 1e3
            };
            let kernel = rate(&mut || {
                std::hint::black_box(signals::rainflow::count(&th.data[0], 0.0, Residue::Half).len());
            });
            for name in ["white.rsp", "white.csv"] {
                let p = dir.join(name);
                let file = rate(&mut || {
                    let mut open = || signals::file::open(&p);
                    std::hint::black_box(rainflow(&mut open, &[0], &opts, &mut [NoSink]).unwrap());
                });
                eprintln!("{name}: {file:.1} M samples/s CPU, {:.2}x the in-memory kernel ({kernel:.1} M samples/s, cycles to a Vec)", file / kernel);
            }
        }
        Some("kernel") => {
            let th = white(args[2].parse().unwrap());
            let reps: usize = args.get(3).map_or(1, |r| r.parse().unwrap());
            let t0 = cpu_ns();
            for _ in 0..reps {
                std::hint::black_box(signals::rainflow::count(&th.data[0], 0.0, Residue::Half).len());
            }
            let t = (cpu_ns() - t0) as f64 / reps as f64;
            eprintln!("kernel (cycles to a Vec): {:.1} M samples/s CPU", th.len() as f64 / t * 1e3);
            let t0 = cpu_ns();
            for _ in 0..reps {
                let mut open =
                    || -> Result<Box<dyn BlockSource + '_>, FileError> { Ok(Box::new(MemorySource::new(&th))) };
                std::hint::black_box(rainflow(&mut open, &[0], &opts, &mut [NoSink]).unwrap());
            }
            let t = (cpu_ns() - t0) as f64 / reps as f64;
            eprintln!("statistics in memory: {:.1} M samples/s CPU", th.len() as f64 / t * 1e3);
        }
        Some("memory") => {
            let th = white(args[2].parse().unwrap());
            let reps: usize = args.get(3).map_or(1, |r| r.parse().unwrap());
            for _ in 0..reps {
                let mut open =
                    || -> Result<Box<dyn BlockSource + '_>, FileError> { Ok(Box::new(MemorySource::new(&th))) };
                let r = rainflow(&mut open, &[0], &opts, &mut [NoSink]).unwrap();
                std::hint::black_box(r);
            }
        }
        Some(f) => {
            let reps: usize = args.get(2).map_or(1, |r| r.parse().unwrap());
            for _ in 0..reps {
                let mut open = || signals::file::open(Path::new(f));
                let r = rainflow(&mut open, &[0], &opts, &mut [NoSink]).unwrap();
                std::hint::black_box(r);
            }
        }
        None => eprintln!("usage: file_rainflow write DIR N | FILE [REPEATS] | memory N [REPEATS]"),
    }
}

/// This thread's CPU time [ns].
fn cpu_ns() -> u64 {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").unwrap_or_default();
    s.split_whitespace().next().and_then(|v| v.parse().ok()).unwrap_or(0)
}
