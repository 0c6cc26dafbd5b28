"""`tactic match --vision URL --radio URL`: both teams in a simulator, refereed by a game controller.

The simulator is the project's loopback fake of grSim's default setup (tests/test_radio_fakesim.py: Division A,
11 robots per team, 4 cameras, grSim commands and replacement), in its own process; the game controller is the
built-in one (``--gc builtin``) or a scripted fake of a league controller already running (``--gc HOST:PORT``:
its auto-referee TCP port and Referee datagrams to a UDP port). The league's own controller is in
tests/test_match_gc.py. A match here runs on the simulator's clock (real time), a few seconds long.
"""

from __future__ import annotations

import json
import socket
import threading
import time

import pytest
from test_radio_fakesim import FakeProcess, free_port

from runtime.match.events import from_proto
from runtime.match.rcon import DelimitedStream
from runtime.radio.proto import grSim_Packet_pb2, ssl_gc_rcon_autoref_pb2, ssl_gc_rcon_pb2
from runtime.radio.referee import TeamInfo, encode_referee
from tactic_dsl.cli import main


@pytest.fixture
def sim():
    fp = FakeProcess(free_port())
    yield fp
    if fp.proc.poll() is None:
        fp.proc.kill()
        fp.proc.wait()


def _match(sim: FakeProcess, tmp_path, *extra: str) -> tuple[int, dict]:
    out = tmp_path / "report.json"
    code = main(["match", "--vision", f"udp://127.0.0.1:{sim.vision_port}",
                 "--radio", f"grsim://127.0.0.1:{sim.port('cmd')}", "--format", "json", "-o", str(out), "-q", *extra])
    return code, json.loads(out.read_text())


def test_two_teams_in_the_simulator_follow_the_builtin_controller(sim, tmp_path):
    """Each team runs its own loop on the simulator's vision and reads the controller's messages from its own
    side: blue's kickoff is `prepare_kickoff_us` for blue and `_them` for yellow; blue takes it (the ball moves
    within the kickoff's 10 s), and the half ends the match (--halves 1) with the report."""
    code, rep = _match(sim, tmp_path, "--gc", "builtin", "--half", "6s", "--halves", "1")
    res = sim.result()
    assert code == 0, rep.get("failure")
    assert rep["completed"] and rep["stage"] == "NORMAL_HALF_TIME"
    assert rep["simulator"]["field"] == [12.0, 9.0] and rep["division"] == "A"  # from vision's geometry
    loops = rep["team_loops"]
    for team in ("blue", "yellow"):
        assert loops[team]["robots"] == list(range(11))
        assert loops[team]["frames"] > 0 and loops[team]["controller_errors"] == 0
    assert loops["blue"]["game_frames"].get("prepare_kickoff_us", 0) > 0
    assert loops["yellow"]["game_frames"].get("prepare_kickoff_them", 0) > 0
    assert loops["blue"]["game_frames"].get("running", 0) > 0
    first = rep["restarts"][0]
    assert first["command"] == "KICKOFF_BLUE" and first["taken"], rep["restarts"]
    assert res["kicks"] >= 1  # the kickoff's kick reached the simulator as a grSim command
    assert rep["frames"] > 0 and rep["simulated_seconds"] >= 6.0


class FakeLeagueController:
    """A league controller already running, scripted: the auto-referee TCP protocol (greeting, registration,
    each event answered OK) and Referee datagrams at 20 Hz to a UDP port. Once our auto-referee registered:
    HALT, STOP, then FORCE_START; 1.5 s
    into it the ball is sent rolling over the touch line (a grSim replacement); on our auto-referee's ball-out
    event: STOP, then HALT in POST_GAME, which ends the match (at the latest 60 s after the start)."""

    def __init__(self, sim_cmd_port: int) -> None:
        self.server = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self.server.bind(("127.0.0.1", 0))
        self.server.listen(1)
        self.port = int(self.server.getsockname()[1])
        self.ref_port = free_port()
        self.sim_cmd_port = sim_cmd_port
        self.identifier: str | None = None
        self.events: list = []
        self.sent: list[str] = []
        self.command, self.stage, self.counter = "HALT", "NORMAL_FIRST_HALF", 0
        self._stop = threading.Event()
        self._threads = [threading.Thread(target=self._serve, daemon=True),
                         threading.Thread(target=self._referee, daemon=True)]

    def start(self) -> FakeLeagueController:
        for t in self._threads:
            t.start()
        return self

    def _set(self, command: str, stage: str | None = None) -> None:
        self.command, self.counter = command, self.counter + 1
        if stage is not None:
            self.stage = stage
        self.sent.append(command)

    def _serve(self) -> None:
        conn, _ = self.server.accept()
        conn.settimeout(30)
        stream = DelimitedStream(conn)
        ok = ssl_gc_rcon_autoref_pb2.ControllerToAutoRef()
        ok.controller_reply.status_code = ssl_gc_rcon_pb2.ControllerReply.OK
        stream.send(ok)
        reg = ssl_gc_rcon_autoref_pb2.AutoRefRegistration()
        reg.ParseFromString(stream.read())
        self.identifier = reg.identifier
        stream.send(ok)
        while not self._stop.is_set():
            msg = ssl_gc_rcon_autoref_pb2.AutoRefToController()
            try:
                msg.ParseFromString(stream.read())
            except Exception:
                return
            ev = from_proto(msg.game_event)
            self.events.append(ev)
            stream.send(ok)
            if ev.kind.startswith("BALL_LEFT_FIELD") and self.command == "FORCE_START":
                self._set("STOP")

    def _referee(self) -> None:
        out = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        t0: float | None = None
        kicked = stopped_at = None
        while not self._stop.is_set():
            if t0 is None and self.identifier is not None:
                t0 = time.monotonic()  # the script starts when our auto-referee has registered
            t = time.monotonic() - t0 if t0 is not None else -1.0
            if self.command == "HALT" and not self.sent and t > 0.5:
                self._set("STOP")
            elif self.command == "STOP" and len(self.sent) == 1 and t > 4.0:
                self._set("FORCE_START")
                kicked = t
            elif self.command == "FORCE_START" and kicked is not None and t - kicked > 1.5 and kicked > 0:
                pkt = grSim_Packet_pb2.grSim_Packet()
                pkt.replacement.ball.x, pkt.replacement.ball.y = 2.0, 4.3
                pkt.replacement.ball.vx, pkt.replacement.ball.vy = 0.0, 2.0
                out.sendto(pkt.SerializeToString(), ("127.0.0.1", self.sim_cmd_port))
                kicked = -1.0
            elif self.command == "STOP" and len(self.sent) == 3:
                stopped_at = stopped_at or t
                if t - stopped_at > 1.0:
                    self._set("HALT", "POST_GAME")
            elif self.command != "HALT" and t > 60.0:  # no ball-out came: end the match (the test then fails)
                self._set("HALT", "POST_GAME")
            info = TeamInfo(name="x", goalkeeper=0)
            out.sendto(encode_referee(self.command, command_counter=self.counter, stage=self.stage,
                                      packet_timestamp=int(time.time() * 1e6), source="fake-gc",
                                      blue_team_on_positive_half=False, yellow=info, blue=info),
                       ("127.0.0.1", self.ref_port))
            time.sleep(0.05)
        out.close()

    def close(self) -> None:
        self._stop.set()
        self.server.close()


def test_a_controller_already_running_gets_our_events_and_its_commands_drive_the_match(sim, tmp_path):
    """--gc HOST:PORT: our auto-referee registers as `tactic-dsl` and reports the ball leaving the field where
    it crossed the line; the controller's STOP, FORCE_START, STOP, HALT reach both teams (their loops' game
    states) and the match ends at its POST_GAME with the report of what it commanded."""
    gc = FakeLeagueController(sim.port("cmd")).start()
    try:
        code, rep = _match(sim, tmp_path, "--gc", f"127.0.0.1:{gc.port}",
                           "--referee", f"udp://127.0.0.1:{gc.ref_port}", "--half", "5min")
    finally:
        gc.close()
    sim.result()
    assert code == 0, rep.get("failure")
    assert gc.identifier == "tactic-dsl"
    outs = [e for e in gc.events if e.kind.startswith("BALL_LEFT_FIELD")]
    assert outs, gc.events  # the ball we sent over the touch line, or one the teams kicked out before it
    x, y = outs[0].location
    line = "TOUCH" if abs(abs(y) - 4.5) < 0.15 else "GOAL" if abs(abs(x) - 6.0) < 0.15 else None
    assert outs[0].kind == f"BALL_LEFT_FIELD_{line}_LINE", outs[0]
    assert [c["command"] for c in rep["commands"]] == ["STOP", "FORCE_START", "STOP", "HALT"]
    assert rep["completed"] and rep["stage"] == "POST_GAME"
    assert rep["ball_events"][0]["kind"] == outs[0].kind
    for team in ("blue", "yellow"):
        frames = rep["team_loops"][team]["game_frames"]
        assert frames.get("stop", 0) > 0 and frames.get("running", 0) > 0, frames


class FakeCardController(FakeLeagueController):
    """A league controller that shows yellow a card: STOP, then yellow's ``max_allowed_bots`` drops to 10 (as
    after a yellow card). Like the league's controller it goes on (FORCE_START) only once the team has taken the
    robot off, 12 s after the card (the 10 s removal time and 2 s), and never after our auto-referee reported
    TOO_MANY_ROBOTS; 1 s into the play: STOP with the card over (11 again), 4 s later HALT in POST_GAME. The
    match ends at the latest 60 s after the start."""

    def _referee(self) -> None:
        out = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        t0: float | None = None
        allowed = 11
        mark = 0.0
        while not self._stop.is_set():
            if t0 is None and self.identifier is not None:
                t0 = time.monotonic()
            t = time.monotonic() - t0 if t0 is not None else -1.0
            too_many = any(e.kind == "TOO_MANY_ROBOTS" for e in self.events)
            if self.command == "HALT" and not self.sent and t > 0.5:
                self._set("STOP")
            elif self.command == "STOP" and len(self.sent) == 1 and allowed == 11 and t > 1.0:
                allowed, mark = 10, t  # the card
            elif self.command == "STOP" and len(self.sent) == 1 and t - mark > 12.0 and not too_many:
                self._set("FORCE_START")
                mark = t
            elif self.command == "FORCE_START" and t - mark > 1.0:
                self._set("STOP")
                allowed, mark = 11, t  # the card is over
            elif self.command == "STOP" and len(self.sent) == 3 and t - mark > 4.0:
                self._set("HALT", "POST_GAME")
            elif self.command != "HALT" and t > 60.0:
                self._set("HALT", "POST_GAME")
            blue = TeamInfo(name="b", goalkeeper=0)
            yellow = TeamInfo(name="y", goalkeeper=0, yellow_cards=int(allowed < 11), max_allowed_bots=allowed)
            out.sendto(encode_referee(self.command, command_counter=self.counter, stage=self.stage,
                                      packet_timestamp=int(time.time() * 1e6), source="fake-gc",
                                      blue_team_on_positive_half=False, yellow=yellow, blue=blue),
                       ("127.0.0.1", self.ref_port))
            time.sleep(0.05)
        out.close()


def test_a_card_takes_a_robot_off_in_the_simulator_and_it_comes_back(sim, tmp_path):
    """Yellow's max_allowed_bots drops to 10 in a STOP: yellow drives the field player nearest a touch line into
    the field margin near the halfway line, the robot handler (a grSim replacement) takes it out, no
    TOO_MANY_ROBOTS is reported and the game goes on; when the card is over, at the next STOP it comes back and
    plays. The report lists the substitutions as the built-in match's does."""
    gc = FakeCardController(sim.port("cmd")).start()
    try:
        code, rep = _match(sim, tmp_path, "--gc", f"127.0.0.1:{gc.port}",
                           "--referee", f"udp://127.0.0.1:{gc.ref_port}", "--half", "5min")
    finally:
        gc.close()
    res = sim.result()
    assert code == 0, rep.get("failure")
    assert not [e for e in gc.events if e.kind == "TOO_MANY_ROBOTS"], gc.events
    assert [c["command"] for c in rep["commands"]] == ["STOP", "FORCE_START", "STOP", "HALT"]  # the STOP ended
    subs = rep["substitutions"]
    assert {s["team"] for s in subs} == {"yellow"}, subs
    assert [s["change"] for s in subs] == ["leaving", "off", "back"], subs
    assert len({s["robot"] for s in subs}) == 1 and subs[0]["robot"] != 0  # one field player, not the keeper
    assert subs[1]["t"] - subs[0]["t"] < 10.0  # off within the removal time
    assert subs[2]["t"] >= rep["commands"][2]["t"] - 0.1  # back in the STOP after the card (the report's clock)
    assert res["replacements"] >= 2  # the handler's: out, and in again
    frames = rep["team_loops"]["yellow"]["game_frames"]
    assert frames.get("running", 0) > 0, frames


def _team_world(t: float, robots: dict, allowed: int | None, command: str = "STOP", ball=(3.0, 0.0)):
    from runtime.game.state import GameSituation, GameState
    from runtime.world.types import BallState, RobotId, RobotState, world_state

    game = GameSituation(state=GameState.stop if command == "STOP" else GameState.running, command=command,
                         our_goalkeeper=0, max_allowed_bots=allowed)
    return world_state(t, BallState(*ball), {RobotId(*k): RobotState(*v) for k, v in robots.items()}, game)


def test_a_team_takes_the_robot_nearest_a_touch_line_off_and_puts_it_back_at_a_stop():
    """The team's side of a card, without a simulator: allowance 3 of 4 -> the field player nearest a touch line
    (not the keeper, though it is nearer) leaves the tactics and drives for the margin near the halfway line; the
    robot handler takes it out there only with the ball 0.5 m away; back to 4 in play: it stays off until a STOP,
    where the handler puts it in on the team's touch line in its own half and it plays again."""
    from runtime.match.cli import _default_library
    from runtime.match.match import load_team
    from runtime.match.real import TeamController
    from runtime.world.field import Field
    from runtime.world.types import RobotId

    calls: list = []
    setup = load_team("yellow", [str(_default_library())], None, 4)
    ctl = TeamController(setup, lambda: Field.division("B"), 0, 6, handler=lambda rid, pose: calls.append(
        (rid, pose)) is None)
    robots = {("yellow", 0): (-4.0, 2.9, 0.0), ("yellow", 1): (0.0, 0.0, 0.0), ("yellow", 2): (-1.5, 2.2, 0.0),
              ("yellow", 3): (-2.0, -1.0, 0.0), ("blue", 0): (2.0, 0.0, 0.0)}
    acts = ctl(_team_world(0.0, robots, 4))
    assert set(acts) == {RobotId("yellow", i) for i in range(4)} and not ctl.substitutions
    acts = ctl(_team_world(0.1, robots, 3))
    assert ctl.leaving == {2} and [s["change"] for s in ctl.substitutions] == ["leaving"]
    a = acts[RobotId("yellow", 2)]
    assert a.frame == "field" and a.vx > 0 and a.vy > 0  # toward (-0.5, 3.15): the halfway line, the +y margin
    assert len(ctl.ctl.agents) == 3  # type: ignore[union-attr]
    robots[("yellow", 2)] = (-0.4, 3.15, 0.0)
    ctl(_team_world(2.0, robots, 3, ball=(-0.4, 2.8)))  # in the area, but the ball within 0.5 m: it waits
    assert ctl.leaving == {2} and not calls
    ctl(_team_world(2.1, robots, 3))
    assert ctl.off == {2} and calls == [(RobotId("yellow", 2), None)]
    del robots[("yellow", 2)]  # out of the simulator
    ctl(_team_world(5.0, robots, 4, command="FORCE_START"))
    assert ctl.off == {2} and len(calls) == 1  # a robot comes back in a STOP only
    acts = ctl(_team_world(6.0, robots, 4))
    assert ctl.off == set() and [s["change"] for s in ctl.substitutions] == ["leaving", "off", "back"]
    rid, (x, y, _th) = calls[1]
    assert rid == RobotId("yellow", 2) and -1.0 <= x < 0.0 and abs(y + 2.9) < 1e-9  # own half, -y touch line
    assert len(ctl.ctl.agents) == 4  # type: ignore[union-attr]


def test_usage_errors_say_what_to_give(capsys):
    assert main(["match", "--vision", "udp://127.0.0.1:1"]) == 2
    assert "--radio URL" in capsys.readouterr().err
    assert main(["match", "--gc", "127.0.0.1:10007"]) == 2
    assert "give --vision" in capsys.readouterr().err
    assert main(["match", "--vision", "udp://127.0.0.1:1", "--radio", "grsim://127.0.0.1:2", "--gc", "x:y"]) == 2
    assert "HOST:PORT" in capsys.readouterr().err
    assert main(["match", "--vision", "udp://127.0.0.1:1", "--radio", "grsim://127.0.0.1:2",
                 "--animation", "a.html"]) == 2
    assert "--record" in capsys.readouterr().err


def test_no_vision_exits_3_saying_where_it_listened(capsys):
    code = main(["match", "--vision", f"udp://127.0.0.1:{free_port()}", "--radio", "grsim://127.0.0.1:20011",
                 "--gc", "builtin", "--wait-vision", "0.3"])
    err = capsys.readouterr().err
    assert code == 3 and "no vision on udp://127.0.0.1:" in err and "Traceback" not in err


def _watcher():
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "benchmarks"))
    from match_vision_check import BallLineWatcher

    return BallLineWatcher(half_length=6.0, half_width=4.5, goal_width=1.8)


def test_the_independent_listener_counts_each_crossing_once():
    """benchmarks/match_vision_check.py's watcher: the whole ball over a line after being inside is one crossing;
    jitter at the line is not another; back 0.1 m inside re-arms it; a goal line between the posts is a goal."""
    w = _watcher()
    for k in range(10):  # rolls over the touch line, then jitters about it
        w.feed(k * 0.1, 1.0, 4.30 + 0.03 * k)
    for k in range(6):
        w.feed(1.0 + k * 0.1, 1.0, 4.52 + (0.02 if k % 2 else -0.01))
    assert [c.kind for c in w.crossings] == ["BALL_LEFT_FIELD_TOUCH_LINE"]
    w.feed(2.0, 1.0, 4.45)  # placed back, not 0.1 m inside yet: still disarmed
    w.feed(2.1, 1.0, 4.6)
    assert len(w.crossings) == 1
    w.feed(2.9, 5.0, 0.5)  # inside again, then into the goal between the posts
    w.feed(3.0, 5.95, 0.55)
    w.feed(3.1, 6.05, 0.6)
    w.feed(4.0, 0.0, 0.0)
    w.feed(4.1, -5.95, 1.2)
    w.feed(4.2, -6.05, 1.3)  # over the goal line outside the posts (0.9 m): goal line
    assert [c.kind for c in w.crossings] == ["BALL_LEFT_FIELD_TOUCH_LINE", "POSSIBLE_GOAL",
                                             "BALL_LEFT_FIELD_GOAL_LINE"]
    assert w.crossings[1].t == 3.1 and w.crossings[1].in_play


def test_the_listener_matches_crossings_with_the_report_by_kind_and_time():
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "benchmarks"))
    from match_vision_check import Crossing, compare

    crossings = [Crossing(100.0, "POSSIBLE_GOAL", 6.1, 0.2, "NORMAL_START"),
                 Crossing(120.0, "BALL_LEFT_FIELD_TOUCH_LINE", 1.0, 4.6, "FORCE_START"),
                 Crossing(130.0, "BALL_LEFT_FIELD_TOUCH_LINE", 1.0, 4.6, "STOP")]  # not in play: not an event
    report = {"ball_events": [{"kind": "POSSIBLE_GOAL", "capture": 100.2},
                              {"kind": "BALL_LEFT_FIELD_GOAL_LINE", "capture": 140.0}]}
    missing, extra = compare(crossings, report, 0.5)
    assert [c.t for c in missing] == [120.0]
    assert [e["capture"] for e in extra] == [140.0]


def test_ctrl_c_ends_the_match_with_the_report_so_far(sim, tmp_path):
    """SIGINT (Ctrl-C) during the match: the teams' loops stop their robots, the report so far is written (marked
    interrupted) and the exit code is 130."""
    import os
    import signal
    import subprocess
    import sys
    from pathlib import Path

    root = str(Path(__file__).resolve().parent.parent)
    out = tmp_path / "report.json"
    proc = subprocess.Popen([sys.executable, "-m", "tactic_dsl", "match", "--vision",
                             f"udp://127.0.0.1:{sim.vision_port}", "--radio", f"grsim://127.0.0.1:{sim.port('cmd')}",
                             "--gc", "builtin", "--half", "5min", "--format", "json", "-o", str(out)],
                            cwd=root, env={**os.environ, "PYTHONPATH": root}, stderr=subprocess.PIPE, text=True)
    assert proc.stderr is not None
    line = proc.stderr.readline()  # the first status line: the match is under way
    assert line.startswith("1st"), line
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=600)  # a guard against a hang only
    sim.result()
    assert proc.returncode == 130, err
    rep = json.loads(out.read_text())
    assert rep["interrupted"] and not rep["completed"] and rep["frames"] > 0
    assert "Traceback" not in err
