"""Why a condition held or not at a frame: print the condition tree and the values of its parts.

``explain(expr, ctx, registry)`` evaluates the leaves of a condition (comparisons, predicates) at one
world state and returns readable lines such as::

    [false] distance(ball, own_goal) > 0.5 m    with distance(ball, own_goal) = 0.42 m

Expressions are printed from the compiled tree (``pretty``), in the language's own syntax and units.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from tactic_dsl import model as m
from tactic_dsl import units
from tactic_dsl.registry import Registry

from ..stp.closures import bind
from ..stp.context import Context
from ..world.types import RobotId

# ---- printing ---------------------------------------------------------------------------------

_format_expr: Callable[[m.Expr], str] | None
try:
    from tactic_dsl.pretty import format_expr as _format_expr
except ImportError:  # an older tactic_dsl without the printer
    _format_expr = None

_PREC = {"or": 1, "and": 2, "not": 3, "compare": 4, "+": 5, "-": 5, "*": 6, "/": 6, "neg": 7, "atom": 8}


def _prec(e: m.Expr) -> int:
    if isinstance(e, m.Logic):
        return _PREC[e.op]
    if isinstance(e, m.Unary):
        return _PREC["not"] if e.op == "not" else _PREC["neg"]
    if isinstance(e, m.Compare):
        return _PREC["compare"]
    if isinstance(e, m.Binary):
        return _PREC[e.op]
    return _PREC["atom"]


def _wrap(e: m.Expr, above: int, strict: bool = False) -> str:
    s = _pretty(e)
    p = _prec(e)
    return f"({s})" if p < above or (strict and p == above) else s


def pretty(e: m.Expr) -> str:
    """The expression in the language's syntax (SI values printed in their display unit): the language's
    own printer (``tactic_dsl.pretty``) when it is installed, else this module's."""
    if _format_expr is not None:
        try:
            return _format_expr(e)
        except Exception:  # fall back on our printer rather than lose a failure report
            pass
    return _pretty(e)


def _pretty(e: m.Expr) -> str:
    if isinstance(e, m.Num):
        return units.format_quantity(e.value, units.Dim(*e.dim))
    if isinstance(e, m.BoolConst):
        return "true" if e.value else "false"
    if isinstance(e, m.PointExpr):
        return f"({_pretty(e.x)}, {_pretty(e.y)})"
    if isinstance(e, m.ParamRef):
        return e.name
    if isinstance(e, m.Done):
        return "done"
    if isinstance(e, m.Call):
        if not e.args:
            return e.func
        return f"{e.func}({', '.join(_pretty(a) for a in e.args.values())})"
    if isinstance(e, m.Unary):
        if e.op == "not":
            return f"not {_wrap(e.operand, _PREC['not'])}"
        return f"-{_wrap(e.operand, _PREC['neg'])}"
    if isinstance(e, m.Binary):
        p = _PREC[e.op]
        return f"{_wrap(e.left, p)} {e.op} {_wrap(e.right, p, strict=True)}"
    if isinstance(e, m.Compare):
        p = _PREC["compare"]
        return f"{_wrap(e.left, p, strict=True)} {e.op} {_wrap(e.right, p, strict=True)}"
    if isinstance(e, m.Logic):
        p = _PREC[e.op]
        return f" {e.op} ".join(_wrap(o, p, strict=True) for o in e.operands)
    return f"<{getattr(e, 'kind', '?')}>"


# ---- dimensions, for printing values ---------------------------------------------------------


def dim_of(e: m.Expr, registry: Registry) -> units.Dim | None:
    """The physical dimension of a scalar expression (None when not a scalar or unknown)."""
    if isinstance(e, m.Num):
        return units.Dim(*e.dim)
    if isinstance(e, m.Call):
        sig = registry.functions.get(e.func)
        if sig is None:
            return None
        t = sig.rtype
        return t.dim if t.kind == "scalar" else None
    if isinstance(e, m.Unary) and e.op == "-":
        return dim_of(e.operand, registry)
    if isinstance(e, m.Binary):
        a, b = dim_of(e.left, registry), dim_of(e.right, registry)
        if e.op in ("+", "-"):
            return a if a is not None else b
        if a is None or b is None:
            return None
        return a * b if e.op == "*" else a / b
    return None


def format_value(v: Any, dim: units.Dim | None, ctx: Context | None = None) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int | float):
        if not math.isfinite(v):
            return str(v)
        return units.format_quantity(float(v), dim or units.NONE)
    if isinstance(v, RobotId):
        if ctx is not None and v in ctx.world.robots:
            r = ctx.world.robots[v]
            return f"{v} at ({r.x:.3g} m, {r.y:.3g} m)"
        return str(v)
    if isinstance(v, tuple) and len(v) == 2 and all(isinstance(c, int | float) for c in v):
        return f"({v[0]:.3g} m, {v[1]:.3g} m)"
    name = type(v).__name__
    anchor = getattr(v, "anchor", None)
    if anchor is not None:
        return f"a {name.lower()} anchored at ({anchor[0]:.3g} m, {anchor[1]:.3g} m)"
    return repr(v)


# ---- explaining -------------------------------------------------------------------------------


def _is_literal(e: m.Expr) -> bool:
    if isinstance(e, m.Num | m.BoolConst):
        return True
    if isinstance(e, m.PointExpr):
        return _is_literal(e.x) and _is_literal(e.y)
    if isinstance(e, m.Unary) and e.op == "-":
        return _is_literal(e.operand)
    return False


def _is_region_call(e: m.Expr, registry: Registry) -> bool:
    if not isinstance(e, m.Call):
        return False
    sig = registry.functions.get(e.func)
    return sig is not None and sig.returns == "region"


def evaluate(e: m.Expr, ctx: Context, registry: Registry) -> Any:
    try:
        return bind(e, {}, registry)(ctx)
    except Exception as err:  # a value that cannot be computed in this world is reported, not raised
        return _Unavailable(f"{type(err).__name__}: {err}")


class _Unavailable:
    def __init__(self, why: str):
        self.why = why

    def __repr__(self) -> str:
        return f"<cannot evaluate: {self.why}>"


def _operand_values(e: m.Expr, ctx: Context, registry: Registry) -> list[str]:
    """``name = value`` for the non-literal operands a reader needs to judge the leaf."""
    out: list[str] = []
    if isinstance(e, m.Compare):
        parts: list[m.Expr] = [e.left, e.right]
    elif isinstance(e, m.Call):
        parts = [a for a in e.args.values() if not _is_region_call(a, registry)]
        if e.func == "ball_in" or (e.func == "has_ball" and not e.args):
            parts = [m.Call(func="ball")] + parts
    else:
        parts = []
    for p in parts:
        if _is_literal(p):
            continue
        v = evaluate(p, ctx, registry)
        out.append(f"{pretty(p)} = {format_value(v, dim_of(p, registry), ctx)}")
    return out


def leaves(e: m.Expr) -> list[m.Expr]:
    """The comparisons and predicate calls of a condition (what ``and``/``or``/``not`` combine)."""
    if isinstance(e, m.Logic):
        return [leaf for o in e.operands for leaf in leaves(o)]
    if isinstance(e, m.Unary) and e.op == "not":
        return leaves(e.operand)
    return [e]


def explain(e: m.Expr, ctx: Context, registry: Registry) -> list[str]:
    """One line per leaf of the condition (and one for the whole when it is compound)."""
    lines: list[str] = []
    whole = evaluate(e, ctx, registry)
    ls = leaves(e)
    if len(ls) > 1 or ls[0] is not e:
        lines.append(f"[{format_value(whole, None)}] {pretty(e)}")
        indent = "  "
    else:
        indent = ""
    for leaf in ls:
        v = evaluate(leaf, ctx, registry)
        vals = _operand_values(leaf, ctx, registry)
        line = f"{indent}[{format_value(v, dim_of(leaf, registry), ctx)}] {pretty(leaf)}"
        if vals:
            line += "    with " + ", ".join(vals)
        lines.append(line)
    return lines


class ClosestApproach:
    """Tracks, over frames, how near each numeric comparison of a condition came to holding.

    For a failed ``eventually`` this says e.g. ``x(ball) > 4.5 m: closest x(ball) = 3.2 m at 2.40 s``.
    """

    def __init__(self, e: m.Expr, registry: Registry):
        self.registry = registry
        self.items: list[tuple[m.Compare, Any, Any, float, float | None, Any]] = []
        for leaf in leaves(e):
            if isinstance(leaf, m.Compare) and leaf.op in ("<", "<=", ">", ">="):
                try:
                    fl, fr = bind(leaf.left, {}, registry), bind(leaf.right, {}, registry)
                except Exception:
                    continue
                self.items.append((leaf, fl, fr, -math.inf, None, None))

    def update(self, ctx: Context) -> None:
        for i, (leaf, fl, fr, best, _when, _val) in enumerate(self.items):
            try:
                a, b = fl(ctx), fr(ctx)
            except Exception:
                continue
            if not isinstance(a, int | float) or not isinstance(b, int | float):
                continue
            margin = (a - b) if leaf.op in (">", ">=") else (b - a)
            if margin > best:
                self.items[i] = (leaf, fl, fr, margin, ctx.world.t, (a, b))

    def lines(self) -> list[str]:
        """For each numeric comparison that never held: its best value and when."""
        out = []
        for leaf, _fl, _fr, best, when, val in self.items:
            if when is None or (best > 0 or (best == 0 and leaf.op in (">=", "<="))):
                continue
            a, b = val
            side = leaf.left if not _is_literal(leaf.left) else leaf.right
            shown = a if side is leaf.left else b
            out.append(f"`{pretty(leaf)}` never held; closest: {pretty(side)} = "
                       f"{format_value(shown, dim_of(side, self.registry))} at {when:.2f} s")
        return out
