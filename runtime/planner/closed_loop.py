"""Closed-loop execution: plan, execute a few frames of the plan while planning again from the observed
state, warm-started with the rest of the previous plan (Zickler executed 3 frames per planning frame)."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..world.types import RobotAction, RobotId, WorldState
from .planners import _Base
from .problem import Budget, Problem
from .tree import Tree


@dataclass
class _Step:
    actions: dict[RobotId, RobotAction]
    ctrl: tuple[Any, ...]
    busy: bool
    expect: WorldState  # the state the step is planned to be applied from


def _deviation(a: WorldState, b: WorldState, robots: tuple[RobotId, ...]) -> float:
    """Largest position difference (m) of the ball and our robots between two states."""
    d = math.hypot(a.ball.x - b.ball.x, a.ball.y - b.ball.y)
    for rid in robots:
        ra, rb = a.robots.get(rid), b.robots.get(rid)
        if ra is not None and rb is not None:
            d = max(d, math.hypot(ra.x - rb.x, ra.y - rb.y))
    return d


@dataclass
class Replanner:
    """A controller ``(WorldState) -> actions of our robots`` that replans every ``execute_frames`` frames.

    ``problem.world`` is the planner's own world: each replan teleports it to the observed state.
    """

    problem: Problem
    planner: _Base
    budget: Budget
    execute_frames: int = 3
    seed: int = 0
    warm_start_frames: int = 60  # how much of an unsolved previous plan is re-simulated into the new tree
    tolerance: float = 0.03  # a solved plan is kept while the world stays within this of its prediction (m)
    kept: int = 0
    replans: int = 0
    solved_replans: int = 0
    planning_time: float = 0.0
    last_solved: bool = False
    _queue: list[_Step] = field(default_factory=list)
    _ctrl: tuple[Any, ...] | None = None
    _since: int = 0
    _score: Any = None

    def reset(self) -> None:
        self._queue, self._ctrl, self._since = [], None, 0

    def __call__(self, ws: WorldState) -> dict[RobotId, RobotAction]:
        if not self._queue or self._since >= self.execute_frames:
            if (self.last_solved and self._queue
                    and _deviation(ws, self._queue[0].expect, self.problem.ours) <= self.tolerance):
                self.kept += 1  # the world follows the solved plan: keep executing it
                self._since = 0
            else:
                self._replan(ws)
        self._since += 1
        if not self._queue:
            return {rid: RobotAction() for rid in self.problem.ours}
        step = self._queue.pop(0)
        self._ctrl = step.ctrl
        ours = set(self.problem.ours)
        return {rid: a for rid, a in step.actions.items() if rid in ours}

    def status(self) -> str:
        return (f"replans {self.replans} ({self.solved_replans} solved, {self.kept} kept), "
                f"plan {len(self._queue)} frames, "
                f"planning {self.planning_time:.2f} s")

    def _replan(self, ws: WorldState) -> None:
        t0 = time.perf_counter()
        p = self.problem
        p.world.set_state(ws)
        rng = np.random.default_rng(self.seed + self.replans)
        self.replans += 1
        tree = Tree(p, rng, root_ctrl=self._ctrl)
        # warm start: the rest of the previous plan, re-simulated from the observed state
        node, goal = 0, None
        for st in (self._queue if self.last_solved else self._queue[: self.warm_start_frames]):
            j = tree.graft(node, st.actions, st.ctrl, st.busy)
            if j is None:
                break
            node = j
            if p.reached(tree.ws[j]):
                goal = j
                break
        if goal is not None:
            path = tree.path(goal)
            self.last_solved = True
        else:
            res = self.planner.solve(p, self.budget, self.seed + self.replans, tree=tree)
            path = res.path if res.solved else self._best_executable(tree)
            self.last_solved = res.solved
        if self.last_solved:
            self.solved_replans += 1
        self._queue = [_Step(tree.action[j] or {}, tree.ctrl[j], tree.busy[j], tree.ws[tree.parent[j]])
                       for j in path[1:]]
        self._since = 0
        self.planning_time += time.perf_counter() - t0


    def _best_executable(self, tree: Tree) -> list[int]:
        """No goal yet: the path to the node nearest the goal among those at least ``execute_frames`` deep
        (a shallower best node would leave the robots nothing to do until the next replan)."""
        if self._score is None:
            from tactic_dsl.registry import default_registry

            from .heuristic import robustness

            self._score = robustness(self.problem.goal, self.problem.registry or default_registry())  # type: ignore
        deep = [j for j in range(len(tree)) if tree.depth[j] >= self.execute_frames] or list(range(len(tree)))
        p = self.problem
        best = max(deep, key=lambda j: (self._score(p.context(tree.ws[j])), -j))
        return tree.path(best)


@dataclass
class AnytimeReplanner:
    """A controller ``(WorldState) -> our robots' actions`` that keeps one tree across frames (Zickler's
    cadence: execute while planning goes on): each frame it searches below the node it is executing for
    ``budget`` (e.g. most of a frame), then takes one step along the path to the goal node or, before one is
    found, to the node nearest the goal. When the world leaves the prediction by more than ``tolerance``
    (an opponent chose otherwise, vision noise) or the tree reaches ``max_nodes``, it starts a new tree from
    the observed state.
    """

    problem: Problem
    planner: _Base
    budget: Budget
    seed: int = 0
    tolerance: float = 0.03
    max_nodes: int = 40000
    replans: int = 0  # trees started
    solved_replans: int = 0  # trees in which a goal node was found
    frames: int = 0
    planning_time: float = 0.0
    _tree: Tree | None = None
    _next: int | None = None
    _ctrl: tuple[Any, ...] | None = None
    _best: int = 0
    _best_score: float = -math.inf
    _solved: bool = False
    _score: Any = None

    def status(self) -> str:
        n = len(self._tree) if self._tree is not None else 0
        return f"trees {self.replans} ({self.solved_replans} reached the goal), tree {n} nodes, " \
               f"planning {self.planning_time:.2f} s"

    def _score_of(self, tree: Tree, j: int) -> float:
        if self._score is None:
            from tactic_dsl.registry import default_registry

            from .heuristic import robustness

            self._score = robustness(self.problem.goal, self.problem.registry or default_registry())  # type: ignore
        return float(self._score(self.problem.context(tree.ws[j])))

    def __call__(self, ws: WorldState) -> dict[RobotId, RobotAction]:
        t0 = time.perf_counter()
        p = self.problem
        tree = self._tree
        self.frames += 1
        if (tree is None or self._next is None or len(tree) >= self.max_nodes
                or _deviation(ws, tree.ws[self._next], p.ours) > self.tolerance):
            p.world.set_state(ws)
            tree = self._tree = Tree(p, np.random.default_rng(self.seed + self.replans), root_ctrl=self._ctrl)
            self.replans += 1
            cur = 0
            self._best, self._best_score = 0, self._score_of(tree, 0)
            self._solved = tree.root_goal
        else:
            cur = self._next
            if not tree.descends(self._best, cur):
                self._best, self._best_score = cur, self._score_of(tree, cur)
        if not self._solved:
            res = self.planner.solve(p, self.budget, self.seed + self.frames, tree=tree, root=cur,
                                     score_from=len(tree))
            if res.solved:
                self._best, self._solved = res.best_node, True
                self.solved_replans += 1
            elif res.best_score > self._best_score:
                self._best, self._best_score = res.best_node, res.best_score
        path = tree.path(self._best)
        path = path[path.index(cur):] if cur in path else [cur]
        if len(path) < 2:  # nothing better than where we are yet: step along the tactics anyway
            ex = tree.expand(cur)
            if ex.node is None:
                self._next = None
                self.planning_time += time.perf_counter() - t0
                return {rid: RobotAction() for rid in p.ours}
            path = [cur, ex.node]
        j = path[1]
        self._next, self._ctrl = j, tree.ctrl[j]
        self.planning_time += time.perf_counter() - t0
        ours = set(p.ours)
        return {rid: a for rid, a in (tree.action[j] or {}).items() if rid in ours}


@dataclass
class LoopOutcome:
    reached: bool
    t: float
    frames: int
    replans: int
    solved_replans: int
    planning_time: float
    states: list[WorldState]


def run_closed_loop(exec_problem: Problem, replanner: Replanner, seconds: float, seed: int = 0) -> LoopOutcome:
    """Drive ``exec_problem.world`` (the "real" world) with the replanner for our robots and the scene's
    own behaviours for the opponents, until the goal holds there or ``seconds`` pass."""
    rng = np.random.default_rng(seed)
    world = exec_problem.world
    ws = world.state()
    ctrl = exec_problem.controller.initial(ws, rng)
    ours = set(exec_problem.ours)
    states = [ws]
    n = int(round(seconds / exec_problem.dt))
    reached = exec_problem.reached(ws)
    frames = 0
    while not reached and frames < n:
        acts, ctrl, _, _ = exec_problem.controller.act(ws, ctrl, rng)
        actions = {rid: a for rid, a in acts.items() if rid not in ours}
        actions.update(replanner(ws))
        world.step(actions, exec_problem.dt)
        ws = world.state()
        states.append(ws)
        frames += 1
        reached = exec_problem.reached(ws)
    return LoopOutcome(reached, ws.t, frames, replanner.replans, replanner.solved_replans, replanner.planning_time,
                       states)
