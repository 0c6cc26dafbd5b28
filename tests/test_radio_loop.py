"""The control loop and its watchdog, on a fake clock (fast, deterministic)."""

from __future__ import annotations

import io
import math
import os
import signal
import threading
import time

import pytest
from fake_clock import FakeClock

from runtime.radio import (
    CommandLimits,
    JsonlTransport,
    MockTransport,
    RefereeState,
    SimWorldSource,
    VisionSource,
    VisionTracker,
    run_loop,
)
from runtime.radio.loop import CONTROLLER_ERROR, LATE, NO_WORLD, OVERRUN, VISION_SILENT
from runtime.radio.transport import read_jsonl
from runtime.radio.vision import encode_detection
from runtime.world.types import BallState, RobotAction, RobotId, RobotState, WorldState

OURS = (0, 1, 2)


def make_world(t: float = 0.0) -> WorldState:
    robots = {RobotId("blue", i): RobotState(-1.0 - i, 0.5 * i, 0.0) for i in OURS}
    robots |= {RobotId("yellow", i): RobotState(1.0 + i, 0.0, math.pi) for i in range(2)}
    return WorldState(t=t, ball=BallState(2.0, 2.0), robots=robots)


class StaticSource:
    """Always the same world; ``silent_after``: last_update stops advancing after that clock time."""

    def __init__(self, silent_after: float | None = None) -> None:
        self.silent_after = silent_after
        self._last: float | None = None

    def poll(self, now: float) -> WorldState:
        if self.silent_after is None or now <= self.silent_after:
            self._last = now
        return make_world(now)

    def last_update(self) -> float | None:
        return self._last


def drive(world: WorldState) -> dict[RobotId, RobotAction]:
    """Drive our robots 0 and 1 forward (robot 2 gets no action), kick with 0."""
    return {
        RobotId("blue", 0): RobotAction(vx=1.0, kick_speed=3.0),
        RobotId("blue", 1): RobotAction(vx=0.5, w=1.0),
    }


def moving(cmds) -> bool:
    return any(not c.is_stop for c in cmds)


def all_stopped(cmds, ids=OURS) -> bool:
    return sorted(c.id for c in cmds) == sorted(ids) and all(c.is_stop for c in cmds)


def run(controller, *, source=None, frames=20, **kw):
    kw.setdefault("robot_ids", OURS)
    clk = FakeClock()
    tx = MockTransport()
    records = []
    rep = run_loop(
        source if source is not None else StaticSource(),
        controller,
        tx,
        team="blue",
        clock=clk,
        sleep=clk.sleep,
        max_frames=frames,
        on_frame=records.append,
        **kw,
    )
    return rep, tx, records, clk


def test_normal_frames_command_our_robots_and_stop_the_rest():
    rep, tx, records, clk = run(drive, frames=10)
    assert rep.reason == "max-frames" and rep.frames == 10 and rep.stop_frames == 0
    team, cmds = tx.frames[0]
    assert team == "blue"
    by_id = {c.id: c for c in cmds}
    assert set(by_id) == set(OURS)  # yellow robots never commanded; blue 2 gets an explicit stop
    assert by_id[0].forward == 1.0 and by_id[0].kick_speed == 3.0 and by_id[1].angular == 1.0
    assert by_id[2].is_stop
    assert clk.t == pytest.approx(10 / 60)  # paced at 60 Hz by the injected sleep
    # the last frames are the final stop frames sent on exit
    assert rep.final_stops_sent == 3 and all(all_stopped(c) for _, c in tx.frames[-3:])
    assert len(tx.frames) == 13


def test_controller_exception_stops_every_robot():
    def ctl(world):
        if 5 <= ctl.calls < 7:
            ctl.calls += 1
            raise RuntimeError("planner exploded")
        ctl.calls += 1
        return drive(world)

    ctl.calls = 0
    rep, tx, records, _ = run(ctl, frames=10)
    assert [r.watchdog for r in records[4:8]] == [None, CONTROLLER_ERROR, CONTROLLER_ERROR, None]
    assert all_stopped(tx.frames[5][1]) and all_stopped(tx.frames[6][1])
    assert moving(tx.frames[7][1])  # recovers when the controller does
    assert rep.watchdog == {CONTROLLER_ERROR: 2} and "planner exploded" in rep.last_error


def test_consecutive_errors_end_the_run():
    def boom(world):
        raise ValueError("always")

    rep, tx, _, _ = run(boom, frames=100, max_consecutive_errors=5)
    assert rep.reason == "controller-error" and rep.frames == 5
    assert all(all_stopped(c) for _, c in tx.frames)


def test_bad_controller_output_is_a_controller_error():
    rep, tx, records, _ = run(lambda w: {RobotId("blue", 0): "fast please"}, frames=3)
    assert all(r.watchdog == CONTROLLER_ERROR for r in records)
    assert all(all_stopped(c) for _, c in tx.frames)


def test_overrun_stops_every_robot():
    clk_ref = {}

    def slow(world):
        slow.calls += 1
        if slow.calls == 4:
            clk_ref["clk"].t += 0.05  # three frame budgets
        return drive(world)

    slow.calls = 0
    clk = FakeClock()
    clk_ref["clk"] = clk
    tx = MockTransport()
    records = []
    rep = run_loop(
        StaticSource(),
        slow,
        tx,
        team="blue",
        clock=clk,
        sleep=clk.sleep,
        max_frames=8,
        on_frame=records.append,
        robot_ids=OURS,
    )
    assert records[3].watchdog == OVERRUN and all_stopped(tx.frames[3][1])
    assert records[3].plan_time == pytest.approx(0.05)
    assert moving(tx.frames[4][1])
    assert rep.watchdog == {OVERRUN: 1} and rep.plan_time_max == pytest.approx(0.05)
    assert rep.late_frames == 1  # the loop skipped ahead instead of bursting


def test_vision_silence_stops_every_robot():
    rep, tx, records, _ = run(drive, source=StaticSource(silent_after=0.2), frames=60, vision_timeout=0.5)
    first_silent = next(i for i, r in enumerate(records) if r.watchdog == VISION_SILENT)
    assert records[first_silent].t > 0.2 + 0.5 - 1e-9
    assert all(r.watchdog == VISION_SILENT for r in records[first_silent:])
    assert all(all_stopped(c) for _, c in tx.frames[first_silent:])
    assert moving(tx.frames[first_silent - 1][1])


def test_vision_source_silence_with_real_tracker():
    class Feeder(VisionSource):
        def poll(self, now):
            if now < 0.3:
                pkt = encode_detection(
                    100.0 + now, robots=[(RobotId("blue", i), -1.0 - i, 0.0, 0.0) for i in OURS],
                    balls=[(1.0, 0.0)],  # a ball vision never saw would hold the robots (NO_BALL)
                )
                self.feed([pkt], now)
            return self.tracker.world_state()

    src = Feeder(VisionTracker("blue"))
    rep, tx, records, _ = run(drive, source=src, frames=60, vision_timeout=0.5)
    assert records[0].watchdog is None and moving(tx.frames[0][1])
    assert records[-1].watchdog == VISION_SILENT and all_stopped(tx.frames[-1][1])


def test_waiting_for_the_world_sends_stops_to_configured_robots():
    class Nothing:
        def poll(self, now):
            return None

        def last_update(self):
            return None

    rep, tx, records, _ = run(drive, source=Nothing(), frames=3, robot_ids=[4, 5])
    assert all(r.watchdog == NO_WORLD for r in records)
    assert all(all_stopped(c, ids=(4, 5)) for _, c in tx.frames)


def test_keyboard_interrupt_stops_every_robot():
    def ctl(world):
        ctl.calls += 1
        if ctl.calls == 4:
            raise KeyboardInterrupt
        return drive(world)

    ctl.calls = 0
    rep, tx, _, _ = run(ctl, frames=50)
    assert rep.reason == "interrupted" and rep.frames == 4
    assert moving(tx.frames[2][1])
    assert all(all_stopped(c) for _, c in tx.frames[3:]) and len(tx.frames) == 3 + 3


def test_interrupt_during_sleep_stops_every_robot():
    clk = FakeClock()

    def sleep(dt):
        clk.t += dt
        if clk.t > 0.1:
            raise KeyboardInterrupt

    tx = MockTransport()
    rep = run_loop(StaticSource(), drive, tx, team="blue", clock=clk, sleep=sleep, max_frames=100, robot_ids=OURS)
    assert rep.reason == "interrupted" and all_stopped(tx.frames[-1][1])


def test_sigterm_stops_every_robot_and_restores_the_handler():
    before = signal.getsignal(signal.SIGTERM)

    def ctl(world):
        ctl.calls += 1
        if ctl.calls == 3:
            os.kill(os.getpid(), signal.SIGTERM)
        return drive(world)

    ctl.calls = 0
    rep, tx, _, _ = run(ctl, frames=50)
    assert rep.reason == "terminated"
    assert all(all_stopped(c) for _, c in tx.frames[-3:])
    assert signal.getsignal(signal.SIGTERM) == before


def test_sigint_stops_every_robot():
    def ctl(world):
        ctl.calls += 1
        if ctl.calls == 3:
            signal.raise_signal(signal.SIGINT)
        return drive(world)

    ctl.calls = 0
    rep, tx, _, _ = run(ctl, frames=50)
    assert rep.reason == "interrupted" and all_stopped(tx.frames[-1][1])


def test_unexpected_source_error_still_stops_robots():
    class Broken(StaticSource):
        def poll(self, now):
            if now > 0.05:
                raise OSError("camera network down")
            return super().poll(now)

    tx = MockTransport()
    clk = FakeClock()
    with pytest.raises(OSError):
        run_loop(Broken(), drive, tx, team="blue", clock=clk, sleep=clk.sleep, max_frames=20, robot_ids=OURS)
    assert moving(tx.frames[0][1]) and all_stopped(tx.frames[-1][1])


def test_threaded_controller_that_hangs_cannot_hold_the_loop():
    release = threading.Event()

    def hang(world):
        hang.calls += 1
        if hang.calls == 2:
            release.wait(10)
        return drive(world)

    hang.calls = 0
    records = []

    def on_frame(rec):
        records.append(rec)
        if rec.frame == 5:
            release.set()
        if rec.frame >= 5:
            time.sleep(0.002)  # the fake clock runs the loop faster than real time: let the worker finish

    clk = FakeClock()
    tx = MockTransport()
    rep = run_loop(
        StaticSource(),
        hang,
        tx,
        team="blue",
        clock=clk,
        sleep=clk.sleep,
        max_frames=40,
        threaded=True,
        on_frame=on_frame,
        robot_ids=OURS,
    )
    release.set()
    assert records[0].watchdog is None
    assert all(r.watchdog == OVERRUN for r in records[1:6])
    assert all(all_stopped(c) for _, c in tx.frames[1:6])
    assert any(r.watchdog is None for r in records[6:])  # back to normal once it returned
    assert rep.watchdog[OVERRUN] >= 5


def test_halt_and_stop_from_the_referee():
    class Ref:
        def __init__(self):
            self.n = 0

        def poll(self):
            self.n += 1
            return RefereeState("HALT") if self.n <= 3 else RefereeState("STOP") if self.n <= 6 else None

    def fast(world):
        return {RobotId("blue", 0): RobotAction(vx=3.0, kick_speed=5.0)}

    rep, tx, records, _ = run(fast, frames=8, referee=Ref())
    assert all(all_stopped(c) for _, c in tx.frames[:3])
    for _, cmds in tx.frames[3:8]:  # STOP stays in force while no new packet arrives
        c0 = cmds[0]
        assert math.hypot(c0.forward, c0.left) <= 1.4 + 1e-9 and c0.kick_speed == 0.0 and c0.forward > 0


def test_clamping_is_reported():
    rep, tx, _, _ = run(
        lambda w: {RobotId("blue", 0): RobotAction(vx=math.nan, w=99.0)},
        frames=4,
        limits=CommandLimits(max_angular=10.0),
    )
    c0 = tx.frames[0][1][0]
    assert (c0.forward, c0.angular) == (0.0, 10.0)
    assert rep.clamp.nonfinite == 4 and rep.clamp.angular == 4 and "non-finite 4" in rep.summary()


def test_status_line_on_request():
    out = io.StringIO()

    class Ctl:
        def __call__(self, world):
            return drive(world)

        def status(self):
            return "tree 120 nodes"

    rep, _, _, _ = run(Ctl(), frames=90, status=True, status_stream=out, status_every=0.5)
    text = out.getvalue()
    assert "60.0 Hz" in text and "planning" in text and "tree 120 nodes" in text and "running" in text
    out2 = io.StringIO()
    run(drive, frames=90, status_stream=out2)  # StringIO is not a tty: silent by default
    assert out2.getvalue() == ""


class KinematicWorld:
    """A tiny stand-in for the PhysicsWorld protocol: robots move with their commanded velocity."""

    def __init__(self) -> None:
        self.t = 0.0
        self.robots = {RobotId("blue", i): [0.0, float(i), 0.0] for i in OURS}
        self.steps: list[dict] = []

    def step(self, actions, dt):
        self.steps.append(dict(actions))
        for rid, (x, y, th) in self.robots.items():
            a = actions.get(rid, RobotAction())
            assert a.frame == "robot"
            self.robots[rid] = [
                x + dt * (a.vx * math.cos(th) - a.vy * math.sin(th)),
                y + dt * (a.vx * math.sin(th) + a.vy * math.cos(th)),
                th + dt * a.w,
            ]
        self.t += dt
        return []

    def state(self):
        return WorldState(
            t=self.t, ball=BallState(3.0, 3.0), robots={rid: RobotState(*v) for rid, v in self.robots.items()}
        )


def test_sim_world_source_executes_the_sent_commands():
    world = KinematicWorld()

    def ctl(w):
        ctl.calls += 1
        if ctl.calls > 30:
            raise RuntimeError("stop here")
        return {RobotId("blue", 0): RobotAction(vx=1.0, frame="field")}

    ctl.calls = 0
    src = SimWorldSource(world)
    rep, tx, _, _ = run(ctl, source=src, frames=40)
    assert world.t == pytest.approx(39 / 60)
    # 30 frames at 1 m/s, then stopped by the watchdog (frame 31 on)
    assert world.robots[RobotId("blue", 0)][0] == pytest.approx(30 / 60)
    assert world.steps[31][RobotId("blue", 0)].vx == 0.0
    assert world.robots[RobotId("blue", 1)][0] == 0.0


def test_dry_run_to_jsonl(tmp_path):
    path = tmp_path / "dry.jsonl"
    tx = JsonlTransport(str(path), clock=lambda: 0.0)
    clk = FakeClock()
    run_loop(StaticSource(), drive, tx, team="blue", clock=clk, sleep=clk.sleep, max_frames=5, robot_ids=OURS)
    tx.close()
    frames = read_jsonl(str(path))
    assert len(frames) == 5 + 3
    assert frames[0][1][0].forward == 1.0 and all(all_stopped(c) for _, c in frames[-3:])


class SlowSimulator:
    """A simulator stepping 1/60 s of its clock every ``wall_step`` s of ours (grSim on a loaded machine:
    25-50 steps a second), publishing a detection packet per step; silent after ``silent_after`` s."""

    def __init__(self, clk: FakeClock, wall_step: float = 1 / 30, silent_after: float = math.inf) -> None:
        self.clk = clk
        self.src = VisionSource(VisionTracker("blue"))
        self.wall_step, self.silent_after = wall_step, silent_after
        self.next_wall, self.steps = 0.0, 0
        self.seen: list[float] = []  # capture times of the worlds the controller was given

    def _publish(self, now: float) -> None:
        while self.next_wall <= now and self.next_wall <= self.silent_after:
            cap = 100.0 + self.steps / 60
            pkt = encode_detection(cap, robots=[(RobotId("blue", 0), -1.0 + 0.01 * self.steps, 0.0, 0.0)],
                                   balls=[(1.0, 0.0)])  # a ball never seen would hold the robots
            self.src.feed([pkt], self.next_wall)
            self.steps += 1
            self.next_wall += self.wall_step

    def poll(self, now: float) -> WorldState | None:
        self._publish(now)
        return self.src.poll(now)

    def last_update(self) -> float | None:
        return self.src.last_update()

    def capture_time(self, now: float) -> float | None:
        self._publish(now)
        return self.src.tracker.last_capture

    def wait(self, timeout: float) -> None:
        self.clk.sleep(timeout)


def test_frames_follow_a_slow_simulators_clock():
    """With ``pace`` the loop runs one frame per simulator step: a grSim at half speed used to get two
    commands per step while the planner assumed 1/60 s per frame (its robots ran ahead of grSim's)."""
    clk = FakeClock()
    sim = SlowSimulator(clk)

    def controller(world: WorldState) -> dict[RobotId, RobotAction]:
        sim.seen.append(world.t)
        return {RobotId("blue", 0): RobotAction(vx=0.5)}

    tx = MockTransport()
    rep = run_loop(sim, controller, tx, clock=clk, sleep=clk.sleep, duration=2.0, robot_ids=[0], pace=sim)
    assert rep.stop_frames == 0
    assert 59 <= rep.frames <= 61  # 30 steps a second for 2 s, not 120 frames of the wall clock
    steps = [round(t * 60) for t in sim.seen]
    assert steps == list(range(steps[0], steps[0] + len(steps)))  # each step once, none skipped
    # the same simulator without pace: two frames per step, every other one on a world already planned for
    clk2 = FakeClock()
    sim2 = SlowSimulator(clk2)
    run_loop(sim2, lambda w: sim2.seen.append(w.t) or {}, MockTransport(), clock=clk2, sleep=clk2.sleep,
             duration=2.0, robot_ids=[0])
    assert len(sim2.seen) >= 118 and len(set(sim2.seen)) <= 61


def test_paced_loop_still_stops_robots_when_the_simulator_goes_silent():
    clk = FakeClock()
    sim = SlowSimulator(clk, silent_after=1.0)
    records = []
    run_loop(sim, lambda w: {RobotId("blue", 0): RobotAction(vx=0.5)}, MockTransport(), clock=clk, sleep=clk.sleep,
             duration=1.5, robot_ids=[0], pace=sim, on_frame=records.append)
    last_packet = sim.last_update()
    assert last_packet is not None and 0.95 <= last_packet <= 1.0
    stops = [r for r in records if r.watchdog == VISION_SILENT]
    assert stops and 0.07 <= stops[0].t - last_packet <= 0.1  # stopped within 100 ms of the silence
    assert all(r.watchdog == VISION_SILENT for r in records if r.t > stops[0].t)
    assert all(r.watchdog is None for r in records if r.t < stops[0].t)
    assert all(all(c.is_stop for c in r.commands) for r in stops)


def test_a_paced_loop_measures_lateness_on_the_simulators_clock():
    """grSim on a loaded machine takes 68 ms a step: the paced loop waits for each step (up to 70 ms), so on
    the wall clock every frame started more than four periods after the previous one and was stopped as
    `loop-late` (grSim's robots then hardly moved). On the simulator's clock each frame is one step late."""
    clk = FakeClock()
    sim = SlowSimulator(clk, wall_step=0.068)
    tx = MockTransport()
    rep = run_loop(sim, lambda w: {RobotId("blue", 0): RobotAction(vx=0.5)}, tx, clock=clk, sleep=clk.sleep,
                   duration=2.0, robot_ids=[0], pace=sim)
    assert rep.longest_gap > 4 / 60  # late on the wall clock
    assert rep.late_stops == 0 and rep.stop_frames == 0


def test_a_paced_loop_held_up_while_the_simulator_runs_still_stops_the_robots():
    clk = FakeClock()
    sim = SlowSimulator(clk)
    records = []

    def slow_once(world):
        if len(records) == 20:
            clk.t += 0.2  # our thread held up 200 ms while the simulator stepped on (6 steps, 0.1 s of its clock)
        return {RobotId("blue", 0): RobotAction(vx=0.5)}

    rep = run_loop(sim, slow_once, MockTransport(), clock=clk, sleep=clk.sleep, duration=2.0, robot_ids=[0],
                   pace=sim, on_frame=records.append, budget=1.0, install_signal_handlers=False)
    late = [r for r in records if r.watchdog == LATE]
    assert len(late) == 1 and all(c.is_stop for c in late[0].commands) and rep.late_stops == 1
