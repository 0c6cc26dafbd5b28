"""World queries specialized for constant arguments (``predicates.specializes``, used by the compiled tactics when a
query's arguments are constants: ``ball_in(own_half)``, ``ball_toward(own_goal, min_speed = 0.5 m/s)``) give what
the general function gives, bit for bit, over random balls (still, barely moving, along an axis, on the edges) and
every region of both divisions."""

from __future__ import annotations

import math

import numpy as np

from runtime.stp import predicates as p
from runtime.stp.codegen import SPECIALIZE_ATTR
from runtime.stp.context import Context
from runtime.world.field import Circle, Field, Rect, Segment
from runtime.world.types import BallState, RobotId, WorldState

ME = RobotId("blue", 0)


def _balls(rng: np.random.Generator, field: Field, n: int) -> list[BallState]:
    edges = sorted({v for r in field.regions.values() if isinstance(r, Rect | Segment)
                    for v in (r.x0, r.x1, r.y0, r.y1)})
    out = []
    for _ in range(n):
        x = float(rng.choice(edges)) if rng.random() < 0.2 else float(rng.uniform(-7, 7))
        y = float(rng.choice(edges)) if rng.random() < 0.2 else float(rng.uniform(-5, 5))
        kind = rng.random()
        if kind < 0.1:
            vx = vy = 0.0
        elif kind < 0.2:
            vx, vy = float(rng.choice([0.0, 1e-13, -1e-13])), float(rng.normal(0, 3))
        elif kind < 0.3:
            vx, vy = float(rng.normal(0, 3)), float(rng.choice([0.0, 1e-13, -1e-13]))
        else:
            vx, vy = float(rng.normal(0, 3)), float(rng.normal(0, 3))
        out.append(BallState(x, y, vx, vy))
    return out


def _regions() -> list[tuple[Field, str, object]]:
    out: list[tuple[Field, str, object]] = []
    for div in ("A", "B"):
        f = Field.division(div)  # type: ignore[arg-type]
        out += [(f, name, r) for name, r in f.regions.items()]
        out += [(f, "circle", Circle(1.0, -0.5, 0.7)), (f, "flipped", Rect(1.0, 2.0, -1.0, -2.0)),
                (f, "flipped segment", Segment(2.0, 1.0, 2.0, -1.0))]
    return out


def test_ball_in_specialized_matches_ball_in() -> None:
    rng = np.random.default_rng(3)
    special = getattr(p.ball_in, SPECIALIZE_ATTR)
    seen = 0
    for field, name, region in _regions():
        fn = special(region=region)
        if fn is None:
            continue
        seen += 1
        inside = 0
        for ball in _balls(rng, field, 400):
            ctx = Context(WorldState(0.0, ball, {}), field, field.regions, ME)
            want = p.ball_in(ctx, region)
            assert repr(fn(ctx)) == repr(want), (name, ball)
            inside += want
        assert inside > 0 or name in ("flipped",), name
    assert seen >= 20


def test_ball_toward_specialized_matches_ball_toward() -> None:
    rng = np.random.default_rng(5)
    special = getattr(p.ball_toward, SPECIALIZE_ATTR)
    seen = hits = 0
    for field, name, region in _regions():
        for margin, min_speed in ((0.1, 0.3), (0.1, 0.5), (0.0, 0.2), (0.25, 0.0), (1, 0)):
            fn = special(region=region, margin=margin, min_speed=min_speed)
            if fn is None:
                assert not isinstance(region, Rect | Segment)
                continue
            seen += 1
            for ball in _balls(rng, field, 200):
                ctx = Context(WorldState(0.0, ball, {}), field, field.regions, ME)
                want = p.ball_toward(ctx, region, margin, min_speed)
                assert repr(fn(ctx)) == repr(want), (name, margin, min_speed, ball)
                hits += want
    assert seen >= 100 and hits > 500


def test_balls_without_a_finite_value_give_the_same_answer() -> None:
    field = Field.division("B")
    region = field.regions["own_goal"]
    toward = getattr(p.ball_toward, SPECIALIZE_ATTR)(region=region, margin=0.1, min_speed=0.5)
    inside = getattr(p.ball_in, SPECIALIZE_ATTR)(region=region)
    odd = [math.nan, math.inf, -math.inf, 0.0, -0.0, -4.6]
    for x in odd:
        for vx in odd:
            for vy in (math.nan, 1.0, -0.0):
                ball = BallState(x, 0.1, vx, vy)
                ctx = Context(WorldState(0.0, ball, {}), field, field.regions, ME)
                assert toward(ctx) is p.ball_toward(ctx, region, 0.1, 0.5), ball
                assert inside(ctx) is p.ball_in(ctx, region), ball
