"""The league's ssl-game-controller as the referee: our auto-referee's events drive its commands.

The controller runs on loopback with its clock on the CI connection (deterministic: each CiInput carries the
time and a tracker frame of a scripted world, each answer is the Referee message for that time); its Referee
messages are decoded by runtime/radio/referee.py. Needs the binary (``.ci/run`` installs it with ``go
install``; see runtime/match/gcproc.py for where it is looked up).
"""

from __future__ import annotations

import pytest

from runtime.match.autoref import AutoRefConfig, AutoReferee, Command
from runtime.match.events import GameEvent
from runtime.match.gcproc import GameControllerProcess, find_game_controller
from runtime.match.rcon import AutoRefClient, CiClient, RconError, command_change, tracker_packet
from runtime.radio.referee import RefereeState, decode_referee
from runtime.world.field import Field
from runtime.world.types import BallState, RobotId, RobotState, WorldState

GC = find_game_controller()
pytestmark = pytest.mark.skipif(GC is None, reason=(
    "ssl-game-controller is not installed: .ci/install-game-controller builds it where the Go module proxy serves "
    "github.com/RoboCup-SSL/ssl-game-controller (it refused it with 403 on the project's machines in 2026-12); "
    "or set $SSL_GAME_CONTROLLER to a binary built from its source (docs/match.md)"))

T0 = 1_700_000_000_000_000_000  # ns: the controller's clock starts here


class Rig:
    """The controller, its CI connection and a scripted world (two robots and the ball)."""

    def __init__(self, gc: GameControllerProcess) -> None:
        self.gc = gc
        self.ci = CiClient(port=gc.ports["ci"])
        self.t = T0
        self.n = 0
        self.ball = BallState(0.0, 0.0)
        self.robots = {RobotId("blue", 0): RobotState(-2.0, 0.0, 0.0), RobotId("yellow", 0): RobotState(2.0, 0.0, 3.14)}

    def world(self) -> WorldState:
        return WorldState(self.t / 1e9, self.ball, dict(self.robots))

    def tick(self, dt: float = 0.05, commands: tuple[str, ...] = ()) -> RefereeState:
        self.t += int(dt * 1e9)
        self.n += 1
        data = self.ci.tick(self.t, api_inputs=[command_change(c) for c in commands],
                            tracker=tracker_packet(self.world(), self.n))
        return decode_referee(data)


@pytest.fixture
def rig():
    assert GC is not None
    with GameControllerProcess(GC, ci=True) as gc:
        r = Rig(gc)
        try:
            yield r
        finally:
            r.ci.close()


def _until(rig: Rig, pred, seconds: float, dt: float = 0.1) -> list[RefereeState]:
    seen: list[RefereeState] = []
    for _ in range(int(seconds / dt)):
        st = rig.tick(dt)
        if not seen or (seen[-1].command, seen[-1].command_counter, seen[-1].stage) != \
                (st.command, st.command_counter, st.stage):
            seen.append(st)
        if pred(st):
            return seen
    return seen


def test_ball_left_field_from_our_autoref_gives_the_other_team_placement_and_free_kick(rig):
    first = rig.tick()
    assert first.command == "HALT" and first.stage == "NORMAL_FIRST_HALF_PRE" and first.source
    ref = AutoRefClient(port=rig.gc.ports["autoref"], identifier="tactic-dsl-test")
    try:
        ref.register()
        assert rig.tick(commands=("STOP",)).command == "STOP"
        running = rig.tick(commands=("FORCE_START",))
        running = _until(rig, lambda s: s.stage == "NORMAL_FIRST_HALF", 1.0)[-1]
        assert running.command == "FORCE_START" and running.stage == "NORMAL_FIRST_HALF"
        # the ball rolls over the touch line (Division A field: 9 m wide), yellow touched it last:
        # our auto-referee sees it and reports it
        auto = AutoReferee(AutoRefConfig(Field.division("A"), "A"))
        yellow = RobotId("yellow", 0)
        rig.robots[yellow] = RobotState(1.0, 4.35, 1.57)
        rig.ball = BallState(1.0, 4.45, 0.0, 1.0)
        assert auto.observe(rig.world(), Command("FORCE_START", 2), touches=[yellow]) == []
        rig.ball = BallState(1.0, 4.56, 0.0, 1.0)
        events = auto.observe(rig.world(), Command("FORCE_START", 2), touches=[])
        assert [e.kind for e in events] == ["BALL_LEFT_FIELD_TOUCH_LINE"]
        assert events[0].team == "yellow" and events[0].location == pytest.approx((1.0, 4.5), abs=0.02)
        assert ref.send(events[0]), ref.rejected
        seen = _until(rig, lambda s: s.command.startswith("BALL_PLACEMENT"), 5.0)
    finally:
        ref.close()
    stop = next(s for s in seen if s.command == "STOP")
    assert stop.next_command == "DIRECT_FREE_BLUE"  # the free kick goes to the other team
    place = seen[-1]
    assert place.command == "BALL_PLACEMENT_BLUE", [s.command for s in seen]
    # the placement target: 0.2 m inside the touch line where the ball crossed it
    assert place.designated_position == pytest.approx((1.0, 4.3), abs=1e-3)
    assert place.command_counter > stop.command_counter > running.command_counter


def test_registration_with_an_empty_identifier_is_rejected(rig):
    rig.tick()
    ref = AutoRefClient(port=rig.gc.ports["autoref"], identifier="")
    try:
        with pytest.raises(RconError, match="rejected"):
            ref.register()
    finally:
        ref.close()


def test_possible_goal_halts_the_game(rig):
    rig.tick()
    ref = AutoRefClient(port=rig.gc.ports["autoref"], identifier="tactic-dsl-goal")
    try:
        ref.register()
        rig.tick(commands=("STOP",))
        rig.tick(commands=("FORCE_START",))
        _until(rig, lambda s: s.stage == "NORMAL_FIRST_HALF", 1.0)
        ev = GameEvent("POSSIBLE_GOAL", 0.0, "blue", 0, (6.0, 0.1), {"kicking_team": "blue", "max_ball_height": 0.0})
        assert ref.send(ev), ref.rejected
        seen = _until(rig, lambda s: s.command == "HALT", 2.0)
    finally:
        ref.close()
    # the league's controller halts for the human referee to approve a possible goal (auto-approve is off)
    assert seen[-1].command == "HALT"


def test_a_match_refereed_by_the_league_controller_follows_our_auto_referee():
    from runtime.match.match import Match, MatchConfig, load_team

    cfg = MatchConfig(division="B", half_seconds=15.0, half_time_seconds=1.0, seed=3, referee="league")
    mt = Match(cfg, load_team("blue", ["tactics"], None, 6), load_team("yellow", ["tactics"], None, 6))
    try:
        res = mt.run()
    finally:
        mt.close()
    rep = res.report()
    gc = mt.gc
    history = gc.history  # type: ignore[attr-defined]
    assert rep["completed"] and gc.stage == "POST_GAME", history
    commands = [c for k, (_, c, _) in enumerate(history) if k == 0 or history[k - 1][1] != c]
    assert commands[:3] == ["STOP", "PREPARE_KICKOFF_YELLOW", "NORMAL_START"]  # its first kickoff is yellow's
    assert rep["restarts"][0]["command"] == "KICKOFF_YELLOW"
    sent = [e for e in gc.events if e.kind.startswith("BALL_LEFT_FIELD")]
    for ev in sent:  # each ball out: STOP once its proposal window (1 s) closed, the other team's free kick next
        after = [(t, c, n) for t, c, n in history if t >= ev.t - 1e-9]
        assert after and after[0][1] == "STOP" and after[0][0] - ev.t < 1.5, (ev, after[:2])
        assert after[0][2] == f"DIRECT_FREE_{'YELLOW' if ev.team == 'blue' else 'BLUE'}"
    assert gc.autoref_client.rejected == []  # type: ignore[attr-defined]


def test_a_match_in_a_simulator_refereed_by_the_league_controller(tmp_path):
    """`tactic match --vision --radio --gc auto` against the loopback fake of grSim's default setup: the league's
    controller (its clock on the CI connection, following the simulator's capture time) starts with yellow's
    kickoff, both teams follow its commands from their own sides, yellow takes the kickoff, and every ball-out
    our auto-referee reports is followed by STOP and the other team's free kick."""
    import json

    from test_radio_fakesim import FakeProcess, free_port

    from tactic_dsl.cli import main

    sim = FakeProcess(free_port())
    out = tmp_path / "report.json"
    try:
        code = main(["match", "--vision", f"udp://127.0.0.1:{sim.vision_port}",
                     "--radio", f"grsim://127.0.0.1:{sim.port('cmd')}", "--gc", "auto", "--half", "20s",
                     "--halves", "1", "--format", "json", "-o", str(out), "-q"])
    finally:
        sim.result()
    rep = json.loads(out.read_text())
    assert code == 0, rep.get("failure")
    assert rep["completed"] and rep["events_rejected"] == []
    commands = [c["command"] for c in rep["commands"]]
    assert commands[:3] == ["STOP", "PREPARE_KICKOFF_YELLOW", "NORMAL_START"], commands
    assert rep["restarts"][0]["command"] == "KICKOFF_YELLOW" and rep["restarts"][0]["taken"]
    loops = rep["team_loops"]
    assert loops["yellow"]["game_frames"].get("prepare_kickoff_us", 0) > 0
    assert loops["blue"]["game_frames"].get("prepare_kickoff_them", 0) > 0
    for ev in (e for e in rep["ball_events"] if e["kind"].startswith("BALL_LEFT_FIELD")):
        after = [c for c in rep["commands"] if c["t"] >= ev["t"] - 1e-9]
        assert after and after[0]["command"] == "STOP" and after[0]["t"] - ev["t"] < 1.5, (ev, after[:2])
        assert after[0]["next"] == f"DIRECT_FREE_{'YELLOW' if ev['team'] == 'blue' else 'BLUE'}"


def test_the_league_controllers_red_card_reaches_the_match_report():
    """A red card the league's controller gives is counted as the controller's TeamInfo says (the report's
    ``red_cards``; only the yellow cards were followed)."""
    from runtime.match.controller import ControllerConfig
    from runtime.match.league import LeagueController
    from runtime.radio.proto import ssl_gc_api_pb2, ssl_gc_change_pb2, ssl_gc_common_pb2

    assert GC is not None
    with GameControllerProcess(GC, ci=True) as proc:
        c = LeagueController(ControllerConfig(field=Field.division("B")), proc)
        try:
            red = ssl_gc_change_pb2.Change()
            red.add_red_card_change.for_team = ssl_gc_common_pb2.YELLOW
            c._pending.append(ssl_gc_api_pb2.Input(change=red))
            for k in range(1, 4):
                c.step(WorldState(0.05 * k, BallState(0.0, 0.0), {}))
        finally:
            c.close()
    assert c.ref.yellow is not None and c.ref.yellow.red_cards == 1
    assert c.red_cards == {"blue": 0, "yellow": 1}
