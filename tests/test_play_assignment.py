"""Plays put unpinned roles on robots by cost: the least total distance to the roles' anchors."""

from __future__ import annotations

from runtime.scene import build_scene
from runtime.world.types import RobotId
from tactic_dsl import compile_source

SOURCE = """
tactic chaser() {
  start go
  state go = GetBall() { when has_ball -> go }
}
tactic holder(spot: point = (0 m, 0 m)) {
  start go
  state go = GoTo(target = spot) { when done -> go }
}
play duo(spot: point = (1.5 m, 1 m)) {
  role chase = chaser()
  role hold = holder(spot = spot)
}
scene s {
  ball at (0.3 m, 0 m)
  robot 0 at (1.5 m, 0.9 m)
  robot 1 at (-1.5 m, 0 m)
  play duo()
}
"""


def roles(text: str) -> dict[str, RobotId]:
    lib = compile_source(text)
    run = build_scene(lib.scenes["s"], lib)
    return {a.tactic.tactic.name: a.robot for a in run.controller.tactic_agents()}


def test_the_assignment_minimises_total_distance_not_greedy_nearest_to_the_ball():
    # robot 0 is nearer the ball (1.3 m vs 1.8 m), but it stands 0.1 m from the holder's spot: giving it the
    # spot costs 0.1 + 1.8 m in all, against 1.3 + 3.2 m the greedy way
    assert roles(SOURCE) == {"chaser": RobotId("blue", 1), "holder": RobotId("blue", 0)}


def test_pinned_roles_keep_their_robots():
    pinned = SOURCE.replace("role chase = chaser()", "role chase = chaser() on robot 0")
    assert roles(pinned) == {"chaser": RobotId("blue", 0), "holder": RobotId("blue", 1)}
