"""BK-BGT and BK-RRT over tactic executions, behind one interface:
``planner.solve(problem, budget, seed) -> Result`` (plan or failure, best node, statistics)."""

from __future__ import annotations

import abc
import math
from array import array
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from ..core import resolve
from .problem import Budget, Problem, Termination
from .tree import Expansion, Tree


@dataclass
class Stats:
    iterations: int = 0
    nodes: int = 0
    rejected: int = 0
    elapsed: float = 0.0
    widen: int = 0
    deepen: int = 0
    # what ran each expansion on the native core: "native" (runtime/planner/native_tree.py's native propagator),
    # else why the tree's Python expand did ("" on the Python core); not part of a result's identity
    propagator: str = field(default="", compare=False)

    @property
    def expansions_per_second(self) -> float:
        return self.iterations / self.elapsed if self.elapsed > 0 else 0.0


@dataclass
class Result:
    solved: bool
    goal_node: int | None  # the node in X_obj, when solved
    best_node: int  # the goal node, or the node nearest the goal by the heuristic
    best_score: float
    tree: Tree
    stats: Stats
    planner: str
    seed: int
    rejections: dict[str, int] = field(default_factory=dict)
    stop: str = ""  # why the search ended (goal, budget, or why no node can be extended)

    @property
    def path(self) -> list[int]:
        return self.tree.path(self.best_node)


class Planner(Protocol):
    """What a planner offers (the closed loop and `tactic plan` use nothing else): a name and ``solve``.

    ``solve`` grows ``tree`` (a new one rooted at the problem's start state when None) until a node is in
    X_obj or the budget ends; ``root`` restricts the search to the subtree below that node (the branch
    being executed), ``score_from`` the nodes scored for the best node (``root`` and indices from there
    on), ``clock`` measures the time budget (default ``time.perf_counter``; e.g. ``time.process_time``).
    """

    name: str

    def solve(self, problem: Problem, budget: Budget, seed: int,
              progress: Callable[[int, int], None] | None = None, tree: Tree | None = None,
              clock: Callable[[], float] | None = None, root: int = 0, score_from: int = 0) -> Result: ...


class PlannerBase(abc.ABC):
    """The search loop shared by the planners: a subclass chooses the node to extend (``select``)."""

    name = "base"
    continuation = "busy"  # forced continuation: "busy" (Zickler: while b_AND) or "decision" (see BGTPlanner)
    core = "python"  # where the search loop runs: "python" or "native" (BGTPlanner/RRTPlanner take ``core=``)

    @abc.abstractmethod
    def select(self, tree: Tree) -> int:
        """The node to extend next, or -1 when no node is selectable."""

    def setup(self, tree: Tree) -> None:  # noqa: B027 - optional hook
        """Prepare per-solve data (e.g. a nearest-neighbour index)."""

    def release(self, tree: Tree) -> None:
        """Drop the per-solve data kept for ``tree`` (a dropped tree is then referenced by nothing here)."""
        if getattr(self, "_tree", None) is tree:
            self._tree: Tree | None = None

    def continues(self, tree: Tree, j: int) -> bool:
        """Whether the forced chain goes on from node j (default: the tree's rule, ``Tree.continues``)."""
        return tree.continues(j)

    def expand(self, tree: Tree, i: int) -> Expansion:
        """One expansion of node i (default: ``Tree.expand``)."""
        return tree.expand(i)

    def new_tree(self, problem: Problem, rng: np.random.Generator, root_ctrl: tuple[Any, ...] | None = None) -> Tree:
        """A tree for this planner's searches: stored natively when its core is native."""
        if self.core == "native":
            from .native_tree import NativeTree

            return NativeTree(problem, rng, root_ctrl=root_ctrl)
        return Tree(problem, rng, root_ctrl=root_ctrl)

    def setup_native(self, tree: Tree) -> None:
        """``setup`` for the native loop (which keeps its own bookkeeping in the tree's storage)."""
        self.setup(tree)

    def native_spec(self, problem: Problem) -> tuple[Any, ...] | None:
        """This planner as the native loop knows it, or None: its loop runs in Python (a planner of its own,
        or a subclass that overrides select, expand or continues)."""
        return None

    def _overrides(self, base: type) -> bool:
        """Whether this planner's class changes the search steps of ``base`` (then the loop stays Python)."""
        cls = type(self)
        return any(getattr(cls, m) is not getattr(base, m)
                   for m in ("select", "expand", "continues", "setup", "setup_native"))

    def solve(self, problem: Problem, budget: Budget, seed: int,
              progress: Callable[[int, int], None] | None = None, tree: Tree | None = None,
              clock: Callable[[], float] | None = None, root: int = 0, score_from: int = 0) -> Result:
        """Grow a tree from the problem's start state until a node is in X_obj or the budget ends.

        With an existing ``tree``, ``root`` restricts the search to the subtree below that node (the
        branch being executed; nodes elsewhere are dropped as they come up) and the best node is looked
        for among the nodes from index ``score_from`` on (and ``root``). ``Result.stop`` says why it ended.
        """
        if self.core == "native":
            from .native_tree import NativeTree, solve_native

            if tree is None or isinstance(tree, NativeTree):
                return solve_native(self, problem, budget, seed, progress, tree, clock, root, score_from)
        return self.solve_python(problem, budget, seed, progress, tree, clock, root, score_from)

    def solve_python(self, problem: Problem, budget: Budget, seed: int,
                     progress: Callable[[int, int], None] | None = None, tree: Tree | None = None,
                     clock: Callable[[], float] | None = None, root: int = 0, score_from: int = 0) -> Result:
        """``solve`` with the loop in Python (the reference; any tree, any planner)."""
        rng = np.random.default_rng(seed)
        if tree is None:
            tree = Tree(problem, rng)
        else:
            tree.rng = rng
        problem.prepare(tree.ws[0], tree.ctrl[0])  # the tactics compiled before the clock starts
        term = Termination(budget, clock) if clock is not None else Termination(budget)
        tree.through = self.continuation == "decision"
        self.setup(tree)
        stats = Stats()
        root_goal = tree.root_goal if root == 0 else problem.reached(tree.ws[root])
        goal_node = root if root_goal else None
        refused0 = dict(tree.refused)
        it = 0
        stuck = False
        while goal_node is None and not term.done(it, len(tree)):
            src = self.select(tree)
            while root and src >= 0 and not tree.descends(src, root):
                tree.drop(src)
                src = self.select(tree)
            if src < 0:  # no node can give a new child: the tactics' whole tree of outcomes is explored
                stuck = True
                break
            # extend, then keep extending the node just made while the tactics are busy (forced continuation)
            while True:
                ex = self.expand(tree, src)
                it += 1
                if ex.node is None:
                    break
                if ex.goal:
                    goal_node = ex.node
                    break
                if not self.continues(tree, ex.node):
                    break
                if term.done(it, len(tree)):
                    tree.resume(ex.node)  # a chain cut short by the budget goes on in the next search
                    break
                src = ex.node
            if progress is not None and (it & 63) == 0:
                progress(it, len(tree))
        score = tree.score  # every node's heuristic score, computed when it was added
        if goal_node is not None:
            best, best_score = goal_node, max(0.0, score[goal_node])
        else:  # the node nearest the goal by the heuristic
            best, best_score = root, score[root]
            for j in range(max(score_from, root + 1), len(tree)):
                s = score[j]
                if s > best_score and (root == 0 or tree.descends(j, root)):
                    best, best_score = j, s
        stats.iterations = it
        stats.nodes = len(tree)
        stats.rejected = tree.rejected
        stats.elapsed = term.elapsed()
        stats.widen = getattr(self, "widen", 0)
        stats.deepen = getattr(self, "deepen", 0)
        stop = stop_reason(tree, goal_node, stuck, term, it, refused0, root)
        return Result(goal_node is not None, goal_node, best, best_score, tree, stats, self.name, seed,
                      dict(tree.rejections), stop)


_Base = PlannerBase  # the former private name


def stop_reason(tree: Tree, goal_node: int | None, stuck: bool, term: Termination, it: int,
                refused0: dict[tuple[str, str], int], root: int = 0) -> str:
    """Why a search ended, in words: the goal, the budget, or why no node can be extended."""
    if goal_node is not None:
        return "goal reached" if it else "the start state is in the goal set"
    if not stuck:
        b = term.budget
        if it >= b.iterations:
            return f"iteration budget ({b.iterations}) spent"
        if b.nodes is not None and len(tree) >= b.nodes:
            return f"node budget ({b.nodes}) reached"
        return f"time budget ({b.seconds:g} s) spent"
    refused = {k: v - refused0.get(k, 0) for k, v in tree.refused.items() if v > refused0.get(k, 0)}
    top = sorted(refused.items(), key=lambda kv: (-kv[1], kv[0]))
    why = "; ".join(f"{n} children refused by the {rule} rule for {body}" for (rule, body), n in top[:3])
    start = ", ".join(f"the {rule} rule for {body}" for rule, body in sorted(tree.root_violations))
    if root == 0 and len(tree) == 1:
        msg = "no node can be extended: every expansion of the start state was refused"
        if start:
            msg += f" (the start state breaks {start})"
        return msg + (f": {why}" if why else "")
    if not any(tree.stochastic):  # nothing drew a random number: one way to play the tactics out
        msg = ("no node can be extended: the tactics made no random choice, so there was one way to play them "
               "out and it was followed to its end (past the horizon, or refused). The planner searches over "
               "the tactics' random choices: give one a sampled argument (`Kick(target ~ "
               "uniform(opponent_goal_mouth))`) or a probabilistic branch (`when done: 0.7 -> shoot, 0.3 -> "
               "pass`)")
        return msg + (f"; {why}" if why else "")
    msg = ("no node can be extended: the tactics' outcomes are explored (every node is exhausted, past the "
           "horizon or refused)")
    return msg + (f"; {why}" if why else "")


WIDENING_EXPONENT = 0.5
"""Progressive widening at decision nodes: a decision with n frames explored below it (before the next
decision) may have ``1 + (n / decision_frames) ** WIDENING_EXPONENT`` children (docs/planner.md). With the
exponent near 1 (0.93 until issue 25) each child keeps about ``decision_frames`` frames however much is
explored, so no branch gets much deeper than that past a decision; at 0.5 a child's share grows as
``sqrt(n * decision_frames)``: goals a long deterministic stretch after the decisions are reachable again."""


class BGTPlanner(PlannerBase):
    """Behavioral Kinodynamic Balanced Growth Trees (Zickler 2010): compare the average leaf depth with
    the average branching factor over internal nodes; above ``mu`` widen from a random non-busy internal
    node, else deepen from a random non-busy leaf.

    Inside that rule, **progressive widening at the decision nodes** (``decision_frames=K``, default 50;
    None: off, Zickler's plain rule): a decision (a node whose expansion drew) with n frames explored below
    it before the next decision may have ``1 + (n / K) ** A`` children (``widening=A``, default 0.5: the
    children's frames grow as ``sqrt(n K)``, so branches still reach far past a decision); when the rule deepens a leaf
    whose decision has fewer, that decision is widened instead, and a forced chain stops where its decision
    becomes due. The leaf to deepen is the better of two random free leaves by the goal's heuristic, and a
    child identical to one its decision already has (same world and tactic states: a deterministic branch
    drawn again) is dropped. So a decision whose outcome shows within about K frames (an aim and its shot)
    is re-sampled instead of followed to the horizon, while decisions that come every few frames (a
    wandering GoTo) keep deep rollouts.

    ``continuation="decision"`` (default): a forced chain runs on through the frames where the tactics are
    not busy (those are deterministic: a node whose expansion draws nothing has one child whenever it is
    expanded) up to ``max_continuation`` frames or until its decision is due, so that a sampled decision
    is followed to its outcome before the planner chooses again. ``"busy"`` (Zickler's): the chain runs
    while the tactics are busy. ``BGTPlanner(continuation="busy", decision_frames=None)`` is Zickler's
    BK-BGT as the project had it before (docs/planner.md, modes and their measured effect)."""

    name = "bgt"

    def __init__(self, mu: float = 100.0, continuation: str = "decision", decision_frames: float | None = 50.0,
                 widening: float = WIDENING_EXPONENT, core: str | None = None):
        """``core``: where the search loop and the tree live, ``python``, ``native`` or ``auto`` (None:
        ``$TACTIC_CORE``, runtime/core.py); both give the same plans."""
        if not mu > 0:
            raise ValueError("mu must be positive")
        if continuation not in ("busy", "decision"):
            raise ValueError(f"continuation must be 'busy' or 'decision', got {continuation!r}")
        if decision_frames is not None and not decision_frames > 0:
            raise ValueError("decision_frames must be positive")
        if not widening > 0:
            raise ValueError("widening must be positive")
        self.core = resolve(core)
        self.mu = mu
        self.widening = widening
        self.continuation = continuation
        self.decision_frames = decision_frames
        self.widen = 0
        self.deepen = 0
        self.duplicates = 0  # children dropped as identical to a sibling
        self._tree = None
        self._zone = array("i")  # per node: its nearest decision ancestor (-1: none)
        self._below: dict[int, int] = {}  # per decision: frames explored below it before the next decision
        self._kids: dict[int, list[int]] = {}  # per decision: its children

    def setup_native(self, tree: Tree) -> None:
        self.widen = self.deepen = self.duplicates = 0  # the widening bookkeeping is the native tree's

    def native_spec(self, problem: Problem) -> tuple[Any, ...] | None:
        if self._overrides(BGTPlanner):
            return None
        return ("bgt", float(self.mu), None if self.decision_frames is None else float(self.decision_frames),
                float(self.widening))

    def setup(self, tree: Tree) -> None:
        self.widen = self.deepen = self.duplicates = 0
        if self.decision_frames is None or self._tree is tree:  # solving again on the same tree: up to date
            return
        self._tree = tree
        self._zone = array("i", [-1])
        self._below = {}
        self._kids = {}
        for j in range(1, len(tree)):
            self._note(tree, j)
        tree.listeners.append(lambda j: self._note(tree, j))

    def _note(self, tree: Tree, j: int) -> None:
        i = tree.parent[j]
        if tree.stochastic[i]:
            z = i
            self._kids.setdefault(i, []).append(j)
        else:
            z = self._zone[i]
        self._zone.append(z)
        if z >= 0:
            self._below[z] = self._below.get(z, 0) + 1

    def wants_widening(self, tree: Tree, j: int) -> int:
        """Node j's decision if progressive widening allows it more children than it has, else -1."""
        d = self._zone[j]
        if d < 0 or self.decision_frames is None or not tree.selectable(d):
            return -1
        allowed = 1 + int((self._below.get(d, 0) / self.decision_frames) ** self.widening)
        return d if tree.children[d] < allowed else -1

    def expand(self, tree: Tree, i: int) -> Expansion:
        ex = tree.expand(i)
        j = ex.node
        if j is None or self.decision_frames is None or not tree.stochastic[i]:
            return ex
        snap, kids = tree.snap[j], self._kids[i]
        for k in kids[:-1]:
            if tree.snap[k] == snap and tree.ctrl[k] == tree.ctrl[j]:  # a deterministic branch drawn again
                kids.pop()
                tree.drop(j)
                tree.exhausted[j] = True
                self.duplicates += 1
                return Expansion(None, False, False)
        return ex

    def continues(self, tree: Tree, j: int) -> bool:
        if not tree.continues(j):
            return False
        if self.decision_frames is not None and self.wants_widening(tree, j) >= 0:
            tree.resume(j)  # its decision is re-sampled first; the chain may go on from here later
            return False
        return True

    def select(self, tree: Tree) -> int:
        b = tree.avg_branching
        ratio = tree.avg_leaf_depth / b if b > 0 else math.inf
        if ratio > self.mu and len(tree.free_internal):
            self.widen += 1
            return tree.free_internal.choice(tree.rng)
        leaves = tree.free_leaves
        if len(leaves):
            leaf = leaves.choice(tree.rng)
            if self.decision_frames is not None:
                other = leaves.choice(tree.rng)
                if tree.score[other] > tree.score[leaf]:
                    leaf = other
                d = self.wants_widening(tree, leaf)
                if d >= 0:
                    self.widen += 1
                    return d
            self.deepen += 1
            return leaf
        if len(tree.free_internal):
            self.widen += 1
            return tree.free_internal.choice(tree.rng)
        return -1


class RRTPlanner(PlannerBase):
    """Behavioral Kinodynamic RRT: extend the selectable node nearest to a random state sample, in a
    metric over the ball and our robots' positions (ball weighted ``ball_weight``)."""

    name = "rrt"

    def __init__(self, ball_weight: float = 2.0, core: str | None = None):
        """``core``: as BGTPlanner's."""
        self.ball_weight = ball_weight
        self.core = resolve(core)

    def _box(self, p: Problem) -> tuple[list[float], list[float], list[float]]:
        """The metric's weights and the sample box: the ball's and our robots' positions on the field."""
        n = len(p.ours)
        f = p.world.field
        lo = [-f.half_length, -f.half_width] * (1 + n)
        return [self.ball_weight] * 2 + [1.0] * (2 * n), lo, [-x for x in lo]

    def native_spec(self, problem: Problem) -> tuple[Any, ...] | None:
        if self._overrides(RRTPlanner):
            return None
        w, lo, hi = self._box(problem)
        return ("rrt", w, lo, hi)

    def setup_native(self, tree: Tree) -> None:
        if getattr(self, "_tree", None) is tree:
            return
        self._tree = tree
        core, ours = tree.core, tree.problem.ours  # type: ignore[attr-defined]
        core.set_dim(2 + 2 * len(ours))

        def note(j: int) -> None:
            core.set_feature(j, self._row(tree.ws[j], ours))

        for i in range(len(tree)):
            note(i)
        tree.listeners.append(note)

    @staticmethod
    def _row(ws: Any, ours: Any) -> list[float]:
        row = [ws.ball.x, ws.ball.y]
        for rid in ours:
            r = ws.robots.get(rid)
            row += [r.x, r.y] if r is not None else [0.0, 0.0]
        return row

    def setup(self, tree: Tree) -> None:
        if getattr(self, "_tree", None) is tree:  # solving again on the same tree: the index is up to date
            return
        self._tree = tree
        p = tree.problem
        self._ours = p.ours
        self._dim = 2 + 2 * len(self._ours)
        self._cap = 1024
        self._feat = np.zeros((self._cap, self._dim))
        self._w = np.array([self.ball_weight] * 2 + [1.0] * (self._dim - 2))
        f = p.world.field
        self._lo = np.array([-f.half_length, -f.half_width] * (1 + len(self._ours)))
        self._hi = -self._lo
        for i in range(len(tree)):
            self._add(tree, i)
        tree.listeners.append(lambda j: self._add(tree, j))

    def _add(self, tree: Tree, j: int) -> None:
        if j >= self._cap:
            self._cap *= 2
            feat = np.zeros((self._cap, self._dim))
            feat[: len(self._feat)] = self._feat
            self._feat = feat
        ws = tree.ws[j]
        row = [ws.ball.x, ws.ball.y]
        for rid in self._ours:
            r = ws.robots.get(rid)
            row += [r.x, r.y] if r is not None else [0.0, 0.0]
        self._feat[j] = row

    def select(self, tree: Tree) -> int:
        free = tree.free_leaves.items + tree.free_internal.items
        if not free:
            return -1
        idx = np.array(free)
        sample = tree.rng.uniform(self._lo, self._hi)
        d = ((self._feat[idx] - sample) ** 2 * self._w).sum(axis=1)
        return int(idx[int(np.argmin(d))])


PLANNERS: dict[str, Callable[..., PlannerBase]] = {}
"""The planners by name (`tactic plan --planner NAME`); add one with :func:`register_planner`."""


def register_planner(name: str, factory: Callable[..., PlannerBase]) -> None:
    """Make a planner known by name; ``factory(**options)`` builds one (e.g. the class)."""
    if not name.isidentifier():
        raise ValueError(f"planner name {name!r} must be an identifier")
    PLANNERS[name] = factory


register_planner("bgt", BGTPlanner)
register_planner("rrt", RRTPlanner)


def make_planner(name: str, **options: Any) -> PlannerBase:
    """A planner by its registered name; ``options`` its constructor's (e.g. ``mu`` for bgt)."""
    try:
        factory = PLANNERS[name]
    except KeyError:
        raise ValueError(f"unknown planner {name!r}: use one of {', '.join(PLANNERS)}") from None
    return factory(**options)
