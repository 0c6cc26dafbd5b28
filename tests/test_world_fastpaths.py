"""The world's shortcuts hold to what they replace, bit for bit: the ball's velocity computed after a substep in
which nothing touched (instead of read back from Chipmunk) and WorldState built through its slots."""

from __future__ import annotations

import struct
from types import MappingProxyType

import numpy as np

from runtime.world import BallState, Field, RobotId, RobotState, SimWorld, WorldState
from runtime.world.types import world_state


def _bits(x: float) -> bytes:
    return struct.pack("<d", x)


def _value(rng: np.random.Generator, scale: float) -> float:
    kind = rng.integers(6)
    if kind == 0:
        return 0.0
    if kind == 1:
        return -0.0
    if kind == 2:
        return float(rng.normal() * 1e-12)
    return float(rng.normal() * scale)


def test_coasting_ball_velocity_is_chipmunks_integration() -> None:
    """After a substep without contacts the step takes the ball's velocity as ``v + (0.0 + f * m_inv) * h``:
    the float operations of Chipmunk's cpBodyUpdateVelocity (damping 1, no gravity) - checked against the
    velocity Chipmunk itself gives, signed zeros included."""
    w = SimWorld(Field.division("B"), {RobotId("blue", 0): (-4.0, 0.0, 0.0)}, BallState(0.0, 0.0))
    body = w._ball_body
    m_inv = w._ball_m_inv
    rng = np.random.default_rng(11)
    hs = [1 / 240, 1 / 60 / 5, 1 / 60 / 7, 1 / 60 / 13]
    for _ in range(20_000):
        vx, vy = _value(rng, 4.0), _value(rng, 4.0)
        fx, fy = _value(rng, 0.5), _value(rng, 0.5)
        h = hs[int(rng.integers(len(hs)))] if rng.random() < 0.8 else float(rng.uniform(1e-4, 1e-2))
        body.position = (0.0, 0.0)
        body.velocity = (vx, vy)
        body.force = (fx, fy)
        w.space.step(h)
        got = body.velocity
        assert _bits(got.x) == _bits(vx + (0.0 + fx * m_inv) * h)
        assert _bits(got.y) == _bits(vy + (0.0 + fy * m_inv) * h)


def test_world_state_through_slots_is_the_dataclass() -> None:
    ball = BallState(1.0, -2.0, 0.5, 0.25, 0.0)
    robots = MappingProxyType({RobotId("blue", 1): RobotState(0.1, 0.2, 0.3)})
    a, b = WorldState(2.5, ball, robots), world_state(2.5, ball, robots)
    assert type(b) is WorldState
    assert a == b and repr(a) == repr(b)
    assert (b.t, b.ball, b.robots) == (2.5, ball, robots)


def test_state_break_beam_prefilter_misses_no_robot() -> None:
    """``state()`` runs the break-beam test only for robots inside a box around the ball; over random pictures
    (robots at the ball from every side, a second robot spec, airborne balls, non-finite values) every robot's
    ``has_ball`` and wrapped angle are what the world's reference test ``_has_ball`` and ``_wrap_angle`` give."""
    import math

    from runtime.world.physics import _wrap_angle
    from runtime.world.spec import RobotSpec

    ids = {RobotId("blue", k): (0.0, 0.0, 0.0) for k in range(3)} | {RobotId("yellow", k): (1.0, 1.0, 0.0)
                                                                     for k in range(3)}
    w = SimWorld(Field.division("B"), ids, BallState(0.0, 0.0),
                 robot_specs={RobotId("yellow", 2): RobotSpec(radius=0.11, center_to_dribbler=0.09)})
    rng = np.random.default_rng(5)
    n, nb = len(w.robot_ids), w._nbodies
    holding = 0
    for _ in range(6000):
        vals = [0.0] * (6 * nb)
        bx, by = float(rng.uniform(-5, 5)), float(rng.uniform(-3.5, 3.5))
        vals[1:5] = [bx, by, float(rng.normal()), float(rng.normal())]
        for k in range(n):
            j = 6 + 6 * k
            if rng.random() < 0.5:  # at the ball, facing it more or less
                ang, d = float(rng.uniform(-math.pi, math.pi)), float(rng.uniform(0.05, 0.16))
                vals[j + 1] = bx - d * math.cos(ang) + float(rng.normal()) * 0.01
                vals[j + 2] = by - d * math.sin(ang) + float(rng.normal()) * 0.01
                vals[j] = ang + float(rng.normal()) * 0.3 + float(rng.choice([0.0, 0.0, 2 * math.pi, -7.0]))
            else:
                vals[j:j + 3] = [float(rng.uniform(-10, 10)), float(rng.uniform(-5, 5)), float(rng.uniform(-3.5, 3.5))]
            if rng.random() < 0.01:
                vals[j + 1] = float(rng.choice([math.nan, math.inf, -math.inf]))
        if rng.random() < 0.01:
            vals[1] = float(rng.choice([math.nan, math.inf]))
        w._ball_z = float(rng.choice([0.0, 0.0, 0.01, 0.5]))
        w._airborne = w._ball_z > 0 or rng.random() < 0.1
        ws = w._make_state(vals, 0.0, w._ball_z, w._airborne)
        for k, rid in enumerate(w.robot_ids):
            rs, a = ws.robots[rid], vals[6 + 6 * k]
            assert rs.has_ball == w._has_ball(k, vals)
            assert _bits(rs.theta) == _bits(a if -math.pi <= a <= math.pi else _wrap_angle(a))
            holding += rs.has_ball
    assert holding > 1000  # the test sees robots with the ball
