//! Reader built on `roxmltree`: accepts every valid FMI 2.0 file (unknown attributes and elements from newer or
//! vendor schemas are ignored, Model Exchange is kept uninterpreted) and reports the line and column of anything it
//! cannot read. The spec's semantic rules are not applied here; call [`ModelDescription::check`] for those.
use crate::*;
use roxmltree::{Document, Node};

/// Why a modelDescription.xml could not be read, and where (1-based line and column; 0 when not known).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("modelDescription.xml line {line}, column {column}: {message}")]
pub struct ReadError {
    pub line: u32,
    pub column: u32,
    pub message: String,
}

type Result<T> = std::result::Result<T, ReadError>;

impl ModelDescription {
    /// Parses a modelDescription.xml document.
    pub fn parse(xml: &str) -> Result<Self> {
        let xml = xml.strip_prefix('\u{feff}').unwrap_or(xml);
        let doc = Document::parse(xml).map_err(|e| {
            let (line, column) = match e {
                // roxmltree places an early end of file at 1:1; the end of the text is where it was noticed.
                roxmltree::Error::UnexpectedEndOfStream => end_position(xml),
                _ => (e.pos().row, e.pos().col),
            };
            ReadError { line, column, message: format!("malformed XML: {e}") }
        })?;
        Reader { doc: &doc, xml }.model_description()
    }

    /// Parses a modelDescription.xml from bytes (must be UTF-8, as the standard requires).
    pub fn parse_bytes(bytes: &[u8]) -> Result<Self> {
        match std::str::from_utf8(bytes) {
            Ok(s) => Self::parse(s),
            Err(e) => {
                let good = &bytes[..e.valid_up_to()];
                let line = good.iter().filter(|&&b| b == b'\n').count() as u32 + 1;
                let col = (good.len() - good.iter().rposition(|&b| b == b'\n').map_or(0, |p| p + 1)) as u32 + 1;
                Err(ReadError { line, column: col, message: "the file is not valid UTF-8".into() })
            }
        }
    }
}

struct Reader<'d, 'x> {
    doc: &'d Document<'x>,
    xml: &'x str,
}

impl<'d, 'x> Reader<'d, 'x> {
    fn err(&self, node: Node, message: impl Into<String>) -> ReadError {
        let p = self.doc.text_pos_at(node.range().start);
        ReadError { line: p.row, column: p.col, message: message.into() }
    }

    fn req<'a>(&self, node: Node<'a, 'x>, name: &str) -> Result<&'a str> {
        node.attribute(name)
            .ok_or_else(|| self.err(node, format!("<{}> lacks the required attribute {name}", node.tag_name().name())))
    }

    fn opt_string(&self, node: Node, name: &str) -> Option<String> {
        node.attribute(name).map(str::to_owned)
    }

    fn parse_attr<T>(&self, node: Node, name: &str, what: &str, f: impl Fn(&str) -> Option<T>) -> Result<Option<T>> {
        match node.attribute(name) {
            None => Ok(None),
            Some(s) => f(s.trim()).map(Some).ok_or_else(|| {
                self.err(node, format!("<{}> attribute {name}=\"{s}\" is not a valid {what}", node.tag_name().name()))
            }),
        }
    }
    fn opt_bool(&self, node: Node, name: &str) -> Result<Option<bool>> {
        self.parse_attr(node, name, "xs:boolean", parse_bool)
    }
    fn opt_f64(&self, node: Node, name: &str) -> Result<Option<f64>> {
        self.parse_attr(node, name, "xs:double", parse_f64)
    }
    fn opt_i32(&self, node: Node, name: &str) -> Result<Option<i32>> {
        self.parse_attr(node, name, "xs:int", |s| s.parse().ok())
    }
    fn opt_u32(&self, node: Node, name: &str) -> Result<Option<u32>> {
        self.parse_attr(node, name, "xs:unsignedInt", |s| s.parse().ok())
    }
    fn req_u32(&self, node: Node, name: &str) -> Result<u32> {
        self.req(node, name)?;
        Ok(self.opt_u32(node, name)?.expect("attribute checked present"))
    }
    fn enum_attr<T>(&self, node: Node, name: &str, f: impl Fn(&str) -> Option<T>, allowed: &str) -> Result<Option<T>> {
        match node.attribute(name) {
            None => Ok(None),
            Some(s) => {
                f(s.trim()).map(Some).ok_or_else(|| self.err(node, format!("{name}=\"{s}\" is not one of {allowed}")))
            }
        }
    }

    fn model_description(&self) -> Result<ModelDescription> {
        let root = self.doc.root_element();
        if root.tag_name().name() != "fmiModelDescription" {
            return Err(self.err(
                root,
                format!("the root element is <{}>, expected <fmiModelDescription>", root.tag_name().name()),
            ));
        }
        let fmi_version = self.req(root, "fmiVersion")?.to_owned();
        if !(fmi_version == "2.0" || fmi_version.starts_with("2.0.")) {
            return Err(self.err(root, format!("fmiVersion=\"{fmi_version}\": this reader is for FMI 2.0")));
        }
        let mut md = ModelDescription {
            fmi_version,
            model_name: self.req(root, "modelName")?.to_owned(),
            guid: self.req(root, "guid")?.to_owned(),
            description: self.opt_string(root, "description"),
            author: self.opt_string(root, "author"),
            version: self.opt_string(root, "version"),
            copyright: self.opt_string(root, "copyright"),
            license: self.opt_string(root, "license"),
            generation_tool: self.opt_string(root, "generationTool"),
            generation_date_and_time: self.opt_string(root, "generationDateAndTime"),
            variable_naming_convention: self.enum_attr(
                root,
                "variableNamingConvention",
                |s| match s {
                    "flat" => Some(NamingConvention::Flat),
                    "structured" => Some(NamingConvention::Structured),
                    _ => None,
                },
                "flat, structured",
            )?,
            number_of_event_indicators: self.opt_u32(root, "numberOfEventIndicators")?,
            ..Default::default()
        };
        let mut saw_variables = false;
        let mut saw_structure = false;
        for child in root.children().filter(Node::is_element) {
            match child.tag_name().name() {
                "ModelExchange" => md.model_exchange = Some(self.model_exchange(child)?),
                "CoSimulation" => md.co_simulation = Some(self.co_simulation(child)?),
                "UnitDefinitions" => {
                    for u in elements(child, "Unit") {
                        md.unit_definitions.push(self.unit(u)?);
                    }
                }
                "TypeDefinitions" => {
                    for t in elements(child, "SimpleType") {
                        md.type_definitions.push(self.simple_type(t)?);
                    }
                }
                "LogCategories" => {
                    for c in elements(child, "Category") {
                        md.log_categories.push(LogCategory {
                            name: self.req(c, "name")?.to_owned(),
                            description: self.opt_string(c, "description"),
                        });
                    }
                }
                "DefaultExperiment" => {
                    md.default_experiment = Some(DefaultExperiment {
                        start_time: self.opt_f64(child, "startTime")?,
                        stop_time: self.opt_f64(child, "stopTime")?,
                        tolerance: self.opt_f64(child, "tolerance")?,
                        step_size: self.opt_f64(child, "stepSize")?,
                    })
                }
                "VendorAnnotations" => md.vendor_annotations = self.tools(child)?,
                "ModelVariables" => {
                    saw_variables = true;
                    for v in elements(child, "ScalarVariable") {
                        md.model_variables.push(self.variable(v)?);
                    }
                }
                "ModelStructure" => {
                    saw_structure = true;
                    md.model_structure = self.structure(child)?;
                }
                _ => {} // unknown elements (newer schema, vendor extensions) are ignored
            }
        }
        if !saw_variables {
            return Err(self.err(root, "<ModelVariables> is missing"));
        }
        if !saw_structure {
            return Err(self.err(root, "<ModelStructure> is missing"));
        }
        Ok(md)
    }

    fn source_files(&self, node: Node) -> Result<Vec<String>> {
        let mut files = Vec::new();
        for sf in elements(node, "SourceFiles") {
            for f in elements(sf, "File") {
                files.push(self.req(f, "name")?.to_owned());
            }
        }
        Ok(files)
    }

    fn model_exchange(&self, node: Node) -> Result<ModelExchange> {
        self.req(node, "modelIdentifier")?;
        Ok(ModelExchange {
            attributes: node.attributes().map(|a| (a.name().to_owned(), a.value().to_owned())).collect(),
            source_files: self.source_files(node)?,
        })
    }

    fn co_simulation(&self, n: Node) -> Result<CoSimulation> {
        Ok(CoSimulation {
            model_identifier: self.req(n, "modelIdentifier")?.to_owned(),
            needs_execution_tool: self.opt_bool(n, "needsExecutionTool")?,
            can_be_instantiated_only_once_per_process: self.opt_bool(n, "canBeInstantiatedOnlyOncePerProcess")?,
            can_not_use_memory_management_functions: self.opt_bool(n, "canNotUseMemoryManagementFunctions")?,
            can_get_and_set_fmu_state: self.opt_bool(n, "canGetAndSetFMUstate")?,
            can_serialize_fmu_state: self.opt_bool(n, "canSerializeFMUstate")?,
            provides_directional_derivative: self.opt_bool(n, "providesDirectionalDerivative")?,
            can_handle_variable_communication_step_size: self.opt_bool(n, "canHandleVariableCommunicationStepSize")?,
            can_interpolate_inputs: self.opt_bool(n, "canInterpolateInputs")?,
            max_output_derivative_order: self.opt_u32(n, "maxOutputDerivativeOrder")?,
            can_run_asynchronuously: self.opt_bool(n, "canRunAsynchronuously")?,
            source_files: self.source_files(n)?,
        })
    }

    fn unit(&self, n: Node) -> Result<Unit> {
        let mut u = Unit { name: self.req(n, "name")?.to_owned(), ..Default::default() };
        for c in n.children().filter(Node::is_element) {
            match c.tag_name().name() {
                "BaseUnit" => {
                    u.base_unit = Some(BaseUnit {
                        kg: self.opt_i32(c, "kg")?,
                        m: self.opt_i32(c, "m")?,
                        s: self.opt_i32(c, "s")?,
                        a: self.opt_i32(c, "A")?,
                        k: self.opt_i32(c, "K")?,
                        mol: self.opt_i32(c, "mol")?,
                        cd: self.opt_i32(c, "cd")?,
                        rad: self.opt_i32(c, "rad")?,
                        factor: self.opt_f64(c, "factor")?,
                        offset: self.opt_f64(c, "offset")?,
                    })
                }
                "DisplayUnit" => u.display_units.push(DisplayUnit {
                    name: self.req(c, "name")?.to_owned(),
                    factor: self.opt_f64(c, "factor")?,
                    offset: self.opt_f64(c, "offset")?,
                }),
                _ => {}
            }
        }
        Ok(u)
    }

    fn real_type(&self, n: Node) -> Result<RealType> {
        Ok(RealType {
            quantity: self.opt_string(n, "quantity"),
            unit: self.opt_string(n, "unit"),
            display_unit: self.opt_string(n, "displayUnit"),
            relative_quantity: self.opt_bool(n, "relativeQuantity")?,
            min: self.opt_f64(n, "min")?,
            max: self.opt_f64(n, "max")?,
            nominal: self.opt_f64(n, "nominal")?,
            unbounded: self.opt_bool(n, "unbounded")?,
        })
    }

    fn integer_type(&self, n: Node) -> Result<IntegerType> {
        Ok(IntegerType {
            quantity: self.opt_string(n, "quantity"),
            min: self.opt_i32(n, "min")?,
            max: self.opt_i32(n, "max")?,
        })
    }

    fn type_element<'a>(&self, n: Node<'a, 'x>) -> Result<Node<'a, 'x>> {
        n.children()
            .filter(Node::is_element)
            .find(|c| matches!(c.tag_name().name(), "Real" | "Integer" | "Boolean" | "String" | "Enumeration"))
            .ok_or_else(|| {
                self.err(
                    n,
                    format!(
                        "<{}> has none of <Real>, <Integer>, <Boolean>, <String>, <Enumeration>",
                        n.tag_name().name()
                    ),
                )
            })
    }

    fn simple_type(&self, n: Node) -> Result<SimpleType> {
        let name = self.req(n, "name")?.to_owned();
        let t = self.type_element(n)?;
        let kind = match t.tag_name().name() {
            "Real" => TypeKind::Real(self.real_type(t)?),
            "Integer" => TypeKind::Integer(self.integer_type(t)?),
            "Boolean" => TypeKind::Boolean,
            "String" => TypeKind::String,
            _ => {
                let mut items = Vec::new();
                for it in elements(t, "Item") {
                    self.req(it, "value")?;
                    items.push(EnumerationItem {
                        name: self.req(it, "name")?.to_owned(),
                        value: self.opt_i32(it, "value")?.expect("checked present"),
                        description: self.opt_string(it, "description"),
                    });
                }
                TypeKind::Enumeration(EnumerationType { quantity: self.opt_string(t, "quantity"), items })
            }
        };
        Ok(SimpleType { name, description: self.opt_string(n, "description"), kind })
    }

    fn tools(&self, n: Node) -> Result<Vec<ToolAnnotation>> {
        let mut out = Vec::new();
        for t in elements(n, "Tool") {
            let content = match (t.first_child(), t.last_child()) {
                (Some(a), Some(b)) => self.xml[a.range().start..b.range().end].to_owned(),
                _ => String::new(),
            };
            out.push(ToolAnnotation { name: self.req(t, "name")?.to_owned(), content });
        }
        Ok(out)
    }

    fn variable(&self, n: Node) -> Result<ScalarVariable> {
        let name = self.req(n, "name")?.to_owned();
        let value_reference = self.req_u32(n, "valueReference")?;
        let causality = self.enum_attr(
            n,
            "causality",
            |s| Causality::ALL.into_iter().find(|c| c.as_str() == s),
            "parameter, calculatedParameter, input, output, local, independent",
        )?;
        let variability = self.enum_attr(
            n,
            "variability",
            |s| Variability::ALL.into_iter().find(|c| c.as_str() == s),
            "constant, fixed, tunable, discrete, continuous",
        )?;
        let initial = self.enum_attr(
            n,
            "initial",
            |s| [Initial::Exact, Initial::Approx, Initial::Calculated].into_iter().find(|c| c.as_str() == s),
            "exact, approx, calculated",
        )?;
        let t = self.type_element(n)?;
        let declared_type = self.opt_string(t, "declaredType");
        let value = match t.tag_name().name() {
            "Real" => VariableValue::Real(RealVariable {
                declared_type,
                attrs: self.real_type(t)?,
                start: self.opt_f64(t, "start")?,
                derivative: self.opt_u32(t, "derivative")?,
                reinit: self.opt_bool(t, "reinit")?,
            }),
            "Integer" => VariableValue::Integer(IntegerVariable {
                declared_type,
                attrs: self.integer_type(t)?,
                start: self.opt_i32(t, "start")?,
            }),
            "Boolean" => VariableValue::Boolean(BooleanVariable { declared_type, start: self.opt_bool(t, "start")? }),
            "String" => VariableValue::String(StringVariable { declared_type, start: self.opt_string(t, "start") }),
            _ => VariableValue::Enumeration(EnumerationVariable {
                declared_type: self.req(t, "declaredType")?.to_owned(),
                quantity: self.opt_string(t, "quantity"),
                min: self.opt_i32(t, "min")?,
                max: self.opt_i32(t, "max")?,
                start: self.opt_i32(t, "start")?,
            }),
        };
        let mut annotations = Vec::new();
        for a in elements(n, "Annotations") {
            annotations.extend(self.tools(a)?);
        }
        Ok(ScalarVariable {
            name,
            value_reference,
            description: self.opt_string(n, "description"),
            causality,
            variability,
            initial,
            can_handle_multiple_set_per_time_instant: self.opt_bool(n, "canHandleMultipleSetPerTimeInstant")?,
            value,
            annotations,
        })
    }

    fn structure(&self, n: Node) -> Result<ModelStructure> {
        let mut ms = ModelStructure::default();
        for c in n.children().filter(Node::is_element) {
            let list = match c.tag_name().name() {
                "Outputs" => &mut ms.outputs,
                "Derivatives" => &mut ms.derivatives,
                "InitialUnknowns" => &mut ms.initial_unknowns,
                _ => continue,
            };
            for u in elements(c, "Unknown") {
                list.push(self.unknown(u)?);
            }
        }
        Ok(ms)
    }

    fn unknown(&self, n: Node) -> Result<Unknown> {
        let index = self.req_u32(n, "index")?;
        let dependencies = match n.attribute("dependencies") {
            None => None,
            Some(s) => Some(
                s.split_ascii_whitespace()
                    .map(|t| {
                        t.parse::<u32>()
                            .map_err(|_| self.err(n, format!("dependencies entry \"{t}\" is not an unsigned integer")))
                    })
                    .collect::<Result<Vec<_>>>()?,
            ),
        };
        let dependencies_kind = match n.attribute("dependenciesKind") {
            None => None,
            Some(s) => Some(
                s.split_ascii_whitespace()
                    .map(|t| {
                        parse_dependency_kind(t).ok_or_else(|| {
                            self.err(n, format!("dependenciesKind entry \"{t}\" is not one of dependent, constant, fixed, tunable, discrete"))
                        })
                    })
                    .collect::<Result<Vec<_>>>()?,
            ),
        };
        Ok(Unknown { index, dependencies, dependencies_kind })
    }
}

fn elements<'a, 'x: 'a>(n: Node<'a, 'x>, name: &'static str) -> impl Iterator<Item = Node<'a, 'x>> {
    n.children().filter(move |c| c.is_element() && c.tag_name().name() == name)
}

/// 1-based line and column just past the last character.
fn end_position(xml: &str) -> (u32, u32) {
    let line = xml.matches('\n').count() as u32 + 1;
    let col = xml.rsplit('\n').next().map_or(0, |l| l.chars().count()) as u32 + 1;
    (line, col)
}

fn parse_bool(s: &str) -> Option<bool> {
    match s {
        "true" | "1" => Some(true),
        "false" | "0" => Some(false),
        _ => None,
    }
}

/// xs:double: decimal or scientific notation, INF, -INF, +INF, NaN (Rust's own "inf"/"infinity" spellings are not
/// xs:double and are refused).
fn parse_f64(s: &str) -> Option<f64> {
    match s {
        "INF" | "+INF" => Some(f64::INFINITY),
        "-INF" => Some(f64::NEG_INFINITY),
        "NaN" => Some(f64::NAN),
        _ if s.bytes().all(|b| b.is_ascii_digit() || b"+-.eE".contains(&b)) && !s.is_empty() => s.parse().ok(),
        _ => None,
    }
}

fn parse_dependency_kind(s: &str) -> Option<DependencyKind> {
    use DependencyKind::*;
    [Dependent, Constant, Fixed, Tunable, Discrete].into_iter().find(|k| k.as_str() == s)
}
