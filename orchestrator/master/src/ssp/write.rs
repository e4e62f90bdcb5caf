//! SSP writer: `SystemStructure.ssd` + the FMUs under `resources/`. Connectors are declared for every connected
//! or bound variable with kind and type from the FMU's modelDescription; bindings are inline
//! `ssv:ParameterSet`s, all named [`PARAMETER_SET`]; the base step goes into the OSP annotation libcosim reads.
use super::{SspError, NS_OSP, NS_RAILRIG, NS_SSC, NS_SSD, NS_SSV};
use crate::system::{ConnectorKind, StartValue, SystemStructure};
use modeldesc::ModelDescription;
use std::collections::BTreeMap;
use std::io::{Read, Write};
use std::path::Path;

/// The name of every `ssv:ParameterSet` the writer emits. SSP 1.0 gives the name no meaning (every binding
/// applies), but ecos collects the component bindings into sets by this name and applies a set only when the
/// caller asks for it (`EcosSimulation.init(parameter_set=NAME)`; its CLI never does): one name for every
/// component lets one request apply all bindings (docs/master.md, "Agreement with other masters").
pub const PARAMETER_SET: &str = "railrig";

fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// Reads modelDescription.xml out of an FMU without extracting anything else (bounded to 64 MiB).
fn model_description(fmu: &Path) -> Result<ModelDescription, SspError> {
    let e = |m: String| SspError::File { file: fmu.display().to_string(), message: m };
    let f = std::fs::File::open(fmu).map_err(|x| e(format!("cannot open: {x}")))?;
    let mut z = zip::ZipArchive::new(f).map_err(|x| e(format!("not a zip archive: {x}")))?;
    let mut entry = z.by_name("modelDescription.xml").map_err(|_| e("no modelDescription.xml".into()))?;
    let mut bytes = Vec::new();
    (&mut entry).take(64 << 20).read_to_end(&mut bytes).map_err(|x| e(x.to_string()))?;
    ModelDescription::parse_bytes(&bytes).map_err(|x| e(x.to_string()))
}

fn value_xml(v: &StartValue) -> String {
    match v {
        StartValue::Real(x) => format!("<ssv:Real value=\"{x:?}\"/>"),
        StartValue::Integer(i) => format!("<ssv:Integer value=\"{i}\"/>"),
        StartValue::Boolean(b) => format!("<ssv:Boolean value=\"{b}\"/>"),
        StartValue::String(s) => format!("<ssv:String value=\"{}\"/>", esc(s)),
    }
}

/// Writes `sys` as an `.ssp` archive at `out`.
pub fn write_ssp(sys: &SystemStructure, out: &Path) -> Result<(), SspError> {
    let ferr = |m: String| SspError::File { file: out.display().to_string(), message: m };
    // resources/<file name>, deduplicated by source path
    let mut resources: BTreeMap<String, std::path::PathBuf> = BTreeMap::new();
    let mut source_of = Vec::new();
    for c in &sys.components {
        let stem =
            c.source.file_name().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| format!("{}.fmu", c.name));
        let mut name = stem.clone();
        let mut k = 1;
        while resources.get(&name).is_some_and(|p| *p != c.source) {
            name = format!("{k}_{stem}");
            k += 1;
        }
        resources.insert(name.clone(), c.source.clone());
        source_of.push(format!("resources/{name}"));
    }
    let mut mds = Vec::new();
    for c in &sys.components {
        mds.push(model_description(&c.source)?);
    }
    let mut x = String::new();
    x.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    x.push_str(&format!(
        "<ssd:SystemStructureDescription xmlns:ssd=\"{NS_SSD}\" xmlns:ssc=\"{NS_SSC}\" xmlns:ssv=\"{NS_SSV}\" xmlns:osp=\"{NS_OSP}\" xmlns:rr=\"{NS_RAILRIG}\" version=\"1.0\" name=\"{}\" generationTool=\"RailRig\">\n",
        esc(&sys.name)
    ));
    x.push_str(&format!("  <ssd:System name=\"{}\">\n", esc(&sys.name)));
    if !sys.connectors.is_empty() {
        x.push_str("    <ssd:Connectors>\n");
        for k in &sys.connectors {
            let kind = if k.kind == ConnectorKind::Input { "input" } else { "output" };
            x.push_str(&format!(
                "      <ssd:Connector name=\"{}\" kind=\"{kind}\"><ssc:Real/></ssd:Connector>\n",
                esc(&k.name)
            ));
        }
        x.push_str("    </ssd:Connectors>\n");
    }
    x.push_str("    <ssd:Elements>\n");
    for (i, c) in sys.components.iter().enumerate() {
        let md = &mds[i];
        x.push_str(&format!(
            "      <ssd:Component name=\"{}\" type=\"application/x-fmu-sharedlibrary\" source=\"{}\">\n",
            esc(&c.name),
            esc(&source_of[i])
        ));
        // connectors: connected variables and bound ones, in model order
        let mut used: Vec<&str> = Vec::new();
        for conn in &sys.connections {
            for ep in [&conn.start, &conn.end] {
                if ep.component.as_deref() == Some(c.name.as_str()) {
                    used.push(&ep.variable);
                }
            }
        }
        for (p, _) in &c.parameters {
            used.push(p);
        }
        let mut conns = String::new();
        for v in &md.model_variables {
            if !used.contains(&v.name.as_str()) {
                continue;
            }
            let kind = match v.causality() {
                modeldesc::Causality::Input => "input",
                modeldesc::Causality::Output => "output",
                modeldesc::Causality::Parameter => "parameter",
                modeldesc::Causality::CalculatedParameter => "calculatedParameter",
                _ => continue,
            };
            conns.push_str(&format!(
                "          <ssd:Connector name=\"{}\" kind=\"{kind}\"><ssc:{}/></ssd:Connector>\n",
                esc(&v.name),
                v.value.base_type().as_str()
            ));
        }
        if !conns.is_empty() {
            x.push_str("        <ssd:Connectors>\n");
            x.push_str(&conns);
            x.push_str("        </ssd:Connectors>\n");
        }
        if !c.parameters.is_empty() {
            x.push_str("        <ssd:ParameterBindings>\n          <ssd:ParameterBinding>\n            <ssd:ParameterValues>\n");
            x.push_str(&format!("              <ssv:ParameterSet version=\"1.0\" name=\"{PARAMETER_SET}\">\n                <ssv:Parameters>\n"));
            for (p, v) in &c.parameters {
                x.push_str(&format!(
                    "                  <ssv:Parameter name=\"{}\">{}</ssv:Parameter>\n",
                    esc(p),
                    value_xml(v)
                ));
            }
            x.push_str("                </ssv:Parameters>\n              </ssv:ParameterSet>\n            </ssd:ParameterValues>\n          </ssd:ParameterBinding>\n        </ssd:ParameterBindings>\n");
        }
        if c.step_multiple != 1 {
            x.push_str(&format!(
                "        <ssd:Annotations><ssc:Annotation type=\"com.railrig.master\"><rr:StepMultiple value=\"{}\"/></ssc:Annotation></ssd:Annotations>\n",
                c.step_multiple
            ));
        }
        x.push_str("      </ssd:Component>\n");
    }
    x.push_str("    </ssd:Elements>\n");
    if !sys.connections.is_empty() {
        x.push_str("    <ssd:Connections>\n");
        for conn in &sys.connections {
            let mut attrs = String::new();
            if let Some(c) = &conn.start.component {
                attrs.push_str(&format!(" startElement=\"{}\"", esc(c)));
            }
            attrs.push_str(&format!(" startConnector=\"{}\"", esc(&conn.start.variable)));
            if let Some(c) = &conn.end.component {
                attrs.push_str(&format!(" endElement=\"{}\"", esc(c)));
            }
            attrs.push_str(&format!(" endConnector=\"{}\"", esc(&conn.end.variable)));
            match conn.transform {
                Some(l) => x.push_str(&format!(
                    "      <ssd:Connection{attrs}>\n        <ssc:LinearTransformation factor=\"{:?}\" offset=\"{:?}\"/>\n      </ssd:Connection>\n",
                    l.factor, l.offset
                )),
                None => x.push_str(&format!("      <ssd:Connection{attrs}/>\n")),
            }
        }
        x.push_str("    </ssd:Connections>\n");
    }
    x.push_str("  </ssd:System>\n");
    let mut de = String::from("  <ssd:DefaultExperiment");
    if let Some(t) = sys.start_time {
        de.push_str(&format!(" startTime=\"{t:?}\""));
    }
    if let Some(t) = sys.stop_time {
        de.push_str(&format!(" stopTime=\"{t:?}\""));
    }
    let mut notes = String::new();
    if let Some(h) = sys.step_size {
        notes.push_str(&format!(
            "      <ssc:Annotation type=\"com.opensimulationplatform\">\n        <osp:Algorithm><osp:FixedStepAlgorithm baseStepSize=\"{h:?}\"/></osp:Algorithm>\n      </ssc:Annotation>\n"
        ));
    }
    if let Some(a) = &sys.algorithm {
        let inputs = sys.input_approximation.as_ref().map(|i| format!(" inputs=\"{}\"", esc(i))).unwrap_or_default();
        notes.push_str(&format!(
            "      <ssc:Annotation type=\"com.railrig.master\">\n        <rr:Algorithm name=\"{}\"{inputs}/>\n      </ssc:Annotation>\n",
            esc(a)
        ));
    }
    if notes.is_empty() {
        de.push_str("/>\n");
    } else {
        de.push_str(&format!(">\n    <ssd:Annotations>\n{notes}    </ssd:Annotations>\n  </ssd:DefaultExperiment>\n"));
    }
    x.push_str(&de);
    x.push_str("</ssd:SystemStructureDescription>\n");

    // complete or absent: a run that fails or is killed on the way leaves the previous archive (or none)
    let file = signals::file::atomic::AtomicFile::create(out).map_err(|e| ferr(format!("cannot create: {e}")))?;
    let mut z = zip::ZipWriter::new(file);
    let opts = zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    z.start_file("SystemStructure.ssd", opts).map_err(|e| ferr(e.to_string()))?;
    z.write_all(x.as_bytes()).map_err(|e| ferr(e.to_string()))?;
    let stored = zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Stored);
    for (name, src) in &resources {
        let bytes = std::fs::read(src)
            .map_err(|e| SspError::File { file: src.display().to_string(), message: format!("cannot read: {e}") })?;
        z.start_file(format!("resources/{name}"), stored).map_err(|e| ferr(e.to_string()))?;
        z.write_all(&bytes).map_err(|e| ferr(e.to_string()))?;
    }
    z.finish().map_err(|e| ferr(e.to_string()))?.commit().map_err(|e| ferr(format!("cannot write: {e}")))?;
    Ok(())
}
