//! `railrig inspect`: what an FMU (or a bare modelDescription.xml) declares, and whether it follows the standard.
use super::html::type_unit_start;
use anyhow::{anyhow, bail, Context, Result};
use cosim::import::unzip::{self, ExtractDir, Limits};
use modeldesc::ModelDescription;
use serde::Serialize;
use std::io::Read;
use std::path::Path;

#[derive(Debug, Serialize)]
pub struct VariableRow {
    pub name: String,
    pub(crate) value_reference: u32,
    #[serde(rename = "type")]
    pub(crate) type_: String,
    pub causality: String,
    pub(crate) variability: String,
    pub(crate) initial: Option<String>,
    pub unit: Option<String>,
    pub start: Option<String>,
    pub(crate) description: Option<String>,
}

#[derive(Debug, Serialize)]
pub struct Report {
    pub file: String,
    pub(crate) fmi_version: String,
    pub model_name: String,
    pub(crate) guid: String,
    pub(crate) description: Option<String>,
    pub(crate) generation_tool: Option<String>,
    pub(crate) model_exchange: bool,
    pub co_simulation: Option<Capabilities>,
    pub(crate) default_experiment: Option<[Option<f64>; 4]>,
    pub(crate) log_categories: Vec<String>,
    pub(crate) units: Vec<String>,
    pub variables: Vec<VariableRow>,
    /// Archive entries (for an .fmu), sorted.
    pub entries: Option<Vec<String>>,
    /// The rule checker's findings plus archive problems; empty = valid.
    pub problems: Vec<String>,
    pub valid: bool,
}

#[derive(Debug, Serialize)]
pub struct Capabilities {
    pub(crate) model_identifier: String,
    pub(crate) can_handle_variable_communication_step_size: bool,
    pub can_interpolate_inputs: bool,
    pub max_output_derivative_order: u32,
    pub can_get_and_set_fmu_state: bool,
    pub can_serialize_fmu_state: bool,
    pub(crate) provides_directional_derivative: bool,
    pub(crate) can_be_instantiated_only_once_per_process: bool,
    pub(crate) can_not_use_memory_management_functions: bool,
    pub(crate) can_run_asynchronuously: bool,
    pub(crate) needs_execution_tool: bool,
}

/// Reads `path` (.fmu archive, or a modelDescription.xml) and checks it.
pub fn inspect(path: &Path) -> Result<Report> {
    inspect_with(path, Limits::default())
}

/// [`inspect`] with the archive bounds given: an archive is unpacked by the same safe extraction the master
/// imports FMUs with (path traversal, absolute paths, symbolic links, NUL names, entry count, inflated size), so
/// `inspect` refuses exactly the archives `simulate` refuses.
pub fn inspect_with(path: &Path, limits: Limits) -> Result<Report> {
    let bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    let is_fmu_name = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("fmu"));
    if bytes.is_empty() {
        bail!("{}: empty file (neither an FMU archive nor a modelDescription.xml)", path.display());
    }
    let is_zip = bytes.starts_with(b"PK\x03\x04") || bytes.starts_with(b"PK\x05\x06");
    let (xml, entries) = if is_zip {
        let mut z = zip::ZipArchive::new(std::io::Cursor::new(&bytes))
            .with_context(|| format!("{}: not a readable zip archive", path.display()))?;
        let mut names: Vec<String> = z.file_names().map(String::from).collect();
        names.sort();
        let dir = ExtractDir::new("railrig-inspect")
            .with_context(|| format!("{}: creating an extraction folder", path.display()))?;
        unzip::extract(path, dir.path(), limits)?;
        let mut xml = Vec::new();
        z.by_name("modelDescription.xml")
            .map_err(|_| anyhow!("{}: no modelDescription.xml at the archive root", path.display()))?
            .read_to_end(&mut xml)
            .with_context(|| format!("{}: reading modelDescription.xml", path.display()))?;
        (xml, Some(names))
    } else if is_fmu_name {
        bail!("{}: not a zip archive (an .fmu is a zip file; this one starts with {:?})", path.display(), head(&bytes));
    } else if !looks_like_xml(&bytes) {
        bail!("{}: neither a zip archive (.fmu) nor XML (it starts with {:?})", path.display(), head(&bytes));
    } else {
        (bytes, None)
    };
    let md = ModelDescription::parse_bytes(&xml).map_err(|e| anyhow!("{}: {e}", path.display()))?;
    let mut problems: Vec<String> = md.check().iter().map(|v| v.to_string()).collect();
    if let Some(names) = &entries {
        if let Some(cs) = &md.co_simulation {
            let so = format!("binaries/linux64/{}.so", cs.model_identifier);
            if !names.contains(&so) {
                problems.push(format!("[archive] {so} is missing"));
            }
        }
    }
    Ok(report(path, &md, entries, problems))
}

/// The first bytes of a file, for an error message.
fn head(bytes: &[u8]) -> String {
    String::from_utf8_lossy(&bytes[..bytes.len().min(16)]).into_owned()
}

/// XML starts with `<` after an optional byte-order mark and white space.
fn looks_like_xml(bytes: &[u8]) -> bool {
    let b = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    b.iter().find(|c| !c.is_ascii_whitespace()) == Some(&b'<')
}

fn report(path: &Path, md: &ModelDescription, entries: Option<Vec<String>>, problems: Vec<String>) -> Report {
    let b = |x: Option<bool>| x.unwrap_or(false);
    Report {
        file: path.display().to_string(),
        fmi_version: md.fmi_version.clone(),
        model_name: md.model_name.clone(),
        guid: md.guid.clone(),
        description: md.description.clone(),
        generation_tool: md.generation_tool.clone(),
        model_exchange: md.model_exchange.is_some(),
        co_simulation: md.co_simulation.as_ref().map(|cs| Capabilities {
            model_identifier: cs.model_identifier.clone(),
            can_handle_variable_communication_step_size: b(cs.can_handle_variable_communication_step_size),
            can_interpolate_inputs: b(cs.can_interpolate_inputs),
            max_output_derivative_order: cs.max_output_derivative_order.unwrap_or(0),
            can_get_and_set_fmu_state: b(cs.can_get_and_set_fmu_state),
            can_serialize_fmu_state: b(cs.can_serialize_fmu_state),
            provides_directional_derivative: b(cs.provides_directional_derivative),
            can_be_instantiated_only_once_per_process: b(cs.can_be_instantiated_only_once_per_process),
            can_not_use_memory_management_functions: b(cs.can_not_use_memory_management_functions),
            can_run_asynchronuously: b(cs.can_run_asynchronuously),
            needs_execution_tool: b(cs.needs_execution_tool),
        }),
        default_experiment: md
            .default_experiment
            .as_ref()
            .map(|d| [d.start_time, d.stop_time, d.tolerance, d.step_size]),
        log_categories: md.log_categories.iter().map(|c| c.name.clone()).collect(),
        units: md.unit_definitions.iter().map(|u| u.name.clone()).collect(),
        variables: md
            .model_variables
            .iter()
            .map(|v| {
                let (t, unit, start) = type_unit_start(md, v);
                VariableRow {
                    name: v.name.clone(),
                    value_reference: v.value_reference,
                    type_: t.to_string(),
                    causality: v.causality().as_str().to_string(),
                    variability: v.variability().as_str().to_string(),
                    initial: v.initial.map(|i| i.as_str().to_string()),
                    unit: (!unit.is_empty()).then_some(unit),
                    start: (!start.is_empty()).then_some(start),
                    description: v.description.clone(),
                }
            })
            .collect(),
        entries,
        valid: problems.is_empty(),
        problems,
    }
}

impl Report {
    /// Human-readable form: header, capabilities, a variable table, the verdict.
    pub fn to_text(&self) -> String {
        let mut s = String::new();
        s.push_str(&format!(
            "{}\n  model {} (FMI {}), GUID {}\n",
            self.file, self.model_name, self.fmi_version, self.guid
        ));
        if let Some(d) = &self.description {
            s.push_str(&format!("  {d}\n"));
        }
        if let Some(g) = &self.generation_tool {
            s.push_str(&format!("  generated by {g}\n"));
        }
        match &self.co_simulation {
            Some(c) => {
                s.push_str(&format!("Co-Simulation, modelIdentifier {}\n", c.model_identifier));
                let flags = [
                    ("canHandleVariableCommunicationStepSize", c.can_handle_variable_communication_step_size),
                    ("canInterpolateInputs", c.can_interpolate_inputs),
                    ("canGetAndSetFMUstate", c.can_get_and_set_fmu_state),
                    ("canSerializeFMUstate", c.can_serialize_fmu_state),
                    ("providesDirectionalDerivative", c.provides_directional_derivative),
                    ("canBeInstantiatedOnlyOncePerProcess", c.can_be_instantiated_only_once_per_process),
                    ("canNotUseMemoryManagementFunctions", c.can_not_use_memory_management_functions),
                    ("canRunAsynchronuously", c.can_run_asynchronuously),
                    ("needsExecutionTool", c.needs_execution_tool),
                ];
                for (n, v) in flags {
                    s.push_str(&format!("  {n:<40} {v}\n"));
                }
                s.push_str(&format!("  {:<40} {}\n", "maxOutputDerivativeOrder", c.max_output_derivative_order));
            }
            None => s.push_str("no Co-Simulation interface\n"),
        }
        if self.model_exchange {
            s.push_str("Model Exchange interface present\n");
        }
        if let Some([t0, t1, tol, h]) = self.default_experiment {
            let f = |x: Option<f64>| x.map(|v| v.to_string()).unwrap_or_else(|| "-".into());
            s.push_str(&format!(
                "default experiment: start {} stop {} tolerance {} step {}\n",
                f(t0),
                f(t1),
                f(tol),
                f(h)
            ));
        }
        s.push_str(&format!("{} variables:\n", self.variables.len()));
        let w = self.variables.iter().map(|v| v.name.len()).max().unwrap_or(4).max(4);
        s.push_str(&format!(
            "  {:<w$}  {:>5}  {:<8} {:<20} {:<11} {:<8} {:<12}\n",
            "name", "vr", "type", "causality", "variability", "unit", "start"
        ));
        for v in &self.variables {
            s.push_str(&format!(
                "  {:<w$}  {:>5}  {:<8} {:<20} {:<11} {:<8} {:<12}\n",
                v.name,
                v.value_reference,
                v.type_,
                v.causality,
                v.variability,
                v.unit.as_deref().unwrap_or("-"),
                v.start.as_deref().unwrap_or("-")
            ));
        }
        if let Some(e) = &self.entries {
            s.push_str(&format!("archive: {}\n", e.join(", ")));
        }
        if self.valid {
            s.push_str("rule check: valid (no problems found)\n");
        } else {
            s.push_str(&format!("rule check: {} problem(s)\n", self.problems.len()));
            for p in &self.problems {
                s.push_str(&format!("  {p}\n"));
            }
        }
        s
    }
}
