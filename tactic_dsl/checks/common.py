"""What every construct's checks share: parameters, distributions, skill and tactic arguments, ranges, constants."""

from __future__ import annotations

import math
from dataclasses import replace

from .. import model as m
from .. import syntax as ast
from .. import units
from ..diagnostics import Diagnostics, Span, did_you_mean
from ..exprs import Scope, check_expr, default_expr, expect_type, fold, signature_text
from ..registry import Param, Registry, SkillSig
from ..types import POINT, REGION, TYPE_NAMES, VType
from .use import Symbols, lookup, report_unknown

DURATION = VType("scalar", units.TIME)


ANGLE = VType("scalar", units.ANGLE)


SPEED = VType("scalar", units.SPEED)


LENGTH = VType("scalar", units.LENGTH)


def check_params(params: list[ast.ParamDecl], registry: Registry, diags: Diagnostics) -> tuple[
        list[m.ParamSpec], dict[str, VType]]:
    specs: list[m.ParamSpec] = []
    types: dict[str, VType] = {}
    for p in params:
        if p.name in types:
            diags.error("E011", f"parameter `{p.name}` is declared twice", p.name_span)
            continue
        t = TYPE_NAMES.get(p.type_name)
        if t is None:
            diags.error("E010", f"unknown type `{p.type_name}`", p.type_span,
                        did_you_mean(p.type_name, TYPE_NAMES) or f"types: {', '.join(TYPE_NAMES)}")
            continue
        default = None
        if p.default is not None:
            got = check_expr(p.default, Scope(registry, where="in a parameter default"), diags)
            if got is not None and expect_type(t, got[0], p.default.span, f"default of `{p.name}`", diags):
                default = got[1]
        f = registry.functions.get(p.name)
        if f is not None and f.returns == "bool":  # a condition that silently stops looking at the world
            diags.warning("W106", f"parameter `{p.name}` hides the predicate `{p.name}`: inside this declaration "
                          f"`{p.name}` is the parameter", p.name_span, f"rename the parameter, e.g. `{p.name}_value`")
        types[p.name] = t
        specs.append(m.ParamSpec(name=p.name, type=p.type_name, default=default))
    return specs, types


_DISTS = ("uniform", "normal", "choice")


def check_sample(d: ast.Dist, want: VType, scope: Scope, what: str, diags: Diagnostics, magnitudes: bool = True
                 ) -> m.Sample | None:
    """A distribution drawing values of type ``want``; ``magnitudes``: constant bounds of magnitude
    dimensions must not be negative (skill arguments; memory values may be)."""
    if d.name not in _DISTS:
        diags.error("E010", f"unknown distribution `{d.name}`", d.name_span,
                    did_you_mean(d.name, _DISTS) or "use uniform(a, b), uniform(region), normal(mean, sd) or "
                    "choice(a, b, ...)")
        return None
    typed = [check_expr(a, scope, diags) for a in d.args]
    if any(t is None for t in typed):
        return None
    ts = [t for t in typed if t is not None]
    if d.name == "uniform" and len(ts) == 1:
        if ts[0][0] != REGION:
            diags.error("E015", f"uniform with one argument samples a region, this is {ts[0][0].describe()}",
                        d.args[0].span, "write `uniform(low, high)` for numbers, "
                        "`uniform(opponent_goal_mouth)` for a place")
            return None
        if not want.accepts(POINT):
            diags.error("E015", f"{what} must be {want.describe()}, but uniform(region) gives a point",
                        d.span)
            return None
        return m.Sample(dist="uniform_in", args=[ts[0][1]])
    if d.name in ("uniform", "normal"):
        if len(ts) != 2:
            form = "uniform(low, high) or uniform(region)" if d.name == "uniform" else "normal(mean, sd)"
            diags.error("E013", f"`{d.name}` takes 2 arguments, got {len(ts)}", d.span, f"write {form}")
            return None
        (ta, ea), (tb, eb) = ts
        if d.name == "uniform":
            for node, t, ex in ((d.args[0], ta, ea), (d.args[1], tb, eb)):
                if not expect_type(want, t, node.span, f"bound of {what}", diags):
                    return None
                if magnitudes and not non_negative(want, ex, node.span, f"bound of {what}", diags):
                    return None
            lo, hi = fold(ea), fold(eb)
            if isinstance(lo, float) and isinstance(hi, float) and lo > hi:
                lo_s, hi_s = units.format_quantity(lo, want.dim), units.format_quantity(hi, want.dim)
                diags.error("E017", f"uniform(low, high) needs low <= high, here {lo_s} > {hi_s}", d.span,
                            "swap the bounds")
                return None
        else:
            if not expect_type(want, ta, d.args[0].span, f"mean of {what}", diags):
                return None
            sd_want = LENGTH if want.kind == "point" else want
            if not expect_type(sd_want, tb, d.args[1].span, "standard deviation", diags):
                return None
            sd = fold(eb)
            if isinstance(sd, float) and sd < 0:
                diags.error("E017", "a standard deviation cannot be negative", d.args[1].span)
                return None
        return m.Sample(dist=d.name, args=[ea, eb])  # type: ignore[arg-type]
    if not ts:
        diags.error("E013", "`choice` needs at least one option", d.span, "write choice(a, b, ...)")
        return None
    for node, (t, _) in zip(d.args, ts, strict=True):
        if not expect_type(want, t, node.span, f"option of {what}", diags):
            return None
    return m.Sample(dist="choice", args=[e for _, e in ts])


def check_skill_args(sig: SkillSig, args: list[ast.Arg], scope: Scope, call_span: Span, diags: Diagnostics,
                     base: dict[str, m.Value | m.Sample] | None = None, require: bool = True,
                     ) -> dict[str, m.Value | m.Sample] | None:
    """Check named arguments against a skill signature; returns given arguments (base overridden)."""
    got: dict[str, m.Value | m.Sample] = dict(base or {})
    given_here: set[str] = set()
    ok = True
    for a in args:
        p = sig.param(a.name)
        if p is None:
            diags.error("E012", f"`{sig.name}` has no parameter `{a.name}`", a.name_span,
                        did_you_mean(a.name, [q.name for q in sig.params])
                        or f"signature: {signature_text(sig.name, sig.params)}")
            ok = False
            continue
        if a.name in given_here:
            diags.error("E014", f"argument `{a.name}` given twice", a.name_span, "keep one of them")
            ok = False
            continue
        given_here.add(a.name)
        if a.sampled:
            assert isinstance(a.value, ast.Dist)
            if not p.sampled:
                diags.error("E015", f"`{a.name}` of `{sig.name}` cannot be sampled", a.span,
                            f"give a value: `{a.name} = ...`")
                ok = False
                continue
            s = check_sample(a.value, p.vtype, scope, f"`{a.name}`", diags)
            if s is None or not all(in_range(p, x, sp, f"a value of `{a.name}`", scope.registry, diags)
                                    for x, sp in _sample_values(s, a.value)):
                ok = False
                continue
            got[a.name] = s
        else:
            assert isinstance(a.value, ast.Expr)
            t = check_expr(a.value, scope, diags)
            what = f"`{a.name}` of `{sig.name}`"
            if t is None or not expect_type(p.vtype, t[0], a.value.span, what, diags):
                ok = False
                continue
            if not non_negative(p.vtype, t[1], a.value.span, what, diags):
                ok = False
                continue
            if not in_range(p, t[1], a.value.span, what, scope.registry, diags):
                ok = False
                continue
            got[a.name] = m.Value(expr=t[1])
    if require:
        missing = [p.name for p in sig.params if p.required and p.name not in got]
        if missing and ok:
            diags.error("E013", f"`{sig.name}` needs {', '.join(f'`{n}`' for n in missing)}", call_span,
                        f"signature: {signature_text(sig.name, sig.params)}")
            ok = False
    return got if ok else None


# Skill parameters of these dimensions are magnitudes (speeds, durations, distances, tolerances).
MAGNITUDES = (units.LENGTH, units.TIME, units.SPEED, units.ACCEL, units.ANGULAR_SPEED, units.ANGULAR_ACCEL)


def _sample_values(s: m.Sample, d: ast.Dist) -> list[tuple[m.Expr, Span]]:
    """The constants a sample can reach at its extremes: uniform's bounds, choice's options."""
    if s.dist in ("uniform", "choice"):
        return list(zip(s.args, [a.span for a in d.args], strict=False))
    return []


def in_range(p: Param, e: m.Expr, span: Span, what: str, registry: Registry, diags: Diagnostics) -> bool:
    """A constant argument inside the parameter's registry range (``Param.min`` / ``Param.max``), else E017."""
    if p.min is None and p.max is None:
        return True
    v = fold(e)
    if not isinstance(v, float) or isinstance(v, bool):
        return True
    dim = p.vtype.dim
    for bound, bad, word in ((p.min, lambda b: v < b - 1e-12, "at least"), (p.max, lambda b: v > b + 1e-12,
                                                                          "at most")):
        if bound is None:
            continue
        b = fold(default_expr(replace(p, default=bound), registry))
        if isinstance(b, float) and bad(b):
            diags.error("E017", f"{what} is {units.format_quantity(v, dim)}, but it is {word} "
                        f"{units.format_quantity(b, dim)}", span,
                        f"`{p.name}` ranges {_range_text(p)} (docs/skills.md)")
            return False
    return True


def _range_text(p: Param) -> str:
    if p.min is not None and p.max is not None:
        return f"from {p.min} to {p.max}"
    return f"up to {p.max}" if p.max is not None else f"from {p.min}"


def non_negative(want: VType, e: m.Expr, span: Span, what: str, diags: Diagnostics) -> bool:
    """A constant magnitude given to a skill must not be negative (E017)."""
    if want.kind != "scalar" or want.dim not in MAGNITUDES:
        return True
    v = fold(e)
    if isinstance(v, float) and not isinstance(v, bool) and v < 0:
        diags.error("E017", f"{what} cannot be negative ({units.format_quantity(v, want.dim)})", span,
                    f"{want.describe()} here is a magnitude: write a value >= 0")
        return False
    return True


def complete_call(sig: SkillSig, given: dict[str, m.Value | m.Sample], registry: Registry, alias: str | None
                  ) -> m.SkillCall:
    """Fill defaults so the runtime needs no registry lookup for them."""
    args: dict[str, m.Value | m.Sample | None] = {}
    for p in sig.params:
        if p.name in given:
            args[p.name] = given[p.name]
        elif p.default is not None:
            args[p.name] = m.Value(expr=default_expr(p, registry))
        else:
            args[p.name] = None
    return m.SkillCall(skill=sig.name, alias=alias, args=args)  # type: ignore[arg-type]


def name_nodes(e: ast.Expr, word: str) -> list[ast.Name]:
    out, stack = [], [e]
    while stack:
        n = stack.pop()
        if isinstance(n, ast.Name) and n.id == word:
            out.append(n)
        stack.extend(ast_children(n))
    return out


def done_nodes(e: ast.Expr) -> list[ast.DoneLit]:
    """The `done` literals in a condition (iteratively: conditions can be deep)."""
    out, stack = [], [e]
    while stack:
        n = stack.pop()
        if isinstance(n, ast.DoneLit):
            out.append(n)
        elif isinstance(n, ast.Logic):
            stack.extend(n.operands)
        elif isinstance(n, ast.Unary | ast.Binary | ast.Compare):
            stack.extend([n.operand] if isinstance(n, ast.Unary) else [n.left, n.right])
        elif isinstance(n, ast.Call):
            stack.extend(a.value for a in n.args)
        elif isinstance(n, ast.PointLit):
            stack.extend([n.x, n.y])
    return out


def source_text(e: ast.Expr, source: str) -> str:
    return " ".join(source[e.span.start:e.span.end].split())


def check_tactic_args(file: str, tactic_name: str, tspan: Span, args: list[ast.Arg], scope: Scope,
                      sym: Symbols, registry: Registry, diags: Diagnostics,
                      what: str = "tactic") -> dict[str, m.Expr] | None:
    decl = lookup(sym.tactics, tactic_name, file, sym)  # type: ignore[arg-type]
    if decl is None:
        report_unknown("tactic", sym.tactics, tactic_name, tspan, file, sym, diags,  # type: ignore[arg-type]
                       "declare it with `tactic NAME { ... }`")
        return None
    assert isinstance(decl, ast.TacticDecl)
    ptypes = {p.name: TYPE_NAMES.get(p.type_name) for p in decl.params}
    out: dict[str, m.Expr] = {}
    ok = True
    for a in args:
        if a.name not in ptypes:
            diags.error("E012", f"tactic `{tactic_name}` has no parameter `{a.name}`", a.name_span,
                        did_you_mean(a.name, ptypes) or (
                            "parameters: " + ", ".join(ptypes) if ptypes else "it takes no parameters"))
            ok = False
            continue
        if a.name in out:
            diags.error("E014", f"argument `{a.name}` given twice", a.name_span)
            ok = False
            continue
        if a.sampled:
            diags.error("E015", "a tactic's arguments are values, not distributions", a.span,
                        "sample inside the tactic's states instead")
            ok = False
            continue
        assert isinstance(a.value, ast.Expr)
        t = check_expr(a.value, scope, diags)
        want = ptypes[a.name]
        if t is None or want is None or not expect_type(want, t[0], a.value.span, f"`{a.name}`", diags):
            ok = False
            continue
        out[a.name] = t[1]
    for p in decl.params:
        if p.default is None and p.name not in out and ok:
            diags.error("E013", f"tactic `{tactic_name}` needs the argument `{p.name}`", tspan)
            ok = False
    return out if ok else None


def constant(e: ast.Expr, want: VType, what: str, registry: Registry, diags: Diagnostics
             ) -> float | tuple[float, float] | None:
    t = check_expr(e, Scope(registry, where="in a scene's placement"), diags)
    if t is None or not expect_type(want, t[0], e.span, what, diags):
        return None
    v = fold(t[1])
    if v is None or isinstance(v, bool):
        diags.error("E042", f"{what} must be a constant", e.span,
                    "write numbers with units, like `(1 m, 0 m)`")
        return None
    finite = all(math.isfinite(c) for c in v) if isinstance(v, tuple) else math.isfinite(v)
    if not finite:
        diags.error("E017", f"{what} is not a finite number", e.span)
        return None
    return v


def ast_children(e: ast.Expr) -> list[ast.Expr]:
    if isinstance(e, ast.Logic):
        return list(e.operands)
    if isinstance(e, ast.Unary):
        return [e.operand]
    if isinstance(e, ast.Binary | ast.Compare):
        return [e.left, e.right]
    if isinstance(e, ast.Call):
        return [a.value for a in e.args]
    if isinstance(e, ast.PointLit):
        return [e.x, e.y]
    return []
