"""Closed-loop execution: plan, execute a few frames of the plan while planning again from the observed
state, warm-started with the rest of the previous plan (Zickler executed 3 frames per planning frame)."""

from __future__ import annotations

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
    replans: int = 0
    solved_replans: int = 0
    planning_time: float = 0.0
    last_solved: bool = False
    _queue: list[_Step] = field(default_factory=list)
    _ctrl: tuple[Any, ...] | None = None
    _since: int = 0

    def reset(self) -> None:
        self._queue, self._ctrl, self._since = [], None, 0

    def __call__(self, ws: WorldState) -> dict[RobotId, RobotAction]:
        if not self._queue or self._since >= self.execute_frames:
            self._replan(ws)
        self._since += 1
        if not self._queue:
            return {rid: RobotAction() for rid in self.problem.ours}
        step = self._queue.pop(0)
        self._ctrl = step.ctrl
        ours = set(self.problem.ours)
        return {rid: a for rid, a in step.actions.items() if rid in ours}

    def status(self) -> str:
        return (f"replans {self.replans} ({self.solved_replans} solved), plan {len(self._queue)} frames, "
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
        for st in self._queue:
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
            path = res.path
            self.last_solved = res.solved
        if self.last_solved:
            self.solved_replans += 1
        self._queue = [_Step(tree.action[j] or {}, tree.ctrl[j], tree.busy[j]) for j in path[1:]]
        self._since = 0
        self.planning_time += time.perf_counter() - t0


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
