"""The planner data (the tree) and the one expansion routine both planners share.

Node = world snapshot + every agent's tactic state + time (+ the world picture, kept for checks and
pictures); edge = the actions applied and the states our tactics were in. Nodes live in parallel lists
(structure of arrays) so a node costs a few list slots, not an object.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..world.physics import Snapshot
from ..world.types import RobotAction, RobotId, WorldState
from .problem import RULES, Problem


class DrawWatch:
    """The run's generator, noting whether anything drew from it (any attribute use counts as a draw)."""

    __slots__ = ("rng", "used")

    def __init__(self, rng: np.random.Generator):
        self.rng = rng
        self.used = False

    def __getattr__(self, name: str) -> Any:
        self.used = True
        return getattr(self.rng, name)


class IndexedSet:
    """A set of ints with O(1) add, remove and uniform random choice."""

    __slots__ = ("items", "pos")

    def __init__(self) -> None:
        self.items: list[int] = []
        self.pos: dict[int, int] = {}

    def add(self, x: int) -> None:
        if x not in self.pos:
            self.pos[x] = len(self.items)
            self.items.append(x)

    def discard(self, x: int) -> None:
        i = self.pos.pop(x, None)
        if i is None:
            return
        last = self.items.pop()
        if last != x:
            self.items[i] = last
            self.pos[last] = i

    def choice(self, rng: np.random.Generator) -> int:
        return self.items[int(rng.random() * len(self.items))]

    def __len__(self) -> int:
        return len(self.items)


@dataclass
class Expansion:
    node: int | None  # index of the new node, None when the new state was invalid
    goal: bool
    busy: bool


class Tree:
    """The search tree. ``expand(i)`` is the hot path: restore, tactics, step, checks, save.

    Where the tree may branch: the tactics are the only source of randomness (sampled skill arguments,
    probabilistic clauses), so expanding a node again only gives a different child if the expansion drew
    random numbers. A node whose first expansion drew is *stochastic* and stays selectable (widening
    re-samples it); one that drew nothing is *exhausted* after its first child. Leaves are selectable where
    a forced continuation stopped (the tactics are not busy, or the chain reached ``max_continuation``)
    and before the horizon.
    """

    def __init__(self, problem: Problem, rng: np.random.Generator, root_ctrl: tuple[Any, ...] | None = None,
                 start: Snapshot | None = None):
        """A tree rooted at ``start`` (default: the problem's start state, whatever the world holds)."""
        self.problem = problem
        self.rng = rng
        world = problem.world
        world.restore(problem.start if start is None else start)
        ws = world.state()
        ctrl = root_ctrl if root_ctrl is not None else problem.controller.initial(ws, rng)
        self.parent: list[int] = [-1]
        self.depth: list[int] = [0]
        self.snap: list[Any] = [world.snapshot()]
        self.ws: list[WorldState] = [ws]
        self.ctrl: list[tuple[Any, ...]] = [ctrl]
        self.busy: list[bool] = [False]
        self.chain: list[int] = [0]
        self.decisions: list[int] = [0]  # stochastic nodes above a node: its decision depth
        self.children: list[int] = [0]
        self.stochastic: list[bool] = [False]
        self.exhausted: list[bool] = [False]
        self.action: list[dict[RobotId, RobotAction] | None] = [None]
        self.switches: list[tuple[Any, ...]] = [()]
        self.expansions = 0
        self.rejected = 0
        self.rejections: dict[str, int] = dict.fromkeys(RULES, 0)  # refused children by rule
        self.refused: dict[tuple[str, str], int] = {}  # ... by (rule, body)
        self.root_violations = problem.validity.violations(ws)  # state rules the start already breaks
        self.root_goal = problem.reached(ws)
        # BK-BGT bookkeeping, counted in decisions: decision depth summed over leaves; children summed over
        # internal stochastic nodes (a deterministic node has one child by construction and would pull the
        # average branching factor to 1).
        self.leaf_depth_sum = 0
        self.n_leaves = 1
        self.n_internal = 0
        self.internal_children = 0
        self.free_leaves = IndexedSet()
        self.free_internal = IndexedSet()
        self.free_leaves.add(0)
        self.listeners: list[Any] = []
        self._watch = DrawWatch(rng)
        self._ours = frozenset(problem.ours)
        h = problem.horizon
        self._t_end = ws.t + h - 0.5 * problem.dt if h is not None else float("inf")

    def __len__(self) -> int:
        return len(self.parent)

    def selectable(self, i: int) -> bool:
        return i in self.free_leaves.pos or i in self.free_internal.pos

    def descends(self, n: int, root: int) -> bool:
        """Whether node n is root or lies below it."""
        depth, parent = self.depth, self.parent
        d = depth[root]
        while depth[n] > d:
            n = parent[n]
        return n == root

    def drop(self, i: int) -> None:
        """Never select node i again (it is off the branch being executed)."""
        self.free_leaves.discard(i)
        self.free_internal.discard(i)

    def continues(self, j: int) -> bool:
        """Forced continuation: keep extending node j (its tactics are busy, its chain not at its cap)."""
        return self.busy[j] and self.chain[j] < self.problem.max_continuation and not self.exhausted[j]

    def _first_expansion(self, i: int, drew: bool) -> None:
        """What expanding node i for the first time says about it: stochastic (may branch) or exhausted."""
        if drew:
            self.stochastic[i] = True
            self.free_leaves.discard(i)
            self.free_internal.add(i)
        else:
            self.exhausted[i] = True
            self.free_leaves.discard(i)

    def expand(self, i: int) -> Expansion:
        """Apply the tactics' actions for one time step from node i; add the child if V holds."""
        p = self.problem
        world = p.world
        self.expansions += 1
        world.restore(self.snap[i])
        watch = self._watch
        watch.rng, watch.used = self.rng, False
        actions, ctrl, busy, switches = p.controller.act(self.ws[i], self.ctrl[i], watch)  # type: ignore[arg-type]
        first = self.children[i] == 0 and not self.stochastic[i]
        contacts = world.step(actions, p.dt)
        ws = world.state()
        bad = p.validity.allows(self.ws[i], ws, contacts)
        if bad is not None:
            self._refuse(bad)
            if first:
                self._first_expansion(i, watch.used)
            return Expansion(None, False, False)
        ours = self._ours  # the edge keeps our robots' actions only: the plan is ours, opponents replay themselves
        mine = {rid: a for rid, a in actions.items() if rid in ours} if len(actions) > len(ours) else actions
        j = self._add(i, ws, world.snapshot(), ctrl, busy, mine, tuple(switches), watch.used)
        return Expansion(j, p.reached(ws), busy)

    def graft(self, i: int, actions: dict[RobotId, RobotAction], ctrl: tuple[Any, ...], busy: bool) -> int | None:
        """Add a child of node i reached by given actions (a warm start from a previous plan), if V holds."""
        p = self.problem
        world = p.world
        world.restore(self.snap[i])
        contacts = world.step(actions, p.dt)
        ws = world.state()
        bad = p.validity.allows(self.ws[i], ws, contacts)
        if bad is not None:
            self._refuse(bad)
            return None
        return self._add(i, ws, world.snapshot(), ctrl, busy, actions, (), True)

    def _refuse(self, bad: tuple[str, str]) -> None:
        self.rejected += 1
        self.rejections[bad[0]] += 1
        self.refused[bad] = self.refused.get(bad, 0) + 1

    def _add(self, i: int, ws: WorldState, snap: Any, ctrl: tuple[Any, ...], busy: bool,
             actions: dict[RobotId, RobotAction], switches: tuple[Any, ...], drew: bool) -> int:
        j = len(self.parent)
        if self.children[i] == 0:
            self.n_leaves -= 1
            self.leaf_depth_sum -= self.decisions[i]
            if not self.stochastic[i]:
                self._first_expansion(i, drew)
            if self.stochastic[i]:
                self.n_internal += 1
        if self.stochastic[i]:
            self.internal_children += 1
        self.children[i] += 1
        p = self.problem
        chain = self.chain[i] % p.max_continuation + 1 if busy else 0
        dd = self.decisions[i] + (1 if self.stochastic[i] else 0)
        self.parent.append(i)
        self.depth.append(self.depth[i] + 1)
        self.snap.append(snap)
        self.ws.append(ws)
        self.ctrl.append(ctrl)
        self.busy.append(busy)
        self.chain.append(chain)
        self.decisions.append(dd)
        self.children.append(0)
        self.stochastic.append(False)
        past_horizon = ws.t >= self._t_end
        self.exhausted.append(past_horizon)  # past the horizon: a leaf for good
        self.action.append(actions)
        self.switches.append(switches)
        self.n_leaves += 1
        self.leaf_depth_sum += dd
        if not past_horizon and (not busy or chain >= p.max_continuation):
            self.free_leaves.add(j)
        for listener in self.listeners:
            listener(j)
        return j

    def path(self, j: int) -> list[int]:
        out = []
        while j >= 0:
            out.append(j)
            j = self.parent[j]
        return out[::-1]

    @property
    def avg_leaf_depth(self) -> float:
        """Average decision depth of the leaves."""
        return self.leaf_depth_sum / self.n_leaves if self.n_leaves else 0.0

    @property
    def avg_branching(self) -> float:
        """Average branching factor over internal stochastic (decision) nodes."""
        return self.internal_children / self.n_internal if self.n_internal else 0.0
