"""The live planner's obstacles (robots the scene lacks: a simulator's other robots) on the native core (issue 25):
``ObstacleAgent`` runs natively (native/src/obstacle.rs), so a live problem with obstacles expands with the native
propagator instead of falling back to the tree's Python expand (``python: a ObstacleAgent, not a tactic``), and
grows the same tree as the Python core."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from runtime import core
from runtime.planner import Budget
from runtime.planner.cli import load_scene
from runtime.planner.live_problem import LiveProblem, ObstacleAgent, scene_problem_factory
from runtime.planner.planners import BGTPlanner
from runtime.scene import build_scene
from runtime.world.field import Field
from runtime.world.types import RobotAction, RobotId

ATTACKER = str(Path(__file__).resolve().parent.parent / "examples" / "attacker.scene")
EXTRAS = (RobotId("blue", 7), RobotId("yellow", 5))

pytestmark = pytest.mark.skipif(core.resolve("auto") != "native", reason="native extension not built or stale")


def _live(monkeypatch: pytest.MonkeyPatch, which: str) -> tuple[LiveProblem, Any]:
    """The attacker scene's live problem on ``which`` core with two moving robots it lacks, and its start."""
    monkeypatch.setenv(core.ENV, which)
    scene, lib = load_scene(ATTACKER, None)
    ws = build_scene(scene, lib).world.state()
    r = ws.robots[RobotId("yellow", 0)]
    robots = dict(ws.robots)
    robots[EXTRAS[0]] = r._replace(x=-1.5, y=1.0, theta=0.3, vx=0.1, vy=0.4, w=-0.7)
    robots[EXTRAS[1]] = r._replace(x=0.6, y=1.4, theta=2.0, vx=0.3, vy=-0.25, w=0.5)
    ws = dataclasses.replace(ws, robots=robots)
    live = scene_problem_factory(scene, lib, scene.goal, "goal", predict_frames=12)(Field.division("B"), ws, EXTRAS)
    assert live is not None and sum(type(a) is ObstacleAgent for a in live.problem.controller.agents) == 2
    live.problem.set_start(ws)
    return live, ws


def _grow(monkeypatch: pytest.MonkeyPatch, which: str, seed: int) -> tuple[Any, ...]:
    live, ws = _live(monkeypatch, which)
    p = live.problem
    planner = BGTPlanner(core=which)
    tree = planner.new_tree(p, np.random.default_rng(seed), root_ctrl=live.initial_ctrl(ws, np.random.default_rng(0)))
    res = planner.solve(p, Budget(iterations=150), seed, tree=tree)
    n = len(tree)
    return (res.stats.propagator, res.stats.iterations, res.best_node, res.best_score.hex(), res.stop,
            list(tree.parent), [tree.ws[j] for j in range(n)], [tree.score[j].hex() for j in range(n)],
            [tree.actions(j) for j in res.path[1:]], [tree.ctrl[j] for j in res.path])


@pytest.mark.parametrize("seed", [0, 7])
def test_obstacles_expand_natively_and_grow_the_python_tree(monkeypatch, seed):
    py = _grow(monkeypatch, "python", seed)
    nat = _grow(monkeypatch, "native", seed)
    assert py[0] == "" and nat[0] == "native"
    assert py[1] == nat[1] == 150
    assert py[1:] == nat[1:]
    # the obstacles moved with their observed velocity, then braked
    moved = nat[6][12].robots[EXTRAS[1]]
    assert moved.x > 0.6 and moved.y < 1.4


def test_an_obstacles_state_round_trips_through_the_native_controller(monkeypatch):
    """A kept state (frames left) and None (its robot was absent when the states were made) come back as they went in;
    the native controller's act gives the Python agent's actions and states, frame after frame."""
    from runtime.native.controller import native_controller

    live, ws = _live(monkeypatch, "native")
    ctl = live.problem.controller
    nat = native_controller(ctl)
    states = live.initial_ctrl(ws, np.random.default_rng(0))
    k = [type(a) is ObstacleAgent for a in ctl.agents].index(True)
    for v in (12, 3, 0, None):
        s = states[:k] + (v,) + states[k + 1:]
        assert nat.states_out(nat.states_in(s))[k] == v
    monkeypatch.setenv(core.ENV, "python")
    py_live, _ = _live(monkeypatch, "python")
    py_states = states
    nat_states = states
    for _ in range(15):  # past the 12 predicted frames: the obstacle brakes
        a_py, py_states, _, _ = py_live.reactive.act(ws, py_states, np.random.default_rng(1))
        a_nat, nat_states, _, _ = live.reactive.act(ws, nat_states, np.random.default_rng(1))
        assert a_py == a_nat and py_states == nat_states
    assert py_states[k] == 0 and a_py[ctl.agents[k].robot] == RobotAction(frame="field")
