//! The rules of the FMI 2.0 standard that the XSD cannot express (FMI 2.0.4, §2.2). Every violation names the rule
//! and, where there is one, the variable.
use crate::{
    BaseType, Causality, Initial, ModelDescription, NamingConvention, ScalarVariable, TypeKind, Unknown, Variability,
    VariableValue,
};
use std::collections::{HashMap, HashSet};
use std::fmt;

/// One rule of the standard. `name()` is the stable identifier printed in reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Rule {
    /// `fmiVersion` must be "2.0".
    FmiVersion,
    /// At least one of `<ModelExchange>` and `<CoSimulation>` must be present.
    MissingInterface,
    /// `modelIdentifier` must be usable as a C function-name prefix and a file name.
    ModelIdentifier,
    /// `<ModelVariables>` must hold at least one variable.
    NoVariables,
    /// Variable names are unique.
    DuplicateName,
    /// The name is legal for the `variableNamingConvention` (flat: no CR/LF/TAB; structured: the EBNF of §2.2.9).
    IllegalName,
    /// Only Real variables may have variability `continuous`.
    NonRealContinuous,
    /// The (causality, variability) pair is one of the table's allowed combinations.
    IllegalCausalityVariability,
    /// `initial` is allowed for this (causality, variability) and has one of the allowed values.
    IllegalInitial,
    /// A start value is required for inputs, parameters and `initial` = exact / approx.
    StartRequired,
    /// No start value with `initial` = calculated or causality independent.
    StartForbidden,
    /// At most one variable has causality `independent`, and it is a Real without start.
    Independent,
    /// `min <= max`, and `min <= start <= max`.
    Bounds,
    /// Units referenced by variables and types are defined in `<UnitDefinitions>`.
    UndefinedUnit,
    /// Display units referenced are defined under their unit.
    UndefinedDisplayUnit,
    /// Declared types are defined in `<TypeDefinitions>` and have the variable's base type.
    DeclaredType,
    /// Unit, type and log-category names are unique; enumeration item names and values are unique.
    DuplicateDefinition,
    /// `derivative` references a Real variable by a valid 1-based index, not itself.
    DerivativeIndex,
    /// `canHandleMultipleSetPerTimeInstant` only on inputs.
    MultipleSetNotInput,
    /// Indices in ModelStructure (unknowns and dependencies) reference existing variables.
    StructureIndex,
    /// ModelStructure/Outputs lists exactly the variables with causality output, once each.
    Outputs,
    /// ModelStructure/Derivatives lists only Reals with a `derivative` attribute, once each.
    Derivatives,
    /// ModelStructure/InitialUnknowns lists exactly the required set (§2.2.8), once each, in ascending order.
    InitialUnknowns,
    /// `dependenciesKind` only with `dependencies`, of equal length; output and derivative dependencies reference
    /// inputs, states, parameters or the independent variable.
    Dependencies,
    /// DefaultExperiment: `startTime <= stopTime`, positive tolerance and step size.
    DefaultExperiment,
}

impl Rule {
    pub fn name(self) -> &'static str {
        match self {
            Rule::FmiVersion => "fmi-version",
            Rule::MissingInterface => "missing-interface",
            Rule::ModelIdentifier => "model-identifier",
            Rule::NoVariables => "no-variables",
            Rule::DuplicateName => "duplicate-name",
            Rule::IllegalName => "illegal-name",
            Rule::NonRealContinuous => "non-real-continuous",
            Rule::IllegalCausalityVariability => "causality-variability",
            Rule::IllegalInitial => "initial",
            Rule::StartRequired => "start-required",
            Rule::StartForbidden => "start-forbidden",
            Rule::Independent => "independent",
            Rule::Bounds => "bounds",
            Rule::UndefinedUnit => "undefined-unit",
            Rule::UndefinedDisplayUnit => "undefined-display-unit",
            Rule::DeclaredType => "declared-type",
            Rule::DuplicateDefinition => "duplicate-definition",
            Rule::DerivativeIndex => "derivative-index",
            Rule::MultipleSetNotInput => "multiple-set-not-input",
            Rule::StructureIndex => "structure-index",
            Rule::Outputs => "outputs",
            Rule::Derivatives => "derivatives",
            Rule::InitialUnknowns => "initial-unknowns",
            Rule::Dependencies => "dependencies",
            Rule::DefaultExperiment => "default-experiment",
        }
    }
}

/// A broken rule: which, for which variable (if any), and why.
#[derive(Debug, Clone, PartialEq)]
pub struct Violation {
    pub rule: Rule,
    pub variable: Option<String>,
    pub message: String,
}

impl fmt::Display for Violation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.variable {
            Some(v) => write!(f, "[{}] variable \"{}\": {}", self.rule.name(), v, self.message),
            None => write!(f, "[{}] {}", self.rule.name(), self.message),
        }
    }
}

/// The default of `initial` for a (causality, variability) pair (FMI 2.0 §2.2.7); `None` where `initial` is not
/// allowed (inputs, independent) or the pair itself is illegal.
pub fn default_initial(c: Causality, v: Variability) -> Option<Initial> {
    allowed_initial(c, v).and_then(|set| set.first().copied())
}

/// Allowed `initial` values for a legal (causality, variability) pair, default first. `Some(&[])` means the pair
/// is legal but `initial` must be absent; `None` means the pair is illegal.
pub fn allowed_initial(c: Causality, v: Variability) -> Option<&'static [Initial]> {
    use Causality as C;
    use Initial::*;
    use Variability as V;
    const EXACT: &[Initial] = &[Exact];
    const CALC_APPROX: &[Initial] = &[Calculated, Approx];
    const ANY_CALC_FIRST: &[Initial] = &[Calculated, Exact, Approx];
    const NONE: &[Initial] = &[];
    Some(match (c, v) {
        (C::Parameter, V::Fixed | V::Tunable) => EXACT,
        (C::CalculatedParameter, V::Fixed | V::Tunable) => CALC_APPROX,
        (C::Input, V::Discrete | V::Continuous) => NONE,
        (C::Output, V::Constant) => EXACT,
        (C::Output, V::Discrete | V::Continuous) => ANY_CALC_FIRST,
        (C::Local, V::Constant) => EXACT,
        (C::Local, V::Fixed | V::Tunable) => CALC_APPROX,
        (C::Local, V::Discrete | V::Continuous) => ANY_CALC_FIRST,
        (C::Independent, V::Continuous) => NONE,
        _ => return None,
    })
}

struct Checker<'a> {
    md: &'a ModelDescription,
    out: Vec<Violation>,
}

impl Checker<'_> {
    fn push(&mut self, rule: Rule, variable: Option<&str>, message: String) {
        self.out.push(Violation { rule, variable: variable.map(str::to_owned), message });
    }
    fn var(&mut self, rule: Rule, v: &ScalarVariable, message: String) {
        self.push(rule, Some(&v.name), message);
    }
}

impl ModelDescription {
    /// Checks every rule; an empty list means the description is valid.
    pub fn check(&self) -> Vec<Violation> {
        let mut c = Checker { md: self, out: Vec::new() };
        c.root();
        c.definitions();
        c.variables();
        c.structure();
        c.out
    }
}

impl Checker<'_> {
    fn root(&mut self) {
        let md = self.md;
        if md.fmi_version != "2.0" {
            self.push(Rule::FmiVersion, None, format!("fmiVersion is \"{}\", must be \"2.0\"", md.fmi_version));
        }
        if md.model_exchange.is_none() && md.co_simulation.is_none() {
            self.push(Rule::MissingInterface, None, "neither <ModelExchange> nor <CoSimulation> is present".into());
        }
        let ids = md
            .co_simulation
            .as_ref()
            .map(|cs| cs.model_identifier.as_str())
            .into_iter()
            .chain(md.model_exchange.as_ref().and_then(|me| me.model_identifier()));
        let bad: Vec<String> = ids.filter(|id| !is_c_identifier(id)).map(str::to_owned).collect();
        for id in bad {
            self.push(Rule::ModelIdentifier, None, format!("modelIdentifier \"{id}\" is not a legal C identifier"));
        }
        if md.model_variables.is_empty() {
            self.push(Rule::NoVariables, None, "<ModelVariables> holds no variable".into());
        }
        if let Some(de) = &md.default_experiment {
            if let (Some(a), Some(b)) = (de.start_time, de.stop_time) {
                if a > b {
                    self.push(Rule::DefaultExperiment, None, format!("startTime {a} is after stopTime {b}"));
                }
            }
            for (name, v) in [("tolerance", de.tolerance), ("stepSize", de.step_size)] {
                if let Some(x) = v {
                    if !(x > 0.0) {
                        self.push(Rule::DefaultExperiment, None, format!("{name} {x} must be positive"));
                    }
                }
            }
        }
    }

    fn definitions(&mut self) {
        let md = self.md;
        let mut seen = HashSet::new();
        for u in &md.unit_definitions {
            if !seen.insert(u.name.as_str()) {
                self.push(Rule::DuplicateDefinition, None, format!("unit \"{}\" is defined twice", u.name));
            }
            let mut du_seen = HashSet::new();
            for du in &u.display_units {
                if !du_seen.insert(du.name.as_str()) {
                    self.push(
                        Rule::DuplicateDefinition,
                        None,
                        format!("display unit \"{}\" is defined twice under unit \"{}\"", du.name, u.name),
                    );
                }
            }
        }
        let mut seen = HashSet::new();
        for t in &md.type_definitions {
            if !seen.insert(t.name.as_str()) {
                self.push(Rule::DuplicateDefinition, None, format!("type \"{}\" is defined twice", t.name));
            }
            match &t.kind {
                TypeKind::Real(r) => {
                    let (unit, du) = (r.unit.clone(), r.display_unit.clone());
                    self.units(None, &format!("type \"{}\"", t.name), unit.as_deref(), du.as_deref());
                    if let (Some(a), Some(b)) = (r.min, r.max) {
                        if a > b {
                            self.push(Rule::Bounds, None, format!("type \"{}\": min {a} > max {b}", t.name));
                        }
                    }
                }
                TypeKind::Integer(i) => {
                    if let (Some(a), Some(b)) = (i.min, i.max) {
                        if a > b {
                            self.push(Rule::Bounds, None, format!("type \"{}\": min {a} > max {b}", t.name));
                        }
                    }
                }
                TypeKind::Enumeration(e) => {
                    let (mut names, mut values) = (HashSet::new(), HashSet::new());
                    for it in &e.items {
                        if !names.insert(it.name.as_str()) || !values.insert(it.value) {
                            self.push(
                                Rule::DuplicateDefinition,
                                None,
                                format!(
                                    "enumeration \"{}\": item \"{}\" = {} repeats a name or value",
                                    t.name, it.name, it.value
                                ),
                            );
                        }
                    }
                }
                TypeKind::Boolean | TypeKind::String => {}
            }
        }
        let mut seen = HashSet::new();
        for lc in &md.log_categories {
            if !seen.insert(lc.name.as_str()) {
                self.push(Rule::DuplicateDefinition, None, format!("log category \"{}\" is defined twice", lc.name));
            }
        }
    }

    /// Checks that `unit` (and `display_unit` under it) are defined.
    fn units(&mut self, var: Option<&str>, what: &str, unit: Option<&str>, display_unit: Option<&str>) {
        let Some(unit) = unit else {
            if let Some(du) = display_unit {
                self.push(
                    Rule::UndefinedDisplayUnit,
                    var,
                    format!("{what}: displayUnit \"{du}\" given without a unit"),
                );
            }
            return;
        };
        match self.md.unit_definitions.iter().find(|u| u.name == unit) {
            None => self.push(
                Rule::UndefinedUnit,
                var,
                format!("{what}: unit \"{unit}\" is not defined in <UnitDefinitions>"),
            ),
            Some(u) => {
                if let Some(du) = display_unit {
                    if !u.display_units.iter().any(|d| d.name == du) {
                        self.push(
                            Rule::UndefinedDisplayUnit,
                            var,
                            format!("{what}: display unit \"{du}\" is not defined under unit \"{unit}\""),
                        );
                    }
                }
            }
        }
    }

    fn variables(&mut self) {
        let md = self.md;
        let structured = md.variable_naming_convention == Some(NamingConvention::Structured);
        let mut names: HashMap<&str, usize> = HashMap::new();
        let mut independents = 0;
        for (i, v) in md.model_variables.iter().enumerate() {
            if let Some(first) = names.insert(v.name.as_str(), i + 1) {
                self.var(Rule::DuplicateName, v, format!("name repeats variable {first}; names must be unique"));
                names.insert(v.name.as_str(), first);
            }
            let name_problem = if structured { structured_name_error(&v.name) } else { flat_name_error(&v.name) };
            if let Some(p) = name_problem {
                self.var(Rule::IllegalName, v, p);
            }
            let (c, var) = (v.causality(), v.variability());
            let bt = v.value.base_type();
            if bt != BaseType::Real && var == Variability::Continuous {
                self.var(
                    Rule::NonRealContinuous,
                    v,
                    format!(
                        "a {} variable cannot be continuous (give variability=\"discrete\" or another)",
                        bt.as_str()
                    ),
                );
            }
            match allowed_initial(c, var) {
                None => self.var(
                    Rule::IllegalCausalityVariability,
                    v,
                    format!("causality=\"{}\" with variability=\"{}\" is not allowed", c.as_str(), var.as_str()),
                ),
                Some(allowed) => {
                    if let Some(ini) = v.initial {
                        if allowed.is_empty() {
                            self.var(
                                Rule::IllegalInitial,
                                v,
                                format!("initial is not allowed for causality=\"{}\"", c.as_str()),
                            );
                        } else if !allowed.contains(&ini) {
                            let list: Vec<&str> = allowed.iter().map(|a| a.as_str()).collect();
                            self.var(
                                Rule::IllegalInitial,
                                v,
                                format!(
                                    "initial=\"{}\" is not allowed with causality=\"{}\", variability=\"{}\" (allowed: {})",
                                    ini.as_str(),
                                    c.as_str(),
                                    var.as_str(),
                                    list.join(", ")
                                ),
                            );
                        }
                    }
                }
            }
            let eff = v.effective_initial();
            let has_start = v.value.has_start();
            let needs_start = c == Causality::Input || matches!(eff, Some(Initial::Exact | Initial::Approx));
            if needs_start && !has_start && allowed_initial(c, var).is_some() {
                self.var(
                    Rule::StartRequired,
                    v,
                    format!(
                        "a start value is required (causality=\"{}\", initial=\"{}\")",
                        c.as_str(),
                        eff.map_or("-", |i| i.as_str())
                    ),
                );
            }
            if has_start && eff == Some(Initial::Calculated) {
                self.var(Rule::StartForbidden, v, "initial=\"calculated\" must not have a start value".into());
            }
            if c == Causality::Independent {
                independents += 1;
                if has_start {
                    self.var(Rule::StartForbidden, v, "the independent variable must not have a start value".into());
                }
                if bt != BaseType::Real {
                    self.var(Rule::Independent, v, "the independent variable must be a Real".into());
                }
                if independents == 2 {
                    self.var(Rule::Independent, v, "more than one variable has causality=\"independent\"".into());
                }
            }
            if v.can_handle_multiple_set_per_time_instant.is_some() && c != Causality::Input {
                self.var(Rule::MultipleSetNotInput, v, "canHandleMultipleSetPerTimeInstant is only for inputs".into());
            }
            self.declared_type(v);
            self.variable_values(v);
        }
    }

    fn declared_type(&mut self, v: &ScalarVariable) {
        let Some(dt) = v.value.declared_type() else { return };
        match self.md.type_definitions.iter().find(|t| t.name == dt) {
            None => {
                self.var(Rule::DeclaredType, v, format!("declaredType \"{dt}\" is not defined in <TypeDefinitions>"))
            }
            Some(t) => {
                let tb = match t.kind {
                    TypeKind::Real(_) => BaseType::Real,
                    TypeKind::Integer(_) => BaseType::Integer,
                    TypeKind::Boolean => BaseType::Boolean,
                    TypeKind::String => BaseType::String,
                    TypeKind::Enumeration(_) => BaseType::Enumeration,
                };
                if tb != v.value.base_type() {
                    self.var(
                        Rule::DeclaredType,
                        v,
                        format!(
                            "declaredType \"{dt}\" is a {} type, the variable a {}",
                            tb.as_str(),
                            v.value.base_type().as_str()
                        ),
                    );
                }
            }
        }
    }

    fn variable_values(&mut self, v: &ScalarVariable) {
        let n = self.md.model_variables.len() as u32;
        match &v.value {
            VariableValue::Real(r) => {
                // A Real without its own unit takes the declared type's unit (and display unit).
                let ty = r.declared_type.as_deref().and_then(|d| self.md.type_definitions.iter().find(|t| t.name == d));
                let ty_real = ty.and_then(|t| if let TypeKind::Real(rt) = &t.kind { Some(rt) } else { None });
                let unit = r.attrs.unit.clone().or_else(|| ty_real.and_then(|t| t.unit.clone()));
                let du = r.attrs.display_unit.clone();
                if r.attrs.unit.is_some() || du.is_some() {
                    self.units(Some(&v.name), "variable", unit.as_deref(), du.as_deref());
                }
                let min = r.attrs.min.or(ty_real.and_then(|t| t.min));
                let max = r.attrs.max.or(ty_real.and_then(|t| t.max));
                self.bounds(v, min, max, r.start);
                if let Some(d) = r.derivative {
                    let own = self.md.model_variables.iter().position(|x| std::ptr::eq(x, v)).map(|i| i as u32 + 1);
                    if d == 0 || d > n {
                        self.var(Rule::DerivativeIndex, v, format!("derivative=\"{d}\" is not an index 1..={n}"));
                    } else if Some(d) == own {
                        self.var(
                            Rule::DerivativeIndex,
                            v,
                            format!("derivative=\"{d}\" references the variable itself"),
                        );
                    } else if self.md.variable_at(d).map(|x| x.value.base_type()) != Some(BaseType::Real) {
                        self.var(
                            Rule::DerivativeIndex,
                            v,
                            format!("derivative=\"{d}\" references a variable that is not a Real"),
                        );
                    }
                }
            }
            VariableValue::Integer(i) => {
                let f = |x: Option<i32>| x.map(f64::from);
                self.bounds(v, f(i.attrs.min), f(i.attrs.max), f(i.start));
            }
            VariableValue::Enumeration(e) => {
                let f = |x: Option<i32>| x.map(f64::from);
                self.bounds(v, f(e.min), f(e.max), f(e.start));
            }
            VariableValue::Boolean(_) | VariableValue::String(_) => {}
        }
    }

    fn bounds(&mut self, v: &ScalarVariable, min: Option<f64>, max: Option<f64>, start: Option<f64>) {
        if let (Some(a), Some(b)) = (min, max) {
            if a > b {
                self.var(Rule::Bounds, v, format!("min {a} > max {b}"));
            }
        }
        if let Some(s) = start {
            if min.is_some_and(|a| s < a) || max.is_some_and(|b| s > b) {
                self.var(Rule::Bounds, v, format!("start {s} outside [{}, {}]", fmt_opt(min), fmt_opt(max)));
            }
        }
    }

    fn structure(&mut self) {
        let md = self.md;
        let n = md.model_variables.len() as u32;
        let ms = &md.model_structure;
        let lists: [(&str, &Vec<Unknown>); 3] =
            [("Outputs", &ms.outputs), ("Derivatives", &ms.derivatives), ("InitialUnknowns", &ms.initial_unknowns)];
        let mut indices_ok = true;
        for (list, unknowns) in lists {
            for u in unknowns {
                if u.index == 0 || u.index > n {
                    indices_ok = false;
                    self.push(
                        Rule::StructureIndex,
                        None,
                        format!("{list}: Unknown index {} is not a variable index 1..={n}", u.index),
                    );
                }
                let name = md.variable_at(u.index).map(|v| v.name.clone());
                let name = name.as_deref();
                for &d in u.dependencies.iter().flatten() {
                    if d == 0 || d > n {
                        self.push(
                            Rule::StructureIndex,
                            name,
                            format!("{list}: dependency {d} is not a variable index 1..={n}"),
                        );
                    }
                }
                match (&u.dependencies, &u.dependencies_kind) {
                    (None, Some(_)) => {
                        self.push(Rule::Dependencies, name, format!("{list}: dependenciesKind without dependencies"))
                    }
                    (Some(d), Some(k)) if d.len() != k.len() => self.push(
                        Rule::Dependencies,
                        name,
                        format!("{list}: {} dependencies but {} dependenciesKind entries", d.len(), k.len()),
                    ),
                    _ => {}
                }
            }
        }
        if !indices_ok {
            return; // the set comparisons below would only repeat the index errors
        }
        let expected = crate::ModelStructure::derive(&md.model_variables);
        self.same_set(Rule::Outputs, "Outputs", &ms.outputs, &expected.outputs, "causality=\"output\"");
        // Derivatives: every listed entry is a Real with a derivative attribute. A variable with a derivative
        // attribute need not be listed (higher or input derivatives use the attribute too).
        let mut seen = HashSet::new();
        for u in &ms.derivatives {
            let v = md.variable_at(u.index).expect("indices checked above");
            let has = matches!(&v.value, VariableValue::Real(r) if r.derivative.is_some());
            if !seen.insert(u.index) {
                self.var(Rule::Derivatives, v, "listed twice in ModelStructure/Derivatives".into());
            } else if !has {
                self.var(
                    Rule::Derivatives,
                    v,
                    "listed in ModelStructure/Derivatives but has no derivative attribute".into(),
                );
            }
        }
        // InitialUnknowns are determined by the derivatives the file lists.
        let required =
            crate::structure::required_initial_unknowns(&md.model_variables, ms.derivatives.iter().map(|u| u.index));
        let required: Vec<Unknown> =
            required.into_iter().map(|index| Unknown { index, ..Default::default() }).collect();
        self.same_set(
            Rule::InitialUnknowns,
            "InitialUnknowns",
            &ms.initial_unknowns,
            &required,
            "the required set (outputs, calculated parameters, states and derivatives with initial approx/calculated)",
        );
        if ms.initial_unknowns.windows(2).any(|w| w[0].index >= w[1].index) {
            self.push(Rule::InitialUnknowns, None, "InitialUnknowns must be in ascending index order".into());
        }
        // Output and derivative dependencies may only be on inputs, states and the independent variable.
        let states: HashSet<u32> = md
            .model_variables
            .iter()
            .filter_map(|v| match &v.value {
                VariableValue::Real(r) => r.derivative,
                _ => None,
            })
            .collect();
        for (list, unknowns) in [("Outputs", &ms.outputs), ("Derivatives", &ms.derivatives)] {
            for u in unknowns {
                for &d in u.dependencies.iter().flatten() {
                    let Some(dv) = md.variable_at(d) else { continue };
                    // Parameters are accepted too: the standard's knowns are inputs, states and time, but
                    // widely used files (the Reference FMUs' Feedthrough) list parameters and every tool reads them.
                    let ok = matches!(dv.causality(), Causality::Input | Causality::Independent | Causality::Parameter)
                        || states.contains(&d);
                    if !ok {
                        let name = md.variable_at(u.index).map(|v| v.name.clone());
                        self.push(
                            Rule::Dependencies,
                            name.as_deref(),
                            format!("{list}: depends on \"{}\", which is not an input, a state, a parameter or the independent variable", dv.name),
                        );
                    }
                }
            }
        }
    }

    fn same_set(&mut self, rule: Rule, list: &str, actual: &[Unknown], expected: &[Unknown], what: &str) {
        let md = self.md;
        let name = |i: u32| md.variable_at(i).map_or_else(|| format!("#{i}"), |v| v.name.clone());
        let exp: HashSet<u32> = expected.iter().map(|u| u.index).collect();
        let mut seen = HashSet::new();
        for u in actual {
            if !seen.insert(u.index) {
                self.push(rule, Some(&name(u.index)), format!("listed twice in ModelStructure/{list}"));
            } else if !exp.contains(&u.index) {
                self.push(
                    rule,
                    Some(&name(u.index)),
                    format!("listed in ModelStructure/{list} but does not have {what}"),
                );
            }
        }
        for u in expected {
            if !seen.contains(&u.index) {
                self.push(rule, Some(&name(u.index)), format!("missing from ModelStructure/{list} (must list {what})"));
            }
        }
    }
}

fn fmt_opt(x: Option<f64>) -> String {
    x.map_or_else(|| "-inf/inf".into(), |v| v.to_string())
}

fn is_c_identifier(s: &str) -> bool {
    let mut it = s.chars();
    matches!(it.next(), Some(c) if c == '_' || c.is_ascii_alphabetic())
        && it.all(|c| c == '_' || c.is_ascii_alphanumeric())
}

fn flat_name_error(name: &str) -> Option<String> {
    if name.is_empty() {
        return Some("the name is empty".into());
    }
    for (ch, what) in [('\r', "carriage return"), ('\n', "line feed"), ('\t', "tab")] {
        if name.contains(ch) {
            return Some(format!("a flat name must not contain a {what} character"));
        }
    }
    None
}

/// The structured naming convention (FMI 2.0 §2.2.9):
/// ```text
/// name        = identifier | "der(" identifier ["," unsignedInteger ] ")"
/// identifier  = B-name [ arrayIndices ] {"." B-name [ arrayIndices ] }
/// B-name      = nondigit { digit | nondigit } | Q-name
/// Q-name      = "'" ( Q-char | escape ) { Q-char | escape } "'"
/// arrayIndices= "[" unsignedInteger {"," unsignedInteger} "]"
/// ```
pub fn structured_name_error(name: &str) -> Option<String> {
    let b = name.as_bytes();
    let mut p = StructuredParser { b, i: 0 };
    let ok = if name.starts_with("der(") {
        p.i = 4;
        p.identifier() && (if p.eat(b',') { p.unsigned() } else { true }) && p.eat(b')')
    } else {
        p.identifier()
    };
    if ok && p.i == b.len() {
        None
    } else {
        Some(format!("not a legal structured name (stops at character {})", p.i + 1))
    }
}

struct StructuredParser<'a> {
    b: &'a [u8],
    i: usize,
}

impl StructuredParser<'_> {
    fn peek(&self) -> Option<u8> {
        self.b.get(self.i).copied()
    }
    fn eat(&mut self, c: u8) -> bool {
        if self.peek() == Some(c) {
            self.i += 1;
            true
        } else {
            false
        }
    }
    fn identifier(&mut self) -> bool {
        loop {
            if !self.bname() {
                return false;
            }
            if self.peek() == Some(b'[') && !self.indices() {
                return false;
            }
            if !self.eat(b'.') {
                return true;
            }
        }
    }
    fn bname(&mut self) -> bool {
        let nondigit = |c: u8| c == b'_' || c.is_ascii_alphabetic();
        match self.peek() {
            Some(c) if nondigit(c) => {
                self.i += 1;
                while matches!(self.peek(), Some(c) if nondigit(c) || c.is_ascii_digit()) {
                    self.i += 1;
                }
                true
            }
            Some(b'\'') => {
                self.i += 1;
                let start = self.i;
                loop {
                    match self.peek() {
                        Some(b'\'') if self.i > start => {
                            self.i += 1;
                            return true;
                        }
                        Some(b'\\') => {
                            if !matches!(
                                self.b.get(self.i + 1),
                                Some(b'\'' | b'"' | b'?' | b'\\' | b'a' | b'b' | b'f' | b'n' | b'r' | b't' | b'v')
                            ) {
                                return false;
                            }
                            self.i += 2;
                        }
                        Some(c) if c.is_ascii_alphanumeric() || b"_!#$%&()*+,-./:;<>=?@[]^{}|~ ".contains(&c) => {
                            self.i += 1
                        }
                        _ => return false,
                    }
                }
            }
            _ => false,
        }
    }
    fn unsigned(&mut self) -> bool {
        let s = self.i;
        while matches!(self.peek(), Some(c) if c.is_ascii_digit()) {
            self.i += 1;
        }
        self.i > s
    }
    fn indices(&mut self) -> bool {
        if !self.eat(b'[') || !self.unsigned() {
            return false;
        }
        while self.eat(b',') {
            if !self.unsigned() {
                return false;
            }
        }
        self.eat(b']')
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn structured_names() {
        for ok in ["a", "a.b", "a[1]", "a[1,2].b_3", "der(x)", "der(a.b,2)", "'a b'", "'it\\'s'", "_x"] {
            assert_eq!(structured_name_error(ok), None, "{ok}");
        }
        for bad in ["", "1a", "a..b", "a[]", "a[1, 2]", "der(x", "''", "a b", "a[x]", "der(x,)"] {
            assert!(structured_name_error(bad).is_some(), "{bad}");
        }
    }

    #[test]
    fn initial_table_defaults() {
        use Causality as C;
        use Variability as V;
        assert_eq!(default_initial(C::Parameter, V::Fixed), Some(Initial::Exact));
        assert_eq!(default_initial(C::CalculatedParameter, V::Tunable), Some(Initial::Calculated));
        assert_eq!(default_initial(C::Output, V::Continuous), Some(Initial::Calculated));
        assert_eq!(default_initial(C::Local, V::Constant), Some(Initial::Exact));
        assert_eq!(default_initial(C::Input, V::Continuous), None);
        assert_eq!(allowed_initial(C::Input, V::Continuous), Some(&[][..]));
        assert_eq!(allowed_initial(C::Parameter, V::Continuous), None);
        assert_eq!(allowed_initial(C::Independent, V::Discrete), None);
        // 6 causalities x 5 variabilities: exactly the 15 legal pairs of the standard's table.
        let legal = Causality::ALL
            .iter()
            .flat_map(|&c| Variability::ALL.iter().map(move |&v| (c, v)))
            .filter(|&(c, v)| allowed_initial(c, v).is_some())
            .count();
        assert_eq!(legal, 15);
    }
}
