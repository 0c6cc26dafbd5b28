//! The planner tree natively (issue 25): node storage (`store`) and the BK-BGT / BK-RRT loops (`search`),
//! for runtime/planner/native_tree.py. `TreeCore` is the storage as a Python object; `Column` and `FreeSet`
//! are views of it with the interface of the Python tree's `array` columns and `IndexedSet`s.

pub mod arena;
pub mod propagate;
pub mod search;
pub mod store;

use pyo3::exceptions::{PyIndexError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList};

use search::{Budget, Kind, PyDraw, PyPropagator};
use store::{NodeStore, BUSY, EXHAUSTED, STOCHASTIC};

#[pyclass(module = "runtime._native")]
pub struct TreeCore {
    pub s: NodeStore,
}

fn index(j: isize, n: usize) -> PyResult<usize> {
    let k = if j < 0 { j + n as isize } else { j };
    if k < 0 || k as usize >= n {
        return Err(PyIndexError::new_err(format!("node {j} not in a tree of {n} nodes")));
    }
    Ok(k as usize)
}

#[pymethods]
impl TreeCore {
    #[new]
    fn new(root_snap: &[u8], root_score: f64, max_continuation: i32, checkpoint: i32, keep_all: bool) -> PyResult<Self> {
        if max_continuation < 1 || checkpoint < 1 {
            return Err(PyValueError::new_err("max_continuation and checkpoint must be at least 1"));
        }
        Ok(TreeCore { s: NodeStore::new(root_snap, root_score, max_continuation, checkpoint, keep_all) })
    }

    fn __len__(&self) -> usize {
        self.s.len()
    }

    /// Child of node i: returns (j, keep the child's tactic states, drop the parent's).
    fn add(&mut self, i: isize, snap: &[u8], busy: bool, drew: bool, past_horizon: bool, score: f64) -> PyResult<(i32, bool, bool)> {
        let i = index(i, self.s.len())? as i32;
        if snap.len() != self.s.snap_len {
            return Err(PyValueError::new_err(format!(
                "snapshot of {} bytes in a tree of {}-byte snapshots (another world)",
                snap.len(),
                self.s.snap_len
            )));
        }
        let a = self.s.add(i, snap, busy, drew, past_horizon, score);
        Ok((a.node, a.keep_ctrl, a.drop_parent_ctrl))
    }

    fn first_expansion(&mut self, i: isize, drew: bool) -> PyResult<bool> {
        let i = index(i, self.s.len())? as i32;
        Ok(self.s.first_expansion(i, drew))
    }

    fn resume(&mut self, j: isize) -> PyResult<()> {
        let j = index(j, self.s.len())? as i32;
        self.s.resume(j);
        Ok(())
    }

    fn drop(&mut self, i: isize) -> PyResult<()> {
        let i = index(i, self.s.len())? as i32;
        self.s.drop_node(i);
        Ok(())
    }

    fn selectable(&self, i: isize) -> PyResult<bool> {
        Ok(self.s.selectable(index(i, self.s.len())? as i32))
    }

    fn descends(&self, n: isize, root: isize) -> PyResult<bool> {
        let len = self.s.len();
        Ok(self.s.descends(index(n, len)? as i32, index(root, len)? as i32))
    }

    fn continues(&self, j: isize) -> PyResult<bool> {
        Ok(self.s.continues(index(j, self.s.len())? as i32))
    }

    fn path(&self, j: isize) -> PyResult<Vec<i32>> {
        Ok(self.s.path(index(j, self.s.len())? as i32))
    }

    fn snap<'py>(&self, py: Python<'py>, j: isize) -> PyResult<Bound<'py, PyBytes>> {
        let j = index(j, self.s.len())?;
        Ok(PyBytes::new(py, &self.s.snap(j)))
    }

    #[getter]
    fn through(&self) -> bool {
        self.s.through
    }

    #[setter]
    fn set_through(&mut self, v: bool) {
        self.s.through = v;
    }

    #[getter]
    fn avg_leaf_depth(&self) -> f64 {
        self.s.avg_leaf_depth()
    }

    #[getter]
    fn avg_branching(&self) -> f64 {
        self.s.avg_branching()
    }

    /// (leaf_depth_sum, n_leaves, n_internal, internal_children)
    #[getter]
    fn counts(&self) -> (i64, i64, i64, i64) {
        (self.s.leaf_depth_sum, self.s.n_leaves, self.s.n_internal, self.s.internal_children)
    }

    /// BGT bookkeeping of node j: (its decision, frames below j, j's children list if j is a decision).
    fn widening_of(&self, j: isize) -> PyResult<(i32, u32, Vec<i32>)> {
        let u = index(j, self.s.len())?;
        Ok((self.s.zone[u], self.s.below[u], self.s.kids.get(&(u as i32)).cloned().unwrap_or_default()))
    }

    /// Keep BK-RRT's features, `dim` doubles per node (zeros until set).
    fn set_dim(&mut self, dim: usize) -> PyResult<()> {
        if dim == 0 || dim > 64 {
            return Err(PyValueError::new_err(format!("{dim} features per node: 1 to 64 are kept")));
        }
        self.s.dim = dim;
        self.s.feat = vec![0.0; dim * self.s.len()];
        Ok(())
    }

    fn set_feature(&mut self, j: isize, row: Vec<f64>) -> PyResult<()> {
        let u = index(j, self.s.len())?;
        let dim = self.s.dim;
        if row.len() != dim {
            return Err(PyValueError::new_err(format!("{} features for a tree of {dim} per node", row.len())));
        }
        self.s.feat[u * dim..(u + 1) * dim].copy_from_slice(&row);
        Ok(())
    }

    /// Bytes the storage holds (capacity of every column, the snapshot arena, the sets).
    fn nbytes(&self) -> usize {
        self.s.nbytes()
    }

    /// Bytes the storage holds by part: {name: bytes} (store.rs `nbytes_parts`), and "whole_snapshots": how
    /// many nodes' snapshots are stored whole (a count, not bytes).
    fn nbytes_parts<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (k, v) in self.s.nbytes_parts() {
            d.set_item(k, v)?;
        }
        d.set_item("whole_snapshots", self.s.snaps.parts().3)?;
        Ok(d)
    }

    /// Bytes per chunk of the snapshot arena (it grows a chunk at a time).
    #[getter]
    fn chunk_bytes(&self) -> usize {
        arena::CHUNK_BYTES
    }

    #[getter]
    fn snap_len(&self) -> usize {
        self.s.snap_len
    }

    /// A column view: parent depth chain decisions children first_child score busy stochastic exhausted snap.
    fn column(slf: Bound<'_, Self>, name: &str) -> PyResult<Column> {
        let kind = match name {
            "parent" => Col::Parent,
            "depth" => Col::Depth,
            "chain" => Col::Chain,
            "decisions" => Col::Decisions,
            "children" => Col::Children,
            "first_child" => Col::FirstChild,
            "score" => Col::Score,
            "busy" => Col::Flag(BUSY),
            "stochastic" => Col::Flag(STOCHASTIC),
            "exhausted" => Col::Flag(EXHAUSTED),
            "snap" => Col::Snap,
            _ => return Err(PyValueError::new_err(format!("no column {name:?}"))),
        };
        Ok(Column { core: slf.unbind(), kind })
    }

    /// The free leaves (`internal=False`) or free internal nodes as a set view.
    fn free(slf: Bound<'_, Self>, internal: bool) -> FreeSet {
        FreeSet { core: slf.unbind(), internal }
    }
}

#[derive(Clone, Copy)]
enum Col {
    Parent,
    Depth,
    Chain,
    Decisions,
    Children,
    FirstChild,
    Score,
    Flag(u8),
    Snap,
}

/// One per-node column of a `TreeCore`, read and written like the Python tree's `array`/`bytearray`.
#[pyclass(module = "runtime._native")]
pub struct Column {
    core: Py<TreeCore>,
    kind: Col,
}

impl Column {
    fn ints(s: &mut NodeStore, kind: Col) -> Option<&mut Vec<i32>> {
        Some(match kind {
            Col::Parent => &mut s.parent,
            Col::Depth => &mut s.depth,
            Col::Chain => &mut s.chain,
            Col::Decisions => &mut s.decisions,
            Col::Children => &mut s.children,
            Col::FirstChild => &mut s.first_child,
            _ => return None,
        })
    }

    fn int(s: &NodeStore, kind: Col, u: usize) -> i32 {
        match kind {
            Col::Parent => s.parent[u],
            Col::Depth => s.depth[u],
            Col::Chain => s.chain[u],
            Col::Decisions => s.decisions[u],
            Col::Children => s.children[u],
            _ => s.first_child[u],
        }
    }

    fn get(&self, py: Python<'_>, s: &NodeStore, u: usize) -> PyResult<PyObject> {
        Ok(match self.kind {
            Col::Score => s.score[u].into_pyobject(py)?.into_any().unbind(),
            Col::Flag(f) => (s.has(u, f) as i32).into_pyobject(py)?.into_any().unbind(),
            Col::Snap => PyBytes::new(py, &s.snap(u)).into_any().unbind(),
            k => Self::int(s, k, u).into_pyobject(py)?.into_any().unbind(),
        })
    }
}

#[pymethods]
impl Column {
    fn __len__(&self, py: Python<'_>) -> usize {
        self.core.borrow(py).s.len()
    }

    fn __getitem__(&self, py: Python<'_>, j: isize) -> PyResult<PyObject> {
        let t = self.core.borrow(py);
        let u = index(j, t.s.len())?;
        self.get(py, &t.s, u)
    }

    fn __setitem__(&self, py: Python<'_>, j: isize, v: Bound<'_, PyAny>) -> PyResult<()> {
        let mut t = self.core.borrow_mut(py);
        let u = index(j, t.s.len())?;
        match self.kind {
            Col::Score => t.s.score[u] = v.extract()?,
            Col::Flag(f) => {
                let on = v.is_truthy()?;
                t.s.set(u, f, on)
            }
            Col::Snap => return Err(PyValueError::new_err("a node's snapshot is never rewritten")),
            k => Self::ints(&mut t.s, k).expect("an int column")[u] = v.extract()?,
        }
        Ok(())
    }

    fn __iter__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let t = self.core.borrow(py);
        let n = t.s.len();
        let mut out = Vec::with_capacity(n);
        for u in 0..n {
            out.push(self.get(py, &t.s, u)?);
        }
        Ok(PyList::new(py, out)?.as_any().try_iter()?.into_any())
    }
}

/// The free leaves or free internal nodes of a `TreeCore` with `IndexedSet`'s interface.
#[pyclass(module = "runtime._native")]
pub struct FreeSet {
    core: Py<TreeCore>,
    internal: bool,
}

impl FreeSet {
    fn with<R>(&self, py: Python<'_>, f: impl FnOnce(&store::IndexSet) -> R) -> R {
        let t = self.core.borrow(py);
        f(if self.internal { &t.s.free_internal } else { &t.s.free_leaves })
    }

    fn with_mut<R>(&self, py: Python<'_>, f: impl FnOnce(&mut store::IndexSet) -> R) -> R {
        let mut t = self.core.borrow_mut(py);
        f(if self.internal { &mut t.s.free_internal } else { &mut t.s.free_leaves })
    }
}

#[pymethods]
impl FreeSet {
    #[getter]
    fn items(&self, py: Python<'_>) -> Vec<i32> {
        self.with(py, |s| s.items.clone())
    }

    /// {node: index in items}, as `IndexedSet.pos`.
    #[getter]
    fn pos<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (k, x) in self.items(py).into_iter().enumerate() {
            d.set_item(x, k)?;
        }
        Ok(d)
    }

    fn __len__(&self, py: Python<'_>) -> usize {
        self.with(py, |s| s.len())
    }

    fn __contains__(&self, py: Python<'_>, x: i64) -> bool {
        x >= 0 && x <= i32::MAX as i64 && self.with(py, |s| s.contains(x as i32))
    }

    fn add(&self, py: Python<'_>, x: isize) -> PyResult<()> {
        let n = self.core.borrow(py).s.len();
        let x = index(x, n)? as i32;
        self.with_mut(py, |s| s.add(x));
        Ok(())
    }

    fn discard(&self, py: Python<'_>, x: i64) {
        if x >= 0 && x <= i32::MAX as i64 {
            self.with_mut(py, |s| s.discard(x as i32));
        }
    }

    /// `items[int(rng.random() * len(items))]`
    fn choice(&self, py: Python<'_>, rng: Bound<'_, PyAny>) -> PyResult<i32> {
        let u: f64 = rng.call_method0("random")?.extract()?;
        if self.__len__(py) == 0 {
            return Err(PyIndexError::new_err("choice from an empty set"));
        }
        Ok(self.with(py, |s| s.choice(u)))
    }
}

/// `PlannerBase.solve`'s loop natively over the Python tree's expansions (see search.rs):
/// `planner` is ("bgt", mu, decision_frames or None, widening) or ("rrt", weights, lo, hi); returns
/// (goal node or None, stuck, iterations, best, best score, widen, deepen, duplicates).
#[pyfunction]
#[allow(clippy::type_complexity)]
#[pyo3(signature = (core, planner, expand, same, random, iterations, nodes, timed, root, score_from, root_goal, progress))]
#[allow(clippy::too_many_arguments)]
fn solve_tree(
    core: Bound<'_, TreeCore>,
    planner: Bound<'_, PyAny>,
    expand: Bound<'_, PyAny>,
    same: Bound<'_, PyAny>,
    random: Bound<'_, PyAny>,
    iterations: i64,
    nodes: Option<i64>,
    timed: Option<Bound<'_, PyAny>>,
    root: isize,
    score_from: isize,
    root_goal: bool,
    progress: Option<Bound<'_, PyAny>>,
) -> PyResult<(Option<i32>, bool, i64, i32, f64, i64, i64, i64)> {
    let kind = kind_of(&core, &planner)?;
    let n = core.borrow().s.len();
    let root = index(root, n)? as i32;
    let score_from = score_from.max(0) as i32;
    let budget = Budget { iterations, nodes, timed };
    let mut prop = PyPropagator { expand, same };
    let mut draw = PyDraw { random };
    let o = search::search(&core, &kind, &mut prop, &mut draw, &budget, root, score_from, root_goal, progress.as_ref())?;
    Ok((o.goal_node, o.stuck, o.iterations, o.best, o.best_score, o.widen, o.deepen, o.duplicates))
}

/// The planner of `solve_tree` as the loop knows it: ("bgt", mu, decision_frames or None, widening) or
/// ("rrt", weights, lo, hi).
pub fn kind_of(core: &Bound<'_, TreeCore>, planner: &Bound<'_, PyAny>) -> PyResult<Kind> {
    let name: String = planner.get_item(0)?.extract()?;
    let kind = match name.as_str() {
        "bgt" => {
            let (_, mu, decision_frames, widening): (String, f64, Option<f64>, f64) = planner.extract()?;
            Kind::Bgt { mu, decision_frames, widening }
        }
        "rrt" => {
            let (_, weights, lo, hi): (String, Vec<f64>, Vec<f64>, Vec<f64>) = planner.extract()?;
            let dim = core.borrow().s.dim;
            if dim == 0 || weights.len() != dim || lo.len() != dim || hi.len() != dim {
                return Err(PyValueError::new_err(format!(
                    "rrt: {} weights, {} and {} bounds for a tree of {dim} features per node (set_dim first)",
                    weights.len(),
                    lo.len(),
                    hi.len()
                )));
            }
            Kind::Rrt { weights, lo, hi }
        }
        _ => return Err(PyValueError::new_err(format!("unknown planner {name:?}: bgt or rrt"))),
    };
    Ok(kind)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<TreeCore>()?;
    m.add_class::<Column>()?;
    m.add_class::<FreeSet>()?;
    m.add_function(wrap_pyfunction!(solve_tree, m)?)?;
    propagate::register(m)?;
    Ok(())
}
