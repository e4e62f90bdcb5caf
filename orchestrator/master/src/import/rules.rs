//! How strictly the importer applies the FMI 2.0 rules (`modeldesc::Rule`).
//!
//! Real third-party FMUs often break minor rules (a start value outside its bounds, an undefined display unit,
//! an incomplete InitialUnknowns list) and run fine; other tools (fmpy, libcosim) accept them. The importer
//! therefore splits the rules by what breaking them does to *this* master:
//! * [`Severity::Error`]: the FMU cannot be used correctly (it is not FMI 2.0, has no interface or a bad
//!   model identifier — the binary and its symbols are found through it —, no variables, or two variables
//!   with one name — connections and bindings are resolved by name). Always refused.
//! * [`Severity::Warning`]: the master does not rely on the broken part, or falls back safely. Logged and
//!   accepted, unless `strict` is set (`--strict` on `simulate` and `inspect`), which refuses any violation.
//!   A broken ModelStructure (`outputs`, `structure-index`, `dependencies`) is such a warning with a fallback:
//!   the declared dependencies are not trusted and every output is taken to depend on every input (the
//!   standard's default when nothing is declared), so Gauss-Seidel can only get more conservative.
use modeldesc::{Rule, Violation};

#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Severity {
    Error,
    Warning,
}

/// The severity of a broken rule (see the module documentation for why).
pub(crate) fn severity(rule: Rule) -> Severity {
    match rule {
        Rule::FmiVersion | Rule::MissingInterface | Rule::ModelIdentifier | Rule::NoVariables | Rule::DuplicateName => {
            Severity::Error
        }
        Rule::IllegalName
        | Rule::NonRealContinuous
        | Rule::IllegalCausalityVariability
        | Rule::IllegalInitial
        | Rule::StartRequired
        | Rule::StartForbidden
        | Rule::Independent
        | Rule::Bounds
        | Rule::UndefinedUnit
        | Rule::UndefinedDisplayUnit
        | Rule::DeclaredType
        | Rule::DuplicateDefinition
        | Rule::DerivativeIndex
        | Rule::MultipleSetNotInput
        | Rule::StructureIndex
        | Rule::Outputs
        | Rule::Derivatives
        | Rule::InitialUnknowns
        | Rule::Dependencies
        | Rule::DefaultExperiment => Severity::Warning,
    }
}

/// Rules whose violation makes the declared output dependencies untrustworthy.
pub(crate) fn breaks_dependencies(rule: Rule) -> bool {
    matches!(rule, Rule::StructureIndex | Rule::Outputs | Rule::Dependencies)
}

/// Severity of a problem line as `railrig inspect` prints it (`[rule-name] ...`, `[archive] ...`): rule names
/// are the stable identifiers of `modeldesc::Rule::name`; archive problems (a missing binary, a backslash
/// path) make the FMU unusable.
pub fn severity_of_line(line: &str) -> Severity {
    let name = line.strip_prefix('[').and_then(|l| l.split(']').next()).unwrap_or("");
    ALL.iter().find(|r| r.name() == name).map_or(Severity::Error, |&r| severity(r))
}

const ALL: [Rule; 25] = [
    Rule::FmiVersion,
    Rule::MissingInterface,
    Rule::ModelIdentifier,
    Rule::NoVariables,
    Rule::DuplicateName,
    Rule::IllegalName,
    Rule::NonRealContinuous,
    Rule::IllegalCausalityVariability,
    Rule::IllegalInitial,
    Rule::StartRequired,
    Rule::StartForbidden,
    Rule::Independent,
    Rule::Bounds,
    Rule::UndefinedUnit,
    Rule::UndefinedDisplayUnit,
    Rule::DeclaredType,
    Rule::DuplicateDefinition,
    Rule::DerivativeIndex,
    Rule::MultipleSetNotInput,
    Rule::StructureIndex,
    Rule::Outputs,
    Rule::Derivatives,
    Rule::InitialUnknowns,
    Rule::Dependencies,
    Rule::DefaultExperiment,
];

/// A description's violations split by severity (`strict`: every violation is an error).
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct Verdict {
    pub(crate) errors: Vec<Violation>,
    pub(crate) warnings: Vec<Violation>,
}

pub(crate) fn judge(violations: Vec<Violation>, strict: bool) -> Verdict {
    let (errors, warnings) = violations.into_iter().partition(|v| strict || severity(v.rule) == Severity::Error);
    Verdict { errors, warnings }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_rule_has_a_name_the_line_parser_finds() {
        for r in ALL {
            let line = format!("[{}] variable \"x\": something", r.name());
            assert_eq!(severity_of_line(&line), severity(r), "{}", r.name());
        }
        assert_eq!(severity_of_line("[archive] binaries/linux64/x.so is missing"), Severity::Error);
        assert_eq!(severity_of_line("no bracket at all"), Severity::Error);
    }

    #[test]
    fn strict_turns_every_violation_into_an_error() {
        let v = |rule| Violation { rule, variable: None, message: String::new() };
        let lenient = judge(vec![v(Rule::Bounds), v(Rule::DuplicateName)], false);
        assert_eq!((lenient.errors.len(), lenient.warnings.len()), (1, 1));
        assert_eq!(lenient.errors[0].rule, Rule::DuplicateName);
        let strict = judge(vec![v(Rule::Bounds), v(Rule::DuplicateName)], true);
        assert_eq!((strict.errors.len(), strict.warnings.len()), (2, 0));
    }
}
