"""How close a state is to the goal, for the best node when no goal was reached.

A robustness degree over the goal's expression tree (as in signal temporal logic): comparisons give
their signed margin, ``and`` the minimum, ``or`` the maximum, ``not`` the negation; ``ball_in(R)``
and ``has_ball`` give minus a distance; other conditions give 0 when they hold and -1 otherwise.
Positive or zero means the goal holds.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from tactic_dsl import model as m
from tactic_dsl.registry import Registry

from ..stp.closures import bind, to_point
from ..stp.context import Context

Score = Callable[[Context], float]


def robustness(e: m.Expr, registry: Registry) -> Score:
    if isinstance(e, m.Logic):
        parts = [robustness(o, registry) for o in e.operands]
        if e.op == "and":
            return lambda ctx: min(f(ctx) for f in parts)
        return lambda ctx: max(f(ctx) for f in parts)
    if isinstance(e, m.Unary) and e.op == "not":
        f = robustness(e.operand, registry)
        return lambda ctx: -f(ctx)
    if isinstance(e, m.Compare) and e.op in ("<", "<=", ">", ">="):
        left, right = bind(e.left, {}, registry), bind(e.right, {}, registry)
        if e.op in ("<", "<="):
            return lambda ctx: float(right(ctx) - left(ctx))
        return lambda ctx: float(left(ctx) - right(ctx))
    if isinstance(e, m.Call) and e.func in ("ball_in", "inside"):
        region = bind(e.args["region"], {}, registry)
        what: Callable[[Context], Any] = (bind(e.args["what"], {}, registry) if e.func == "inside"
                                          else lambda ctx: (ctx.world.ball.x, ctx.world.ball.y))

        def in_region(ctx: Context) -> float:
            r = region(ctx)
            p = to_point(ctx, what(ctx))
            if r.contains(p[0], p[1]):
                return 0.0
            a = r.anchor
            return -math.hypot(p[0] - a[0], p[1] - a[1])

        return in_region
    if isinstance(e, m.Call) and e.func == "has_ball":
        who = bind(e.args["who"], {}, registry)

        def holding(ctx: Context) -> float:
            rid = who(ctx)
            r = ctx.world.robots.get(rid)
            if r is None:
                return -100.0
            if r.has_ball:
                return 0.0
            b = ctx.world.ball
            return -math.hypot(b.x - r.x, b.y - r.y)

        return holding
    f = bind(e, {}, registry)
    return lambda ctx: 0.0 if f(ctx) else -1.0
