//! The BK-BGT and BK-RRT search loops (runtime/planner/planners.py: `PlannerBase.solve`, `BGTPlanner`,
//! `RRTPlanner`) over a propagator (OMPL's state propagator: one expansion of a node) and a source of
//! uniform draws, with the same draws in the same order as the Python planners, so both cores grow the same
//! tree. A propagator is the Python tree's `expand` today (restore, tactics, step, validity, add) and may
//! be a native expansion later; the draws come from the run's numpy Generator, or natively from PCG64.

use pyo3::prelude::*;

use super::store::{NodeStore, EXHAUSTED, STOCHASTIC};
use super::TreeCore;
use crate::rng::Pcg64;

/// What one expansion gave: the new node (None: refused), whether it is in the goal set, b_AND there.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Step {
    pub node: Option<i32>,
    pub goal: bool,
    pub busy: bool,
}

/// One expansion of node i of the tree in `core` (the propagator adds the child itself).
pub trait Propagator {
    fn expand(&mut self, core: &Bound<'_, TreeCore>, i: i32) -> PyResult<Step>;
    /// Whether nodes a and b have equal tactic states (only asked when their snapshots are equal).
    fn same_tactics(&mut self, core: &Bound<'_, TreeCore>, a: i32, b: i32) -> PyResult<bool>;
}

/// `Generator.random()` of the run's stream.
pub trait Draw {
    fn random(&mut self) -> PyResult<f64>;
}

/// The tree's numpy Generator, which the Python tactics draw from too (one stream for both).
pub struct PyDraw<'py> {
    pub random: Bound<'py, PyAny>,
}

impl Draw for PyDraw<'_> {
    #[inline]
    fn random(&mut self) -> PyResult<f64> {
        self.random.call0()?.extract()
    }
}

/// numpy's PCG64 natively: the draws of a search whose tactics are native too.
pub struct NativeDraw(pub Pcg64);

impl Draw for NativeDraw {
    #[inline]
    fn random(&mut self) -> PyResult<f64> {
        Ok(self.0.next_f64())
    }
}

/// The Python tree as the propagator: `tree.expand(i)` (an `Expansion`, a tuple), `same(a, b)`.
pub struct PyPropagator<'py> {
    pub expand: Bound<'py, PyAny>,
    pub same: Bound<'py, PyAny>,
}

impl Propagator for PyPropagator<'_> {
    fn expand(&mut self, _core: &Bound<'_, TreeCore>, i: i32) -> PyResult<Step> {
        let (node, goal, busy): (Option<i32>, bool, bool) = self.expand.call1((i,))?.extract()?;
        Ok(Step { node, goal, busy })
    }

    fn same_tactics(&mut self, _core: &Bound<'_, TreeCore>, a: i32, b: i32) -> PyResult<bool> {
        self.same.call1((a, b))?.is_truthy()
    }
}

#[derive(Clone, Debug)]
pub enum Kind {
    /// BK-BGT: mu, progressive widening (decision_frames, exponent; None: off)
    Bgt { mu: f64, decision_frames: Option<f64>, widening: f64 },
    /// BK-RRT: the metric's weights and the sample box per feature
    Rrt { weights: Vec<f64>, lo: Vec<f64>, hi: Vec<f64> },
}

/// When to stop: iterations and nodes natively; a time budget through the Python `Termination.done`,
/// asked every 16 iterations as Python does.
/// The most nodes a search reserves room for at once (a larger budget grows the columns as it goes).
const RESERVE_MOST: i64 = 1 << 22;

pub struct Budget<'py> {
    pub iterations: i64,
    pub nodes: Option<i64>,
    pub timed: Option<Bound<'py, PyAny>>,
}

impl Budget<'_> {
    fn done(&self, it: i64, n: usize) -> PyResult<bool> {
        if it >= self.iterations {
            return Ok(true);
        }
        if let Some(m) = self.nodes {
            if n as i64 >= m {
                return Ok(true);
            }
        }
        match &self.timed {
            Some(done) if it & 15 == 0 => done.call1((it, n))?.is_truthy(),
            _ => Ok(false),
        }
    }
}

#[derive(Clone, Debug, Default)]
pub struct Outcome {
    pub goal_node: Option<i32>,
    pub stuck: bool,
    pub iterations: i64,
    pub best: i32,
    pub best_score: f64,
    pub widen: i64,
    pub deepen: i64,
    pub duplicates: i64,
}

struct Search<'a> {
    kind: &'a Kind,
    widen: i64,
    deepen: i64,
    duplicates: i64,
    sample: Vec<f64>,
}

impl Search<'_> {
    /// `BGTPlanner.wants_widening`: node j's decision if widening allows it another child, else -1.
    fn wants_widening(&self, s: &NodeStore, j: i32) -> i32 {
        let Kind::Bgt { decision_frames: Some(k), widening, .. } = self.kind else { return -1 };
        let d = s.zone[j as usize];
        if d < 0 || !s.selectable(d) {
            return -1;
        }
        let allowed = 1 + (s.below[d as usize] as f64 / k).powf(*widening) as i64;
        if (s.children[d as usize] as i64) < allowed {
            d
        } else {
            -1
        }
    }

    fn select<D: Draw>(&mut self, s: &NodeStore, draw: &mut D) -> PyResult<i32> {
        match self.kind {
            Kind::Bgt { mu, decision_frames, .. } => {
                let b = s.avg_branching();
                let ratio = if b > 0.0 { s.avg_leaf_depth() / b } else { f64::INFINITY };
                if ratio > *mu && !s.free_internal.is_empty() {
                    self.widen += 1;
                    return Ok(s.free_internal.choice(draw.random()?));
                }
                if !s.free_leaves.is_empty() {
                    let mut leaf = s.free_leaves.choice(draw.random()?);
                    if decision_frames.is_some() {
                        let other = s.free_leaves.choice(draw.random()?);
                        if s.score[other as usize] > s.score[leaf as usize] {
                            leaf = other;
                        }
                        let d = self.wants_widening(s, leaf);
                        if d >= 0 {
                            self.widen += 1;
                            return Ok(d);
                        }
                    }
                    self.deepen += 1;
                    return Ok(leaf);
                }
                if !s.free_internal.is_empty() {
                    self.widen += 1;
                    return Ok(s.free_internal.choice(draw.random()?));
                }
                Ok(-1)
            }
            Kind::Rrt { weights, lo, hi } => {
                if s.free_leaves.is_empty() && s.free_internal.is_empty() {
                    return Ok(-1);
                }
                self.sample.clear();
                for k in 0..lo.len() {
                    // Generator.uniform(lo, hi): lo + (hi - lo) * random(), element by element
                    self.sample.push(lo[k] + (hi[k] - lo[k]) * draw.random()?);
                }
                let dim = s.dim;
                let mut best = -1;
                let mut best_d = f64::INFINITY;
                let mut row = [0.0f64; 64];
                for &j in s.free_leaves.items.iter().chain(s.free_internal.items.iter()) {
                    let f = &s.feat[j as usize * dim..(j as usize + 1) * dim];
                    for k in 0..dim {
                        let e = f[k] - self.sample[k];
                        row[k] = e * e * weights[k];
                    }
                    let d = pairwise_sum(&row[..dim]);
                    if best < 0 || d < best_d {
                        best = j;
                        best_d = d;
                    }
                }
                Ok(best)
            }
        }
    }

    /// `BGTPlanner.continues` (`Tree.continues` for BK-RRT).
    fn continues(&self, s: &mut NodeStore, j: i32) -> bool {
        if !s.continues(j) {
            return false;
        }
        if self.wants_widening(s, j) >= 0 {
            s.resume(j);
            return false;
        }
        true
    }
}

/// numpy's pairwise summation of a row of up to 128 doubles (`sum(axis=1)` of a C-contiguous array).
fn pairwise_sum(a: &[f64]) -> f64 {
    let n = a.len();
    if n < 8 {
        let mut s = -0.0;
        for &x in a {
            s += x;
        }
        return s;
    }
    let mut r = [0.0f64; 8];
    r.copy_from_slice(&a[..8]);
    let mut i = 8;
    while i < n - n % 8 {
        for k in 0..8 {
            r[k] += a[i + k];
        }
        i += 8;
    }
    let mut res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
    while i < n {
        res += a[i];
        i += 1;
    }
    res
}

/// `PlannerBase.solve`'s loop: select, expand, keep extending while the forced continuation runs, until a
/// goal node, the budget's end, or no selectable node; then the best node (the goal, else the best score
/// among `root` and the nodes from `score_from` on below `root`).
#[allow(clippy::too_many_arguments)]
pub fn search<P: Propagator, D: Draw>(
    core: &Bound<'_, TreeCore>,
    kind: &Kind,
    prop: &mut P,
    draw: &mut D,
    budget: &Budget<'_>,
    root: i32,
    score_from: i32,
    root_goal: bool,
    progress: Option<&Bound<'_, PyAny>>,
) -> PyResult<Outcome> {
    {
        // a known node budget: every column reserved once, to its size (most searches fill their budget)
        let mut t = core.borrow_mut();
        let n = t.s.len() as i64;
        let most = budget.nodes.unwrap_or(i64::MAX).min(n.saturating_add(budget.iterations.max(0))) + 1;
        if most > n && most - n <= RESERVE_MOST {
            t.s.reserve(most as usize);
        }
    }
    let mut se = Search { kind, widen: 0, deepen: 0, duplicates: 0, sample: Vec::new() };
    let dedup = matches!(kind, Kind::Bgt { decision_frames: Some(_), .. });
    let mut goal_node = if root_goal { Some(root) } else { None };
    let mut it: i64 = 0;
    let mut stuck = false;
    loop {
        let n = core.borrow().s.len();
        if goal_node.is_some() || budget.done(it, n)? {
            break;
        }
        let mut src = {
            let t = core.borrow();
            let mut src = se.select(&t.s, draw)?;
            drop(t);
            while root != 0 && src >= 0 && !core.borrow().s.descends(src, root) {
                let mut t = core.borrow_mut();
                t.s.drop_node(src);
                src = se.select(&t.s, draw)?;
            }
            src
        };
        if src < 0 {
            stuck = true;
            break;
        }
        loop {
            let mut ex = prop.expand(core, src)?;
            if dedup {
                if let Some(j) = ex.node {
                    if core.borrow().s.has(src as usize, STOCHASTIC) && is_duplicate(core, prop, src, j)? {
                        let mut t = core.borrow_mut();
                        t.s.kids.get_mut(&src).expect("a decision's children").pop();
                        t.s.drop_node(j);
                        t.s.set(j as usize, EXHAUSTED, true);
                        se.duplicates += 1;
                        ex = Step { node: None, goal: false, busy: false };
                    }
                }
            }
            it += 1;
            let Some(j) = ex.node else { break };
            if ex.goal {
                goal_node = Some(j);
                break;
            }
            if !se.continues(&mut core.borrow_mut().s, j) {
                break;
            }
            let n = core.borrow().s.len();
            if budget.done(it, n)? {
                core.borrow_mut().s.resume(j);
                break;
            }
            src = j;
        }
        if let Some(p) = progress {
            if it & 63 == 0 {
                let n = core.borrow().s.len();
                p.call1((it, n))?;
            }
        }
    }
    let t = core.borrow();
    let s = &t.s;
    let (best, best_score) = match goal_node {
        Some(g) => (g, s.score[g as usize].max(0.0)),
        None => {
            let (mut best, mut best_score) = (root, s.score[root as usize]);
            for j in score_from.max(root + 1)..s.len() as i32 {
                let v = s.score[j as usize];
                if v > best_score && (root == 0 || s.descends(j, root)) {
                    best = j;
                    best_score = v;
                }
            }
            (best, best_score)
        }
    };
    Ok(Outcome {
        goal_node,
        stuck,
        iterations: it,
        best,
        best_score,
        widen: se.widen,
        deepen: se.deepen,
        duplicates: se.duplicates,
    })
}

/// `BGTPlanner.expand`'s check: child j of decision i equals an earlier child (same snapshot, same tactic
/// states): a deterministic branch drawn again.
fn is_duplicate<P: Propagator>(core: &Bound<'_, TreeCore>, prop: &mut P, i: i32, j: i32) -> PyResult<bool> {
    let candidates: Vec<i32> = {
        let t = core.borrow();
        let kids = &t.s.kids[&i];
        let snap = t.s.snap(j as usize);
        let mut other = Vec::with_capacity(snap.len());
        kids[..kids.len() - 1]
            .iter()
            .copied()
            .filter(|&k| {
                t.s.snap_into(k as usize, &mut other);
                other == snap
            })
            .collect()
    };
    for k in candidates {
        if prop.same_tactics(core, k, j)? {
            return Ok(true);
        }
    }
    Ok(false)
}

#[cfg(test)]
mod tests {
    use super::pairwise_sum;

    #[test]
    fn pairwise_sum_blocks_by_eight() {
        let a: Vec<f64> = (0..13).map(|k| 0.1 * k as f64).collect();
        let r: Vec<f64> = (0..8).map(|k| a[k] + if k < 5 { 0.0 } else { 0.0 }).collect();
        let want = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7])) + a[8] + a[9] + a[10] + a[11] + a[12];
        assert_eq!(pairwise_sum(&a).to_bits(), want.to_bits());
        assert_eq!(pairwise_sum(&a[..3]).to_bits(), (a[0] + a[1] + a[2]).to_bits());
    }
}
