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
use crate::history::{ChannelInfo, MemorySource, Source, TimeHistory};
use std::sync::{Arc, Mutex};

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
        Ok(Pipeline { steps: steps.clone(), channels: channels.to_vec(), dt, label: label.to_string(), taps, ratio, learned: Default::default() })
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
    pub fn open<'a>(&self, open: &mut dyn FnMut() -> Result<Box<dyn Source + 'a>, FileError>) -> Result<Box<dyn Source + 'a>, FileError> {
        let need_mean = self.steps.dezero == Some(Dezero::Mean) && self.lock().offsets.is_none();
        if need_mean {
            let mut s = self.stream(open()?)?;
            let nch = self.channels.len();
            let mut sum = vec![0.0f64; nch];
            let mut n = 0u64;
            let mut blk = vec![Vec::new(); nch];
            while s.pull_cleaned(&mut blk)? {
                for (a, b) in sum.iter_mut().zip(&blk) {
                    // Sample by sample, so the sum does not depend on the block sizes.
                    for v in b {
                        *a += v;
                    }
                }
                n += blk.first().map_or(0, Vec::len) as u64;
            }
            let mut l = self.lock();
            l.offsets = Some(sum.iter().map(|s| if n == 0 { 0.0 } else { s / n as f64 }).collect());
            if l.stretches.is_none() {
                l.stretches = s.invalid.as_ref().map(|i| i.done.clone());
            }
        }
        Ok(Box::new(self.stream(open()?)?))
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Learned> {
        // A panic elsewhere cannot leave Learned half-written (each field is set whole).
        self.learned.lock().unwrap_or_else(|e| e.into_inner())
    }

    fn stream<'a>(&self, inner: Box<dyn Source + 'a>) -> Result<Preprocessed<'a>, FileError> {
        if inner.channels().len() != self.channels.len() {
            return Err(self.err(format!("the record has {} channels, the steps were planned for {}", inner.channels().len(), self.channels.len())));
        }
        let l = self.lock();
        let nch = self.channels.len();
        let names: Vec<String> = self.channels.iter().map(|c| c.name.clone()).collect();
        let dezero = self.steps.dezero.map(|m| {
            let n_static = match m {
                Dezero::Mean => 0,
                Dezero::Static { static_s } => ((static_s / self.dt).round() as usize).max(1),
            };
            DezeroStage { n_static, offsets: l.offsets.clone(), held: vec![Vec::new(); nch], sum: vec![0.0; nch], n: 0 }
        });
        Ok(Preprocessed {
            invalid: self.steps.invalid.as_ref().map(|r| invalid::InvalidStage::new(r, names, l.stretches.clone())),
            dezero,
            fir: self.taps.as_ref().map(|h| fir::FirStage::new(h, nch)),
            resample: self.ratio.map(|(u, d)| resample::ResampleStage::new(u, d, nch)),
            inner,
            dt_out: self.dt_out(),
            label: self.label.clone(),
            learned: self.learned.clone(),
            steps: self.steps.clone(),
            ratio: self.ratio,
            taps: self.taps.as_ref().map(Vec::len),
            raw: vec![Vec::new(); nch],
            a: vec![Vec::new(); nch],
            b: vec![Vec::new(); nch],
            queue: vec![Vec::new(); nch],
            qpos: 0,
            ended: false,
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

/// A preprocessed stream (from [`Pipeline::open`]).
pub struct Preprocessed<'a> {
    inner: Box<dyn Source + 'a>,
    invalid: Option<invalid::InvalidStage>,
    dezero: Option<DezeroStage>,
    fir: Option<fir::FirStage>,
    resample: Option<resample::ResampleStage>,
    dt_out: f64,
    label: String,
    learned: Arc<Mutex<Learned>>,
    steps: Steps,
    ratio: Option<(u64, u64)>,
    taps: Option<usize>,
    raw: Vec<Vec<f64>>,
    a: Vec<Vec<f64>>,
    b: Vec<Vec<f64>>,
    queue: Vec<Vec<f64>>,
    qpos: usize,
    ended: bool,
    n_in: u64,
    n_out: u64,
}

/// Input block size of the stages.
const PULL: usize = 1 << 16;

fn clear(v: &mut [Vec<f64>]) {
    v.iter_mut().for_each(Vec::clear);
}

impl Preprocessed<'_> {
    fn err(&self, m: String) -> FileError {
        FileError::Invalid { path: self.label.clone(), msg: format!("preprocessing: {m}") }
    }

    /// Step 1 only (for learning the means): the next cleaned samples into `out`; false at the end.
    fn pull_cleaned(&mut self, out: &mut [Vec<f64>]) -> Result<bool, FileError> {
        clear(out);
        while !self.ended {
            let got = self.inner.read_block(&mut self.raw, PULL)?;
            match &mut self.invalid {
                Some(s) if got == 0 => s.finish(out),
                Some(s) => s.push(&self.raw, out),
                None => out.iter_mut().zip(&self.raw).for_each(|(o, r)| o.extend_from_slice(r)),
            }
            self.ended = got == 0;
            if out.first().is_some_and(|o| !o.is_empty()) {
                return Ok(true);
            }
        }
        Ok(false)
    }

    /// Reads one input block through every stage into the queue.
    fn pull(&mut self) -> Result<(), FileError> {
        let got = self.inner.read_block(&mut self.raw, PULL)?;
        self.n_in += got as u64;
        let last = got == 0;
        // raw → a (invalid) → b (dezero) → a (band) → b (resample) → queue; a stage that is off
        // passes its input through.
        let (mut a, mut b) = (std::mem::take(&mut self.a), std::mem::take(&mut self.b));
        clear(&mut a);
        match &mut self.invalid {
            Some(s) if last => s.finish(&mut a),
            Some(s) => s.push(&self.raw, &mut a),
            None => a.iter_mut().zip(&self.raw).for_each(|(o, r)| o.extend_from_slice(r)),
        }
        clear(&mut b);
        match &mut self.dezero {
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
            let r = s.push(&b, &mut a).and_then(|_| if last { s.finish(&mut a) } else { Ok(()) });
            if let Err(e) = r {
                return Err(self.err(e));
            }
        } else {
            std::mem::swap(&mut a, &mut b);
        }
        clear(&mut b);
        if self.resample.is_some() {
            if let Some((c, i)) = a.iter().enumerate().find_map(|(c, v)| v.iter().position(|x| !x.is_finite()).map(|i| (c, i))) {
                return Err(self.err(format!(
                    "channel {}: a non-finite sample (NaN or infinite) reaches the resampling ({i} samples into a block): enable invalid-stretch removal",
                    self.inner.channels()[c].name
                )));
            }
        }
        match &mut self.resample {
            Some(s) => {
                s.push(&a, &mut b);
                if last {
                    s.finish(&mut b);
                }
            }
            None => std::mem::swap(&mut a, &mut b),
        }
        for (q, v) in self.queue.iter_mut().zip(&b) {
            q.extend_from_slice(v);
        }
        self.n_out += b.first().map_or(0, Vec::len) as u64;
        (self.a, self.b) = (a, b);
        if last {
            self.ended = true;
            self.store_report();
        }
        Ok(())
    }

    fn store_report(&mut self) {
        let mut l = self.learned.lock().unwrap_or_else(|e| e.into_inner());
        if l.report.is_some() {
            return;
        }
        let stretches = self.invalid.as_ref().map(|s| s.done.clone()).unwrap_or_default();
        let mut by: Vec<(String, usize)> = Vec::new();
        for s in &stretches {
            match by.iter_mut().find(|b| b.0 == s.channel) {
                Some(b) => b.1 += s.end - s.start,
                None => by.push((s.channel.clone(), s.end - s.start)),
            }
        }
        let offsets = self.dezero.as_ref().and_then(|d| d.offsets.clone());
        l.report = Some(StepsReport {
            removed_samples: stretches.iter().map(|s| s.end - s.start).sum(),
            removed_by_channel: by,
            removed: stretches.clone(),
            offsets: offsets.clone(),
            band: self.steps.band,
            band_taps: self.steps.band.map(|_| self.taps.unwrap_or(0)),
            resample: self.ratio,
            dt_before: self.inner.dt(),
            dt_after: self.dt_out,
            samples_before: self.n_in as usize,
            samples_after: self.n_out as usize,
        });
        if l.stretches.is_none() && self.invalid.is_some() {
            l.stretches = Some(stretches);
        }
        if l.offsets.is_none() {
            l.offsets = offsets;
        }
    }
}

impl Source for Preprocessed<'_> {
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
    fn read_block(&mut self, out: &mut [Vec<f64>], max: usize) -> Result<usize, FileError> {
        while self.queue[0].len() - self.qpos < max && !self.ended {
            self.pull()?;
        }
        let k = (self.queue[0].len() - self.qpos).min(max);
        for (o, q) in out.iter_mut().zip(self.queue.iter_mut()) {
            o.clear();
            o.extend_from_slice(&q[self.qpos..self.qpos + k]);
        }
        self.qpos += k;
        if self.qpos > PULL {
            for q in self.queue.iter_mut() {
                q.drain(..self.qpos);
            }
            self.qpos = 0;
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
        let mut open = || -> Result<Box<dyn Source + '_>, FileError> { Ok(Box::new(MemorySource::new(th))) };
        let mut s = p.open(&mut open).map_err(|e| e.to_string())?;
        let out = crate::history::read_all(s.as_mut()).map_err(|e| e.to_string())?;
        drop(s);
        let rep = p.report().ok_or("preprocessing: no report after a complete pass")?;
        Ok((out, rep))
    }
}
