"""runtime.game.rules (the rules per game state) and runtime.game.script (a scene's scripted referee): the rules
judged on hand-made worlds, commands shaped by obey(), targets made legal, the rules over time (double touch),
and scenes whose robots keep the rules by themselves under a scripted referee."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import pytest

from runtime.game import rules
from runtime.game.rules import RuleMonitor, obey, violations
from runtime.game.script import RefereeCall, ScriptedReferee, ScriptError, command_name
from runtime.game.state import GameSituation, GameState
from runtime.rollout import rollout
from runtime.scene import build_scene
from runtime.stp.registry import default_registry
from runtime.world.field import Field
from runtime.world.types import BallState, RobotAction, RobotId, RobotState, WorldState
from tactic_dsl.compiler import compile_file

ROOT = Path(__file__).resolve().parents[1]
F = Field.division("B")
B0, B1, Y0 = RobotId("blue", 0), RobotId("blue", 1), RobotId("yellow", 0)


def sit(state: str, since: float = 0.0, **kw: object) -> GameSituation:
    return GameSituation(state=GameState(state), since=since, ball_in_play=False, **kw)  # type: ignore[arg-type]


def world(robots: dict[RobotId, RobotState], ball: tuple[float, float] = (0.0, 0.0), t: float = 5.0,
          game: GameSituation | None = None) -> WorldState:
    return WorldState(t, BallState(*ball), robots, game or GameSituation.running())


def rules_of(s: GameSituation, w: WorldState, **kw: object) -> set[tuple[str, RobotId | None]]:
    return {(v.rule, v.robot) for v in violations(s, w, F, "blue", **kw)}  # type: ignore[arg-type]


def test_open_play_has_no_rules_and_obey_returns_the_same_action() -> None:
    w = world({B0: RobotState(0.1, 0.0, 0.0, 3.0, 0.0)})
    a = RobotAction(3.0, 0.0, 0.0, "field", kick_speed=5.0)
    assert violations(GameSituation.running(), w, F, "blue") == []
    assert obey(GameSituation.running(), w, F, B0, a) is a
    assert rules.legal_point(GameSituation.running(), w, F, B0, (0.0, 0.0)) == (0.0, 0.0)


def test_stop_speed_ball_distance_and_opponent_defense_area_after_the_grace() -> None:
    s = sit("stop")
    near = RobotState(0.5, 0.0, 0.0, 0.0, 0.0)  # centre 0.5 m: its edge 0.41 m from the ball
    fast = RobotState(-2.0, 1.0, 0.0, 1.6, 0.0)
    by_da = RobotState(F.half_length - F.defense_depth - 0.2, 0.0, 0.0)  # edge inside the 0.2 m margin
    w = world({B0: near, B1: fast, RobotId("blue", 2): by_da, Y0: RobotState(0.2, 0.0, 0.0)})
    assert rules_of(s, w) == {("ball_distance", B0), ("stop_speed", B1),
                              ("opponent_defense_area", RobotId("blue", 2))}
    assert rules_of(replace(s, since=4.0), w) == set()  # within the grace: the robots are still getting there
    ok = world({B0: RobotState(0.6, 0.0, 0.0), B1: RobotState(-2.0, 1.0, 0.0, 1.4, 0.0)})
    assert rules_of(s, ok) == set()


def test_kickoff_halves_centre_circle_and_the_kicker() -> None:
    them = sit("kickoff_them", since=4.9)  # after NORMAL_START: in place at once, no grace
    w = world({B0: RobotState(-0.3, 0.0, 0.0), B1: RobotState(0.05, 2.0, 0.0)})
    assert rules_of(them, w) == {("centre_circle", B0), ("own_half", B1)}
    assert rules_of(sit("prepare_kickoff_them"), w) == set()  # still taking their places
    us = sit("kickoff_us")  # after NORMAL_START: the kicker (nearest to the ball) may cross, the others not
    w = world({B0: RobotState(0.05, 0.0, 0.0), B1: RobotState(0.3, 2.0, 0.0)})
    assert rules_of(us, w) == {("own_half", B1)}


def test_penalty_positions() -> None:
    ball = (-F.half_length + 6.0, 0.0)  # their penalty mark (division B: 6 m from our goal)
    s = sit("penalty_them", our_goalkeeper=0)
    w = world({B0: RobotState(-F.half_length + 0.5, 0.0, 0.0), B1: RobotState(ball[0] + 0.5, 1.0, 0.0)}, ball)
    assert rules_of(s, w) == {("keeper_goal_line", B0), ("penalty_behind", B1)}
    w = world({B0: RobotState(-F.half_length + 0.05, 0.0, 0.0), B1: RobotState(ball[0] + 1.2, 1.0, 0.0)}, ball)
    assert rules_of(s, w) == set()
    us = sit("penalty_us")
    w = world({B0: RobotState(-1.7, 0.0, 0.0), B1: RobotState(-1.8, 1.0, 0.0)}, (-1.5, 0.0))
    assert rules_of(us, w) == {("penalty_behind", B1)}  # B0 is the kicker


def test_placement_corridor_defense_area_and_robot_count() -> None:
    s = sit("ball_placement_them", placement_target=(2.0, 0.0))
    w = world({B0: RobotState(1.0, 0.3, 0.0), B1: RobotState(1.0, 1.0, 0.0)})
    assert rules_of(s, w) == {("placement_corridor", B0)}
    s = sit("direct_free_them", our_goalkeeper=1, max_allowed_bots=1)
    inside = RobotState(-F.half_length + 0.3, 0.0, 0.0)
    w = world({B0: inside, B1: inside})
    assert rules_of(s, w) == {("defense_area", B0), ("robot_count", None)}


def test_obey_halts_caps_the_speed_removes_kicks_and_keeps_off_the_ball() -> None:
    w = world({B0: RobotState(-0.7, 0.0, 0.0, 1.0, 0.0)})
    fast_in = RobotAction(2.0, 0.0, 0.0, "field", kick_speed=5.0)
    assert obey(sit("halt"), w, F, B0, fast_in) == RobotAction(0.0, 0.0, 0.0, "field")
    a = obey(sit("stop"), w, F, B0, fast_in)
    assert a.kick_speed == 0.0 and math.hypot(a.vx, a.vy) <= rules.OBEY_SPEED + 1e-9
    assert a.vx < 0.5  # braking toward the 0.5 m line (edge 0.61 m away, the margin 0.1 m)
    at_line = world({B0: RobotState(-0.5 - 0.09 - 0.08, 0.0, 0.0)})
    assert obey(sit("stop"), at_line, F, B0, fast_in).vx <= 1e-9  # no speed toward the ball at all
    tangential = obey(sit("stop"), at_line, F, B0, RobotAction(0.0, 1.0, 0.0, "field"))
    assert tangential.vy == pytest.approx(1.0)  # along the circle: untouched
    inside = world({B0: RobotState(-0.3, 0.0, 0.0)})
    assert obey(sit("stop"), inside, F, B0, RobotAction(frame="field")).vx < -0.2  # pushed out
    # robot frame: the robot faces the ball (+x); the same rule, the answer in its frame
    facing = world({B0: RobotState(-0.7, 0.0, math.pi / 2, 1.0, 0.0)})
    r = obey(sit("stop"), facing, F, B0, RobotAction(0.0, -2.0, 0.0, "robot"))  # its right is +x
    assert r.frame == "robot" and -r.vy < 0.5


def test_legal_point_leaves_the_forbidden_places() -> None:
    w = world({B0: RobotState(-1.0, 0.0, 0.0)}, (0.5, 0.0))
    x, y = rules.legal_point(sit("stop"), w, F, B0, (0.5, 0.0))
    assert math.hypot(x - 0.5, y) >= 0.5 + 0.09 + rules.MARGIN - 1e-6
    s = sit("ball_placement_them", placement_target=(2.5, 0.0))
    x, y = rules.legal_point(s, w, F, B0, (1.5, 0.1))
    assert abs(y) >= 0.5 + 0.09 + rules.MARGIN - 1e-6  # out of the corridor, beside it
    x, y = rules.legal_point(sit("prepare_kickoff_them"), w, F, B0, (0.3, 0.2))
    assert x <= -0.09 and math.hypot(x, y) >= 0.5 + 0.09


def test_monitor_finds_the_kickers_double_touch_once() -> None:
    s = replace(sit("direct_free_us"), since=0.0)
    mon = RuleMonitor(F, "blue")
    kicker = RobotState(-0.1, 0.0, 0.0)
    frames = [world({B0: kicker, B1: RobotState(-2, 0, 0)}, (0.0, 0.0), 0.1, s),  # touching: the kicker
              world({B0: kicker, B1: RobotState(-2, 0, 0)}, (0.3, 0.0), 0.2, GameSituation.running()),
              world({B0: RobotState(0.2, 0.0, 0.0), B1: RobotState(-2, 0, 0)}, (0.3, 0.0), 0.3,
                    GameSituation.running())]
    for w in frames:
        mon.feed(w)
    assert [(v.rule, v.robot) for v in mon.found] == [("double_touch", B0)]
    other = RuleMonitor(F, "blue")  # a teammate touches in between: no foul
    for w in frames[:2] + [world({B0: kicker, B1: RobotState(0.4, 0, 0)}, (0.3, 0.0), 0.25,
                                 GameSituation.running())] + frames[2:]:
        other.feed(w)
    assert other.found == []


def test_script_commands_and_its_situation() -> None:
    assert command_name("direct_free us", "blue") == "DIRECT_FREE_BLUE"
    assert command_name("ball_placement them", "blue") == "BALL_PLACEMENT_YELLOW"
    assert command_name("normal_start", "yellow") == "NORMAL_START"
    with pytest.raises(ScriptError, match="unknown referee command `kick us`"):
        command_name("kick us", "blue")
    ref = ScriptedReferee([RefereeCall(2.0, "prepare_kickoff us"), RefereeCall(1.0, "stop"),
                           RefereeCall(4.0, "normal_start"), RefereeCall(6.0, "ball_placement us", (1.0, 2.0))],
                          keeper=3)
    assert ref.situation(0.5, (0, 0)).state is GameState.running
    assert ref.situation(1.0, (0, 0)).state is GameState.stop
    g = ref.situation(2.5, (0, 0))
    assert (g.state, g.since, g.our_goalkeeper) == (GameState.prepare_kickoff_us, 2.5, 3)
    assert ref.situation(4.0, (0, 0)).state is GameState.kickoff_us
    assert ref.situation(4.1, (0.1, 0)).state is GameState.running  # the ball moved 0.05 m: in play
    g = ref.situation(6.0, (0.1, 0))
    assert (g.state, g.placement_target) == (GameState.ball_placement_us, (1.0, 2.0))


def test_attacker_keeps_the_rules_by_itself_under_stop_and_plays_on_after() -> None:
    """The library's attacker under a scripted STOP then our free kick: no rule broken (monitor), at least
    0.5 m from the ball and at most 1.5 m/s after the grace, the guard's margins never reached; then it kicks."""
    reg = default_registry()
    lib = compile_file(ROOT / "examples" / "attacker.scene", reg)
    run = build_scene(lib.scenes["attacker_vs_keeper"], lib, reg)
    run.referee = ScriptedReferee([RefereeCall(1.0, "stop"), RefereeCall(4.0, "direct_free us")])
    ro = rollout(run, 7, 6.0)
    mon = RuleMonitor(run.world.field, "blue")
    for ws in ro.frames:
        mon.feed(ws)
    assert mon.found == []
    stopped = [ws for ws in ro.frames if ws.game.state is GameState.stop and ws.t >= 1.0 + rules.GRACE]
    assert len(stopped) > 50
    for ws in stopped:
        for rid, r in ws.robots.items():
            if rid.team == "blue":
                assert math.hypot(r.x - ws.ball.x, r.y - ws.ball.y) >= 0.5 + 0.09 + 0.05  # the guard's margin
                assert math.hypot(r.vx, r.vy) <= 1.4
    assert any(ws.game.state is GameState.running and ws.t > 4.0 for ws in ro.frames)  # the free kick was taken


def test_planner_validity_refuses_states_that_break_the_game_rules() -> None:
    from runtime.planner.problem import Rules, Validity

    v = Validity(F, Rules(), (B0, B1), goalkeeper=B1)
    near = {B0: RobotState(0.3, 0.0, 0.0), B1: RobotState(-F.half_length + 0.3, 0.0, 0.0)}
    assert v.check(world(near), []) is None  # open play: near the ball is fine, the keeper in its area too
    stopped = world(near, game=sit("stop"))
    assert v.check(stopped, []) == ("ball_distance", "blue0")
    assert v(stopped, []) is False and v.rejections["ball_distance"] == 1
    far = world({B0: RobotState(-1.0, 0.0, 0.0), B1: near[B1]}, game=sit("stop"))
    assert v.check(far, []) is None
    assert v.allows(stopped, stopped, []) is None  # the start broke it already: the robot may still leave
    assert "ball_distance" not in Validity(F, Rules(), (B0,)).rejections  # no new key in open play's counts


PLACING = '''
tactic placer(tx: length = 1 m, ty: length = 1 m) {
  start place
  state place = PlaceBall(target = (tx, ty)) { when done -> placed }
  success state placed
}
tactic former(slot: number = 0) {
  start hold
  state hold = Formation(slot = slot)
}
scene placing {
  division B
  ball at (1 m, 0.5 m)
  robot 0 at (-1 m, -1 m) facing 0 deg runs placer(tx = -1 m, ty = 1.5 m)
  robot 1 at (0.5 m, 0.5 m) runs former(slot = 0)
  opponent 1 at (-0.5 m, 1 m)
  duration 12 s
}
'''


def _placing_run(target: tuple[float, float]):  # type: ignore[no-untyped-def]
    from tactic_dsl.compiler import compile_source

    reg = default_registry()
    lib = compile_source(PLACING, "placing.scene", reg)
    run = build_scene(lib.scenes["placing"], lib, reg)
    run.referee = ScriptedReferee([RefereeCall(0.0, "ball_placement us", target)])
    return run


def test_place_ball_and_the_judge_of_placement_and_rules() -> None:
    """PlaceBall brings the ball 2.5 m to the target, releases it and backs off; the judge's `placed` and `no rule
    violations` verdicts on that run, and a `placed` that cannot hold (a target the placer was not given)."""
    from runtime.scenetest.judge import judge
    from tactic_dsl import model as m
    from tactic_dsl.compiler import compile_condition

    reg = default_registry()
    run = _placing_run((-1.0, 1.5))
    ro = rollout(run, 0, 12.0)
    exps = [m.Expectation(kind="rules", condition=m.Num(value=1.0), text=""),
            m.Expectation(kind="placed", condition=m.Num(value=1.0), text="", time=10.0),
            m.Expectation(kind="eventually", condition=compile_condition("has_ball", reg), text="has_ball", time=5.0)]
    rules_o, placed_o, got_o = judge(run, ro, exps)
    assert rules_o.held, rules_o.reason
    assert placed_o.held and placed_o.time is not None and placed_o.time < 10.0, placed_o.reason
    assert got_o.held
    last = ro.frames[-1]
    assert math.hypot(last.ball.x + 1.0, last.ball.y - 1.5) <= 0.05
    elsewhere = _placing_run((2.0, -2.0))  # the referee wants it elsewhere: not placed there
    (bad,) = judge(elsewhere, rollout(elsewhere, 0, 12.0), exps[1:2])
    assert not bad.held and "not placed within 0.15 m of (2, -2)" in bad.reason


def test_pictures_show_the_game_state_and_each_referee_command() -> None:
    """A scene with a scripted referee: the trajectory has each frame's game state and the commands; the still
    picture's timeline has a `game` row and a marker per command; the animation's clock shows the state."""
    from runtime.pictures.animation import animation_html
    from runtime.pictures.trajectory import trajectory_svg
    from runtime.simulate import simulate, trajectory

    reg = default_registry()
    lib = compile_file(ROOT / "examples" / "restart_kickoff_us.scene", reg)
    run = build_scene(lib.scenes["kickoff_us"], lib, reg)
    doc = trajectory(simulate(run, 0, 4.0))
    assert doc["referee"] == [{"t": 0.0, "command": "prepare_kickoff us", "target": None},
                              {"t": 3.0, "command": "normal_start", "target": None}]
    states = [fr["game"] for fr in doc["frames"]]
    assert states[0] == "prepare_kickoff_us" and "kickoff_us" in states
    svg = trajectory_svg(doc)
    assert svg.count('class="referee"') == 2 and "game 0.00-3.00 s: prepare_kickoff_us" in svg
    assert "referee normal_start at 3.00 s" in svg
    page = animation_html(doc)
    assert '"game":["prepare_kickoff_us"' in page
    plain = trajectory(simulate(build_scene(compile_file(ROOT / "examples" / "attacker.scene", reg)
                                            .scenes["attacker_vs_keeper"], lib, reg), 0, 0.5))
    assert "referee" not in plain and "game" not in plain["frames"][0]  # without a referee: as before
