//! Multichannel time histories: equal-rate, sample-aligned channels with names and units, held in
//! memory (`TimeHistory`) or streamed block by block (`Source`), so a 44 h × 16 channel record is
//! processed in bounded memory.
use crate::error::FileError;
use std::path::Path;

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

    /// Reads a whole file (`.csv` or an RPC III extension), chosen by extension.
    pub fn read(path: &Path) -> Result<Self, FileError> {
        let mut src = open(path)?;
        read_all(src.as_mut())
    }

    /// Writes to `.csv` or RPC III by extension. RPC III is written as float32 (no quantisation).
    pub fn write(&self, path: &Path) -> Result<(), FileError> {
        match Format::of(path)? {
            Format::Csv => crate::csvfile::write(path, self),
            Format::Rpc3 => crate::rpc3::write(path, self, &crate::rpc3::WriteOptions::float32()),
        }
    }
}

/// A streamed multichannel time history.
pub trait Source {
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

/// Reads the rest of a source into memory.
pub fn read_all(src: &mut dyn Source) -> Result<TimeHistory, FileError> {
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

/// An in-memory history as a `Source` (for code written against streams).
pub struct MemorySource<'a> {
    th: &'a TimeHistory,
    pos: usize,
}

impl<'a> MemorySource<'a> {
    pub fn new(th: &'a TimeHistory) -> Self {
        MemorySource { th, pos: 0 }
    }
}

impl Source for MemorySource<'_> {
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

/// File formats recognised by extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    Csv,
    Rpc3,
}

impl Format {
    pub fn of(path: &Path) -> Result<Format, FileError> {
        let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
        match ext.as_str() {
            "csv" => Ok(Format::Csv),
            "rsp" | "drv" | "tim" | "rpc" => Ok(Format::Rpc3),
            _ => Err(FileError::invalid(
                &path.display().to_string(),
                format!("unknown time-history extension '.{ext}' (expected .csv, .rsp, .drv, .tim or .rpc)"),
            )),
        }
    }
}

/// Opens a file as a stream, by extension.
pub fn open(path: &Path) -> Result<Box<dyn Source>, FileError> {
    Ok(match Format::of(path)? {
        Format::Csv => Box::new(crate::csvfile::CsvReader::open(path)?),
        Format::Rpc3 => Box::new(crate::rpc3::Rpc3Reader::open(path)?),
    })
}
