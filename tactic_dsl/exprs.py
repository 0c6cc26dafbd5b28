"""Type and unit checking of expressions, producing the compiled expression tree.

One function per job: ``check_expr`` resolves names, checks types and dimensions and lowers to
``model.Expr`` (None when it reported an error); ``fold`` evaluates constant trees.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import field

from . import model as m
from . import syntax as ast
from . import units
from .diagnostics import Diagnostics, Span, did_you_mean
from .lean_dataclass import record
from .registry import FunctionSig, Param, Registry
from .types import BOOL, NUMBER, POINT, ROBOT, TYPE_NAMES, VType, type_name

LENGTH_T = VType("scalar", units.LENGTH)


@record
class NamedCondition:
    """A tactic's `condition NAME = ...`: its compiled tree (inlined where it is used), whether it uses `done`,
    and the memory slots it reads."""

    expr: m.Expr
    uses_done: bool
    reads: list[int]
    span: Span


@record
class Scope:
    """Names visible to an expression: parameters of the tactic or play, the tactic's memory and named
    conditions, and where `done` (and `succeeded` / `failed`) may appear."""

    registry: Registry
    params: dict[str, VType] = field(default_factory=dict)
    allow_done: bool = False
    where: str = "here"
    memory: dict[str, tuple[VType, int]] = field(default_factory=dict)  # name -> (type, slot)
    conditions: dict[str, NamedCondition] = field(default_factory=dict)
    outcomes: bool = False  # `succeeded` / `failed` name the outcome of a sub-tactic (its state's clauses)
    no_memory: str | None = None  # why memory cannot be read here (E064), if it cannot
    reads: list[tuple[int, Span]] | None = None  # memory reads are recorded here (for E060)
    roles: frozenset[str] | None = None  # a play's roles (`role(NAME)`); None outside a play
    broken: frozenset[str] = frozenset()  # names whose declaration had errors (reported there): not reported again


Typed = tuple[VType, m.Expr]


def check_expr(e: ast.Expr, scope: Scope, diags: Diagnostics) -> Typed | None:
    if isinstance(e, ast.Quantity):
        if not math.isfinite(e.value):
            diags.error("E017", "number too large", e.span, "write a finite number")
            return None
        return VType("scalar", e.dim), m.Num(value=e.value, dim=tuple(e.dim))  # type: ignore[arg-type]
    if isinstance(e, ast.Number):
        if not math.isfinite(e.value):
            diags.error("E017", "number too large", e.span, "write a finite number")
            return None
        return NUMBER, m.Num(value=e.value)
    if isinstance(e, ast.BoolLit):
        return BOOL, m.BoolConst(value=e.value)
    if isinstance(e, ast.DoneLit):
        if not scope.allow_done:
            diags.error("E010", f"`done` cannot be used {scope.where}", e.span,
                        "`done` is a condition of a state's clause: `when done -> next_state`")
            return None
        return BOOL, m.Done()
    if isinstance(e, ast.Name):
        return _check_name(e, scope, diags)
    if isinstance(e, ast.Call):
        return _check_call(e, scope, diags)
    if isinstance(e, ast.PointLit):
        x = check_expr(e.x, scope, diags)
        y = check_expr(e.y, scope, diags)
        ok = True
        for part, t in ((e.x, x), (e.y, y)):
            if t is not None and t[0] != LENGTH_T:
                ok = False
                hint = "write the coordinates with a unit, like `(1 m, -0.5 m)`" if t[0] == NUMBER else None
                diags.error("E016", f"a point's coordinates must be lengths, this is {t[0].describe()}",
                            part.span, hint)
        if x is None or y is None or not ok:
            return None
        return POINT, m.PointExpr(x=x[1], y=y[1])
    if isinstance(e, ast.Unary):
        t = check_expr(e.operand, scope, diags)
        if t is None:
            return None
        if e.op == "not":
            if t[0] != BOOL:
                diags.error("E015", f"`not` needs a condition, this is {t[0].describe()}", e.operand.span)
                return None
            return BOOL, m.Unary(op="not", operand=t[1])
        if t[0].kind == "scalar" or t[0].kind == "point":
            return t[0], m.Unary(op="-", operand=t[1])
        diags.error("E015", f"cannot negate {t[0].describe()}", e.operand.span)
        return None
    if isinstance(e, ast.Binary):
        return _check_binary(e, scope, diags)
    if isinstance(e, ast.Compare):
        return _check_compare(e, scope, diags)
    if isinstance(e, ast.Logic):
        parts = [check_expr(o, scope, diags) for o in e.operands]
        bad = False
        for o, t in zip(e.operands, parts, strict=True):
            if t is not None and t[0] != BOOL:
                diags.error("E015", f"`{e.op}` joins conditions, this is {t[0].describe()}", o.span,
                            "compare it to something, like `distance(ball, self) < 0.5 m`")
                bad = True
        if bad or any(p is None for p in parts):
            return None
        return BOOL, m.Logic(op=e.op, operands=[p[1] for p in parts if p is not None])  # type: ignore[arg-type]
    raise AssertionError(f"unknown expression {type(e).__name__}")


OUTCOMES = {"succeeded": "success", "failed": "failure"}


def _check_name(e: ast.Name, scope: Scope, diags: Diagnostics) -> Typed | None:
    if e.id in scope.params:
        return scope.params[e.id], m.ParamRef(name=e.id)
    if e.id in scope.memory:
        vt, slot = scope.memory[e.id]
        if scope.no_memory is not None:
            diags.error("E064", f"memory value `{e.id}` cannot be read {scope.no_memory}", e.span,
                        "pass a parameter of the tactic, or a world expression")
            return None
        if scope.reads is not None:
            scope.reads.append((slot, e.span))
        return vt, m.MemRef(name=e.id, slot=slot)
    if e.id in scope.conditions:
        nc = scope.conditions[e.id]
        if nc.uses_done and not scope.allow_done:
            diags.error("E010", f"condition `{e.id}` uses `done`, which cannot be used {scope.where}", e.span,
                        "`done` is a condition of a state's clause: use the condition in a clause")
            return None
        if nc.reads and scope.no_memory is not None:
            diags.error("E064", f"condition `{e.id}` reads the tactic's memory, which cannot be read "
                        f"{scope.no_memory}", e.span, "pass a parameter of the tactic, or a world expression")
            return None
        if scope.reads is not None:
            scope.reads.extend((slot, e.span) for slot in nc.reads)
        return BOOL, nc.expr
    if e.id in OUTCOMES and e.id not in scope.registry.functions:
        if not scope.outcomes:
            diags.error("E062", f"`{e.id}` is the outcome of a sub-tactic; it cannot be used {scope.where}",
                        e.span, f"`{e.id}` holds in the clauses of a state that runs a tactic: "
                        f"`state s = other_tactic() {{ when {e.id} -> next }}`")
            return None
        return BOOL, m.Outcome(outcome=OUTCOMES[e.id])  # type: ignore[arg-type]
    sig = scope.registry.functions.get(e.id)
    if sig is not None:
        if any(p.required for p in sig.params):
            need = ", ".join(p.name for p in sig.params if p.required)
            diags.error("E013", f"`{e.id}` needs arguments ({need})", e.span,
                        f"call it: `{e.id}({need})`")
            return None
        return sig.rtype, m.Call(func=e.id, args=_defaults(sig, {}, scope, diags, e.span))
    if e.id in scope.registry.skills:
        diags.error("E015", f"`{e.id}` is a skill, not a value", e.span, "skills run in states: `state s = "
                    f"{e.id}(...)`")
        return None
    if e.id in scope.broken:  # its declaration is wrong and says so: no cascade of "unknown name"
        return None
    candidates = list(scope.params) + list(scope.memory) + list(scope.conditions) + list(scope.registry.functions)
    diags.error("E010", f"unknown name `{e.id}`", e.span,
                did_you_mean(e.id, candidates) or "see docs/skills.md for the world's names and predicates")
    return None


def _defaults(sig: FunctionSig, given: dict[str, m.Expr], scope: Scope, diags: Diagnostics,
              span: Span) -> dict[str, m.Expr]:
    out: dict[str, m.Expr] = {}
    for p in sig.params:
        if p.name in given:
            out[p.name] = given[p.name]
        elif p.default is not None:
            out[p.name] = default_expr(p, scope.registry)
    return out


def _check_role_ref(e: ast.Call, scope: Scope, diags: Diagnostics) -> Typed | None:
    """`role(NAME)`: the robot a play's role is assigned to (plays only)."""
    if scope.roles is None:
        diags.error("E015", "`role(NAME)` names the robot of a play's role: it is used only inside a play",
                    e.func_span, "in a tactic, take the robot as a parameter (`receiver: robot`) and let the play "
                    "pass `receiver = role(NAME)`")
        return None
    if len(e.args) != 1 or e.args[0].name is not None or not isinstance(e.args[0].value, ast.Name):
        diags.error("E013", "`role` takes the name of one of the play's roles, like `role(shooter)`", e.span,
                    f"roles: {', '.join(sorted(scope.roles))}" if scope.roles else None)
        return None
    name = e.args[0].value.id
    if name not in scope.roles:
        diags.error("E010", f"unknown role `{name}`", e.args[0].value.span,
                    did_you_mean(name, scope.roles) or (f"roles: {', '.join(sorted(scope.roles))}" if scope.roles
                                                        else "declare it with `role NAME = tactic(...)`"))
        return None
    return ROBOT, m.RoleRef(name=name)


def _check_call(e: ast.Call, scope: Scope, diags: Diagnostics) -> Typed | None:
    if e.func == "role" and "role" not in scope.registry.functions:
        return _check_role_ref(e, scope, diags)
    sig = scope.registry.functions.get(e.func)
    if sig is None:
        if e.func in scope.registry.skills:
            diags.error("E015", f"`{e.func}` is a skill; it runs in a state, not inside a condition",
                        e.func_span)
        elif e.func in scope.params:
            diags.error("E015", f"`{e.func}` is a parameter, not a function", e.func_span)
        else:
            diags.error("E010", f"unknown function `{e.func}`", e.func_span,
                        did_you_mean(e.func, scope.registry.functions)
                        or "see docs/skills.md for the predicates")
        for a in e.args:
            check_expr(a.value, scope, diags)
        return None
    given: dict[str, m.Expr] = {}
    ok = True
    positional = True
    for i, a in enumerate(e.args):
        if a.name is None:
            if not positional:
                diags.error("E012", "a positional argument cannot follow a named one", a.span)
                ok = False
                continue
            if i >= len(sig.params):
                diags.error("E012", f"`{e.func}` takes {len(sig.params)} argument(s), got {len(e.args)}",
                            a.span, f"signature: {signature_text(sig.name, sig.params)}")
                ok = False
                continue
            p = sig.params[i]
        else:
            positional = False
            p_opt = sig.param(a.name)
            if p_opt is None:
                diags.error("E012", f"`{e.func}` has no parameter `{a.name}`", a.span,
                            did_you_mean(a.name, [q.name for q in sig.params])
                            or f"signature: {signature_text(sig.name, sig.params)}")
                ok = False
                continue
            p = p_opt
        if p.name in given:
            diags.error("E014", f"argument `{p.name}` given twice", a.span)
            ok = False
            continue
        t = check_expr(a.value, scope, diags)
        if t is None:
            ok = False
            continue
        if not expect_type(p.vtype, t[0], a.value.span, f"argument `{p.name}` of `{e.func}`", diags):
            ok = False
            continue
        if p.whole:
            v = fold(t[1])
            if isinstance(v, float) and v != int(v):
                diags.error("E017", f"argument `{p.name}` of `{e.func}` must be a whole number, got {v:g}",
                            a.value.span, f"write `{e.func}({int(v)})`")
                ok = False
                continue
        given[p.name] = t[1]
    for p in sig.params:
        if p.required and p.name not in given and ok:
            diags.error("E013", f"`{e.func}` needs the argument `{p.name}`", e.span,
                        f"signature: {signature_text(sig.name, sig.params)}")
            ok = False
    if not ok:
        return None
    return sig.rtype, m.Call(func=e.func, args=_defaults(sig, given, scope, diags, e.span))


def expect_type(want: VType, got: VType, span: Span, what: str, diags: Diagnostics) -> bool:
    """Report E015/E016 when ``got`` cannot be used where ``want`` is expected."""
    if want.accepts(got):
        return True
    if want.kind == "scalar" and got.kind == "scalar":
        hint = None
        if got.dim == units.NONE and want.dim in units.DISPLAY_UNIT:
            hint = f"add a unit, like `{1} {units.DISPLAY_UNIT[want.dim][0]}`"
        diags.error("E016", f"{what} must be {want.describe()}, this is {got.describe()}", span, hint)
    else:
        diags.error("E015", f"{what} must be {want.describe()}, this is {got.describe()}", span)
    return False


def _check_binary(e: ast.Binary, scope: Scope, diags: Diagnostics) -> Typed | None:
    lt = check_expr(e.left, scope, diags)
    rt = check_expr(e.right, scope, diags)
    if lt is None or rt is None:
        return None
    a, b = lt[0], rt[0]
    node = m.Binary(op=e.op, left=lt[1], right=rt[1])  # type: ignore[arg-type]
    divisor = fold(rt[1]) if e.op == "/" else None
    if isinstance(divisor, float) and not isinstance(divisor, bool) and divisor == 0.0:
        diags.error("E017", "division by zero", e.right.span)
        return None
    if e.op in "+-":
        if a.kind == "scalar" and b.kind == "scalar":
            if a.dim != b.dim:
                diags.error("E016", f"cannot {'add' if e.op == '+' else 'subtract'} {b.describe()} "
                            f"{'to' if e.op == '+' else 'from'} {a.describe()}", e.span,
                            "both sides of `+`/`-` need the same unit")
                return None
            return a, node
        if POINT.accepts(a) and POINT.accepts(b):
            return POINT, node
        diags.error("E015", f"cannot combine {a.describe()} and {b.describe()} with `{e.op}`", e.span)
        return None
    if a.kind == "scalar" and b.kind == "scalar":
        return VType("scalar", a.dim * b.dim if e.op == "*" else a.dim / b.dim), node
    if e.op == "*" and ((a == NUMBER and POINT.accepts(b)) or (b == NUMBER and POINT.accepts(a))):
        return POINT, node
    if e.op == "/" and POINT.accepts(a) and b == NUMBER:
        return POINT, node
    diags.error("E015", f"cannot combine {a.describe()} and {b.describe()} with `{e.op}`", e.span,
                "points can be scaled by a plain number")
    return None


def _check_compare(e: ast.Compare, scope: Scope, diags: Diagnostics) -> Typed | None:
    lt = check_expr(e.left, scope, diags)
    rt = check_expr(e.right, scope, diags)
    if lt is None or rt is None:
        return None
    a, b = lt[0], rt[0]
    node = m.Compare(op=e.op, left=lt[1], right=rt[1])  # type: ignore[arg-type]
    if a.kind == "scalar" and b.kind == "scalar":
        if a.dim != b.dim and not (_is_zero(e.left) or _is_zero(e.right)):
            hint = None
            if units.NONE in (a.dim, b.dim):
                other = b.dim if a.dim == units.NONE else a.dim
                if other in units.DISPLAY_UNIT:
                    hint = f"add a unit to the number, like `{units.DISPLAY_UNIT[other][0]}`"
            diags.error("E016", f"cannot compare {a.describe()} with {b.describe()}", e.span, hint)
            return None
        return BOOL, node
    if e.op in ("==", "!=") and a == b and a.kind in ("bool", "robot"):
        return BOOL, node
    diags.error("E015", f"cannot compare {a.describe()} with {b.describe()} using `{e.op}`", e.span,
                "compare numbers, or measure first, like `distance(a, b) < 0.2 m`")
    return None


def _is_zero(e: ast.Expr) -> bool:
    return isinstance(e, ast.Number) and e.value == 0.0


def signature_text(name: str, params: Iterable[Param], returns: str | None = None) -> str:
    """``Kick(target: point = opponent_goal, ...)``, as hints and docs/skills.md show signatures."""
    parts = []
    for p in params:
        s = f"{p.name}: {p.type}"
        if p.default is not None:
            s += f" = {p.default}"
        elif p.optional:
            s += " (optional)"
        parts.append(s)
    text = f"{name}({', '.join(parts)})"
    return f"{text} -> {returns}" if returns else text


def default_expr(p: Param, registry: Registry) -> m.Expr:
    """Compile a registry parameter's default (written in the language) into an expression tree."""
    from .parser import parse_expression

    key = (p.name, p.type, p.default)
    cache = _DEFAULTS.setdefault(id(registry), {})
    if key in cache:
        return cache[key]
    diags = Diagnostics()
    tree = parse_expression(p.default or "", f"<default of {p.name}>", diags)
    out = None
    if tree is not None:
        t = check_expr(tree, Scope(registry), diags)
        if t is not None and p.vtype.accepts(t[0]):
            out = t[1]
    if out is None:
        raise ValueError(f"registry: default {p.default!r} of parameter {p.name!r} is not a valid {p.type}")
    cache[key] = out
    return out


_DEFAULTS: dict[int, dict[tuple[str, str, str | None], m.Expr]] = {}


def fold(e: m.Expr, params: dict[str, float | bool | tuple[float, float]] | None = None
         ) -> float | bool | tuple[float, float] | None:
    """Value of a constant expression (numbers, points, parameters given), else None."""
    params = params or {}
    if isinstance(e, m.Num):
        return e.value
    if isinstance(e, m.BoolConst):
        return e.value
    if isinstance(e, m.ParamRef):
        return params.get(e.name)
    if isinstance(e, m.PointExpr):
        x, y = fold(e.x, params), fold(e.y, params)
        if isinstance(x, float) and isinstance(y, float):
            return (x, y)
        return None
    if isinstance(e, m.Unary):
        v = fold(e.operand, params)
        if v is None:
            return None
        if e.op == "not":
            return not v
        if isinstance(v, tuple):
            return (-v[0], -v[1])
        return -v  # type: ignore[operator]
    if isinstance(e, m.Binary):
        a, b = fold(e.left, params), fold(e.right, params)
        if a is None or b is None or isinstance(a, bool) or isinstance(b, bool):
            return None
        try:
            return _arith(e.op, a, b)
        except ZeroDivisionError:
            return None
    return None


def _arith(op: str, a: float | tuple[float, float], b: float | tuple[float, float]
           ) -> float | tuple[float, float]:
    if isinstance(a, tuple) and isinstance(b, tuple):
        return (a[0] + b[0], a[1] + b[1]) if op == "+" else (a[0] - b[0], a[1] - b[1])
    if isinstance(a, tuple):
        assert isinstance(b, float)
        return (a[0] * b, a[1] * b) if op == "*" else (a[0] / b, a[1] / b)
    if isinstance(b, tuple):
        return (a * b[0], a * b[1])
    # only the operator asked for (a table of all four divided by zero whenever b was 0: `1 s + (2 s - 2 s)`
    # did not fold)
    if op == "+":
        return a + b
    if op == "-":
        return a - b
    return a * b if op == "*" else a / b


__all__ = ["Scope", "check_expr", "expect_type", "fold", "default_expr", "signature_text", "TYPE_NAMES",
           "type_name"]
