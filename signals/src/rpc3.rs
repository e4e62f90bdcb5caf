//! MTS RPC III time-history files (.rsp/.drv/.tim): streaming reader and writer.
//!
//! Layout (MTS "RPC File Formats"; see docs/formats.md): 512-byte blocks; a header of
//! NUM_HEADER_BLOCKS blocks, each holding four 128-byte records (32-byte key + 96-byte value,
//! NUL-padded, latin-1); records 1–3 are FORMAT, NUM_HEADER_BLOCKS, NUM_PARAMS. Data follows at
//! NUM_HEADER_BLOCKS·512 as demultiplexed groups: for each group, PTS_PER_GROUP samples of channel
//! 1, then of channel 2, …; int16 × SCALE.CHAN_n (SHORT_INTEGER) or IEEE float32 (FLOATING_POINT).
//! The last group is written whole; the samples past FRAMES·PTS_PER_FRAME (or past
//! `RAILRIG_SAMPLES` when present) are padding.
use crate::error::FileError;
use crate::file::atomic::AtomicFile;
use crate::history::{BlockSource, ChannelInfo, TimeHistory};
use std::fs::File;
use std::io::{BufWriter, Read, Seek, SeekFrom, Write};
use std::path::Path;

const BLOCK: usize = 512;
const RECORD: usize = 128;
const KEY_LEN: usize = 32;
const VALUE_LEN: usize = 96;
/// MTS default full scale of int16 data: 2^15 − 16.
pub const INT_FULL_SCALE: i32 = 32752;
/// The exact samples per channel when the record does not fill its last frame. RPC III itself
/// counts whole frames (FRAMES, HALF_FRAMES), so any other length reads back with its padding in
/// other tools; this vendor key (prefixed like nCode's `NCODE_*` keys, which other readers keep
/// and ignore) carries the true length. Written only when it differs from FRAMES·PTS_PER_FRAME.
pub const SAMPLES_KEY: &str = "RAILRIG_SAMPLES";
/// Upper bound on header blocks we accept before looking at the file size (spec: 256).
const MAX_HEADER_BLOCKS: usize = 1 << 16;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Endian {
    Little,
    Big,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DataType {
    /// int16 samples, value = count · SCALE.CHAN_n.
    Int16,
    /// IEEE float32 samples.
    Float32,
}

impl DataType {
    fn bytes(self) -> usize {
        match self {
            DataType::Int16 => 2,
            DataType::Float32 => 4,
        }
    }
}

/// The header as an ordered list of (key, value) records, values as stored (untrimmed), so that
/// unknown and vendor keys survive a read → write round trip byte for byte.
#[derive(Debug, Clone, PartialEq)]
pub struct Header {
    pub entries: Vec<(String, String)>,
    /// NUM_HEADER_BLOCKS as stored: may exceed what NUM_PARAMS needs.
    pub num_header_blocks: usize,
}

impl Header {
    pub fn get(&self, key: &str) -> Option<&str> {
        self.entries.iter().find(|(k, _)| k == key).map(|(_, v)| v.as_str())
    }

    /// Sets a key (replacing its value in place, or appending it).
    pub fn set(&mut self, key: &str, value: impl Into<String>) {
        let value = value.into();
        match self.entries.iter_mut().find(|(k, _)| k == key) {
            Some(e) => e.1 = value,
            None => self.entries.push((key.to_string(), value)),
        }
    }

    fn blocks_needed(&self) -> usize {
        self.entries.len().div_ceil(4).max(1)
    }
}

/// What the reader found in the header, checked.
#[derive(Debug, Clone)]
pub struct Layout {
    pub endian: Endian,
    pub data_type: DataType,
    pub channels: Vec<ChannelInfo>,
    /// SCALE.CHAN_n (EU per count) for int16 data; 1 for float data.
    pub scales: Vec<f64>,
    pub dt: f64,
    pub pts_per_frame: usize,
    pub pts_per_group: usize,
    pub frames: usize,
    /// Samples per channel without padding.
    pub samples: u64,
    pub groups: u64,
    pub data_offset: u64,
}

/// Streaming RPC III reader: one group (PTS_PER_GROUP samples × channels) in memory at a time.
pub struct Rpc3Reader {
    path: String,
    file: std::io::BufReader<File>,
    pub header: Header,
    pub layout: Layout,
    /// The loaded group as stored.
    raw: Vec<u8>,
    group_pos: usize,
    group_len: usize,
    next_group: u64,
    delivered: u64,
}

fn field(bytes: &[u8]) -> String {
    let end = bytes.iter().position(|&b| b == 0).unwrap_or(bytes.len());
    // latin-1: every byte is the code point of the same value.
    bytes[..end].iter().map(|&b| b as char).collect()
}

fn parse_num<T: std::str::FromStr>(path: &str, h: &Header, key: &str) -> Result<T, FileError> {
    let v = h.get(key).ok_or_else(|| FileError::rpc3(path, format!("required key {key} is missing")))?;
    v.trim().parse::<T>().map_err(|_| FileError::rpc3(path, format!("key {key}: cannot parse value '{}'", v.trim())))
}

/// Parses and checks a header given the whole header byte region (NUM_HEADER_BLOCKS·512 bytes).
fn parse_header(path: &str, bytes: &[u8], num_header_blocks: usize) -> Result<Header, FileError> {
    let num_params: usize = {
        let k = field(&bytes[2 * RECORD..2 * RECORD + KEY_LEN]);
        if k != "NUM_PARAMS" {
            return Err(FileError::rpc3(path, format!("record 3 must be NUM_PARAMS, found '{k}'")));
        }
        let v = field(&bytes[2 * RECORD + KEY_LEN..3 * RECORD]);
        v.trim()
            .parse()
            .map_err(|_| FileError::rpc3(path, format!("key NUM_PARAMS: cannot parse value '{}'", v.trim())))?
    };
    if num_params < 3 || num_params > num_header_blocks * 4 {
        return Err(FileError::rpc3(
            path,
            format!(
                "NUM_PARAMS = {num_params} does not fit NUM_HEADER_BLOCKS = {num_header_blocks} (4 records per block)"
            ),
        ));
    }
    let mut entries = Vec::with_capacity(num_params);
    for r in 0..num_params {
        let rec = &bytes[r * RECORD..(r + 1) * RECORD];
        let key = field(&rec[..KEY_LEN]);
        if key.trim().is_empty() {
            return Err(FileError::rpc3(
                path,
                format!("header record {} (byte {}) has an empty key", r + 1, r * RECORD),
            ));
        }
        entries.push((key, field(&rec[KEY_LEN..])));
    }
    Ok(Header { entries, num_header_blocks })
}

fn layout(path: &str, h: &Header, file_len: u64) -> Result<Layout, FileError> {
    let format = h.get("FORMAT").unwrap_or("").trim();
    let endian = match format {
        "BINARY_IEEE_LITTLE_END" | "BINARY" => Endian::Little,
        "BINARY_IEEE_BIG_END" => Endian::Big,
        "ASCII" => return Err(FileError::rpc3(path, "FORMAT = ASCII is not supported (binary only)")),
        other => return Err(FileError::rpc3(path, format!("key FORMAT: unknown value '{other}'"))),
    };
    match h.get("FILE_TYPE").map(str::trim) {
        Some("TIME_HISTORY") => {}
        Some(other) => return Err(FileError::rpc3(path, format!("key FILE_TYPE: '{other}' is not TIME_HISTORY"))),
        None => return Err(FileError::rpc3(path, "required key FILE_TYPE is missing")),
    }
    let data_type = match h.get("DATA_TYPE").map(str::trim) {
        None | Some("SHORT_INTEGER") => DataType::Int16,
        Some("FLOATING_POINT") => DataType::Float32,
        Some(other) => return Err(FileError::rpc3(path, format!("key DATA_TYPE: unknown value '{other}'"))),
    };
    let nch: usize = parse_num(path, h, "CHANNELS")?;
    if nch == 0 || nch > 4096 {
        return Err(FileError::rpc3(path, format!("key CHANNELS: {nch} is out of range 1..=4096")));
    }
    let dt: f64 = parse_num(path, h, "DELTA_T")?;
    if !(dt.is_finite() && dt > 0.0) {
        return Err(FileError::rpc3(path, format!("key DELTA_T: {dt} is not a positive time step")));
    }
    let ppf: usize = parse_num(path, h, "PTS_PER_FRAME")?;
    let ppg: usize = parse_num(path, h, "PTS_PER_GROUP")?;
    let frames: usize = parse_num(path, h, "FRAMES")?;
    if ppf == 0 || ppg == 0 || ppg % ppf != 0 || ppg > 1 << 24 {
        return Err(FileError::rpc3(
            path,
            format!("PTS_PER_GROUP = {ppg} must be a positive multiple of PTS_PER_FRAME = {ppf} (at most 2^24)"),
        ));
    }
    let half: usize = match h.get("HALF_FRAMES") {
        Some(_) => parse_num(path, h, "HALF_FRAMES")?,
        None => 0,
    };
    if half > 1 {
        return Err(FileError::rpc3(path, format!("key HALF_FRAMES: {half} is not 0 or 1")));
    }
    let framed = (frames as u64 * ppf as u64).saturating_sub((half * ppf / 2) as u64);
    let samples = match h.get(SAMPLES_KEY) {
        None => framed,
        Some(_) => {
            let n: u64 = parse_num(path, h, SAMPLES_KEY)?;
            // The stored frames must be exactly the ones needed for n samples.
            let lo = framed.saturating_sub(ppf as u64);
            if n > framed || n <= lo {
                return Err(FileError::rpc3(
                    path,
                    format!("key {SAMPLES_KEY}: {n} samples do not fit FRAMES = {frames} of PTS_PER_FRAME = {ppf} (expected {}..={framed})", lo + 1),
                ));
            }
            n
        }
    };
    let frames_per_group = (ppg / ppf) as u64;
    let groups = (frames as u64).div_ceil(frames_per_group);
    let data_offset = (h.num_header_blocks * BLOCK) as u64;
    let expected = groups
        .checked_mul((ppg * nch * data_type.bytes()) as u64)
        .and_then(|d| d.checked_add(data_offset))
        .ok_or_else(|| FileError::rpc3(path, "sizes in the header overflow"))?;
    if expected != file_len {
        return Err(FileError::rpc3(
            path,
            format!(
                "file is {file_len} bytes, the header implies {expected} ({} header blocks + {groups} groups × \
                 {ppg} points × {nch} channels × {} bytes){}",
                h.num_header_blocks,
                data_type.bytes(),
                if file_len < expected { ": truncated" } else { "" }
            ),
        ));
    }
    let mut channels = Vec::with_capacity(nch);
    let mut scales = Vec::with_capacity(nch);
    for c in 1..=nch {
        let name =
            h.get(&format!("DESC.CHAN_{c}")).map(|s| s.trim().to_string()).unwrap_or_else(|| format!("CHAN_{c}"));
        let unit = h.get(&format!("UNITS.CHAN_{c}")).map(|s| s.trim().to_string()).unwrap_or_default();
        channels.push(ChannelInfo { name, unit });
        let scale = match data_type {
            DataType::Int16 => {
                let s: f64 = parse_num(path, h, &format!("SCALE.CHAN_{c}"))?;
                // A full-scale count times the scale must be finite too, or samples would read as ±inf.
                if !(s * 32768.0).is_finite() {
                    return Err(FileError::rpc3(
                        path,
                        format!("key SCALE.CHAN_{c}: {s} is not finite (or overflows at full scale)"),
                    ));
                }
                s
            }
            DataType::Float32 => 1.0,
        };
        scales.push(scale);
    }
    Ok(Layout {
        endian,
        data_type,
        channels,
        scales,
        dt,
        pts_per_frame: ppf,
        pts_per_group: ppg,
        frames,
        samples,
        groups,
        data_offset,
    })
}

impl Rpc3Reader {
    pub fn open(path: &Path) -> Result<Self, FileError> {
        let p = path.display().to_string();
        let f = File::open(path).map_err(|e| FileError::io(&p, e))?;
        let file_len = f.metadata().map_err(|e| FileError::io(&p, e))?.len();
        let mut file = std::io::BufReader::with_capacity(1 << 20, f);
        let mut first = [0u8; BLOCK];
        if file_len < BLOCK as u64 {
            return Err(FileError::rpc3(
                &p,
                format!("file is {file_len} bytes, shorter than one 512-byte header block"),
            ));
        }
        file.read_exact(&mut first).map_err(|e| FileError::io(&p, e))?;
        let k0 = field(&first[..KEY_LEN]);
        if k0 != "FORMAT" {
            return Err(FileError::rpc3(&p, format!("record 1 must be FORMAT, found '{k0}': not an RPC III file")));
        }
        let k1 = field(&first[RECORD..RECORD + KEY_LEN]);
        if k1 != "NUM_HEADER_BLOCKS" {
            return Err(FileError::rpc3(&p, format!("record 2 must be NUM_HEADER_BLOCKS, found '{k1}'")));
        }
        let v1 = field(&first[RECORD + KEY_LEN..2 * RECORD]);
        let nhb: usize = v1
            .trim()
            .parse()
            .map_err(|_| FileError::rpc3(&p, format!("key NUM_HEADER_BLOCKS: cannot parse value '{}'", v1.trim())))?;
        if nhb == 0 || nhb > MAX_HEADER_BLOCKS || (nhb * BLOCK) as u64 > file_len {
            return Err(FileError::rpc3(
                &p,
                format!("NUM_HEADER_BLOCKS = {nhb} ({} bytes) does not fit the {file_len}-byte file", nhb * BLOCK),
            ));
        }
        let mut bytes = vec![0u8; nhb * BLOCK];
        bytes[..BLOCK].copy_from_slice(&first);
        file.read_exact(&mut bytes[BLOCK..]).map_err(|e| FileError::io(&p, e))?;
        let header = parse_header(&p, &bytes, nhb)?;
        let layout = layout(&p, &header, file_len)?;
        let nch = layout.channels.len();
        // The size check bounds one group by the file length, except for an empty record.
        let ppg = if layout.groups == 0 { 0 } else { layout.pts_per_group };
        Ok(Rpc3Reader {
            raw: vec![0u8; ppg * nch * layout.data_type.bytes()],
            path: p,
            file,
            header,
            layout,
            group_pos: 0,
            group_len: 0,
            next_group: 0,
            delivered: 0,
        })
    }

    /// Reads the next group's raw bytes; they are decoded as blocks are handed out.
    fn load_group(&mut self) -> Result<(), FileError> {
        self.file.read_exact(&mut self.raw).map_err(|e| FileError::io(&self.path, e))?;
        let left = self.layout.samples - self.delivered;
        self.group_len = (self.layout.pts_per_group as u64).min(left) as usize;
        self.group_pos = 0;
        self.next_group += 1;
        Ok(())
    }

    /// Appends samples [from, from + n) of channel `c` of the loaded group to `out`.
    fn decode(&self, c: usize, from: usize, n: usize, out: &mut Vec<f64>) {
        let ppg = self.layout.pts_per_group;
        let big = self.layout.endian == Endian::Big;
        match self.layout.data_type {
            DataType::Int16 => {
                let s = self.layout.scales[c];
                let raw = &self.raw[(c * ppg + from) * 2..(c * ppg + from + n) * 2];
                let word = |b: &[u8]| -> i16 {
                    let b = [b[0], b[1]];
                    if big {
                        i16::from_be_bytes(b)
                    } else {
                        i16::from_le_bytes(b)
                    }
                };
                out.extend(raw.chunks_exact(2).map(|b| word(b) as f64 * s));
            }
            DataType::Float32 => {
                let raw = &self.raw[(c * ppg + from) * 4..(c * ppg + from + n) * 4];
                if big {
                    out.extend(raw.chunks_exact(4).map(|b| f32::from_be_bytes([b[0], b[1], b[2], b[3]]) as f64));
                } else {
                    out.extend(raw.chunks_exact(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64));
                }
            }
        }
    }
}

impl BlockSource for Rpc3Reader {
    fn channels(&self) -> &[ChannelInfo] {
        &self.layout.channels
    }
    fn dt(&self) -> f64 {
        self.layout.dt
    }
    fn len_hint(&self) -> Option<u64> {
        Some(self.layout.samples)
    }
    fn read_block(&mut self, out: &mut [Vec<f64>], max: usize) -> Result<usize, FileError> {
        for o in out.iter_mut() {
            o.clear();
        }
        let mut n = 0;
        while n < max && self.delivered < self.layout.samples {
            if self.group_pos == self.group_len {
                if self.next_group == self.layout.groups {
                    break;
                }
                self.load_group()?;
                continue;
            }
            let take = (self.group_len - self.group_pos).min(max - n);
            for (c, o) in out.iter_mut().enumerate() {
                let at = o.len();
                self.decode(c, self.group_pos, take, o);
                // int16 × a scale checked at open is finite; float32 samples may be ±inf.
                if self.layout.data_type == DataType::Float32 {
                    if let Some(k) = crate::history::first_sample(&o[at..], f64::is_infinite) {
                        return Err(FileError::rpc3(
                            &self.path,
                            format!(
                                "channel {} '{}': sample {} is {}: ±inf is not a measurement",
                                c + 1,
                                self.layout.channels[c].name,
                                self.delivered + k as u64,
                                o[at + k]
                            ),
                        ));
                    }
                }
            }
            self.group_pos += take;
            self.delivered += take as u64;
            n += take;
        }
        Ok(n)
    }
}

/// Reads a whole RPC III file: the data and the header it came with.
pub fn read(path: &Path) -> Result<(TimeHistory, Header), FileError> {
    let mut r = Rpc3Reader::open(path)?;
    let th = crate::history::read_all(&mut r)?;
    Ok((th, r.header))
}

/// How the writer fills the unused points of the last group.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Padding {
    /// Repeat the last sample (avoids the spurious cycle a zero pad adds for readers that keep it).
    LastValue,
    /// Zeros, as the MTS document describes.
    Zero,
}

/// Writer settings.
#[derive(Debug, Clone)]
pub struct WriteOptions {
    pub data_type: DataType,
    pub endian: Endian,
    pub pts_per_frame: usize,
    pub pts_per_group: usize,
    pub padding: Padding,
    /// TIME_TYPE (RESPONSE, DRIVE, ...), used when the header template has none.
    pub time_type: String,
    /// For int16: SCALE.CHAN_n per channel [EU/count]; `None` = from the template header or, when
    /// the data are in memory, max|x| / 32752.
    pub scales: Option<Vec<f64>>,
}

impl WriteOptions {
    pub fn float32() -> Self {
        WriteOptions {
            data_type: DataType::Float32,
            endian: Endian::Little,
            pts_per_frame: 1024,
            pts_per_group: 2048,
            padding: Padding::LastValue,
            time_type: "RESPONSE".into(),
            scales: None,
        }
    }
    pub fn int16() -> Self {
        WriteOptions { data_type: DataType::Int16, ..Self::float32() }
    }
}

/// Streaming RPC III writer: buffers one group, writes it when full; `finish` pads the last group
/// and rewrites the header with the final FRAMES. The file appears under its name at `finish` (written next
/// to it until then: [`crate::file::atomic`]).
pub struct Rpc3Writer {
    path: String,
    file: BufWriter<AtomicFile>,
    header: Header,
    opts: WriteOptions,
    scales: Vec<f64>,
    group: Vec<Vec<f64>>,
    samples: u64,
    header_bytes: usize,
}

fn encode_header(path: &str, h: &Header) -> Result<Vec<u8>, FileError> {
    let mut out = vec![0u8; h.num_header_blocks * BLOCK];
    for (r, (k, v)) in h.entries.iter().enumerate() {
        let rec = &mut out[r * RECORD..(r + 1) * RECORD];
        for (dst, s, max, what) in [(0usize, k, KEY_LEN, "key"), (KEY_LEN, v, VALUE_LEN, "value")] {
            let mut bytes = Vec::with_capacity(s.len());
            for ch in s.chars() {
                let c = ch as u32;
                if c > 255 {
                    return Err(FileError::rpc3(path, format!("{what} '{s}' has a non-latin-1 character '{ch}'")));
                }
                bytes.push(c as u8);
            }
            if bytes.len() > max {
                return Err(FileError::rpc3(path, format!("{what} '{s}' is longer than {max} bytes")));
            }
            rec[dst..dst + bytes.len()].copy_from_slice(&bytes);
        }
    }
    Ok(out)
}

impl Rpc3Writer {
    /// Creates a file. `template` (e.g. the header of a file read earlier) supplies key order and
    /// any extra keys; the keys that describe the data are set from `channels`, `dt` and `opts`
    /// unless the template already holds the same value.
    pub fn create(
        path: &Path,
        channels: &[ChannelInfo],
        dt: f64,
        opts: WriteOptions,
        template: Option<&Header>,
    ) -> Result<Self, FileError> {
        let p = path.display().to_string();
        if channels.is_empty() {
            return Err(FileError::rpc3(&p, "cannot write a file without channels"));
        }
        if opts.pts_per_frame == 0
            || opts.pts_per_group % opts.pts_per_frame != 0
            || opts.pts_per_group == 0
            || opts.pts_per_group > 1 << 24
        {
            return Err(FileError::rpc3(
                &p,
                "PTS_PER_GROUP must be a positive multiple of PTS_PER_FRAME (at most 2^24)",
            ));
        }
        let nch = channels.len();
        let mut h = template.cloned().unwrap_or(Header { entries: Vec::new(), num_header_blocks: 0 });
        // Position-sensitive records first.
        let format = match opts.endian {
            Endian::Little => "BINARY_IEEE_LITTLE_END",
            Endian::Big => "BINARY_IEEE_BIG_END",
        };
        let keep_format = matches!(
            (h.get("FORMAT").map(str::trim), opts.endian),
            (Some("BINARY"), Endian::Little)
                | (Some("BINARY_IEEE_LITTLE_END"), Endian::Little)
                | (Some("BINARY_IEEE_BIG_END"), Endian::Big)
        );
        let format = if keep_format { h.get("FORMAT").unwrap().to_string() } else { format.to_string() };
        h.entries.retain(|(k, _)| k != "FORMAT" && k != "NUM_HEADER_BLOCKS" && k != "NUM_PARAMS");
        let set_num = |h: &mut Header, key: &str, v: f64, text: String| {
            let same = h.get(key).and_then(|s| s.trim().parse::<f64>().ok()) == Some(v);
            if !same {
                h.set(key, text);
            }
        };
        set_num(&mut h, "CHANNELS", nch as f64, nch.to_string());
        set_num(&mut h, "DELTA_T", dt, format!("{dt:.6E}"));
        set_num(&mut h, "PTS_PER_FRAME", opts.pts_per_frame as f64, opts.pts_per_frame.to_string());
        set_num(&mut h, "PTS_PER_GROUP", opts.pts_per_group as f64, opts.pts_per_group.to_string());
        if h.get("FILE_TYPE").is_none() {
            h.set("FILE_TYPE", "TIME_HISTORY");
        }
        if h.get("TIME_TYPE").is_none() {
            h.set("TIME_TYPE", opts.time_type.clone());
        }
        if h.get("FRAMES").is_none() {
            h.set("FRAMES", "0");
        }
        set_num(&mut h, "HALF_FRAMES", 0.0, "0".into());
        match opts.data_type {
            DataType::Int16 => {
                if h.get("DATA_TYPE").is_some() {
                    h.set("DATA_TYPE", "SHORT_INTEGER");
                }
                if template.is_none() {
                    h.set("INT_FULL_SCALE", INT_FULL_SCALE.to_string());
                }
            }
            DataType::Float32 => h.set("DATA_TYPE", "FLOATING_POINT"),
        }
        let mut scales = vec![1.0; nch];
        for (c, ch) in channels.iter().enumerate() {
            let n = c + 1;
            if h.get(&format!("DESC.CHAN_{n}")).map(str::trim) != Some(ch.name.as_str()) {
                h.set(&format!("DESC.CHAN_{n}"), ch.name.clone());
            }
            if h.get(&format!("UNITS.CHAN_{n}")).map(str::trim) != Some(ch.unit.as_str()) {
                h.set(&format!("UNITS.CHAN_{n}"), ch.unit.clone());
            }
            if opts.data_type == DataType::Int16 {
                let key = format!("SCALE.CHAN_{n}");
                let s = match (&opts.scales, h.get(&key).and_then(|s| s.trim().parse::<f64>().ok())) {
                    (Some(v), _) => {
                        *v.get(c).ok_or_else(|| FileError::rpc3(&p, format!("no scale given for channel {n}")))?
                    }
                    (None, Some(s)) => s,
                    (None, None) => return Err(FileError::rpc3(&p, format!("int16 output needs SCALE.CHAN_{n}"))),
                };
                if !(s.is_finite() && s > 0.0) {
                    return Err(FileError::rpc3(&p, format!("key {key}: scale {s} must be positive")));
                }
                set_num(&mut h, &key, s, format!("{s:.6E}"));
                // Use the value as it will be read back, so write → read → write is exact.
                scales[c] = h.get(&key).unwrap().trim().parse().unwrap();
            }
            if h.get(&format!("MAP.CHAN_{n}")).is_none() {
                h.set(&format!("MAP.CHAN_{n}"), n.to_string());
            }
        }
        let nparams = h.entries.len() + 3;
        // Room for SAMPLES_KEY, added at `finish` if the record ends inside a frame.
        let reserve = usize::from(h.get(SAMPLES_KEY).is_none());
        let needed = (nparams + reserve).div_ceil(4);
        let nhb = if h.num_header_blocks >= needed { h.num_header_blocks } else { needed };
        let mut entries = vec![
            ("FORMAT".to_string(), format),
            ("NUM_HEADER_BLOCKS".to_string(), nhb.to_string()),
            ("NUM_PARAMS".to_string(), nparams.to_string()),
        ];
        entries.append(&mut h.entries);
        let header = Header { entries, num_header_blocks: nhb };
        debug_assert!(header.blocks_needed() <= nhb);
        let bytes = encode_header(&p, &header)?;
        let f = AtomicFile::create(path).map_err(|e| FileError::io(&p, e))?;
        let mut file = BufWriter::with_capacity(1 << 16, f);
        file.write_all(&bytes).map_err(|e| FileError::io(&p, e))?;
        Ok(Rpc3Writer {
            group: vec![Vec::with_capacity(opts.pts_per_group); nch],
            path: p,
            file,
            header_bytes: bytes.len(),
            header,
            opts,
            scales,
            samples: 0,
        })
    }

    /// Appends one block; `block[c]` are the next samples of channel c (all the same length).
    pub fn write_block(&mut self, block: &[&[f64]]) -> Result<(), FileError> {
        if block.len() != self.group.len() {
            return Err(FileError::rpc3(
                &self.path,
                format!("block has {} channels, file has {}", block.len(), self.group.len()),
            ));
        }
        let n = block[0].len();
        if block.iter().any(|b| b.len() != n) {
            return Err(FileError::rpc3(&self.path, "block channels differ in length"));
        }
        let ppg = self.opts.pts_per_group;
        let mut pos = 0;
        while pos < n {
            let take = (ppg - self.group[0].len()).min(n - pos);
            for (g, b) in self.group.iter_mut().zip(block) {
                g.extend_from_slice(&b[pos..pos + take]);
            }
            pos += take;
            self.samples += take as u64;
            if self.group[0].len() == ppg {
                self.flush_group()?;
            }
        }
        Ok(())
    }

    /// Appends one sample of every channel (`row[c]` for channel c): what a recorder writes at each step.
    pub fn write_row(&mut self, row: &[f64]) -> Result<(), FileError> {
        if row.len() != self.group.len() {
            return Err(FileError::rpc3(
                &self.path,
                format!("row has {} channels, file has {}", row.len(), self.group.len()),
            ));
        }
        for (g, &x) in self.group.iter_mut().zip(row) {
            g.push(x);
        }
        self.samples += 1;
        if self.group[0].len() == self.opts.pts_per_group {
            self.flush_group()?;
        }
        Ok(())
    }

    /// Samples per channel written so far.
    pub fn samples(&self) -> u64 {
        self.samples
    }

    fn flush_group(&mut self) -> Result<(), FileError> {
        let ppg = self.opts.pts_per_group;
        let mut buf = Vec::with_capacity(ppg * self.group.len() * self.opts.data_type.bytes());
        let big = self.opts.endian == Endian::Big;
        for (c, g) in self.group.iter_mut().enumerate() {
            let pad = match self.opts.padding {
                Padding::LastValue => g.last().copied().unwrap_or(0.0),
                Padding::Zero => 0.0,
            };
            g.resize(ppg, pad);
            match self.opts.data_type {
                DataType::Int16 => {
                    let s = self.scales[c];
                    for &x in g.iter() {
                        let q = (x / s).round();
                        if !(-32768.0..=32767.0).contains(&q) {
                            return Err(FileError::rpc3(
                                &self.path,
                                format!(
                                    "channel {}: value {x} exceeds the int16 range at SCALE.CHAN_{} = {s}",
                                    c + 1,
                                    c + 1
                                ),
                            ));
                        }
                        let q = q as i16;
                        buf.extend_from_slice(&if big { q.to_be_bytes() } else { q.to_le_bytes() });
                    }
                }
                DataType::Float32 => {
                    for &x in g.iter() {
                        let f = x as f32;
                        buf.extend_from_slice(&if big { f.to_be_bytes() } else { f.to_le_bytes() });
                    }
                }
            }
            g.clear();
        }
        self.file.write_all(&buf).map_err(|e| FileError::io(&self.path, e))
    }

    /// Pads and writes the last group, then rewrites the header with the final FRAMES.
    pub fn finish(mut self) -> Result<(), FileError> {
        if !self.group[0].is_empty() || self.samples == 0 {
            if self.samples == 0 {
                return Err(FileError::rpc3(&self.path, "no samples written"));
            }
            self.flush_group()?;
        }
        let ppf = self.opts.pts_per_frame as u64;
        let frames = self.samples.div_ceil(ppf);
        // FRAMES counts whole frames (what every RPC III reader understands); the true length of
        // a record that ends inside a frame goes to SAMPLES_KEY.
        if self.header.get("FRAMES").and_then(|s| s.trim().parse::<u64>().ok()) != Some(frames) {
            self.header.set("FRAMES", frames.to_string());
        }
        if self.samples != frames * ppf || self.header.get(SAMPLES_KEY).is_some() {
            self.header.set(SAMPLES_KEY, self.samples.to_string());
            let np = self.header.entries.len();
            self.header.set("NUM_PARAMS", np.to_string());
        }
        let bytes = encode_header(&self.path, &self.header)?;
        if bytes.len() != self.header_bytes {
            return Err(FileError::rpc3(&self.path, "header grew while writing"));
        }
        let p = self.path.clone();
        self.file.flush().map_err(|e| FileError::io(&p, e))?;
        let mut f = self.file.into_inner().map_err(|e| FileError::io(&p, e.into_error()))?;
        f.seek(SeekFrom::Start(0)).map_err(|e| FileError::io(&p, e))?;
        f.write_all(&bytes).map_err(|e| FileError::io(&p, e))?;
        f.commit().map_err(|e| FileError::io(&p, e))
    }
}

/// Writes a whole history. Int16 without given scales uses max|x| / 32752 per channel.
pub fn write(path: &Path, th: &TimeHistory, opts: &WriteOptions) -> Result<(), FileError> {
    write_with_header(path, th, opts, None)
}

/// Writes a whole history, keeping the key order and extra keys of `template`.
pub fn write_with_header(
    path: &Path,
    th: &TimeHistory,
    opts: &WriteOptions,
    template: Option<&Header>,
) -> Result<(), FileError> {
    let mut opts = opts.clone();
    if opts.data_type == DataType::Int16 && opts.scales.is_none() {
        let from_template =
            template.is_some_and(|h| (1..=th.channels.len()).all(|n| h.get(&format!("SCALE.CHAN_{n}")).is_some()));
        if !from_template {
            opts.scales = Some(
                th.data
                    .iter()
                    .map(|d| {
                        let m = d.iter().fold(0.0f64, |m, x| m.max(x.abs()));
                        if m > 0.0 {
                            m / INT_FULL_SCALE as f64
                        } else {
                            1.0
                        }
                    })
                    .collect(),
            );
        }
    }
    let mut w = Rpc3Writer::create(path, &th.channels, th.dt, opts, template)?;
    let block: Vec<&[f64]> = th.data.iter().map(Vec::as_slice).collect();
    w.write_block(&block)?;
    w.finish()
}
