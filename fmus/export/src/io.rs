//! The variable values of one instance, owned by the layer. A model reads its inputs and parameters and writes
//! its outputs here by value reference; the C getters/setters go through the same table, so what the host sees
//! is exactly what the model computed.
use crate::state::State;
use crate::var::{Kind, Value, Var};
use std::sync::Arc;

/// Where a (type, value reference) lives: its declaration (index into `VarTable::vars`) and its slot in the
/// storage of its type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Entry {
    pub var: u32,
    pub slot: u32,
}

/// Value reference → entry for one base type, built once per model and shared by all its instances. Dense (one
/// array index per lookup) when the value references are compact, which is how models number them; a model
/// with far-apart value references (allowed by the standard) gets a sorted table and a binary search. Neither
/// allocates or hashes per lookup: get/set and the model's `Io` accesses run on every step.
#[derive(Debug)]
enum VrIndex {
    /// `entries[vr]`; `None` for undeclared value references below the largest.
    Dense(Vec<Option<Entry>>),
    /// Sorted by value reference.
    Sorted(Vec<(u32, Entry)>),
}

impl VrIndex {
    fn build(mut pairs: Vec<(u32, Entry)>) -> VrIndex {
        let max = pairs.iter().map(|p| p.0 as usize).max();
        match max {
            // a few unused slots per variable are cheaper than a search
            Some(max) if max < 4 * pairs.len() + 1024 => {
                let mut dense = vec![None; max + 1];
                for (vr, e) in pairs {
                    dense[vr as usize] = Some(e);
                }
                VrIndex::Dense(dense)
            }
            _ => {
                pairs.sort_by_key(|p| p.0);
                VrIndex::Sorted(pairs)
            }
        }
    }
    #[inline]
    fn get(&self, vr: u32) -> Option<Entry> {
        match self {
            VrIndex::Dense(d) => d.get(vr as usize).copied().flatten(),
            VrIndex::Sorted(s) => s.binary_search_by_key(&vr, |p| p.0).ok().map(|i| s[i].1),
        }
    }
}

/// The declarations of a model with the lookup from (type, value reference) to storage slot.
#[derive(Debug)]
pub struct VarTable {
    pub vars: Vec<Var>,
    index: [VrIndex; 4],
    counts: [usize; 4],
    /// Per variable: the state bits in which it may be set (`Var::settable_in`, evaluated once).
    settable: Vec<u16>,
}

fn kind_index(k: Kind) -> usize {
    match k {
        Kind::Real => 0,
        Kind::Integer => 1,
        Kind::Boolean => 2,
        Kind::String => 3,
    }
}

impl VarTable {
    /// Builds the table; `vars` must have passed [`crate::var::validate`].
    pub fn new(vars: Vec<Var>) -> VarTable {
        let mut counts = [0usize; 4];
        let mut pairs: [Vec<(u32, Entry)>; 4] = Default::default();
        for (i, v) in vars.iter().enumerate() {
            let k = kind_index(v.kind);
            pairs[k].push((v.vr, Entry { var: i as u32, slot: counts[k] as u32 }));
            counts[k] += 1;
        }
        let settable = vars
            .iter()
            .map(|v| State::ALL.iter().filter(|&&s| v.settable_in(s)).fold(0u16, |m, s| m | s.bit()))
            .collect();
        VarTable { index: pairs.map(VrIndex::build), vars, counts, settable }
    }
    /// The entry of a value reference of a type (no allocation, no hashing).
    #[inline]
    pub fn entry(&self, kind: Kind, vr: u32) -> Option<Entry> {
        self.index[kind_index(kind)].get(vr)
    }
    /// The declaration and storage slot of a value reference of a type.
    pub fn find(&self, kind: Kind, vr: u32) -> Option<(&Var, usize)> {
        self.entry(kind, vr).map(|e| (&self.vars[e.var as usize], e.slot as usize))
    }
    /// May the variable of this entry be set in `state`?
    #[inline]
    pub fn settable(&self, e: Entry, state: State) -> bool {
        self.settable[e.var as usize] & state.bit() != 0
    }
    pub fn by_name(&self, name: &str) -> Option<&Var> {
        self.vars.iter().find(|v| v.name == name)
    }
    pub fn count(&self, kind: Kind) -> usize {
        self.counts[kind_index(kind)]
    }
}

/// Values of all variables plus the input derivatives set for the next step.
#[derive(Debug, Clone)]
pub struct Io {
    table: Arc<VarTable>,
    pub(crate) real: Vec<f64>,
    pub(crate) integer: Vec<i32>,
    pub(crate) boolean: Vec<bool>,
    pub(crate) string: Vec<String>,
    /// Per real slot, derivatives of order 1..=N set by fmi2SetRealInputDerivatives for the next step.
    pub(crate) input_derivatives: Vec<Vec<f64>>,
    pub(crate) time: f64,
}

impl Io {
    /// All values at their start values (0 / false / "" where a variable has none).
    pub fn from_starts(table: Arc<VarTable>, derivative_order: usize) -> Io {
        let mut io = Io {
            real: vec![0.0; table.count(Kind::Real)],
            integer: vec![0; table.count(Kind::Integer)],
            boolean: vec![false; table.count(Kind::Boolean)],
            string: vec![String::new(); table.count(Kind::String)],
            input_derivatives: vec![vec![0.0; derivative_order]; table.count(Kind::Real)],
            time: 0.0,
            table: table.clone(),
        };
        for v in &table.vars {
            let (_, slot) = table.find(v.kind, v.vr).expect("declared");
            match &v.start {
                Some(Value::Real(x)) => io.real[slot] = *x,
                Some(Value::Integer(x)) => io.integer[slot] = *x,
                Some(Value::Boolean(x)) => io.boolean[slot] = *x,
                Some(Value::String(x)) => io.string[slot] = x.clone(),
                None => {}
            }
        }
        io
    }
    pub fn table(&self) -> &VarTable {
        &self.table
    }
    #[inline]
    fn slot(&self, kind: Kind, vr: u32) -> usize {
        match self.table.entry(kind, vr) {
            Some(e) => e.slot as usize,
            // A model addressing a variable it did not declare is a bug in the model; the layer turns the panic
            // into fmi2Fatal at the C boundary.
            None => panic!("model bug: no {} variable with value reference {vr}", kind.as_str()),
        }
    }
    /// Current time of the instance (the independent variable).
    pub fn time(&self) -> f64 {
        self.time
    }
    pub fn real(&self, vr: u32) -> f64 {
        self.real[self.slot(Kind::Real, vr)]
    }
    pub fn set_real(&mut self, vr: u32, x: f64) {
        let s = self.slot(Kind::Real, vr);
        self.real[s] = x;
    }
    pub fn integer(&self, vr: u32) -> i32 {
        self.integer[self.slot(Kind::Integer, vr)]
    }
    pub fn set_integer(&mut self, vr: u32, x: i32) {
        let s = self.slot(Kind::Integer, vr);
        self.integer[s] = x;
    }
    pub fn boolean(&self, vr: u32) -> bool {
        self.boolean[self.slot(Kind::Boolean, vr)]
    }
    pub fn set_boolean(&mut self, vr: u32, x: bool) {
        let s = self.slot(Kind::Boolean, vr);
        self.boolean[s] = x;
    }
    pub fn string(&self, vr: u32) -> &str {
        &self.string[self.slot(Kind::String, vr)]
    }
    pub fn set_string(&mut self, vr: u32, x: &str) {
        let s = self.slot(Kind::String, vr);
        self.string[s] = x.to_string();
    }
    /// Derivative of order `order` (1-based) of a real input, as set for the step now being taken; 0 when the
    /// host set none (the input is then held constant over the step).
    pub fn input_derivative(&self, vr: u32, order: usize) -> f64 {
        let s = self.slot(Kind::Real, vr);
        self.input_derivatives[s].get(order.wrapping_sub(1)).copied().unwrap_or(0.0)
    }
    pub(crate) fn clear_input_derivatives(&mut self) {
        for d in &mut self.input_derivatives {
            d.iter_mut().for_each(|x| *x = 0.0);
        }
    }
    pub(crate) fn clear_input_derivatives_of(&mut self, slot: usize) {
        self.input_derivatives[slot].iter_mut().for_each(|x| *x = 0.0);
    }
}
