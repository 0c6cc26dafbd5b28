"""Cards in a match: the built-in controller gives them as the league's does (every third foul that counts, a red
card for a yellow one too many), the referee message lowers ``max_allowed_bots``, the auto-referee judges the robot
count after the removal time, and the match takes a robot off the field and brings it back."""

from __future__ import annotations

from runtime.match.autoref import AutoRefConfig, AutoReferee, Command
from runtime.match.controller import BuiltinController, ControllerConfig
from runtime.match.events import GameEvent
from runtime.match.match import Match, MatchConfig, load_team
from runtime.radio.referee import RefereeState, TeamInfo, decode_referee
from runtime.world.field import Field
from runtime.world.types import BallState, RobotId, RobotState, WorldState

FIELD = Field.division("B")


def _ws(t: float, robots: dict[RobotId, tuple[float, float]] | None = None, ball=(0.3, 0.0)) -> WorldState:
    robots = robots if robots is not None else {RobotId("blue", 0): (-4.3, 0.0), RobotId("yellow", 0): (4.3, 0.0)}
    return WorldState(t, BallState(*ball), {k: RobotState(x, y, 0.0) for k, (x, y) in robots.items()})


class _Game:
    """A controller stepped at 10 Hz over a world that does not move (the ball kicked off at once)."""

    def __init__(self, **kw) -> None:
        self.gc = BuiltinController(ControllerConfig(FIELD, "B", can_place_ball={"blue": False, "yellow": False},
                                                     **kw), place_ball=lambda x, y: None)
        self.t = 0.0
        self.ball = (0.0, 0.0)

    def run(self, seconds: float, events=()) -> None:
        for i in range(int(round(seconds / 0.1))):
            self.gc.step(_ws(self.t, ball=self.ball), events if i == 0 else ())
            self.t += 0.1

    def to_running(self) -> None:
        self.run(4.7)  # STOP, PREPARE_KICKOFF_BLUE, NORMAL_START
        assert self.gc.command == "NORMAL_START", self.gc.command
        self.ball = (0.3, 0.0)  # the kickoff
        self.run(0.2)
        assert self.gc.state_name() == "running"

    def crash(self, team: str = "blue") -> None:
        self.run(0.1, [GameEvent("BOT_CRASH_UNIQUE", self.t, team, 1, (0.0, 0.0), {"victim": 2})])


def test_every_third_foul_that_counts_is_a_yellow_card_that_lowers_max_allowed_bots():
    g = _Game()
    g.to_running()
    g.run(0.1, [GameEvent("DEFENDER_IN_DEFENSE_AREA", g.t, "blue", 1, (-4.0, 0.0))])  # a penalty, no card count
    g.gc._stop_for(g.t, "FORCE_START", None)
    g.gc._set("FORCE_START", g.t)
    g.crash()
    g.crash()
    assert g.gc.yellow_cards["blue"] == 0
    g.crash()
    assert g.gc.yellow_cards["blue"] == 1 and g.gc.cards[-1]["cause"] == "MULTIPLE_FOULS"
    assert any(e.kind == "MULTIPLE_FOULS" and e.team == "blue" for e in g.gc.events)
    ref = decode_referee(g.gc.referee(g.t))
    assert ref.blue is not None and ref.yellow is not None
    assert ref.blue.max_allowed_bots == 5 and ref.blue.yellow_cards == 1
    assert ref.blue.yellow_card_times and ref.blue.yellow_card_times[0] <= 120_000_000
    assert ref.yellow.max_allowed_bots == 6 and ref.yellow.yellow_cards == 0


def test_a_yellow_card_runs_out_after_120_s_of_running_game_and_the_robot_may_come_back():
    g = _Game()
    g.to_running()
    g.gc._yellow_card("blue", g.t, "test")
    g.gc._set("STOP", g.t)  # the card's clock stands while the game is stopped
    g.run(30.0)
    assert g.gc.max_allowed_bots("blue") == 5 and abs(g.gc.card_times["blue"][0] - 120.0) < 1e-6
    g.gc._set("FORCE_START", g.t)
    g.run(119.0)
    assert g.gc.max_allowed_bots("blue") == 5
    g.run(1.5)
    assert g.gc.max_allowed_bots("blue") == 6 and g.gc.card_times["blue"] == []
    assert g.gc.yellow_cards["blue"] == 1  # given in the match: still counted


def test_a_yellow_card_with_three_running_is_a_red_card_for_good():
    g = _Game()
    g.to_running()
    for _ in range(3):
        g.gc._yellow_card("yellow", g.t, "test")
    assert g.gc.max_allowed_bots("yellow") == 3
    g.gc._yellow_card("yellow", g.t, "test")
    assert (g.gc.yellow_cards["yellow"], g.gc.red_cards["yellow"]) == (3, 1)
    assert g.gc.cards[-1] == {"team": "yellow", "card": "red", "t": round(g.t, 3), "cause": "MULTIPLE_CARDS"}
    assert g.gc.max_allowed_bots("yellow") == 2
    g.gc.card_times["yellow"] = []  # the yellow cards over: the red one stays
    assert g.gc.max_allowed_bots("yellow") == 5
    assert decode_referee(g.gc.referee(g.t)).yellow.red_cards == 1  # type: ignore[union-attr]


def test_too_many_robots_is_judged_only_after_the_removal_time():
    ar = AutoReferee(AutoRefConfig(FIELD, "B"))
    robots = {RobotId("blue", i): (-1.0 - 0.4 * i, 0.5) for i in range(6)}
    full = RefereeState("FORCE_START", 1, blue=TeamInfo(max_allowed_bots=6), yellow=TeamInfo(max_allowed_bots=6))
    carded = RefereeState("FORCE_START", 1, blue=TeamInfo(max_allowed_bots=5), yellow=TeamInfo(max_allowed_bots=6))
    assert ar.observe(_ws(0.0, robots), full) == []
    seen = [e.kind for k in range(1, 100) for e in ar.observe(_ws(0.1 * k, robots), carded)]
    assert "TOO_MANY_ROBOTS" not in seen  # 9.9 s after the card: the robot may still be on its way off
    late = [e for e in ar.observe(_ws(10.1, robots), carded) if e.kind == "TOO_MANY_ROBOTS"]
    assert len(late) == 1 and late[0].team == "blue"
    assert late[0].details["num_robots_allowed"] == 5 and late[0].details["num_robots_on_field"] == 6
    # without a referee's TeamInfo the division's number holds, as before
    ar2 = AutoReferee(AutoRefConfig(FIELD, "B"))
    seven = {**robots, RobotId("blue", 6): (-3.0, -1.0)}
    assert "TOO_MANY_ROBOTS" in [e.kind for e in ar2.observe(_ws(0.0, seven), Command("FORCE_START", 1))]


def test_a_carded_team_takes_a_robot_off_and_brings_it_back_at_a_stop_after_the_card():
    blue = load_team("blue", ["tactics"], None, 4)
    yellow = load_team("yellow", ["tactics"], None, 4)
    mt = Match(MatchConfig(half_seconds=12.0, half_time_seconds=1.0, seed=2), blue, yellow)
    mt.gc.cfg.yellow_card_seconds = 4.0
    mt.gc.cfg.max_robots = mt.autoref.cfg.max_robots = 4  # a team of 4 that may have 4: a card leaves it 3
    carded_at = None
    while mt.step():
        t = mt.world.state().t
        if carded_at is None and mt.gc.command in ("NORMAL_START", "FORCE_START") and t > 5.0:
            mt.gc._yellow_card("blue", t, "test")
            carded_at = t
        if carded_at is not None and mt.off["blue"]:
            rid = RobotId("blue", next(iter(mt.off["blue"])))
            assert rid not in mt._on_field(mt.world.state()).robots  # nobody sees it, nobody counts it
            assert abs(mt.world.state().robots[rid].y) > FIELD.wall_y
            if mt.gc.max_allowed_bots("blue") == 4 and mt.gc.command != "STOP":  # the card over: the next stop
                b = mt.world.state().ball
                mt.gc._stop_for(t, "FORCE_START", (b.x, b.y))
    assert carded_at is not None
    r = mt.finish().report()
    changes = [(s["change"], s["team"]) for s in r["substitutions"]]
    assert changes[:2] == [("leaving", "blue"), ("off", "blue")], changes
    off_t = r["substitutions"][1]["t"]
    assert off_t - carded_at < 10.0  # off the field within the removal time
    assert ("back", "blue") in changes
    assert r["cards"][0]["card"] == "yellow" and r["yellow_cards"] == {"blue": 1, "yellow": 0}
    assert "TOO_MANY_ROBOTS" not in r["fouls"]["blue"]
    assert r["completed"]
    from runtime.match.picture import match_doc

    doc = match_doc(mt)  # the animation: the robot's leaving and return on its row, the cards in the notes
    carded = [w for w in doc["switches"] if w["why"] == "card"]
    assert [w["to"] for w in carded][:2] == ["leaves the field", "off the field"]
    assert "cards blue: 1 yellow, 0 red" in doc["notes"]
