//! Multichannel time histories: equal-rate, sample-aligned channels with names and units, held in
//! memory (`TimeHistory`) or streamed block by block (`BlockSource`), so a 44 h × 16 channel record is
//! processed in bounded memory. File formats live in `file`, `rpc3` and `csvfile`; this module
//! knows none of them.
use crate::error::FileError;

/// Name and physical unit of one channel (unit as written in the file, e.g. "MPa", "m/s^2", "kN").
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct ChannelInfo {
    pub name: String,
    pub unit: String,
}

impl ChannelInfo {
    pub fn new(name: impl Into<String>, unit: impl Into<String>) -> Self {
        ChannelInfo { name: name.into(), unit: unit.into() }
    }
}

/// An in-memory multichannel time history. `data[c][i]` is channel `c` at time `i·dt` [s].
#[derive(Debug, Clone, PartialEq)]
pub struct TimeHistory {
    /// Sample interval [s].
    pub dt: f64,
    pub channels: Vec<ChannelInfo>,
    pub data: Vec<Vec<f64>>,
}

impl TimeHistory {
    /// Checks that every channel has the same length and `dt` is positive and finite.
    pub fn new(dt: f64, channels: Vec<ChannelInfo>, data: Vec<Vec<f64>>) -> Result<Self, String> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(format!("sample interval {dt} s is not positive"));
        }
        if channels.len() != data.len() {
            return Err(format!("{} channel names for {} data columns", channels.len(), data.len()));
        }
        if let Some(n) = data.first().map(Vec::len) {
            if let Some((c, d)) = data.iter().enumerate().find(|(_, d)| d.len() != n) {
                return Err(format!("channel {} has {} samples, channel 0 has {n}", channels[c].name, d.len()));
            }
        }
        Ok(TimeHistory { dt, channels, data })
    }

    /// Number of samples per channel.
    pub fn len(&self) -> usize {
        self.data.first().map_or(0, Vec::len)
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Duration [s] = samples · dt.
    pub fn duration(&self) -> f64 {
        self.len() as f64 * self.dt
    }

    /// Index of the channel named `name`.
    pub fn channel_index(&self, name: &str) -> Option<usize> {
        self.channels.iter().position(|c| c.name == name)
    }
}

/// A streamed multichannel time history.
pub trait BlockSource {
    fn channels(&self) -> &[ChannelInfo];
    /// Sample interval [s].
    fn dt(&self) -> f64;
    /// Total samples per channel if the format states it up front.
    fn len_hint(&self) -> Option<u64>;
    /// Replaces `out[c]` with the next up to `max` samples of each channel and returns how many
    /// were read (0 at the end). `out.len()` must equal the channel count.
    fn read_block(&mut self, out: &mut [Vec<f64>], max: usize) -> Result<usize, FileError>;
    /// A hint, given before the first read: only the samples in `ranges` (sorted, disjoint
    /// [start, end) sample indices) will be used. A source may then hand out anything of the
    /// right length elsewhere — the preprocessing skips its band-pass there — but the samples
    /// inside the ranges must be exactly what it would give without the hint.
    fn want_only(&mut self, _ranges: &[(u64, u64)]) {}
}

/// Index of the first sample for which `bad` holds. Chunks are tested whole, without an early
/// exit (which vectorises); the position is looked up only in a chunk that has one.
pub(crate) fn first_sample(x: &[f64], bad: impl Fn(f64) -> bool + Copy) -> Option<usize> {
    const CHUNK: usize = 64;
    let (k, chunk) = x.chunks(CHUNK).enumerate().find(|(_, c)| c.iter().fold(false, |any, &v| any | bad(v)))?;
    chunk.iter().position(|&v| bad(v)).map(|i| k * CHUNK + i)
}

/// Opens a record afresh, for each pass of a multi-pass algorithm.
pub type Opener<'a> = dyn FnMut() -> Result<Box<dyn BlockSource + 'a>, FileError> + 'a;

/// Reads the rest of a source into memory.
pub fn read_all(src: &mut dyn BlockSource) -> Result<TimeHistory, FileError> {
    let nc = src.channels().len();
    let mut data: Vec<Vec<f64>> = (0..nc).map(|_| Vec::with_capacity(src.len_hint().unwrap_or(0) as usize)).collect();
    let mut block = vec![Vec::new(); nc];
    while src.read_block(&mut block, 1 << 16)? > 0 {
        for (d, b) in data.iter_mut().zip(&block) {
            d.extend_from_slice(b);
        }
    }
    Ok(TimeHistory { dt: src.dt(), channels: src.channels().to_vec(), data })
}

/// An in-memory history as a `BlockSource` (for code written against streams).
pub struct MemorySource<'a> {
    th: &'a TimeHistory,
    pos: usize,
}

impl<'a> MemorySource<'a> {
    pub fn new(th: &'a TimeHistory) -> Self {
        MemorySource { th, pos: 0 }
    }
}

impl BlockSource for MemorySource<'_> {
    fn channels(&self) -> &[ChannelInfo] {
        &self.th.channels
    }
    fn dt(&self) -> f64 {
        self.th.dt
    }
    fn len_hint(&self) -> Option<u64> {
        Some(self.th.len() as u64)
    }
    fn read_block(&mut self, out: &mut [Vec<f64>], max: usize) -> Result<usize, FileError> {
        let n = max.min(self.th.len() - self.pos);
        for (o, d) in out.iter_mut().zip(&self.th.data) {
            o.clear();
            o.extend_from_slice(&d[self.pos..self.pos + n]);
        }
        self.pos += n;
        Ok(n)
    }
}

/// A source that reports its progress: after every block, `report(samples read so far, total
/// if known)`; at the end (a block of 0), once more with `done` set.
pub struct ProgressSource<'a, F: FnMut(Progress)> {
    inner: Box<dyn BlockSource + 'a>,
    read: u64,
    report: F,
}

/// What a `ProgressSource` reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Progress {
    /// Samples per channel read so far.
    pub samples: u64,
    /// Samples per channel in the record, when the format states it.
    pub total: Option<u64>,
    /// The end of the record was reached.
    pub done: bool,
}

impl<'a, F: FnMut(Progress)> ProgressSource<'a, F> {
    pub fn new(inner: Box<dyn BlockSource + 'a>, report: F) -> Self {
        ProgressSource { inner, read: 0, report }
    }
}

impl<F: FnMut(Progress)> BlockSource for ProgressSource<'_, F> {
    fn channels(&self) -> &[ChannelInfo] {
        self.inner.channels()
    }
    fn dt(&self) -> f64 {
        self.inner.dt()
    }
    fn len_hint(&self) -> Option<u64> {
        self.inner.len_hint()
    }
    fn want_only(&mut self, ranges: &[(u64, u64)]) {
        self.inner.want_only(ranges)
    }
    fn read_block(&mut self, out: &mut [Vec<f64>], max: usize) -> Result<usize, FileError> {
        let n = self.inner.read_block(out, max)?;
        self.read += n as u64;
        (self.report)(Progress { samples: self.read, total: self.inner.len_hint(), done: n == 0 });
        Ok(n)
    }
}

/// Indices of the channels named in `names`, in that order (all channels when `names` is empty).
/// `path` names the record in the error.
pub fn select_channels(channels: &[ChannelInfo], names: &[String], path: &str) -> Result<Vec<usize>, FileError> {
    if names.is_empty() {
        return Ok((0..channels.len()).collect());
    }
    names
        .iter()
        .map(|n| {
            channels.iter().position(|c| &c.name == n).ok_or_else(|| {
                FileError::invalid(
                    path,
                    format!(
                        "no channel named '{n}' (channels: {})",
                        channels.iter().map(|c| c.name.as_str()).collect::<Vec<_>>().join(", ")
                    ),
                )
            })
        })
        .collect()
}
