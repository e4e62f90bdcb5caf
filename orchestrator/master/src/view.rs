//! What an observer sees of an execution (libcosim's observable): the communication time, the stop time and
//! the exposed variables with their published values; nothing that steps, sets or terminates. The execution
//! implements it, and so can a test that feeds an observer values of its own.

use crate::time::Time;

/// The FMI type behind a probe's value. Every value reaches an observer as `f64`: an Integer (or Enumeration)
/// exactly (every `i32` is an `f64`), a Boolean as 0.0 or 1.0.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ProbeKind {
    #[default]
    Real,
    Integer,
    Boolean,
}

/// An observable variable: member index and index into its exposed values of its kind.
#[derive(Debug, Clone, PartialEq)]
pub struct Probe {
    /// `component.variable`.
    pub name: String,
    pub(crate) member: usize,
    pub(crate) index: usize,
    pub kind: ProbeKind,
}

/// A read-only view of a running execution.
pub trait ExecutionView {
    /// The communication point the values belong to.
    fn time(&self) -> Time;
    fn stop(&self) -> Time;
    /// Every exposed variable: the Real outputs of all components, then the requested Real extras, then the
    /// Integer and Boolean outputs and requested extras.
    fn probes(&self) -> &[Probe];
    /// The published value of a probe at [`ExecutionView::time`].
    fn value(&self, p: &Probe) -> f64;

    fn probe(&self, name: &str) -> Option<&Probe> {
        self.probes().iter().find(|p| p.name == name)
    }
}
