//! Rainflow counting after ASTM E1049-85 §5.4.4, streamed, with the residue kept on a stack.
//!
//! * Turning points: first and last samples count as reversals; plateaus collapse to their last
//!   sample (as the Python `rainflow` package); an optional hysteresis gate `h` drops reversals
//!   whose retreat is ≤ h (h = 0: none).
//! * Cycles: the 3-point rule (X = latest range, Y = previous; Y closes as a full cycle when
//!   X ≥ Y and Y does not hold the starting point). Ranges that would be ASTM's on-the-fly half
//!   cycles go to the residue instead, so the residue (diverging part + remaining stack) is the
//!   same sequence as the 4-point method's, and can be
//!   - counted as half cycles (`Residue::Half`, equals the `rainflow` package),
//!   - closed by repetition (`Residue::Repeat`, `close_by_repetition`: the cycles one pass adds
//!     to the record played again and again, right for a drive file played N times), or
//!   - discarded (`Residue::Discard`).
//! * Streaming: a `Counter` carries its state between chunks, so any chunking gives the same
//!   cycles; two counters of adjacent stretches merge exactly (`Counter::merge`), because the
//!   closed cycles of a stretch stay closed in any context and the rest is its residue.
//!
//! Memory is O(residue) (a few dozen points for stationary data); cycles go to a `CycleSink`.

/// One counted cycle. `count` is 1.0 (full) or 0.5 (half). `i_start < i_end` are the sample
/// indices of its two turning points (global, counted from the first sample of the record; for a
/// cycle closed across the joint by `close_by_repetition`, `i_end` lies in the next pass).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Cycle {
    pub range: f64,
    pub mean: f64,
    pub count: f64,
    pub i_start: u64,
    pub i_end: u64,
}

impl Cycle {
    #[inline]
    fn new(a: Pt, b: Pt, count: f64) -> Self {
        // The same arithmetic as `rainflow.extract_cycles`, so results compare bit for bit.
        Cycle { range: (a.v - b.v).abs(), mean: 0.5 * (a.v + b.v), count, i_start: a.i, i_end: b.i }
    }
}

/// Where counted cycles go.
pub trait CycleSink {
    fn cycle(&mut self, c: Cycle);
}

impl CycleSink for Vec<Cycle> {
    #[inline]
    fn cycle(&mut self, c: Cycle) {
        self.push(c)
    }
}

/// A closure as a sink.
pub struct FnSink<F: FnMut(Cycle)>(pub F);

impl<F: FnMut(Cycle)> CycleSink for FnSink<F> {
    #[inline]
    fn cycle(&mut self, c: Cycle) {
        (self.0)(c)
    }
}

/// Discards cycles (for counting only the residue, or for merges whose cycles are not needed).
pub struct NoSink;
impl CycleSink for NoSink {
    #[inline]
    fn cycle(&mut self, _: Cycle) {}
}

/// How the residue is treated at the end of the record.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Residue {
    Half,
    Repeat,
    Discard,
}

impl std::str::FromStr for Residue {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "half" => Ok(Residue::Half),
            "repeat" => Ok(Residue::Repeat),
            "discard" => Ok(Residue::Discard),
            _ => Err(format!("residue '{s}': expected half, repeat or discard")),
        }
    }
}

/// A turning point: value and sample index.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pt {
    pub v: f64,
    pub i: u64,
}

/// Streaming rainflow counter for one channel.
#[derive(Debug, Clone)]
pub struct Counter {
    gate: f64,
    start: u64,
    n: u64,
    /// Direction of the current excursion: 0 before the first move beyond the gate.
    dir: i8,
    /// Pending extreme of the current excursion (not yet known to be a reversal).
    ext: Pt,
    /// Index of the last sample of the leading plateau (needed to merge exactly).
    first_plateau_end: u64,
    /// Residue's diverging part (the starting points ASTM would discard with a half cycle).
    prefix: Vec<Pt>,
    /// ASTM stack; `stack[0]` is the current starting point.
    stack: Vec<Pt>,
}

impl Default for Counter {
    fn default() -> Self {
        Counter::new(0.0)
    }
}

impl Counter {
    /// A counter for a record starting at sample 0. `gate` ≥ 0 is the hysteresis gate in the
    /// signal's unit.
    pub fn new(gate: f64) -> Self {
        Counter::starting_at(0, gate)
    }

    /// A counter for a stretch whose first sample has global index `start` (map-reduce chunks).
    pub fn starting_at(start: u64, gate: f64) -> Self {
        assert!(gate >= 0.0 && gate.is_finite(), "hysteresis gate must be finite and ≥ 0");
        Counter {
            gate,
            start,
            n: 0,
            dir: 0,
            ext: Pt { v: 0.0, i: 0 },
            first_plateau_end: start,
            prefix: Vec::new(),
            stack: Vec::with_capacity(64),
        }
    }

    /// Samples consumed so far.
    pub fn samples(&self) -> u64 {
        self.n
    }

    /// Global index of the first sample.
    pub fn start(&self) -> u64 {
        self.start
    }

    /// The 3-point rule on the stack after pushing `p`.
    #[inline(always)]
    fn push_point<S: CycleSink>(&mut self, p: Pt, sink: &mut S) {
        self.push_points(&[p.v], &[p.i], sink);
    }

    /// The 3-point rule for a run of turning points. The stack is worked on through its raw
    /// buffer (capacity reserved up front, length written back at the end), so the hot loop has
    /// no bounds or capacity checks. `Pt` is `Copy`, so a panicking sink leaves no invalid state.
    #[inline(always)]
    fn push_points<S: CycleSink>(&mut self, tv: &[f64], ti: &[u64], sink: &mut S) {
        let stack = &mut self.stack;
        stack.reserve(tv.len());
        let base = stack.as_mut_ptr();
        let mut n = stack.len();
        for (&v, &i) in tv.iter().zip(ti) {
            // SAFETY: n < capacity (reserved for every point of this run; n only shrinks
            // otherwise), and every index read below is < n.
            unsafe {
                base.add(n).write(Pt { v, i });
                n += 1;
                while n >= 3 {
                    let (a, b, c) = (*base.add(n - 3), *base.add(n - 2), *base.add(n - 1));
                    let x = (c.v - b.v).abs();
                    let y = (b.v - a.v).abs();
                    if x < y {
                        break;
                    }
                    if n == 3 {
                        // Y holds the starting point: ASTM counts half a cycle; we keep it as
                        // residue.
                        self.prefix.push(a);
                        base.write(b);
                        base.add(1).write(c);
                        n = 2;
                    } else {
                        sink.cycle(Cycle::new(a, b, 1.0));
                        base.add(n - 3).write(c);
                        n -= 2;
                    }
                }
            }
        }
        // SAFETY: the first n points are initialised (written above or already there).
        unsafe { stack.set_len(n) };
    }

    /// Consumes the next samples of the record. NaN samples must have been removed (see
    /// `preprocess`); they are skipped (the pending extreme stays) but still counted as samples.
    pub fn push<S: CycleSink>(&mut self, chunk: &[f64], sink: &mut S) {
        let mut i = self.start + self.n;
        self.n += chunk.len() as u64;
        let mut xs = chunk;
        if i == self.start {
            let Some((&v, rest)) = xs.split_first() else { return };
            self.ext = Pt { v, i };
            self.first_plateau_end = i;
            self.push_point(Pt { v, i }, sink);
            i += 1;
            xs = rest;
        }
        // Before the first move beyond the gate (usually a sample or two).
        while self.dir == 0 {
            let Some((&v, rest)) = xs.split_first() else { return };
            let d = v - self.ext.v;
            if d.abs() > self.gate {
                self.dir = if d > 0.0 { 1 } else { -1 };
                self.ext = Pt { v, i };
            } else if d == 0.0 {
                self.first_plateau_end = i;
            }
            i += 1;
            xs = rest;
        }
        if self.gate == 0.0 {
            self.push_moving_ungated(xs, i, sink);
        } else {
            self.push_moving_gated(xs, i, sink);
        }
    }

    /// Gate 0, after the first move. Without ties and NaNs, sample j−1 is a reversal exactly
    /// when the steps d(j−1) = x(j−1) − x(j−2) and d(j) have opposite signs: a test per sample
    /// with no dependence on earlier decisions and no branch (a data-dependent branch would
    /// mispredict on every other sample of white noise). Turning points go to a small buffer,
    /// then to the stack. A block holding a zero step (plateau) or a NaN is redone with the
    /// per-sample rule, which is the definition; both give the same points.
    fn push_moving_ungated<S: CycleSink>(&mut self, xs: &[f64], i0: u64, sink: &mut S) {
        const CHUNK: usize = 1024;
        let mut tp_v = [0.0f64; CHUNK];
        let mut tp_i = [0u64; CHUNK];
        let mut base = i0;
        for part in xs.chunks(CHUNK) {
            let mut fast = self.ext.i + 1 == base;
            let mut k = 0usize;
            let (mut prev, mut dprev) = (self.ext.v, self.dir as f64);
            if fast {
                let mut bad = false;
                for (j, &v) in part.iter().enumerate() {
                    let d = v - prev;
                    // SAFETY: k ≤ j < CHUNK.
                    unsafe {
                        *tp_v.get_unchecked_mut(k) = prev;
                        *tp_i.get_unchecked_mut(k) = base + j as u64 - 1;
                    }
                    k += (d * dprev < 0.0) as usize;
                    // A zero step (plateau) or NaN: not covered by the sign test.
                    bad |= !(d.abs() > 0.0);
                    dprev = d;
                    prev = v;
                }
                fast = !bad;
            }
            if fast {
                self.push_points(&tp_v[..k], &tp_i[..k], sink);
                self.ext = Pt { v: prev, i: base + part.len() as u64 - 1 };
                self.dir = if dprev > 0.0 { 1 } else { -1 };
            } else {
                self.push_moving_gated(part, base, sink);
            }
            base += part.len() as u64;
        }
    }

    /// Gate > 0, after the first move: the per-sample hysteresis rule.
    fn push_moving_gated<S: CycleSink>(&mut self, xs: &[f64], mut i: u64, sink: &mut S) {
        let h = self.gate;
        let mut dir = self.dir;
        let mut ext = self.ext;
        for &v in xs {
            if dir > 0 {
                if v >= ext.v {
                    ext = Pt { v, i };
                } else if ext.v - v > h {
                    self.push_point(ext, sink);
                    dir = -1;
                    ext = Pt { v, i };
                }
            } else if v <= ext.v {
                ext = Pt { v, i };
            } else if v - ext.v > h {
                self.push_point(ext, sink);
                dir = 1;
                ext = Pt { v, i };
            }
            i += 1;
        }
        self.dir = dir;
        self.ext = ext;
    }

    /// The residue if the record ended now: the turning points not in a closed cycle.
    pub fn residue(&self) -> Vec<Pt> {
        let mut r = self.prefix.clone();
        r.extend_from_slice(&self.stack);
        if self.dir != 0 {
            r.push(self.ext);
        }
        r
    }

    /// Appends the counter of the stretch that directly follows this one (built with
    /// `starting_at(self.start() + self.samples(), gate)`); its cycles are already in its own
    /// sink, the cycles closed across the joint go to `sink`. Exact for gate 0; with a gate it
    /// is exact when the later stretch moved beyond the gate.
    pub fn merge<S: CycleSink>(&mut self, later: Counter, sink: &mut S) {
        assert_eq!(later.start, self.start + self.n, "merge: the later counter must start where this one ends");
        if later.n == 0 {
            return;
        }
        if self.n == 0 {
            *self = Counter { start: self.start, ..later };
            return;
        }
        let n_total = self.n + later.n;
        let mut pts = later.prefix.iter().chain(later.stack.iter());
        let first = *pts.next().expect("a counter with samples has a first point");
        // In context the first sample's reversal index is the end of its plateau.
        self.feed(Pt { v: first.v, i: later.first_plateau_end }, sink);
        for &p in pts {
            self.feed(p, sink);
        }
        if later.dir != 0 {
            self.feed(later.ext, sink);
        }
        self.n = n_total;
    }

    /// One point through the turning-point detector (used by `merge`).
    fn feed<S: CycleSink>(&mut self, p: Pt, sink: &mut S) {
        let (v, i, h) = (p.v, p.i, self.gate);
        if self.dir > 0 {
            if v >= self.ext.v {
                self.ext = p;
            } else if self.ext.v - v > h {
                self.push_point(self.ext, sink);
                self.dir = -1;
                self.ext = p;
            }
        } else if self.dir < 0 {
            if v <= self.ext.v {
                self.ext = p;
            } else if v - self.ext.v > h {
                self.push_point(self.ext, sink);
                self.dir = 1;
                self.ext = p;
            }
        } else {
            let d = v - self.ext.v;
            if d.abs() > h {
                self.dir = if d > 0.0 { 1 } else { -1 };
                self.ext = p;
            } else if d == 0.0 {
                self.first_plateau_end = i;
            }
        }
    }

    /// Ends the record: the last pending extreme becomes a reversal and the residue is treated
    /// as `mode` says. Returns the residue (turning points not in a closed cycle of the pass).
    pub fn finish<S: CycleSink>(mut self, mode: Residue, sink: &mut S) -> Vec<Pt> {
        if self.dir != 0 {
            let e = self.ext;
            self.push_point(e, sink);
        } else if self.gate == 0.0 && self.n > 1 {
            // A constant record: the last sample is still a reversal (the `rainflow` rule),
            // which gives one zero-range half cycle.
            let e = Pt { v: self.ext.v, i: self.start + self.n - 1 };
            self.push_point(e, sink);
        }
        let mut res = std::mem::take(&mut self.prefix);
        res.extend_from_slice(&self.stack);
        match mode {
            Residue::Half => {
                for w in res.windows(2) {
                    sink.cycle(Cycle::new(w[0], w[1], 0.5));
                }
            }
            Residue::Repeat => close_by_repetition(&res, sink),
            Residue::Discard => {}
        }
        res
    }
}

/// The cycles one pass adds when the record is played again and again without end: per pass, the
/// limit of ASTM E1049 rainflow counting of the record repeated K times (exact for gate 0). `res`
/// is the pass's residue (`Counter::finish` returns it; the closed cycles are counted already).
///
/// * The 3-point counter leaves equal ranges at the start of a record in its residue (ASTM counts
///   them as half cycles there), so in a repetition they would be counted again in every copy: the
///   residue is first reduced by the 4-point rule, whose closed cycles are added.
/// * The reduced residue is joined to a copy of itself and counted by the 4-point rule again; the
///   cycles that close are the pass's share of the joints. At the joint a point stays only where
///   the direction reverses; equal end and start values are one point (the copy's, as plateaus
///   keep their last sample). fatpack's `concatenate_reversals` exchanges the two cases where the
///   record ends and starts in opposite directions and so drops a true peak or valley at the joint
///   (`concatenate_reversals([0, 10], [20, 5])` gives `[0, 10, 5]`, not `[0, 20, 5]`), which is
///   why the rule is written out here.
///
/// A cycle closed across the joint has its second turning point in the copy: its `i_end` is that
/// point's index within the pass and can be below `i_start`.
pub fn close_by_repetition<S: CycleSink>(res: &[Pt], sink: &mut S) {
    let mut st: Vec<Pt> = Vec::with_capacity(2 * res.len());
    four_point(res.iter().copied(), &mut st, sink);
    let reduced = st.clone();
    let n = reduced.len();
    if n < 2 {
        return;
    }
    let d_end = reduced[n - 1].v - reduced[n - 2].v;
    let d_start = reduced[1].v - reduced[0].v;
    let d_join = reduced[0].v - reduced[n - 1].v;
    let (keep_end, keep_start) =
        if d_join == 0.0 { (false, d_end * d_start < 0.0) } else { (d_end * d_join < 0.0, d_join * d_start < 0.0) };
    let first = if keep_end { &reduced[..] } else { &reduced[..n - 1] };
    let second = if keep_start { &reduced[..] } else { &reduced[1..] };
    four_point(first.iter().chain(second).copied(), &mut st, sink);
}

/// The 4-point rule over the turning points `pts`: closed cycles go to `sink`, the rest is left
/// in `st` (cleared first).
fn four_point<S: CycleSink>(pts: impl Iterator<Item = Pt>, st: &mut Vec<Pt>, sink: &mut S) {
    st.clear();
    for p in pts {
        st.push(p);
        while st.len() >= 4 {
            let k = st.len();
            let (s0, s1, s2, s3) = (st[k - 4], st[k - 3], st[k - 2], st[k - 1]);
            let (d1, d2, d3) = ((s1.v - s0.v).abs(), (s2.v - s1.v).abs(), (s3.v - s2.v).abs());
            if d2 <= d1 && d2 <= d3 {
                sink.cycle(Cycle::new(s1, s2, 1.0));
                st[k - 3] = s3;
                st.truncate(k - 2);
            } else {
                break;
            }
        }
    }
}

/// Counts a whole signal.
pub fn count(x: &[f64], gate: f64, mode: Residue) -> Vec<Cycle> {
    let mut out = Vec::new();
    let mut c = Counter::new(gate);
    c.push(x, &mut out);
    c.finish(mode, &mut out);
    out
}

/// Counts and Σ n·S^m of a set of cycles (S = range).
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct Summary {
    pub full: u64,
    pub half: u64,
    pub max_range: f64,
}

impl Summary {
    pub fn of(cycles: &[Cycle]) -> Self {
        let mut s = Summary::default();
        for c in cycles {
            s.add(c);
        }
        s
    }
    pub fn add(&mut self, c: &Cycle) {
        if c.count == 1.0 {
            self.full += 1
        } else {
            self.half += 1
        }
        self.max_range = self.max_range.max(c.range);
    }
}

/// Σ n·S^m over cycles, correctly rounded (`fsum`), so any two tools holding the same cycles get
/// the same bits whatever their order.
pub fn sum_n_s_m(cycles: &[Cycle], m: f64) -> f64 {
    fsum(cycles.iter().map(|c| c.count * c.range.powf(m)))
}

/// Correctly rounded sum (Shewchuk's partials with the final half-even correction, the algorithm
/// of CPython's `math.fsum`).
pub fn fsum(xs: impl IntoIterator<Item = f64>) -> f64 {
    let mut partials: Vec<f64> = Vec::new();
    for mut x in xs {
        let mut i = 0;
        for j in 0..partials.len() {
            let mut y = partials[j];
            if x.abs() < y.abs() {
                std::mem::swap(&mut x, &mut y);
            }
            let hi = x + y;
            let lo = y - (hi - x);
            if lo != 0.0 {
                partials[i] = lo;
                i += 1;
            }
            x = hi;
        }
        partials.truncate(i);
        partials.push(x);
    }
    let mut n = partials.len();
    if n == 0 {
        return 0.0;
    }
    n -= 1;
    let mut hi = partials[n];
    let mut lo = 0.0;
    while n > 0 {
        let x = hi;
        let y = partials[n - 1];
        n -= 1;
        hi = x + y;
        let yr = hi - x;
        lo = y - yr;
        if lo != 0.0 {
            break;
        }
    }
    if n > 0 && ((lo < 0.0 && partials[n - 1] < 0.0) || (lo > 0.0 && partials[n - 1] > 0.0)) {
        let y = lo * 2.0;
        let x = hi + y;
        if y == x - hi {
            hi = x;
        }
    }
    hi
}

/// Range histogram with bins of width `w`: bin k holds ranges in ((k−1)·w, k·w] (the `rainflow`
/// package's `binsize` rule: key = ceil(range/w)·w). Returns (upper edge, count) pairs.
pub fn range_histogram(cycles: &[Cycle], w: f64) -> Vec<(f64, f64)> {
    assert!(w > 0.0);
    let mut bins: Vec<f64> = Vec::new();
    for c in cycles {
        let k = (c.range / w).ceil().max(0.0) as usize;
        if bins.len() <= k {
            bins.resize(k + 1, 0.0);
        }
        bins[k] += c.count;
    }
    bins.into_iter().enumerate().map(|(k, n)| (k as f64 * w, n)).collect()
}
