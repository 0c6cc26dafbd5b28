"""The ball: two-phase rolling, break-beam possession, dribbler hold and loss, straight kicks and chips."""

from __future__ import annotations

import math

import pytest

from runtime.world import BallSpec, BallState, Field, RobotAction, RobotId, RobotSpec, SimWorld

DT = 1 / 60
B0 = RobotId("blue", 0)
Y0 = RobotId("yellow", 0)
FIELD = Field.division("B")
TOUCH = RobotSpec().center_to_dribbler + BallSpec().radius  # ball centre distance when touching the face


def ball_in_front(theta: float = 0.0, gap: float = 0.0, **kw: object) -> SimWorld:
    d = TOUCH + gap
    return SimWorld(FIELD, {B0: (0.0, 0.0, theta)}, BallState(d * math.cos(theta), d * math.sin(theta)),
                    **kw)  # type: ignore[arg-type]


def test_rolling_ball_slides_then_rolls_then_stops() -> None:
    spec = BallSpec()
    v0 = 2.0
    w = SimWorld(FIELD, {B0: (0.0, -2.5, 0.0)}, BallState(-3.0, 0.0, v0, 0.0))
    speeds = [v0]
    for _ in range(600):
        w.step({}, DT)
        b = w.ball_state()
        speeds.append(math.hypot(b.vx, b.vy))
        assert abs(b.y) < 1e-12 and b.z == 0.0
    decels = [(a - b) / DT for a, b in zip(speeds, speeds[1:], strict=False) if b > 0.0]
    sliding = [d for d, s in zip(decels, speeds, strict=False) if s > 0.7 * v0 + 0.06]
    rolling = [d for d, s in zip(decels, speeds, strict=False) if 0.05 < s < 0.7 * v0 - 0.06]
    assert sliding and all(d == pytest.approx(spec.sliding_decel, rel=1e-6) for d in sliding)
    assert rolling and all(d == pytest.approx(spec.rolling_decel, rel=1e-6) for d in rolling)
    assert speeds[-1] == 0.0  # comes to rest exactly
    # distance: sliding from v0 to 0.7 v0, then rolling to rest
    v1 = spec.switch_ratio * v0
    expected = (v0**2 - v1**2) / (2 * spec.sliding_decel) + v1**2 / (2 * spec.rolling_decel)
    assert w.ball_state().x + 3.0 == pytest.approx(expected, abs=0.05)


def test_has_ball_is_a_break_beam_in_front_of_the_flat_face() -> None:
    assert ball_in_front().state().robots[B0].has_ball
    assert ball_in_front(theta=1.0).has_ball(B0)
    assert ball_in_front(gap=0.008).has_ball(B0)
    assert not ball_in_front(gap=0.03).has_ball(B0)
    behind = SimWorld(FIELD, {B0: (0.0, 0.0, math.pi)}, BallState(TOUCH, 0.0))
    assert not behind.has_ball(B0)
    beside = SimWorld(FIELD, {B0: (0.0, 0.0, 0.0)}, BallState(0.06, 0.09))
    assert not beside.has_ball(B0)
    # possession needs no dribbler: the robot has the ball whenever it is at the face
    w = SimWorld(FIELD, {B0: (0.0, 0.0, 0.0)}, BallState(0.4, 0.0))
    seen = False
    for _ in range(40):
        w.step({B0: RobotAction(vx=1.0)}, DT)
        seen = seen or w.state().robots[B0].has_ball
    assert seen


def capture(w: SimWorld) -> None:
    for _ in range(90):
        w.step({B0: RobotAction(vx=0.5, dribbler=True)}, DT)
    assert w.holds_ball(B0) and w.has_ball(B0)


def test_dribbler_captures_and_keeps_the_ball_through_gentle_turns() -> None:
    w = SimWorld(FIELD, {B0: (-1.0, 0.0, 0.0)}, BallState(-0.6, 0.0))
    capture(w)
    for act, frames in [
        (RobotAction(vx=0.5, w=1.5, dribbler=True), 120),  # a curve
        (RobotAction(vx=0.0, w=-3.0, dribbler=True), 60),  # turning on the spot
        (RobotAction(vx=-1.0, dribbler=True), 60),  # pulling the ball backwards
        (RobotAction(vx=0.0, vy=1.0, dribbler=True), 60),  # strafing sideways
        (RobotAction(vx=0.0, dribbler=True), 30),  # braking
    ]:
        for _ in range(frames):
            w.step({B0: act}, DT)
            assert w.state().robots[B0].has_ball, f"lost the ball during {act}"


def test_dribbler_loses_the_ball_on_a_hard_turn() -> None:
    w = SimWorld(FIELD, {B0: (-1.0, 0.0, 0.0)}, BallState(-0.6, 0.0))
    capture(w)
    for _ in range(60):
        w.step({B0: RobotAction(w=20.0, dribbler=True)}, DT)
    r, b = w.robot_state(B0), w.ball_state()
    assert not r.has_ball and not w.holds_ball(B0)
    assert math.hypot(b.x - r.x, b.y - r.y) > 0.2  # it flew off


def test_without_dribbler_a_turn_pushes_the_ball_away() -> None:
    w = ball_in_front()
    for _ in range(40):
        w.step({B0: RobotAction(w=4.0)}, DT)
    assert not w.has_ball(B0)


@pytest.mark.parametrize("speed", [1.0, 2.5, 4.0, 5.5, 6.5])
@pytest.mark.parametrize("theta", [0.0, 2.0])
def test_kick_speed_is_within_10_percent_along_the_heading(speed: float, theta: float) -> None:
    w = ball_in_front(theta=theta)
    w.step({B0: RobotAction(kick_speed=speed)}, DT)
    b = w.ball_state()
    assert math.hypot(b.vx, b.vy) == pytest.approx(speed, rel=0.10)
    assert math.atan2(b.vy, b.vx) == pytest.approx(theta, abs=0.02)
    assert not w.kicker_ready(B0)


def test_kick_is_clamped_needs_the_ball_and_recharges() -> None:
    w = ball_in_front()
    w.step({B0: RobotAction(kick_speed=20.0)}, DT)
    b = w.ball_state()
    assert math.hypot(b.vx, b.vy) == pytest.approx(RobotSpec().max_kick_speed, rel=0.02)
    # no ball in front: nothing happens
    w = SimWorld(FIELD, {B0: (0.0, 0.0, 0.0)}, BallState(1.0, 0.0))
    w.step({B0: RobotAction(kick_speed=5.0)}, DT)
    assert w.ball_state().vx == 0.0 and w.kicker_ready(B0)
    # a kicker that just fired waits for the recharge time
    w = ball_in_front()
    w.step({B0: RobotAction(kick_speed=0.3)}, DT)
    w.set_ball(BallState(TOUCH, 0.0))
    w.step({B0: RobotAction(kick_speed=5.0)}, DT)
    assert w.ball_state().vx < 1.0
    for _ in range(10):
        w.step({}, DT)
    w.set_ball(BallState(TOUCH, 0.0))
    w.step({B0: RobotAction(kick_speed=5.0)}, DT)
    assert w.ball_state().vx > 4.5


def test_kicking_a_dribbled_ball_while_driving() -> None:
    w = SimWorld(FIELD, {B0: (-1.0, 0.0, 0.0)}, BallState(-0.6, 0.0))
    capture(w)
    w.step({B0: RobotAction(vx=0.5, kick_speed=4.0, dribbler=True)}, DT)
    b = w.ball_state()
    assert math.hypot(b.vx, b.vy) == pytest.approx(4.0, rel=0.10)
    assert not w.holds_ball(B0)
    for _ in range(20):
        w.step({B0: RobotAction(vx=0.5, dribbler=True)}, DT)
    assert not w.has_ball(B0)  # the kicked ball is gone, the dribbler does not catch it again


def test_chip_flies_over_a_robot_and_lands() -> None:
    w = SimWorld(FIELD, {B0: (0.0, 0.0, 0.0), Y0: (0.6, 0.0, math.pi)}, BallState(TOUCH, 0.0))
    w.step({B0: RobotAction(kick_speed=4.0, chip=True)}, DT)
    heights, touched = [], set()
    landed_at = None
    for _ in range(90):
        for c in w.step({}, DT):
            touched.add((c.a, c.b))
        b = w.ball_state()
        heights.append(b.z)
        if landed_at is None and heights[-1] == 0.0 and max(heights) > 0:
            landed_at = b.x
    angle = RobotSpec().chip_angle
    g = BallSpec().gravity
    assert max(heights) == pytest.approx((4.0 * math.sin(angle)) ** 2 / (2 * g), rel=0.05)
    assert ("ball", "yellow0") not in touched  # it flew over the robot in its path
    carry = 4.0**2 * math.sin(2 * angle) / g
    assert landed_at is not None and landed_at > 0.6 + 0.09
    b = w.ball_state()
    assert b.z == 0.0 and b.x > carry  # bounced, rolled on, and is on the ground again


def test_airborne_ball_is_not_possessed() -> None:
    w = SimWorld(FIELD, {B0: (0.0, 0.0, 0.0)}, BallState(TOUCH, 0.0, 0.0, 0.0, 0.1))
    assert not w.has_ball(B0)
