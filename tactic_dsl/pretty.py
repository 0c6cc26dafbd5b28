"""Print compiled expression trees (``model.Expr``) and skill arguments back as readable tactic text.

Used by ``tactic render`` for labels and usable by anything that reports on a compiled tactic
(timelines, plan pictures)::

    format_expr(clause.condition)            # 'distance(ball, self) < 0.6 m and ball_in(own_half)'
    format_arg(call.args["speed"], "speed")  # 'speed = 5 m/s'
    format_arg(call.args["target"], "target")  # 'target ~ uniform(opponent_goal_mouth)'
    format_call(state.call)                  # 'Kick(target = opponent_goal, speed = kick_speed)'

Quantities are printed in the unit an engineer writes (m, cm or mm; s or ms; deg; m/s; rad/s) and
arguments equal to their registry default are left out, so the text reads like the source. The output
is valid tactic-language text: compiling it again gives the same tree (up to float rounding).
"""

from __future__ import annotations

from . import model as m
from . import units
from .registry import FunctionSig, Param, Registry, compiler_registry

# Binding strength, loosest first; a sub-expression weaker than its slot gets parentheses.
_OR, _AND, _NOT, _CMP, _SUM, _PRODUCT, _UNARY, _ATOM = range(1, 9)


def format_number(value: float) -> str:
    """A plain number, short: ``0.8``, ``1``, ``1e-06``."""
    if value == int(value) and abs(value) < 1e15:
        return str(int(value))
    return f"{value:.6g}"


def format_quantity(value: float, dim: tuple[int, int, int] | units.Dim) -> str:
    """An SI value with the unit a user would write: ``5 m/s``, ``2 cm``, ``10 deg``, ``500 ms``."""
    d = units.Dim(*dim)
    if d == units.NONE:
        return format_number(value)
    mag = abs(value)
    if d == units.LENGTH and 0 < mag < 0.1:
        unit, factor = ("mm", 1000.0) if mag < 0.01 else ("cm", 100.0)
    elif d == units.TIME and 0 < mag < 0.1:
        unit, factor = "ms", 1000.0
    elif d in units.DISPLAY_UNIT:
        unit, factor = units.DISPLAY_UNIT[d]
    else:  # a dimension no unit is written in (only arises from hand-built trees)
        return units.format_quantity(value, d)
    return f"{format_number(float(f'{value * factor:.6g}'))} {unit}"


def format_expr(expr: m.Expr, registry: Registry | None = None) -> str:
    """The expression as tactic text, with the fewest parentheses that keep its meaning."""
    return _fmt(expr, registry if registry is not None else _registry(), 0)


def format_value(arg: m.Value | m.Sample, registry: Registry | None = None) -> str:
    """An argument's right-hand side: ``5 m/s`` for a value, ``~ uniform(1 m/s, 2 m/s)`` for a sample."""
    reg = registry if registry is not None else _registry()
    if isinstance(arg, m.Value):
        return _fmt(arg.expr, reg, 0)
    return "~ " + format_sample(arg, reg)


def format_sample(sample: m.Sample, registry: Registry | None = None) -> str:
    """A distribution as written: ``uniform(a, b)``, ``uniform(region)``, ``normal(mean, sd)``, ``choice(...)``."""
    reg = registry if registry is not None else _registry()
    name = "uniform" if sample.dist == "uniform_in" else sample.dist
    return f"{name}({', '.join(_fmt(a, reg, 0) for a in sample.args)})"


def format_arg(arg: m.Value | m.Sample | None, name: str | None = None, registry: Registry | None = None) -> str:
    """``speed = 5 m/s`` or ``target ~ uniform(opponent_goal_mouth)``; without a name, only the right-hand
    side (see ``format_value``). An optional argument left out (None) prints as ``name = (not given)``."""
    if arg is None:
        return f"{name} = (not given)" if name else "(not given)"
    reg = registry if registry is not None else _registry()
    if name is None:
        return format_value(arg, reg)
    if isinstance(arg, m.Sample):
        return f"{name} ~ {format_sample(arg, reg)}"
    return f"{name} = {_fmt(arg.expr, reg, 0)}"


def key_args(call: m.SkillCall, registry: Registry | None = None) -> list[tuple[str, m.Value | m.Sample]]:
    """The arguments that say something: sampled ones and values that differ from the registry default,
    in the skill's parameter order."""
    reg = registry if registry is not None else _registry()
    sig = reg.skills.get(call.skill)
    out: list[tuple[str, m.Value | m.Sample]] = []
    for name, arg in call.args.items():
        if arg is None:
            continue
        if isinstance(arg, m.Value) and sig is not None:
            p = sig.param(name)
            if p is not None and _is_default(p, arg.expr, reg):
                continue
        out.append((name, arg))
    return out


def format_call(call: m.SkillCall, registry: Registry | None = None, all_args: bool = False) -> str:
    """``Kick(target = opponent_goal, speed = 5 m/s)``: the skill (or its alias) with its key arguments
    (``all_args=True``: every argument, defaults included)."""
    reg = registry if registry is not None else _registry()
    if all_args:
        items = [(n, a) for n, a in call.args.items() if a is not None]
    else:
        items = key_args(call, reg)
    args = ", ".join(format_arg(a, n, reg) for n, a in items)
    return f"{call.alias or call.skill}({args})"


# ---- internals ---------------------------------------------------------------------------------

def _registry() -> Registry:
    return compiler_registry()


def _is_default(p: Param, e: m.Expr, registry: Registry) -> bool:
    if p.default is None:
        return False
    from .exprs import default_expr

    try:
        return default_expr(p, registry) == e
    except ValueError:
        return False


def _wrap(text: str, prec: int, slot: int) -> str:
    return f"({text})" if prec < slot else text


def _fmt(e: m.Expr, reg: Registry, slot: int) -> str:
    if isinstance(e, m.Num):
        text = format_quantity(e.value, e.dim)
        return _wrap(text, _UNARY if e.value < 0 else _ATOM, slot)
    if isinstance(e, m.BoolConst):
        return "true" if e.value else "false"
    if isinstance(e, m.Done):
        return "done"
    if isinstance(e, m.ParamRef | m.MemRef):
        return e.name
    if isinstance(e, m.Outcome):
        return "succeeded" if e.outcome == "success" else "failed"
    if isinstance(e, m.RoleRef):
        return f"role({e.name})"
    if isinstance(e, m.PointExpr):
        return f"({_fmt(e.x, reg, 0)}, {_fmt(e.y, reg, 0)})"
    if isinstance(e, m.Call):
        return _fmt_call(e, reg)
    if isinstance(e, m.Unary):
        if e.op == "not":
            return _wrap(f"not {_fmt(e.operand, reg, _NOT)}", _NOT, slot)
        inner = _fmt(e.operand, reg, _UNARY)
        if inner.startswith("-"):
            inner = f"({inner})"
        return _wrap(f"-{inner}", _UNARY, slot)
    if isinstance(e, m.Binary):
        prec = _SUM if e.op in "+-" else _PRODUCT
        text = f"{_fmt(e.left, reg, prec)} {e.op} {_fmt(e.right, reg, prec + 1)}"
        return _wrap(text, prec, slot)
    if isinstance(e, m.Compare):
        text = f"{_fmt(e.left, reg, _SUM)} {e.op} {_fmt(e.right, reg, _SUM)}"
        return _wrap(text, _CMP, slot)
    if isinstance(e, m.Logic):
        prec = _OR if e.op == "or" else _AND
        text = f" {e.op} ".join(_fmt(o, reg, prec + 1) for o in e.operands)
        return _wrap(text, prec, slot)
    raise TypeError(f"not an expression: {type(e).__name__}")  # pragma: no cover


def _fmt_call(e: m.Call, reg: Registry) -> str:
    sig: FunctionSig | None = reg.functions.get(e.func)
    if sig is None:  # not in this registry: print everything by name
        if not e.args:
            return e.func
        return f"{e.func}({', '.join(f'{k} = {_fmt(v, reg, 0)}' for k, v in e.args.items())})"
    parts: list[str] = []
    positional = True
    for p in sig.params:
        if p.name not in e.args:
            positional = False
            continue
        v = e.args[p.name]
        if _is_default(p, v, reg):
            positional = False
            continue
        text = _fmt(v, reg, 0)
        parts.append(text if positional else f"{p.name} = {text}")
    extra = [f"{k} = {_fmt(v, reg, 0)}" for k, v in e.args.items() if sig.param(k) is None]
    parts += extra
    return f"{e.func}({', '.join(parts)})" if parts else e.func


__all__ = ["format_expr", "format_value", "format_sample", "format_arg", "format_call", "key_args",
           "format_quantity", "format_number"]
