//! Deriving `<ModelStructure>` from the variables, so a model author cannot get it wrong.
use crate::{Causality, Initial, ModelStructure, ScalarVariable, Unknown, VariableValue};
use std::collections::BTreeSet;

impl ModelStructure {
    /// The ModelStructure the standard requires for these variables (FMI 2.0 §2.2.8), without dependency
    /// information (absent `dependencies` means "may depend on every known"):
    /// - Outputs: every variable with causality output, in variable order;
    /// - Derivatives: every Real with a `derivative` attribute, in variable order;
    /// - InitialUnknowns: outputs with initial approx/calculated, calculated parameters, and states and
    ///   derivatives with initial approx/calculated, in ascending index order.
    pub fn derive(vars: &[ScalarVariable]) -> Self {
        let index = |i: usize| i as u32 + 1;
        let unknown = |i: u32| Unknown { index: i, dependencies: None, dependencies_kind: None };
        let outputs: Vec<u32> = vars
            .iter()
            .enumerate()
            .filter(|(_, v)| v.causality() == Causality::Output)
            .map(|(i, _)| index(i))
            .collect();
        let derivatives: Vec<(u32, u32)> = vars
            .iter()
            .enumerate()
            .filter_map(|(i, v)| match &v.value {
                VariableValue::Real(r) => r.derivative.map(|state| (index(i), state)),
                _ => None,
            })
            .collect();
        let initial = required_initial_unknowns(vars, derivatives.iter().map(|&(d, _)| d));
        ModelStructure {
            outputs: outputs.into_iter().map(unknown).collect(),
            derivatives: derivatives.into_iter().map(|(d, _)| unknown(d)).collect(),
            initial_unknowns: initial.into_iter().map(unknown).collect(),
        }
    }

    /// Sets the dependencies of the output at variable index `index` (1-based), e.g. `[]` for an output that
    /// depends on no input (no direct feedthrough) — what a Gauss-Seidel master orders by. Returns false if `index`
    /// is not an output. The same dependencies are applied to its InitialUnknowns entry, if any.
    pub fn set_output_dependencies(&mut self, index: u32, dependencies: Vec<u32>) -> bool {
        if !self.outputs.iter().any(|u| u.index == index) {
            return false;
        }
        for u in self.outputs.iter_mut().chain(self.initial_unknowns.iter_mut()).filter(|u| u.index == index) {
            u.dependencies = Some(dependencies.clone());
            u.dependencies_kind = None;
        }
        true
    }
}

/// The indices InitialUnknowns must hold (FMI 2.0 §2.2.8), ascending: outputs with initial approx/calculated,
/// calculated parameters, and the listed state derivatives and their states where initial is approx/calculated.
pub(crate) fn required_initial_unknowns(
    vars: &[ScalarVariable],
    derivatives: impl Iterator<Item = u32>,
) -> BTreeSet<u32> {
    let not_exact = |v: &ScalarVariable| matches!(v.effective_initial(), Some(Initial::Approx | Initial::Calculated));
    let at = |i: u32| i.checked_sub(1).and_then(|i| vars.get(i as usize));
    let mut initial = BTreeSet::new();
    for (i, v) in vars.iter().enumerate() {
        let c = v.causality();
        if (c == Causality::Output && not_exact(v)) || c == Causality::CalculatedParameter {
            initial.insert(i as u32 + 1);
        }
    }
    for der in derivatives {
        let state = match at(der).map(|v| &v.value) {
            Some(VariableValue::Real(r)) => r.derivative,
            _ => None,
        };
        for idx in [Some(der), state].into_iter().flatten() {
            if at(idx).is_some_and(not_exact) {
                initial.insert(idx);
            }
        }
    }
    initial
}
