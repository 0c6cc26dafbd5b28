"""Robots: the velocity servo respects the spec limits, both action frames work, walls stop robots."""

from __future__ import annotations

import math

import pytest

from runtime.world import BallState, Field, RobotAction, RobotId, RobotSpec, RobotState, SimWorld

DT = 1 / 60
B0 = RobotId("blue", 0)
FIELD = Field.division("B")


def lone_robot(theta: float = 0.0, **kw: object) -> SimWorld:
    return SimWorld(FIELD, {B0: (0.0, 0.0, theta)}, BallState(-2.0, -2.0), **kw)  # type: ignore[arg-type]


@pytest.mark.parametrize("per_substep", [False, True])
def test_reaches_1_mps_no_faster_than_accel_limit_and_holds_it(per_substep: bool) -> None:
    w = lone_robot(servo_every_substep=per_substep)
    amax = w.robot_specs[B0].max_accel
    act = {B0: RobotAction(vx=1.0)}
    speeds = []
    for i in range(1, 121):
        w.step(act, DT)
        r = w.robot_state(B0)
        speed = math.hypot(r.vx, r.vy)
        speeds.append(speed)
        assert speed <= amax * i * DT + 1e-9, f"faster than the accel limit at t={i * DT:.3f}"
        assert abs(r.vy) < 1e-12 and abs(r.w) < 1e-12
    t_reach = next(i for i, s in enumerate(speeds, 1) if abs(s - 1.0) < 1e-9) * DT
    assert t_reach == pytest.approx(1.0 / amax, abs=2 * DT)
    assert all(abs(s - 1.0) < 1e-9 for s in speeds[30:]), "does not hold the commanded speed"
    assert w.robot_state(B0).x == pytest.approx(2.0 - 1.0 / (2 * amax), abs=0.02)


def test_brakes_no_harder_than_decel_limit() -> None:
    w = SimWorld(FIELD, {B0: (0.0, 0.0, 0.0, 2.0, 0.0, 0.0)}, BallState(-2.0, -2.0))
    dmax = w.robot_specs[B0].max_decel
    prev = 2.0
    for _ in range(40):
        w.step({}, DT)  # no action = stop
        v = w.robot_state(B0).vx
        assert prev - v <= dmax * DT + 1e-9
        prev = v
    assert abs(w.robot_state(B0).vx) < 1e-9


@pytest.mark.parametrize("per_substep", [False, True])
def test_a_robot_at_rest_accelerates_whatever_the_sign_of_its_rounding_residue(per_substep: bool) -> None:
    """A stopped robot's velocity is a rounding residue (vx = -6.5e-19 m/s after a stop in a planner tree):
    the servo chose the braking limit by its sign, so one command gave 4 m/s^2 in one world and 5 in another
    (a prediction error that grew into a missed shot in `tactic run --sim`). It accelerates at max_accel
    from any residue, and braking a real velocity still uses max_decel."""
    got = []
    for residue in (0.0, 6.5e-19, -6.5e-19, -1e-17):
        w = SimWorld(FIELD, {B0: (0.0, 0.0, 0.2, residue, -residue, 0.0)}, BallState(-2.0, -2.0),
                     servo_every_substep=per_substep)
        w.step({B0: RobotAction(vx=1.444, vy=-0.405, frame="field")}, DT)
        r = w.robot_state(B0)
        got.append(math.hypot(r.vx, r.vy))
    amax = w.robot_specs[B0].max_accel
    assert max(got) - min(got) < 1e-12 and got[0] == pytest.approx(amax * DT, rel=1e-6)
    w = SimWorld(FIELD, {B0: (0.0, 0.0, 0.0, 0.5, 0.0, 0.0)}, BallState(-2.0, -2.0))
    w.step({B0: RobotAction(vx=-1.0, frame="field")}, DT)
    assert 0.5 - w.robot_state(B0).vx == pytest.approx(w.robot_specs[B0].max_decel * DT, rel=1e-6)


def test_robot_frame_follows_heading_and_field_frame_does_not() -> None:
    th = 0.7
    w = lone_robot(theta=th)
    for _ in range(60):
        w.step({B0: RobotAction(vx=0.0, vy=1.0, frame="robot")}, DT)  # leftward in the robot frame
    r = w.robot_state(B0)
    assert math.atan2(r.vy, r.vx) == pytest.approx(th + math.pi / 2, abs=1e-9)
    w = lone_robot(theta=th)
    for _ in range(60):
        w.step({B0: RobotAction(vx=0.0, vy=1.0, frame="field")}, DT)
    r = w.robot_state(B0)
    assert math.atan2(r.vy, r.vx) == pytest.approx(math.pi / 2, abs=1e-9)


def test_robot_frame_command_rotates_with_the_robot() -> None:
    w = lone_robot()
    for _ in range(90):
        w.step({B0: RobotAction(vx=1.0, w=2.0)}, DT)  # drives a circle of radius ~0.5 m
    r = w.robot_state(B0)
    heading = math.atan2(r.vy, r.vx)
    assert math.cos(heading - r.theta) > 0.95
    assert math.hypot(r.x, r.y - 0.5) == pytest.approx(0.5, abs=0.08)


def test_speed_and_angular_limits() -> None:
    spec = RobotSpec()
    w = lone_robot()
    ws = []
    for i in range(1, 61):
        w.step({B0: RobotAction(vx=10.0, vy=10.0, w=100.0, frame="field")}, DT)
        r = w.robot_state(B0)
        assert math.hypot(r.vx, r.vy) <= spec.max_speed + 1e-9
        assert abs(r.w) <= min(spec.max_angular_speed, spec.max_angular_accel * i * DT) + 1e-9
        ws.append(r.w)
    assert ws[-1] == pytest.approx(spec.max_angular_speed)
    assert math.hypot(r.vx, r.vy) == pytest.approx(spec.max_speed)


# Impacts penetrate at most one substep of travel (3 m/s / 240 Hz = 1.25 cm) before the contact pushes back.
PEN = 0.015


@pytest.mark.parametrize(
    ("start", "vel"),
    [((0.0, 2.5), (0.0, 3.0)), ((0.0, -2.5), (0.0, -3.0)), ((4.0, 2.0), (3.0, 0.0)), ((-4.0, -2.0), (-3.0, 0.0)),
     ((3.0, 2.0), (2.1, 2.1))],
)
def test_stops_at_walls_instead_of_passing_through(start: tuple[float, float], vel: tuple[float, float]) -> None:
    w = SimWorld(FIELD, {B0: (*start, 0.3)}, BallState(0.0, 0.0))
    act = {B0: RobotAction(vx=vel[0], vy=vel[1], frame="field")}
    front = w.robot_specs[B0].center_to_dribbler  # the body's smallest extent (flat front)
    radius = w.robot_specs[B0].radius
    for _ in range(180):
        w.step(act, DT)
        r = w.robot_state(B0)
        assert abs(r.x) < FIELD.wall_x - front + PEN and abs(r.y) < FIELD.wall_y - front + PEN
    # it ends pressed against the wall it drove at
    assert abs(r.x) > FIELD.wall_x - radius - 0.01 or abs(r.y) > FIELD.wall_y - radius - 0.01
    assert math.hypot(r.vx, r.vy) < 0.05


def test_goal_walls_stop_robots() -> None:
    front = RobotSpec().center_to_dribbler
    # drive through the goal mouth (1 m wide, robots fit) into the back of the goal, flat face first
    w = SimWorld(FIELD, {B0: (3.5, 0.0, 0.0)}, BallState(0.0, 0.0))
    for _ in range(180):
        w.step({B0: RobotAction(vx=3.0)}, DT)
        assert w.robot_state(B0).x < FIELD.half_length + FIELD.goal_depth - front + PEN
    assert w.robot_state(B0).x > FIELD.half_length + FIELD.goal_depth - front - 0.005
    # drive sideways into a goal side wall from inside the goal
    w = SimWorld(FIELD, {B0: (FIELD.half_length + 0.09, 0.0, 0.0)}, BallState(0.0, 0.0))
    for _ in range(120):
        w.step({B0: RobotAction(vx=0.0, vy=3.0, frame="field")}, DT)
        assert w.robot_state(B0).y < FIELD.goal_width / 2 - front + PEN
    # and into a post from the field side: it may glance off, but never overlaps the post's wall
    w = SimWorld(FIELD, {B0: (3.5, FIELD.goal_width / 2 + 0.01, 0.0)}, BallState(0.0, 0.0))
    x0, y0, x1, y1 = w.goal_boxes()[0]  # +x goal, +y side wall (its field end is the post)
    for _ in range(120):
        w.step({B0: RobotAction(vx=3.0)}, DT)
        r = w.robot_state(B0)
        gap = math.hypot(max(x0 - r.x, 0.0, r.x - x1), max(y0 - r.y, 0.0, r.y - y1))
        assert gap > front - PEN


def test_robots_push_each_other_but_do_not_overlap() -> None:
    # blue0 is stronger (6 m/s^2 of thrust against yellow0's 5 m/s^2 of braking): it pushes yellow0 back
    y0 = RobotId("yellow", 0)
    w = SimWorld(FIELD, {B0: (0.0, 0.0, 0.0), y0: (0.5, 0.0, math.pi)}, BallState(-2.0, -2.0),
                 robot_specs={B0: RobotSpec(max_accel=6.0)})
    for _ in range(120):
        w.step({B0: RobotAction(vx=2.0), y0: RobotAction(vx=0.5)}, DT)
        a, b = w.robot_state(B0), w.robot_state(y0)
        assert b.x - a.x > 0.073 * 2 - 0.005
    assert w.robot_state(y0).x > 0.8


def test_angles_are_reported_wrapped() -> None:
    w = lone_robot()
    for _ in range(120):
        w.step({B0: RobotAction(w=20.0)}, DT)
        assert -math.pi <= w.robot_state(B0).theta <= math.pi


def test_rejects_bad_steps_and_states() -> None:
    w = lone_robot()
    with pytest.raises(ValueError, match="dt"):
        w.step({}, 0.0)
    with pytest.raises(ValueError, match="non-finite"):
        w.step({B0: RobotAction(vx=math.nan)}, DT)
    with pytest.raises(ValueError, match="non-finite"):
        w.set_robot(B0, (math.inf, 0.0, 0.0))
    with pytest.raises(KeyError):
        w.set_robot(RobotId("yellow", 9), (0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="robot_ids order"):
        w.step([RobotAction(), RobotAction()], DT)
    with pytest.raises(ValueError, match="frame"):
        w.step({B0: RobotAction(vx=1.0, frame="world")}, DT)  # type: ignore[arg-type]


def test_actions_as_a_sequence_equal_actions_as_a_mapping() -> None:
    y0 = RobotId("yellow", 0)
    acts = {B0: RobotAction(vx=1.0, w=1.0), y0: RobotAction(vx=-0.5, frame="field")}
    w1 = SimWorld(FIELD, {B0: (0.0, 0.0, 0.0), y0: (1.0, 1.0, 0.0)})
    w2 = SimWorld(FIELD, {B0: (0.0, 0.0, 0.0), y0: (1.0, 1.0, 0.0)})
    for _ in range(30):
        w1.step(acts, DT)
        w2.step([acts[r] for r in w2.robot_ids], DT)
    assert w1.state() == w2.state()


def test_initial_state_and_teleports_with_velocities() -> None:
    y0 = RobotId("yellow", 0)
    init: list[tuple[RobotId, RobotState | tuple[float, float, float]]] = [
        (B0, RobotState(0.0, 0.0, 0.5, 1.0, -0.5, 2.0)), (y0, (1.0, 1.0, 0.0))]
    w = SimWorld(FIELD, init, (0.5, 0.5, 1.0, 0.0))
    s = w.state()
    assert s.robots[B0] == RobotState(0.0, 0.0, 0.5, 1.0, -0.5, 2.0, False)
    assert s.ball == BallState(0.5, 0.5, 1.0, 0.0)
    w.set_robot(y0, (2.0, 2.0, 1.0, 0.0, 0.0, -1.0))
    assert w.state().robots[y0] == RobotState(2.0, 2.0, 1.0, 0.0, 0.0, -1.0, False)  # cache invalidated
    w.set_ball(BallState(-1.0, 0.0, 0.0, 2.0))
    assert w.state().ball == BallState(-1.0, 0.0, 0.0, 2.0)
    w2 = SimWorld.from_state(FIELD, w.state())
    assert w2.state() == w.state()
