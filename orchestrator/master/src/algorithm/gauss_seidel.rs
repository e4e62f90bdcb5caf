//! Gauss-Seidel: members step one after another in an order derived from the connections and the FMUs'
//! output dependencies; a member stepping after its source sees the source's fresh output at the end of the
//! step. With [`InputApprox::Linear`] (the default) and an FMU that can interpolate inputs, that fresh value is
//! *interpolated* over the step (value at the start + slope to the fresh end value), sources not yet stepped
//! are extrapolated. Holding the fresh value constant is offered too ([`InputApprox::Hold`]) but is less stable
//! than Jacobi for stiff couplings (docs/master.md, "Stability on the two-mass stiff-spring system").
//!
//! Order: topological over "A feeds B"; a cycle is opened at a member whose connected outputs do not depend
//! directly on its connected inputs (ModelStructure), which steps first with extrapolated inputs. A cycle in
//! which every member feeds through is an algebraic loop with no delay: refused in [`Algorithm::setup`], and so
//! is the loop of one member whose output feeds its own input and depends directly on it.
//!
//! Step multiples (multirate): member `j` steps `multiple·h` every `multiple` base steps, in its place in the
//! order, and publishes when the base clock reaches its step end (as in Jacobi). Until then its fresh values
//! stay available, so a faster consumer interpolates between the slow member's published value and its
//! fresh one on every base step in between (slowest-first in effect when the slow member comes first in the
//! order); a slower consumer stepping after a faster source extrapolates the line through the source's
//! published and fresh values over its longer step.
use super::{fixed_step, Algorithm};
use crate::coupling::{Coupling, InputApprox, InputSource};
use crate::error::{MasterError, Result};
use crate::time::Time;

pub struct GaussSeidel {
    pub(crate) approx: InputApprox,
    order: Vec<usize>,
}

impl GaussSeidel {
    pub fn new(approx: InputApprox) -> GaussSeidel {
        GaussSeidel { approx, order: Vec::new() }
    }
    /// The stepping order found by `setup` (member indices).
    pub fn order(&self) -> &[usize] {
        &self.order
    }
}

impl GaussSeidel {
    /// Whether member `j`, among the unplaced members `rest`, passes a value straight through: one of its
    /// outputs that feeds a member of `rest` depends directly on one of its inputs fed from `rest`. Only such
    /// pairs matter: an output on another path (e.g. a mass's acceleration going elsewhere) does not stop the
    /// loop from being opened at `j`.
    fn feeds_through(&self, c: &Coupling, j: usize, rest: &[usize]) -> bool {
        let out_feeds_rest = |o: usize| {
            rest.iter().any(|&k| {
                c.members[k]
                    .in_src
                    .iter()
                    .any(|s| matches!(*s, InputSource::Output { member, index, .. } if member == j && index == o))
            })
        };
        let in_from_rest =
            |i: usize| matches!(c.members[j].in_src[i], InputSource::Output { member, .. } if rest.contains(&member));
        c.members[j].feedthrough.iter().any(|&(o, i)| in_from_rest(i) && out_feeds_rest(o))
    }
}

/// Members of `rest` reachable from `from` along `f` (not counting `from` itself unless on a cycle).
fn reachable(f: &[Vec<bool>], rest: &[usize], from: usize) -> Vec<bool> {
    let mut seen = vec![false; f.len()];
    let mut stack = vec![from];
    while let Some(i) = stack.pop() {
        for &k in rest {
            if f[i][k] && !seen[k] {
                seen[k] = true;
                stack.push(k);
            }
        }
    }
    seen
}

/// The strongly connected set of `j` within `rest` (the members on a cycle through `j`), if `j` is on one.
fn cycle_of(f: &[Vec<bool>], rest: &[usize], j: usize) -> Option<Vec<usize>> {
    let from_j = reachable(f, rest, j);
    if !from_j[j] {
        return None;
    }
    Some(rest.iter().copied().filter(|&k| from_j[k] && reachable(f, rest, k)[j]).collect())
}

/// `feeds[i][j]`: member i's output feeds member j's input.
fn feeds(c: &Coupling) -> Vec<Vec<bool>> {
    let n = c.members.len();
    let mut f = vec![vec![false; n]; n];
    for (j, m) in c.members.iter().enumerate() {
        for s in &m.in_src {
            if let InputSource::Output { member, .. } = s {
                if *member != j {
                    f[*member][j] = true;
                }
            }
        }
    }
    f
}

/// A loop through member `j` alone: its outputs feeding its own inputs, along which each output depends directly
/// on the input fed (`Member::feedthrough`), back to where it started; as "a → a (a.y → a.u)".
fn self_loop(c: &Coupling, j: usize) -> Option<String> {
    let m = &c.members[j];
    // output o → outputs depending on an input that o feeds
    let next = |o: usize| {
        m.in_src.iter().enumerate().filter_map(move |(k, s)| match *s {
            InputSource::Output { member, index, .. } if member == j && index == o => Some(k),
            _ => None,
        })
    };
    for start in 0..m.out_names.len() {
        // depth-first from `start`, keeping the path (output, input) to name the loop
        let mut stack: Vec<(usize, Vec<(usize, usize)>)> = vec![(start, Vec::new())];
        let mut seen = vec![false; m.out_names.len()];
        while let Some((o, path)) = stack.pop() {
            for k in next(o) {
                for &(o2, _) in m.feedthrough.iter().filter(|&&(_, i)| i == k) {
                    let mut p = path.clone();
                    p.push((o, k));
                    if o2 == start {
                        let hops: Vec<String> = p
                            .iter()
                            .map(|&(o, k)| format!("{0}.{1} → {0}.{2}", m.name, m.out_names[o], m.in_names[k]))
                            .collect();
                        return Some(format!("{0} → {0} ({1})", m.name, hops.join(", ")));
                    }
                    if !seen[o2] {
                        seen[o2] = true;
                        stack.push((o2, p));
                    }
                }
            }
        }
    }
    None
}

/// The members on a cycle among `rest`, as "a → b → a".
fn cycle_text(c: &Coupling, f: &[Vec<bool>], rest: &[usize]) -> String {
    // walk from the first member along edges inside `rest` until a member repeats
    let mut path = vec![rest[0]];
    loop {
        let cur = *path.last().unwrap();
        let Some(&next) = rest.iter().find(|&&k| f[cur][k]) else { break };
        if let Some(p) = path.iter().position(|&x| x == next) {
            let mut names: Vec<&str> = path[p..].iter().map(|&k| c.members[k].name.as_str()).collect();
            names.push(&c.members[next].name);
            return names.join(" → ");
        }
        path.push(next);
    }
    rest.iter().map(|&k| c.members[k].name.as_str()).collect::<Vec<_>>().join(", ")
}

impl Algorithm for GaussSeidel {
    fn name(&self) -> &'static str {
        "gauss-seidel"
    }

    fn order(&self) -> Option<&[usize]> {
        Some(&self.order)
    }

    fn setup(&mut self, c: &Coupling) -> Result<()> {
        let n = c.members.len();
        // a member's own loop is left out of `feeds` (it does not constrain the order) but is as algebraic
        if let Some(cycle) = (0..n).find_map(|j| self_loop(c, j)) {
            return Err(MasterError::AlgebraicLoop { cycle });
        }
        let f = feeds(c);
        let mut placed = vec![false; n];
        let mut order = Vec::with_capacity(n);
        while order.len() < n {
            let rest: Vec<usize> = (0..n).filter(|&k| !placed[k]).collect();
            // a member none of whose unplaced sources remain
            let ready = rest.iter().copied().find(|&j| !rest.iter().any(|&i| i != j && f[i][j]));
            let pick = match ready {
                Some(j) => j,
                // open a cycle: only members on one count, and only the pairs inside their own cycle
                None => match rest
                    .iter()
                    .copied()
                    .find(|&j| cycle_of(&f, &rest, j).is_some_and(|cyc| !self.feeds_through(c, j, &cyc)))
                {
                    Some(j) => j,
                    None => return Err(MasterError::AlgebraicLoop { cycle: cycle_text(c, &f, &rest) }),
                },
            };
            placed[pick] = true;
            order.push(pick);
        }
        self.order = order;
        Ok(())
    }

    fn step(&mut self, c: &mut Coupling, t: Time, limit: Time) -> Result<Time> {
        fixed_step(c, t, limit, self.order.iter().copied(), self.approx, true)
    }
}
