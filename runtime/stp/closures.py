"""Expression trees -> Python closures (built from the tree, never eval'd), and distribution sampling.

``bind(expr, params, registry)`` substitutes a tactic's bound parameters and returns ``fn(ctx) -> value``.
Values: float (SI), bool, (x, y) tuple, RobotId, or a field Region.
"""

from __future__ import annotations

import inspect
import math
import operator
from collections.abc import Callable
from typing import Any

import numpy as np

from tactic_dsl import model as m
from tactic_dsl.registry import Registry

from ..world.field import Region
from ..world.types import RobotId
from .context import Context

Fn = Callable[[Context], Any]
Point = tuple[float, float]


class EvaluationError(RuntimeError):
    """A tactic cannot be evaluated in this world (e.g. it names a robot that is not on the field)."""


def to_point(ctx: Context, v: Any) -> Point:
    """A point from a value that stands for one: a point, a robot (its centre), a region (its anchor)."""
    cls = type(v)
    if cls is tuple:
        return v  # type: ignore[no-any-return]
    if cls is RobotId:
        r = ctx.world.robots.get(v)
        if r is None:
            raise EvaluationError(f"robot {v} is not on the field")
        return (r.x, r.y)
    return v.anchor  # type: ignore[no-any-return]


_CMP = {"<": operator.lt, "<=": operator.le, ">": operator.gt, ">=": operator.ge, "==": operator.eq,
        "!=": operator.ne}


def bind(e: m.Expr, params: dict[str, Any], registry: Registry) -> Fn:
    """Compile an expression tree with parameters bound; constant subtrees are folded."""
    fn, const = _bind(e, params, registry)
    if const:
        value = fn(None)  # type: ignore[arg-type]
        return lambda ctx: value
    return fn


def is_constant(e: m.Expr, params: dict[str, Any], registry: Registry) -> bool:
    """Whether an expression has one value once the parameters are bound (no world quantity in it)."""
    return _bind(e, params, registry)[1]


def _bind(e: m.Expr, params: dict[str, Any], reg: Registry) -> tuple[Fn, bool]:
    if isinstance(e, m.Num):
        v = e.value
        return (lambda ctx: v), True
    if isinstance(e, m.BoolConst):
        b = e.value
        return (lambda ctx: b), True
    if isinstance(e, m.ParamRef):
        if e.name not in params:
            raise EvaluationError(f"parameter `{e.name}` has no value")
        pv = params[e.name]
        if callable(pv):  # a parameter bound to a world expression (e.g. `target = ball`)
            return pv, False
        return (lambda ctx: pv), True
    if isinstance(e, m.Done):
        return (lambda ctx: not ctx.busy), False
    if isinstance(e, m.MemRef):
        slot = e.slot
        return (lambda ctx: ctx.memory[slot]), False
    if isinstance(e, m.Outcome):
        outcome = e.outcome
        return (lambda ctx: ctx.outcome == outcome), False
    if isinstance(e, m.RoleRef):  # runtime.stp.assignment.resolve_roles replaces these once a play's roles are assigned
        raise EvaluationError(f"`role({e.name})` is not resolved: role references are bound by a play")
    if isinstance(e, m.PointExpr):
        (fx, cx), (fy, cy) = _bind(e.x, params, reg), _bind(e.y, params, reg)
        return (lambda ctx: (fx(ctx), fy(ctx))), cx and cy
    if isinstance(e, m.Call):
        return _bind_call(e, params, reg), False
    if isinstance(e, m.Unary):
        f, c = _bind(e.operand, params, reg)
        if e.op == "not":
            return (lambda ctx: not f(ctx)), c

        return (lambda ctx: negate(ctx, f(ctx))), c
    if isinstance(e, m.Binary):
        return _bind_binary(e, params, reg)
    if isinstance(e, m.Compare):
        (fl, cl), (fr, cr) = _bind(e.left, params, reg), _bind(e.right, params, reg)
        op = _CMP[e.op]
        return (lambda ctx: op(fl(ctx), fr(ctx))), cl and cr
    if isinstance(e, m.Logic):
        parts = [_bind(o, params, reg) for o in e.operands]
        fs = tuple(f for f, _ in parts)
        const = all(c for _, c in parts)
        if len(fs) == 2:
            f0, f1 = fs
            if e.op == "and":
                return (lambda ctx: bool(f0(ctx) and f1(ctx))), const
            return (lambda ctx: bool(f0(ctx) or f1(ctx))), const
        if e.op == "and":
            return (lambda ctx: all(f(ctx) for f in fs)), const
        return (lambda ctx: any(f(ctx) for f in fs)), const
    raise AssertionError(f"unknown expression kind {e.kind}")


def _bind_binary(e: m.Binary, params: dict[str, Any], reg: Registry) -> tuple[Fn, bool]:
    (fl, cl), (fr, cr) = _bind(e.left, params, reg), _bind(e.right, params, reg)
    op = e.op
    return (lambda ctx: binary(ctx, op, fl(ctx), fr(ctx))), cl and cr


def negate(ctx: Context, v: Any) -> Any:
    """``-v`` of a number or a point (a robot or region stands for its point)."""
    if isinstance(v, float | int):
        return -v
    p = to_point(ctx, v)
    return (-p[0], -p[1])


def divide(a: float, b: float) -> float:
    """``a / b`` of numbers; by zero: +-inf (0 / 0 is 0)."""
    return a / b if b != 0 else math.copysign(math.inf, a) if a else 0.0


def binary(ctx: Context, op: str, a: Any, b: Any) -> Any:
    """``a op b`` of numbers and points: sums and differences of points, a point scaled by a number (divided by
    zero like a number: +-inf, which a skill argument then refuses)."""
    sa, sb = isinstance(a, float | int), isinstance(b, float | int)
    if sa and sb:
        if op == "+":
            return a + b
        if op == "-":
            return a - b
        if op == "*":
            return a * b
        return a / b if b != 0 else math.copysign(math.inf, a) if a else 0.0
    if sa:
        p = to_point(ctx, b)
        return (a * p[0], a * p[1])
    pa = to_point(ctx, a)
    if sb:
        return (pa[0] * b, pa[1] * b) if op == "*" else (divide(pa[0], b), divide(pa[1], b))
    pb = to_point(ctx, b)
    return (pa[0] + pb[0], pa[1] + pb[1]) if op == "+" else (pa[0] - pb[0], pa[1] - pb[1])


def _arg_getter(e: m.Expr, is_point: bool, params: dict[str, Any], reg: Registry) -> Fn:
    f, const = _bind(e, params, reg)
    if const:
        v = f(None)  # type: ignore[arg-type]
        if not is_point or type(v) is tuple:
            return lambda ctx: v
    if is_point:
        return lambda ctx: to_point(ctx, f(ctx))
    return f


def _positional(impl: Callable[..., Any], names: list[str]) -> bool:
    """Whether the implementation takes (ctx, *parameters in signature order), so it can be called positionally."""
    try:
        ps = list(inspect.signature(impl).parameters.values())[1:]
    except (TypeError, ValueError):
        return False
    return [p.name for p in ps] == names and all(
        p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD) for p in ps)


def _bind_call(e: m.Call, params: dict[str, Any], reg: Registry) -> Fn:
    sig = reg.functions.get(e.func)
    if sig is None or sig.impl is None:
        raise EvaluationError(f"function `{e.func}` has no implementation in the registry")
    impl = sig.impl
    names = [p.name for p in sig.params if p.name in e.args]
    getters = [_arg_getter(e.args[p.name], p.type == "point", params, reg) for p in sig.params if p.name in e.args]
    if not getters:
        return impl  # type: ignore[no-any-return]
    if _positional(impl, names):
        if len(getters) == 1:
            (g0,) = getters
            return lambda ctx: impl(ctx, g0(ctx))
        if len(getters) == 2:
            g0, g1 = getters
            return lambda ctx: impl(ctx, g0(ctx), g1(ctx))
        if len(getters) == 3:
            g0, g1, g2 = getters
            return lambda ctx: impl(ctx, g0(ctx), g1(ctx), g2(ctx))
        gs = tuple(getters)
        return lambda ctx: impl(ctx, *[g(ctx) for g in gs])
    pairs = tuple(zip(names, getters, strict=True))
    return lambda ctx: impl(ctx, **{n: g(ctx) for n, g in pairs})


Sampler = Callable[[Context, np.random.Generator], Any]


def bind_sample(s: m.Sample, params: dict[str, Any], registry: Registry) -> Sampler:
    """A sampler for the distribution D of a skill argument, drawn when its state is entered."""
    fs = [bind(a, params, registry) for a in s.args]
    if s.dist == "uniform_in":
        f = fs[0]

        def in_region(ctx: Context, rng: np.random.Generator) -> Point:
            region: Region = f(ctx)
            return region.sample(rng)

        return in_region
    if s.dist == "uniform":
        fa, fb = fs

        def uniform(ctx: Context, rng: np.random.Generator) -> Any:
            a, b = fa(ctx), fb(ctx)
            u = float(rng.random())
            if isinstance(a, float | int) and isinstance(b, float | int):
                return a + u * (b - a)
            pa, pb = to_point(ctx, a), to_point(ctx, b)
            return (pa[0] + u * (pb[0] - pa[0]), pa[1] + u * (pb[1] - pa[1]))

        return uniform
    if s.dist == "normal":
        fm, fsd = fs

        def normal(ctx: Context, rng: np.random.Generator) -> Any:
            mean, sd = fm(ctx), max(0.0, float(fsd(ctx)))
            if isinstance(mean, float | int):
                return float(mean + sd * rng.standard_normal())
            p = to_point(ctx, mean)
            dx, dy = rng.standard_normal(2)
            return (p[0] + sd * float(dx), p[1] + sd * float(dy))

        return normal

    def choice(ctx: Context, rng: np.random.Generator) -> Any:
        return fs[int(rng.integers(len(fs)))](ctx)

    return choice
