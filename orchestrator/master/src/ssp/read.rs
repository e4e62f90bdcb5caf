//! SSD / SSV / SSM reader (roxmltree; errors carry file and line); nested systems are flattened ([`Flat`]).
use super::{SspError, NS_RAILRIG, NS_SSD};
use crate::import::{ExtractDir, Limits};
use crate::system::{
    Component, Connection, ConnectorKind, DeclaredConnector, Endpoint, Linear, StartValue, SystemConnector,
    SystemStructure,
};
use roxmltree::{Document, Node};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// A system read from SSP, with the extraction folder its FMU paths point into (kept alive with it).
#[derive(Debug)]
pub struct LoadedSystem {
    pub structure: SystemStructure,
    /// For an `.ssp`: the archive and the folder it was unpacked into.
    extracted: Option<(PathBuf, ExtractDir)>,
}

impl LoadedSystem {
    /// The folder an `.ssp` was unpacked into (its FMU paths start with it); `None` for an `.ssd`.
    pub fn extracted_to(&self) -> Option<&Path> {
        self.extracted.as_ref().map(|(_, d)| d.path())
    }

    /// `text` with every path into the extraction folder written as the archive's path and the entry's
    /// (`system.ssp!resources/a.fmu`), so that a message never names a temporary folder.
    pub fn in_archive(&self, text: &str) -> String {
        match &self.extracted {
            Some((archive, d)) => text.replace(&format!("{}/", d.path().display()), &format!("{}!", archive.display())),
            None => text.to_string(),
        }
    }
}

/// Reads an `.ssp` archive (safely extracted) or an `.ssd` file (FMU sources relative to it).
pub fn read(path: &Path) -> Result<LoadedSystem, SspError> {
    let is_ssp = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("ssp"));
    let (dir, root) = if is_ssp {
        let d = ExtractDir::new("railrig-ssp").map_err(|e| SspError::File {
            file: path.display().to_string(),
            message: format!("cannot create an extraction folder: {e}"),
        })?;
        crate::import::unzip::extract(path, d.path(), Limits::default())?;
        let root = d.path().to_path_buf();
        (Some((path.to_path_buf(), d)), root)
    } else {
        (None, path.parent().map(Path::to_path_buf).unwrap_or_default())
    };
    let ssd_path = if is_ssp { root.join("SystemStructure.ssd") } else { path.to_path_buf() };
    let label = if is_ssp { format!("{}!SystemStructure.ssd", path.display()) } else { path.display().to_string() };
    let text = std::fs::read_to_string(&ssd_path).map_err(|e| SspError::File {
        file: label.clone(),
        message: if is_ssp {
            format!("the archive has no readable SystemStructure.ssd at its root: {e}")
        } else {
            format!("cannot read: {e}")
        },
    })?;
    let structure = parse_ssd(&text, &label, &root)?;
    Ok(LoadedSystem { structure, extracted: dir })
}

struct Ctx<'a> {
    file: &'a str,
    text: &'a str,
    root: &'a Path,
}

impl Ctx<'_> {
    fn err(&self, n: Node, message: impl Into<String>) -> SspError {
        let pos = self.text_pos(n);
        SspError::At { file: self.file.to_string(), line: pos, message: message.into() }
    }
    fn text_pos(&self, n: Node) -> u32 {
        let p = n.range().start.min(self.text.len());
        self.text[..p].bytes().filter(|&b| b == b'\n').count() as u32 + 1
    }
    fn attr<'n>(&self, n: Node<'n, 'n>, name: &str) -> Result<&'n str, SspError> {
        n.attribute(name)
            .ok_or_else(|| self.err(n, format!("<{}> lacks the required attribute '{name}'", n.tag_name().name())))
    }
    /// The root element, which must be `qualified` (`ssv:ParameterSet`: the prefix only for the message).
    fn root_element<'a, 'i>(&self, doc: &'a Document<'i>, qualified: &str) -> Result<Node<'a, 'i>, SspError> {
        let top = doc.root_element();
        let local = qualified.rsplit(':').next().unwrap_or(qualified);
        if top.tag_name().name() != local {
            return Err(self.err(top, format!("root element is <{}>, expected <{qualified}>", top.tag_name().name())));
        }
        Ok(top)
    }
    fn number(&self, n: Node, name: &str, s: &str) -> Result<f64, SspError> {
        s.trim()
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| self.err(n, format!("attribute {name}=\"{s}\" is not a finite number")))
    }
}

/// The XML of one SSP file.
fn xml<'i>(text: &'i str, file: &str) -> Result<Document<'i>, SspError> {
    Document::parse(text).map_err(|e| SspError::At {
        file: file.into(),
        line: e.pos().row,
        message: format!("malformed XML: {e}"),
    })
}

fn children<'a, 'i>(n: Node<'a, 'i>, name: &'a str) -> impl Iterator<Item = Node<'a, 'i>> + 'a {
    n.children().filter(move |c| c.is_element() && c.tag_name().name() == name)
}

fn child<'a, 'i>(n: Node<'a, 'i>, name: &'a str) -> Option<Node<'a, 'i>> {
    children(n, name).next()
}

/// Parses SSD text; FMU sources are resolved against `root`. Nested systems are flattened (see [`Flat`]).
pub(crate) fn parse_ssd(text: &str, file: &str, root: &Path) -> Result<SystemStructure, SspError> {
    let doc = xml(text, file)?;
    let cx = Ctx { file, text, root };
    let top = cx.root_element(&doc, "ssd:SystemStructureDescription")?;
    if top.tag_name().namespace().is_some_and(|ns| ns != NS_SSD) {
        return Err(cx.err(
            top,
            format!("root element namespace is {}, expected {NS_SSD}", top.tag_name().namespace().unwrap_or("")),
        ));
    }
    let mut sys = SystemStructure { name: top.attribute("name").unwrap_or("system").to_string(), ..Default::default() };
    let system = child(top, "System").ok_or_else(|| cx.err(top, "no <ssd:System> element"))?;
    if let Some(de) = child(top, "DefaultExperiment") {
        if let Some(s) = de.attribute("startTime") {
            sys.start_time = Some(cx.number(de, "startTime", s)?);
        }
        if let Some(s) = de.attribute("stopTime") {
            sys.stop_time = Some(cx.number(de, "stopTime", s)?);
        }
        for n in de.descendants().filter(|n| n.is_element() && n.tag_name().name() == "FixedStepAlgorithm") {
            if let Some(s) = n.attribute("baseStepSize") {
                sys.step_size = Some(cx.number(n, "baseStepSize", s)?);
            }
        }
        for n in de.descendants().filter(|n| n.is_element() && n.tag_name().name() == "Algorithm") {
            if n.tag_name().namespace() == Some(NS_RAILRIG) {
                let name = n.attribute("name").ok_or_else(|| cx.err(n, "<rr:Algorithm> without a name attribute"))?;
                sys.algorithm = Some(name.to_string());
                sys.input_approximation = n.attribute("inputs").map(str::to_string);
            }
        }
    }
    let mut flat = Flat::default();
    flat.walk(&cx, system, "")?;
    flat.finish(&cx, &mut sys)?;
    Ok(sys)
}

/// `path.name`, or `name` at the root.
fn join(path: &str, name: &str) -> String {
    if path.is_empty() {
        name.to_string()
    } else {
        format!("{path}.{name}")
    }
}

/// A connection end while flattening: the owner is a component's or a (sub-)system's qualified name
/// (`""` = the root system), the connector one of its connectors.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
struct Point {
    owner: String,
    connector: String,
}

impl std::fmt::Display for Point {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.owner.is_empty() {
            write!(f, "{}", self.connector)
        } else {
            write!(f, "{}.{}", self.owner, self.connector)
        }
    }
}

struct RawConnection<'a, 'i> {
    start: Point,
    end: Point,
    transform: Option<Linear>,
    node: Node<'a, 'i>,
}

/// A system tree flattened into one level. Components of a sub-system `sub` (an `<ssd:System>` inside
/// `<ssd:Elements>`) are named `sub.component` (deeper: `outer.inner.component`); a sub-system's connectors are
/// pass-through points: every connection that ends at a component input (or a root system output) is traced
/// back through them to the component output (or root system input) that feeds it, composing the
/// LinearTransformations met on the way. Bindings on a sub-system name its components relative to it.
#[derive(Default)]
struct Flat<'a, 'i> {
    components: Vec<Component>,
    declared: Vec<DeclaredConnector>,
    /// Qualified sub-system name → its connectors (name, kind "input"/"output").
    systems: HashMap<String, Vec<(String, &'static str)>>,
    root_connectors: Vec<SystemConnector>,
    connections: Vec<RawConnection<'a, 'i>>,
    /// Qualified parameter name (`sub.component.variable`), value, the binding it came from.
    system_bindings: Vec<(String, StartValue, Node<'a, 'i>)>,
    /// Every qualified element name seen (components and sub-systems), for clash errors.
    elements: HashMap<String, Node<'a, 'i>>,
}

impl<'a, 'i> Flat<'a, 'i> {
    fn walk(&mut self, cx: &Ctx, system: Node<'a, 'i>, path: &str) -> Result<(), SspError> {
        if let Some(cs) = child(system, "Connectors") {
            for c in children(cs, "Connector") {
                let name = cx.attr(c, "name")?;
                let kind = match cx.attr(c, "kind")? {
                    "input" => "input",
                    "output" => "output",
                    k => {
                        let at = if path.is_empty() {
                            String::from("system connector")
                        } else {
                            format!("connector of system '{path}'")
                        };
                        return Err(cx.err(c, format!("{at} '{name}': kind '{k}' is not supported (input or output)")));
                    }
                };
                if path.is_empty() {
                    if let Some(t) = connector_type(c) {
                        if t != "Real" {
                            return Err(cx.err(
                                c,
                                format!("system connector '{name}' is {t}; system-level connectors must be Real"),
                            ));
                        }
                    }
                    let kind = if kind == "input" { ConnectorKind::Input } else { ConnectorKind::Output };
                    self.root_connectors.push(SystemConnector { name: name.into(), kind });
                } else {
                    self.systems.entry(path.to_string()).or_default().push((name.to_string(), kind));
                }
            }
        }
        for e in child(system, "Elements").iter().flat_map(|e| e.children().filter(|c| c.is_element())) {
            let kind = e.tag_name().name();
            match kind {
                "Component" | "System" => {}
                "SignalDictionaryReference" => return Err(cx.err(e, "signal dictionaries are not supported")),
                other => return Err(cx.err(e, format!("unknown element <{other}> in <ssd:Elements>"))),
            }
            let name = join(path, cx.attr(e, "name")?);
            if let Some(prev) = self.elements.insert(name.clone(), e) {
                return Err(cx.err(
                    e,
                    format!(
                        "element name '{name}' is already used (line {}); flattened names must be unique",
                        cx.text_pos(prev)
                    ),
                ));
            }
            if kind == "System" {
                self.systems.insert(name.clone(), Vec::new());
                self.walk(cx, e, &name)?;
            } else {
                self.component(cx, e, name)?;
            }
        }
        if let Some(pb) = child(system, "ParameterBindings") {
            for (k, v) in bindings(cx, pb)? {
                self.system_bindings.push((join(path, &k), v, pb));
            }
        }
        if let Some(cs) = child(system, "Connections") {
            for c in children(cs, "Connection") {
                self.connection(cx, c, path)?;
            }
        }
        Ok(())
    }

    fn component(&mut self, cx: &Ctx, e: Node<'a, 'i>, name: String) -> Result<(), SspError> {
        let source = cx.attr(e, "source")?;
        let ty = e.attribute("type").unwrap_or("application/x-fmu-sharedlibrary");
        if ty != "application/x-fmu-sharedlibrary" {
            return Err(cx.err(e, format!("component {name}: type '{ty}' is not supported (only FMUs)")));
        }
        if e.attribute("implementation").is_some_and(|i| i == "ModelExchange") {
            return Err(cx.err(e, format!("component {name}: implementation=\"ModelExchange\" is not supported")));
        }
        let src = resolve_source(cx, e, source)?;
        if !src.is_file() {
            // named as written (its path in the archive), never by where an archive was unpacked
            return Err(cx.err(
                e,
                format!("component {name}: source '{source}' is missing (no such file relative to the .ssd)"),
            ));
        }
        let mut comp = Component { name: name.clone(), source: src, parameters: Vec::new(), step_multiple: 1 };
        for n in e.descendants().filter(|n| n.is_element() && n.tag_name().name() == "StepMultiple") {
            let v = cx.attr(n, "value")?;
            comp.step_multiple = v
                .parse()
                .ok()
                .filter(|&m: &u32| m >= 1)
                .ok_or_else(|| cx.err(n, format!("stepMultiple '{v}' must be a whole number >= 1")))?;
        }
        if let Some(cs) = child(e, "Connectors") {
            for c in children(cs, "Connector") {
                self.declared.push(DeclaredConnector {
                    component: name.clone(),
                    name: cx.attr(c, "name")?.to_string(),
                    kind: cx.attr(c, "kind")?.to_string(),
                    type_name: connector_type(c),
                });
            }
        }
        if let Some(pb) = child(e, "ParameterBindings") {
            comp.parameters.extend(bindings(cx, pb)?);
        }
        self.components.push(comp);
        Ok(())
    }

    /// Records a connection of the system at `path`; an end on a sub-system's connector (or this system's own,
    /// below the root) must exist and point the right way: into a system through its inputs, out through its
    /// outputs.
    fn connection(&mut self, cx: &Ctx, c: Node<'a, 'i>, path: &str) -> Result<(), SspError> {
        let point = |el: &str, co: &str| -> Result<Point, SspError> {
            let connector = cx.attr(c, co)?.to_string();
            Ok(Point { owner: c.attribute(el).map(|e| join(path, e)).unwrap_or_else(|| path.to_string()), connector })
        };
        let start = point("startElement", "startConnector")?;
        let end = point("endElement", "endConnector")?;
        for (p, is_start) in [(&start, true), (&end, false)] {
            let Some(list) = self.systems.get(&p.owner) else { continue };
            let Some(&(_, kind)) = list.iter().find(|(n, _)| *n == p.connector) else {
                return Err(cx.err(
                    c,
                    format!("connection {start} → {end}: system '{}' has no connector '{}'", p.owner, p.connector),
                ));
            };
            // its own connector seen from inside, or a sub-system's seen from outside
            let inside = p.owner == path;
            let want = if is_start == inside { "input" } else { "output" };
            if kind != want {
                let side = if is_start { "start" } else { "end" };
                let view = if inside { "inside" } else { "outside" };
                return Err(cx.err(c, format!("connection {start} → {end}: {p} is an {kind} connector of system '{}'; {view} it, a connection can {side} only at an {want}", p.owner)));
            }
        }
        let mut transform = None;
        for t in c.children().filter(|n| n.is_element()) {
            match t.tag_name().name() {
                "LinearTransformation" => transform = Some(linear(cx, t)?),
                "BooleanMappingTransformation"
                | "IntegerMappingTransformation"
                | "EnumerationMappingTransformation" => {
                    return Err(
                        cx.err(t, format!("connection {start} → {end}: <{}> is not supported", t.tag_name().name()))
                    )
                }
                _ => {}
            }
        }
        self.connections.push(RawConnection { start, end, transform, node: c });
        Ok(())
    }

    fn finish(self, cx: &Ctx, sys: &mut SystemStructure) -> Result<(), SspError> {
        let pass = |p: &Point| !p.owner.is_empty() && self.systems.contains_key(&p.owner);
        // which connection feeds each sub-system connector
        let mut feeder: HashMap<&Point, usize> = HashMap::new();
        for (k, c) in self.connections.iter().enumerate() {
            if pass(&c.end) {
                if let Some(prev) = feeder.insert(&c.end, k) {
                    return Err(cx.err(
                        c.node,
                        format!(
                            "system connector {} is already fed by {} (line {})",
                            c.end,
                            self.connections[prev].start,
                            cx.text_pos(self.connections[prev].node)
                        ),
                    ));
                }
            }
        }
        for c in self.connections.iter().filter(|c| !pass(&c.end)) {
            let (mut start, mut transform) = (&c.start, c.transform);
            let mut hops = 0;
            while pass(start) {
                let Some(&k) = feeder.get(start) else {
                    return Err(cx.err(
                        c.node,
                        format!("connection {} → {}: system connector {start} is dangling: no connection feeds it, inside or outside system '{}'", c.start, c.end, start.owner),
                    ));
                };
                let f = &self.connections[k];
                transform = compose(f.transform, transform);
                start = &f.start;
                hops += 1;
                if hops > self.connections.len() {
                    return Err(cx.err(
                        c.node,
                        format!(
                            "connection {} → {}: the system connectors it passes through form a loop",
                            c.start, c.end
                        ),
                    ));
                }
            }
            let ep = |p: &Point| {
                if p.owner.is_empty() {
                    Endpoint::system(&p.connector)
                } else {
                    Endpoint::new(&p.owner, &p.connector)
                }
            };
            sys.connections.push(Connection { start: ep(start), end: ep(&c.end), transform });
        }
        sys.components = self.components;
        sys.declared = self.declared;
        sys.connectors = self.root_connectors;
        // system-level bindings: "component.variable" relative to the binding's system; the longest component
        // name wins (a component "a.b" inside sub-system "a" vs FMI structured names)
        for (k, v, node) in self.system_bindings {
            let ep = sys.resolve_endpoint(&k);
            let Some(c) = ep.component.filter(|c| sys.components.iter().any(|x| x.name == *c)) else {
                return Err(cx.err(
                    node,
                    format!("system-level parameter '{k}' does not name a component (expected component.variable)"),
                ));
            };
            sys.component_mut(&c).expect("checked").parameters.push((ep.variable, v));
        }
        Ok(())
    }
}

/// `second ∘ first` (first applied first); identity where absent.
fn compose(first: Option<Linear>, second: Option<Linear>) -> Option<Linear> {
    match (first, second) {
        (None, t) | (t, None) => t,
        (Some(a), Some(b)) => Some(Linear { factor: b.factor * a.factor, offset: b.factor * a.offset + b.offset }),
    }
}

fn linear(cx: &Ctx, t: Node) -> Result<Linear, SspError> {
    let factor = t.attribute("factor").map(|s| cx.number(t, "factor", s)).transpose()?.unwrap_or(1.0);
    let offset = t.attribute("offset").map(|s| cx.number(t, "offset", s)).transpose()?.unwrap_or(0.0);
    Ok(Linear { factor, offset })
}

fn connector_type(c: Node) -> Option<String> {
    c.children()
        .filter(|n| n.is_element())
        .map(|n| n.tag_name().name())
        .find(|n| matches!(*n, "Real" | "Integer" | "Boolean" | "String" | "Enumeration" | "Binary"))
        .map(String::from)
}

fn resolve_source(cx: &Ctx, n: Node, source: &str) -> Result<PathBuf, SspError> {
    let rel = source.strip_prefix("file:").unwrap_or(source);
    if rel.contains("://") {
        return Err(cx.err(n, format!("source '{source}': only relative paths are supported")));
    }
    let p = Path::new(rel);
    if p.is_absolute() || p.components().any(|c| matches!(c, std::path::Component::ParentDir)) {
        // inside an archive a source must stay inside it; beside an .ssd we still refuse '..' for symmetry
        return Err(cx.err(n, format!("source '{source}' must be a relative path without '..'")));
    }
    Ok(cx.root.join(p))
}

fn bindings(cx: &Ctx, pb: Node) -> Result<Vec<(String, StartValue)>, SspError> {
    let mut out = Vec::new();
    for b in children(pb, "ParameterBinding") {
        let prefix = b.attribute("prefix").unwrap_or("");
        let set = match b.attribute("source") {
            Some(src) => {
                let path = resolve_source(cx, b, src)?;
                let text =
                    std::fs::read_to_string(&path).map_err(|e| cx.err(b, format!("parameter file '{src}': {e}")))?;
                let label = format!("{} ({src})", cx.file);
                parse_ssv(&text, &label)?
            }
            None => {
                let pv = child(b, "ParameterValues").ok_or_else(|| {
                    cx.err(b, "<ssd:ParameterBinding> has neither a source nor <ssd:ParameterValues>")
                })?;
                let ps = child(pv, "ParameterSet")
                    .ok_or_else(|| cx.err(pv, "<ssd:ParameterValues> holds no <ssv:ParameterSet>"))?;
                parameter_set(cx, ps)?
            }
        };
        let mapping = match child(b, "ParameterMapping") {
            Some(m) => Some(parameter_mapping(cx, m)?),
            None => None,
        };
        let set: Vec<(String, String, StartValue)> =
            set.into_iter().map(|(k, v)| (k.strip_prefix(prefix).unwrap_or(&k).to_string(), k, v)).collect();
        match mapping {
            None => out.extend(set.into_iter().map(|(name, _, v)| (name, v))),
            Some(m) => {
                // an entry names a parameter of the source as written, or after the prefix is removed
                for e in &m.entries {
                    if !set.iter().any(|(name, raw, _)| *name == e.source || *raw == e.source) {
                        return Err(SspError::At {
                            file: m.file.clone(),
                            line: e.line,
                            message: format!(
                                "mapping entry '{}' → '{}': the parameter source has no parameter '{}'",
                                e.source, e.target, e.source
                            ),
                        });
                    }
                }
                for (name, raw, v) in set {
                    let mut mapped = false;
                    for e in m.entries.iter().filter(|e| e.source == name || e.source == raw) {
                        mapped = true;
                        let value = match (e.transform, &v) {
                            (None, v) => v.clone(),
                            (Some(l), StartValue::Real(x)) => StartValue::Real(l.factor * x + l.offset),
                            (Some(_), other) => {
                                return Err(SspError::At {
                                    file: m.file.clone(),
                                    line: e.line,
                                    message: format!("mapping entry '{}' → '{}': a LinearTransformation needs a Real parameter, this one is {}", e.source, e.target, other.type_name()),
                                })
                            }
                        };
                        out.push((e.target.clone(), value));
                    }
                    // parameters the mapping does not name keep their names
                    if !mapped {
                        out.push((name, v));
                    }
                }
            }
        }
    }
    Ok(out)
}

/// One `ssm:MappingEntry`: the parameter `source` (as named in the parameter source) is applied to the element's
/// `target`, through the optional LinearTransformation.
struct MappingEntry {
    source: String,
    target: String,
    transform: Option<Linear>,
    line: u32,
}

struct Mapping {
    /// The file the entries were read from (for errors).
    file: String,
    entries: Vec<MappingEntry>,
}

/// `<ssd:ParameterMapping source="x.ssm"/>` or with an inline `<ssm:ParameterMapping>`.
fn parameter_mapping(cx: &Ctx, m: Node) -> Result<Mapping, SspError> {
    if let Some(t) = m.attribute("type") {
        if t != "application/x-ssp-parameter-mapping" {
            return Err(cx.err(
                m,
                format!("parameter mapping type '{t}' is not supported (application/x-ssp-parameter-mapping)"),
            ));
        }
    }
    match m.attribute("source") {
        Some(src) => {
            let path = resolve_source(cx, m, src)?;
            let text = std::fs::read_to_string(&path)
                .map_err(|e| cx.err(m, format!("parameter mapping file '{src}': {e}")))?;
            parse_ssm(&text, &format!("{} ({src})", cx.file))
        }
        None => {
            let inline = child(m, "ParameterMapping").ok_or_else(|| {
                cx.err(m, "<ssd:ParameterMapping> has neither a source nor an inline <ssm:ParameterMapping>")
            })?;
            Ok(Mapping { file: cx.file.to_string(), entries: mapping_entries(cx, inline)? })
        }
    }
}

/// Reads an `.ssm` parameter mapping.
fn parse_ssm(text: &str, file: &str) -> Result<Mapping, SspError> {
    let doc = xml(text, file)?;
    let cx = Ctx { file, text, root: Path::new("") };
    let top = cx.root_element(&doc, "ssm:ParameterMapping")?;
    Ok(Mapping { file: file.to_string(), entries: mapping_entries(&cx, top)? })
}

fn mapping_entries(cx: &Ctx, pm: Node) -> Result<Vec<MappingEntry>, SspError> {
    let mut out = Vec::new();
    for e in children(pm, "MappingEntry") {
        let source = cx.attr(e, "source")?.to_string();
        let target = cx.attr(e, "target")?.to_string();
        if source.is_empty() || target.is_empty() {
            return Err(cx.err(
                e,
                format!("mapping entry '{source}' → '{target}': source and target must both name a parameter"),
            ));
        }
        let mut transform = None;
        for t in e.children().filter(|n| n.is_element()) {
            match t.tag_name().name() {
                "LinearTransformation" => transform = Some(linear(cx, t)?),
                "BooleanMappingTransformation"
                | "IntegerMappingTransformation"
                | "EnumerationMappingTransformation" => {
                    return Err(cx.err(
                        t,
                        format!("mapping entry '{source}' → '{target}': <{}> is not supported", t.tag_name().name()),
                    ))
                }
                _ => {}
            }
        }
        out.push(MappingEntry { source, target, transform, line: cx.text_pos(e) });
    }
    Ok(out)
}

/// Reads an `.ssv` parameter set.
pub(crate) fn parse_ssv(text: &str, file: &str) -> Result<Vec<(String, StartValue)>, SspError> {
    let doc = xml(text, file)?;
    let cx = Ctx { file, text, root: Path::new("") };
    let top = cx.root_element(&doc, "ssv:ParameterSet")?;
    parameter_set(&cx, top)
}

fn parameter_set(cx: &Ctx, ps: Node) -> Result<Vec<(String, StartValue)>, SspError> {
    let mut out = Vec::new();
    let Some(params) = child(ps, "Parameters") else { return Ok(out) };
    for p in children(params, "Parameter") {
        let name = cx.attr(p, "name")?.to_string();
        let v = p
            .children()
            .find(|n| n.is_element())
            .ok_or_else(|| cx.err(p, format!("parameter '{name}' has no value element")))?;
        let value = cx.attr(v, "value");
        let val = match v.tag_name().name() {
            "Real" => StartValue::Real(cx.number(v, "value", value?)?),
            "Integer" | "Enumeration" if v.tag_name().name() == "Integer" => {
                let s = value?;
                StartValue::Integer(
                    s.trim().parse().map_err(|_| cx.err(v, format!("parameter '{name}': '{s}' is not an Integer")))?,
                )
            }
            "Boolean" => match value?.trim() {
                "true" | "1" => StartValue::Boolean(true),
                "false" | "0" => StartValue::Boolean(false),
                s => return Err(cx.err(v, format!("parameter '{name}': '{s}' is not a Boolean"))),
            },
            "String" => StartValue::String(value?.to_string()),
            other => return Err(cx.err(v, format!("parameter '{name}': <{other}> values are not supported"))),
        };
        out.push((name, val));
    }
    Ok(out)
}
