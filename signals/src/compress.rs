//! Synchronous multichannel compression (paper §2.1, §3.2): delete the small, non-damaging
//! events from all channels at once, so the phase between channels is kept.
//!
//! 1. Count every channel (ASTM rainflow, residue as half cycles). A cycle is *retained* when
//!    its range reaches the channel's gate: for tensile (mean ≥ 0) cycles the tensile threshold,
//!    for compressive ones the compressive threshold if given (the paper's "non-equal amplitude
//!    domain"). Gates: an absolute range, the cut-off of the channel's S-N curve, a fraction of
//!    the channel's largest range, or the smallest range whose cycles (and all larger ones) hold
//!    a given fraction of the pseudo-damage Σ n·S^m.
//! 2. Keep windows of ±`guard` samples around every turning point of a retained cycle on any
//!    channel (and the record's first and last sample). A time stretch between windows is
//!    deleted only if it is long enough for two tapers and two search windows; it holds no
//!    turning point of a retained cycle on any channel.
//! 3. In each candidate stretch [a, b): search windows of T+S samples, on the record's grid of S
//!    samples, within `reach` of each end. A window is a candidate when it is quiet (every
//!    channel swings less than 0.3 gate in it) and holds a cut sample within 0.15 gate of the
//!    window's mean μ on every channel (left windows: the earliest such p in their last S
//!    samples; right windows: the latest such q in their first S+1). Of all (left, right) pairs
//!    whose means differ by less than 0.3 gate on every channel (slow drift allowed), the one
//!    that deletes most is taken; no pair, no deletion. So no joint falls on the flank of a
//!    retained cycle, a cycle formed across a joint stays below 0.9 gate, and the frequency
//!    content of kept events is untouched. Samples [p, q) go; the T samples
//!    before p fade to μ and the T after q fade in from μ (raised cosine), so the joint is
//!    continuous and adds only sub-gate wiggles. All channels are cut at identical samples.
//!    Kept duration and threshold: a higher threshold retains a subset of the cycles, so gaps
//!    only grow; on a gap whose ends stay within `reach`, every candidate window and pair of the
//!    lower threshold is still one (quiet, near-mean and drift tests scale with the gate) and the
//!    deletion can only grow. What is not guaranteed by construction: when two gaps merge, the
//!    merged gap gets one joint, and its two far ends may sit at levels more than 0.3 gate apart
//!    where each old joint was level; then less is deleted (tests sweep densely and assert the
//!    kept duration never grows).
//! 4. The output is counted again: damage before/after per channel, extremes, RMS, durations.
//!
//! Three streaming passes (count, choose cuts, write) over a re-openable `BlockSource`: memory is
//! bounded by the retained turning points, not by the record length. Counting (passes 1 and 3)
//! runs over the channels in parallel on all cores.
use crate::error::FileError;
use crate::history::{BlockSource, ChannelInfo, MemorySource, TimeHistory};
use crate::rainflow::{Counter, Cycle, CycleSink, Residue};
use crate::sn::{Damage, MinerRule, SnCurve};

const BLOCK: usize = 1 << 16;
/// A search window is quiet when every channel's swing in it stays below this share of its gate.
const QUIET_RANGE: f64 = 0.3;
/// The local means on the two sides of a joint may differ by at most this share of the gate
/// (slow drift); with QUIET_RANGE this bounds any cycle formed across a joint by 0.9 gate.
const MAX_STEP: f64 = 0.3;
/// A cut point must have every channel within this share of its gate from its window's mean.
const NEAR_MEAN: f64 = 0.15;

/// Runs `f` on every item, the items split into contiguous runs over the machine's cores
/// (channels are independent in counting, so each core takes a share of them; the calling
/// thread works one share itself). Few items or one core: in this thread.
pub(crate) fn par_each<T: Send>(items: &mut [T], f: impl Fn(&mut T) + Sync) {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let nt = cores.min(items.len());
    if nt <= 1 {
        items.iter_mut().for_each(f);
        return;
    }
    let per = items.len().div_ceil(nt);
    std::thread::scope(|s| {
        let mut runs = items.chunks_mut(per);
        let first = runs.next().expect("at least one item");
        for run in runs {
            let f = &f;
            s.spawn(move || run.iter_mut().for_each(f));
        }
        first.iter_mut().for_each(&f);
    });
}

/// How a channel's range threshold is set.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Threshold {
    /// Absolute range, in the channel's unit.
    Range(f64),
    /// The cut-off range of the channel's S-N curve (stress channels).
    Cutoff,
    /// This fraction of the channel's largest cycle range.
    Fraction(f64),
    /// The largest range S* such that the cycles with range ≥ S* hold at least this fraction of
    /// the pseudo-damage Σ n·S^m (m = the channel's `pseudo_m`).
    PseudoDamage(f64),
}

/// One channel's gate and damage model.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelGate {
    pub tensile: Threshold,
    /// Threshold for cycles with compressive (negative) mean; `None` = the tensile one.
    pub compressive: Option<Threshold>,
    /// S-N curve for damage (stress channels); `None` for acceleration / force channels.
    pub curve: Option<SnCurve>,
    /// Exponent of the pseudo-damage Σ n·S^m reported for every channel.
    pub pseudo_m: f64,
}

impl ChannelGate {
    /// A stress channel gated at its curve's cut-off.
    pub fn stress(curve: SnCurve) -> Self {
        ChannelGate { tensile: Threshold::Cutoff, compressive: None, curve: Some(curve), pseudo_m: 3.0 }
    }
    /// A channel without S-N curve gated by `t`, pseudo-damage exponent m.
    pub fn other(t: Threshold, m: f64) -> Self {
        ChannelGate { tensile: t, compressive: None, curve: None, pseudo_m: m }
    }
}

/// Splice and playback settings (seconds are converted with the record's dt).
#[derive(Debug, Clone, serde::Serialize)]
pub struct Options {
    /// Kept on each side of a retained turning point [s].
    pub guard_s: f64,
    /// Length of each fade at a joint [s].
    pub taper_s: f64,
    /// Width of the window in which each cut point is chosen [s].
    pub search_s: f64,
    /// How far into a gap the search windows may move to find quiet data [s].
    pub reach_s: f64,
    /// Repeats of the compressed drive on the rig (for the test time).
    pub repeats: f64,
    /// Playback speed factor (1 = real time; < 1 = time-stretched).
    pub speed: f64,
}

impl Default for Options {
    fn default() -> Self {
        Options { guard_s: 0.02, taper_s: 0.02, search_s: 0.05, reach_s: 5.0, repeats: 1.0, speed: 1.0 }
    }
}

/// Per-channel result.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ChannelReport {
    pub name: String,
    pub unit: String,
    /// Resolved thresholds (range, channel unit).
    pub threshold_tensile: f64,
    pub threshold_compressive: f64,
    pub cycles_before: f64,
    pub cycles_retained: f64,
    pub cycles_after: f64,
    /// Miner damage on the channel's curve (None without a curve).
    pub damage_before: Option<f64>,
    pub damage_after: Option<f64>,
    pub retention: Option<f64>,
    /// The same with the curve's first slope continued (no knee, no cut-off): the conservative
    /// single-slope reading (m = 3 for EN 1993 / IIW curves).
    pub retention_single_slope: Option<f64>,
    pub pseudo_m: f64,
    pub pseudo_before: f64,
    pub pseudo_after: f64,
    pub pseudo_retention: f64,
    pub max_before: f64,
    pub max_after: f64,
    pub min_before: f64,
    pub min_after: f64,
    pub rms_before: f64,
    pub rms_after: f64,
    /// rms_after / rms_before − 1.
    pub rms_change: f64,
}

/// A kept stretch: input samples [in_start, in_end) appear at output sample `out_start`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct Segment {
    pub in_start: u64,
    pub in_end: u64,
    pub out_start: u64,
}

#[derive(Debug, Clone, serde::Serialize)]
pub struct Report {
    pub channels: Vec<ChannelReport>,
    pub dt: f64,
    pub samples_before: u64,
    pub samples_after: u64,
    pub duration_before_h: f64,
    pub duration_after_h: f64,
    /// duration_after / duration_before.
    pub ratio: f64,
    pub repeats: f64,
    pub speed: f64,
    /// repeats · duration_after / speed [h].
    pub test_time_h: f64,
    pub segments: Vec<Segment>,
}

/// Where compressed blocks go.
pub trait BlockSink {
    fn write_block(&mut self, block: &[&[f64]]) -> Result<(), FileError>;
}

impl BlockSink for crate::rpc3::Rpc3Writer {
    fn write_block(&mut self, block: &[&[f64]]) -> Result<(), FileError> {
        crate::rpc3::Rpc3Writer::write_block(self, block)
    }
}
impl BlockSink for crate::csvfile::CsvWriter {
    fn write_block(&mut self, block: &[&[f64]]) -> Result<(), FileError> {
        crate::csvfile::CsvWriter::write_block(self, block)
    }
}
/// Collects into memory.
impl BlockSink for Vec<Vec<f64>> {
    fn write_block(&mut self, block: &[&[f64]]) -> Result<(), FileError> {
        if self.len() != block.len() {
            self.resize(block.len(), Vec::new());
        }
        for (d, b) in self.iter_mut().zip(block) {
            d.extend_from_slice(b);
        }
        Ok(())
    }
}

/// Discards blocks (only the report is wanted).
pub struct NullSink;
impl BlockSink for NullSink {
    fn write_block(&mut self, _: &[&[f64]]) -> Result<(), FileError> {
        Ok(())
    }
}

/// Running max/min/Σx² of a channel.
#[derive(Debug, Clone, Copy)]
struct Stats {
    max: f64,
    min: f64,
    sq: f64,
    n: u64,
}
impl Stats {
    fn new() -> Self {
        Stats { max: f64::NEG_INFINITY, min: f64::INFINITY, sq: 0.0, n: 0 }
    }
    fn add(&mut self, x: &[f64]) {
        // Σx² in sample order, one running sum: the same bits however the record is split
        // into blocks (a per-block partial sum made the RMS depend on the block sizes).
        let mut s = self.sq;
        for &v in x {
            self.max = self.max.max(v);
            self.min = self.min.min(v);
            s += v * v;
        }
        self.sq = s;
        self.n += x.len() as u64;
    }
    fn rms(&self) -> f64 {
        if self.n == 0 {
            0.0
        } else {
            (self.sq / self.n as f64).sqrt()
        }
    }
}

/// Damage-side sinks of one channel: curve damage, single-slope damage, pseudo-damage.
struct DamageSinks {
    curve: Option<Damage>,
    single: Option<Damage>,
    pseudo: Damage,
    cycles: f64,
}

impl DamageSinks {
    fn new(g: &ChannelGate) -> Self {
        DamageSinks {
            curve: g.curve.as_ref().map(|c| Damage::new(c.clone(), None)),
            single: g.curve.as_ref().map(|c| Damage::new(c.with_rule(MinerRule::Elementary), None)),
            pseudo: Damage::new(SnCurve::basquin(1.0, 1.0, g.pseudo_m), None),
            cycles: 0.0,
        }
    }
    #[inline]
    fn add(&mut self, c: Cycle) {
        self.cycles += c.count;
        if let Some(d) = &mut self.curve {
            d.cycle(c);
        }
        if let Some(d) = &mut self.single {
            d.cycle(c);
        }
        self.pseudo.cycle(c);
    }
}

/// Pass-1 sink: damage before, and the turning points of retained cycles for each threshold set.
struct Pass1Sink<'a> {
    dmg: DamageSinks,
    /// (tensile, compressive) per threshold set.
    thr: &'a [(f64, f64)],
    keep: &'a mut [Vec<u64>],
    retained: Vec<f64>,
}

impl CycleSink for Pass1Sink<'_> {
    #[inline]
    fn cycle(&mut self, c: Cycle) {
        self.dmg.add(c);
        for (k, &(t, cmp)) in self.thr.iter().enumerate() {
            let th = if c.mean < 0.0 { cmp } else { t };
            if c.range >= th {
                self.keep[k].push(c.i_start);
                self.keep[k].push(c.i_end);
                self.retained[k] += c.count;
            }
        }
    }
}

/// Log-binned range distribution used to resolve Fraction and PseudoDamage thresholds.
struct RangeStats {
    max: f64,
    /// bin → Σ n·S^m; bin = floor(64·log2 S).
    bins: std::collections::BTreeMap<i32, f64>,
    m: f64,
}
impl CycleSink for RangeStats {
    fn cycle(&mut self, c: Cycle) {
        self.max = self.max.max(c.range);
        if c.range > 0.0 {
            let b = (64.0 * c.range.log2()).floor() as i32;
            *self.bins.entry(b).or_insert(0.0) += c.count * c.range.powf(self.m);
        }
    }
}

fn resolve(t: &Threshold, g: &ChannelGate, rs: Option<&RangeStats>, name: &str) -> Result<f64, String> {
    Ok(match t {
        Threshold::Range(r) => *r,
        Threshold::Cutoff => g
            .curve
            .as_ref()
            .and_then(|c| c.cutoff)
            .ok_or_else(|| format!("channel {name}: gate 'cutoff' needs an S-N curve with a cut-off"))?,
        Threshold::Fraction(f) => f * rs.expect("range stats computed").max,
        Threshold::PseudoDamage(keep) => {
            let rs = rs.expect("range stats computed");
            let total: f64 = rs.bins.values().sum();
            let mut acc = 0.0;
            let mut thr = 0.0;
            // From the largest bin down until `keep` of the total is held; the threshold is the
            // lower edge of the last bin needed (conservative: a little more is kept).
            for (&b, &v) in rs.bins.iter().rev() {
                acc += v;
                thr = (b as f64 / 64.0).exp2();
                if acc >= keep * total {
                    break;
                }
            }
            thr
        }
    })
}

pub use crate::history::Opener;

fn check_channels(src: &dyn BlockSource, n: usize) -> Result<(), FileError> {
    if src.channels().len() != n {
        return Err(FileError::Invalid {
            path: String::new(),
            msg: format!("{} gates for {} channels", n, src.channels().len()),
        });
    }
    Ok(())
}

/// Result of the counting pass.
struct Counted {
    channels: Vec<ChannelInfo>,
    dt: f64,
    n: u64,
    thresholds: Vec<Vec<(f64, f64)>>,
    keep: Vec<Vec<u64>>,
    retained: Vec<Vec<f64>>,
    dmg: Vec<DamageSinks>,
    stats: Vec<Stats>,
}

/// Pass 1 (and pass 0 when a gate depends on the range distribution). `sets[k][c]` overrides
/// channel c's tensile threshold in threshold set k (None = the gate's own).
fn count_pass(open: &mut Opener, gates: &[ChannelGate], sets: &[Vec<Option<f64>>]) -> Result<Counted, FileError> {
    let nch = gates.len();
    let needs_stats = gates.iter().any(|g| {
        let f = |t: &Threshold| matches!(t, Threshold::Fraction(_) | Threshold::PseudoDamage(_));
        f(&g.tensile) || g.compressive.as_ref().is_some_and(f)
    });
    let mut block = vec![Vec::new(); nch];
    let mut rs: Vec<Option<RangeStats>> = (0..nch).map(|_| None).collect();
    if needs_stats {
        let mut src = open()?;
        check_channels(src.as_ref(), nch)?;
        let mut lanes: Vec<(Counter, RangeStats, Vec<f64>)> = gates
            .iter()
            .map(|g| (Counter::new(0.0), RangeStats { max: 0.0, bins: Default::default(), m: g.pseudo_m }, Vec::new()))
            .collect();
        while src.read_block(&mut block, BLOCK)? > 0 {
            for (l, b) in lanes.iter_mut().zip(block.iter_mut()) {
                std::mem::swap(&mut l.2, b);
            }
            par_each(&mut lanes, |(k, s, x)| k.push(x, s));
            for (l, b) in lanes.iter_mut().zip(block.iter_mut()) {
                std::mem::swap(&mut l.2, b);
            }
        }
        for (c, (k, mut s, _)) in lanes.into_iter().enumerate() {
            k.finish(Residue::Half, &mut s);
            rs[c] = Some(s);
        }
    }
    let mut src = open()?;
    check_channels(src.as_ref(), nch)?;
    let channels = src.channels().to_vec();
    let dt = src.dt();
    // thresholds[c][k] = (tensile, compressive)
    let mut thresholds: Vec<Vec<(f64, f64)>> = Vec::with_capacity(nch);
    for (c, g) in gates.iter().enumerate() {
        let name = &channels[c].name;
        let err = |m: String| FileError::Invalid { path: String::new(), msg: m };
        let t = resolve(&g.tensile, g, rs[c].as_ref(), name).map_err(err)?;
        let cmp = match &g.compressive {
            Some(x) => resolve(x, g, rs[c].as_ref(), name).map_err(err)?,
            None => t,
        };
        thresholds.push(
            sets.iter()
                .map(|s| match s[c] {
                    Some(v) => (v, if g.compressive.is_some() { cmp.max(v) } else { v }),
                    None => (t, cmp),
                })
                .collect(),
        );
    }
    let nsets = sets.len();
    let mut keep: Vec<Vec<Vec<u64>>> = (0..nch).map(|_| vec![Vec::new(); nsets]).collect();
    let mut sinks: Vec<Pass1Sink> = Vec::with_capacity(nch);
    for ((g, thr), kp) in gates.iter().zip(&thresholds).zip(keep.iter_mut()) {
        sinks.push(Pass1Sink { dmg: DamageSinks::new(g), thr, keep: kp, retained: vec![0.0; nsets] });
    }
    let mut lanes: Vec<(Counter, Pass1Sink, Stats, Vec<f64>)> =
        sinks.into_iter().map(|s| (Counter::new(0.0), s, Stats::new(), Vec::new())).collect();
    let mut n = 0u64;
    loop {
        let got = src.read_block(&mut block, BLOCK)?;
        if got == 0 {
            break;
        }
        n += got as u64;
        for (l, b) in lanes.iter_mut().zip(block.iter_mut()) {
            std::mem::swap(&mut l.3, b);
        }
        par_each(&mut lanes, |(k, s, st, x)| {
            k.push(x, s);
            st.add(x);
        });
        for (l, b) in lanes.iter_mut().zip(block.iter_mut()) {
            std::mem::swap(&mut l.3, b);
        }
    }
    let mut dmg = Vec::with_capacity(nch);
    let mut retained = Vec::with_capacity(nch);
    let mut stats = Vec::with_capacity(nch);
    for (k, mut s, st, _) in lanes {
        k.finish(Residue::Half, &mut s);
        dmg.push(s.dmg);
        retained.push(s.retained);
        stats.push(st);
    }
    // Merge the channels' turning points per set: keep[k] = sorted unique indices.
    let mut merged: Vec<Vec<u64>> = Vec::with_capacity(nsets);
    for k in 0..nsets {
        let mut v: Vec<u64> = Vec::new();
        for ch in keep.iter_mut() {
            v.append(&mut ch[k]);
        }
        if n > 0 {
            v.push(0);
            v.push(n - 1);
        }
        v.sort_unstable();
        v.dedup();
        merged.push(v);
    }
    Ok(Counted { channels, dt, n, thresholds, keep: merged, retained, dmg, stats })
}

/// Keep intervals [s, e) from the retained indices and the guard.
fn keep_intervals(idx: &[u64], guard: u64, n: u64) -> Vec<(u64, u64)> {
    let mut out: Vec<(u64, u64)> = Vec::new();
    for &i in idx {
        let (s, e) = (i.saturating_sub(guard), (i + guard + 1).min(n));
        match out.last_mut() {
            Some(l) if s <= l.1 => l.1 = l.1.max(e),
            _ => out.push((s, e)),
        }
    }
    out
}

/// A planned deletion: samples [p, q) go; μ per channel is the joint level.
#[derive(Debug, Clone)]
struct Cut {
    p: u64,
    q: u64,
    mu: Vec<f64>,
}

/// Pass 2: chooses the cut points of every candidate gap from the samples near its ends. The
/// search windows (w = t + s samples) start at the gap's ends and step inward by s, at most
/// `reach` samples, until they are quiet.
fn plan_pass(
    open: &mut Opener,
    gaps: &[(u64, u64)],
    t: u64,
    s: u64,
    reach: u64,
    scale: &[f64],
) -> Result<Vec<Cut>, FileError> {
    let mut src = open()?;
    let nch = scale.len();
    let w = (t + s) as usize;
    let ext = w as u64 + reach;
    // Only the ends of the gaps are looked at.
    let mut wanted: Vec<(u64, u64)> = Vec::with_capacity(2 * gaps.len());
    for &(a, b) in gaps {
        for r in [(a, (a + ext).min(b)), (b.saturating_sub(ext).max(a), b)] {
            match wanted.last_mut() {
                Some(l) if r.0 <= l.1 => l.1 = l.1.max(r.1),
                _ => wanted.push(r),
            }
        }
    }
    src.want_only(&wanted);
    let mut block = vec![Vec::new(); nch];
    let mut pos = 0u64;
    let mut cuts = Vec::with_capacity(gaps.len());
    // Buffers of the gap being handled: left [a, a+ext), right [b-ext, b), clipped to the gap.
    let mut left: Vec<Vec<f64>> = vec![Vec::with_capacity(ext as usize); nch];
    let mut right: Vec<Vec<f64>> = vec![Vec::with_capacity(ext as usize); nch];
    let mut g = 0usize;
    let copy = |buf: &mut Vec<Vec<f64>>, block: &[Vec<f64>], from: u64, to: u64, pos: u64, got: usize| {
        let lo = from.max(pos);
        let hi = to.min(pos + got as u64);
        if lo < hi {
            for (b, x) in buf.iter_mut().zip(block) {
                b.extend_from_slice(&x[(lo - pos) as usize..(hi - pos) as usize]);
            }
        }
    };
    let quiet = |buf: &[Vec<f64>], o: usize| {
        (0..nch).all(|c| {
            let (lo, hi) =
                buf[c][o..o + w].iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| (l.min(v), h.max(v)));
            hi - lo < QUIET_RANGE * scale[c]
        })
    };
    loop {
        let got = src.read_block(&mut block, BLOCK)?;
        if got == 0 {
            break;
        }
        while g < gaps.len() {
            let (a, b) = gaps[g];
            let (l_to, r_from) = ((a + ext).min(b), b.saturating_sub(ext).max(a));
            copy(&mut left, &block, a, l_to, pos, got);
            copy(&mut right, &block, r_from, b, pos, got);
            if (right[0].len() as u64) < b - r_from {
                break; // the rest of this gap is in later blocks
            }
            let (nl, nr) = (left[0].len(), right[0].len());
            let score = |win: &[Vec<f64>], o: usize, k: usize, mu: &[f64]| -> f64 {
                (0..nch).map(|c| (win[c][o + k] - mu[c]).abs() / scale[c]).fold(0.0, f64::max)
            };
            let mean = |win: &[Vec<f64>], o: usize| -> Vec<f64> {
                win.iter().map(|x| x[o..o + w].iter().sum::<f64>() / w as f64).collect()
            };
            // Candidate windows start on the record's grid of s samples (not relative to the gap
            // end), so a gap that grows a little at a higher threshold sees the same windows.
            let first_on_grid = |from: u64| ((s - from % s) % s) as usize;
            // Left: every quiet window with a sample p near its mean μ in its last s samples (the
            // fade-out [p−t, p) lies inside it); p is the earliest such sample.
            let lefts: Vec<(u64, u64, Vec<f64>)> = (first_on_grid(a)..)
                .step_by(s as usize)
                .take_while(|o| o + w <= nl)
                .filter(|&o| quiet(&left, o))
                .filter_map(|o| {
                    let mu = mean(&left, o);
                    let pk = (t as usize..w).find(|&k| score(&left, o, k, &mu) <= NEAR_MEAN)?;
                    Some((a + o as u64, a + (o + pk) as u64, mu))
                })
                .collect();
            // Right: every quiet window with a sample q near its mean in its first s+1 samples
            // (the fade-in [q, q+t) lies inside it); q is the latest such sample.
            let rights: Vec<(u64, u64, Vec<f64>)> = (first_on_grid(r_from)..)
                .step_by(s as usize)
                .take_while(|o| o + w <= nr)
                .filter(|&o| quiet(&right, o))
                .filter_map(|o| {
                    let mu = mean(&right, o);
                    let qk = (0..=s as usize).rev().find(|&k| score(&right, o, k, &mu) <= NEAR_MEAN)?;
                    Some((r_from + o as u64, r_from + (o + qk) as u64, mu))
                })
                .collect();
            // The pair that deletes most among those whose means differ by at most MAX_STEP on
            // every channel and whose windows do not overlap. Trying every pair (not only the
            // first quiet window from each end) matters: the first quiet window after a retained
            // event may still sit on the event's decaying tail, its mean off the level the record
            // returns to; taking it and giving up when no right window matches it kept whole
            // gaps, and more of them at higher thresholds, where the tail counts as quiet sooner.
            let mut best: Option<(u64, u64, usize)> = None;
            for (li, (l0, p, mu)) in lefts.iter().enumerate() {
                for (r0, q, mur) in &rights {
                    let fits = l0 + w as u64 <= *r0;
                    if fits
                        && best.is_none_or(|(bp, bq, _)| q - p > bq - bp)
                        && (0..nch).all(|c| (mur[c] - mu[c]).abs() <= MAX_STEP * scale[c])
                    {
                        best = Some((*p, *q, li));
                    }
                }
            }
            if let Some((p, q, li)) = best {
                cuts.push(Cut { p, q, mu: lefts[li].2.clone() });
            }
            left.iter_mut().for_each(Vec::clear);
            right.iter_mut().for_each(Vec::clear);
            g += 1;
        }
        pos += got as u64;
    }
    Ok(cuts)
}

/// Raised-cosine weight: 0 at the joint, 1 at `t` samples from it. `k` = 1..=t.
#[inline]
fn fade(k: u64, t: u64) -> f64 {
    0.5 * (1.0 - (std::f64::consts::PI * k as f64 / t as f64).cos())
}

/// Pass 3: writes the kept samples with fades, counts them again. Kept runs are copied as
/// slices; only the 2·t samples of each joint are computed one by one; the recount runs over
/// the channels in parallel.
fn write_pass(
    open: &mut Opener,
    cuts: &[Cut],
    t: u64,
    gates: &[ChannelGate],
    out: &mut dyn BlockSink,
) -> Result<(Vec<DamageSinks>, Vec<Stats>, Vec<Segment>, u64), FileError> {
    let mut src = open()?;
    // Only the samples outside the cuts are written.
    let mut wanted: Vec<(u64, u64)> = Vec::with_capacity(cuts.len() + 1);
    let mut from = 0u64;
    for c in cuts {
        if c.p > from {
            wanted.push((from, c.p));
        }
        from = c.q;
    }
    wanted.push((from, u64::MAX));
    src.want_only(&wanted);
    let nch = gates.len();
    let mut block = vec![Vec::new(); nch];
    // Per channel: counter, damage sinks, stats, output block.
    let mut lanes: Vec<(Counter, DamageSinks, Stats, Vec<f64>)> = gates
        .iter()
        .map(|g| (Counter::new(0.0), DamageSinks::new(g), Stats::new(), Vec::with_capacity(BLOCK)))
        .collect();
    let mut segs: Vec<Segment> = Vec::new();
    let mut pos = 0u64;
    let mut out_n = 0u64;
    let mut ci = 0usize; // next cut whose fade-in has not ended
    loop {
        let got = src.read_block(&mut block, BLOCK)?;
        if got == 0 {
            break;
        }
        let end = pos + got as u64;
        lanes.iter_mut().for_each(|l| l.3.clear());
        let mut i = pos;
        while i < end {
            while ci < cuts.len() && i >= cuts[ci].q + t {
                ci += 1;
            }
            // The run [i, run_end) is kept as it is, faded (weight w toward μ), or deleted.
            let (run_end, fade_to): (u64, Option<(&[f64], f64)>) = match cuts.get(ci) {
                None => (end, None),
                Some(c) if i + t < c.p => (end.min(c.p - t), None),
                Some(c) if i < c.p => (i + 1, Some((&c.mu, fade(c.p - i, t)))),
                Some(c) if i < c.q => {
                    i = end.min(c.q);
                    continue;
                }
                Some(c) => (i + 1, Some((&c.mu, fade(i - c.q + 1, t)))),
            };
            let (lo, hi) = ((i - pos) as usize, (run_end - pos) as usize);
            for (c, (l, b)) in lanes.iter_mut().zip(&block).enumerate() {
                match fade_to {
                    None => l.3.extend_from_slice(&b[lo..hi]),
                    Some((mu, w)) => l.3.push(mu[c] + w * (b[lo] - mu[c])),
                }
            }
            match segs.last_mut() {
                Some(s) if s.in_end == i => s.in_end = run_end,
                _ => segs.push(Segment { in_start: i, in_end: run_end, out_start: out_n }),
            }
            out_n += run_end - i;
            i = run_end;
        }
        par_each(&mut lanes, |(k, d, st, x)| {
            k.push(x, &mut FnSinkRef(d));
            st.add(x);
        });
        if !lanes[0].3.is_empty() {
            let refs: Vec<&[f64]> = lanes.iter().map(|l| l.3.as_slice()).collect();
            out.write_block(&refs)?;
        }
        pos = end;
    }
    let mut dmg = Vec::with_capacity(nch);
    let mut stats = Vec::with_capacity(nch);
    for (k, mut d, st, _) in lanes {
        k.finish(Residue::Half, &mut FnSinkRef(&mut d));
        dmg.push(d);
        stats.push(st);
    }
    Ok((dmg, stats, segs, out_n))
}

struct FnSinkRef<'a>(&'a mut DamageSinks);
impl CycleSink for FnSinkRef<'_> {
    #[inline]
    fn cycle(&mut self, c: Cycle) {
        self.0.add(c)
    }
}

fn samples(sec: f64, dt: f64) -> u64 {
    (sec / dt).round().max(1.0) as u64
}

/// The deletable gaps between keep intervals.
fn gaps_of(keep: &[(u64, u64)], t: u64, s: u64) -> Vec<(u64, u64)> {
    keep.windows(2).map(|w| (w[0].1, w[1].0)).filter(|&(a, b)| b - a > 2 * (t + s)).collect()
}

/// Compresses a re-openable record into `out` and reports.
pub fn compress_stream(
    open: &mut Opener,
    gates: &[ChannelGate],
    opts: &Options,
    out: &mut dyn BlockSink,
) -> Result<Report, FileError> {
    let nch = gates.len();
    let counted = count_pass(open, gates, &[vec![None; nch]])?;
    let dt = counted.dt;
    let (g, t, s) = (samples(opts.guard_s, dt), samples(opts.taper_s, dt), samples(opts.search_s, dt));
    let keep = keep_intervals(&counted.keep[0], g, counted.n);
    let gaps = gaps_of(&keep, t, s);
    let scale: Vec<f64> = counted.thresholds.iter().map(|v| v[0].0.min(v[0].1).max(f64::MIN_POSITIVE)).collect();
    let cuts = plan_pass(open, &gaps, t, s, samples(opts.reach_s, dt), &scale)?;
    let (after, stats_after, segments, n_after) = write_pass(open, &cuts, t, gates, out)?;
    let ratio_of = |a: Option<&Damage>, b: Option<&Damage>| match (a, b) {
        (Some(a), Some(b)) => Some(if a.total() > 0.0 { b.total() / a.total() } else { f64::NAN }),
        _ => None,
    };
    let channels = (0..nch)
        .map(|c| {
            let (b, a) = (&counted.dmg[c], &after[c]);
            let (sb, sa) = (&counted.stats[c], &stats_after[c]);
            ChannelReport {
                name: counted.channels[c].name.clone(),
                unit: counted.channels[c].unit.clone(),
                threshold_tensile: counted.thresholds[c][0].0,
                threshold_compressive: counted.thresholds[c][0].1,
                cycles_before: b.cycles,
                cycles_retained: counted.retained[c][0],
                cycles_after: a.cycles,
                damage_before: b.curve.as_ref().map(Damage::total),
                damage_after: a.curve.as_ref().map(Damage::total),
                retention: ratio_of(b.curve.as_ref(), a.curve.as_ref()),
                retention_single_slope: ratio_of(b.single.as_ref(), a.single.as_ref()),
                pseudo_m: gates[c].pseudo_m,
                pseudo_before: b.pseudo.total(),
                pseudo_after: a.pseudo.total(),
                pseudo_retention: a.pseudo.total() / b.pseudo.total(),
                max_before: sb.max,
                max_after: sa.max,
                min_before: sb.min,
                min_after: sa.min,
                rms_before: sb.rms(),
                rms_after: sa.rms(),
                rms_change: sa.rms() / sb.rms() - 1.0,
            }
        })
        .collect();
    let hb = counted.n as f64 * dt / 3600.0;
    let ha = n_after as f64 * dt / 3600.0;
    Ok(Report {
        channels,
        dt,
        samples_before: counted.n,
        samples_after: n_after,
        duration_before_h: hb,
        duration_after_h: ha,
        ratio: ha / hb,
        repeats: opts.repeats,
        speed: opts.speed,
        test_time_h: opts.repeats * ha / opts.speed,
        segments,
    })
}

/// Compresses an in-memory history.
pub fn compress(th: &TimeHistory, gates: &[ChannelGate], opts: &Options) -> Result<(TimeHistory, Report), FileError> {
    let mut out: Vec<Vec<f64>> = vec![Vec::new(); th.channels.len()];
    let mut open = || -> Result<Box<dyn BlockSource + '_>, FileError> { Ok(Box::new(MemorySource::new(th))) };
    let rep = compress_stream(&mut open, gates, opts, &mut out)?;
    Ok((TimeHistory { dt: th.dt, channels: th.channels.clone(), data: out }, rep))
}

/// One row of the threshold sweep (the layout of the paper's Table 2).
#[derive(Debug, Clone, serde::Serialize)]
pub struct SweepRow {
    pub threshold: f64,
    pub before_h: f64,
    pub after_h: f64,
    pub ratio: f64,
    pub test_time_h: f64,
}

/// Compressed duration for each threshold applied to every stress channel (channels with a
/// curve; the others keep their gates). One counting pass for all thresholds, one cut-planning
/// pass per threshold.
pub fn sweep(
    open: &mut Opener,
    gates: &[ChannelGate],
    opts: &Options,
    thresholds: &[f64],
) -> Result<Vec<SweepRow>, FileError> {
    let sets: Vec<Vec<Option<f64>>> =
        thresholds.iter().map(|&t| gates.iter().map(|g| g.curve.as_ref().map(|_| t)).collect()).collect();
    let counted = count_pass(open, gates, &sets)?;
    let dt = counted.dt;
    let (g, t, s) = (samples(opts.guard_s, dt), samples(opts.taper_s, dt), samples(opts.search_s, dt));
    let mut rows = Vec::new();
    for (k, &thr) in thresholds.iter().enumerate() {
        let keep = keep_intervals(&counted.keep[k], g, counted.n);
        let gaps = gaps_of(&keep, t, s);
        let scale: Vec<f64> = counted.thresholds.iter().map(|v| v[k].0.min(v[k].1).max(f64::MIN_POSITIVE)).collect();
        let cuts = plan_pass(open, &gaps, t, s, samples(opts.reach_s, dt), &scale)?;
        let removed: u64 = cuts.iter().map(|c| c.q - c.p).sum();
        let hb = counted.n as f64 * dt / 3600.0;
        let ha = (counted.n - removed) as f64 * dt / 3600.0;
        rows.push(SweepRow {
            threshold: thr,
            before_h: hb,
            after_h: ha,
            ratio: ha / hb,
            test_time_h: opts.repeats * ha / opts.speed,
        });
    }
    Ok(rows)
}

/// The sweep as a text table in the layout of the paper's Table 2.
pub fn sweep_table(rows: &[SweepRow]) -> String {
    let mut s = String::from(
        "| Threshold of Compression | Before Compression/h | After Compression/h | Compression Ratio % | Time of Experiment/h |\n\
         |---|---|---|---|---|\n",
    );
    for r in rows {
        s.push_str(&format!(
            "| {:.1} | {:.3} | {:.3} | {:.2}% | {:.1} |\n",
            r.threshold,
            r.before_h,
            r.after_h,
            100.0 * r.ratio,
            r.test_time_h
        ));
    }
    s
}

impl Threshold {
    /// Parses a gate spec: `cutoff`, `range:X`, `fraction:F` (0 < F ≤ 1) or `pseudo:F` (share of
    /// Σ n·S^m kept, 0 < F ≤ 1).
    pub fn parse(spec: &str) -> Result<Threshold, String> {
        let s = spec.trim();
        if s == "cutoff" {
            return Ok(Threshold::Cutoff);
        }
        let (k, v) = s
            .split_once(':')
            .ok_or_else(|| format!("gate '{spec}': expected cutoff, range:X, fraction:F or pseudo:F"))?;
        let x: f64 = v.trim().parse().map_err(|_| format!("gate '{spec}': '{v}' is not a number"))?;
        match k.trim() {
            "range" if x >= 0.0 && x.is_finite() => Ok(Threshold::Range(x)),
            "fraction" if x > 0.0 && x <= 1.0 => Ok(Threshold::Fraction(x)),
            "pseudo" if x > 0.0 && x <= 1.0 => Ok(Threshold::PseudoDamage(x)),
            "range" | "fraction" | "pseudo" => Err(format!("gate '{spec}': value {x} out of range")),
            _ => Err(format!("gate '{spec}': unknown kind '{k}' (cutoff, range, fraction, pseudo)")),
        }
    }
}
