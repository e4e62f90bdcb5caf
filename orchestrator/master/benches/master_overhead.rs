//! Master overhead per FMU-step with a trivial FMU, against the other masters in the same run.
//!
//! System: a ring of 2 `rr_gain` FMUs (y = k·u, one multiply per doStep), Jacobi, step 1 ms, nothing
//! recorded. One criterion iteration is one macro step = 2 FMU-steps (the throughput line shows FMU-steps/s).
//! Measured, in one process, on the same `.ssp`:
//! * `railrig` — `Execution::step` (the whole master: discrete transfer, inputs, doStep, outputs, publish);
//! * `bare_ffi` — the same three FMI calls per FMU (set u, doStep, get y) in a plain loop, no master: the
//!   floor that the FMU and its export layer cost; railrig − bare_ffi is the master's own overhead;
//! * `fmpy`, `libcosim`, `ecos` — fmpy's `simulate_ssp`, libcosimpy and ecospy in a Python process
//!   (`benches/master_peers.py`) timing their own loops (`iter_custom`: the pipe is not timed).
//!
//! At the end the ratios to railrig are printed from criterion's estimates of this run.
//!
//! Run: `cargo bench -p cosim --bench master_overhead -- --warm-up-time 1 --measurement-time 3`
#[path = "../tests/support/mod.rs"]
mod support;

use cosim::coupling::InputApprox;
use cosim::execution::{AlgorithmChoice, Execution, Options};
use cosim::slave::Slave;
use cosim::system::SystemStructure;
use cosim::time::{Duration, Time};
use criterion::{criterion_group, Criterion, SamplingMode, Throughput};
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};

const N: usize = 2;
const STEP_NS: i64 = 1_000_000;
const GROUP: &str = "master_overhead_ring2";
const PEERS: [&str; 3] = ["fmpy", "libcosim", "ecos"];

/// The benches that ran in this process (a filtered-out one keeps an older estimates.json on disk).
static RAN: std::sync::Mutex<Vec<&'static str>> = std::sync::Mutex::new(Vec::new());

fn ran(id: &'static str) {
    let mut r = RAN.lock().unwrap();
    if !r.contains(&id) {
        r.push(id);
    }
}

fn ring(n: usize) -> SystemStructure {
    let f = support::test_fmus();
    let mut s = SystemStructure { name: "ring".into(), ..Default::default() };
    for i in 0..n {
        s.add_component(&format!("g{i}"), &f.gain).real("k", 0.5);
    }
    for i in 0..n {
        s.connect(&format!("g{i}.y"), &format!("g{}.u", (i + 1) % n));
    }
    s.step_size = Some(STEP_NS as f64 * 1e-9);
    s
}

/// A peer master in a Python process (see master_peers.py).
struct Peer {
    child: Child,
    stdin: ChildStdin,
    stdout: BufReader<ChildStdout>,
}

impl Peer {
    fn start(tool: &str, ssp: &Path) -> Result<Peer, String> {
        let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/master_peers.py");
        let mut child = Command::new(support::require_python())
            .arg(script)
            .args([tool, ssp.to_str().unwrap(), &STEP_NS.to_string()])
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .spawn()
            .map_err(|e| e.to_string())?;
        let stdin = child.stdin.take().unwrap();
        let mut stdout = BufReader::new(child.stdout.take().unwrap());
        let line = peer_line(&mut stdout);
        if line.as_deref() != Some("READY") {
            let _ = child.kill();
            let _ = child.wait();
            return Err(line.unwrap_or_else(|| "the peer process ended before it was ready".into()));
        }
        Ok(Peer { child, stdin, stdout })
    }

    fn run(&mut self, steps: u64) -> std::time::Duration {
        writeln!(self.stdin, "{steps}").expect("peer stdin");
        let line = peer_line(&mut self.stdout).expect("the peer process ended");
        let secs: f64 = line.parse().unwrap_or_else(|_| panic!("peer answered '{line}'"));
        std::time::Duration::from_secs_f64(secs)
    }
}

/// The next protocol line ("PEER ..."), skipping whatever else the tools print on stdout; None at EOF.
fn peer_line(r: &mut BufReader<ChildStdout>) -> Option<String> {
    let mut line = String::new();
    loop {
        line.clear();
        if r.read_line(&mut line).ok()? == 0 {
            return None;
        }
        if let Some(rest) = line.trim_end().strip_prefix("PEER ") {
            return Some(rest.to_string());
        }
    }
}

impl Drop for Peer {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn bench(c: &mut Criterion) {
    let sys = ring(N);
    let dir = std::env::temp_dir().join(format!("railrig-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let ssp = dir.join("ring.ssp");
    cosim::ssp::write_ssp(&sys, &ssp).unwrap();

    let mut g = c.benchmark_group(GROUP);
    g.throughput(Throughput::Elements(N as u64));

    // a stop time far beyond any number of iterations criterion asks for
    let h = Duration(STEP_NS);
    let opts = Options::new(Time(0), Time(i64::MAX / 4), h, AlgorithmChoice::Jacobi(InputApprox::Hold));
    let mut ex = Execution::new(&sys, opts).unwrap();
    ex.initialize().unwrap();
    g.bench_function("railrig", |b| {
        ran("railrig");
        b.iter(|| ex.step().unwrap())
    });

    let fmu = cosim::import::Fmu::open(&support::test_fmus().gain).unwrap();
    let mut slaves: Vec<_> = (0..N).map(|i| fmu.instantiate(&format!("g{i}")).unwrap()).collect();
    for s in &mut slaves {
        s.set_real(&[rr_gain_vr::K], &[0.5]).unwrap();
        s.enter_initialization(Time(0), None, None).unwrap();
        s.exit_initialization().unwrap();
    }
    let (mut y, mut t) = (vec![0.0f64; N], Time(0));
    g.bench_function("bare_ffi", |b| {
        ran("bare_ffi");
        b.iter(|| {
            for (i, s) in slaves.iter_mut().enumerate() {
                s.set_real(&[rr_gain_vr::U], &[y[(i + N - 1) % N]]).unwrap();
                s.do_step(t, h).unwrap();
                s.get_real(&[rr_gain_vr::Y], std::slice::from_mut(&mut y[i])).unwrap();
            }
            t = t.after(h);
        })
    });

    g.sampling_mode(SamplingMode::Linear);
    for tool in PEERS {
        match Peer::start(tool, &ssp) {
            Ok(mut p) => {
                g.bench_function(tool, |b| {
                    ran(tool);
                    b.iter_custom(|iters| p.run(iters))
                });
            }
            Err(e) => eprintln!("{tool}: not measured: {e}"),
        }
    }
    g.finish();
    let _ = std::fs::remove_dir_all(&dir);
}

/// rr_gain's value references (its modelDescription.xml; the bench must not link the FMU crate).
mod rr_gain_vr {
    pub const U: u32 = 1;
    pub const K: u32 = 2;
    pub const Y: u32 = 5;
}

/// Criterion's estimate (slope for linear sampling, else mean) of one bench of this run, in ns per iteration.
fn estimate(root: &Path, id: &str) -> Option<f64> {
    if !RAN.lock().unwrap().contains(&id) {
        return None;
    }
    let text = std::fs::read_to_string(root.join(GROUP).join(id).join("new/estimates.json")).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    v["slope"]["point_estimate"].as_f64().or_else(|| v["mean"]["point_estimate"].as_f64())
}

fn criterion_dir() -> PathBuf {
    if let Some(d) = std::env::var_os("CRITERION_HOME") {
        return PathBuf::from(d);
    }
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| support::workspace_root().join("target"));
    target.join("criterion")
}

fn report() {
    let root = criterion_dir();
    let Some(ours) = estimate(&root, "railrig") else {
        return; // filtered out or --list: nothing to compare
    };
    let per = |ns: f64| ns / N as f64 / 1000.0;
    eprintln!("\nper FMU-step (ring of {N} rr_gain, Jacobi, nothing recorded), this run:");
    eprintln!("  railrig    {:8.3} µs   1", per(ours));
    if let Some(b) = estimate(&root, "bare_ffi") {
        eprintln!("  bare_ffi   {:8.3} µs   {:.2}x   (set + doStep + get, no master)", per(b), b / ours);
        eprintln!("  master overhead (railrig − bare_ffi): {:.3} µs per FMU-step", per(ours - b));
    }
    for tool in PEERS {
        match estimate(&root, tool) {
            Some(p) => eprintln!("  {tool:<10} {:8.3} µs   {:.1}x railrig", per(p), p / ours),
            None => eprintln!("  {tool:<10} not measured in this run"),
        }
    }
}

criterion_group!(benches, bench);

fn main() {
    benches();
    Criterion::default().configure_from_args().final_summary();
    report();
}
