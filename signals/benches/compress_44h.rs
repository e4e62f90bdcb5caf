//! End-to-end synchronous compression of 44 h × 16 channels at 500 Hz (1.27·10⁹ samples),
//! generated on the fly (each streaming pass re-generates it), with peak memory.
//!
//!     cargo bench -p signals --bench compress_44h [-- HOURS] [sweep] [pre]
//!
//! `pre`: then the same compression with streaming preprocessing on all 16 channels (invalid
//! stretches with the Hampel spike rule, de-zeroing by the mean — one extra pass — and the
//! 0.5–40 Hz zero-phase FIR band-pass with 1 Hz edges, 2719 taps), timed in the same run and given
//! as a ratio to the plain compression.
//!
//! Channels: 8 stress channels (EN 1993-1-9 categories 56/71/90, gated at their cut-offs) and
//! 8 acceleration/force channels (absolute range gates); quiet AR(2) noise below the gates with a
//! 3 s multichannel burst every 300 s (≈ 1 % of the record is damaging).
use signals::compress::{self, ChannelGate, NullSink, Options, Threshold};
use signals::preprocess::{Dezero, InvalidRule, Pipeline, Steps};
use signals::sn::SnCurve;
use signals::{BlockSource, ChannelInfo, FileError};
use std::time::Instant;

const FS: f64 = 500.0;
const NCH: usize = 16;

struct Synth {
    chans: Vec<ChannelInfo>,
    n: u64,
    pos: u64,
    rng: [u64; NCH],
    y1: [f64; NCH],
    y2: [f64; NCH],
}

impl Synth {
    fn new(n: u64) -> Self {
        let chans = (0..NCH)
            .map(|c| {
                if c < 8 {
                    ChannelInfo::new(format!("S{c}"), "MPa")
                } else {
                    ChannelInfo::new(format!("A{c}"), "m/s^2")
                }
            })
            .collect();
        let mut rng = [0u64; NCH];
        for (c, r) in rng.iter_mut().enumerate() {
            *r = 0x9E37_79B9_7F4A_7C15u64.wrapping_mul(c as u64 + 1) | 1;
        }
        Synth { chans, n, pos: 0, rng, y1: [0.0; NCH], y2: [0.0; NCH] }
    }
}

impl BlockSource for Synth {
    fn channels(&self) -> &[ChannelInfo] {
        &self.chans
    }
    fn dt(&self) -> f64 {
        1.0 / FS
    }
    fn len_hint(&self) -> Option<u64> {
        Some(self.n)
    }
    fn read_block(&mut self, out: &mut [Vec<f64>], max: usize) -> Result<usize, FileError> {
        let k = (max as u64).min(self.n - self.pos) as usize;
        // AR(2) resonator at ~3 Hz driven by uniform noise, gain set so the quiet ranges stay far
        // below the gates.
        let (a1, a2) = (2.0 * 0.995 * (std::f64::consts::TAU * 3.0 / FS).cos(), -0.995f64 * 0.995);
        let mut g = [0.0; NCH];
        for (c, g) in g.iter_mut().enumerate() {
            *g = if c < 8 { 0.01 } else { 0.001 };
        }
        for o in out.iter_mut() {
            o.clear();
            o.reserve(k);
        }
        let (mut y1, mut y2, mut r) = (self.y1, self.y2, self.rng);
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2 (checked just above); the code is the portable one.
            unsafe { ar2_avx2(out, k, a1, a2, &g, &mut y1, &mut y2, &mut r) };
        } else {
            ar2(out, k, a1, a2, &g, &mut y1, &mut y2, &mut r);
        }
        #[cfg(not(target_arch = "x86_64"))]
        ar2(out, k, a1, a2, &g, &mut y1, &mut y2, &mut r);
        (self.y1, self.y2, self.rng) = (y1, y2, r);
        // A burst in the first 3 s of every 300 s (only those samples pay for the sines).
        let period = (300.0 * FS) as u64;
        let burst_len = (3.0 * FS) as u64;
        let mut i = self.pos;
        let end = self.pos + k as u64;
        while i < end {
            let in_period = i % period;
            if in_period >= burst_len {
                i += period - in_period;
                continue;
            }
            let stop = end.min(i - in_period + burst_len);
            for s in i..stop {
                let t = (s % period) as f64 / FS;
                let shape = (std::f64::consts::TAU * 2.0 * t).sin() * (std::f64::consts::PI * t / 3.0).sin();
                let j = (s - self.pos) as usize;
                for (c, o) in out.iter_mut().enumerate() {
                    let amp = if c < 8 { 30.0 + c as f64 } else { 4.0 };
                    o[j] += amp * shape;
                }
            }
            i = stop;
        }
        self.pos = end;
        Ok(k)
    }
}

type Lanes = [f64; NCH];

/// The AR(2) recurrences of all channels, `k` samples into `out`. Rows of 64 samples × 16
/// channels are computed in a tile (the channel loop vectorises: 16 independent recurrences, no
/// dependency chain between lanes), then copied out channel by channel. The arithmetic is the
/// plain per-sample one (no FMA), so the signal does not depend on the CPU.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn ar2(
    out: &mut [Vec<f64>],
    k: usize,
    a1: f64,
    a2: f64,
    g: &Lanes,
    y1: &mut Lanes,
    y2: &mut Lanes,
    r: &mut [u64; NCH],
) {
    const T: usize = 64;
    let mut tile = [[0.0f64; NCH]; T];
    let mut j0 = 0;
    while j0 < k {
        let m = T.min(k - j0);
        for row in tile[..m].iter_mut() {
            for c in 0..NCH {
                let mut x = r[c];
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                r[c] = x;
                // Uniform in [-0.5, 0.5) from the top 52 bits, without an int → float conversion.
                let u = f64::from_bits(0x3FF0_0000_0000_0000 | (x >> 12)) - 1.5;
                let y = a1 * y1[c] + a2 * y2[c] + g[c] * u;
                y2[c] = y1[c];
                y1[c] = y;
                row[c] = y;
            }
        }
        for (c, o) in out.iter_mut().enumerate() {
            o.extend(tile[..m].iter().map(|row| row[c]));
        }
        j0 += m;
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[allow(clippy::too_many_arguments)]
unsafe fn ar2_avx2(
    out: &mut [Vec<f64>],
    k: usize,
    a1: f64,
    a2: f64,
    g: &Lanes,
    y1: &mut Lanes,
    y2: &mut Lanes,
    r: &mut [u64; NCH],
) {
    ar2(out, k, a1, a2, g, y1, y2, r)
}

fn peak_rss_mb() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines().find(|l| l.starts_with("VmHWM:")).and_then(|l| l.split_whitespace().nth(1)?.parse::<f64>().ok())
        })
        .map_or(f64::NAN, |kb| kb / 1024.0)
}

/// CPU time of the whole process (all threads) [s], from /proc/self/stat (utime + stime).
fn cpu_s() -> f64 {
    let s = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let f: Vec<&str> = s.rsplit_once(')').map_or("", |x| x.1).split_whitespace().collect();
    let tick = |i: usize| f.get(i).and_then(|v| v.parse::<f64>().ok()).unwrap_or(f64::NAN);
    // Fields 14 and 15 of the file are 12 and 13 after the command name; the kernel's USER_HZ is 100.
    (tick(11) + tick(12)) / 100.0
}

fn main() {
    let hours: f64 = std::env::args().skip(1).find_map(|a| a.parse().ok()).unwrap_or(44.0);
    // `-- sweep`: also the Table-2 sweep of the stress-channel threshold (one more counting pass
    // and one planning pass per threshold).
    let with_sweep = std::env::args().any(|a| a == "sweep");
    let with_pre = std::env::args().any(|a| a == "pre");
    let n = (hours * 3600.0 * FS) as u64;
    let cats = [56.0, 71.0, 90.0, 56.0, 71.0, 90.0, 56.0, 71.0];
    let gates: Vec<ChannelGate> = (0..NCH)
        .map(|c| {
            if c < 8 {
                ChannelGate::stress(SnCurve::en1993(cats[c]))
            } else {
                ChannelGate::other(Threshold::Range(3.0), 5.0)
            }
        })
        .collect();
    // Generation alone, one pass, for reference.
    let (t0, c0) = (Instant::now(), cpu_s());
    let mut s = Synth::new(n);
    let mut block = vec![Vec::new(); NCH];
    while s.read_block(&mut block, 1 << 16).unwrap() > 0 {}
    let (gen, gen_cpu) = (t0.elapsed().as_secs_f64(), cpu_s() - c0);
    let (t0, c0) = (Instant::now(), cpu_s());
    let mut open = || -> Result<Box<dyn BlockSource>, FileError> { Ok(Box::new(Synth::new(n))) };
    let rep = compress::compress_stream(&mut open, &gates, &Options::default(), &mut NullSink).unwrap();
    let (total, total_cpu) = (t0.elapsed().as_secs_f64(), cpu_s() - c0);
    let min_ret = rep.channels.iter().filter_map(|c| c.retention).fold(f64::INFINITY, f64::min);
    println!(
        "{hours} h × {NCH} ch at {FS} Hz = {:.3e} samples: compress {total:.1} s wall, {total_cpu:.1} s CPU \
         ({:.1} M samples/s wall; {:.2} × one generation pass, which took {gen:.1} s wall, {gen_cpu:.1} s CPU); \
         peak RSS {:.0} MB; {:.4} h -> {:.4} h ({:.2} %), min retention {min_ret:.4}",
        (n * NCH as u64) as f64,
        (n * NCH as u64) as f64 / total / 1e6,
        total / gen,
        peak_rss_mb(),
        rep.duration_before_h,
        rep.duration_after_h,
        100.0 * rep.ratio
    );
    if with_pre {
        let steps = Steps {
            invalid: Some(InvalidRule::default()),
            dezero: Some(Dezero::Mean),
            band: Some((0.5, 40.0, 1.0)),
            resample_dt: None,
        };
        let chans = Synth::new(0).chans;
        let p = Pipeline::new(&steps, &chans, 1.0 / FS, "synthetic").unwrap();
        let (t0, c0) = (Instant::now(), cpu_s());
        // When each pass over the record starts (the mean pass, then count, plan, write).
        let mut marks: Vec<(Instant, f64)> = Vec::new();
        let mut raw = || -> Result<Box<dyn BlockSource>, FileError> {
            marks.push((Instant::now(), cpu_s()));
            Ok(Box::new(Synth::new(n)))
        };
        let mut open = || p.open(&mut raw);
        let rep_p = compress::compress_stream(&mut open, &gates, &Options::default(), &mut NullSink).unwrap();
        let (tp, tp_cpu) = (t0.elapsed().as_secs_f64(), cpu_s() - c0);
        drop(open);
        marks.push((Instant::now(), cpu_s()));
        let passes: Vec<String> = marks
            .windows(2)
            .zip(["mean", "count", "plan", "write"])
            .map(|(w, name)| {
                format!("{name} {:.1} s wall / {:.1} s CPU", (w[1].0 - w[0].0).as_secs_f64(), w[1].1 - w[0].1)
            })
            .collect();
        let pr = p.report().unwrap();
        let min_ret = rep_p.channels.iter().filter_map(|c| c.retention).fold(f64::INFINITY, f64::min);
        println!(
            "with preprocessing (spikes/NaN/dropouts, mean de-zero, 0.5-40 Hz FIR of {} taps, all {NCH} channels): \
             {tp:.1} s wall, {tp_cpu:.1} s CPU = {:.2} × the plain compression in this run; peak RSS {:.0} MB; \
             {} stretches ({} samples) removed; {:.4} h -> {:.4} h, min retention {min_ret:.4}",
            pr.band_taps.unwrap_or(0),
            tp / total,
            peak_rss_mb(),
            pr.removed.len(),
            pr.removed_samples,
            rep_p.duration_before_h,
            rep_p.duration_after_h
        );
        println!("  passes: {}", passes.join(", "));
    }
    if with_sweep {
        let mut open = || -> Result<Box<dyn BlockSource>, FileError> { Ok(Box::new(Synth::new(n))) };
        let rows =
            compress::sweep(&mut open, &gates, &Options::default(), &[23.0, 29.0, 36.0, 50.0, 70.0, 100.0]).unwrap();
        println!("{}", compress::sweep_table(&rows));
    }
}
