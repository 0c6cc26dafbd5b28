"""Faults a match brings (issue 10), on injected clocks: vision silence, truncated referee packets, robots the
scene lacks, planning overruns, kicks that must be held, signals during the final stops."""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from fake_clock import FakeClock

from runtime.radio import MockTransport, RefereeReceiver, VisionSource, VisionTracker, run_loop
from runtime.radio.loop import VISION_SILENT, KickLatch
from runtime.radio.referee import encode_referee
from runtime.radio.vision import encode_detection
from runtime.world.types import BallState, RobotAction, RobotId, RobotState, WorldState

ROOT = Path(__file__).resolve().parent.parent
ATTACKER = str(ROOT / "examples" / "attacker.scene")


def forward(world):
    return {RobotId("blue", 0): RobotAction(vx=1.0, frame="robot")}


class Camera(VisionSource):
    """A VisionSource fed by a fake camera at 60 Hz until ``silent_after`` (loop clock)."""

    def __init__(self, silent_after: float = math.inf, robots=None) -> None:
        super().__init__(VisionTracker("blue"))
        self.silent_after = silent_after
        self.robots = robots or [(RobotId("blue", 0), 0.0, 0.0, 0.0)]
        self.sent: list[float] = []

    def poll(self, now):
        if now <= self.silent_after:
            self.feed([encode_detection(500.0 + now, robots=self.robots, balls=[(1.0, 0.0)])], now)
            self.sent.append(now)
        return self.tracker.world_state()


def test_vision_silence_stops_every_robot_within_100_ms():
    """The issue measured 507-528 ms and 30-32 commands computed from a stale world."""
    clk = FakeClock()
    tx = MockTransport()
    records = []
    cam = Camera(silent_after=0.5)
    run_loop(cam, forward, tx, clock=clk, sleep=clk.sleep, max_frames=60, robot_ids=[0], on_frame=records.append)
    last_packet = cam.sent[-1]
    after = [r for r in records if r.t > last_packet]
    first_stop = next(r for r in after if r.watchdog == VISION_SILENT)
    assert first_stop.t - last_packet <= 0.1
    moving_late = [r for r in after if any(not c.is_stop for c in r.commands)]
    assert all(r.t - last_packet <= 0.08 + 1e-9 for r in moving_late)  # nothing from a world older than 80 ms
    assert all(r.watchdog == VISION_SILENT for r in after if r.t >= first_stop.t)


def test_truncated_referee_packet_never_lifts_a_halt():
    """An 8-byte prefix of FORCE_START holds command, counter, stage and timestamp; it was accepted."""
    rx = RefereeReceiver(sock=None)
    rx.feed(encode_referee("HALT", command_counter=4))
    force = encode_referee("FORCE_START", command_counter=5)
    for n in range(1, len(force)):
        assert rx.feed(force[:n]) is None
    assert rx.state.command == "HALT" and rx.malformed == len(force) - 1
    assert rx.feed(encode_referee("FORCE_START", command_counter=3)) is None  # older counter
    assert rx.out_of_order == 1 and rx.state.command == "HALT"
    assert rx.feed(force).command == "FORCE_START"


def test_referee_keeps_to_one_game_controller():
    rx = RefereeReceiver(sock=None)
    rx.feed(encode_referee("HALT", command_counter=1, source="gc-a"))
    assert rx.feed(encode_referee("FORCE_START", command_counter=9, source="gc-b")) is None
    assert rx.other_source == 1 and rx.state.command == "HALT"


def test_truncated_referee_under_halt_in_the_loop():
    """Every frame stays stopped while truncated FORCE_STARTs arrive under HALT."""
    rx = RefereeReceiver(sock=None)
    rx.feed(encode_referee("HALT", command_counter=1))
    force = encode_referee("FORCE_START", command_counter=2)

    class Ref:
        def poll(self):
            rx.feed(force[:8])
            return rx.state

    clk = FakeClock()
    tx = MockTransport()
    run_loop(Camera(), forward, tx, referee=Ref(), clock=clk, sleep=clk.sleep, max_frames=40, robot_ids=[0])
    assert all(c.is_stop for _, cmds in tx.frames for c in cmds)


def test_extra_robot_ids_are_obstacles_and_never_commanded():
    """After one packet with ids 0..255 (and 4294967295) every frame carried 257 commands until exit, and
    the planner raised KeyError 'no robot blue2 in this world'. Now: commands for our scene robot only."""
    from runtime.planner import Budget
    from runtime.planner.cli import load_scene
    from runtime.planner.closed_loop import LivePlanner, scene_problem_factory
    from runtime.planner.planners import BGTPlanner
    from runtime.scene import build_scene
    from runtime.world.field import Field

    scene, lib = load_scene(ATTACKER, None)
    start = build_scene(scene, lib)
    planner = LivePlanner(scene_problem_factory(scene, lib, scene.goal, "goal"), BGTPlanner(),
                          Budget(iterations=30), seed=7, field=Field.division("B"), threaded=False,
                          scene_ids=start.world.robot_ids)
    crowd = [(RobotId("blue", i), -4.0 + (i % 16) * 0.5, -2.5 + (i // 16) * 0.3, 0.0) for i in range(2, 256)]
    crowd.append((RobotId("blue", 4294967295), -3.0, 2.8, 0.0))
    base = [(RobotId("blue", 0), -0.5, -0.5, 0.0), (RobotId("blue", 1), 2.5, -1.5, 1.57),
            (RobotId("yellow", 0), 4.3, 0.0, math.pi), (RobotId("yellow", 1), 2.5, 2.0, 0.0)]

    class Crowd(Camera):
        def poll(self, now):
            self.robots = base + (crowd if 0.1 <= now < 0.3 else [])
            return super().poll(now)

    clk = FakeClock()
    tx = MockTransport()
    rep = run_loop(Crowd(), planner, tx, clock=clk, sleep=clk.sleep, max_frames=60, robot_ids=[0],
                   budget=math.inf, vision_timeout=0.5)
    assert rep.controller_errors == 0 and rep.stop_frames == 0
    assert all([c.id for c in cmds] == [0] for _, cmds in tx.frames)
    assert any(not c.is_stop for _, cmds in tx.frames for c in cmds)
    assert planner.rebuilds >= 2  # the crowd came (capped to the nearest obstacles) and left after the timeout
    assert len(planner._live.key[1]) == 4


def test_commit_and_discard_decide_the_tactic_state():
    """Late or replaced actions (stops, referee) never advance the tactic state the next search starts from."""
    from runtime.planner import Budget
    from runtime.planner.cli import load_scene
    from runtime.planner.closed_loop import LivePlanner, scene_problem_factory
    from runtime.planner.planners import BGTPlanner
    from runtime.scene import build_scene
    from runtime.world.field import Field

    scene, lib = load_scene(ATTACKER, None)
    start = build_scene(scene, lib)
    planner = LivePlanner(scene_problem_factory(scene, lib, scene.goal, "goal"), BGTPlanner(),
                          Budget(iterations=20), seed=7, field=Field.division("B"), threaded=False,
                          scene_ids=start.world.robot_ids)
    ws = start.world.state()
    planner(ws)
    before = planner._ctrl
    planner.commit(False)
    assert planner._ctrl is before and planner.discarded == 1 and planner._last_commit == (None, None)
    planner(ws)
    pending = planner._pending
    planner.commit(True)
    assert planner._ctrl is pending[3] and planner.committed == 1


def test_overrun_never_sends_zero_commands_mid_motion():
    """The issue saw `fwd 0.232` between two `0,0,0` frames: 130-302 of 680-770 frames were stops under load.
    Here every search cycle takes three frames; the loop follows the plans (then the tactics) meanwhile.
    The loop's own overrun watchdog is off (``budget=inf``): on a machine loaded by other processes the OS
    may hold this process for longer than any budget, and what is tested is what the planner hands the loop."""
    from runtime.planner import Budget, Problem
    from runtime.planner.cli import load_scene
    from runtime.planner.closed_loop import LivePlanner, scene_problem_factory
    from runtime.planner.planners import BGTPlanner
    from runtime.radio.cli import _SceneSimSource
    from runtime.scene import build_scene
    from runtime.world.field import Field

    class SlowBGT(BGTPlanner):
        def solve(self, *a, **kw):
            time.sleep(0.05)
            return super().solve(*a, **kw)

    scene, lib = load_scene(ATTACKER, None)
    start = build_scene(scene, lib)
    planner = LivePlanner(scene_problem_factory(scene, lib, scene.goal, "goal"), SlowBGT(),
                          Budget(iterations=50), seed=7, field=Field.division("B"), threaded=True,
                          scene_ids=start.world.robot_ids)
    exec_problem = Problem.from_scene(build_scene(scene, lib), scene.goal, "goal")
    src = _SceneSimSource(exec_problem, "blue", "blue", 7)
    tx = MockTransport()
    frames = 90  # at least; on a loaded machine the loop runs on until the planner's plans are followed
    try:
        rep = run_loop(src, planner, tx, max_frames=600, robot_ids=[0], budget=math.inf,
                       until=lambda ws: len(tx.frames) >= frames and planner.followed > 0)
    finally:
        planner.close()
    frames = len(tx.frames) - rep.final_stops_sent  # the frames the loop commanded
    assert rep.stop_frames == 0
    speeds = [abs(c.forward) + abs(c.left) + abs(c.angular) for _, cmds in tx.frames[:-3] for c in cmds]
    first = next(i for i, v in enumerate(speeds) if v > 0)  # moving once the planner's world is built
    assert all(v > 0 for v in speeds[first:])
    assert planner.cycles < frames and planner.followed > 0
    assert planner.followed + planner.reactive_frames + planner.idle_frames == frames


def test_dropped_trees_are_freed_in_bounded_chunks():
    """Dropping a 40,000-node tree held the GIL for 131 ms; the planner frees it a chunk at a time."""
    from runtime.planner.closed_loop import LivePlanner

    released: list[object] = []

    class Big:
        def __init__(self) -> None:
            self.ws = [object() for _ in range(40000)]
            self.snap = [bytes(8) for _ in range(40000)]
            self.recent = {j: (object(), object()) for j in range(1024)}  # the window of recent nodes' records
            self.small = [1, 2]

        def release(self) -> None:  # breaks the tree's reference cycles
            released.append(self)

    class Search:
        def release(self, tree: object) -> None:  # drops its per-tree data
            released.append(("search", tree))

    lp = LivePlanner.__new__(LivePlanner)
    lp.free_chunk, lp.freed_chunks, lp.planner = 1000, 0, Search()
    tree = Big()
    lp._release(tree)  # type: ignore[arg-type]
    assert tree.ws == [] and tree.snap == [] and tree.recent == {} and tree.small == [1, 2]
    assert lp.freed_chunks == 80 + 11  # 40 + 40 list chunks of 1000, 11 dict chunks of <= 100 records
    assert released == [tree, ("search", tree)]


def test_kick_is_resent_until_the_ball_leaves():
    """A kick sent for one frame with the ball a little short of the kicker was lost (1 kick of 3)."""
    from runtime.radio.commands import RobotCommand

    latch = KickLatch(hold=0.3)

    def world(ball_x: float, vx: float = 0.0) -> WorldState:
        return WorldState(0.0, BallState(ball_x, 0.0, vx, 0.0), {RobotId("blue", 0): RobotState(0.0, 0.0, 0.0)})

    kick = RobotCommand(0, forward=0.2, kick_speed=5.0)
    drive = RobotCommand(0, forward=0.2)
    assert latch.apply([kick], world(0.115), "blue", 0.0)[0].kick_speed == 5.0
    assert latch.apply([drive], world(0.112), "blue", 1 / 60)[0].kick_speed == 5.0  # still short: re-sent
    assert latch.apply([drive], world(0.110), "blue", 2 / 60)[0].kick_speed == 5.0
    assert latch.apply([drive], world(0.3, 4.5), "blue", 3 / 60)[0].kick_speed == 0.0  # the ball left
    assert latch.released == {"ball-left": 1} and latch.resent == 2
    latch.apply([kick], world(0.115), "blue", 1.0)
    assert latch.apply([drive], world(0.115), "blue", 1.4)[0].kick_speed == 0.0  # bounded in time
    latch.apply([kick], world(0.115), "blue", 2.0)
    assert latch.apply([drive], world(0.115), "blue", 2.02, kicked={0})[0].kick_speed == 0.0  # feedback


def test_second_sigterm_does_not_abort_the_final_stops():
    class Flaky(MockTransport):
        def send(self, commands, team):
            super().send(commands, team)
            if len(self.frames) == 5 or len(self.frames) == 7:
                os.kill(os.getpid(), signal.SIGTERM)  # 5: ends the run; 7: during the final stops

    clk = FakeClock()
    tx = Flaky()
    before = signal.getsignal(signal.SIGTERM)
    rep = run_loop(Camera(), forward, tx, clock=clk, sleep=clk.sleep, max_frames=50, robot_ids=[0])
    assert rep.reason == "terminated" and rep.final_stops_sent == 3 and rep.signals_during_stop == 1
    assert all(c.is_stop for _, cmds in tx.frames[-3:] for c in cmds)
    assert signal.getsignal(signal.SIGTERM) == before


def test_failures_are_counted_and_shown():
    class BadRef:
        def poll(self):
            raise OSError("referee socket gone")

    class BadFeedback(MockTransport):
        def poll_feedback(self):
            raise OSError("feedback socket gone")

    clk = FakeClock()
    rep = run_loop(Camera(), forward, BadFeedback(), referee=BadRef(), clock=clk, sleep=clk.sleep,
                   max_frames=5, robot_ids=[0])
    assert rep.referee_failures == 5 and rep.feedback_failures == 5
    assert "5 referee failures" in rep.summary() and "5 feedback failures" in rep.summary()
    assert "vision 5 pkts" in rep.summary()


@pytest.mark.parametrize(("sig", "code", "word"), [(signal.SIGINT, 130, "interrupted (SIGINT)"),
                                                   (signal.SIGTERM, 143, "terminated (SIGTERM)")])
def test_signals_exit_130_and_143(sig, code, word):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen([sys.executable, "-m", "tactic_dsl", "run", ATTACKER, "--sim", "--seconds", "60",
                             "--status"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                            cwd=str(ROOT))
    assert proc.stderr is not None
    first = proc.stderr.readline()  # the first status line: the loop (and its handlers) is running
    assert "Hz" in first
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == code, err
    assert out.splitlines()[-1].endswith(f"{word}, robots stopped (exit {code})")
    assert "Traceback" not in err


def test_goal_net_keeps_the_ball(tmp_path):
    """The built-in world's ball bounced out of the goal and about 6 m back across the field."""
    from runtime.world.field import Field
    from runtime.world.physics import SimWorld

    for v in (2.0, 6.5):
        w = SimWorld(Field(), {RobotId("blue", 0): (0.0, -2.0, 0.0)}, BallState(3.5, 0.1, v, 0.0))
        xs = []
        for _ in range(240):
            w.step({}, 1 / 60)
            xs.append(w.state().ball.x)
        entered = next(i for i, x in enumerate(xs) if x > 4.5)
        assert all(x > 4.5 for x in xs[entered:]) and w.state().ball.vx == 0.0
