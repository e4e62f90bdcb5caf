//! The case file (TOML): one schema for every command (docs/case.md). Each command's tables are
//! optional; a top-level table this schema does not know is refused by name, with the known
//! ones, so a typo (`[compres]`) is not silently ignored by every reader.
//!
//! | table | read by | type |
//! |---|---|---|
//! | `[compress]` | compress | [`CompressCase`] |
//! | `[defaults]`, `[channels.NAME]` | compress, damage | [`ChannelCase`] |
//! | `[preprocess]` | compress | `signals::preprocess::Steps` |
//! | `[noise]`, `[limits]` | noise, identify, iterate | `crate::twr::case::tables::NoiseCase`, `crate::twr::case::tables::LimitsCase` |
//! | `[rig]` | rig | `crate::rig::RigCase` |
//! | `[fatigue]` | fatigue | `crate::fatigue::case::FatigueCase` |
//! | `[pipeline]` | pipeline (read by it, docs/pipeline.md) | `crate::pipeline::case::PipelineCase` |
use crate::twr::case::tables::{LimitsCase, NoiseCase};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;

/// The top-level tables, in the order docs/case.md lists them.
pub(crate) const TABLES: [&str; 10] =
    ["compress", "defaults", "channels", "preprocess", "noise", "limits", "rig", "fatigue", "line", "pipeline"];

/// Splice and playback settings of `railrig compress`.
#[derive(Debug, Default, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CompressCase {
    pub guard_s: Option<f64>,
    pub taper_s: Option<f64>,
    pub search_s: Option<f64>,
    pub reach_s: Option<f64>,
    pub repeats: Option<f64>,
    pub speed: Option<f64>,
    #[serde(default)]
    pub sweep: Vec<f64>,
}

/// One channel's curve and gate (`[channels.NAME]`), or the defaults (`[defaults]`); resolved
/// against a record by `signals::case`.
pub(crate) use signals::case::ChannelCase;

/// A whole case file; every table optional.
#[derive(Debug, Default, Clone)]
pub struct CaseFile {
    pub compress: Option<CompressCase>,
    pub defaults: Option<ChannelCase>,
    pub channels: BTreeMap<String, ChannelCase>,
    pub preprocess: Option<signals::preprocess::Steps>,
    pub(crate) noise: Option<NoiseCase>,
    pub limits: Option<LimitsCase>,
    pub rig: Option<crate::rig::RigCase>,
    pub fatigue: Option<crate::fatigue::case::FatigueCase>,
}

/// Edit distance (for "did you mean").
fn distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let cur = row[j + 1];
            row[j + 1] = (prev + usize::from(ca != *cb)).min(row[j] + 1).min(cur + 1);
            prev = cur;
        }
    }
    row[b.len()]
}

fn table<T: serde::de::DeserializeOwned>(v: &toml::Table, k: &str) -> Result<Option<T>, String> {
    match v.get(k) {
        None => Ok(None),
        Some(t @ toml::Value::Table(_)) => serde_path_to_error::deserialize(t.clone()).map(Some).map_err(
            |e: serde_path_to_error::Error<toml::de::Error>| match e.path().to_string() {
                // "." is the table itself (an unknown or missing key: the message names it)
                p if p == "." => format!("[{k}]: {}", e.inner().message()),
                p => format!("[{k}] {p}: {}", e.inner().message()),
            },
        ),
        Some(_) => Err(format!("`{k}` must be a table ([{k}])")),
    }
}

impl CaseFile {
    pub(crate) fn parse(text: &str) -> Result<CaseFile, String> {
        let v: toml::Table = toml::from_str(text).map_err(|e| e.to_string())?;
        let unknown: Vec<String> = v
            .keys()
            .filter(|k| !TABLES.contains(&k.as_str()))
            .map(|k| match TABLES.iter().min_by_key(|t| distance(k, t)) {
                Some(t) if distance(k, t) <= 2 => format!("[{k}] (did you mean [{t}]?)"),
                _ => format!("[{k}]"),
            })
            .collect();
        if !unknown.is_empty() {
            return Err(format!(
                "unknown table{} {}; a case file has only {}",
                if unknown.len() > 1 { "s" } else { "" },
                unknown.join(", "),
                TABLES
                    .iter()
                    .map(|t| if *t == "channels" { "[channels.NAME]".to_string() } else { format!("[{t}]") })
                    .collect::<Vec<_>>()
                    .join(", ")
            ));
        }
        let channels = match v.get("channels") {
            None => BTreeMap::new(),
            Some(toml::Value::Table(t)) => t
                .iter()
                .map(|(name, c)| match c {
                    toml::Value::Table(_) => c
                        .clone()
                        .try_into()
                        .map(|x| (name.clone(), x))
                        .map_err(|e: toml::de::Error| format!("[channels.{name}]: {}", e.message())),
                    _ => Err(format!("`channels.{name}` must be a table ([channels.{name}])")),
                })
                .collect::<Result<_, String>>()?,
            Some(_) => return Err("`channels` must hold one table per channel ([channels.NAME])".into()),
        };
        Ok(CaseFile {
            compress: table(&v, "compress")?,
            defaults: table(&v, "defaults")?,
            channels,
            preprocess: table(&v, "preprocess")?,
            noise: table(&v, "noise")?,
            limits: table(&v, "limits")?,
            rig: table(&v, "rig")?,
            fatigue: table(&v, "fatigue")?,
        })
    }

    /// Reads and parses; errors name the file.
    pub fn read(path: &Path) -> Result<CaseFile, String> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("case file {}: {e}", path.display()))?;
        Self::parse(&text).map_err(|e| format!("case file {}: {e}", path.display()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_table_together() {
        let c = CaseFile::parse(
            "[compress]\nguard_s = 0.05\n[defaults]\nsn = \"en1993:71\"\n[channels.SZ121]\ngate = \"range:3\"\n\
             [preprocess]\nband = [0.5, 40.0, 1.0]\n[preprocess.invalid]\nspike_k = 12.0\n[noise]\nrms_m = 0.001\n[limits]\ndisp_m = 0.05\n",
        )
        .unwrap();
        assert_eq!(c.compress.unwrap().guard_s, Some(0.05));
        assert_eq!(c.channels["SZ121"].gate.as_deref(), Some("range:3"));
        let p = c.preprocess.unwrap();
        assert_eq!(p.band, Some((0.5, 40.0, 1.0)));
        assert_eq!(p.invalid.unwrap().spike_k, 12.0);
        assert!(c.noise.is_some() && c.limits.is_some());
        assert!(CaseFile::parse("").unwrap().compress.is_none());
    }

    #[test]
    fn unknown_tables_are_named() {
        let e = CaseFile::parse("[compres]\nguard_s = 1\n[nosie]\n[zzz]\n").unwrap_err();
        assert!(
            e.contains("[compres] (did you mean [compress]?)")
                && e.contains("[nosie] (did you mean [noise]?)")
                && e.contains("[zzz]"),
            "{e}"
        );
        assert!(e.contains("[preprocess]") && e.contains("[limits]") && e.contains("[channels.NAME]"), "{e}");
        let e = CaseFile::parse("[compress]\ngard_s = 1\n").unwrap_err();
        assert!(e.contains("[compress]") && e.contains("gard_s"), "{e}");
        // a wrongly typed value names its key (and the path below the table)
        let e = CaseFile::parse("[noise]\nduration_s = \"x\"\n").unwrap_err();
        assert!(e.contains("[noise] duration_s: invalid type"), "{e}");
        let e = CaseFile::parse("[compress]\nguard_s = true\n").unwrap_err();
        assert!(e.contains("[compress] guard_s:"), "{e}");
        let e = CaseFile::parse("compress = 3\n").unwrap_err();
        assert!(e.contains("must be a table"), "{e}");
        let e = CaseFile::parse("[channels]\nSZ121 = 3\n").unwrap_err();
        assert!(e.contains("channels.SZ121"), "{e}");
    }
}
