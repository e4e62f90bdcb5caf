//! Packaged test FMUs with an edited modelDescription.xml (import strictness tests, library and CLI).
use super::test_fmus;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

/// Copies `fmu` to `out` with its modelDescription.xml passed through `edit`.
pub fn patched(fmu: &Path, out: &Path, edit: impl Fn(&str) -> String) {
    let mut z = zip::ZipArchive::new(std::fs::File::open(fmu).unwrap()).unwrap();
    let mut w = zip::ZipWriter::new(std::fs::File::create(out).unwrap());
    let o = zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    for i in 0..z.len() {
        let mut e = z.by_index(i).unwrap();
        let mut b = Vec::new();
        e.read_to_end(&mut b).unwrap();
        let name = e.name().to_string();
        if name == "modelDescription.xml" {
            let text = String::from_utf8(b).unwrap();
            let new = edit(&text);
            assert_ne!(new, text, "the patch did not apply");
            b = new.into_bytes();
        }
        w.start_file(name.as_str(), o).unwrap();
        w.write_all(&b).unwrap();
    }
    w.finish().unwrap();
}

pub const K_ELEMENT: &str = r#"causality="parameter" variability="fixed">
      <Real start="1.0"/>"#;

/// rr_gain with `k` declared `max="0.25"` while its start is 1.0: breaks the `bounds` rule only.
pub fn out_of_bounds_gain(dir: &Path) -> PathBuf {
    let p = dir.join("rr_gain_bounds.fmu");
    patched(&test_fmus().gain, &p, |x| {
        x.replacen(K_ELEMENT, &K_ELEMENT.replace(r#"start="1.0""#, r#"start="1.0" max="0.25""#), 1)
    });
    p
}
