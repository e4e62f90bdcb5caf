//! CSV time histories: a header row `time [s],NAME [UNIT],...` and one row per sample; the time
//! column must be uniformly spaced (within 1 % of the step). Empty cells and `NaN` read as NaN
//! (dropouts, removed by preprocessing). Values are written in Rust's shortest round-trip form, so
//! write → read is exact.
use crate::error::FileError;
use crate::file::atomic::AtomicFile;
use crate::history::{BlockSource, ChannelInfo, TimeHistory};
use std::fs::File;
use std::io::{BufWriter, Read, Seek, SeekFrom, Write};
use std::path::Path;

/// Splits `NAME [UNIT]` into name and unit (unit empty when there are no brackets).
fn split_header(cell: &str) -> ChannelInfo {
    let cell = cell.trim();
    if let (Some(open), true) = (cell.rfind('['), cell.ends_with(']')) {
        ChannelInfo::new(cell[..open].trim(), cell[open + 1..cell.len() - 1].trim())
    } else {
        ChannelInfo::new(cell, "")
    }
}

/// Streaming CSV reader: rows are parsed as they are requested. The header and the first two
/// rows go through the `csv` crate; the data rows after them are read in large blocks and parsed
/// in place (`Plain`), as long as each line is plain: numbers, `NaN` or empty cells, separated by
/// commas, with spaces or tabs around them (blank lines skipped). At the first other line (a
/// quote, a comment, another field count, a cell that is not such a number, any other byte) the
/// `csv` crate takes over from that line on, positioned there, so every file reads to the same
/// values or the same error as through the crate alone.
pub struct CsvReader {
    path: String,
    rdr: csv::Reader<std::io::BufReader<File>>,
    plain: Option<Plain>,
    channels: Vec<ChannelInfo>,
    dt: f64,
    t0: f64,
    row: u64,
    record: csv::StringRecord,
    /// The first two rows, read at open to learn dt, delivered first.
    pending: Vec<Vec<f64>>,
}

impl CsvReader {
    pub fn open(path: &Path) -> Result<Self, FileError> {
        let p = path.display().to_string();
        let f = File::open(path).map_err(|e| FileError::io(&p, e))?;
        let mut rdr = csv::ReaderBuilder::new()
            .has_headers(true)
            .flexible(false)
            .trim(csv::Trim::All)
            .comment(Some(b'#'))
            .from_reader(std::io::BufReader::with_capacity(1 << 16, f));
        let headers = rdr.headers().map_err(|e| csv_err(&p, 1, &e))?.clone();
        if headers.len() < 2 {
            return Err(FileError::Csv {
                path: p,
                line: 1,
                msg: "header needs a time column and at least one channel".into(),
            });
        }
        let time = split_header(&headers[0]);
        if !time.name.eq_ignore_ascii_case("time") || !(time.unit.is_empty() || time.unit == "s") {
            return Err(FileError::Csv {
                path: p,
                line: 1,
                msg: format!("first column must be 'time [s]', found '{}'", &headers[0]),
            });
        }
        let channels: Vec<ChannelInfo> = headers.iter().skip(1).map(split_header).collect();
        for (i, c) in channels.iter().enumerate() {
            if c.name.is_empty() {
                return Err(FileError::Csv { path: p, line: 1, msg: format!("column {} has no name", i + 2) });
            }
            if channels[..i].iter().any(|o| o.name == c.name) {
                return Err(FileError::Csv {
                    path: p,
                    line: 1,
                    msg: format!("channel name '{}' appears twice", c.name),
                });
            }
        }
        let mut r = CsvReader {
            path: p,
            rdr,
            plain: None,
            channels,
            dt: 0.0,
            t0: 0.0,
            row: 0,
            record: csv::StringRecord::new(),
            pending: Vec::new(),
        };
        let mut rows = Vec::new();
        for _ in 0..2 {
            match r.next_row()? {
                Some(v) => rows.push(v),
                None => break,
            }
        }
        if rows.len() < 2 {
            return Err(FileError::Csv {
                path: r.path,
                line: 1 + rows.len() as u64,
                msg: "need at least two rows to know the sample interval".into(),
            });
        }
        r.t0 = rows[0][0];
        r.dt = rows[1][0] - rows[0][0];
        if !(r.dt.is_finite() && r.dt > 0.0) {
            return Err(FileError::Csv { path: r.path, line: 3, msg: format!("time step {} s is not positive", r.dt) });
        }
        r.row = 0;
        for (i, row) in rows.iter().enumerate() {
            r.check_time(row[0], i as u64)?;
        }
        r.pending = rows;
        r.row = 2;
        let pos = r.rdr.position().clone();
        let mut f = File::open(path).map_err(|e| FileError::io(&r.path, e))?;
        f.seek(SeekFrom::Start(pos.byte())).map_err(|e| FileError::io(&r.path, e))?;
        r.plain = Some(Plain::new(f, pos, r.channels.len() + 1));
        Ok(r)
    }

    /// Like `open`, but every row goes through the `csv` crate (the reference the plain-line
    /// reader is tested against).
    #[doc(hidden)]
    pub fn open_crate_only(path: &Path) -> Result<Self, FileError> {
        let mut r = Self::open(path)?;
        r.plain = None;
        Ok(r)
    }

    /// Next row through the plain-line reader into `out` ([time, ch1, ...]), its time checked;
    /// `false` at the end of the file. At a line it does not take, the `csv` crate continues from
    /// there.
    fn next_row_checked(&mut self, out: &mut Vec<f64>) -> Result<bool, FileError> {
        if let Some(pl) = &mut self.plain {
            match pl.next(out).map_err(|e| FileError::io(&self.path, e))? {
                Line::Row(Time::Exact) => {}
                Line::Row(Time::Approx(a, b)) => {
                    // Decide on the approximate time unless it is too close to the limit to tell.
                    let expect = self.t0 + self.row as f64 * self.dt;
                    let (d, tol) = ((out[0] - expect).abs(), 0.01 * self.dt);
                    if !(d <= tol - 1e-13 * (out[0].abs() + expect.abs())) {
                        out[0] = fast_float2::parse(&pl.buf[a..b]).unwrap_or(f64::NAN);
                        self.check_time(out[0], self.row)?;
                    }
                    return Ok(true);
                }
                Line::End => return Ok(false),
                Line::Other(pos) => {
                    self.plain = None;
                    self.rdr.seek_raw(SeekFrom::Start(pos.byte()), pos).map_err(|e| csv_err(&self.path, 0, &e))?;
                    return self.next_row_checked(out);
                }
            }
        } else if !self.read_into(out)? {
            return Ok(false);
        }
        self.check_time(out[0], self.row)?;
        Ok(true)
    }

    /// Start time [s] of the first row.
    pub fn t0(&self) -> f64 {
        self.t0
    }

    #[inline]
    fn check_time(&self, t: f64, row: u64) -> Result<(), FileError> {
        let expect = self.t0 + row as f64 * self.dt;
        if !((t - expect).abs() <= 0.01 * self.dt) {
            return Err(self.time_error(t, row));
        }
        Ok(())
    }

    #[cold]
    fn time_error(&self, t: f64, row: u64) -> FileError {
        let expect = self.t0 + row as f64 * self.dt;
        let back = if t < expect - self.dt { ": time goes backwards" } else { "" };
        FileError::Csv {
            path: self.path.clone(),
            line: row + 2,
            msg: format!(
                "time {t} s breaks uniform sampling (expected {expect} s, step {} s){back} (column 1, 'time')",
                self.dt
            ),
        }
    }

    /// A row with another number of cells than the header has columns: names the columns it lacks or how
    /// many cells it has beyond the last.
    #[cold]
    fn cells_error(&self, line: u64, len: usize) -> FileError {
        let cols = self.channels.len() + 1;
        let msg = if len < cols {
            let missing: Vec<String> = self.channels[len.saturating_sub(1)..]
                .iter()
                .enumerate()
                .map(|(k, c)| format!("{} '{}'", len.max(1) + k + 1, c.name))
                .collect();
            format!(
                "row has {len} cells, the header {cols} columns: no value for column{} {}",
                if missing.len() > 1 { "s" } else { "" },
                missing.join(", ")
            )
        } else {
            format!("row has {len} cells, the header {cols} columns: {} cells past the last column", len - cols)
        };
        FileError::Csv { path: self.path.clone(), line, msg }
    }

    /// ±inf is no measurement (an overflowed `1e999`, a typed `inf`): refused with channel and sample index.
    /// NaN and empty cells stay: they mark dropouts, which preprocessing removes and counting refuses.
    #[inline]
    fn refuse_infinite(&self, row: &[f64], sample: u64) -> Result<(), FileError> {
        if row[1..].iter().all(|v| !v.is_infinite()) {
            return Ok(());
        }
        Err(self.infinite_error(row, sample))
    }

    #[cold]
    fn infinite_error(&self, row: &[f64], sample: u64) -> FileError {
        let c = row[1..].iter().position(|v| v.is_infinite()).unwrap_or(0);
        FileError::Csv {
            path: self.path.clone(),
            line: sample + 2,
            msg: format!(
                "channel '{}': sample {sample} is {}: ±inf is not a measurement (an empty cell or NaN marks a dropout)",
                self.channels[c].name,
                row[c + 1]
            ),
        }
    }

    /// Next row as [time, ch1, ch2, ...], unchecked time.
    fn next_row(&mut self) -> Result<Option<Vec<f64>>, FileError> {
        let mut out = Vec::with_capacity(self.channels.len() + 1);
        if !self.read_into(&mut out)? {
            return Ok(None);
        }
        Ok(Some(out))
    }

    fn read_into(&mut self, out: &mut Vec<f64>) -> Result<bool, FileError> {
        let more = self.rdr.read_record(&mut self.record).map_err(|e| {
            let line = e.position().map_or(0, |p| p.line());
            if let csv::ErrorKind::UnequalLengths { len, .. } = e.kind() {
                return self.cells_error(line, *len as usize);
            }
            csv_err(&self.path, line, &e)
        })?;
        if !more {
            return Ok(false);
        }
        let line = self.record.position().map_or(0, |p| p.line());
        out.clear();
        for (i, cell) in self.record.iter().enumerate() {
            let v = if cell.is_empty() {
                if i == 0 {
                    return Err(FileError::Csv { path: self.path.clone(), line, msg: "empty time cell".into() });
                }
                f64::NAN
            } else {
                cell.parse::<f64>().map_err(|_| FileError::Csv {
                    path: self.path.clone(),
                    line,
                    msg: format!(
                        "column '{}': cannot parse '{cell}' as a number",
                        if i == 0 { "time" } else { &self.channels[i - 1].name }
                    ),
                })?
            };
            out.push(v);
        }
        Ok(true)
    }
}

fn csv_err(path: &str, line: u64, e: &csv::Error) -> FileError {
    FileError::Csv { path: path.to_string(), line, msg: e.to_string() }
}

impl BlockSource for CsvReader {
    fn channels(&self) -> &[ChannelInfo] {
        &self.channels
    }
    fn dt(&self) -> f64 {
        self.dt
    }
    fn len_hint(&self) -> Option<u64> {
        None
    }
    fn read_block(&mut self, out: &mut [Vec<f64>], max: usize) -> Result<usize, FileError> {
        for o in out.iter_mut() {
            o.clear();
        }
        let mut n = 0;
        for (k, row) in std::mem::take(&mut self.pending).into_iter().enumerate() {
            self.refuse_infinite(&row, k as u64)?;
            for (o, v) in out.iter_mut().zip(&row[1..]) {
                o.push(*v);
            }
            n += 1;
        }
        let mut row = Vec::with_capacity(self.channels.len() + 1);
        while n < max {
            if !self.next_row_checked(&mut row)? {
                break;
            }
            self.refuse_infinite(&row, self.row)?;
            self.row += 1;
            for (o, v) in out.iter_mut().zip(&row[1..]) {
                o.push(*v);
            }
            n += 1;
        }
        Ok(n)
    }
}

/// What the plain-line reader found next.
enum Line {
    /// A row, parsed.
    Row(Time),
    End,
    /// A line it does not take, starting at this position (for the `csv` crate).
    Other(csv::Position),
}

/// The plain-line reader: the file in 4 MiB blocks, one line at a time parsed in place.
struct Plain {
    file: File,
    buf: Vec<u8>,
    /// Unread bytes are buf[start..end]; buf[start] is at file byte `byte`, on line `line`.
    start: usize,
    end: usize,
    eof: bool,
    byte: u64,
    line: u64,
    /// Where the `csv` crate would report the next record: just past the previous record's
    /// terminator — its `\r` for CRLF, its `\n` otherwise; skipped blank lines do not move it.
    /// Kept as numbers and made a `csv::Position` only when the crate takes over.
    next_byte: u64,
    next_line: u64,
    next_record: u64,
    fields: usize,
}

impl Plain {
    fn new(file: File, pos: csv::Position, fields: usize) -> Self {
        Plain {
            file,
            buf: vec![0; 1 << 22],
            start: 0,
            end: 0,
            eof: false,
            byte: pos.byte(),
            line: pos.line(),
            next_byte: pos.byte(),
            next_line: pos.line(),
            next_record: pos.record(),
            fields,
        }
    }

    /// The next line (without its `\n`), reading more of the file as needed; None at the end.
    fn line(&mut self) -> std::io::Result<Option<(usize, usize)>> {
        loop {
            if let Some(k) = memchr::memchr(b'\n', &self.buf[self.start..self.end]) {
                return Ok(Some((self.start, self.start + k)));
            }
            if self.eof {
                return Ok((self.start < self.end).then_some((self.start, self.end)));
            }
            self.buf.copy_within(self.start..self.end, 0);
            self.end -= self.start;
            self.start = 0;
            if self.end == self.buf.len() {
                let n = self.buf.len();
                self.buf.resize(2 * n, 0);
            }
            let got = self.file.read(&mut self.buf[self.end..])?;
            self.eof = got == 0;
            self.end += got;
        }
    }

    fn next(&mut self, out: &mut Vec<f64>) -> std::io::Result<Line> {
        // Most lines: parsed straight from the buffer, and taken when the cells end at the
        // line's `\n` (`\r\n`) — no search for the line's end first.
        out.clear();
        let unread = &self.buf[self.start..self.end];
        if let Some((time, stop)) = parse_cells(unread, self.fields, out) {
            let raw = match unread.get(stop..stop + 2) {
                Some([b'\n', _]) => Some(stop),
                Some([b'\r', b'\n']) => Some(stop + 1),
                _ => None,
            };
            if let Some(raw) = raw {
                return Ok(Line::Row(self.take_row(time, raw, true)));
            }
        }
        // Otherwise line by line: blank lines, the last line, and lines the crate must read.
        loop {
            let Some((a, b)) = self.line()? else { return Ok(Line::End) };
            let raw = b - a;
            let newline = b < self.end;
            if raw == 0 {
                // A blank line (or the LF of a CRLF the crate stopped at): skipped.
                self.start += 1;
                self.byte += 1;
                self.line += 1;
                continue;
            }
            out.clear();
            let line = &self.buf[a..b];
            let cells = line.strip_suffix(b"\r").unwrap_or(line);
            return Ok(match parse_cells(cells, self.fields, out) {
                Some((time, stop)) if stop == cells.len() => Line::Row(self.take_row(time, raw, newline)),
                _ => {
                    let mut pos = csv::Position::new();
                    pos.set_byte(self.next_byte).set_line(self.next_line).set_record(self.next_record);
                    Line::Other(pos)
                }
            });
        }
    }

    /// Moves past a row of `raw` bytes starting at `start` (its `\r` included, its `\n` not),
    /// followed by `\n` when `newline`; the time cell's bytes are made absolute in `buf`.
    fn take_row(&mut self, time: Time, raw: usize, newline: bool) -> Time {
        let crlf = self.buf[self.start + raw - 1] == b'\r';
        if newline && !crlf {
            (self.next_byte, self.next_line) = (self.byte + raw as u64 + 1, self.line + 1);
        } else {
            (self.next_byte, self.next_line) = (self.byte + raw as u64, self.line);
        }
        self.next_record += 1;
        let time = match time {
            Time::Approx(x, y) => Time::Approx(self.start + x, self.start + y),
            Time::Exact => Time::Exact,
        };
        let used = raw + usize::from(newline);
        self.start += used;
        self.byte += used as u64;
        self.line += u64::from(newline);
        time
    }
}

#[inline]
fn skip_blanks(s: &[u8], mut p: usize) -> usize {
    while p < s.len() && (s[p] == b' ' || s[p] == b'\t') {
        p += 1;
    }
    p
}

/// Up to 8 bytes of `s` from `p` as a little-endian word (the first byte lowest), zero bytes
/// past the end of `s`.
#[inline(always)]
fn word_at(s: &[u8], p: usize) -> u64 {
    match s.get(p..p + 8) {
        Some(b) => u64::from_le_bytes(b.try_into().expect("8 bytes")),
        None => {
            let mut b = [0u8; 8];
            let rest = s.get(p..).unwrap_or(&[]);
            b[..rest.len()].copy_from_slice(rest);
            u64::from_le_bytes(b)
        }
    }
}

/// How many of a word's bytes, from the first, are ASCII digits (0..=8), and the word with
/// `'0'` cleared from every byte (which leaves the digit's value in a digit's byte).
#[inline(always)]
fn leading_digits(w: u64) -> (usize, u64) {
    let x = w ^ 0x3030_3030_3030_3030;
    // A byte of x above 9 gets its top bit set by the addition (or had it set); a carry out of
    // a byte only disturbs the bytes after it, so the first such byte is found exactly.
    let not_digit = (x.wrapping_add(0x7676_7676_7676_7676) | x) & 0x8080_8080_8080_8080;
    ((not_digit.trailing_zeros() / 8) as usize, x)
}

/// The number written by the first `n` (≤ 8) digit values of a word (from `leading_digits`):
/// moved to the top of the word with zeros (leading zeros) below, then summed in pairs, quads
/// and halves (three multiplications instead of eight).
#[inline(always)]
fn digits_value(x: u64, n: usize) -> u64 {
    let v = x.checked_shl(64 - 8 * n as u32).unwrap_or(0);
    let v = v.wrapping_mul(10).wrapping_add(v >> 8);
    let pairs_hi = (v & 0x0000_00FF_0000_00FF).wrapping_mul(100 + (1_000_000 << 32));
    let pairs_lo = ((v >> 16) & 0x0000_00FF_0000_00FF).wrapping_mul(1 + (10_000 << 32));
    (pairs_hi.wrapping_add(pairs_lo) >> 32) as u32 as u64
}

const POW10: [u64; 19] = {
    let mut t = [1u64; 19];
    let mut i = 1;
    while i < t.len() {
        t[i] = t[i - 1] * 10;
        i += 1;
    }
    t
};

/// The time cell as `[+-]digits[.digits]` (at most 7 digits before the point and 18 in all),
/// read as m · 10^−k: within 2 ulp of the correctly rounded value. Returns the value and the
/// bytes used; None for any other spelling. The digits are taken eight at a time (a loop over
/// them mispredicts its end on nearly every row, the cell's length changing with the time).
#[inline]
fn time_cell(s: &[u8]) -> Option<(f64, usize)> {
    const INV10: [f64; 19] = [
        1e0, 1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12, 1e-13, 1e-14, 1e-15, 1e-16,
        1e-17, 1e-18,
    ];
    let sign = usize::from(matches!(s.first(), Some(b'-' | b'+')));
    let (int_digits, x) = leading_digits(word_at(s, sign));
    if int_digits == 8 {
        return None;
    }
    let mut m = digits_value(x, int_digits);
    let mut p = sign + int_digits;
    let mut frac = 0;
    if s.get(p) == Some(&b'.') {
        p += 1;
        // Both words of the fraction are read at once; the second counts when the first is
        // all digits.
        let (n1, x1) = leading_digits(word_at(s, p));
        let (n2, x2) = leading_digits(word_at(s, p + 8));
        let n2 = if n1 == 8 { n2 } else { 0 };
        frac = n1 + n2;
        let f = digits_value(x1, n1).wrapping_mul(POW10[n2]) + digits_value(x2, n2);
        m = m.wrapping_mul(POW10[frac]).wrapping_add(f);
        p += frac;
    }
    let digits = int_digits + frac;
    if digits == 0 || digits > 18 || matches!(s.get(p), Some(b'e' | b'E' | b'.' | b'0'..=b'9')) {
        return None;
    }
    // m < 10^18 < 2^63: the signed conversion is one instruction, the unsigned one several.
    let v = m as i64 as f64 * INV10[frac];
    Some((if s[0] == b'-' { -v } else { v }, p))
}

/// How a plain line's time cell was read.
enum Time {
    Exact,
    /// Within 2 ulp; the cell is `buf[a..b]`.
    Approx(usize, usize),
}

/// Parses the `fields` cells of a plain line at the start of `s` into `out` (the time first):
/// how the time cell was read and where the cells end (blanks after the last one included).
/// None (with `out` in any state) when the cells are not plain. The time cell may not be empty.
fn parse_cells(s: &[u8], fields: usize, out: &mut Vec<f64>) -> Option<(Time, usize)> {
    let mut p = skip_blanks(s, 0);
    let time = match time_cell(&s[p..]) {
        Some((t, used)) => {
            out.push(t);
            let cell = (p, p + used);
            p = skip_blanks(s, p + used);
            Time::Approx(cell.0, cell.1)
        }
        None => Time::Exact,
    };
    let first = if out.is_empty() { 0 } else { 1 };
    if first == 1 && fields > 1 {
        if s.get(p) != Some(&b',') {
            return None;
        }
        p += 1;
    }
    for k in first..fields {
        p = skip_blanks(s, p);
        match s.get(p) {
            None | Some(b',') => {
                if k == 0 {
                    return None;
                }
                out.push(f64::NAN);
            }
            Some(b'0'..=b'9' | b'-' | b'+' | b'.') => match fast_float2::parse_partial::<f64, _>(&s[p..]) {
                Ok((v, used)) => {
                    out.push(v);
                    p = skip_blanks(s, p + used);
                }
                Err(_) => return None,
            },
            Some(b'N') if s[p..].starts_with(b"NaN") => {
                out.push(f64::NAN);
                p = skip_blanks(s, p + 3);
            }
            Some(_) => return None,
        }
        if k + 1 < fields {
            if s.get(p) != Some(&b',') {
                return None;
            }
            p += 1;
        }
    }
    Some((time, p))
}

/// Streaming CSV writer.
/// Streaming CSV writer. The file appears under its name at [`CsvWriter::finish`] (written next to it
/// until then: [`crate::file::atomic`]).
pub struct CsvWriter {
    path: String,
    w: BufWriter<AtomicFile>,
    dt: f64,
    row: u64,
    line: String,
}

impl CsvWriter {
    pub fn create(path: &Path, channels: &[ChannelInfo], dt: f64) -> Result<Self, FileError> {
        let p = path.display().to_string();
        let f = AtomicFile::create(path).map_err(|e| FileError::io(&p, e))?;
        let mut w = BufWriter::with_capacity(1 << 16, f);
        let mut head = String::from("time [s]");
        for c in channels {
            if c.name.contains([',', '"', '\n', '[']) || c.unit.contains([',', '"', '\n', ']']) {
                return Err(FileError::invalid(
                    &p,
                    format!("channel '{}' [{}]: name or unit holds a CSV special character", c.name, c.unit),
                ));
            }
            head.push(',');
            head.push_str(&c.name);
            head.push_str(" [");
            head.push_str(&c.unit);
            head.push(']');
        }
        head.push('\n');
        w.write_all(head.as_bytes()).map_err(|e| FileError::io(&p, e))?;
        Ok(CsvWriter { path: p, w, dt, row: 0, line: String::new() })
    }

    pub fn write_block(&mut self, block: &[&[f64]]) -> Result<(), FileError> {
        use std::fmt::Write as _;
        let n = block.first().map_or(0, |b| b.len());
        for i in 0..n {
            self.line.clear();
            let _ = write!(self.line, "{}", self.row as f64 * self.dt);
            for b in block {
                let _ = write!(self.line, ",{}", b[i]);
            }
            self.line.push('\n');
            self.w.write_all(self.line.as_bytes()).map_err(|e| FileError::io(&self.path, e))?;
            self.row += 1;
        }
        Ok(())
    }

    pub fn finish(self) -> Result<(), FileError> {
        let f = self.w.into_inner().map_err(|e| FileError::io(&self.path, e.into_error()))?;
        f.commit().map_err(|e| FileError::io(&self.path, e))
    }
}

pub fn write(path: &Path, th: &TimeHistory) -> Result<(), FileError> {
    let mut w = CsvWriter::create(path, &th.channels, th.dt)?;
    let block: Vec<&[f64]> = th.data.iter().map(Vec::as_slice).collect();
    w.write_block(&block)?;
    w.finish()
}

pub fn read(path: &Path) -> Result<TimeHistory, FileError> {
    let mut r = CsvReader::open(path)?;
    crate::history::read_all(&mut r)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn digit_words_read_like_the_digits_one_by_one() {
        // Every prefix length, with a non-digit (or the end of the slice) after it.
        for text in
            ["", "7", "12.5", "0000", "98765432", "123456789", "4\n", "99-1", "3/5", "5:", "\u{b0}1", "1\u{ff}2"]
        {
            let s = text.as_bytes();
            for from in 0..=s.len() {
                let (n, x) = leading_digits(word_at(s, from));
                let want = s[from..].iter().take(8).take_while(|b| b.is_ascii_digit()).count();
                assert_eq!(n, want, "{text:?} from {from}");
                let value = s[from..from + n].iter().fold(0u64, |v, &d| 10 * v + u64::from(d - b'0'));
                assert_eq!(digits_value(x, n), value, "{text:?} from {from}");
            }
        }
    }

    #[test]
    fn time_cells_are_within_two_ulp_and_end_where_the_number_does() {
        let ulps = |a: f64, b: f64| (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs();
        let mut st = 3u64;
        let mut cells: Vec<String> = [
            "0",
            "-0",
            "+1",
            ".5",
            "1.",
            "-.25",
            "2.0020000000000002",
            "0.30000000000000004",
            "1234567.89",
            "19999.998",
            "9999999",
            "0.000000000000000001",
            "123456789012345678",
        ]
        .map(String::from)
        .to_vec();
        for _ in 0..100_000 {
            st = st.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            let int = (st >> 40) % 10u64.pow((st % 8) as u32);
            let frac_digits = ((st >> 8) % 17) as usize;
            let frac: String = (0..frac_digits).map(|k| char::from(b'0' + ((st >> (k % 20 * 3)) % 10) as u8)).collect();
            cells.push(if frac_digits == 0 { format!("{int}") } else { format!("{int}.{frac}") });
        }
        for cell in &cells {
            for tail in ["", ",1", "\n", " ", "\r\n"] {
                let text = format!("{cell}{tail}");
                let digits = cell.bytes().filter(u8::is_ascii_digit).count();
                let int_digits = cell.trim_start_matches(['-', '+']).split('.').next().unwrap().len();
                let frac_digits = cell.split('.').nth(1).map_or(0, str::len);
                match time_cell(text.as_bytes()) {
                    Some((v, used)) => {
                        assert_eq!(used, cell.len(), "{text:?}");
                        let exact: f64 = cell.parse().unwrap();
                        assert!(ulps(v, exact) <= 2, "{text:?}: {v} vs {exact}");
                    }
                    // Left to the exact parse: more than 18 digits, 8 before the point or 16 after it.
                    None => assert!(digits > 18 || int_digits >= 8 || frac_digits > 16, "{text:?} refused"),
                }
            }
        }
        for refused in ["", "-", "+.", ".", "1e5", "1.5E3", "1.2.3", "12345678", "NaN", "1234567.123456789012"] {
            assert!(time_cell(refused.as_bytes()).is_none(), "{refused:?}");
        }
    }
}
