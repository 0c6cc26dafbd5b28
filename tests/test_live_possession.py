"""The live planner follows a plan step only when the plan and the observed world agree on which of our robots
has the ball (issue 10, grSim): the model's robot ran a centimetre ahead of grSim's and "had" the ball, so the
plan turned and kicked while the real robot stood short of its kicker; and grSim's dribbler holds a ball where
the default model's would not, so the plan drove around a ball glued to the robot."""

from __future__ import annotations

from pathlib import Path

from runtime.planner import Budget
from runtime.planner.cli import load_scene
from runtime.planner.closed_loop import LivePlanner, scene_problem_factory
from runtime.planner.planners import BGTPlanner
from runtime.scene import build_scene
from runtime.world.field import Field
from runtime.world.types import RobotId, RobotState, WorldState

ATTACKER = str(Path(__file__).resolve().parent.parent / "examples" / "attacker.scene")
ME = RobotId("blue", 0)


def _with_ball(ws: WorldState, has_ball: bool) -> WorldState:
    r = ws.robots[ME]
    robots = dict(ws.robots)
    robots[ME] = RobotState(r.x, r.y, r.theta, r.vx, r.vy, r.w, has_ball)
    return WorldState(ws.t, ws.ball, robots)


def _planner_one_frame_in() -> tuple[LivePlanner, WorldState]:
    """A lockstep planner after its first frame (the tactics' own step: no plan yet), and the state its plan
    expects for the next frame (the plan starts there: the first tree grafted the step that went out)."""
    scene, lib = load_scene(ATTACKER, None)
    start = build_scene(scene, lib)
    planner = LivePlanner(scene_problem_factory(scene, lib, scene.goal, "goal"), BGTPlanner(),
                          Budget(iterations=10), seed=7, field=Field.division("B"), threaded=False,
                          scene_ids=start.world.robot_ids)
    planner(start.world.state())
    planner.commit(True)
    plan = planner._plan
    assert plan is not None and plan.frame0 == 2 and planner.reactive_frames == 1
    expect = plan.steps[0].expect
    assert not expect.robots[ME].has_ball
    return planner, expect


def test_a_plan_step_is_followed_where_possession_agrees():
    planner, expect = _planner_one_frame_in()
    planner(expect)
    assert planner.followed == 1 and planner.reactive_frames == 1
    planner.commit(True)
    assert planner.tactic_states()[ME] == "get_ball"


def test_a_plan_step_is_not_followed_when_possession_differs():
    planner, expect = _planner_one_frame_in()
    planner(_with_ball(expect, True))  # the real robot holds the ball, the plan's does not
    assert planner.misses.get("possession") == 1 and planner.reactive_frames == 2 and planner.followed == 0
    # the tactic ran on the observed world: with the ball it turns to aim (the plan's robot was still in GetBall)
    planner.commit(True)
    assert planner.tactic_states()[ME] in ("aim_goal", "aim_teammate")
