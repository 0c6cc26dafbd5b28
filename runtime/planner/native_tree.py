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
    term = Termination(budget, clock) if clock is not None else Termination(budget)
    tree.through = planner.continuation == "decision"
    planner.setup_native(tree)
    root_goal = tree.root_goal if root == 0 else problem.reached(tree.ws[root])
    refused0 = dict(tree.refused)
    ctrl = tree.ctrl
    goal_node, stuck, it, best, best_score, widen, deepen, dups = _native().solve_tree(
        tree.core, spec, tree.expand, lambda a, b: ctrl[a] == ctrl[b], rng.random, budget.iterations,
        budget.nodes, term.done if budget.seconds is not None else None, root, score_from, root_goal, progress)
    if hasattr(planner, "widen"):
        planner.widen, planner.deepen, planner.duplicates = widen, deepen, dups  # type: ignore[attr-defined]
    stats = Stats(iterations=it, nodes=len(tree), rejected=tree.rejected, elapsed=term.elapsed(),
                  widen=getattr(planner, "widen", 0), deepen=getattr(planner, "deepen", 0))
    stop = stop_reason(tree, goal_node, stuck, term, it, refused0, root)
    return Result(goal_node is not None, goal_node, best, best_score, tree, stats, planner.name, seed,
                  dict(tree.rejections), stop)
