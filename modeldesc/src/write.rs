//! Writer: the XSD's element order, two-space indentation, one element per line. Numbers are written in Rust's
//! shortest round-trip form so `parse(to_xml(md)) == md` holds exactly.
use crate::*;
use std::fmt::Write as _;

impl ModelDescription {
    /// The description as a UTF-8 `modelDescription.xml` document.
    pub fn to_xml(&self) -> String {
        let mut w = XmlWriter::default();
        w.out.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
        let mut root = w.open("fmiModelDescription");
        root.attr("fmiVersion", &self.fmi_version)
            .attr("modelName", &self.model_name)
            .attr("guid", &self.guid)
            .opt("description", self.description.as_deref())
            .opt("author", self.author.as_deref())
            .opt("version", self.version.as_deref())
            .opt("copyright", self.copyright.as_deref())
            .opt("license", self.license.as_deref())
            .opt("generationTool", self.generation_tool.as_deref())
            .opt("generationDateAndTime", self.generation_date_and_time.as_deref())
            .opt("variableNamingConvention", self.variable_naming_convention.map(|n| n.as_str()))
            .opt_num("numberOfEventIndicators", self.number_of_event_indicators);
        root.start();

        if let Some(me) = &self.model_exchange {
            let mut e = w.open("ModelExchange");
            for (k, v) in &me.attributes {
                e.attr(k, v);
            }
            source_files(e, &me.source_files);
        }
        if let Some(cs) = &self.co_simulation {
            let mut e = w.open("CoSimulation");
            e.attr("modelIdentifier", &cs.model_identifier)
                .opt_bool("needsExecutionTool", cs.needs_execution_tool)
                .opt_bool("canHandleVariableCommunicationStepSize", cs.can_handle_variable_communication_step_size)
                .opt_bool("canInterpolateInputs", cs.can_interpolate_inputs)
                .opt_num("maxOutputDerivativeOrder", cs.max_output_derivative_order)
                .opt_bool("canRunAsynchronuously", cs.can_run_asynchronuously)
                .opt_bool("canBeInstantiatedOnlyOncePerProcess", cs.can_be_instantiated_only_once_per_process)
                .opt_bool("canNotUseMemoryManagementFunctions", cs.can_not_use_memory_management_functions)
                .opt_bool("canGetAndSetFMUstate", cs.can_get_and_set_fmu_state)
                .opt_bool("canSerializeFMUstate", cs.can_serialize_fmu_state)
                .opt_bool("providesDirectionalDerivative", cs.provides_directional_derivative);
            source_files(e, &cs.source_files);
        }
        if !self.unit_definitions.is_empty() {
            w.open("UnitDefinitions").start();
            for u in &self.unit_definitions {
                let mut e = w.open("Unit");
                e.attr("name", &u.name);
                if u.base_unit.is_none() && u.display_units.is_empty() {
                    e.empty();
                    continue;
                }
                e.start();
                if let Some(b) = &u.base_unit {
                    let mut e = w.open("BaseUnit");
                    e.opt_num("kg", b.kg)
                        .opt_num("m", b.m)
                        .opt_num("s", b.s)
                        .opt_num("A", b.a)
                        .opt_num("K", b.k)
                        .opt_num("mol", b.mol)
                        .opt_num("cd", b.cd)
                        .opt_num("rad", b.rad)
                        .opt_f64("factor", b.factor)
                        .opt_f64("offset", b.offset);
                    e.empty();
                }
                for d in &u.display_units {
                    let mut e = w.open("DisplayUnit");
                    e.attr("name", &d.name).opt_f64("factor", d.factor).opt_f64("offset", d.offset);
                    e.empty();
                }
                w.close("Unit");
            }
            w.close("UnitDefinitions");
        }
        if !self.type_definitions.is_empty() {
            w.open("TypeDefinitions").start();
            for t in &self.type_definitions {
                let mut e = w.open("SimpleType");
                e.attr("name", &t.name).opt("description", t.description.as_deref());
                e.start();
                match &t.kind {
                    TypeKind::Real(r) => {
                        let mut e = w.open("Real");
                        real_attrs(&mut e, r);
                        e.empty();
                    }
                    TypeKind::Integer(i) => {
                        let mut e = w.open("Integer");
                        integer_attrs(&mut e, i);
                        e.empty();
                    }
                    TypeKind::Boolean => w.open("Boolean").empty(),
                    TypeKind::String => w.open("String").empty(),
                    TypeKind::Enumeration(en) => {
                        let mut e = w.open("Enumeration");
                        e.opt("quantity", en.quantity.as_deref());
                        if en.items.is_empty() {
                            e.empty();
                        } else {
                            e.start();
                            for it in &en.items {
                                let mut e = w.open("Item");
                                e.attr("name", &it.name)
                                    .attr("value", &it.value.to_string())
                                    .opt("description", it.description.as_deref());
                                e.empty();
                            }
                            w.close("Enumeration");
                        }
                    }
                }
                w.close("SimpleType");
            }
            w.close("TypeDefinitions");
        }
        if !self.log_categories.is_empty() {
            w.open("LogCategories").start();
            for c in &self.log_categories {
                let mut e = w.open("Category");
                e.attr("name", &c.name).opt("description", c.description.as_deref());
                e.empty();
            }
            w.close("LogCategories");
        }
        if let Some(d) = &self.default_experiment {
            let mut e = w.open("DefaultExperiment");
            e.opt_f64("startTime", d.start_time)
                .opt_f64("stopTime", d.stop_time)
                .opt_f64("tolerance", d.tolerance)
                .opt_f64("stepSize", d.step_size);
            e.empty();
        }
        if !self.vendor_annotations.is_empty() {
            w.open("VendorAnnotations").start();
            tools(&mut w, &self.vendor_annotations);
            w.close("VendorAnnotations");
        }

        w.open("ModelVariables").start();
        for (i, v) in self.model_variables.iter().enumerate() {
            w.line(&format!("<!-- Index {} -->", i + 1));
            variable(&mut w, v);
        }
        w.close("ModelVariables");

        let ms = &self.model_structure;
        w.open("ModelStructure").start();
        for (name, list) in
            [("Outputs", &ms.outputs), ("Derivatives", &ms.derivatives), ("InitialUnknowns", &ms.initial_unknowns)]
        {
            if list.is_empty() {
                continue; // the XSD requires at least one <Unknown> in a present list
            }
            w.open(name).start();
            for u in list {
                let mut e = w.open("Unknown");
                e.attr("index", &u.index.to_string());
                if let Some(d) = &u.dependencies {
                    e.attr("dependencies", &join(d.iter().map(|x| x.to_string())));
                }
                if let Some(k) = &u.dependencies_kind {
                    e.attr("dependenciesKind", &join(k.iter().map(|x| x.as_str().to_string())));
                }
                e.empty();
            }
            w.close(name);
        }
        w.close("ModelStructure");
        w.close("fmiModelDescription");
        w.out
    }
}

fn join(it: impl Iterator<Item = String>) -> String {
    it.collect::<Vec<_>>().join(" ")
}

fn source_files(mut e: Open<'_>, files: &[String]) {
    if files.is_empty() {
        e.empty();
        return;
    }
    let name = e.name;
    e.start();
    let w = &mut *e.w;
    w.open("SourceFiles").start();
    for f in files {
        let mut e = w.open("File");
        e.attr("name", f);
        e.empty();
    }
    w.close("SourceFiles");
    w.close(name);
}

fn tools(w: &mut XmlWriter, tools: &[ToolAnnotation]) {
    for t in tools {
        let mut e = w.open("Tool");
        e.attr("name", &t.name);
        if t.content.is_empty() {
            e.empty();
        } else {
            // Inner XML is written back verbatim, so a tool's annotation survives a round trip unchanged.
            let _ = write!(e.w.out, "{}{}>{}</Tool>\n", e.w.indent_str(), e.head, t.content);
        }
    }
}

fn real_attrs(e: &mut Open<'_>, r: &RealType) {
    e.opt("quantity", r.quantity.as_deref())
        .opt("unit", r.unit.as_deref())
        .opt("displayUnit", r.display_unit.as_deref())
        .opt_bool("relativeQuantity", r.relative_quantity)
        .opt_f64("min", r.min)
        .opt_f64("max", r.max)
        .opt_f64("nominal", r.nominal)
        .opt_bool("unbounded", r.unbounded);
}

fn integer_attrs(e: &mut Open<'_>, i: &IntegerType) {
    e.opt("quantity", i.quantity.as_deref()).opt_num("min", i.min).opt_num("max", i.max);
}

fn variable(w: &mut XmlWriter, v: &ScalarVariable) {
    let mut e = w.open("ScalarVariable");
    e.attr("name", &v.name)
        .attr("valueReference", &v.value_reference.to_string())
        .opt("description", v.description.as_deref())
        .opt("causality", v.causality.map(|c| c.as_str()))
        .opt("variability", v.variability.map(|c| c.as_str()))
        .opt("initial", v.initial.map(|c| c.as_str()))
        .opt_bool("canHandleMultipleSetPerTimeInstant", v.can_handle_multiple_set_per_time_instant);
    e.start();
    match &v.value {
        VariableValue::Real(r) => {
            let mut e = w.open("Real");
            e.opt("declaredType", r.declared_type.as_deref());
            real_attrs(&mut e, &r.attrs);
            e.opt_f64("start", r.start).opt_num("derivative", r.derivative).opt_bool("reinit", r.reinit);
            e.empty();
        }
        VariableValue::Integer(i) => {
            let mut e = w.open("Integer");
            e.opt("declaredType", i.declared_type.as_deref());
            integer_attrs(&mut e, &i.attrs);
            e.opt_num("start", i.start);
            e.empty();
        }
        VariableValue::Boolean(b) => {
            let mut e = w.open("Boolean");
            e.opt("declaredType", b.declared_type.as_deref()).opt_bool("start", b.start);
            e.empty();
        }
        VariableValue::String(s) => {
            let mut e = w.open("String");
            e.opt("declaredType", s.declared_type.as_deref()).opt("start", s.start.as_deref());
            e.empty();
        }
        VariableValue::Enumeration(en) => {
            let mut e = w.open("Enumeration");
            e.attr("declaredType", &en.declared_type)
                .opt("quantity", en.quantity.as_deref())
                .opt_num("min", en.min)
                .opt_num("max", en.max)
                .opt_num("start", en.start);
            e.empty();
        }
    }
    if !v.annotations.is_empty() {
        w.open("Annotations").start();
        tools(w, &v.annotations);
        w.close("Annotations");
    }
    w.close("ScalarVariable");
}

/// xs:double text for an f64: shortest round-trip digits; the XSD's INF / -INF / NaN for the specials.
pub(crate) fn fmt_f64(x: f64) -> String {
    if x.is_nan() {
        "NaN".into()
    } else if x == f64::INFINITY {
        "INF".into()
    } else if x == f64::NEG_INFINITY {
        "-INF".into()
    } else {
        format!("{x:?}")
    }
}

/// Escapes text for a double-quoted attribute; CR, LF and TAB become character references so attribute-value
/// normalisation does not turn them into spaces.
fn escape_attr(s: &str, out: &mut String) {
    for ch in s.chars() {
        match ch {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\n' => out.push_str("&#10;"),
            '\r' => out.push_str("&#13;"),
            '\t' => out.push_str("&#9;"),
            c => out.push(c),
        }
    }
}

#[derive(Default)]
struct XmlWriter {
    out: String,
    depth: usize,
}

impl XmlWriter {
    fn indent_str(&self) -> String {
        "  ".repeat(self.depth)
    }
    fn line(&mut self, s: &str) {
        let ind = self.indent_str();
        self.out.push_str(&ind);
        self.out.push_str(s);
        self.out.push('\n');
    }
    fn open(&mut self, name: &'static str) -> Open<'_> {
        let head = format!("<{name}");
        Open { w: self, name, head }
    }
    fn close(&mut self, name: &str) {
        self.depth -= 1;
        self.line(&format!("</{name}>"));
    }
}

/// An element whose start tag is being assembled; finish it with `start()` (children follow, then
/// `XmlWriter::close(name)`) or `empty()`.
struct Open<'a> {
    w: &'a mut XmlWriter,
    name: &'static str,
    head: String,
}

impl Open<'_> {
    fn attr(&mut self, k: &str, v: &str) -> &mut Self {
        self.head.push(' ');
        self.head.push_str(k);
        self.head.push_str("=\"");
        escape_attr(v, &mut self.head);
        self.head.push('"');
        self
    }
    fn opt(&mut self, k: &str, v: Option<&str>) -> &mut Self {
        if let Some(v) = v {
            self.attr(k, v);
        }
        self
    }
    fn opt_bool(&mut self, k: &str, v: Option<bool>) -> &mut Self {
        self.opt(k, v.map(|b| if b { "true" } else { "false" }))
    }
    fn opt_num<T: ToString>(&mut self, k: &str, v: Option<T>) -> &mut Self {
        if let Some(v) = v {
            self.attr(k, &v.to_string());
        }
        self
    }
    fn opt_f64(&mut self, k: &str, v: Option<f64>) -> &mut Self {
        if let Some(v) = v {
            self.attr(k, &fmt_f64(v));
        }
        self
    }
    fn start(&mut self) {
        let line = format!("{}>", self.head);
        self.w.line(&line);
        self.w.depth += 1;
    }
    fn empty(&mut self) {
        let line = format!("{}/>", self.head);
        self.w.line(&line);
    }
}
