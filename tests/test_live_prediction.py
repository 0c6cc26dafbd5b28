"""The closed loop against the built-in world (`tactic run --sim --lockstep`): with no noise and no delay the
planner's prediction of every followed step is exact (to rounding), through the kick and after it."""

from __future__ import annotations

import math
from pathlib import Path

from runtime.planner import Budget, Problem
from runtime.planner.cli import load_scene
from runtime.planner.closed_loop import LivePlanner, scene_problem_factory
from runtime.planner.planners import BGTPlanner
from runtime.radio import MockTransport, run_loop
from runtime.radio.cli import _SceneSimSource
from runtime.scene import build_scene
from runtime.world.field import Field

ATTACKER = str(Path(__file__).resolve().parent.parent / "examples" / "attacker.scene")


def test_predictions_stay_exact_through_a_kick_and_the_shot_scores():
    """Seed 12 at 20 expansions per frame: after the first kick the attacker, stopped, was sent the plan's
    field-frame command through the radio's robot frame; the round trip left its velocity a rounding residue
    of the other sign from the planner's, the servo braked (4 m/s^2) in one world and accelerated (5 m/s^2) in
    the other, the prediction drifted to 7.4 cm and 4.85 m/s, 17 trees were built and the run never scored.
    Now one tree's plan is followed with predictions exact to rounding and the goal is reached."""
    scene, lib = load_scene(ATTACKER, None)
    start = build_scene(scene, lib)
    planner = LivePlanner(scene_problem_factory(scene, lib, scene.goal, "goal"), BGTPlanner(),
                          Budget(iterations=20), seed=12, field=Field.division("B"), threaded=False,
                          scene_ids=start.world.robot_ids)
    exec_problem = Problem.from_scene(build_scene(scene, lib), scene.goal, "goal")
    src = _SceneSimSource(exec_problem, "blue", "blue", 12)
    virtual = [0.0]
    timing = {"clock": lambda: virtual[0], "sleep": lambda d: virtual.__setitem__(0, virtual[0] + max(d, 0.0)),
              "timer": lambda: 0.0}
    try:
        run_loop(src, planner, MockTransport(), max_frames=480, robot_ids=[0], budget=math.inf,
                 until=lambda ws: src.reached, **timing)
    finally:
        planner.close()
    assert src.reached
    assert planner.replans == 1
    assert max(planner.prediction_error) < 1e-9  # the radio's frame round trip rounds: 1e-14 m
