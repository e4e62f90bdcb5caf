//! Preprocessing before counting (paper §2.1: "removing invalid signals, de-zeroing, and
//! filtering"), each step optional and reported, in this order:
//!
//! 1. invalid stretches — NaN/±inf, dropouts, spikes (Hampel identifier) — cut from **all**
//!    channels at once (invalid.rs);
//! 2. de-zeroing: subtract each channel's mean, or a static offset (the mean over the first
//!    `static_s` seconds, the zero reading at standstill);
//! 3. zero-phase band-pass: linear-phase Kaiser FIR by FFT overlap-save, group delay removed
//!    (fir.rs);
//! 4. resampling by a rational factor, as scipy.signal.resample_poly (resample.rs).
//!
//! Every step streams: [`Pipeline::open`] wraps a re-openable source, and the first complete
//! pass learns what needs the whole record (the stretches found, the offsets) so later passes
//! replay it without detecting again. Memory is bounded by the filter lengths and the static
//! window, not by the record. Only `dezero = "mean"` needs one extra pass before the first
//! sample comes out (the mean of the whole cleaned record). The in-memory [`Steps::apply`] runs
//! the same stream over the history, so files and memory give identical results, whatever the
//! block sizes.
mod fir;
mod invalid;
mod resample;
mod spectral;

pub use fir::{design as design_band, firwin, gain as band_gain, kaiser_beta, ATTENUATION_DB, DESIGN_DB};
pub use invalid::InvalidRule;
pub use resample::{ratio as resample_ratio, MAX_FACTOR as RESAMPLE_MAX_FACTOR};
pub use spectral::{resample, BandPass};

use crate::error::FileError;
use crate::history::{BlockSource, ChannelInfo, MemorySource, TimeHistory};
use std::collections::VecDeque;
use std::sync::mpsc::{sync_channel, Receiver, SyncSender};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;

/// One removed stretch [start, end) in input samples.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Stretch {
    pub start: usize,
    pub end: usize,
    /// "nan", "dropout" or "spike": the reason of the stretch's earliest mark (ties: the
    /// alphabetically first reason, then the lowest channel), with its channel.
    pub reason: String,
    pub channel: String,
}

/// De-zeroing modes.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Dezero {
    /// The mean of the whole (cleaned) record: one extra pass when streaming.
    Mean,
    /// Mean over the first `static_s` seconds.
    Static { static_s: f64 },
}

/// The optional preprocessing steps, applied in the paper's order: invalid stretches, de-zeroing,
/// band-pass, resampling.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Steps {
    pub invalid: Option<InvalidRule>,
    pub dezero: Option<Dezero>,
    /// Pass band [lo, hi] and transition width `edge` [Hz] (fir.rs).
    pub band: Option<(f64, f64, f64)>,
    /// New sample interval [s].
    pub resample_dt: Option<f64>,
}

/// What the steps did.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct StepsReport {
    pub removed: Vec<Stretch>,
    pub removed_samples: usize,
    /// Removed samples per channel reason: how many samples each channel's marks caused
    /// (a sample cut for two channels counts for both; the margins count for the channel).
    pub removed_by_channel: Vec<(String, usize)>,
    pub offsets: Option<Vec<f64>>,
    pub band: Option<(f64, f64, f64)>,
    /// Length of the band-pass FIR (0 when the band needs no filter).
    pub band_taps: Option<usize>,
    /// Resampling factors (up, down).
    pub resample: Option<(u64, u64)>,
    pub dt_before: f64,
    pub dt_after: f64,
    pub samples_before: usize,
    pub samples_after: usize,
}

/// What a complete pass learned, replayed by the next ones.
#[derive(Debug, Default)]
struct Learned {
    stretches: Option<Vec<Stretch>>,
    offsets: Option<Vec<f64>>,
    report: Option<StepsReport>,
}

/// The steps planned for one record layout; opens preprocessed streams.
pub struct Pipeline {
    steps: Steps,
    channels: Vec<ChannelInfo>,
    dt: f64,
    label: String,
    taps: Option<Vec<f64>>,
    ratio: Option<(u64, u64)>,
    learned: Arc<Mutex<Learned>>,
}

impl Pipeline {
    /// Checks the steps against the record's sample interval and designs the filters. `label`
    /// (the file) names the record in errors.
    pub fn new(steps: &Steps, channels: &[ChannelInfo], dt: f64, label: &str) -> Result<Pipeline, String> {
        if let Some(r) = &steps.invalid {
            r.check()?;
        }
        if let Some(Dezero::Static { static_s }) = steps.dezero {
            if !(static_s > 0.0 && static_s.is_finite()) {
                return Err(format!("static de-zeroing over {static_s} s: need a positive duration"));
            }
        }
        let taps = match steps.band {
            Some((lo, hi, edge)) => fir::design(dt, lo, hi, edge)?.map(|(h, _)| h),
            None => None,
        };
        let ratio = match steps.resample_dt {
            Some(d) => Some(resample::ratio(dt, d)?).filter(|&(u, d)| u != d),
            None => None,
        };
        Ok(Pipeline {
            steps: steps.clone(),
            channels: channels.to_vec(),
            dt,
            label: label.to_string(),
            taps,
            ratio,
            learned: Default::default(),
        })
    }

    /// Sample interval of the output.
    pub fn dt_out(&self) -> f64 {
        match self.ratio {
            Some((u, d)) => self.dt * d as f64 / u as f64,
            None => self.dt,
        }
    }

    /// The report of the first complete pass.
    pub fn report(&self) -> Option<StepsReport> {
        self.learned.lock().ok()?.report.clone()
    }

    fn err(&self, m: String) -> FileError {
        FileError::Invalid { path: self.label.clone(), msg: format!("preprocessing: {m}") }
    }

    /// Opens the preprocessed stream of the record `open` opens. With `dezero = "mean"` the
    /// first call reads the record once more to learn the means.
    pub fn open<'a>(
        &self,
        open: &mut dyn FnMut() -> Result<Box<dyn BlockSource + 'a>, FileError>,
    ) -> Result<Box<dyn BlockSource + 'a>, FileError> {
        let need_mean = self.steps.dezero == Some(Dezero::Mean) && self.lock().offsets.is_none();
        if need_mean {
            let mut s = self.stream(open()?, true)?;
            let end = s.drain()?;
            let (sum, n) = end.sum.unwrap_or_default();
            let mut l = self.lock();
            l.offsets = Some(sum.iter().map(|s| if n == 0 { 0.0 } else { s / n as f64 }).collect());
            if l.stretches.is_none() {
                l.stretches = end.stretches;
            }
        }
        Ok(Box::new(self.stream(open()?, false)?))
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Learned> {
        // A panic elsewhere cannot leave Learned half-written (each field is set whole).
        self.learned.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// A stream through the stages; `cleaned_only`: step 1 only, summed per channel (the pass
    /// that learns the means; nothing comes out).
    fn stream<'a>(&self, inner: Box<dyn BlockSource + 'a>, cleaned_only: bool) -> Result<Preprocessed<'a>, FileError> {
        if inner.channels().len() != self.channels.len() {
            return Err(self.err(format!(
                "the record has {} channels, the steps were planned for {}",
                inner.channels().len(),
                self.channels.len()
            )));
        }
        let l = self.lock();
        let nch = self.channels.len();
        let names: Vec<String> = self.channels.iter().map(|c| c.name.clone()).collect();
        let dezero = self.steps.dezero.filter(|_| !cleaned_only).map(|m| {
            let n_static = match m {
                Dezero::Mean => 0,
                Dezero::Static { static_s } => ((static_s / self.dt).round() as usize).max(1),
            };
            DezeroStage { n_static, offsets: l.offsets.clone(), held: vec![Vec::new(); nch], sum: vec![0.0; nch], n: 0 }
        });
        let stages = Stages {
            invalid: self
                .steps
                .invalid
                .as_ref()
                .map(|r| invalid::InvalidStage::new(r, names.clone(), l.stretches.clone())),
            dezero,
            fir: self.taps.as_ref().filter(|_| !cleaned_only).map(|h| fir::FirStage::new(h, nch)),
            resample: self.ratio.filter(|_| !cleaned_only).map(|(u, d)| resample::ResampleStage::new(u, d, nch)),
            sum: cleaned_only.then(|| (vec![0.0; nch], 0)),
            names,
            a: vec![Vec::new(); nch],
            b: vec![Vec::new(); nch],
        };
        let (jobs, job_rx) = sync_channel::<Job>(DEPTH);
        let (done_tx, done) = sync_channel::<Result<Done, String>>(DEPTH);
        let worker = std::thread::Builder::new()
            .name("preprocess".into())
            .spawn(move || stages.serve(job_rx, done_tx))
            .map_err(|e| self.err(format!("cannot start the preprocessing thread: {e}")))?;
        Ok(Preprocessed {
            inner,
            jobs: Some(jobs),
            done,
            worker: Some(worker),
            in_flight: 0,
            sent_last: false,
            ended: false,
            want: None,
            started: false,
            spare_raw: Vec::new(),
            spare_out: Vec::new(),
            ready: VecDeque::new(),
            rpos: 0,
            tmp: vec![Vec::new(); nch],
            dt_out: self.dt_out(),
            label: self.label.clone(),
            learned: self.learned.clone(),
            steps: self.steps.clone(),
            ratio: self.ratio,
            taps: self.taps.as_ref().map(Vec::len),
            n_in: 0,
            n_out: 0,
        })
    }
}

/// De-zeroing over a stream: known offsets are subtracted at once; a static offset is learned
/// from the first `n_static` samples, which are held until then.
struct DezeroStage {
    n_static: usize,
    offsets: Option<Vec<f64>>,
    held: Vec<Vec<f64>>,
    sum: Vec<f64>,
    n: usize,
}

impl DezeroStage {
    fn push(&mut self, x: &[Vec<f64>], out: &mut [Vec<f64>]) {
        if self.offsets.is_none() {
            let k = x.first().map_or(0, Vec::len).min(self.n_static - self.n);
            for ((s, h), v) in self.sum.iter_mut().zip(self.held.iter_mut()).zip(x) {
                for &a in &v[..k] {
                    *s += a;
                }
                h.extend_from_slice(v);
            }
            self.n += k;
            if self.n < self.n_static {
                return;
            }
            self.learn();
            let held = std::mem::take(&mut self.held);
            self.put(&held, out);
        } else {
            self.put(x, out);
        }
    }

    fn learn(&mut self) {
        let n = self.n.max(1) as f64;
        self.offsets = Some(self.sum.iter().map(|s| s / n).collect());
    }

    fn subtract(&self, x: &mut [Vec<f64>]) {
        let off = self.offsets.as_ref().expect("offsets known");
        for (v, m) in x.iter_mut().zip(off) {
            v.iter_mut().for_each(|a| *a -= m);
        }
    }

    fn put(&self, x: &[Vec<f64>], out: &mut [Vec<f64>]) {
        let off = self.offsets.as_ref().expect("offsets known");
        for ((o, v), m) in out.iter_mut().zip(x).zip(off) {
            o.extend(v.iter().map(|a| a - m));
        }
    }

    fn finish(&mut self, out: &mut [Vec<f64>]) {
        if self.offsets.is_none() {
            self.learn();
            let held = std::mem::take(&mut self.held);
            self.put(&held, out);
        }
    }
}

/// The stages of one stream. They run on the stream's own worker thread, so the next input
/// block is read (a file decoded, a signal generated) while this one is filtered, and the
/// caller works on the output already handed out.
struct Stages {
    invalid: Option<invalid::InvalidStage>,
    dezero: Option<DezeroStage>,
    fir: Option<fir::FirStage>,
    resample: Option<resample::ResampleStage>,
    /// Pass that learns the means: Σx per channel and the count, nothing handed out.
    sum: Option<(Vec<f64>, u64)>,
    names: Vec<String>,
    a: Vec<Vec<f64>>,
    b: Vec<Vec<f64>>,
}

/// An input block for the worker; `last` (with an empty block): the record ended.
struct Job {
    raw: Vec<Vec<f64>>,
    last: bool,
    /// A used output block to fill again.
    out: Option<Vec<Vec<f64>>>,
    /// With the first block: the output ranges wanted (BlockSource::want_only).
    want: Option<Vec<(u64, u64)>>,
}

/// The worker's answer: the output, the input buffers back, and after the last block what the
/// pass learned.
struct Done {
    data: Vec<Vec<f64>>,
    raw: Vec<Vec<f64>>,
    end: Option<End>,
}

#[derive(Default)]
struct End {
    stretches: Option<Vec<Stretch>>,
    offsets: Option<Vec<f64>>,
    sum: Option<(Vec<f64>, u64)>,
}

/// Input blocks in flight to the worker (one being filtered, one read ahead).
const DEPTH: usize = 2;

impl Stages {
    fn serve(mut self, jobs: Receiver<Job>, done: SyncSender<Result<Done, String>>) {
        while let Ok(Job { raw, last, out, want }) = jobs.recv() {
            // The band-pass's output index is the stream's unless a resampling follows.
            if let (Some(w), Some(f), None) = (want, &mut self.fir, &self.resample) {
                f.want_only(w);
            }
            let mut data = out.unwrap_or_else(|| vec![Vec::new(); self.names.len()]);
            let r = self.run(&raw, last, &mut data).map(|_| Done { data, raw, end: last.then(|| self.end()) });
            let stop = r.is_err() || last;
            if done.send(r).is_err() || stop {
                return;
            }
        }
    }

    fn end(&mut self) -> End {
        End {
            stretches: self.invalid.as_ref().map(|s| s.done.clone()),
            offsets: self.dezero.as_ref().and_then(|d| d.offsets.clone()),
            sum: self.sum.take(),
        }
    }

    /// One input block through every stage into `out`; a stage that is off passes its input
    /// through: x → a (invalid) → b (dezero) → a (band) → out (resample).
    fn run(&mut self, x: &[Vec<f64>], last: bool, out: &mut Vec<Vec<f64>>) -> Result<(), String> {
        let (mut a, mut b) = (std::mem::take(&mut self.a), std::mem::take(&mut self.b));
        clear(&mut a);
        match &mut self.invalid {
            Some(s) if last => s.finish(&mut a),
            Some(s) => s.push(x, &mut a),
            None => a.iter_mut().zip(x).for_each(|(o, r)| o.extend_from_slice(r)),
        }
        clear(out);
        if let Some((sum, n)) = &mut self.sum {
            for (s, v) in sum.iter_mut().zip(&a) {
                // Sample by sample, so the sum does not depend on the block sizes.
                for x in v {
                    *s += x;
                }
            }
            *n += a.first().map_or(0, Vec::len) as u64;
            (self.a, self.b) = (a, b);
            return Ok(());
        }
        clear(&mut b);
        match &mut self.dezero {
            Some(s) if s.offsets.is_some() => {
                // Offsets known (nothing held): subtract in place rather than copy.
                s.subtract(&mut a);
                std::mem::swap(&mut a, &mut b);
            }
            Some(s) => {
                s.push(&a, &mut b);
                if last {
                    s.finish(&mut b);
                }
            }
            None => std::mem::swap(&mut a, &mut b),
        }
        clear(&mut a);
        if let Some(s) = &mut self.fir {
            s.push(&b, &mut a)?;
            if last {
                s.finish(&mut a)?;
            }
        } else {
            std::mem::swap(&mut a, &mut b);
        }
        if self.resample.is_some() {
            let bad = a
                .iter()
                .enumerate()
                .filter(|(_, v)| !all_finite(v))
                .find_map(|(c, v)| v.iter().position(|x| !x.is_finite()).map(|i| (c, i)));
            if let Some((c, i)) = bad {
                return Err(format!(
                    "channel {}: a non-finite sample (NaN or infinite) reaches the resampling ({i} samples into a block): enable invalid-stretch removal",
                    self.names[c]
                ));
            }
        }
        match &mut self.resample {
            Some(s) => {
                s.push(&a, out);
                if last {
                    s.finish(out);
                }
            }
            None => std::mem::swap(&mut a, out),
        }
        (self.a, self.b) = (a, b);
        Ok(())
    }
}

/// A preprocessed stream (from [`Pipeline::open`]).
pub struct Preprocessed<'a> {
    inner: Box<dyn BlockSource + 'a>,
    jobs: Option<SyncSender<Job>>,
    done: Receiver<Result<Done, String>>,
    worker: Option<JoinHandle<()>>,
    in_flight: usize,
    sent_last: bool,
    ended: bool,
    /// BlockSource::want_only, passed on with the first block.
    want: Option<Vec<(u64, u64)>>,
    started: bool,
    spare_raw: Vec<Vec<Vec<f64>>>,
    spare_out: Vec<Vec<Vec<f64>>>,
    /// Output blocks not yet handed out; `rpos` samples of the first are.
    ready: VecDeque<Vec<Vec<f64>>>,
    rpos: usize,
    tmp: Vec<Vec<f64>>,
    dt_out: f64,
    label: String,
    learned: Arc<Mutex<Learned>>,
    steps: Steps,
    ratio: Option<(u64, u64)>,
    taps: Option<usize>,
    n_in: u64,
    n_out: u64,
}

/// Input block size of the stages.
const PULL: usize = 1 << 16;

fn clear(v: &mut [Vec<f64>]) {
    v.iter_mut().for_each(Vec::clear);
}

/// Are all samples finite? Without an early exit, so it vectorises (the common answer is yes;
/// callers look for the position only when it is no).
#[inline]
pub(crate) fn all_finite(x: &[f64]) -> bool {
    x.iter().fold(true, |a, v| a & v.is_finite())
}

impl Drop for Preprocessed<'_> {
    fn drop(&mut self) {
        // Closing the job channel ends the worker after its current block.
        self.jobs = None;
        while self.done.recv().is_ok() {}
        if let Some(w) = self.worker.take() {
            let _ = w.join();
        }
    }
}

impl Preprocessed<'_> {
    fn err(&self, m: String) -> FileError {
        FileError::Invalid { path: self.label.clone(), msg: format!("preprocessing: {m}") }
    }

    /// Reads the next input block: PULL/8 to PULL/4 samples unless the record ends (small
    /// reads are gathered, so a source that hands out a few samples at a time does not cost a
    /// thread hand-over each). At most PULL/4: an output block (the band-pass adds up
    /// to one FFT block) stays within the PULL samples the passes ask for, so it is handed over
    /// without a copy.
    fn read_input(&mut self) -> Result<Vec<Vec<f64>>, FileError> {
        let nch = self.tmp.len();
        let mut raw = self.spare_raw.pop().unwrap_or_else(|| vec![Vec::new(); nch]);
        let mut got = self.inner.read_block(&mut raw, PULL / 4)?;
        let mut total = got;
        while got > 0 && total < PULL / 8 {
            got = self.inner.read_block(&mut self.tmp, PULL / 4 - total)?;
            for (r, t) in raw.iter_mut().zip(&self.tmp) {
                r.extend_from_slice(t);
            }
            total += got;
        }
        if total == 0 {
            clear(&mut raw);
        }
        self.n_in += total as u64;
        Ok(raw)
    }

    /// Keeps up to DEPTH input blocks with the worker and takes one answer; after the last
    /// block, what the pass learned.
    fn advance(&mut self) -> Result<Option<End>, FileError> {
        while self.in_flight < DEPTH && !self.sent_last {
            self.started = true;
            let raw = self.read_input()?;
            let last = raw.first().is_none_or(Vec::is_empty);
            let job = Job { raw, last, out: self.spare_out.pop(), want: self.want.take() };
            let sent = self.jobs.as_ref().is_some_and(|j| j.send(job).is_ok());
            if !sent {
                break; // the worker stopped on an error: its answer is waiting
            }
            self.in_flight += 1;
            self.sent_last = last;
        }
        let stopped = || self.err("the preprocessing thread stopped".into());
        if self.in_flight == 0 {
            return Err(stopped());
        }
        let d = self.done.recv().map_err(|_| stopped())?;
        self.in_flight -= 1;
        let d = d.map_err(|m| self.err(m))?;
        self.spare_raw.push(d.raw);
        self.n_out += d.data.first().map_or(0, Vec::len) as u64;
        if d.data.first().is_some_and(|v| !v.is_empty()) {
            self.ready.push_back(d.data);
        } else {
            self.spare_out.push(d.data);
        }
        if d.end.is_some() {
            self.ended = true;
        }
        Ok(d.end)
    }

    /// Runs the stream to its end without handing anything out; what the pass learned.
    fn drain(&mut self) -> Result<End, FileError> {
        loop {
            let end = self.advance()?;
            self.spare_out.extend(self.ready.drain(..));
            if let Some(e) = end {
                return Ok(e);
            }
        }
    }

    fn store_report(&mut self, end: End) {
        let mut l = self.learned.lock().unwrap_or_else(|e| e.into_inner());
        if l.report.is_some() {
            return;
        }
        let stretches = end.stretches.clone().unwrap_or_default();
        let mut by: Vec<(String, usize)> = Vec::new();
        for s in &stretches {
            match by.iter_mut().find(|b| b.0 == s.channel) {
                Some(b) => b.1 += s.end - s.start,
                None => by.push((s.channel.clone(), s.end - s.start)),
            }
        }
        l.report = Some(StepsReport {
            removed_samples: stretches.iter().map(|s| s.end - s.start).sum(),
            removed_by_channel: by,
            removed: stretches.clone(),
            offsets: end.offsets.clone(),
            band: self.steps.band,
            band_taps: self.steps.band.map(|_| self.taps.unwrap_or(0)),
            resample: self.ratio,
            dt_before: self.inner.dt(),
            dt_after: self.dt_out,
            samples_before: self.n_in as usize,
            samples_after: self.n_out as usize,
        });
        if l.stretches.is_none() && self.steps.invalid.is_some() {
            l.stretches = Some(stretches);
        }
        if l.offsets.is_none() {
            l.offsets = end.offsets;
        }
    }
}

impl BlockSource for Preprocessed<'_> {
    fn channels(&self) -> &[ChannelInfo] {
        self.inner.channels()
    }
    fn dt(&self) -> f64 {
        self.dt_out
    }
    fn len_hint(&self) -> Option<u64> {
        // Known only when nothing is cut and nothing resampled.
        if self.steps.invalid.is_none() && self.ratio.is_none() {
            self.inner.len_hint()
        } else {
            None
        }
    }
    fn want_only(&mut self, ranges: &[(u64, u64)]) {
        // Only before the first block goes out (later the stream is past some of them).
        if !self.started {
            self.want = Some(ranges.to_vec());
        }
    }
    fn read_block(&mut self, out: &mut [Vec<f64>], max: usize) -> Result<usize, FileError> {
        clear(out);
        // One output block of the worker per call (fewer than `max` samples is allowed), so a
        // whole block is handed over without a copy.
        while self.ready.is_empty() && !self.ended {
            if let Some(e) = self.advance()? {
                self.store_report(e);
            }
        }
        let Some(front) = self.ready.front_mut() else { return Ok(0) };
        let len = front[0].len();
        let k = (len - self.rpos).min(max);
        if self.rpos == 0 && k == len {
            // The caller's buffers go back to the worker.
            for (o, f) in out.iter_mut().zip(front.iter_mut()) {
                std::mem::swap(o, f);
            }
            clear(front);
        } else {
            for (o, f) in out.iter_mut().zip(front.iter()) {
                o.extend_from_slice(&f[self.rpos..self.rpos + k]);
            }
            self.rpos += k;
        }
        if self.rpos == len || front[0].is_empty() {
            self.rpos = 0;
            if let Some(b) = self.ready.pop_front() {
                self.spare_out.push(b);
            }
        }
        Ok(k)
    }
}

impl Steps {
    pub fn is_empty(&self) -> bool {
        self.invalid.is_none() && self.dezero.is_none() && self.band.is_none() && self.resample_dt.is_none()
    }

    /// Runs the steps on an in-memory history: the same stream as for a file.
    pub fn apply(&self, th: &TimeHistory) -> Result<(TimeHistory, StepsReport), String> {
        let p = Pipeline::new(self, &th.channels, th.dt, "(in memory)")?;
        let mut open = || -> Result<Box<dyn BlockSource + '_>, FileError> { Ok(Box::new(MemorySource::new(th))) };
        let mut s = p.open(&mut open).map_err(|e| e.to_string())?;
        let out = crate::history::read_all(s.as_mut()).map_err(|e| e.to_string())?;
        drop(s);
        let rep = p.report().ok_or("preprocessing: no report after a complete pass")?;
        Ok((out, rep))
    }
}
