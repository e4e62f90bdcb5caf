//! Deterministic zip archives: entries sorted by name, forward slashes, fixed timestamp (1980-01-01 00:00, the
//! zip epoch), fixed permissions, deflate. Identical inputs give byte-identical files.
use anyhow::{bail, Context, Result};
use std::io::Write;
use std::path::Path;

/// Every regular file under `dir`, as (relative path with `/`, bytes), sorted.
pub fn read_tree(dir: &Path) -> Result<Vec<(String, Vec<u8>)>> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).with_context(|| format!("listing {}", d.display()))? {
            let p = e?.path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let rel = p.strip_prefix(dir).expect("under dir");
                let parts: Vec<String> =
                    rel.components().map(|c| c.as_os_str().to_string_lossy().into_owned()).collect();
                let bytes = std::fs::read(&p).with_context(|| format!("reading {}", p.display()))?;
                out.push((parts.join("/"), bytes));
            }
        }
    }
    out.sort_by(|a, b| a.0.cmp(&b.0));
    Ok(out)
}

/// Writes the archive atomically (temporary file, then rename); returns the entry names in archive order.
pub fn write_zip(path: &Path, mut entries: Vec<(String, Vec<u8>, bool)>) -> Result<Vec<String>> {
    entries.sort_by(|a, b| a.0.cmp(&b.0));
    for w in entries.windows(2) {
        if w[0].0 == w[1].0 {
            bail!("duplicate archive entry {}", w[0].0);
        }
    }
    // Unique per call, not only per process: two threads packaging the same FMU (parallel tests) must not share
    // one temporary file; the final rename is atomic, so the last writer wins with a complete archive.
    static SEQ: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let seq = SEQ.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let tmp = path.with_extension(format!("fmu.tmp{}-{seq}", std::process::id()));
    let file = std::fs::File::create(&tmp).with_context(|| format!("creating {}", tmp.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    let mut names = Vec::new();
    for (name, bytes, exec) in entries {
        if name.contains('\\') {
            bail!("archive entry {name} contains a backslash");
        }
        let opts = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated)
            .last_modified_time(zip::DateTime::default())
            .unix_permissions(if exec { 0o755 } else { 0o644 });
        zip.start_file(name.as_str(), opts).with_context(|| format!("adding {name}"))?;
        zip.write_all(&bytes)?;
        names.push(name);
    }
    zip.finish().context("finishing the archive")?;
    std::fs::rename(&tmp, path).with_context(|| format!("moving {} to {}", tmp.display(), path.display()))?;
    Ok(names)
}
