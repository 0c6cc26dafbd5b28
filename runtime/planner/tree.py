"""The planner data (the tree) and the one expansion routine both planners share.

Node = world snapshot + every agent's tactic state + time; edge = the actions of our robots and the
states our tactics were in. Nodes are stored as flat columns (structure of arrays): per node one
``bytes`` snapshot of the world (the only copy of its state: ``tree.ws[j]`` is read back from it), the
numbers of the search in ``array`` columns, and the heuristic score. Tactic states and actions are kept
where they cannot be recomputed - at the root, where the tactics drew random numbers, at the nodes a
planner may select again - and for the latest nodes; elsewhere they are a deterministic function of the
parent (``controller.act`` from the parent's state without a draw) and ``tree.ctrl[j]``/``tree.action[j]``
replay them from the nearest kept ancestor (a chain is at most ``max_continuation`` frames), bit-identical
to what the expansion computed (tested). About 1 KB per node on a 6 v 6 scene instead of 10.
"""

from __future__ import annotations

from array import array
from collections import deque
from collections.abc import Iterator, Sequence
from typing import Any, NamedTuple

import numpy as np

from ..world.physics import Snapshot
from ..world.types import RobotAction, RobotId, WorldState
from .problem import RULES, Problem

CHECKPOINT = 32  # tactic states are kept at every depth divisible by this: a replay is at most this long
RECENT = 1024  # nodes whose world state, tactic states and actions are kept at hand (newest first out)


class DrawWatch:
    """The run's generator, noting whether anything drew from it (any attribute use counts as a draw)."""

    __slots__ = ("rng", "used")

    def __init__(self, rng: np.random.Generator):
        self.rng = rng
        self.used = False

    def __getattr__(self, name: str) -> Any:
        self.used = True
        return getattr(self.rng, name)


class _NoDraw:
    """The generator of a replay: the expansion being replayed drew nothing, so neither may the replay."""

    def __getattr__(self, name: str) -> Any:
        raise RuntimeError("a replayed expansion drew random numbers: the tactics are not deterministic")


NO_DRAW: Any = _NoDraw()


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


def _released(j: int) -> Any:
    raise RuntimeError("the tree was released")


class _Column:
    """A read-only per-node view (``tree.ws``, ``tree.ctrl``, ``tree.action``): ``view[j]``, ``len``, iteration."""

    __slots__ = ("_get", "_tree")

    def __init__(self, tree: Tree, get: Any):
        self._tree = tree
        self._get = get

    def __len__(self) -> int:
        return len(self._tree)

    def __getitem__(self, j: int) -> Any:
        n = len(self._tree)
        if j < 0:
            j += n
        if not 0 <= j < n:
            raise IndexError(f"node {j} not in a tree of {n} nodes")
        return self._get(j)

    def __iter__(self) -> Iterator[Any]:
        get = self._get
        return (get(j) for j in range(len(self._tree)))


class Expansion(NamedTuple):
    """What one expansion gave (a named tuple: one per expansion)."""

    node: int | None  # index of the new node, None when the new state was invalid
    goal: bool
    busy: bool


_new = tuple.__new__
_REFUSED = Expansion(None, False, False)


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
                 start: Snapshot | None = None, keep_all: bool = False):
        """A tree rooted at ``start`` (default: the problem's start state, whatever the world holds).
        ``keep_all`` keeps every node's tactic states and actions (no replays; for checks)."""
        self.problem = problem
        self.rng = rng
        world = problem.world
        world.restore(problem.start if start is None else start)
        ws = world.state()
        ctrl = root_ctrl if root_ctrl is not None else problem.controller.initial(ws, rng)
        self.keep_all = keep_all
        self._init_store(world.snapshot(), problem.score(ws))
        self._goal_ctx = problem.goal_context(ws)  # the tree's own, pointed at each new node (one search thread)
        self.through = False  # continuation mode "decision": chains run on whether or not the tactics are busy
        self._ctrl: dict[int, tuple[Any, ...]] = {0: ctrl}  # kept tactic states
        self._act: dict[int, dict[RobotId, RobotAction]] = {}  # kept actions (edges that drew)
        self._switch: dict[int, tuple[Any, ...]] = {}  # state switches on the edge, where there were any
        # the latest nodes' records: world state, tactic states, actions into the node (every robot's; our
        # robots' are read out by ``actions``), in insertion order (``_order``: the oldest goes first)
        self._recent: dict[int, tuple[WorldState, tuple[Any, ...], dict[RobotId, RobotAction] | None]] = {
            0: (ws, ctrl, None)}
        self._order: deque[int] = deque([0])
        self._tip = 0  # the newest node
        self.ws = _Column(self, self.state)
        self.ctrl = _Column(self, self.tactic_states)
        self.action = _Column(self, self.actions)
        self.switches = _Column(self, lambda j: self._switch.get(j, ()))
        self.busy = _Column(self, lambda j: bool(self._busy[j]))  # b_AND of our tactics at node j
        self.expansions = 0
        self.rejected = 0
        self.replayed = 0  # expansions replayed to recompute tactic states or actions
        self.rejections: dict[str, int] = dict.fromkeys(RULES, 0)  # refused children by rule
        self.refused: dict[tuple[str, str], int] = {}  # ... by (rule, body)
        self.root_violations = problem.validity.violations(ws)  # state rules the start already breaks
        self.root_goal = problem.reached(ws)
        self.listeners: list[Any] = []
        self._watch = DrawWatch(rng)
        self._ours = frozenset(problem.ours)
        h = problem.horizon
        self._t_end = ws.t + h - 0.5 * problem.dt if h is not None else float("inf")

    def __len__(self) -> int:
        return len(self.parent)

    def _init_store(self, snap: Snapshot, score: float) -> None:
        """The node columns with the root in them (native_tree.NativeTree keeps them natively)."""
        self.parent = array("i", [-1])
        self.depth = array("i", [0])
        self.snap: Any = [snap]
        self._busy: Any = bytearray(1)
        self.chain = array("i", [0])
        self.decisions = array("i", [0])  # stochastic nodes above a node: its decision depth
        self.children = array("i", [0])
        self.first_child = array("i", [-1])  # each node's first child (-1: a leaf): its plan goes on there
        self.stochastic: Any = bytearray(1)
        self.exhausted: Any = bytearray(1)
        self.score = array("d", [score])  # the goal's robustness margin (heuristic.py)
        # BK-BGT bookkeeping, counted in decisions: decision depth summed over leaves; children summed over
        # internal stochastic nodes (a deterministic node has one child by construction and would pull the
        # average branching factor to 1).
        self.leaf_depth_sum = 0
        self.n_leaves = 1
        self.n_internal = 0
        self.internal_children = 0
        self.free_leaves: Any = IndexedSet()
        self.free_internal: Any = IndexedSet()
        self.free_leaves.add(0)

    def release(self) -> None:
        """Break the tree's reference cycles (its per-node views and its listeners hold it), so that a dropped
        tree is freed as soon as its last reference goes, not by a cyclic collection; its views are empty
        afterwards."""
        for col in (self.ws, self.ctrl, self.action, self.switches, self.busy):
            col._tree, col._get = (), _released  # type: ignore[assignment]
        self.listeners.clear()

    # -- node contents ---------------------------------------------------------------------------------------
    def state(self, j: int) -> WorldState:
        """Node j's world state (read back from its snapshot; treat it as read-only)."""
        rec = self._recent.get(j)
        if rec is not None:
            return rec[0]
        return self.problem.world.state_of(self.snap[j])  # type: ignore[no-any-return]

    def tactic_states(self, j: int) -> tuple[Any, ...]:
        """Every agent's tactic state at node j."""
        rec = self._recent.get(j)
        if rec is not None:
            return rec[1]
        ctrl = self._ctrl.get(j)
        if ctrl is None:
            ctrl = self._replay(j)[1]
        return ctrl

    def actions(self, j: int) -> dict[RobotId, RobotAction] | None:
        """Our robots' actions on the edge into node j (None at the root)."""
        if j == 0:
            return None
        rec = self._recent.get(j)
        if rec is not None and rec[2] is not None:
            return self._mine(rec[2])
        acts = self._act.get(j)
        if acts is None:
            acts = self._replay(j)[2]
        return acts

    def _mine(self, actions: dict[RobotId, RobotAction]) -> dict[RobotId, RobotAction]:
        """Our robots' actions out of every robot's (the edge keeps ours only: opponents replay themselves)."""
        ours = self._ours
        return {rid: a for rid, a in actions.items() if rid in ours} if len(actions) > len(ours) else actions

    def _replay(self, j: int) -> tuple[WorldState, tuple[Any, ...], dict[RobotId, RobotAction]]:
        """Recompute node j's tactic states and the actions into it: ``controller.act`` from the nearest
        ancestor whose tactic states are known, down to j (no expansion on the way drew: they are kept)."""
        down = [j]
        k = self.parent[j]
        while k not in self._ctrl and k not in self._recent:
            down.append(k)
            k = self.parent[k]
        ctrl = self.tactic_states(k)
        ws = self.state(k)
        act = self.problem.controller.act
        ours = self._ours
        out: Any = None
        for c in reversed(down):
            actions, ctrl, _, _ = act(ws, ctrl, NO_DRAW)
            self.replayed += 1
            mine = {rid: a for rid, a in actions.items() if rid in ours} if len(actions) > len(ours) else actions
            kept = self._ctrl.get(c)
            if kept is not None:
                ctrl = kept  # the same values; keep the stored objects
            ws = self.state(c)
            out = (ws, ctrl, self._act.get(c, mine))
            self._remember(c, out)
        return out  # type: ignore[no-any-return]

    def _remember(self, j: int, rec: tuple[WorldState, tuple[Any, ...], dict[RobotId, RobotAction] | None]) -> None:
        recent = self._recent
        if j not in recent:
            self._order.append(j)
        recent[j] = rec
        if len(recent) > RECENT:
            del recent[self._order.popleft()]  # the first key of the dict, without its scan past deleted slots

    def snapshot(self, j: int) -> Snapshot:
        return self.snap[j]

    # -- selection -------------------------------------------------------------------------------------------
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

    def resume(self, j: int) -> None:
        """Make leaf j selectable although its forced continuation is not finished (a search cut short by its
        budget, or a chain the closed loop extended): the next search goes on from it instead of losing the
        whole branch below it (its tactics being busy, no other node there would be selectable)."""
        if self.children[j] == 0 and not self.exhausted[j]:
            self.free_leaves.add(j)

    def continues(self, j: int) -> bool:
        """Forced continuation: keep extending node j (its tactics are busy, its chain not at its cap)."""
        if not (self.through or self._busy[j]):
            return False
        return self.chain[j] < self.problem.max_continuation and not self.exhausted[j]

    def _first_expansion(self, i: int, drew: bool) -> None:
        """What expanding node i for the first time says about it: stochastic (may branch) or exhausted."""
        if drew:
            self.stochastic[i] = True
            self.free_leaves.discard(i)
            self.free_internal.add(i)
        else:
            self.exhausted[i] = True
            self.free_leaves.discard(i)
            if i and i not in self._act and self.depth[i] % CHECKPOINT and not self.keep_all:
                self._ctrl.pop(i, None)  # never expanded again: replayable from its parent

    # -- expansion -------------------------------------------------------------------------------------------
    def expand(self, i: int) -> Expansion:
        """Apply the tactics' actions for one time step from node i; add the child if V holds."""
        p = self.problem
        world = p.world
        self.expansions += 1
        rec = self._recent.get(i)
        if rec is not None:
            ws_i, ctrl_i = rec[0], rec[1]
            if not world.holds(ws_i):  # the newest node is still in the world after its own step
                world.restore(self.snap[i])
        else:
            world.restore(self.snap[i])
            ws_i = world.state()
            ctrl_i = self.tactic_states(i)
        watch = self._watch
        watch.rng = self.rng
        watch.used = False
        actions, ctrl, busy, switches = p.controller.act(ws_i, ctrl_i, watch)  # type: ignore[arg-type]
        contacts = world.step(actions, p.dt)
        ws = world.state()
        bad = p.validity.allows(ws_i, ws, contacts)
        if bad is not None:
            self._refuse(bad)
            if self.children[i] == 0 and not self.stochastic[i]:  # its first expansion
                self._first_expansion(i, watch.used)
            return _REFUSED
        j = self._add(i, ws, world.snapshot(), ctrl, busy, actions, switches, watch.used)
        return _new(Expansion, (j, p.reached_at(self._goal_ctx), busy))  # _add pointed it at ws

    def graft_sent(self, i: int, ours: dict[RobotId, RobotAction], ctrl: tuple[Any, ...]) -> int | None:
        """Add the child of node i that a step already sent leads to (the closed loop's frame): our robots'
        actions and tactic states as sent, the other robots' as the controller gives them at node i. The
        child is selectable, so a search below it starts where the robots will be. None if V fails."""
        p = self.problem
        world = p.world
        world.restore(self.snap[i])
        ws_i = world.state()
        watch = self._watch
        watch.rng, watch.used = self.rng, False
        acts, produced, _, _ = p.controller.act(ws_i, self.tactic_states(i), watch)  # type: ignore[arg-type]
        step = {rid: a for rid, a in acts.items() if rid not in self._ours}
        step.update(ours)
        agents = p.controller.agents
        mixed = tuple(c if a.ours else o for a, c, o in zip(agents, ctrl, produced, strict=True))
        contacts = world.step(step, p.dt)
        ws = world.state()
        bad = p.validity.allows(ws_i, ws, contacts)
        if bad is not None:
            self._refuse(bad)
            return None
        j = self._add(i, ws, world.snapshot(), mixed, True, dict(ours), (), True)
        self.resume(j)
        return j

    def _refuse(self, bad: tuple[str, str]) -> None:
        self.rejected += 1
        self.rejections[bad[0]] = self.rejections.get(bad[0], 0) + 1  # a game rule's name once it refused one
        self.refused[bad] = self.refused.get(bad, 0) + 1

    def _add(self, i: int, ws: WorldState, snap: Snapshot, ctrl: tuple[Any, ...], busy: bool,
             actions: dict[RobotId, RobotAction], switches: Sequence[Any], drew: bool) -> int:
        """Add child j of node i: ``actions`` every robot's on the edge (the kept copy is ours only)."""
        parent = self.parent
        j = len(parent)
        children, stochastic, decisions, depth = self.children, self.stochastic, self.decisions, self.depth
        nc = children[i]
        keep_all = self.keep_all
        if nc == 0:  # leaf i becomes internal and j a leaf: the leaf count stays, their depth sum gains j's
            # decisions less i's (1 if i is a decision, else 0)
            self.first_child[i] = j
            if not stochastic[i]:
                if drew:
                    self._first_expansion(i, True)
                else:  # _first_expansion(i, False), written out: the forced chain's every frame
                    self.exhausted[i] = True
                    if i in self.free_leaves.pos:
                        self.free_leaves.discard(i)
                    if i and depth[i] % CHECKPOINT and not keep_all and i not in self._act:
                        self._ctrl.pop(i, None)  # never expanded again: replayable from its parent
            stoch = stochastic[i]
            if stoch:
                self.n_internal += 1
                self.internal_children += 1
                self.leaf_depth_sum += 1
        else:
            stoch = stochastic[i]
            if stoch:
                self.internal_children += 1
            self.n_leaves += 1
            self.leaf_depth_sum += decisions[i] + 1 if stoch else decisions[i]
        children[i] = nc + 1
        p = self.problem
        cap = p.max_continuation
        through = self.through
        chain = self.chain[i] % cap + 1 if busy or through else 0
        dd = decisions[i] + 1 if stoch else decisions[i]
        d = depth[i] + 1
        parent.append(i)
        depth.append(d)
        self.snap.append(snap)
        self._busy.append(1 if busy else 0)
        self.chain.append(chain)
        decisions.append(dd)
        children.append(0)
        self.first_child.append(-1)
        stochastic.append(0)
        past_horizon = ws.t >= self._t_end
        self.exhausted.append(1 if past_horizon else 0)  # past the horizon: a leaf for good
        ctx = self._goal_ctx
        ctx.world = ws
        self.score.append(p.score_at(ctx))
        free = not past_horizon and (chain >= cap or not (busy or through))
        if drew or free or keep_all or not d % CHECKPOINT:  # may be expanded again, cannot be replayed, or a
            # checkpoint that bounds replays: keep
            self._ctrl[j] = ctrl
        if drew or keep_all:
            self._act[j] = self._mine(actions)
        if switches:
            self._switch[j] = tuple(switches)
        recent = self._recent  # _remember(j, ...): j is new
        self._order.append(j)
        recent[j] = (ws, ctrl, actions)
        if len(recent) > RECENT:
            del recent[self._order.popleft()]
        self._tip = j
        if free:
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
