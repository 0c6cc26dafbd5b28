"""The collision list L returned by step, and no tunnelling of an 8 m/s ball through walls, goals or robots."""

from __future__ import annotations

import math
from collections.abc import Callable

import pytest

from runtime.world import BallState, Contact, Field, RobotAction, RobotId, SimWorld

DT = 1 / 60
B0 = RobotId("blue", 0)
Y0 = RobotId("yellow", 0)
FIELD = Field.division("B")
HL, GW, GD = FIELD.half_length, FIELD.goal_width / 2, FIELD.goal_depth


def run(w: SimWorld, frames: int, actions: dict[RobotId, RobotAction] | None = None) -> list[list[Contact]]:
    return [w.step(actions or {}, DT) for _ in range(frames)]


def pairs(history: list[list[Contact]]) -> set[tuple[str, str]]:
    return {(c.a, c.b) for step in history for c in step}


def test_ball_hitting_a_robot_is_reported_with_impulse_and_speed() -> None:
    w = SimWorld(FIELD, {B0: (0.0, 0.0, 0.0), Y0: (0.0, 2.0, 0.0)}, BallState(-1.0, 0.0, 3.0, 0.0))
    hist, before, after = [], [], []
    for _ in range(40):
        before.append(w.ball_state().vx)
        hist.append(w.step({}, DT))
        after.append(w.ball_state().vx)
    k = next(i for i, step in enumerate(hist) if step)
    (first,) = hist[k]
    assert (first.a, first.b) == ("ball", "blue0")
    assert first.impulse > 0.0
    assert first.relative_speed == pytest.approx(before[k], rel=1e-9)  # speed of approach, before the bounce
    ball_mass = 0.046  # the impulse is about the ball's change of momentum
    assert first.impulse == pytest.approx(ball_mass * (before[k] - after[k]), rel=0.05)
    assert pairs(hist) == {("ball", "blue0")}
    assert w.ball_state().vx < 0.0


def test_robot_wall_robot_robot_and_goal_contacts() -> None:
    w = SimWorld(FIELD, {B0: (0.0, 3.0, 0.0), Y0: (1.0, 0.0, 0.0)}, BallState(3.9, 0.0, 3.0, 0.0))
    hist = run(w, 60, {B0: RobotAction(vy=2.0, frame="field"), Y0: RobotAction(vx=-2.0, frame="field")})
    got = pairs(hist)
    assert ("blue0", "wall") in got and ("ball", "goal") in got
    w = SimWorld(FIELD, {B0: (0.0, 0.0, 0.0), Y0: (0.4, 0.0, math.pi)}, BallState(-2.0, 2.0))
    hist = run(w, 30, {B0: RobotAction(vx=1.5), Y0: RobotAction(vx=1.5)})
    rr = [c for step in hist for c in step if (c.a, c.b) == ("blue0", "yellow0")]
    assert rr and max(c.relative_speed for c in rr) > 1.5  # a foul-speed collision (SSL: > 1.5 m/s)
    # L holds each touching pair once per step, in a canonical order
    for step in hist:
        keys = [(c.a, c.b) for c in step]
        assert len(keys) == len(set(keys))


def test_no_contacts_when_nothing_touches() -> None:
    w = SimWorld(FIELD, {B0: (0.0, 0.0, 0.0)}, BallState(1.0, 1.0, 1.0, 0.0))
    assert all(step == [] for step in run(w, 30, {B0: RobotAction(vx=1.0)}))
    assert w.last_contacts == []


# --- tunnelling ----------------------------------------------------------------------------------------------
# Each case shoots the ball at 8 m/s at an obstacle from PHASES start offsets spread over one frame of travel,
# so every alignment of the impact with the substeps is tried. ``never`` must hold on every frame, ``after``
# at the end (the ball bounced back). An impact may penetrate by one substep of travel (2 cm), not more.
PHASES = 24
SPEED = 8.0

Check = Callable[[BallState], bool]


def _inside_walls(b: BallState) -> bool:
    return abs(b.x) < FIELD.wall_x + 0.005 and abs(b.y) < FIELD.wall_y + 0.005


CASES: dict[str, tuple[tuple[float, float], tuple[float, float], Check, Check, int]] = {
    "side wall": ((0.0, 2.4), (0.0, 1.0), _inside_walls, lambda b: b.vy < 0, 20),
    "end wall": ((3.5, 2.5), (1.0, 0.0), _inside_walls, lambda b: b.vx < 0, 20),
    "corner": ((3.0, 2.0), (math.sqrt(0.5), math.sqrt(0.5)), _inside_walls, lambda b: b.vx < 0 and b.vy < 0, 30),
    # the damped net takes the rebound: the ball stopped by the back wall stays in the goal
    "goal back wall": ((HL - 0.5, 0.0), (1.0, 0.0), lambda b: b.x < HL + GD + 0.01, lambda b: b.vx <= 0 < b.x - HL, 20),
    "goal side wall, inside": ((HL + 0.09, -0.3), (0.0, 1.0), lambda b: b.y < GW + 0.01, lambda b: b.vy < 0, 8),
    "goal side wall, outside": ((HL + 0.1, GW + 0.3), (0.0, -1.0), lambda b: b.y > GW + 0.01,
                                lambda b: b.vy > 0, 8),
    "post": ((HL - 0.5, GW + 0.01), (1.0, 0.0),
             lambda b: not (HL - 0.0 < b.x < HL + 0.2 and GW + 0.002 < b.y < GW + 0.018), lambda b: b.vx < 0, 20),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_no_tunnelling_through_walls_and_goals_at_8_mps(case: str) -> None:
    (x, y), (ux, uy), never, after, frames = CASES[case]
    for i in range(PHASES):
        back = SPEED * DT * i / PHASES
        w = SimWorld(FIELD, {B0: (0.0, -2.0, 0.0)}, BallState(x - ux * back, y - uy * back, SPEED * ux, SPEED * uy))
        for f in range(frames):
            w.step({}, DT)
            b = w.ball_state()
            assert never(b), f"{case}: phase {i}/{PHASES}, frame {f}: {b}"
        assert after(w.ball_state()), f"{case}: phase {i}: the ball did not bounce back: {w.ball_state()}"


@pytest.mark.parametrize("theta", [0.0, math.pi / 2, math.pi, 2.0])
def test_no_tunnelling_through_robots_at_8_mps(theta: float) -> None:
    # a standing robot, and one driving at the ball at 3 m/s (11 m/s closing speed)
    for moving in (False, True):
        for i in range(PHASES):
            back = SPEED * DT * i / PHASES
            w = SimWorld(FIELD, {B0: (0.5, 0.0, theta)}, BallState(-0.3 - back, 0.0, SPEED, 0.0))
            act = {B0: RobotAction(vx=-3.0, frame="field")} if moving else {}
            for f in range(12):
                w.step(act, DT)
                b, r = w.ball_state(), w.robot_state(B0)
                assert math.hypot(b.x - r.x, b.y - r.y) > 0.06, f"phase {i}, frame {f}: ball inside the robot"
            b, r = w.ball_state(), w.robot_state(B0)
            assert b.x < r.x and b.vx < 0, f"phase {i}: the ball passed the robot: {b} {r}"
