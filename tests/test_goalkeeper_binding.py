"""Our goalkeeper comes from the referee (TeamInfo.goalkeeper of our colour), `tactic run --goalkeeper N`
overrides it, a scene names its own with `goalkeeper N`; it binds the keeper role and the defense-area
exemption. A tactic's name no longer makes a keeper."""

from __future__ import annotations

import pytest

from runtime.game.state import GameSituation, GameState, GameStateTracker
from runtime.planner.problem import Rules, Validity
from runtime.radio.referee import RefereeState, TeamInfo
from runtime.scene import build_scene
from runtime.stp.assignment import choose_roles
from runtime.stp.registry import default_registry
from runtime.world import BallState, Field, RobotId, RobotState, WorldState
from tactic_dsl import compile_source
from tactic_dsl.compiler import CompileError

KEEPER = """
tactic goalkeeper() {
  start go
  state go = GoTo(target = (-4 m, 0 m)) { when done -> go }
}
tactic runner() {
  start go
  state go = GoTo(target = (1 m, 0 m)) { when done -> go }
}
"""


def test_the_referee_names_the_keeper_and_an_override_wins() -> None:
    st = RefereeState("FORCE_START", 1, blue=TeamInfo(goalkeeper=3), yellow=TeamInfo(goalkeeper=5))
    tr = GameStateTracker("blue")
    tr.referee(st, 0.0)
    assert tr.update(0.0, (0.0, 0.0)).our_goalkeeper == 3
    tr = GameStateTracker("yellow")
    tr.referee(st, 0.0)
    sit = tr.update(0.0, (0.0, 0.0))
    assert (sit.our_goalkeeper, sit.their_goalkeeper) == (5, 3)
    tr = GameStateTracker("blue", goalkeeper=1)
    tr.referee(st, 0.0)
    assert tr.update(0.0, (0.0, 0.0)).our_goalkeeper == 1
    # without any referee: open play that knows the keeper
    sit = GameStateTracker("blue", goalkeeper=2).update(0.0, (0.0, 0.0))
    assert sit.state is GameState.running and sit.our_goalkeeper == 2 and sit.ball_in_play


def test_a_scene_names_its_keeper_and_the_tactic_name_makes_none() -> None:
    text = KEEPER + """
scene named {
  robot 1 at (-4.3 m, 0 m) runs goalkeeper()
  robot 2 at (0 m, 1 m) runs runner()
  goalkeeper 1
}
scene unnamed {
  robot 1 at (-4.3 m, 0 m) runs goalkeeper()
  robot 2 at (0 m, 1 m) runs runner()
}
"""
    lib = compile_source(text)
    assert lib.scenes["named"].goalkeeper == 1
    assert build_scene(lib.scenes["named"], lib).goalkeeper == RobotId("blue", 1)
    assert build_scene(lib.scenes["unnamed"], lib).goalkeeper is None


def test_a_keeper_the_scene_does_not_place_is_an_error() -> None:
    with pytest.raises(CompileError, match="the goalkeeper is robot 4, which the scene does not place"):
        compile_source(KEEPER + "scene s {\n  robot 1 at (-4.3 m, 0 m) runs goalkeeper()\n  goalkeeper 4\n}\n")


def test_the_referee_keeper_is_exempt_from_the_defense_area() -> None:
    field = Field.division("B")
    ours = (RobotId("blue", 0), RobotId("blue", 1))
    v = Validity(field, Rules(), ours, goalkeeper=RobotId("blue", 0))
    robots = {RobotId("blue", 0): RobotState(0.0, 0.0, 0.0), RobotId("blue", 1): RobotState(-4.3, 0.0, 0.0)}
    ws = WorldState(0.0, BallState(1.0, 0.0), robots)
    assert v.check(ws, []) == ("defense_area", "blue1")  # the scene's keeper is robot 0
    ref = WorldState(0.0, BallState(1.0, 0.0), robots, GameSituation(our_goalkeeper=1))
    assert v.check(ref, []) is None  # the referee's keeper is robot 1
    ref0 = WorldState(0.0, BallState(1.0, 0.0), dict(robots) | {RobotId("blue", 0): RobotState(-4.2, 0.5, 0.0)},
                      GameSituation(our_goalkeeper=1))
    assert v.check(ref0, []) == ("defense_area", "blue0")


def test_the_keeper_role_goes_to_the_referee_keeper() -> None:
    lib = compile_source(KEEPER + """
play team() {
  role keeper = goalkeeper() on robot 0
  role run = runner()
}
""")
    play = lib.plays["team"]
    robots = [RobotId("blue", 0), RobotId("blue", 1)]
    states = {RobotId("blue", 0): RobotState(0.9, 0.0, 0.0), RobotId("blue", 1): RobotState(-4.0, 0.0, 0.0)}
    plain = WorldState(0.0, BallState(0.0, 0.0), states)
    reg = default_registry()
    assert choose_roles(play, {}, robots, plain, reg) == {"keeper": robots[0], "run": robots[1]}
    refd = WorldState(0.0, BallState(0.0, 0.0), states, GameSituation(our_goalkeeper=1))
    assert choose_roles(play, {}, robots, refd, reg) == {"keeper": robots[1], "run": robots[0]}
    gone = WorldState(0.0, BallState(0.0, 0.0), states, GameSituation(our_goalkeeper=7))  # not on the field
    assert choose_roles(play, {}, robots, gone, reg) == {"keeper": robots[0], "run": robots[1]}


def test_tactic_run_goalkeeper_out_of_range_is_a_usage_error(capsys) -> None:
    from tactic_dsl.cli import main

    assert main(["run", "examples/attacker.scene", "--goalkeeper", "16", "--seconds", "0.1"]) == 2
    assert "--goalkeeper 16" in capsys.readouterr().err
