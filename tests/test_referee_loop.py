"""The loop under the referee: HALT stops at once and pauses the tactics' clock, STOP commits per robot (the
tactics keep running under the guard), referee silence is reported and handled, a ball never seen is never
chased, and the guard's corrections are counted by rule."""

from __future__ import annotations

import math

from fake_clock import FakeClock

from runtime.radio import MockTransport, RefereeGuard, RobotCommand, run_loop
from runtime.radio.loop import NO_BALL
from runtime.radio.referee import RefereeState, TeamInfo
from runtime.world.types import BallState, RobotAction, RobotId, RobotState, WorldState

OURS = (0, 1)


class Source:
    """A still world at the loop's clock; robot 0 0.3 m from the ball, facing it."""

    def __init__(self, ball_seen: bool = True) -> None:
        self._last: float | None = None
        self.ball_seen = ball_seen

    def poll(self, now: float) -> WorldState:
        self._last = now
        robots = {RobotId("blue", 0): RobotState(0.7, 0.0, 0.0), RobotId("blue", 1): RobotState(-2.0, 1.0, 0.0)}
        w = WorldState(t=now, ball=BallState(1.0, 0.0), robots=robots)
        if not self.ball_seen:
            from runtime.game.state import BALL_UNSEEN

            w = WorldState(t=now, ball=BallState(0.0, 0.0), robots=robots, game=BALL_UNSEEN)
        return w

    def last_update(self) -> float | None:
        return self._last


class Script:
    """A referee whose state changes at given loop times (``poll`` as RefereeReceiver's; ``heard`` counts)."""

    def __init__(self, clock: FakeClock, steps: list[tuple[float, float | None, RefereeState]]) -> None:
        self.clock, self.steps = clock, steps  # (from, until (None: on), state); after `until`: silent
        self.heard = 0
        self.state: RefereeState | None = None

    def poll(self) -> RefereeState | None:
        t = self.clock()
        for t0, t1, st in self.steps:
            if t0 <= t and (t1 is None or t < t1):
                self.state = st
                self.heard += 1
        return self.state


class Ctl:
    """Drives both robots at 2 m/s toward the ball and kicks; counts calls, commits and the clock it saw."""

    def __init__(self) -> None:
        self.calls = 0
        self.seen_t: list[float] = []
        self.commits: list[tuple[bool, dict | None]] = []

    def __call__(self, w: WorldState) -> dict[RobotId, RobotAction]:
        self.calls += 1
        self.seen_t.append(w.t)
        return {RobotId("blue", i): RobotAction(vx=2.0, kick_speed=4.0) for i in OURS}

    def commit(self, sent: bool, actions=None) -> None:
        self.commits.append((sent, actions))


def run(ctl, script_steps, frames=120, ball_seen=True):
    clk = FakeClock()
    tx = MockTransport()
    records = []
    ref = Script(clk, script_steps) if script_steps is not None else None
    rep = run_loop(Source(ball_seen), ctl, tx, clock=clk, sleep=clk.sleep, max_frames=frames, robot_ids=OURS,
                   referee=ref, on_frame=records.append, install_signal_handlers=False)
    return rep, tx, records


def test_stop_commits_every_frame_per_robot_and_counts_corrections():
    ctl = Ctl()
    rep, tx, records = run(ctl, [(0.0, None, RefereeState("STOP", 1))], frames=180)
    assert ctl.calls == 180 and len(ctl.commits) == 180
    assert all(not sent and acts for sent, acts in ctl.commits)  # every step went out, changed by the guard
    assert rep.committed == {"stop": 180} and rep.guarded == 180 and rep.game_frames == {"stop": 180}
    for r in records:
        for c in r.commands:
            assert math.hypot(c.forward, c.left) <= 1.4 + 1e-9 and c.kick_speed == 0.0
    assert rep.guard["kick"] == 360 and rep.guard["stop_speed"] > 0 and rep.guard["ball_distance"] > 0
    assert abs(rep.guard_after_grace["kick"] - (360 - 2 * 120)) <= 2  # the first 2 s (120 frames): grace time
    assert rep.guard_by_state["stop"] == rep.guard_after_grace
    assert "guard corrections" in rep.summary() and "stop 180/180" in rep.summary()


def test_halt_stops_in_its_first_frame_and_pauses_the_controller_clock():
    ctl = Ctl()
    steps = [(0.0, 0.5, RefereeState("FORCE_START", 1)), (0.5, 1.0, RefereeState("HALT", 2)),
             (1.0, None, RefereeState("FORCE_START", 3))]
    rep, tx, records = run(ctl, steps, frames=90)
    halted = [r for r in records if 0.5 <= r.t < 1.0 - 1e-9]
    assert halted and all(all(c.is_stop for c in r.commands) and len(r.commands) == 2 for r in halted)
    assert all(any(not c.is_stop for c in r.commands) for r in records if r.t < 0.5 - 1e-9)
    assert ctl.calls == 90 - len(halted)  # the controller waits under HALT
    # its clock leaves the halt out: no jump of 0.5 s between the last frame before and the first after
    gaps = [b - a for a, b in zip(ctl.seen_t, ctl.seen_t[1:], strict=False)]
    assert max(gaps) < 2.5 / 60 and abs(rep.halted_time - 0.5) < 2 / 60
    assert rep.watchdog == {}  # HALT is not a watchdog stop


def test_referee_silence_is_reported_and_treated_as_stop_then_halt():
    ctl = Ctl()
    rep, tx, records = run(ctl, [(0.0, 0.5, RefereeState("FORCE_START", 1))], frames=60 * 12)
    states = [r.world.game.state.value for r in records]
    assert states[int(0.5 * 60)] == "running"  # silent for less than 1 s: what it said holds
    assert states[int(1.6 * 60)] == "stop" and records[int(1.6 * 60)].world.game.referee_silent
    assert states[int(11 * 60)] == "halt"
    assert rep.referee_silences == 1 and rep.referee_silent_max > 11.0
    assert "REFEREE SILENT 1 time(s)" in rep.summary()


def test_no_referee_no_silence_and_open_play():
    ctl = Ctl()
    rep, tx, records = run(ctl, None, frames=30)
    assert rep.referee_silences == 0 and rep.game_frames == {"running": 30} and ctl.calls == 30
    assert records[0].world.game.is_default and rep.game_summary() == ""


def test_a_ball_never_seen_is_never_chased():
    ctl = Ctl()
    rep, tx, records = run(ctl, [(0.0, None, RefereeState("STOP", 1))], frames=30, ball_seen=False)
    assert ctl.calls == 0 and rep.watchdog == {NO_BALL: 30}
    assert all(all(c.is_stop for c in r.commands) for r in records)


def test_the_guard_does_not_push_robots_from_a_phantom_ball():
    from runtime.game.state import BALL_UNSEEN, GameSituation, GameState

    g = RefereeGuard("blue")
    g.update(GameSituation(state=GameState.stop, command="STOP", ball_seen=False))
    w = WorldState(0.0, BallState(0.0, 0.0), {RobotId("blue", 0): RobotState(0.3, 0.0, 0.0)}, BALL_UNSEEN)
    (c,) = g.apply([RobotCommand(id=0, forward=-1.0)], w)  # toward the placeholder at the centre spot
    assert c.forward == -1.0 and g.stats.pushed_out == 0


def test_goalkeeper_and_cards_reach_the_controller():
    ctl = Ctl()
    seen = []

    def spy(w):
        seen.append(w.game)
        return ctl(w)

    st = RefereeState("FORCE_START", 1, blue=TeamInfo(goalkeeper=4, yellow_cards=1, max_allowed_bots=5))
    run(spy, [(0.0, None, st)], frames=3)
    assert seen[-1].our_goalkeeper == 4 and seen[-1].our_yellow_cards == 1 and seen[-1].max_allowed_bots == 5


def test_the_status_line_shows_the_game_state_and_the_silence():
    import io

    clk = FakeClock()
    ref = Script(clk, [(0.0, 0.5, RefereeState("STOP", 1))])
    stream = io.StringIO()
    run_loop(Source(), Ctl(), MockTransport(), clock=clk, sleep=clk.sleep, max_frames=180, robot_ids=OURS,
             referee=ref, install_signal_handlers=False, status=True, status_stream=stream, status_every=0.5)
    import time

    time.sleep(0.2)  # the status line may be written by its own thread
    text = stream.getvalue()
    assert "ref STOP [stop]" in text and "SILENT" in text
