"""The built-in game controller on scripted worlds, and short whole matches in the built-in world."""

from __future__ import annotations

from pathlib import Path

import pytest

from runtime.game.state import GameState, GameStateTracker
from runtime.match.controller import BuiltinController, ControllerConfig
from runtime.match.events import GameEvent
from runtime.match.match import Match, MatchConfig, load_team
from runtime.radio.referee import decode_referee
from runtime.world.field import Field
from runtime.world.types import BallState, RobotId, RobotState, WorldState

FIELD = Field.division("B")


def ws(t: float, ball=(0.0, 0.0), robots=None) -> WorldState:
    return WorldState(t, BallState(*ball), {k: RobotState(*v) for k, v in (robots or {}).items()})


class Clock:
    """Steps a controller through time on a world that only moves when told to; the referee puts the ball."""

    def __init__(self, **kw) -> None:
        self.ball = (0.0, 0.0)
        self.robots = {RobotId("blue", 0): (-4.3, 0.0, 0.0), RobotId("yellow", 0): (4.3, 0.0, 3.14)}
        kw.setdefault("can_place_ball", {"blue": False, "yellow": False})
        self.gc = BuiltinController(ControllerConfig(FIELD, "B", **kw), place_ball=self._place)
        self.t = 0.0

    def _place(self, x: float, y: float) -> None:
        self.ball = (x, y)

    def run(self, seconds: float, events=(), dt: float = 0.1) -> list[str]:
        seen = []
        for i in range(int(round(seconds / dt))):
            self.gc.step(ws(self.t, self.ball, self.robots), events if i == 0 else ())
            if not seen or seen[-1] != self.gc.command:
                seen.append(self.gc.command)
            self.t += dt
        return seen

    def kick(self, to=(0.3, 0.0)) -> None:
        self.ball = to


def test_the_match_starts_with_the_first_kickoff_and_the_ball_in_play_after_the_kick():
    c = Clock(first_kickoff="yellow")
    assert c.run(2.5) == ["STOP", "PREPARE_KICKOFF_YELLOW"]
    assert c.gc.stage == "NORMAL_FIRST_HALF"
    assert c.run(2.1)[-1] == "NORMAL_START"
    c.kick()
    c.run(0.2)
    r = c.gc.restarts[-1]
    assert (r.command, r.team, r.taken) == ("KICKOFF_YELLOW", "yellow", True)
    assert c.gc.state_name() == "running"


def _running(c: Clock) -> None:
    c.run(4.7)
    c.kick()
    c.run(0.2)
    assert c.gc.state_name() == "running"


def test_goal_scores_and_gives_the_other_team_the_kickoff():
    c = Clock(can_place_ball={"blue": True, "yellow": True})
    _running(c)
    seen = c.run(5.0, [GameEvent("POSSIBLE_GOAL", c.t, "blue", 1, (4.5, 0.1), {"max_ball_height": 0.02})])
    assert c.gc.score == {"blue": 1, "yellow": 0}
    # the ball is in the net: the referee takes it to the centre spot (no team places it, though both could)
    assert seen[0] == "STOP" and "PREPARE_KICKOFF_YELLOW" in seen and "BALL_PLACEMENT_BLUE" not in seen
    assert c.ball == (0.0, 0.0) and c.gc.placements[-1].team is None


def test_a_chipped_goal_over_the_height_limit_is_invalid():
    c = Clock()
    _running(c)
    c.run(0.2, [GameEvent("POSSIBLE_GOAL", c.t, "blue", 1, (4.5, 0.1), {"max_ball_height": 0.3})])
    assert c.gc.score == {"blue": 0, "yellow": 0}
    assert c.gc.next_command == "DIRECT_FREE_YELLOW"
    assert c.gc.designated == pytest.approx((3.5, 2.8))  # goal kick: 1 m in, 0.2 m from the touch line


def test_ball_out_gives_placement_then_the_free_kick_to_the_other_team():
    c = Clock(can_place_ball={"blue": True, "yellow": True})
    _running(c)
    c.ball = (1.0, 3.1)
    seen = c.run(1.0, [GameEvent("BALL_LEFT_FIELD_TOUCH_LINE", c.t, "yellow", 2, (1.0, 3.0))])
    assert seen == ["STOP", "BALL_PLACEMENT_BLUE"]
    ref = decode_referee(c.gc.referee(c.t))
    assert ref.command == "BALL_PLACEMENT_BLUE" and ref.next_command == "DIRECT_FREE_BLUE"
    assert ref.designated_position == pytest.approx((1.0, 2.8))
    # the blue team puts it there; the auto-referee says so
    c.ball = (1.02, 2.8)
    seen = c.run(3.0, [GameEvent("PLACEMENT_SUCCEEDED", c.t, "blue", None, None, {"time_taken": 1.0})])
    assert seen == ["STOP", "DIRECT_FREE_BLUE"]
    p = c.gc.placements[-1]
    assert p.team == "blue" and p.ok
    c.kick((1.2, 2.8))
    c.run(0.2)
    assert c.gc.restarts[-1].command == "DIRECT_FREE_BLUE" and c.gc.restarts[-1].taken


def test_a_placement_that_takes_too_long_fails_and_the_referee_places_the_ball():
    c = Clock(can_place_ball={"blue": True, "yellow": False})
    _running(c)
    c.ball = (1.0, 3.1)
    c.run(31.0, [GameEvent("BALL_LEFT_FIELD_TOUCH_LINE", c.t, "yellow", 2, (1.0, 3.0))])
    assert [(p.team, p.ok) for p in c.gc.placements] == [("blue", False), (None, True)]
    assert c.gc.placement_failures["blue"] == 1 and c.ball == pytest.approx((1.0, 2.8))


def test_a_free_kick_not_taken_in_time_is_recorded():
    c = Clock()
    _running(c)
    c.ball = (1.0, 2.8)
    c.run(13.0, [GameEvent("BALL_LEFT_FIELD_TOUCH_LINE", c.t, "yellow", 2, (1.0, 3.0))])
    r = c.gc.restarts[-1]
    assert r.command == "DIRECT_FREE_BLUE" and not r.taken and r.seconds == pytest.approx(10.0, abs=0.11)


def test_defender_in_its_defense_area_gives_a_penalty_at_the_mark():
    c = Clock()
    _running(c)
    c.run(0.2, [GameEvent("DEFENDER_IN_DEFENSE_AREA", c.t, "yellow", 3, (3.9, 0.1))])
    # the mark is 6 m from the defended goal in division B (the league's penalty starts in the kicker's half)
    assert c.gc.next_command == "PREPARE_PENALTY_BLUE" and c.gc.designated == (-1.5, 0.0)


def test_fouls_are_counted_and_every_third_is_a_yellow_card():
    c = Clock()
    _running(c)
    for _ in range(3):
        c.run(0.1, [GameEvent("BOT_CRASH_UNIQUE", c.t, "blue", 1, (0.0, 0.0), {"victim": 2})])
    assert c.gc.fouls["blue"] == {"BOT_CRASH_UNIQUE": 3} and c.gc.yellow_cards["blue"] == 1
    assert c.gc.command == "FORCE_START" or c.gc.state_name() == "running"  # non-stopping


def test_halves_change_sides_and_the_other_team_kicks_off():
    c = Clock(half_seconds=10.0, half_time_seconds=1.0)
    c.run(10.5)
    assert c.gc.stage == "NORMAL_HALF_TIME" and c.gc.command == "HALT"
    c.run(1.5)
    assert c.gc.stage == "NORMAL_SECOND_HALF" and c.gc.blue_on_positive_half
    assert c.gc.next_command == "PREPARE_KICKOFF_YELLOW" or c.gc.command == "PREPARE_KICKOFF_YELLOW"
    c.run(10.5)
    assert c.gc.stage == "POST_GAME" and c.gc.finished


def test_the_trackers_read_the_controllers_referee_messages():
    c = Clock(can_place_ball={"blue": True, "yellow": True})
    _running(c)
    c.ball = (1.0, 3.1)
    c.run(1.0, [GameEvent("BALL_LEFT_FIELD_TOUCH_LINE", c.t, "yellow", 2, (1.0, 3.0))])
    blue = GameStateTracker("blue", attack_positive_x=None, division="B", silence_stop=None, silence_halt=None)
    yellow = GameStateTracker("yellow", attack_positive_x=None, division="B", silence_stop=None, silence_halt=None)
    ref = decode_referee(c.gc.referee(c.t))
    for tr in (blue, yellow):
        tr.referee(ref, c.t)
    b, y = blue.update(c.t, (1.0, 3.1)), yellow.update(c.t, (-1.0, -3.1))
    assert b.state is GameState.ball_placement_us and y.state is GameState.ball_placement_them
    assert b.placement_target == pytest.approx((1.0, 2.8)) and y.placement_target == pytest.approx((-1.0, -2.8))


@pytest.fixture(scope="module")
def short_match():
    def play(seed: int):
        cfg = MatchConfig(division="B", half_seconds=10.0, half_time_seconds=1.0, seed=seed)
        mt = Match(cfg, load_team("blue", ["tactics"], None, 6), load_team("yellow", ["tactics"], None, 6))
        return mt.run().report()
    return play


def test_a_short_match_completes_and_the_same_seed_gives_the_same_report(short_match):
    a, b = short_match(3), short_match(3)
    assert a["completed"] and a["stage"] == "POST_GAME"
    assert a == b
    for k in ("score", "fouls", "restarts", "placements", "guard_corrections", "state_seconds", "seed", "frames",
              "late_frames"):
        assert k in a
    assert a["frames"] == pytest.approx(2 * 10 * 60 + 60, abs=10)
    assert a["restarts"][0]["command"] == "KICKOFF_BLUE"
    assert sum(a["state_seconds"].values()) == pytest.approx(a["simulated_seconds"], abs=0.05)
    assert a["stop_rule_fouls"] == {"blue": 0, "yellow": 0}
    for g in a["guard_corrections"].values():
        assert set(g["after_grace"]) == set(g["by_rule"]) and g["grace_seconds"] == 2.0
        assert all(g["after_grace"][k] <= n for k, n in g["by_rule"].items())


def test_the_report_gives_the_guard_corrections_after_the_grace_per_team_and_rule(short_match):
    from runtime.match.cli import render_report
    from runtime.match.match import _guard_dict
    from runtime.radio.referee import RefereeGuard

    g = RefereeGuard("yellow")
    for rule, settled, state in (("ball_distance", False, "stop"), ("ball_distance", True, "stop"),
                                 ("kick", False, "kickoff_them"), ("ball_distance", True, "direct_free_them")):
        g.stats.count(rule, settled, state)
    d = _guard_dict(g)
    assert d["by_rule"] == {"ball_distance": 3, "kick": 1} and d["after_grace"] == {"ball_distance": 2, "kick": 0}
    assert d["after_grace_by_state"] == {"direct_free_them": {"ball_distance": 1}, "stop": {"ball_distance": 1}}
    rep = short_match(4)
    rep["guard_corrections"]["yellow"] = d
    text = render_report(rep)
    assert "guard      yellow corrections ball_distance 3 (2 after), kick 1 (0 after), 2 after the 2 s grace" in text
    assert "after grace in stop: ball_distance 1" in text
    blue = rep["guard_corrections"]["blue"]  # seed 4: blue's guard keeps it off the ball, all within the grace
    assert blue["by_rule"]["ball_distance"] > 0 and blue["after_grace"]["ball_distance"] == 0


def test_a_team_can_be_a_playbook_of_the_standard_plays(tmp_path):
    import shutil

    root = Path(__file__).resolve().parents[1]
    for f in (root / "tactics").glob("*.tactic"):
        if f.name != "playbook.tactic":  # the library's own `playbook standard`: this test writes its own
            shutil.copy(f, tmp_path / f.name)
    (tmp_path / ".git").mkdir()  # the project root `use` may read from
    (tmp_path / "book.tactic").write_text(
        'use "standard_plays.tactic"\n\n'
        "playbook standard {\n"
        "  when halted -> halt() priority 20\n"
        "  when our_kickoff -> kickoff_us() priority 10\n"
        "  when their_kickoff -> kickoff_them() priority 10\n"
        "  when our_free_kick -> free_kick_us() priority 10\n"
        "  when their_free_kick -> free_kick_them() priority 10\n"
        "  when their_ball_placement -> ball_placement_them() priority 10\n"
        "  when stopped -> stop_formation() priority 5\n"
        "  otherwise -> open_play()\n"
        "}\n")
    team = load_team("blue", [str(tmp_path)], None, 4)
    assert team.playbook == "standard" and not team.can_place_ball
    cfg = MatchConfig(division="B", half_seconds=8.0, half_time_seconds=1.0, seed=5)
    mt = Match(cfg, team, load_team("yellow", [str(tmp_path)], None, 4))
    rep = mt.run().report()
    assert rep["completed"] and rep["teams"]["blue"] == "playbook standard"
    kickoff = rep["restarts"][0]
    assert kickoff["command"] == "KICKOFF_BLUE" and kickoff["taken"] and kickoff["seconds"] < 3.0
    assert rep["stop_rule_fouls"] == {"blue": 0, "yellow": 0}
