"""Latency in the loop (issue 16): against a loopback simulator whose robots act 70 ms late, predicting the world
forward by the delay keeps the robot on its planned path (position error over time), and `tactic run --spec`
uses it."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from runtime.calibrate.latency import LatencyCompensator
from runtime.radio.loop import SimWorldSource, run_loop
from runtime.world import BallState, Field, RobotAction, RobotId, RobotSpec, RobotState, WorldState
from runtime.world.delay import make_world
from runtime.world.spec import WorldSpec

B0 = RobotId("blue", 0)
SPEC = WorldSpec(robot=RobotSpec(command_delay=0.07))


def _plan(t: float) -> tuple[float, float, float, float]:
    """The plan: a 1 m circle at 1.5 m/s (position and velocity at time t)."""
    w = 1.5
    return math.cos(w * t), math.sin(w * t), -w * math.sin(w * t), w * math.cos(w * t)


class _Follower:
    """Follows the plan: feed-forward velocity plus a position correction, planned for the state it is given."""

    def __init__(self) -> None:
        self.k = 0

    def __call__(self, ws: WorldState) -> dict[RobotId, RobotAction]:
        r = ws.robots[B0]
        x, y, vx, vy = _plan(ws.t)
        return {B0: RobotAction(vx + 6.0 * (x - r.x), vy + 6.0 * (y - r.y), 0.0, frame="field")}


def _run(compensate: bool) -> np.ndarray:
    world = make_world(Field(), {B0: (1.0, 0.0, 0.0, 0.0, 1.5, 0.0)}, BallState(3.0, 2.0), robot_spec=SPEC.robot)
    source = SimWorldSource(world)
    ctl = LatencyCompensator(_Follower(), SPEC, Field()) if compensate else _Follower()
    errors: list[float] = []
    clock = [0.0]

    def on_frame(rec: object) -> None:
        ws = world.state()
        x, y, _, _ = _plan(ws.t)
        errors.append(math.hypot(ws.robots[B0].x - x, ws.robots[B0].y - y))

    def sleep(d: float) -> None:
        clock[0] += max(0.0, d)

    run_loop(source, ctl, _NullT(), max_frames=360, clock=lambda: clock[0], sleep=sleep,
             install_signal_handlers=False, status=False, on_frame=on_frame)  # type: ignore[arg-type]
    return np.array(errors[60:])  # after the first second


class _NullT:
    name = "null"

    def __init__(self) -> None:
        from runtime.radio.transport import TransportStats

        self.stats = TransportStats()

    def send(self, commands: object, team: str) -> None:
        pass

    def poll_feedback(self) -> object:
        from runtime.radio.transport import Feedback

        return Feedback()

    def close(self) -> None:
        pass


def test_prediction_keeps_a_delayed_robot_on_its_plan() -> None:
    with_pred, without = _run(True), _run(False)
    rms_with, rms_without = float(np.sqrt(np.mean(with_pred**2))), float(np.sqrt(np.mean(without**2)))
    assert rms_with < 0.5 * rms_without, (rms_with, rms_without)
    assert rms_with < 0.03


def test_prediction_steps_through_the_actions_in_flight() -> None:
    comp = LatencyCompensator(lambda ws: {B0: RobotAction(1.0)}, SPEC, Field())
    assert comp.frames == 4
    ws = WorldState(0.0, BallState(2.0, 2.0), {B0: RobotState(0.0, 0.0, 0.0)})
    assert comp.predict(ws) is ws  # nothing sent yet
    for _ in range(4):
        comp(ws)
    p = comp.predict(ws)
    assert p.t == 4 / 60
    assert p.robots[B0].x > 0.0 and p.robots[B0].vx > 0.2  # it accelerated for 4 frames
    comp.commit(False)  # the last frame went out as stops
    assert comp._sent[-1][B0] == RobotAction()


def test_run_with_a_spec_predicts(tmp_path: Path, capsys: object) -> None:
    from tactic_dsl.cli import main

    spec = tmp_path / "field.spec"
    spec.write_text("[robot]\ncommand_delay = 0.07\n[ball]\nsliding_decel = 12\n")
    scene = str(Path(__file__).resolve().parents[1] / "tactics" / "test_attacker.scene")
    code = main(["run", scene, "--scene", "attacker_alone", "--sim", "--lockstep", "--spec", str(spec),
                 "--goal", "ball_in(opponent_goal)", "--seconds", "6"])
    assert code == 0
    bad = tmp_path / "bad.spec"
    bad.write_text("[robot]\ncommand_delay = soon\n")
    assert main(["run", scene, "--scene", "attacker_alone", "--sim", "--spec", str(bad)]) == 1

