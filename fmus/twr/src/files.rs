//! FRF and iteration-history files (format in docs/twr.md).
//!
//! FRF (`.frf`): line 1 `railrig-frf 1`, line 2 one JSON object (dimensions, estimator, names),
//! then little-endian binary: Ĥ as (re, im) f64 pairs `[line][output][input]`, coherence f64
//! `[line][output]`, cond f64 `[line]`, excited u8 `[line]`, then (header `"std_err": true`) the predicted
//! 1σ error of |Ĥ| f64 `[line][output][input]`. History: one JSON document.
use crate::error::TwrError;
use crate::frf::{Estimator, Frf};
use crate::iterate::{IterSettings, Iteration, PassRecord, Stop};
use crate::C64;
use std::io::{BufRead, BufReader};
use std::path::Path;

const MAGIC: &str = "railrig-frf 1";

#[derive(serde::Serialize, serde::Deserialize)]
struct FrfHeader {
    dt: f64,
    nfft: usize,
    n_in: usize,
    n_out: usize,
    estimator: Estimator,
    averages: usize,
    skipped: usize,
    in_names: Vec<String>,
    out_names: Vec<String>,
    /// Whether the body ends with the predicted errors (files before it was added do not; read as 0).
    #[serde(default)]
    std_err: bool,
}

fn io_err(path: &Path, e: std::io::Error) -> TwrError {
    TwrError::File(signals::FileError::Io { path: path.display().to_string(), source: e })
}
fn fmt_err(path: &Path, msg: impl Into<String>) -> TwrError {
    TwrError::Format { path: path.display().to_string(), msg: msg.into() }
}

/// Writes the FRF file (complete or absent: through a temporary file renamed into place).
pub fn write_frf(path: &Path, frf: &Frf) -> Result<(), TwrError> {
    signals::file::atomic::write_atomic(path, &frf_to_bytes(frf)).map_err(|e| io_err(path, e))
}

/// The `.frf` file's bytes (also the FRF part of the rr_twr FMU state).
pub fn frf_to_bytes(frf: &Frf) -> Vec<u8> {
    let mut w = Vec::new();
    let hdr = FrfHeader {
        dt: frf.dt,
        nfft: frf.nfft,
        n_in: frf.n_in,
        n_out: frf.n_out,
        estimator: frf.estimator,
        averages: frf.averages,
        skipped: frf.skipped,
        in_names: frf.in_names.clone(),
        out_names: frf.out_names.clone(),
        std_err: true,
    };
    // Numbers, strings and an enum: serialising cannot fail (a non-finite dt is refused by the reader).
    let json = serde_json::to_string(&hdr).expect("FRF header JSON");
    let mut bytes = Vec::with_capacity(frf.h.len() * 16 + frf.coherence.len() * 8 + frf.cond.len() * 9);
    for z in &frf.h {
        bytes.extend_from_slice(&z.re.to_le_bytes());
        bytes.extend_from_slice(&z.im.to_le_bytes());
    }
    for v in frf.coherence.iter().chain(&frf.cond) {
        bytes.extend_from_slice(&v.to_le_bytes());
    }
    bytes.extend(frf.excited.iter().map(|&e| e as u8));
    for v in &frf.std_err {
        bytes.extend_from_slice(&v.to_le_bytes());
    }
    w.extend_from_slice(format!("{MAGIC}\n{json}\n").as_bytes());
    w.extend_from_slice(&bytes);
    w
}

pub fn read_frf(path: &Path) -> Result<Frf, TwrError> {
    let f = std::fs::File::open(path).map_err(|e| io_err(path, e))?;
    read_frf_from(BufReader::new(f), path)
}

/// Reads the `.frf` format from bytes; `name` is what errors call the source.
pub fn frf_from_bytes(bytes: &[u8], name: &str) -> Result<Frf, TwrError> {
    read_frf_from(bytes, Path::new(name))
}

fn read_frf_from(mut r: impl BufRead, path: &Path) -> Result<Frf, TwrError> {
    let mut line = String::new();
    r.read_line(&mut line).map_err(|e| io_err(path, e))?;
    if line.trim_end() != MAGIC {
        return Err(fmt_err(path, format!("line 1: expected `{MAGIC}`, not an FRF file")));
    }
    line.clear();
    r.read_line(&mut line).map_err(|e| io_err(path, e))?;
    let h: FrfHeader =
        serde_json::from_str(line.trim_end()).map_err(|e| fmt_err(path, format!("line 2: header JSON: {e}")))?;
    if h.n_in == 0 || h.n_out == 0 || h.nfft < 2 || h.nfft % 2 != 0 || !(h.dt > 0.0 && h.dt.is_finite()) {
        return Err(fmt_err(path, "line 2: need n_in, n_out ≥ 1, even nfft ≥ 2 and dt > 0"));
    }
    if (!h.in_names.is_empty() && h.in_names.len() != h.n_in)
        || (!h.out_names.is_empty() && h.out_names.len() != h.n_out)
    {
        return Err(fmt_err(path, "line 2: channel names do not match n_in / n_out"));
    }
    let nl = h.nfft / 2 + 1;
    let nh = nl.checked_mul(h.n_in * h.n_out).ok_or_else(|| fmt_err(path, "dimensions overflow"))?;
    let want = nh * 16 + nl * h.n_out * 8 + nl * 8 + nl + if h.std_err { nh * 8 } else { 0 };
    let mut body = Vec::new();
    r.read_to_end(&mut body).map_err(|e| io_err(path, e))?;
    if body.len() != want {
        return Err(fmt_err(path, format!("binary body has {} bytes, the header implies {want}", body.len())));
    }
    let f64s =
        |b: &[u8]| -> Vec<f64> { b.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().unwrap())).collect() };
    let hv = f64s(&body[..nh * 16]);
    let hc: Vec<C64> = hv.chunks_exact(2).map(|p| C64::new(p[0], p[1])).collect();
    let o1 = nh * 16;
    let o2 = o1 + nl * h.n_out * 8;
    let o3 = o2 + nl * 8;
    let coherence = f64s(&body[o1..o2]);
    let cond = f64s(&body[o2..o3]);
    let excited: Vec<bool> = body[o3..o3 + nl].iter().map(|&b| b != 0).collect();
    let std_err = if h.std_err { f64s(&body[o3 + nl..]) } else { vec![0.0; nh] };
    if hc.iter().any(|z| !(z.re.is_finite() && z.im.is_finite())) || coherence.iter().any(|c| !c.is_finite()) {
        return Err(fmt_err(path, "FRF or coherence holds NaN or infinite values"));
    }
    if std_err.iter().any(|v| !(v.is_finite() && *v >= 0.0)) {
        return Err(fmt_err(path, "predicted errors must be finite and ≥ 0"));
    }
    Ok(Frf {
        dt: h.dt,
        nfft: h.nfft,
        n_in: h.n_in,
        n_out: h.n_out,
        estimator: h.estimator,
        averages: h.averages,
        skipped: h.skipped,
        h: hc,
        coherence,
        std_err,
        cond,
        excited,
        in_names: h.in_names,
        out_names: h.out_names,
    })
}

/// The iteration history document.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct History {
    pub format: String,
    pub settings: IterSettings,
    pub stop: Option<Stop>,
    pub best_worst_rms_error: Option<f64>,
    pub passes: Vec<PassRecord>,
    pub notes: Vec<String>,
}

impl History {
    pub fn of(it: &Iteration, settings: &IterSettings) -> Self {
        History {
            format: "railrig-twr-history 1".into(),
            settings: settings.clone(),
            stop: it.finished(),
            best_worst_rms_error: it.best_score(),
            passes: it.history.clone(),
            notes: it.notes.clone(),
        }
    }
}

pub fn write_history(path: &Path, h: &History) -> Result<(), TwrError> {
    // serde_json writes non-finite numbers as null; the reader maps null back to ∞ (failed pass).
    let s = serde_json::to_string_pretty(h).map_err(|e| fmt_err(path, e.to_string()))?;
    signals::file::atomic::write_atomic(path, s.as_bytes()).map_err(|e| io_err(path, e))
}

pub fn read_history(path: &Path) -> Result<History, TwrError> {
    let s = std::fs::read_to_string(path).map_err(|e| io_err(path, e))?;
    let mut v: serde_json::Value = serde_json::from_str(&s).map_err(|e| fmt_err(path, format!("JSON: {e}")))?;
    if v.get("format").and_then(|f| f.as_str()) != Some("railrig-twr-history 1") {
        return Err(fmt_err(path, "not a railrig-twr-history 1 document"));
    }
    if let Some(ps) = v.get_mut("passes").and_then(|p| p.as_array_mut()) {
        for p in ps {
            for k in ["worst_rms_error", "score"] {
                if p.get(k).is_some_and(|x| x.is_null()) {
                    p[k] = serde_json::Value::from(f64::MAX);
                }
            }
        }
    }
    let mut h: History = serde_json::from_value(v).map_err(|e| fmt_err(path, format!("JSON: {e}")))?;
    for p in &mut h.passes {
        if p.worst_rms_error == f64::MAX {
            p.worst_rms_error = f64::INFINITY;
        }
        if p.score == f64::MAX {
            p.score = f64::INFINITY;
        }
    }
    Ok(h)
}
