//! The FMU's `resources/` directory: the resource URI a host passes to fmi2Instantiate, turned into a path, and
//! read-only file access for models. Models never write there and the layer never changes the working directory.
use std::ffi::OsString;
use std::os::unix::ffi::OsStringExt;
use std::path::{Path, PathBuf};

/// Where a model finds its data files. `None` when the host passed no resource location.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Resources {
    dir: Option<PathBuf>,
}

impl Resources {
    pub fn none() -> Resources {
        Resources { dir: None }
    }
    pub fn at(dir: impl Into<PathBuf>) -> Resources {
        Resources { dir: Some(dir.into()) }
    }
    /// From an FMI 2.0 resource location URI (see [`uri_to_path`]).
    pub fn from_uri(uri: &str) -> Result<Resources, String> {
        uri_to_path(uri).map(Resources::at)
    }
    pub fn dir(&self) -> Option<&Path> {
        self.dir.as_deref()
    }
    /// Path of a file in the resources directory; `rel` must be relative and stay inside it.
    pub fn path(&self, rel: &str) -> Result<PathBuf, String> {
        let dir = self.dir.as_ref().ok_or_else(|| format!("no resource location given, cannot open '{rel}'"))?;
        let p = Path::new(rel);
        if p.is_absolute() || p.components().any(|c| matches!(c, std::path::Component::ParentDir)) {
            return Err(format!("resource path '{rel}' must be relative and inside resources/"));
        }
        Ok(dir.join(p))
    }
    pub fn read(&self, rel: &str) -> Result<Vec<u8>, String> {
        let p = self.path(rel)?;
        std::fs::read(&p).map_err(|e| format!("cannot read resource {}: {e}", p.display()))
    }
    pub fn read_to_string(&self, rel: &str) -> Result<String, String> {
        let p = self.path(rel)?;
        std::fs::read_to_string(&p).map_err(|e| format!("cannot read resource {}: {e}", p.display()))
    }
}

/// Resource location URI → directory path. Accepts `file:///abs`, `file:/abs` and `file://localhost/abs`, with
/// percent-decoding (`%20` etc.); a trailing slash is optional. Other hosts and schemes are refused.
pub fn uri_to_path(uri: &str) -> Result<PathBuf, String> {
    let rest = uri.strip_prefix("file:").ok_or_else(|| format!("resource location '{uri}' is not a file: URI"))?;
    let path = if let Some(after) = rest.strip_prefix("//") {
        // authority form: file://<host>/path, host empty or localhost
        let slash = after.find('/').ok_or_else(|| format!("resource location '{uri}' has no path"))?;
        let host = &after[..slash];
        if !(host.is_empty() || host.eq_ignore_ascii_case("localhost")) {
            return Err(format!("resource location '{uri}' names host '{host}': only local files are supported"));
        }
        &after[slash..]
    } else if rest.starts_with('/') {
        rest
    } else {
        return Err(format!("resource location '{uri}' is not an absolute file URI"));
    };
    let bytes = percent_decode(path).map_err(|e| format!("resource location '{uri}': {e}"))?;
    Ok(PathBuf::from(OsString::from_vec(bytes)))
}

fn percent_decode(s: &str) -> Result<Vec<u8>, String> {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' {
            let hex = |c: u8| (c as char).to_digit(16);
            match (b.get(i + 1).and_then(|&c| hex(c)), b.get(i + 2).and_then(|&c| hex(c))) {
                (Some(h), Some(l)) => out.push((h * 16 + l) as u8),
                _ => return Err(format!("bad percent escape at byte {i}")),
            }
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn the_three_spellings_and_percent_decoding() {
        for u in ["file:///tmp/a%20b/resources", "file:/tmp/a%20b/resources", "file://localhost/tmp/a%20b/resources"] {
            assert_eq!(uri_to_path(u).unwrap(), PathBuf::from("/tmp/a b/resources"), "{u}");
        }
        assert_eq!(uri_to_path("file:///x/r/").unwrap(), PathBuf::from("/x/r/"));
        assert_eq!(uri_to_path("file:///%C3%A9").unwrap(), PathBuf::from("/é"));
    }
    #[test]
    fn refusals() {
        assert!(uri_to_path("http://x/y").is_err());
        assert!(uri_to_path("file://server/share").is_err());
        assert!(uri_to_path("file:relative").is_err());
        assert!(uri_to_path("file:///bad%2").is_err());
        assert!(uri_to_path("/plain/path").is_err());
        let r = Resources::at("/r");
        assert!(r.path("../etc/passwd").is_err());
        assert!(r.path("/etc/passwd").is_err());
        assert_eq!(r.path("a/b.txt").unwrap(), PathBuf::from("/r/a/b.txt"));
        assert!(Resources::none().read("x").is_err());
    }
}
