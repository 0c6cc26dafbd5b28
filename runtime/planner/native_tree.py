"""The planner tree with its node columns in the native core (issue 25): ``NativeTree`` is a ``Tree`` whose
numbers (parent, depth, chain, flags, scores, free sets, the BK-BGT counters and widening bookkeeping) and
snapshots live in ``runtime._native.TreeCore`` (flat arrays, one snapshot arena), and whose BK-BGT / BK-RRT
search loop runs natively (``solve_native``) over the tree's Python ``expand`` (restore, tactics, step,
validity: once per expansion). Tactic states, actions and state switches stay Python objects, kept where
the Python tree keeps them. Same seed, same draws in the same order: the same tree, plan and statistics
as the Python core (tests/test_native_tree.py).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from ..core import CoreError, native_module, resolve
from ..world.physics import Snapshot
from ..world.types import RobotAction, RobotId, WorldState
from .problem import Budget, Problem, Termination
from .tree import CHECKPOINT, RECENT, Tree

if TYPE_CHECKING:
    from .planners import PlannerBase, Result

_COLUMNS = ("parent", "depth", "chain", "decisions", "children", "first_child", "score", "stochastic",
            "exhausted", "snap")


def _native() -> Any:
    """The extension (CoreError, saying why and how to build it, when it is missing or out of date)."""
    mod = native_module()
    if mod is None:
        resolve("native")  # raises the reason
    if mod is None or not hasattr(mod, "TreeCore"):
        raise CoreError("the native core has no planner tree: rebuild it (scripts/build-native or pip install -e .)")
    return mod


class NativeTree(Tree):
    """A ``Tree`` stored natively: the same interface (columns index, iterate and assign like ``array``s, the
    free sets like ``IndexedSet``), the same nodes after the same expansions."""

    def _init_store(self, snap: Snapshot, score: float) -> None:
        core = self.core = _native().TreeCore(snap, score, self.problem.max_continuation, CHECKPOINT,
                                              self.keep_all)
        for name in _COLUMNS:
            setattr(self, name, core.column(name))
        self._busy = core.column("busy")
        self.free_leaves = core.free(False)
        self.free_internal = core.free(True)

    def release(self) -> None:
        """``Tree.release``, and the lazy record window's reference back to the tree (a cycle that left every
        dropped native tree to the cyclic collector)."""
        super().release()
        rec = self._recent
        if isinstance(rec, _LazyRecent):
            rec._tree = rec._nat = None

    @property  # type: ignore[override]
    def through(self) -> bool:
        return bool(self.core.through)

    @through.setter
    def through(self, v: bool) -> None:
        self.core.through = v

    @property
    def leaf_depth_sum(self) -> int:  # type: ignore[override]
        return int(self.core.counts[0])

    @property
    def n_leaves(self) -> int:  # type: ignore[override]
        return int(self.core.counts[1])

    @property
    def n_internal(self) -> int:  # type: ignore[override]
        return int(self.core.counts[2])

    @property
    def internal_children(self) -> int:  # type: ignore[override]
        return int(self.core.counts[3])

    @property
    def avg_leaf_depth(self) -> float:
        return float(self.core.avg_leaf_depth)

    @property
    def avg_branching(self) -> float:
        return float(self.core.avg_branching)

    def __len__(self) -> int:
        return len(self.core)

    def nbytes(self) -> int:
        """Bytes of the native node storage (columns, snapshot arena, sets; not the Python-side records)."""
        return int(self.core.nbytes())

    def selectable(self, i: int) -> bool:
        return bool(self.core.selectable(i))

    def descends(self, n: int, root: int) -> bool:
        return bool(self.core.descends(n, root))

    def drop(self, i: int) -> None:
        self.core.drop(i)

    def resume(self, j: int) -> None:
        self.core.resume(j)

    def continues(self, j: int) -> bool:
        return bool(self.core.continues(j))

    def path(self, j: int) -> list[int]:
        return list(self.core.path(j))

    def native_states(self, j: int) -> Any:
        """Node j's tactic states as the native propagator handed them back (NativeStates), or None when they
        are only at hand as Python's (then ``tactic_states``); the same values either way."""
        rec = dict.get(self._recent, j)
        if rec is not None:
            return rec.states if type(rec) is _Pending else None
        kc = self._ctrl
        return kc.native(j) if type(kc) is _Lazy else None

    def _first_expansion(self, i: int, drew: bool) -> None:
        if self.core.first_expansion(i, drew):
            self._ctrl.pop(i, None)  # never expanded again: replayable from its parent

    def _add(self, i: int, ws: WorldState, snap: Snapshot, ctrl: tuple[Any, ...], busy: bool,
             actions: dict[RobotId, RobotAction], switches: Sequence[Any], drew: bool) -> int:
        """``Tree._add``: the numbers natively, the Python records (kept tactic states, actions) here."""
        ctx = self._goal_ctx
        ctx.world = ws
        j, keep, drop_parent = self.core.add(i, snap, busy, drew, ws.t >= self._t_end, self.problem.score_at(ctx))
        if drop_parent:
            self._ctrl.pop(i, None)
        if keep:
            self._ctrl[j] = ctrl
        if drew or self.keep_all:
            self._act[j] = self._mine(actions)
        if switches:
            self._switch[j] = tuple(switches)
        recent = self._recent
        self._order.append(j)
        recent[j] = (ws, ctrl, actions)
        if len(recent) > RECENT:
            del recent[self._order.popleft()]
        self._tip = j
        for listener in self.listeners:
            listener(j)
        return int(j)


def solve_native(planner: PlannerBase, problem: Problem, budget: Budget, seed: int,
                 progress: Callable[[int, int], None] | None, tree: NativeTree | None,
                 clock: Callable[[], float] | None, root: int, score_from: int) -> Result:
    """``PlannerBase.solve`` with its loop in the native core (the same steps in the same order)."""
    from .planners import Result, Stats, stop_reason

    spec = planner.native_spec(problem)
    if spec is None:  # no native loop for this planner: the Python loop (over the native tree if given)
        return planner.solve_python(problem, budget, seed, progress, tree, clock, root, score_from)
    rng = np.random.default_rng(seed)
    if tree is None:
        tree = NativeTree(problem, rng)
    else:
        tree.rng = rng
    problem.prepare(tree.ws[0], tree.ctrl[0])
    if _NATIVE_KEY not in problem.extra and getattr(problem.world, "_nw", None) is not None:
        problem.extra[_NATIVE_KEY] = _build_problem(problem, tree)  # one-time: before the clock, as prepare
    term = Termination(budget, clock) if clock is not None else Termination(budget)
    tree.through = planner.continuation == "decision"
    planner.setup_native(tree)
    root_goal = tree.root_goal if root == 0 else problem.reached(tree.ws[root])
    refused0 = dict(tree.refused)
    ctrl = tree.ctrl
    prop, why = native_propagator(problem, tree, spec)
    timed = term.done if budget.seconds is not None else None
    if prop is None:
        goal_node, stuck, it, best, best_score, widen, deepen, dups = _native().solve_tree(
            tree.core, spec, tree.expand, lambda a, b: ctrl[a] == ctrl[b], rng.random, budget.iterations,
            budget.nodes, timed, root, score_from, root_goal, progress)
    else:
        goal_node, stuck, it, best, best_score, widen, deepen, dups = _solve_propagated(
            tree, prop, spec, rng, budget, timed, root, score_from, root_goal, progress)
    if hasattr(planner, "widen"):
        planner.widen, planner.deepen, planner.duplicates = widen, deepen, dups  # type: ignore[attr-defined]
    # the native propagator may call parts of the tactics back into Python (plugins): named after "native, "
    called = next((c for c in prop[0].python_callbacks() if c), None) if prop is not None else None
    stats = Stats(iterations=it, nodes=len(tree), rejected=tree.rejected, elapsed=term.elapsed(),
                  widen=getattr(planner, "widen", 0), deepen=getattr(planner, "deepen", 0),
                  propagator=f"python: {why}" if prop is None else
                  "native" if called is None else f"native, calling back into Python: {called}")
    stop = stop_reason(tree, goal_node, stuck, term, it, refused0, root)
    return Result(goal_node is not None, goal_node, best, best_score, tree, stats, planner.name, seed,
                  dict(tree.rejections), stop)


_NATIVE_KEY = "_native_propagator"
_RRT_NOTE = "RRTPlanner.setup_native.<locals>.note"  # BK-RRT's features of each new node: kept natively


def native_propagator(problem: Problem, tree: NativeTree, spec: tuple[Any, ...]) -> tuple[Any, str | None]:
    """The native propagator of ``problem`` (``runtime._native.NativeProblem``: one expansion entirely in Rust),
    or None and why the tree's Python expand runs instead (a tree listener needs each new node in Python; BK-RRT's
    own, the features of each node, is kept natively)."""
    from ..world.field import Rect

    world = problem.world
    if "expand" in vars(tree) or type(tree).expand is not Tree.expand:
        return None, "the tree's expand is replaced"
    if getattr(world, "_nw", None) is None:
        return None, "the planner's world is not the native one"
    if any(getattr(f, "__qualname__", "") != _RRT_NOTE for f in tree.listeners):
        return None, "the tree has listeners (a Python callback per new node)"
    cached: Any = problem.extra.get(_NATIVE_KEY)
    if cached is None:
        cached = problem.extra[_NATIVE_KEY] = _build_problem(problem, tree)
    nat, native, why = cached
    if native is None:
        return None, why
    rules = problem.validity.rules
    if (rules.defense_area or rules.opponent_defense_area) and not (
            type(problem.validity._own_da) is Rect and type(problem.validity._opp_da) is Rect):
        return None, "a defense area is not a rectangle"
    return cached, None


def _build_problem(problem: Problem, tree: NativeTree) -> tuple[Any, Any, str | None]:
    """(native controller, NativeProblem, None) or (None, None, why not)."""
    from ..native.controller import native_controller
    from ..native.lower import LowerError, Lowering
    from ..stp.registry import default_registry
    from ..world.field import Rect

    try:
        nat = native_controller(problem.controller)
    except Exception as e:  # an agent the native controller cannot take: Python expands
        return None, None, f"the controller: {e}"
    why = nat.expand_refusal()
    if why is not None:
        return None, None, why
    reg = problem.registry or default_registry()
    lw = Lowering(reg, problem.goal_context(tree.ws[0]))  # type: ignore[arg-type]
    score: list[tuple[str, int, int, list[int]]] = []
    try:
        goal = lw.root(problem.goal, {}, False)
        _score_nodes(problem.goal, lw, score)
    except LowerError as e:
        return None, None, f"the goal: {e}"
    v = problem.validity
    r = v.rules

    def box(region: Any) -> tuple[float, float, float, float]:
        return (region.x0, region.y0, region.x1, region.y1) if type(region) is Rect else (0.0, 0.0, -1.0, -1.0)

    keeper = v.goalkeeper.id if v.goalkeeper is not None else None
    native = _native().NativeProblem(
        nat, lw.program().native, [(rid.team, rid.id) for rid in v.ours], keeper, r.max_collision_speed,
        r.inside_walls, r.defense_area, r.opponent_defense_area, (v._wx, v._wy), box(v._own_da), box(v._opp_da),
        goal, score, (problem.me.team, problem.me.id), problem.dt, v.field)
    return nat, native, None


def _score_nodes(e: Any, lw: Any, out: list[tuple[str, int, int, list[int]]]) -> int:
    """heuristic.py's ``robustness`` of ``e`` as native nodes appended to ``out`` (children first): its index."""
    from tactic_dsl import model as m

    if isinstance(e, m.Logic):
        parts = [_score_nodes(o, lw, out) for o in e.operands]
        out.append(("min" if e.op == "and" else "max", 0, 0, parts))
    elif isinstance(e, m.Unary) and e.op == "not":
        out.append(("neg", _score_nodes(e.operand, lw, out), 0, []))
    elif isinstance(e, m.Compare) and e.op in ("<", "<=", ">", ">="):
        left, right = lw.root(e.left, {}, False), lw.root(e.right, {}, False)
        out.append(("sub", right, left, []) if e.op in ("<", "<=") else ("sub", left, right, []))
    elif isinstance(e, m.Call) and e.func == "ball_in":
        out.append(("ball_in", lw.root(e.args["region"], {}, False), 0, []))
    elif isinstance(e, m.Call) and e.func == "inside":
        out.append(("inside", lw.root(e.args["region"], {}, False), lw.root(e.args["what"], {}, False), []))
    elif isinstance(e, m.Call) and e.func == "has_ball":
        out.append(("has_ball", lw.root(e.args["who"], {}, False), 0, []))
    else:
        out.append(("truth", lw.root(e, {}, False), 0, []))
    return len(out) - 1


def _solve_propagated(tree: NativeTree, prop: tuple[Any, Any, str | None], spec: tuple[Any, ...],
                      rng: np.random.Generator, budget: Budget, timed: Any, root: int, score_from: int,
                      root_goal: bool, progress: Callable[[int, int], None] | None) -> tuple[Any, ...]:
    """The native loop with the native propagator; then the Python tree's records of the new nodes (kept
    tactic states, the actions of edges that drew, switches, refusals) as its own expand would have left them."""
    from ..game.state import RUNNING

    nat, native, _ = prop
    problem = tree.problem
    world = problem.world

    def fetch(j: int) -> Any:
        ns = tree.native_states(j)
        return ns if ns is not None else nat.states_in(tree.tactic_states(j))

    def same(a: int, b: int, sa: Any, sb: Any) -> bool:
        ta = nat.states_out(sa) if sa is not None else tree.tactic_states(a)
        tb = nat.states_out(sb) if sb is not None else tree.tactic_states(b)
        return bool(ta == tb)

    n0 = len(tree)
    nw = world._nw  # type: ignore[attr-defined]
    outcome, (kept, dropped, acts, switches, refused, expansions, rejected, recent), err = _native().solve_propagate(
        tree.core, spec, native, nw, world.game, RUNNING, rng, fetch, same, tree.keep_all,
        tree._t_end, spec[0] == "rrt",
        budget.iterations, budget.nodes, timed, root, score_from, root_goal, progress)
    world.restore(world.snapshot())  # the Python world's cached state is stale: read it again when asked
    mod = _native()
    kc = tree._ctrl
    if type(kc) is not _Lazy:
        kc = tree._ctrl = _Lazy(mod.NativeStates, nat.states_out, kc)
    for i in dropped:
        kc.pop(i, None)
    for j, ns in kept:  # kept natively: the Python tuple is made when first read
        dict.__setitem__(kc, j, ns)
    ka = tree._act
    if type(ka) is not _Lazy:  # the picture's order: sorted (team, id)
        ka = tree._act = _Lazy(mod.ActionRow, _our_actions(sorted(world.state().robots), tree._ours), ka)
    for j, row in acts:  # kept natively: the Python dict is made when first read
        dict.__setitem__(ka, j, row)
    ks = tree._switch
    if type(ks) is not _Lazy:
        ks = tree._switch = _Lazy(mod.SwitchRow, mod.SwitchRow.out, ks)
    for j, sws in switches:  # natively: the tuple of Switch is made when first read
        dict.__setitem__(ks, j, sws)
    for (rule, body), c in refused:
        tree.rejections[rule] = tree.rejections.get(rule, 0) + c
        tree.refused[(rule, body)] = tree.refused.get((rule, body), 0) + c
    rec = tree._recent
    if type(rec) is not _LazyRecent:
        rec = tree._recent = _LazyRecent(tree, nat, rec)
    order = tree._order
    for j, ns, row in recent:  # the newest nodes' records, made when first read (as Tree._add keeps them)
        order.append(j)
        rec[j] = _Pending(ns, row)
        if len(rec) > RECENT:
            del rec[order.popleft()]
    tree.rejected += rejected
    tree.expansions += expansions
    if len(tree) > n0:
        tree._tip = len(tree) - 1
    if err is not None:  # the nodes made before it are the tree's, with their records
        raise err
    return tuple(outcome)



class _Lazy(dict):  # type: ignore[type-arg]
    """A dict of the Python tree's records (``Tree._ctrl``, ``Tree._act``) whose entries from the native
    propagator are native objects of type ``kind`` (a few hundred bytes instead of kilobytes of Python objects
    per node), made Python's by ``convert`` when first read."""

    def __init__(self, kind: type, convert: Callable[[Any], Any], items: dict[int, Any]):
        super().__init__(items)
        self._kind = kind
        self._convert = convert

    def _made(self, j: Any, v: Any) -> Any:
        if type(v) is not self._kind:
            return v
        out = self._convert(v)
        dict.__setitem__(self, j, out)
        return out

    def native(self, j: int) -> Any:
        """Node j's entry natively, or None when it is kept as Python's or not at all."""
        v = dict.get(self, j)
        return v if type(v) is self._kind else None

    def get(self, j: Any, default: Any = None) -> Any:
        v = dict.get(self, j, _MISSING)
        return default if v is _MISSING else self._made(j, v)

    def __getitem__(self, j: Any) -> Any:
        return self._made(j, dict.__getitem__(self, j))

    def pop(self, j: Any, *default: Any) -> Any:
        v = dict.pop(self, j, _MISSING)
        if v is _MISSING:
            if default:
                return default[0]
            raise KeyError(j)
        return self._convert(v) if type(v) is self._kind else v


def _our_actions(ids: list[RobotId], ours: frozenset[RobotId]) -> Callable[[Any], dict[RobotId, RobotAction]]:
    """An ``ActionRow`` (picture index, action) as the Python tree keeps an edge's actions: ours by robot."""

    def convert(row: Any) -> dict[RobotId, RobotAction]:
        return {ids[k]: a for k, a in row.items() if ids[k] in ours}

    return convert


class _Pending:
    """A node's record the native propagator made: its tactic states natively and our robots' actions by
    picture index; the Python record (world state, states, actions) is made when first read."""

    __slots__ = ("states", "row")

    def __init__(self, states: Any, row: Any):
        self.states, self.row = states, row  # NativeStates, ActionRow


class _LazyRecent(dict):  # type: ignore[type-arg]
    """``Tree._recent`` whose entries from the native propagator become records when read."""

    def __init__(self, tree: NativeTree, nat: Any, items: dict[int, Any]):
        super().__init__(items)
        self._tree: NativeTree | None = tree
        self._nat = nat
        self._ids: list[RobotId] | None = None

    def _made(self, j: int, v: Any) -> Any:
        if type(v) is not _Pending:
            return v
        t = self._tree
        assert t is not None, "a released tree's record was read"
        ids = self._ids
        if ids is None:
            ids = self._ids = sorted(t.problem.world.state().robots)
        acts = {ids[k]: a for k, a in v.row.items()}
        rec = (t.problem.world.state_of(t.snap[j]), self._nat.states_out(v.states), acts)
        dict.__setitem__(self, j, rec)
        return rec

    def get(self, j: Any, default: Any = None) -> Any:
        v = dict.get(self, j, _MISSING)
        return default if v is _MISSING else self._made(j, v)

    def __getitem__(self, j: Any) -> Any:
        return self._made(j, dict.__getitem__(self, j))


_MISSING = object()
