"""The live planner's problem keeps the scene's goalkeeper exempt from the defense-area rule (issue 25): it was
dropped when the problem was rebuilt for the observed world, so without a referee naming the keeper every plan of
the keeper re-entering its own area was refused (found in a grSim 11v11 pair: trees dying at the keeper's box)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from runtime.planner import Budget
from runtime.planner.cli import load_scene
from runtime.planner.live_problem import scene_problem_factory
from runtime.planner.planners import BGTPlanner
from runtime.scene import build_scene
from runtime.world.field import Field
from runtime.world.types import RobotId

SCENES = str(Path(__file__).resolve().parent.parent / "benchmarks" / "scenes.tactic")


def test_the_keeper_may_step_back_into_its_defense_area():
    """full_6v6 with the keeper just outside its area (x -3.45 m, the area ends at -3.5 m): its tactic takes it
    back to the goal, and the search's tree holds it inside the area, no child refused for it."""
    scene, lib = load_scene(SCENES, "full_6v6")
    ws = build_scene(scene, lib).world.state()
    keeper = RobotId("blue", 1)
    robots = dict(ws.robots)
    robots[keeper] = robots[keeper]._replace(x=-3.45, y=0.3)
    ws = dataclasses.replace(ws, robots=robots)
    field = Field.division("B")
    live = scene_problem_factory(scene, lib, scene.goal, "goal")(field, ws, ())
    assert live is not None
    p = live.problem
    assert p.validity.goalkeeper == keeper
    p.set_start(ws)
    planner = BGTPlanner()
    tree = planner.new_tree(p, np.random.default_rng(0), root_ctrl=live.initial_ctrl(ws, np.random.default_rng(0)))
    res = planner.solve(p, Budget(iterations=120), 3, tree=tree)
    assert res.stats.iterations == 120
    assert tree.refused.get(("defense_area", str(keeper)), 0) == 0
    area = field.regions["own_defense_area"]
    inside = [j for j in range(len(tree)) if area.x0 <= tree.ws[j].robots[keeper].x <= area.x1
              and area.y0 <= tree.ws[j].robots[keeper].y <= area.y1]
    assert inside  # the keeper went back in
