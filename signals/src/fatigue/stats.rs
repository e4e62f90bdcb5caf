//! Rainflow statistics per channel (`railrig rainflow`): full and half cycles, Σ count,
//! largest range, Σ n·S³ and Σ n·S⁵, a range histogram and the largest cycles.
//!
//! The histogram's default bin is the channel's value range / 50, known only at the end of the
//! record. The ranges are kept meanwhile (8 bytes a cycle, up to `RANGE_BUFFER` cycles over all
//! channels) and binned at the end, so one pass over the file does; a longer record is counted a
//! second time for its histogram.
use super::count;
use crate::error::FileError;
use crate::history::Opener;
use crate::rainflow::{Cycle, CycleSink, Residue};
use std::collections::BinaryHeap;

/// Cycles whose ranges are kept for the default histogram bin (64 MB).
const RANGE_BUFFER: usize = 1 << 23;

/// Most bins a histogram may have (8 MB a channel): a bin width so small against the ranges that it needs
/// more is refused, as is a range that is not finite (samples spanning more than an f64 holds).
pub const MAX_HISTOGRAM_BINS: usize = 1 << 20;

/// Histogram bin width.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Bin {
    /// In the channel's unit.
    Width(f64),
    /// The channel's value range / 50 (1 for a constant channel).
    Auto,
}

/// How `rainflow` counts and what it keeps.
#[derive(Debug, Clone, Copy)]
pub struct RainflowOptions {
    /// Hysteresis gate in the channel's unit (≥ 0).
    pub gate: f64,
    pub residue: Residue,
    pub bin: Bin,
    /// Number of largest cycles kept.
    pub largest: usize,
}

/// One channel's statistics.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelStats {
    pub full: u64,
    pub half: u64,
    /// Σ count (full = 1, half = 0.5).
    pub cycles: f64,
    pub max_range: f64,
    /// Σ count·range³ and Σ count·range⁵ (each power to the last bit, compensated sums).
    pub sum_n_s3: f64,
    pub sum_n_s5: f64,
    pub bin_width: f64,
    /// `histogram[k]`: Σ count of the ranges in ((k−1)·w, k·w].
    pub histogram: Vec<f64>,
    /// The largest cycles, by range, largest first.
    pub largest: Vec<Cycle>,
}

/// Result of `rainflow`: `channels[k]` belongs to channel `sel[k]`.
#[derive(Debug, Clone, PartialEq)]
pub struct RainflowResult {
    pub dt: f64,
    pub samples: u64,
    pub channels: Vec<ChannelStats>,
}

/// Cycles ordered by range, for a min-heap of the largest ones.
#[derive(Clone)]
struct ByRange(Cycle);
impl PartialEq for ByRange {
    fn eq(&self, o: &Self) -> bool {
        self.0.range == o.0.range
    }
}
impl Eq for ByRange {}
impl PartialOrd for ByRange {
    fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for ByRange {
    fn cmp(&self, o: &Self) -> std::cmp::Ordering {
        o.0.range.total_cmp(&self.0.range) // reversed: the heap's top is the smallest
    }
}

/// The `keep` largest cycles: a binary min-heap (push, then pop the smallest when over).
/// Most cycles are smaller than every kept one; for them push + pop usually leaves the heap as
/// it was, and then they are skipped. "Usually": with equal ranges in the heap, push + pop may
/// reorder it, which decides among equal ranges later, so whether a skip is exact is tested on
/// a copy (with a probe below every kept range, which takes the same path as any such cycle)
/// each time the heap changes.
struct Largest {
    heap: BinaryHeap<ByRange>,
    keep: usize,
    /// Smallest kept range, valid when the heap is full.
    floor: f64,
    /// Push + pop of a cycle below `floor` leaves `heap` unchanged.
    skip_exact: bool,
}

impl Largest {
    fn new(keep: usize) -> Self {
        Largest { heap: BinaryHeap::new(), keep, floor: f64::INFINITY, skip_exact: false }
    }

    #[inline(always)]
    fn cycle(&mut self, c: Cycle) {
        if self.keep == 0 || (self.skip_exact && c.range.total_cmp(&self.floor).is_lt()) {
            return;
        }
        self.insert(c);
    }

    /// A cycle that may belong among the largest (out of line: the counter's loop stays small).
    #[inline(never)]
    fn insert(&mut self, c: Cycle) {
        self.heap.push(ByRange(c));
        if self.heap.len() > self.keep {
            self.heap.pop();
        }
        if self.heap.len() == self.keep {
            self.floor = self.heap.peek().map_or(f64::INFINITY, |b| b.0.range);
            let mut probe = self.heap.clone();
            probe.push(ByRange(Cycle { range: f64::NEG_INFINITY, mean: 0.0, count: 0.0, i_start: 0, i_end: 0 }));
            probe.pop();
            self.skip_exact = probe.as_slice().iter().zip(self.heap.as_slice()).all(|(a, b)| same(&a.0, &b.0));
        }
    }

    fn into_sorted(self) -> Vec<Cycle> {
        let mut v: Vec<Cycle> = self.heap.into_iter().map(|b| b.0).collect();
        v.sort_by(|x, y| y.range.total_cmp(&x.range));
        v
    }
}

fn same(a: &Cycle, b: &Cycle) -> bool {
    a.range.to_bits() == b.range.to_bits()
        && a.mean.to_bits() == b.mean.to_bits()
        && a.count.to_bits() == b.count.to_bits()
        && (a.i_start, a.i_end) == (b.i_start, b.i_end)
}

/// Σ count·S^m for m = 3 and 5, each term S^m rounded once (a double-double product, so the term
/// is the power to the last bit) and the terms summed with Neumaier's compensation.
#[derive(Debug, Clone, Copy, Default)]
struct PowerSums {
    s3: (f64, f64),
    s5: (f64, f64),
}

/// Veltkamp's split: a = hi + lo with 26-bit halves.
#[inline(always)]
fn split(a: f64) -> (f64, f64) {
    let c = 134_217_729.0 * a;
    let hi = c - (c - a);
    (hi, a - hi)
}

/// Dekker's exact product: a·b = p + e (where no term under- or overflows).
#[inline(always)]
fn two_prod(a: f64, b: f64) -> (f64, f64) {
    let p = a * b;
    let ((ah, al), (bh, bl)) = (split(a), split(b));
    (p, ((ah * bh - p) + ah * bl + al * bh) + al * bl)
}

/// The same product by a fused multiply-add: e = a·b − p rounded once, which is exact wherever
/// Dekker's is, so the two give the same bits there.
#[inline(always)]
fn two_prod_fused(a: f64, b: f64) -> (f64, f64) {
    let p = a * b;
    (p, a.mul_add(b, -p))
}

/// S³ and S⁵ of a range.
#[inline(always)]
fn cube_fifth(s: f64) -> (f64, f64) {
    if !(s > 1e-60 && s < 1e60) {
        // Where the error terms would under- or overflow (and for 0, NaN): the plain powers.
        return if s > 0.0 { (s.powf(3.0), s.powf(5.0)) } else { (0.0, 0.0) };
    }
    cube_fifth_with(s, two_prod)
}

/// S³ and S⁵ as double-double products, each rounded once at the end.
#[inline(always)]
fn cube_fifth_with(s: f64, two_prod: impl Fn(f64, f64) -> (f64, f64)) -> (f64, f64) {
    let (s2, e2) = two_prod(s, s);
    let (p3, q3) = two_prod(s2, s);
    let e3 = q3 + e2 * s;
    let (p5, q5) = two_prod(p3, s2);
    let e5 = q5 + (p3 * e2 + e3 * s2);
    (p3 + e3, p5 + e5)
}

/// The ranges whose powers `batch_powers` gives: there every error term of the products lies
/// far above the subnormals, where Dekker's and the fused product are both exact.
#[inline(always)]
fn batch_fits(s: f64) -> bool {
    s > 1e-30 && s < 1e60
}

/// `cube_fifth` of every range that `batch_fits` (anything for the others) in a branch-free
/// loop that vectorises (with fused products, four lanes at a time, where the CPU has AVX2 and
/// FMA).
fn batch_powers(ranges: &[f64], cube: &mut [f64], fifth: &mut [f64]) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
        // SAFETY: the CPU has both features.
        unsafe { batch_powers_fused(ranges, cube, fifth) };
        return;
    }
    for ((&s, p3), p5) in ranges.iter().zip(cube).zip(fifth) {
        (*p3, *p5) = cube_fifth_with(s, two_prod);
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn batch_powers_fused(ranges: &[f64], cube: &mut [f64], fifth: &mut [f64]) {
    for ((&s, p3), p5) in ranges.iter().zip(cube).zip(fifth) {
        (*p3, *p5) = cube_fifth_with(s, two_prod_fused);
    }
}

#[inline(always)]
fn neumaier(acc: &mut (f64, f64), d: f64) {
    let (sum, comp) = *acc;
    let t = sum + d;
    let c = if sum.abs() >= d.abs() { (sum - t) + d } else { (d - t) + sum };
    *acc = (t, comp + c);
}

impl PowerSums {
    /// Adds a batch of cycles (`ranges[i]` counted `counts[i]` times) in order: the powers of
    /// the whole batch first, then the two compensated sums.
    fn add(&mut self, ranges: &[f64], counts: &[f64]) {
        let (mut cube, mut fifth) = ([0.0; BATCH], [0.0; BATCH]);
        batch_powers(ranges, &mut cube, &mut fifth);
        for (i, (&s, &n)) in ranges.iter().zip(counts).enumerate() {
            let (p3, p5) = if batch_fits(s) { (cube[i], fifth[i]) } else { cube_fifth(s) };
            neumaier(&mut self.s3, n * p3);
            neumaier(&mut self.s5, n * p5);
        }
    }
}

#[inline]
fn bin_of(range: f64, w: f64) -> usize {
    let x = range / w;
    if (0.0..TWO_POW_52).contains(&x) {
        // ceil(x) without a call to libm's `ceil` (the baseline x86-64 target has no rounding
        // instruction); exact here, where the truncation t is an integer below 2^52.
        let t = x as i64;
        return (t + i64::from((t as f64) < x)) as usize;
    }
    x.ceil().max(0.0) as usize
}

const TWO_POW_52: f64 = 4_503_599_627_370_496.0;

/// The histogram of the kept ranges: whole and half cycles tallied per bin as integers, which
/// gives the same f64 sums as adding 1 and 0.5 (every partial sum is exact below 2^52) without
/// a chain of floating-point additions through memory.
fn bin_deferred(full: &[f64], half: &[f64], w: f64) -> Vec<f64> {
    let mut tally: Vec<[u64; 2]> = Vec::new();
    for (ranges, kind) in [(full, 0), (half, 1)] {
        for &r in ranges {
            let k = bin_of(r, w);
            if tally.len() <= k {
                tally.resize(k + 1, [0, 0]);
            }
            tally[k][kind] += 1;
        }
    }
    tally.iter().map(|&[f, h]| f as f64 + 0.5 * h as f64).collect()
}

fn add_to(hist: &mut Vec<f64>, k: usize, count: f64) {
    if hist.len() <= k {
        hist.resize(k + 1, 0.0);
    }
    hist[k] += count;
}

/// The histogram while counting: binned at once, or ranges kept until the bin is known.
enum Hist {
    Binned {
        w: f64,
        counts: Vec<f64>,
    },
    Deferred {
        full: Vec<f64>,
        half: Vec<f64>,
    },
    /// The buffer overflowed: a second pass bins.
    Later,
}

/// Cycles handed to the power sums and the histogram at a time.
const BATCH: usize = 256;

struct StatsSink<'a, E: CycleSink> {
    full: u64,
    half: u64,
    count: f64,
    max_range: f64,
    powers: PowerSums,
    hist: Hist,
    top: Largest,
    /// Ranges kept over all channels (shared budget).
    kept: &'a std::cell::Cell<usize>,
    buffer: usize,
    extra: &'a mut E,
    /// The first range that could not be binned (not finite, or past `MAX_HISTOGRAM_BINS` bins).
    unbinnable: Option<f64>,
    /// Cycles not yet in `powers` and `hist`, in record order. The counter's loop only appends
    /// here and `flush` works through a batch in a tight loop: in the counter's loop a branch
    /// mispredicts every few samples, which would discard the arithmetic of the powers queued
    /// behind it.
    batch_range: [f64; BATCH],
    batch_count: [f64; BATCH],
    batched: usize,
}

impl<E: CycleSink> StatsSink<'_, E> {
    /// Adds the batched cycles to the power sums and the histogram.
    #[inline(never)]
    fn flush(&mut self) {
        let n = std::mem::take(&mut self.batched);
        let (ranges, counts) = (&self.batch_range[..n], &self.batch_count[..n]);
        self.powers.add(ranges, counts);
        match &mut self.hist {
            Hist::Binned { w, counts: hist } => {
                for (&range, &count) in ranges.iter().zip(counts) {
                    if !range.is_finite() {
                        self.unbinnable.get_or_insert(range);
                    }
                    let k = bin_of(range, *w);
                    if k < MAX_HISTOGRAM_BINS {
                        add_to(hist, k, count)
                    } else {
                        self.unbinnable.get_or_insert(range);
                    }
                }
            }
            Hist::Deferred { full, half } => {
                note_unbinnable(&mut self.unbinnable, ranges);
                // As many as the budget shared by all channels still holds; the cycle that
                // finds it spent sends this channel to a second pass.
                let take = n.min(self.buffer - self.kept.get());
                self.kept.set(self.kept.get() + take);
                if counts[..take].iter().all(|&c| c == 1.0) {
                    full.extend_from_slice(&ranges[..take]);
                } else {
                    for (&range, &count) in ranges[..take].iter().zip(counts) {
                        if count == 1.0 {
                            full.push(range)
                        } else {
                            half.push(range)
                        }
                    }
                }
                if take < n {
                    self.hist = Hist::Later;
                }
            }
            Hist::Later => note_unbinnable(&mut self.unbinnable, ranges),
        }
    }
}

/// Keeps the first range that is not finite (unless one is kept already).
fn note_unbinnable(unbinnable: &mut Option<f64>, ranges: &[f64]) {
    if unbinnable.is_none() {
        *unbinnable = ranges.iter().copied().find(|r| !r.is_finite());
    }
}

impl<E: CycleSink> CycleSink for StatsSink<'_, E> {
    #[inline(always)]
    fn cycle(&mut self, c: Cycle) {
        if c.count == 1.0 {
            self.full += 1;
        } else {
            self.half += 1;
        }
        self.count += c.count;
        self.max_range = self.max_range.max(c.range);
        self.batch_range[self.batched] = c.range;
        self.batch_count[self.batched] = c.count;
        self.batched += 1;
        if self.batched == BATCH {
            self.flush();
        }
        self.top.cycle(c);
        self.extra.cycle(c);
    }
}

/// Only the histogram (the second pass of a long record with the default bin).
struct HistSink {
    w: f64,
    counts: Vec<f64>,
}

impl CycleSink for HistSink {
    #[inline]
    fn cycle(&mut self, c: Cycle) {
        add_to(&mut self.counts, bin_of(c.range, self.w), c.count);
    }
}

/// Running value range of a channel (NaN samples ignored).
fn extend_extremes(x: &[f64], lo: &mut f64, hi: &mut f64) {
    let (mut l, mut h) = ([*lo; 4], [*hi; 4]);
    let mut it = x.chunks_exact(4);
    for c in &mut it {
        for j in 0..4 {
            l[j] = if c[j] < l[j] { c[j] } else { l[j] };
            h[j] = if c[j] > h[j] { c[j] } else { h[j] };
        }
    }
    for &v in it.remainder() {
        l[0] = if v < l[0] { v } else { l[0] };
        h[0] = if v > h[0] { v } else { h[0] };
    }
    for j in 0..4 {
        *lo = if l[j] < *lo { l[j] } else { *lo };
        *hi = if h[j] > *hi { h[j] } else { *hi };
    }
}

/// Rainflow statistics of the channels `sel`; every cycle also goes to `extra[k]` (once, in
/// record order), e.g. a cycle table. One pass over the record, two for a long record with the
/// default bin (see the module doc).
pub fn rainflow<E: CycleSink>(
    open: &mut Opener,
    sel: &[usize],
    opts: &RainflowOptions,
    extra: &mut [E],
) -> Result<RainflowResult, FileError> {
    rainflow_buffered(open, sel, opts, extra, RANGE_BUFFER)
}

/// `rainflow` keeping at most `buffer` ranges for the default bin.
fn rainflow_buffered<E: CycleSink>(
    open: &mut Opener,
    sel: &[usize],
    opts: &RainflowOptions,
    extra: &mut [E],
    buffer: usize,
) -> Result<RainflowResult, FileError> {
    assert_eq!(sel.len(), extra.len(), "one extra sink per selected channel");
    let mut src = open()?;
    let dt = src.dt();
    let kept = std::cell::Cell::new(0usize);
    let mut sinks: Vec<StatsSink<E>> = extra
        .iter_mut()
        .map(|e| StatsSink {
            full: 0,
            half: 0,
            count: 0.0,
            max_range: 0.0,
            powers: PowerSums::default(),
            hist: match opts.bin {
                Bin::Width(w) => Hist::Binned { w, counts: Vec::new() },
                Bin::Auto => Hist::Deferred { full: Vec::new(), half: Vec::new() },
            },
            top: Largest::new(opts.largest),
            kept: &kept,
            buffer,
            extra: e,
            unbinnable: None,
            batch_range: [0.0; BATCH],
            batch_count: [0.0; BATCH],
            batched: 0,
        })
        .collect();
    let mut lo = vec![f64::INFINITY; sel.len()];
    let mut hi = vec![f64::NEG_INFINITY; sel.len()];
    let auto = opts.bin == Bin::Auto;
    let samples = count(src.as_mut(), sel, opts.gate, opts.residue, &mut sinks, |block, _| {
        if auto {
            for (k, &c) in sel.iter().enumerate() {
                extend_extremes(&block[c], &mut lo[k], &mut hi[k]);
            }
        }
    })?;
    let names: Vec<String> = sel.iter().map(|&c| src.channels()[c].name.clone()).collect();
    drop(src);
    for s in &mut sinks {
        s.flush();
    }
    for (s, name) in sinks.iter().zip(&names) {
        if let Some(r) = s.unbinnable {
            let why = match opts.bin {
                Bin::Width(w) if r.is_finite() => format!(
                    "a cycle range of {r:e} needs {:e} bins of {w:e}, more than the limit of {MAX_HISTOGRAM_BINS} (a wider bin)",
                    (r / w).ceil()
                ),
                _ => format!("a cycle range of {r} is not finite (the samples span more than an f64 holds)"),
            };
            return Err(FileError::invalid("rainflow", format!("channel '{name}': {why}")));
        }
    }
    let widths: Vec<f64> = lo.iter().zip(&hi).map(|(l, h)| if h > l { (h - l) / 50.0 } else { 1.0 }).collect();
    let mut hists: Vec<Option<(f64, Vec<f64>)>> = Vec::with_capacity(sel.len());
    for (s, &w) in sinks.iter_mut().zip(&widths) {
        hists.push(match std::mem::replace(&mut s.hist, Hist::Later) {
            Hist::Binned { w, counts } => Some((w, counts)),
            Hist::Deferred { full, half } => Some((w, bin_deferred(&full, &half, w))),
            Hist::Later => None,
        });
    }
    if hists.iter().any(Option::is_none) {
        let mut src = open()?;
        let mut second: Vec<HistSink> = widths.iter().map(|&w| HistSink { w, counts: Vec::new() }).collect();
        count(src.as_mut(), sel, opts.gate, opts.residue, &mut second, |_, _| {})?;
        for (h, s) in hists.iter_mut().zip(second) {
            h.get_or_insert((s.w, s.counts));
        }
    }
    let channels = sinks
        .into_iter()
        .zip(hists)
        .map(|(s, h)| {
            let (bin_width, histogram) = h.expect("every histogram binned");
            let largest = s.top.into_sorted();
            ChannelStats {
                full: s.full,
                half: s.half,
                cycles: s.count,
                max_range: s.max_range,
                sum_n_s3: s.powers.s3.0 + s.powers.s3.1,
                sum_n_s5: s.powers.s5.0 + s.powers.s5.1,
                bin_width,
                histogram,
                largest,
            }
        })
        .collect();
    Ok(RainflowResult { dt, samples, channels })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::history::{BlockSource, ChannelInfo, MemorySource, TimeHistory};
    use crate::rainflow::{count, fsum};

    /// Two channels: Gaussian-ish noise, and the same quantised to a coarse step (many equal
    /// ranges, so the largest-cycles heap meets ties).
    fn record(n: usize) -> TimeHistory {
        let mut st = 99u64;
        let mut x = Vec::with_capacity(n);
        for _ in 0..n {
            let mut s = 0.0;
            for _ in 0..4 {
                st = st.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                s += (st >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            }
            x.push(30.0 * s);
        }
        let q: Vec<f64> = x.iter().map(|v| (v / 2.5).round() * 2.5).collect();
        TimeHistory::new(0.002, vec![ChannelInfo::new("S", "MPa"), ChannelInfo::new("Q", "MPa")], vec![x, q]).unwrap()
    }

    /// The statistics from their definitions, on the whole cycle list.
    fn reference(x: &[f64], largest: usize) -> ChannelStats {
        let cyc = count(x, 0.0, Residue::Half);
        let (lo, hi) = x.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| (l.min(v), h.max(v)));
        let w = (hi - lo) / 50.0;
        let mut histogram = Vec::new();
        for c in &cyc {
            add_to(&mut histogram, bin_of(c.range, w), c.count);
        }
        // The heap the statistics always kept: push every cycle, pop the smallest when over.
        let mut heap = BinaryHeap::new();
        for c in &cyc {
            heap.push(ByRange(*c));
            if heap.len() > largest {
                heap.pop();
            }
        }
        let mut top: Vec<Cycle> = heap.into_iter().map(|b| b.0).collect();
        top.sort_by(|x, y| y.range.total_cmp(&x.range));
        ChannelStats {
            full: cyc.iter().filter(|c| c.count == 1.0).count() as u64,
            half: cyc.iter().filter(|c| c.count == 0.5).count() as u64,
            cycles: cyc.iter().map(|c| c.count).sum(),
            max_range: cyc.iter().fold(0.0, |m, c| m.max(c.range)),
            sum_n_s3: fsum(cyc.iter().map(|c| c.count * c.range.powi(3))),
            sum_n_s5: fsum(cyc.iter().map(|c| c.count * c.range.powi(5))),
            bin_width: w,
            histogram,
            largest: top,
        }
    }

    fn run(th: &TimeHistory, buffer: usize, largest: usize) -> RainflowResult {
        let mut open = || -> Result<Box<dyn BlockSource + '_>, FileError> { Ok(Box::new(MemorySource::new(th))) };
        let opts = RainflowOptions { gate: 0.0, residue: Residue::Half, bin: Bin::Auto, largest };
        rainflow_buffered(&mut open, &[0, 1], &opts, &mut [crate::rainflow::NoSink, crate::rainflow::NoSink], buffer)
            .unwrap()
    }

    #[test]
    fn statistics_equal_their_definitions_in_one_pass_or_two() {
        let th = record(300_000);
        for largest in [0, 1, 7, 20] {
            let one = run(&th, RANGE_BUFFER, largest);
            // A buffer too small for either channel (and one that fills during the second):
            // the histograms come from a second pass.
            for buffer in [1000, 150_000] {
                assert_eq!(run(&th, buffer, largest), one, "buffer {buffer}");
            }
            for (k, got) in one.channels.iter().enumerate() {
                let want = reference(&th.data[k], largest);
                // Σ n·S^m: each term to the last bit, so the compensated sum is within a few
                // ulp of the correctly rounded one.
                for (g, w) in [(got.sum_n_s3, want.sum_n_s3), (got.sum_n_s5, want.sum_n_s5)] {
                    assert!((g - w).abs() <= 4.0 * f64::EPSILON * w, "channel {k}: {g} vs {w}");
                }
                let strip = |s: &ChannelStats| ChannelStats { sum_n_s3: 0.0, sum_n_s5: 0.0, ..s.clone() };
                assert_eq!(strip(got), strip(&want), "channel {k}, {largest} largest");
            }
        }
    }

    #[test]
    fn powers_are_rounded_once() {
        // Against exact integer arithmetic: S = k/2^20 makes S³·2^60 and S⁵·2^100 integers.
        let mut st = 5u64;
        for _ in 0..20_000 {
            st = st.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            let k = (st >> 40) | 1; // 24-bit odd integers
            let s = k as f64 / (1u64 << 20) as f64;
            let (c3, c5) = cube_fifth(s);
            let exact3 = (k as u128).pow(3); // < 2^72
            let want3 = exact3 as f64 / 2f64.powi(60); // u128 → f64 rounds once, the scaling is exact
            assert_eq!(c3, want3, "{s}³");
            let k5 = (k as u128).pow(5); // < 2^120
            assert_eq!(c5, k5 as f64 / 2f64.powi(100), "{s}⁵");
        }
    }

    /// Ranges over the whole scale: every binade from 1e-70 to 1e70 (both sides of each bound
    /// of the batched and the double-double powers), 0, subnormals, ±inf, NaN.
    fn ranges_of_every_size() -> Vec<f64> {
        let mut st = 17u64;
        let mut v = vec![0.0, -0.0, f64::MIN_POSITIVE, 5e-324, f64::INFINITY, f64::NAN, f64::MAX, 1e-30, 1e-60, 1e60];
        for _ in 0..200_000 {
            st = st.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            let mantissa = 1.0 + (st >> 12) as f64 / (1u64 << 52) as f64;
            let exp = ((st >> 4) % 466) as i32 - 233; // 2^-233 ≈ 1e-70 .. 2^232 ≈ 1e70
            v.push(mantissa * 2f64.powi(exp));
        }
        v
    }

    #[test]
    fn batched_powers_equal_the_powers_one_by_one() {
        // Whatever the CPU (fused products or Dekker's), the power sums of a batch are those of
        // `cube_fifth` cycle by cycle, bit for bit.
        let ranges = ranges_of_every_size();
        let counts: Vec<f64> = (0..ranges.len()).map(|i| if i % 7 == 0 { 0.5 } else { 1.0 }).collect();
        let mut batched = PowerSums::default();
        for (r, c) in ranges.chunks(BATCH).zip(counts.chunks(BATCH)) {
            batched.add(r, c);
        }
        let mut one_by_one = PowerSums::default();
        for (&r, &c) in ranges.iter().zip(&counts) {
            let (p3, p5) = cube_fifth(r);
            neumaier(&mut one_by_one.s3, c * p3);
            neumaier(&mut one_by_one.s5, c * p5);
        }
        let bits = |p: &PowerSums| [p.s3.0, p.s3.1, p.s5.0, p.s5.1].map(f64::to_bits);
        assert_eq!(bits(&batched), bits(&one_by_one));
        // And each power of a range the batch takes, fused or not, is Dekker's.
        let mut cube = vec![0.0; ranges.len()];
        let mut fifth = vec![0.0; ranges.len()];
        batch_powers(&ranges, &mut cube, &mut fifth);
        for (i, &r) in ranges.iter().enumerate().filter(|(_, r)| batch_fits(**r)) {
            assert_eq!(
                (cube[i].to_bits(), fifth[i].to_bits()),
                (cube_fifth(r).0.to_bits(), cube_fifth(r).1.to_bits()),
                "{r:e}"
            );
        }
    }

    #[test]
    fn bins_are_the_ceiling_of_range_over_width() {
        let want = |r: f64, w: f64| (r / w).ceil().max(0.0) as usize;
        for w in [1.0, 0.37, 2.5, 1e-9, 3e5] {
            for r in
                ranges_of_every_size().into_iter().chain([-1.0, -0.5, 4503599627370495.5, 4503599627370496.0, 1e16])
            {
                assert_eq!(bin_of(r, w), want(r, w), "{r:e} / {w}");
                // Whole multiples of the width land at the top of their bin.
                let k = (r / w).floor();
                if k.is_finite() && k.abs() < 1e15 {
                    assert_eq!(bin_of(k * w, w), want(k * w, w), "{k} · {w}");
                }
            }
        }
    }
}
