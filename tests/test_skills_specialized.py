"""Skills specialized for one robot and constant arguments (``specialized_run``, used by the compiled tactics) give
the same values, bit for bit, as their general ``run`` - over random robots, targets, integrator states and specs,
including the edge cases the controllers branch on (on the target, threat on the guarded point, zero speed)."""

from __future__ import annotations

import math

import numpy as np

from runtime.stp.context import Context
from runtime.stp.skills import (
    PI,
    PI0,
    Block,
    _dt,
    orientation_control,
    pose_core,
    position_control,
)
from runtime.world.field import Field
from runtime.world.spec import RobotSpec
from runtime.world.types import BallState, RobotId, RobotState, WorldState

ME = RobotId("blue", 3)
FIELD = Field.division("B")
SPECS = [RobotSpec(), RobotSpec(max_speed=1.2, max_decel=2.0, max_angular_speed=4.0, radius=0.085)]


def _world(rng: np.random.Generator, t: float) -> WorldState:
    r = RobotState(float(rng.uniform(-4, 4)), float(rng.uniform(-3, 3)), float(rng.uniform(-math.pi, math.pi)),
                   float(rng.normal()), float(rng.normal()), float(rng.normal(0, 3)))
    return WorldState(t, BallState(0.0, 0.0), {ME: r})


def _pi(rng: np.random.Generator, t: float) -> PI:
    if rng.random() < 0.2:
        return PI0
    return PI(t - float(rng.choice([1 / 60, 0.0, 0.3, 0.01])), float(rng.normal(0, 0.03)),
              float(rng.normal(0, 0.03)), float(rng.normal(0, 0.1)))


def _near(rng: np.random.Generator, x: float, y: float) -> tuple[float, float]:
    """A point near (x, y), at a distance that crosses the controllers' zones (or exactly on it)."""
    if rng.random() < 0.1:
        return (x, y)
    d = float(rng.choice([1e-10, 1e-7, 0.01, 0.1, 0.2, 1.0, 5.0]))
    a = float(rng.uniform(-math.pi, math.pi))
    return (x + d * math.cos(a), y + d * math.sin(a))


def test_block_specialized_matches_run() -> None:
    rng = np.random.default_rng(7)
    block = Block()
    for case in range(3000):
        sp = SPECS[case % len(SPECS)]
        t = float(rng.uniform(0, 10))
        world = _world(rng, t)
        r = world.robots[ME]
        ctx = Context(world, FIELD, FIELD.regions, ME, spec=sp)
        guard = _near(rng, -4.5, 0.0) if rng.random() < 0.5 else _near(rng, r.x, r.y)
        threat = _near(rng, *guard) if rng.random() < 0.3 else _near(rng, r.x, r.y)
        distance = float(rng.choice([0.0, 0.15, 0.5, 1.6, 3.0]))
        speed = float(rng.choice([0.0, 1.0, 3.0, 10.0]))
        v = _pi(rng, t)
        want = block.run(ctx, v, threat, guard, distance, speed)
        got = block.specialized_run(sp, {"distance": distance, "speed": speed, "guard": guard})
        assert got is not None and got[1] == ("threat", "guard")
        assert repr(got[0](ctx, v, threat, guard)) == repr(want), case


def test_block_is_not_specialized_without_constant_distance_and_speed() -> None:
    assert Block().specialized_run(RobotSpec(), {"speed": 3.0}) is None
    assert Block().specialized_run(RobotSpec(), {"distance": 0.5}) is None


def test_pose_core_matches_the_position_and_orientation_controllers() -> None:
    """pose_core is Algorithm 2's two PI controllers (position_control, orientation_control) at once."""
    rng = np.random.default_rng(11)
    for case in range(3000):
        sp = SPECS[case % len(SPECS)]
        t = float(rng.uniform(0, 10))
        world = _world(rng, t)
        r = world.robots[ME]
        ctx = Context(world, FIELD, FIELD.regions, ME, spec=sp)
        tx, ty = _near(rng, r.x, r.y)
        heading = float(rng.uniform(-4, 4)) if rng.random() < 0.9 else r.theta
        vmax, wmax = float(rng.choice([0.0, 0.5, 2.0, 9.0])), float(rng.choice([3.0, 8.0, 20.0]))
        pi = _pi(rng, t)
        dt = _dt(t, pi.t)
        vx, vy, ix, iy = position_control(ctx, tx, ty, vmax, pi, dt)
        w, ia = orientation_control(ctx, heading, wmax, pi, dt)
        got = pose_core(t, r, sp, tx, ty, heading, vmax, wmax, pi)
        assert repr(got) == repr((vx, vy, w, PI(t, ix, iy, ia))), case
