//! Invalid stretches, found and cut in one streaming pass with a bounded delay.
//!
//! * NaN/±inf: every non-finite sample;
//! * dropouts: a run of at least `dropout_samples` identical finite samples on one channel;
//! * spikes: the Hampel identifier — sample i of a channel is a spike when
//!   |x_i − med_i| > `spike_k` · max(1.4826·MAD_i, `spike_floor`), with med_i and MAD_i the median
//!   and the median absolute deviation of the 2·`spike_half`+1 samples centred on i (the first
//!   and last `spike_half` samples of the record are not tested; a window holding a non-finite
//!   sample is not tested; a window with MAD = 0 and no floor flags nothing).
//!
//! Each mark is widened by `margin` samples on each side and cut from **all** channels, so the
//! channels stay aligned. A sample is passed on once nothing later in the record can still mark
//! it: at most `margin` + max(`spike_half`, `dropout_samples`) samples behind the input, so the
//! memory is bounded whatever the record length. A stuck or NaN channel does not hold samples
//! back: a run already long enough to be cut is cut as it grows.
//!
//! Why Hampel (replacing "both first differences above k·σ_d of the whole channel"): the old rule
//! needed the whole channel before the first decision; the Hampel window is local (streamable,
//! one implementation for files and memory, chunk-independent) and its scale follows the signal,
//! so a quiet stretch does not hide a spike behind a loud one and a loud one does not flag its own
//! peaks. The median of a centred window follows a smooth signal's trend (its centre sample sits
//! on the median up to curvature), while an isolated excursion of one or a few samples (fewer than
//! `spike_half`+1) leaves median and MAD unchanged and stands out by its full height.
use super::Stretch;

/// Rules for invalid data.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct InvalidRule {
    /// A run of identical samples at least this long is a dropout (0 or 1 = off).
    pub dropout_samples: usize,
    /// Hampel threshold in units of the window's robust σ = 1.4826·MAD (0 = spikes off).
    pub spike_k: f64,
    /// Hampel half window: median and MAD over 2·spike_half+1 samples centred on the sample.
    pub spike_half: usize,
    /// Least robust σ in the channel's unit (e.g. its int16 quantum), so that a stretch of
    /// near-identical samples does not make every small step a spike.
    pub spike_floor: f64,
    /// Samples removed on each side of an invalid stretch.
    pub margin: usize,
}

impl Default for InvalidRule {
    fn default() -> Self {
        InvalidRule { dropout_samples: 250, spike_k: 10.0, spike_half: 5, spike_floor: 0.0, margin: 5 }
    }
}

impl InvalidRule {
    pub(crate) fn check(&self) -> Result<(), String> {
        if !(self.spike_k >= 0.0 && self.spike_k.is_finite()) {
            return Err(format!("spike_k = {} must be ≥ 0", self.spike_k));
        }
        if !(self.spike_floor >= 0.0 && self.spike_floor.is_finite()) {
            return Err(format!("spike_floor = {} must be ≥ 0", self.spike_floor));
        }
        if self.spike_k > 0.0 && !(1..=64).contains(&self.spike_half) {
            return Err(format!("spike_half = {} must be 1 to 64", self.spike_half));
        }
        Ok(())
    }
}

/// Batcher's odd-even merge sort network for `w` values, as compare-exchange pairs (a < b: the
/// smaller value goes to a). Built for the next power of two with +∞ in the extra places and
/// pruned of every pair touching them (+∞ never moves, so those pairs exchange nothing).
pub(crate) fn sort_network(w: usize) -> Vec<(usize, usize)> {
    let n = w.next_power_of_two();
    let mut pairs = Vec::new();
    let mut p = 1;
    while p < n {
        let mut k = p;
        while k >= 1 {
            let mut j = k % p;
            while j + k < n {
                for i in 0..k.min(n - j - k) {
                    if (i + j) / (2 * p) == (i + j + k) / (2 * p) && i + j + k < w {
                        pairs.push((i + j, i + j + k));
                    }
                }
                j += 2 * k;
            }
            k /= 2;
        }
        p *= 2;
    }
    pairs
}

/// Centres tested per vectorised batch (the w window arrays of a batch stay in L1).
const BATCH: usize = 256;

/// The Hampel identifier of one channel, over a stream: the window values of BATCH centres are
/// sorted side by side by the network (each compare-exchange one vectorised loop over centres).
struct Hampel {
    h: usize,
    k: f64,
    floor: f64,
    pairs: Vec<(usize, usize)>,
    /// The last ≤ 2h samples before the next block.
    hist: Vec<f64>,
    /// Absolute index of the next centre to test.
    next: u64,
    v: Vec<Vec<f64>>,
    mad: Vec<f64>,
    ext: Vec<f64>,
}

impl Hampel {
    fn new(h: usize, k: f64, floor: f64) -> Self {
        let w = 2 * h + 1;
        Hampel {
            h,
            k,
            floor,
            pairs: sort_network(w),
            hist: Vec::new(),
            next: h as u64,
            v: vec![vec![0.0; BATCH]; w],
            mad: vec![0.0; BATCH],
            ext: Vec::new(),
        }
    }

    /// Tests the centres that `x` (samples from absolute index `pos`) completes; calls `flag` with
    /// the absolute index of each spike.
    fn push(&mut self, x: &[f64], pos: u64, flag: impl FnMut(u64)) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2 (checked just above); the code is the portable one.
            unsafe { self.push_avx2(x, pos, flag) };
            return;
        }
        self.push_any(x, pos, flag)
    }

    /// The same code compiled for 4-wide min/max (the results are identical: min, max and the
    /// arithmetic are exact per lane).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn push_avx2(&mut self, x: &[f64], pos: u64, flag: impl FnMut(u64)) {
        self.push_any(x, pos, flag)
    }

    #[inline(always)]
    fn push_any(&mut self, x: &[f64], pos: u64, mut flag: impl FnMut(u64)) {
        let (h, w) = (self.h, 2 * self.h + 1);
        let ext_start = pos - self.hist.len() as u64;
        self.ext.clear();
        self.ext.extend_from_slice(&self.hist);
        self.ext.extend_from_slice(x);
        let ext = std::mem::take(&mut self.ext);
        let first = self.next.max(ext_start + h as u64);
        let end = (ext_start + ext.len() as u64).saturating_sub(h as u64); // centres < end have full windows
        let mut c0 = first;
        while c0 < end {
            let nb = ((end - c0) as usize).min(BATCH);
            let e0 = (c0 - h as u64 - ext_start) as usize; // ext index of the first window's start
            let span = &ext[e0..e0 + nb + w - 1];
            let all_finite = super::all_finite(span);
            if h == 5 {
                // The default window: its network unrolled, four centres in registers.
                hampel11(span, &mut self.v[h][..nb], &mut self.mad[..nb]);
            } else {
                self.sort_mad(span, nb);
            }
            let med = &self.v[h][..nb];
            for (j, (&m, &d)) in med.iter().zip(&self.mad[..nb]).enumerate() {
                let scale = (1.4826 * d).max(self.floor);
                let xc = ext[e0 + j + h];
                if (xc - m).abs() > self.k * scale && scale > 0.0 {
                    let ok = all_finite || ext[e0 + j..e0 + j + w].iter().all(|v| v.is_finite());
                    if ok {
                        flag(c0 + j as u64);
                    }
                }
            }
            c0 += nb as u64;
        }
        self.next = self.next.max(end);
        let keep = (2 * h).min(ext.len());
        self.hist.clear();
        self.hist.extend_from_slice(&ext[ext.len() - keep..]);
        self.ext = ext;
    }

    /// Median (into row h of `v`) and MAD of the `nb` windows in `span` (window j =
    /// span[j..j+w]): the rows sorted side by side by the network.
    #[inline(always)]
    fn sort_mad(&mut self, span: &[f64], nb: usize) {
        let h = self.h;
        for (r, v) in self.v.iter_mut().enumerate() {
            v[..nb].copy_from_slice(&span[r..r + nb]);
        }
        for &(a, b) in &self.pairs {
            let (lo, hi) = self.v.split_at_mut(b);
            let (va, vb) = (&mut lo[a][..nb], &mut hi[0][..nb]);
            for (p, q) in va.iter_mut().zip(vb.iter_mut()) {
                let (x, y) = (*p, *q);
                // Both stores unconditional (a select here compiles to conditional
                // scalar stores); f64::min/max vectorise.
                *p = x.min(y);
                *q = x.max(y);
            }
        }
        // MAD = the h-th smallest of {m − s_(h−i)} ∪ {s_(h+i) − m}, i = 1..h (two sorted
        // lists): the least over splits i of the larger of their i-th and (h−i)-th elements.
        let (v, mad) = (&self.v, &mut self.mad);
        let med = &v[h][..nb];
        for ((d, &m), (&top, &bot)) in mad[..nb].iter_mut().zip(med).zip(v[2 * h][..nb].iter().zip(&v[0][..nb])) {
            let (r, l) = (top - m, m - bot);
            *d = if r < l { r } else { l };
        }
        for i in 1..h {
            for ((d, &m), (&lo, &hi)) in
                mad[..nb].iter_mut().zip(med).zip(v[h - i][..nb].iter().zip(&v[2 * h - i][..nb]))
            {
                let (l, r) = (m - lo, hi - m);
                let big = if l > r { l } else { r };
                *d = if big < *d { big } else { *d };
            }
        }
    }
}

/// One compare-exchange per listed pair, written out (a loop over a table was not unrolled,
/// and the rows went through memory at every step). The list in `hampel11` is
/// `sort_network(11)`; the half-window-5 case of the Hampel test checks the result against a
/// sort per window.
macro_rules! net {
    ($v:ident; $(($a:literal, $b:literal))*) => {
        $(
            let (x, y) = ($v[$a], $v[$b]);
            $v[$a] = min4(x, y);
            $v[$b] = max4(x, y);
        )*
    };
}

/// Lane-wise min and max as plain selects (one vminpd/vmaxpd each; f64::min/max add a NaN
/// fix-up). Only the NaN case differs, and a window holding a non-finite sample is never
/// flagged; ±0 may swap places, which changes no |x − med| or MAD.
#[inline(always)]
fn min4(x: [f64; 4], y: [f64; 4]) -> [f64; 4] {
    let m = |a: f64, b: f64| if a < b { a } else { b };
    [m(x[0], y[0]), m(x[1], y[1]), m(x[2], y[2]), m(x[3], y[3])]
}

#[inline(always)]
fn max4(x: [f64; 4], y: [f64; 4]) -> [f64; 4] {
    let m = |a: f64, b: f64| if a > b { a } else { b };
    [m(x[0], y[0]), m(x[1], y[1]), m(x[2], y[2]), m(x[3], y[3])]
}

/// Median and MAD of the 11-sample windows span[j..j+11], j < med.len(), four centres at a
/// time: the 11 rows of four lanes stay in registers through the whole network (the batch
/// version loads and stores each row at every compare-exchange). The same network and MAD
/// steps as `Hampel::sort_mad`, so the same medians, MADs and flags.
#[inline(always)]
fn hampel11(span: &[f64], med: &mut [f64], mad: &mut [f64]) {
    let nb = med.len();
    let mut j = 0;
    while j < nb {
        // A last group of fewer than four repeats its last centre in the spare lanes.
        let lanes = 4.min(nb - j);
        let mut v = [[0.0f64; 4]; 11];
        if lanes == 4 {
            for (r, row) in v.iter_mut().enumerate() {
                row.copy_from_slice(&span[j + r..j + r + 4]);
            }
        } else {
            for (r, row) in v.iter_mut().enumerate() {
                for (l, x) in row.iter_mut().enumerate() {
                    *x = span[j + l.min(lanes - 1) + r];
                }
            }
        }
        net!(v; (0,1) (2,3) (4,5) (6,7) (8,9) (0,2) (1,3) (4,6) (5,7) (8,10) (1,2) (5,6) (9,10) (0,4) (1,5) (2,6) (3,7) (2,4) (3,5) (1,2) (3,4) (5,6) (9,10) (0,8) (1,9) (2,10) (4,8) (5,9) (6,10) (2,4) (3,5) (6,8) (7,9) (1,2) (3,4) (5,6) (7,8) (9,10));
        let m = v[5];
        let mut d = [0.0f64; 4];
        for l in 0..4 {
            let (r, lo) = (v[10][l] - m[l], m[l] - v[0][l]);
            d[l] = if r < lo { r } else { lo };
        }
        for i in 1..5 {
            for l in 0..4 {
                let (a, b) = (m[l] - v[5 - i][l], v[10 - i][l] - m[l]);
                let big = if a > b { a } else { b };
                d[l] = if big < d[l] { big } else { d[l] };
            }
        }
        med[j..j + lanes].copy_from_slice(&m[..lanes]);
        mad[j..j + lanes].copy_from_slice(&d[..lanes]);
        j += lanes;
    }
}

/// Reason order as in the report (alphabetical, as the whole-record rule sorted them).
const REASONS: [&str; 3] = ["dropout", "nan", "spike"];

#[derive(Debug, Clone)]
struct Cut {
    start: u64,
    end: u64,
    /// (raw start, reason, channel) of the first mark in it: the stretch is reported by it.
    key: (u64, u8, usize),
}

/// The invalid-stretch stage: detects (first pass) or replays known stretches, and cuts them.
pub(crate) struct InvalidStage {
    rule: InvalidRule,
    names: Vec<String>,
    known: Option<Vec<Stretch>>,
    known_i: usize,
    hampel: Vec<Option<Hampel>>,
    /// Per channel: start and value of the current run of identical samples.
    run: Vec<(u64, f64)>,
    /// Per channel: start of the current run of non-finite samples.
    nan_run: Vec<Option<u64>>,
    active: Vec<Cut>,
    pub(crate) done: Vec<Stretch>,
    fifo: Vec<Vec<f64>>,
    fifo_start: u64,
    pos: u64,
    pub(crate) removed: u64,
    finished: bool,
}

impl InvalidStage {
    pub(crate) fn new(rule: &InvalidRule, names: Vec<String>, known: Option<Vec<Stretch>>) -> Self {
        let nch = names.len();
        let spikes = rule.spike_k > 0.0;
        InvalidStage {
            hampel: (0..nch)
                .map(|_| {
                    (spikes && known.is_none()).then(|| Hampel::new(rule.spike_half, rule.spike_k, rule.spike_floor))
                })
                .collect(),
            rule: rule.clone(),
            names,
            known,
            known_i: 0,
            run: vec![(0, f64::NAN); nch],
            nan_run: vec![None; nch],
            active: Vec::new(),
            done: Vec::new(),
            fifo: vec![Vec::new(); nch],
            fifo_start: 0,
            pos: 0,
            removed: 0,
            finished: false,
        }
    }

    fn dropouts_on(&self) -> bool {
        self.rule.dropout_samples > 1
    }

    /// Adds the raw mark [s, e) of `reason` on channel `c` (margins added, merged).
    fn mark(&mut self, s: u64, e: u64, reason: u8, c: usize) {
        let m = self.rule.margin as u64;
        let mut cut = Cut { start: s.saturating_sub(m), end: e + m, key: (s, reason, c) };
        // Merge with every active cut it overlaps or touches (they are sorted and disjoint).
        let i = self.active.partition_point(|a| a.end < cut.start);
        while i < self.active.len() && self.active[i].start <= cut.end {
            let a = self.active.remove(i);
            cut.start = cut.start.min(a.start);
            cut.end = cut.end.max(a.end);
            cut.key = cut.key.min(a.key);
        }
        self.active.insert(i, cut);
    }

    /// Finds the marks that this block completes: the channels in parallel, then merged.
    fn detect(&mut self, x: &[Vec<f64>]) {
        let pos = self.pos;
        let n = x.first().map_or(0, Vec::len) as u64;
        let drop_len = self.rule.dropout_samples as u64;
        let dropouts = self.dropouts_on();
        type Work<'a> =
            (usize, &'a mut Option<Hampel>, &'a mut (u64, f64), &'a mut Option<u64>, &'a [f64], Vec<(u64, u64, u8)>);
        let mut work: Vec<Work> = self
            .hampel
            .iter_mut()
            .zip(self.run.iter_mut())
            .zip(self.nan_run.iter_mut())
            .zip(x)
            .enumerate()
            .map(|(c, (((hp, run), nan), v))| (c, hp, run, nan, v.as_slice(), Vec::new()))
            .collect();
        let per_channel = |(_, hp, run, nan_run, v, marks): &mut Work| {
            if let Some(hp) = hp.as_mut() {
                hp.push(v, pos, |i| marks.push((i, i + 1, 2)));
            }
            if nan_run.is_some() || !super::all_finite(v) {
                for (j, &s) in v.iter().enumerate() {
                    let i = pos + j as u64;
                    match (s.is_finite(), **nan_run) {
                        (false, None) => **nan_run = Some(i),
                        (true, Some(st)) => {
                            **nan_run = None;
                            marks.push((st, i, 1));
                        }
                        _ => {}
                    }
                }
            }
            // Dropouts. Usually no two neighbours are equal: then the current run ends at the
            // block's first sample and the block's last sample starts the next one (a run of
            // one; dropouts are ≥ 2 samples), found without the per-sample loop below.
            let no_repeats =
                || v.first().is_some_and(|&f| f != run.1) && v.windows(2).fold(true, |a, w| a & (w[0] != w[1]));
            if dropouts && no_repeats() {
                let (rs, rv) = **run;
                if pos - rs >= drop_len && rv.is_finite() {
                    marks.push((rs, pos, 0));
                }
                **run = (pos + v.len() as u64 - 1, v[v.len() - 1]);
            } else if dropouts {
                let (mut rs, mut rv) = **run;
                let mut j = 0usize;
                while j < v.len() {
                    // The rest of the current run in this block.
                    j += v[j..].iter().position(|&s| s != rv).unwrap_or(v.len() - j);
                    if j < v.len() {
                        let i = pos + j as u64;
                        if i - rs >= drop_len && rv.is_finite() {
                            marks.push((rs, i, 0));
                        }
                        rs = i;
                        rv = v[j];
                        j += 1;
                    }
                }
                **run = (rs, rv);
            }
        };
        // Threads only pay for themselves on long blocks.
        if n >= 4096 {
            crate::compress::par_each(&mut work, per_channel);
        } else {
            work.iter_mut().for_each(per_channel);
        }
        let marks: Vec<(usize, Vec<(u64, u64, u8)>)> = work.into_iter().map(|w| (w.0, w.5)).collect();
        for (c, ms) in marks {
            for (s, e, why) in ms {
                self.mark(s, e, why, c);
            }
        }
        self.pos += n;
    }

    /// First sample that a later mark may still cut (all before it are final).
    fn horizon(&self) -> u64 {
        if self.known.is_some() {
            return self.pos;
        }
        let m = self.rule.margin as u64;
        let h = if self.rule.spike_k > 0.0 { self.rule.spike_half as u64 } else { 0 };
        let mut hz = self.pos.saturating_sub(h + m + 1);
        if self.dropouts_on() {
            for &(rs, rv) in &self.run {
                if self.pos - rs < self.rule.dropout_samples as u64 && rv.is_finite() {
                    hz = hz.min(rs.saturating_sub(m));
                }
            }
        }
        hz
    }

    /// Open cuts: runs already certain to be cut whose end is not yet known.
    fn open_from(&self) -> Option<u64> {
        if self.known.is_some() {
            return None;
        }
        let m = self.rule.margin as u64;
        let mut o = self.nan_run.iter().flatten().min().map(|s| s.saturating_sub(m));
        if self.dropouts_on() {
            for &(rs, rv) in &self.run {
                if self.pos - rs >= self.rule.dropout_samples as u64 && rv.is_finite() {
                    let s = rs.saturating_sub(m);
                    o = Some(o.map_or(s, |x: u64| x.min(s)));
                }
            }
        }
        o
    }

    /// Passes on the final samples before `hz`, skipping cuts.
    fn emit(&mut self, hz: u64, out: &mut [Vec<f64>]) {
        let fifo = std::mem::take(&mut self.fifo);
        self.emit_from(&fifo, hz, out);
        self.fifo = fifo;
        let k = (hz.max(self.fifo_start) - self.fifo_start) as usize;
        for f in self.fifo.iter_mut() {
            f.drain(..k);
        }
        self.settle(hz);
    }

    /// The copying part of `emit`: `src` holds the samples from `fifo_start` on.
    fn emit_from(&mut self, src: &[Vec<f64>], hz: u64, out: &mut [Vec<f64>]) {
        let open = self.open_from();
        let mut i = self.fifo_start;
        let hz = hz.max(i);
        while i < hz {
            // The next cut at or after i.
            let next = match &self.known {
                Some(k) => {
                    while self.known_i < k.len() && k[self.known_i].end as u64 <= i {
                        self.known_i += 1;
                    }
                    k.get(self.known_i).map(|s| (s.start as u64, s.end as u64))
                }
                None => {
                    let a = self.active.iter().find(|a| a.end > i).map(|a| (a.start, a.end));
                    match (a, open) {
                        (Some(a), Some(o)) if o < a.0 => Some((o, u64::MAX)),
                        (None, Some(o)) => Some((o, u64::MAX)),
                        (a, _) => a,
                    }
                }
            };
            let (cs, ce) = next.unwrap_or((u64::MAX, u64::MAX));
            if cs <= i {
                let to = ce.min(hz);
                self.removed += to - i;
                i = to;
                continue;
            }
            let to = cs.min(hz);
            let (lo, hi) = ((i - self.fifo_start) as usize, (to - self.fifo_start) as usize);
            for (o, f) in out.iter_mut().zip(src) {
                o.extend_from_slice(&f[lo..hi]);
            }
            i = to;
        }
    }

    /// After emitting up to `hz`: moves the start on and reports the cuts that can no longer
    /// grow.
    fn settle(&mut self, hz: u64) {
        let hz = hz.max(self.fifo_start);
        self.fifo_start = hz;
        // Cuts that end before the horizon can no longer grow: report them.
        while let Some(a) = self.active.first() {
            if a.end >= hz && !self.finished {
                break;
            }
            let a = self.active.remove(0);
            self.done.push(Stretch {
                start: a.start as usize,
                end: a.end.min(self.pos) as usize,
                reason: REASONS[a.key.1 as usize].into(),
                channel: self.names[a.key.2].clone(),
            });
        }
    }
}

impl InvalidStage {
    /// Takes a block of input samples, passes on every sample that is final and not cut.
    pub(crate) fn push(&mut self, x: &[Vec<f64>], out: &mut [Vec<f64>]) {
        if self.known.is_none() {
            self.detect(x);
        } else {
            self.pos += x.first().map_or(0, Vec::len) as u64;
            if self.fifo[0].is_empty() {
                // Known stretches hold nothing back: the block goes out as it is, cuts skipped,
                // without a pass through the fifo.
                let hz = self.pos;
                self.emit_from(x, hz, out);
                self.settle(hz);
                return;
            }
        }
        for (f, v) in self.fifo.iter_mut().zip(x) {
            f.extend_from_slice(v);
        }
        let hz = self.horizon();
        self.emit(hz, out);
    }

    /// End of the record: closes the open runs and passes on the rest.
    pub(crate) fn finish(&mut self, out: &mut [Vec<f64>]) {
        if self.known.is_none() {
            let pos = self.pos;
            for c in 0..self.names.len() {
                if let Some(st) = self.nan_run[c].take() {
                    self.mark(st, pos, 1, c);
                }
                let (rs, rv) = self.run[c];
                if self.dropouts_on() && pos - rs >= self.rule.dropout_samples as u64 && rv.is_finite() {
                    self.mark(rs, pos, 0, c);
                }
            }
            // Runs are closed: nothing is open any more.
            self.run.iter_mut().for_each(|r| *r = (pos, f64::NAN));
        }
        self.finished = true;
        let pos = self.pos;
        self.emit(pos, out);
        if let Some(k) = self.known.take() {
            self.done = k;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn network_sorts() {
        let mut seed = 12345u64;
        for w in 1..=41 {
            let pairs = sort_network(w);
            for _ in 0..200 {
                let mut v: Vec<f64> = (0..w)
                    .map(|_| {
                        seed ^= seed << 13;
                        seed ^= seed >> 7;
                        seed ^= seed << 17;
                        (seed % 7) as f64 // ties included
                    })
                    .collect();
                let mut want = v.clone();
                want.sort_by(f64::total_cmp);
                for &(a, b) in &pairs {
                    if v[b] < v[a] {
                        v.swap(a, b);
                    }
                }
                assert_eq!(v, want, "w = {w}");
            }
        }
    }
}
