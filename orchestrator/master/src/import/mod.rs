//! FMU import: safe unzip, modelDescription through `modeldesc` (read + the standard's rules), the linux64
//! binary through libloading, and in-process instances (`instance::Fmi2Slave`).
//!
//! Call order: [`Fmu::open`] → [`Fmu::instantiate`] (any number of times) → use the slaves; the `Fmu` (its
//! extraction folder and library) lives as long as its last instance, through an `Arc`.
pub(crate) mod ffi;
pub(crate) mod instance;
pub mod rules;
pub mod unzip;

use modeldesc::{ModelDescription, ScalarVariable};
use std::path::{Path, PathBuf};
use std::sync::Arc;

pub(crate) use instance::Fmi2Slave;
pub use unzip::{ExtractDir, Limits, UnzipError};

/// The platform folder this build loads binaries from.
pub(crate) const PLATFORM: &str = "linux64";

#[derive(Debug, thiserror::Error)]
pub enum ImportError {
    #[error(transparent)]
    Unzip(#[from] UnzipError),
    #[error("{fmu}: cannot create an extraction folder: {source}")]
    TempDir { fmu: PathBuf, source: std::io::Error },
    #[error("{fmu}: no modelDescription.xml at the archive root")]
    NoModelDescription { fmu: PathBuf },
    #[error("{fmu}: {source}")]
    ModelDescription { fmu: PathBuf, source: modeldesc::ReadError },
    #[error("{fmu}: modelDescription.xml breaks the FMI 2.0 rules{}:\n    {}", if *.strict { " (--strict: minor rules count too)" } else { "" }, .violations.join("\n    "))]
    Rules { fmu: PathBuf, violations: Vec<String>, strict: bool },
    #[error("{fmu}: not a co-simulation FMU (no <CoSimulation> element)")]
    NotCoSimulation { fmu: PathBuf },
    #[error("{fmu}: no binary for this platform: binaries/{PLATFORM}/{identifier}.so is missing ({})", platforms_text(.found))]
    NoBinary { fmu: PathBuf, identifier: String, found: Vec<String> },
    #[error("{fmu}: cannot load binaries/{PLATFORM}/{identifier}.so (wrong platform or a broken binary?): {message}")]
    Load { fmu: PathBuf, identifier: String, message: String },
    #[error("{fmu}: binaries/{PLATFORM}/{identifier}.so lacks the FMI 2.0 function {symbol}")]
    MissingSymbol { fmu: PathBuf, identifier: String, symbol: &'static str },
    #[error("{fmu}: the binary reports FMI version '{found}', the model description says 2.0")]
    Version { fmu: PathBuf, found: String },
}

fn platforms_text(found: &[String]) -> String {
    if found.is_empty() {
        "the FMU has no binaries at all".into()
    } else {
        format!("the FMU has binaries for: {}", found.join(", "))
    }
}

/// An extracted, checked, loaded FMU. Instances share it through `Arc`.
pub struct Fmu {
    pub(crate) source: PathBuf,
    pub md: ModelDescription,
    /// Minor rules the description breaks, accepted (see [`rules`]); each line names the rule.
    pub warnings: Vec<String>,
    /// False when the ModelStructure is broken: every output is then taken to depend on every input.
    dependencies_trusted: bool,
    pub(crate) api: ffi::Api,
    // Field order matters: the library is unloaded before the folder holding it is deleted.
    _lib: libloading::Library,
    dir: ExtractDir,
}

impl std::fmt::Debug for Fmu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Fmu").field("source", &self.source).field("model", &self.md.model_name).finish()
    }
}

impl Fmu {
    /// Extracts (into a fresh temp folder, removed with the `Fmu`), reads, checks and loads an `.fmu`.
    pub fn open(path: &Path) -> Result<Arc<Fmu>, ImportError> {
        Self::open_with(path, Limits::default())
    }

    pub fn open_with(path: &Path, limits: Limits) -> Result<Arc<Fmu>, ImportError> {
        Self::open_opts(path, limits, false)
    }

    /// `strict`: refuse an FMU that breaks any rule, minor ones included (default: minor ones are warnings).
    pub fn open_opts(path: &Path, limits: Limits, strict: bool) -> Result<Arc<Fmu>, ImportError> {
        let fmu = path.to_path_buf();
        let dir = ExtractDir::new("railrig-fmu").map_err(|source| ImportError::TempDir { fmu: fmu.clone(), source })?;
        unzip::extract(path, dir.path(), limits)?;
        let md_path = dir.path().join("modelDescription.xml");
        let bytes = std::fs::read(&md_path).map_err(|_| ImportError::NoModelDescription { fmu: fmu.clone() })?;
        let md = ModelDescription::parse_bytes(&bytes)
            .map_err(|source| ImportError::ModelDescription { fmu: fmu.clone(), source })?;
        let verdict = rules::judge(md.check(), strict);
        if !verdict.errors.is_empty() {
            return Err(ImportError::Rules {
                fmu,
                violations: verdict.errors.iter().map(|v| v.to_string()).collect(),
                strict,
            });
        }
        let dependencies_trusted = !verdict.warnings.iter().any(|v| rules::breaks_dependencies(v.rule));
        let warnings: Vec<String> = verdict.warnings.iter().map(|v| v.to_string()).collect();
        let identifier = md
            .co_simulation
            .as_ref()
            .ok_or_else(|| ImportError::NotCoSimulation { fmu: fmu.clone() })?
            .model_identifier
            .clone();
        let so = dir.path().join("binaries").join(PLATFORM).join(format!("{identifier}.so"));
        if !so.is_file() {
            let found = std::fs::read_dir(dir.path().join("binaries"))
                .map(|rd| {
                    let mut v: Vec<String> =
                        rd.filter_map(|e| e.ok()).map(|e| e.file_name().to_string_lossy().into_owned()).collect();
                    v.sort();
                    v
                })
                .unwrap_or_default();
            return Err(ImportError::NoBinary { fmu, identifier, found });
        }
        // SAFETY: loading a shared library runs its initialisers; that is what importing an FMU means.
        let lib = unsafe { libloading::Library::new(&so) }.map_err(|e| ImportError::Load {
            fmu: fmu.clone(),
            identifier: identifier.clone(),
            message: e.to_string(),
        })?;
        let api = ffi::Api::load(&lib).map_err(|symbol| ImportError::MissingSymbol {
            fmu: fmu.clone(),
            identifier: identifier.clone(),
            symbol,
        })?;
        // SAFETY: fmi2GetVersion returns a static NUL-terminated string.
        let version = unsafe {
            let p = (api.get_version)();
            if p.is_null() {
                String::new()
            } else {
                std::ffi::CStr::from_ptr(p).to_string_lossy().into_owned()
            }
        };
        if !version.starts_with("2.") {
            return Err(ImportError::Version { fmu, found: version });
        }
        Ok(Arc::new(Fmu { source: fmu, md, warnings, dependencies_trusted, api, _lib: lib, dir }))
    }

    /// The extraction folder (holds `resources/`).
    pub(crate) fn dir(&self) -> &Path {
        self.dir.path()
    }

    pub fn identifier(&self) -> &str {
        self.md.co_simulation.as_ref().map(|c| c.model_identifier.as_str()).unwrap_or("")
    }

    /// A variable by name.
    pub(crate) fn variable(&self, name: &str) -> Option<&ScalarVariable> {
        self.md.variable_by_name(name).map(|(_, v)| v)
    }

    pub(crate) fn capabilities(&self) -> Capabilities {
        let cs = self.md.co_simulation.clone().unwrap_or_default();
        Capabilities {
            get_set_state: cs.can_get_and_set_fmu_state.unwrap_or(false),
            variable_step: cs.can_handle_variable_communication_step_size.unwrap_or(false),
            interpolate_inputs: cs.can_interpolate_inputs.unwrap_or(false),
        }
    }

    /// Whether output `output` may depend directly on input `input` (see `output_depends_on`); always true
    /// when the ModelStructure breaks a rule.
    pub fn output_depends_on(&self, output: &str, input: &str) -> bool {
        !self.dependencies_trusted || output_depends_on(&self.md, output, input)
    }

    /// New instance in the `Instantiated` state (fmi2Instantiate with loggingOn).
    pub fn instantiate(self: &Arc<Fmu>, instance_name: &str) -> Result<Fmi2Slave, crate::slave::SlaveError> {
        Fmi2Slave::new(self.clone(), instance_name)
    }
}

/// Whether output `output` may depend directly on input `input`, from ModelStructure/Outputs (FMI 2.0
/// §2.2.8): no `dependencies` attribute means it may depend on every input, `dependencies=""` on none; every
/// listed index is a direct dependency whatever its `dependenciesKind` (`dependent`, or `constant`, `fixed`,
/// `tunable`, `discrete`: the kinds say how the output depends on the input, e.g. linearly with a fixed
/// factor, not whether — for the stepping order each is feedthrough). An output missing from the list, or an
/// unknown name, counts as dependent (the safe side).
pub(crate) fn output_depends_on(md: &ModelDescription, output: &str, input: &str) -> bool {
    let (Some((oi, _)), Some((ii, _))) = (md.variable_by_name(output), md.variable_by_name(input)) else {
        return true;
    };
    match md.model_structure.outputs.iter().find(|u| u.index == oi) {
        Some(u) => u.dependencies.as_ref().is_none_or(|d| d.contains(&ii)),
        None => true,
    }
}

/// The capability flags the master branches on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Capabilities {
    pub get_set_state: bool,
    pub(crate) variable_step: bool,
    pub(crate) interpolate_inputs: bool,
}

#[cfg(test)]
mod tests {
    use super::*;

    const XML: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="deps" guid="{0}">
  <CoSimulation modelIdentifier="deps"/>
  <ModelVariables>
    <ScalarVariable name="u1" valueReference="1" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="u2" valueReference="2" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="y_fixed" valueReference="3" causality="output" variability="continuous"><Real/></ScalarVariable>
    <ScalarVariable name="y_none" valueReference="4" causality="output" variability="continuous"><Real/></ScalarVariable>
    <ScalarVariable name="y_all" valueReference="5" causality="output" variability="continuous"><Real/></ScalarVariable>
    <ScalarVariable name="y_dep" valueReference="6" causality="output" variability="continuous"><Real/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="3" dependencies="2" dependenciesKind="fixed"/>
      <Unknown index="4" dependencies=""/>
      <Unknown index="5"/>
      <Unknown index="6" dependencies="1 2" dependenciesKind="dependent tunable"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="3"/>
      <Unknown index="4"/>
      <Unknown index="5"/>
      <Unknown index="6"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>"#;

    #[test]
    fn dependencies_follow_model_structure_with_kinds_and_defaults() {
        let md = ModelDescription::parse(XML).unwrap();
        assert!(md.check().is_empty(), "{:?}", md.check());
        // dependenciesKind="fixed": still a direct dependency, only on the listed input
        assert!(output_depends_on(&md, "y_fixed", "u2"));
        assert!(!output_depends_on(&md, "y_fixed", "u1"));
        // dependencies="": no feedthrough at all
        assert!(!output_depends_on(&md, "y_none", "u1") && !output_depends_on(&md, "y_none", "u2"));
        // no attribute: depends on every input
        assert!(output_depends_on(&md, "y_all", "u1") && output_depends_on(&md, "y_all", "u2"));
        assert!(output_depends_on(&md, "y_dep", "u1") && output_depends_on(&md, "y_dep", "u2"));
        // unknown names: the safe side
        assert!(output_depends_on(&md, "nope", "u1"));
    }
}
