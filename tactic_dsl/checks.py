"""Check passes over the syntax tree, each a plain function; together they produce the compiled model.

Order (see ``compiler.compile_loaded``): collect names -> check and lower skills, tactics, plays,
scenes -> graph checks on the lowered tactics. Every pass appends to the same Diagnostics and goes on.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import field, replace
from pathlib import Path

from . import model as m
from . import syntax as ast
from . import units
from .diagnostics import Diagnostics, Span, did_you_mean
from .exprs import NamedCondition, Scope, check_expr, default_expr, expect_type, fold, signature_text
from .loader import Loaded
from .records import record
from .registry import Param, Registry, SkillSig
from .types import BOOL, NUMBER, POINT, REGION, TYPE_NAMES, VType, type_name

DURATION = VType("scalar", units.TIME)
ANGLE = VType("scalar", units.ANGLE)
SPEED = VType("scalar", units.SPEED)
LENGTH = VType("scalar", units.LENGTH)


@record
class Symbols:
    """Every declaration of the loaded files, and which file may see which (docs/language.md, "Namespaces").

    Each file has its own namespace: it sees its own declarations and those of the files it uses
    (transitively); a name declared in two files that one file both sees is written qualified there,
    ``STEM.NAME`` (the declaring file's name without its extension). The tables are keyed by the name in the
    compiled library: the plain name when one file of the run declares it, else ``STEM.NAME`` (``FILE:NAME``
    when two such files share their stem too)."""

    skills: dict[str, tuple[str, ast.SkillDef]] = field(default_factory=dict)
    tactics: dict[str, tuple[str, ast.TacticDecl]] = field(default_factory=dict)
    plays: dict[str, tuple[str, ast.PlayDecl]] = field(default_factory=dict)
    scenes: dict[str, tuple[str, ast.SceneDecl]] = field(default_factory=dict)
    visible: dict[str, set[str]] = field(default_factory=dict)  # file -> files whose names it sees
    # kind -> declared name -> [(file, key)]
    index: dict[str, dict[str, list[tuple[str, str]]]] = field(default_factory=dict)

    def kind_of(self, table: object) -> str:
        return next(k for k in ("skill", "tactic", "play", "scene") if getattr(self, k + "s") is table)

    def candidates(self, kind: str, written: str, file: str) -> list[tuple[str, str]]:
        """The (file, key) declarations the name ``written`` can mean in ``file``: its own declaration if it
        has one, else those of the files it sees (one: resolved; several: ambiguous)."""
        table = self.index.get(kind, {})
        seen = self.visible.get(file, {file})
        if "." in written:
            stem, name = written.split(".", 1)
            return [(f, k) for f, k in table.get(name, []) if f in seen and _stem(f) == stem]
        hits = table.get(written, [])
        own = [(f, k) for f, k in hits if f == file]
        return own or [(f, k) for f, k in hits if f in seen]

    def resolve(self, kind: str, written: str, file: str) -> str | None:
        """The library key of the declaration ``written`` means in ``file``, or None (unknown or ambiguous)."""
        c = self.candidates(kind, written, file)
        return c[0][1] if len(c) == 1 else None


def _stem(file: str) -> str:
    import os

    return os.path.splitext(os.path.basename(file))[0]


def collect_names(loaded: Loaded, diags: Diagnostics) -> Symbols:
    """Pass 1: gather declarations, each file its own namespace; a name declared twice in one file is E011.
    Names declared in several files get qualified library keys (``STEM.NAME``)."""
    sym = Symbols()
    found: dict[str, list[tuple[str, str, object]]] = {}  # kind -> (name, file, decl) in load order
    for file, mod in loaded.modules.items():
        for kind, items in (("skill", mod.skills), ("tactic", mod.tactics), ("play", mod.plays),
                            ("scene", mod.scenes)):
            seen: dict[str, Span] = {}
            for it in items:
                name, span = it.name, it.name_span
                if name in seen:
                    prev = seen[name]
                    diags.error("E011", f"`{name}` is declared twice (first at {file}:{prev.line}:{prev.column})",
                                span, "rename one of them")
                    continue
                seen[name] = span
                found.setdefault(kind, []).append((name, file, it))
    for kind, decls in found.items():
        files_of: dict[str, list[str]] = {}
        for name, file, _ in decls:
            files_of.setdefault(name, []).append(file)
        table = getattr(sym, kind + "s")
        index = sym.index.setdefault(kind, {})
        for name, file, decl in decls:
            files = files_of[name]
            if len(files) == 1:
                key = name
            elif sum(1 for f in files if _stem(f) == _stem(file)) == 1:
                key = f"{_stem(file)}.{name}"
            else:
                key = f"{file}:{name}"
            table[key] = (file, decl)
            index.setdefault(name, []).append((file, key))
    for file in loaded.modules:
        vis, stack = {file}, [file]
        while stack:
            for dep in loaded.imports.get(stack.pop(), []):
                if dep not in vis:
                    vis.add(dep)
                    stack.append(dep)
        sym.visible[file] = vis
    return sym


def _lookup(table: dict[str, tuple[str, object]], name: str, file: str, sym: Symbols) -> object | None:
    key = sym.resolve(sym.kind_of(table), name, file)
    return None if key is None else table[key][1]


def _key(table: dict[str, tuple[str, object]], name: str, file: str, sym: Symbols) -> str:
    """The library key of a name that ``_lookup`` found."""
    key = sym.resolve(sym.kind_of(table), name, file)
    assert key is not None
    return key


def _unknown(what: str, table: dict[str, tuple[str, object]], name: str, span: Span, file: str, sym: Symbols,
             diags: Diagnostics, fallback: str) -> None:
    """A name ``_lookup`` did not find: E052 when several files this one sees declare it, else E010."""
    kind = sym.kind_of(table)
    cands = sym.candidates(kind, name, file)
    if len(cands) > 1:
        plain = name.split(".", 1)[-1]
        files = sorted(f for f, _ in cands)
        diags.error("E052", f"`{name}` is declared in {' and '.join(files)}, which this file both uses", span,
                    "say which one: " + " or ".join(f"`{_stem(f)}.{plain}`" for f in files)
                    if len({_stem(f) for f in files}) == len(files) else "rename one of them")
        return
    shown = sorted({n for n in sym.index.get(kind, {}) if sym.resolve(kind, n, file) is not None})
    diags.error("E010", f"unknown {what} `{name}`", span, _not_visible_hint(table, name, file, sym)
                or did_you_mean(name, shown) or fallback)


def _not_visible_hint(table: dict[str, tuple[str, object]], name: str, file: str, sym: Symbols) -> str | None:
    kind = sym.kind_of(table)
    hits = sym.index.get(kind, {}).get(name.split(".", 1)[-1], [])
    seen = sym.visible.get(file, {file})
    if hits and not any(f in seen for f, _ in hits):
        return f'it is declared in {hits[0][0]}: add `use "{_rel(file, hits[0][0])}"` at the top of this file'
    return None


def _rel(frm: str, to: str) -> str:
    import os

    return os.path.relpath(to, os.path.dirname(frm) or ".")


# ---- parameters and arguments -------------------------------------------------------------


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
                if magnitudes and not _non_negative(want, ex, node.span, f"bound of {what}", diags):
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
            if not _non_negative(p.vtype, t[1], a.value.span, what, diags):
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
_MAGNITUDES = (units.LENGTH, units.TIME, units.SPEED, units.ACCEL, units.ANGULAR_SPEED, units.ANGULAR_ACCEL)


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


def _non_negative(want: VType, e: m.Expr, span: Span, what: str, diags: Diagnostics) -> bool:
    """A constant magnitude given to a skill must not be negative (E017)."""
    if want.kind != "scalar" or want.dim not in _MAGNITUDES:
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


# ---- skills (aliases) ---------------------------------------------------------------------


@record
class SkillAlias:
    sig: SkillSig
    args: dict[str, m.Value | m.Sample]


def check_skill_defs(sym: Symbols, registry: Registry, diags: Diagnostics) -> dict[str, SkillAlias]:
    out: dict[str, SkillAlias] = {}
    for name, (_file, sd) in sym.skills.items():
        if sd.name in registry.skills:
            diags.error("E011", f"`{name}` is already a primitive skill", sd.name_span, "choose another name")
            continue
        sig = registry.skills.get(sd.primitive)
        if sig is None:
            diags.error("E010", f"unknown skill `{sd.primitive}`", sd.primitive_span,
                        did_you_mean(sd.primitive, registry.skills)
                        or "a configured skill is built from a primitive skill (see docs/skills.md)")
            continue
        args = check_skill_args(sig, sd.args, Scope(registry, where="in a skill definition"), sd.span, diags,
                                require=False)
        if args is not None:
            out[name] = SkillAlias(sig, args)
    return out


# ---- tactics ---------------------------------------------------------------------------------


class _Memory:
    """The memory of a tactic being checked: its slots (name, type) in the order declared."""

    def __init__(self) -> None:
        self.slots: list[m.MemorySlot] = []
        self.by_name: dict[str, tuple[VType, int]] = {}
        self.first: dict[str, Span] = {}

    def declare(self, name: str, vt: VType, span: Span | None) -> int:
        if name in self.by_name:
            return self.by_name[name][1]
        slot = len(self.slots)
        self.slots.append(m.MemorySlot(name=name, type=type_name(vt)))
        self.by_name[name] = (vt, slot)
        if span is not None:
            self.first[name] = span
        return slot


def _let_type(let: ast.LetDecl, scope: Scope) -> VType | None:
    """The type a `let` gives its name (checked quietly: the real check reports)."""
    quiet = Diagnostics()
    sc = replace(scope, reads=None)
    if not let.sampled:
        assert isinstance(let.value, ast.Expr)
        t = check_expr(let.value, sc, quiet)
        return t[0] if t is not None else None
    assert isinstance(let.value, ast.Dist)
    d = let.value
    if not d.args:
        return None
    t = check_expr(d.args[0], sc, quiet)
    if t is None:
        return None
    if d.name == "uniform" and len(d.args) == 1:
        return POINT if t[0] == REGION else None
    if d.name in ("uniform", "normal"):
        return POINT if t[0].kind in ("point", "robot", "region") else t[0]
    return t[0]


def _check_let(let: ast.LetDecl, scope: Scope, mem: _Memory, diags: Diagnostics) -> m.Let | None:
    """A `let`: its value checked against the type of its name (declared by the name's first `let`)."""
    if let.name not in mem.by_name:  # its type needed a memory value declared further down
        vt0 = _let_type(let, scope)
        if vt0 is None:  # the value has errors of its own: report them
            if isinstance(let.value, ast.Expr):
                check_expr(let.value, scope, diags)
            elif not let.value.args:  # `uniform()`, `choice()`: the distribution says what it needs
                check_sample(let.value, NUMBER, scope, f"memory value `{let.name}`", diags, magnitudes=False)
            else:
                for a in let.value.args:
                    check_expr(a, scope, diags)
            return None
        mem.declare(let.name, vt0, let.name_span)
    vt, slot = mem.by_name[let.name]
    what = f"memory value `{let.name}`"
    value: m.Value | m.Sample | None = None
    if let.sampled:
        assert isinstance(let.value, ast.Dist)
        value = check_sample(let.value, vt, scope, what, diags, magnitudes=False)
    else:
        assert isinstance(let.value, ast.Expr)
        t = check_expr(let.value, scope, diags)
        if t is not None:
            if not vt.accepts(t[0]) or (vt.kind == "point" and t[0].kind != "point"):
                first = mem.first.get(let.name)
                where = f" (from its first `let`, line {first.line})" if first is not None else ""
                diags.error("E015", f"{what} is {vt.describe()}{where}, this is {t[0].describe()}",
                            let.value.span, "a memory value keeps the type of its first `let`")
            else:
                value = m.Value(expr=t[1])
    if value is None:
        return None
    return m.Let(slot=slot, name=let.name, value=value, line=let.span.line)


def _subtactic_children(decl: ast.TacticDecl, file: str, sym: Symbols, aliases: dict[str, SkillAlias],
                        registry: Registry) -> list[tuple[ast.StateDecl, str]]:
    """(state, tactic) of each state of ``decl`` that runs a tactic (a name that is not a skill)."""
    out = []
    for st in decl.states:
        if st.skill in registry.skills or _lookup(sym.skills, st.skill, file, sym):  # type: ignore[arg-type]
            continue
        if _lookup(sym.tactics, st.skill, file, sym) is not None:  # type: ignore[arg-type]
            out.append((st, _key(sym.tactics, st.skill, file, sym)))  # type: ignore[arg-type]
    return out


def _recursion(t: ast.TacticDecl, file: str, sym: Symbols, aliases: dict[str, SkillAlias], registry: Registry
               ) -> tuple[ast.StateDecl, list[str]] | None:
    """A state of ``t`` whose tactic runs ``t`` again (directly or through others), with the chain of names."""
    me = sym.resolve("tactic", t.name, file) or t.name  # its library key (checks.Symbols)
    for st, child in _subtactic_children(t, file, sym, aliases, registry):
        seen: set[str] = set()
        stack: list[tuple[str, list[str]]] = [(child, [t.name, child])]
        while stack:
            name, chain = stack.pop()
            if name == me:
                return st, chain
            if name in seen or name not in sym.tactics:
                continue
            seen.add(name)
            cfile, cdecl = sym.tactics[name]
            for _, grand in _subtactic_children(cdecl, cfile, sym, aliases, registry):
                stack.append((grand, [*chain, grand]))
    return None


def check_tactic(file: str, source: str, t: ast.TacticDecl, sym: Symbols, aliases: dict[str, SkillAlias],
                 registry: Registry, diags: Diagnostics) -> m.Tactic | None:
    n_errors = len(diags.errors)
    params, ptypes = check_params(t.params, registry, diags)
    names: dict[str, Span] = {}
    declared: list[tuple[str, Span]] = [(s.name, s.name_span) for s in t.states]
    declared += [(s.name, s.name_span) for s in t.terminals]
    for name, name_span in declared:
        if name in names:
            prev = names[name]
            diags.error("E011", f"state `{name}` is declared twice (first at line {prev.line})", name_span,
                        "rename one of them")
        else:
            names[name] = name_span
    if not t.starts:
        diags.error("E030", f"tactic `{t.name}` has no start state", t.name_span,
                    f"add `start {t.states[0].name}`" if t.states else "add a state and `start NAME`")
    for extra in t.starts[1:]:
        diags.error("E032", "a tactic has one start state", extra.span, "remove all but one `start` line")
    start = t.starts[0].name if t.starts else ""
    if t.starts and start not in names:
        diags.error("E031", f"start state `{start}` is not a state of `{t.name}`", t.starts[0].span,
                    did_you_mean(start, names) or "declare it with `state NAME = Skill(...)`")
    rec = _recursion(t, file, sym, aliases, registry)
    if rec is not None:
        diags.error("E061", f"tactic `{t.name}` runs itself: {' -> '.join(rec[1])}", rec[0].skill_span,
                    "a state may run another tactic, but no tactic may (through others) run itself")
    # memory: every name is declared by its first `let` (tactic level first, then the states in order)
    mem = _Memory()
    base = Scope(registry, ptypes, where="in a skill argument", memory=mem.by_name)
    for let in [*t.lets, *(x for st in t.states for x in st.lets)]:
        if let.name in mem.by_name:
            continue
        if let.name in ptypes:
            diags.error("E011", f"`{let.name}` is a parameter of `{t.name}`; memory needs another name",
                        let.name_span, "rename the memory value")
            continue
        vt = _let_type(let, base)
        if vt is not None:
            mem.declare(let.name, vt, let.name_span)
            f = registry.functions.get(let.name)
            if f is not None and f.returns == "bool":
                diags.warning("W106", f"memory value `{let.name}` hides the predicate `{let.name}`: in this "
                              f"tactic `{let.name}` is the memory value", let.name_span,
                              f"rename it, e.g. `{let.name}_value`")
    tries_slots: dict[str, int] = {}
    for st in t.states:
        if any(c.kind == "tries" for c in st.clauses):
            tries_slots[st.name] = mem.declare(f"tries of {st.name}", NUMBER, None)
    timeout = None
    timeout_slot = None
    for extra_t in t.timeouts[1:]:
        diags.error("E063", "a tactic has one timeout", extra_t.span, "keep one `timeout` line")
    if t.timeouts:
        timeout_slot = mem.declare("timeout start", DURATION, None)
    # named conditions, in the order written (each sees the ones above it)
    conditions: dict[str, NamedCondition] = {}
    for cd in t.conditions:
        if cd.name in conditions or cd.name in ptypes or cd.name in mem.by_name:
            diags.error("E011", f"`{cd.name}` is already a name in `{t.name}`", cd.name_span,
                        "rename the condition")
            continue
        reads: list[tuple[int, Span]] = []
        csc = Scope(registry, ptypes, allow_done=True, where="in a condition", memory=mem.by_name,
                    conditions=dict(conditions), reads=reads)
        ct = check_expr(cd.expr, csc, diags)
        if ct is None:
            continue
        if ct[0] != BOOL:
            diags.error("E015", f"a named condition is a condition, this is {ct[0].describe()}", cd.expr.span,
                        "compare it, like `... < 0.5 m`")
            continue
        conditions[cd.name] = NamedCondition(ct[1], bool(_done_nodes(cd.expr)), sorted({r for r, _ in reads}),
                                             cd.span)
        f = registry.functions.get(cd.name)
        if f is not None and f.returns == "bool":
            diags.warning("W106", f"condition `{cd.name}` hides the predicate `{cd.name}`", cd.name_span,
                          f"rename it, e.g. `{cd.name}_now`")
    base = replace(base, conditions=conditions)
    # tactic-level lets, in order: each reads only what the ones before it set
    tactic_lets: list[m.Let] = []
    assigned: set[int] = set()
    for let in t.lets:
        reads = []
        lt = _check_let(let, replace(base, where="in a `let`", reads=reads), mem, diags)
        for slot, span in reads:
            if slot not in assigned:
                _unset(mem, slot, span, "when the tactic starts", diags)
        if lt is not None:
            tactic_lets.append(lt)
            assigned.add(lt.slot)
    for slot in tries_slots.values():
        tactic_lets.append(m.Let(slot=slot, name=mem.slots[slot].name, value=m.Value(expr=m.Num(value=0.0))))
        assigned.add(slot)
    if t.timeouts:
        to = t.timeouts[0]
        assert timeout_slot is not None
        tactic_lets.append(m.Let(slot=timeout_slot, name="timeout start", value=m.Value(expr=m.Call(func="time")),
                                 line=to.span.line))
        assigned.add(timeout_slot)
        tt = check_expr(to.after, Scope(registry, ptypes, where="in a timeout"), diags)
        terminals = {x.name for x in t.terminals}
        if to.target not in names:
            diags.error("E010", f"unknown state `{to.target}`", to.target_span,
                        did_you_mean(to.target, names) or "declare it with `failure state NAME`")
        elif to.target not in terminals:
            diags.error("E063", f"the timeout leads to `{to.target}`, which is not a success or failure state",
                        to.target_span, "a timeout ends the tactic: lead it to a `failure state` (or `success "
                        "state`)")
        elif tt is not None and expect_type(DURATION, tt[0], to.after.span, "`timeout`", diags) and \
                _non_negative(DURATION, tt[1], to.after.span, "the time of `timeout`", diags):
            timeout = m.Timeout(after=tt[1], target=to.target, slot=timeout_slot,
                                text=f"timeout {source_text(to.after, source)}", line=to.span.line)
    states: list[m.State] = []
    flows: dict[str, _Flow] = {}
    for st in t.states:
        state, flow = _check_state(file, source, st, names, base, params, sym, aliases, registry, mem,
                                   tries_slots.get(st.name), diags)
        states.append(state)
        flows[st.name] = flow
    for term in t.terminals:
        states.append(m.State(name=term.name, kind=term.kind, line=term.span.line))  # type: ignore[arg-type]
    _check_memory_flow(start, states, flows, assigned, mem, diags)
    if len(diags.errors) > n_errors:
        return None
    tactic = m.Tactic(name=t.name, params=params, start=start, states=states, memory=mem.slots, lets=tactic_lets,
                      timeout=timeout, file=file, line=t.span.line)
    graph_checks(tactic, t, diags, registry)
    return tactic


def _unset(mem: _Memory, slot: int, span: Span, when: str, diags: Diagnostics) -> None:
    name = mem.slots[slot].name
    diags.error("E060", f"memory value `{name}` may be read before it is set ({when})", span,
                f"give it a first value at the top of the tactic (`let {name} = ...`), or set it in every state "
                "that leads here")


@record
class _Flow:
    """What a state does with memory: the reads of each of its `let`s, the slots they set, and the reads of
    its arguments and clauses."""

    let_reads: list[list[tuple[int, Span]]] = field(default_factory=list)
    sets: list[int] = field(default_factory=list)
    reads: list[tuple[int, Span]] = field(default_factory=list)


def _check_memory_flow(start: str, states: list[m.State], flows: dict[str, _Flow], initial: set[int],
                       mem: _Memory, diags: Diagnostics) -> None:
    """E060: a memory value read in a state must be set on every path to it (by the tactic's `let`s or by
    the `let`s of the states on the way, the state's own included)."""
    everything = set(range(len(mem.slots)))
    preds: dict[str, set[str]] = {s.name: set() for s in states}
    for s in states:
        for c in s.clauses:
            for b in c.branches:
                if b.target in preds:
                    preds[b.target].add(s.name)
    out: dict[str, set[int]] = {s.name: set(everything) for s in states}
    into: dict[str, set[int]] = {}
    changed = True
    while changed:
        changed = False
        for s in states:
            ins = set(initial) if s.name == start else set(everything)
            for p in preds[s.name]:
                ins &= out[p]
            if s.name != start and not preds[s.name]:
                ins = set(everything)  # unreachable: W100 says so
            into[s.name] = ins
            new = ins | set(flows[s.name].sets if s.name in flows else [])
            if new != out[s.name]:
                out[s.name], changed = new, True
    for s in states:
        flow = flows.get(s.name)
        if flow is None:
            continue
        have = set(into[s.name])
        reported: set[int] = set()
        for reads, slot in zip(flow.let_reads, flow.sets, strict=True):
            for r, span in reads:
                if r not in have and r not in reported:
                    reported.add(r)
                    _unset(mem, r, span, f"on entry to `{s.name}`", diags)
            have.add(slot)
        for r, span in flow.reads:
            if r not in have and r not in reported:
                reported.add(r)
                _unset(mem, r, span, f"in state `{s.name}`", diags)


def _check_state(file: str, source: str, st: ast.StateDecl, names: dict[str, Span], base: Scope,
                 params: list[m.ParamSpec], sym: Symbols, aliases: dict[str, SkillAlias], registry: Registry,
                 mem: _Memory, tries_slot: int | None, diags: Diagnostics) -> tuple[m.State, _Flow]:
    flow = _Flow()
    lets: list[m.Let] = []
    if tries_slot is not None:  # `after N tries`: count the entries first
        lets.append(m.Let(slot=tries_slot, name=mem.slots[tries_slot].name, value=m.Value(expr=m.Binary(
            op="+", left=m.MemRef(name=mem.slots[tries_slot].name, slot=tries_slot), right=m.Num(value=1.0)))))
        flow.let_reads.append([])
        flow.sets.append(tries_slot)
    for let in st.lets:
        reads: list[tuple[int, Span]] = []
        lt = _check_let(let, replace(base, where="in a `let`", reads=reads), mem, diags)
        if lt is not None:
            lets.append(lt)
            flow.let_reads.append(reads)
            flow.sets.append(lt.slot)
    scope = replace(base, allow_done=False, where="in a skill argument", reads=flow.reads)
    call = None
    sub = None
    skill_key = sym.resolve("skill", st.skill, file)
    alias = aliases.get(skill_key) if skill_key is not None else None
    sig = registry.skills.get(st.skill) or (alias.sig if alias else None)
    child = _lookup(sym.tactics, st.skill, file, sym) if sig is None else None  # type: ignore[arg-type]
    if isinstance(child, ast.TacticDecl):
        args = check_tactic_args(file, st.skill, st.skill_span, st.args,
                                 replace(scope, where="in a sub-tactic's arguments",
                                         no_memory="in a sub-tactic's arguments (they are bound once)"),
                                 sym, registry, diags)
        if args is not None:
            sub = m.SubTactic(tactic=_key(sym.tactics, st.skill, file, sym), args=args)  # type: ignore[arg-type]
    elif sig is None:
        if st.skill in registry.functions:
            hint = f"`{st.skill}` is a predicate or quantity; states run skills (or tactics)"
        else:
            hint = (_not_visible_hint(sym.skills, st.skill, file, sym)  # type: ignore[arg-type]
                    or _not_visible_hint(sym.tactics, st.skill, file, sym)  # type: ignore[arg-type]
                    or did_you_mean(st.skill, list(registry.skills) + list(aliases) + list(sym.tactics))
                    or "see docs/skills.md")
        diags.error("E010", f"unknown skill `{st.skill}`", st.skill_span, hint)
    else:
        got = check_skill_args(sig, st.args, scope, st.skill_span, diags, base=alias.args if alias else None)
        if got is not None:
            call = complete_call(sig, got, registry, st.skill if alias else None)
    clauses = []
    cscope = replace(base, allow_done=True, where="here", reads=flow.reads, outcomes=isinstance(child, ast.TacticDecl))
    defaults = {p.name: fold(p.default) for p in params if p.default is not None}
    never_done = sig is not None and not sig.finishes
    ends = {x.kind for x in child.terminals} if isinstance(child, ast.TacticDecl) else set()
    for c in st.clauses:
        if never_done and c.condition is not None:
            for d in _done_nodes(c.condition):
                diags.warning("W104", f"`done` never holds here: `{sig.name}` never finishes"  # type: ignore[union-attr]
                              , d.span, "use a condition on the world (like `has_ball`), `after 2 s`, or "
                              "`stay` if the state should run the skill for good")
        if isinstance(child, ast.TacticDecl) and c.condition is not None:
            for word, kind in (("succeeded", "success"), ("failed", "failure")):
                for n in _name_nodes(c.condition, word):
                    if kind not in ends and word not in base.params:
                        diags.warning("W108", f"`{word}` never holds here: tactic `{child.name}` has no {kind} "
                                      "state", n.span, f"add a `{kind} state` to `{child.name}`, or use another "
                                      "condition")
        cl = _check_clause(c, cscope, names, defaults, source, diags, tries_slot, mem)
        if cl is not None:
            clauses.append(cl)
    kind = "tactic" if isinstance(child, ast.TacticDecl) else "skill"
    return m.State(name=st.name, kind=kind, call=call, sub=sub, lets=lets, clauses=clauses,  # type: ignore[arg-type]
                   stay=st.stay is not None, line=st.span.line), flow


def _name_nodes(e: ast.Expr, word: str) -> list[ast.Name]:
    out, stack = [], [e]
    while stack:
        n = stack.pop()
        if isinstance(n, ast.Name) and n.id == word:
            out.append(n)
        stack.extend(_ast_children(n))
    return out


def _done_nodes(e: ast.Expr) -> list[ast.DoneLit]:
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


def _check_clause(c: ast.ClauseNode, scope: Scope, names: dict[str, Span],
                  defaults: dict[str, float | bool | tuple[float, float] | None], source: str,
                  diags: Diagnostics, tries_slot: int | None = None, mem: _Memory | None = None
                  ) -> m.Clause | None:
    ok = True
    cond: m.Expr | None
    if c.kind == "otherwise":
        cond = m.BoolConst(value=True)
    elif c.kind == "tries":
        assert c.condition is not None and tries_slot is not None and mem is not None
        t = check_expr(c.condition, replace(scope, reads=None), diags)
        cond = None
        if t is not None and expect_type(NUMBER, t[0], c.condition.span, "the count of `after ... tries`", diags):
            n = fold(t[1], defaults)  # type: ignore[arg-type]
            if not isinstance(n, float) or isinstance(n, bool) or n < 1 or not n.is_integer():
                diags.error("E017", "`after N tries` needs a whole number N >= 1 (a constant)", c.condition.span,
                            "write `after 3 tries -> gave_up`")
            else:
                cond = m.Compare(op=">", left=m.MemRef(name=mem.slots[tries_slot].name, slot=tries_slot),
                                 right=t[1])
    elif c.kind == "after":
        assert c.condition is not None
        t = check_expr(c.condition, scope, diags)
        cond = None
        if (t is not None and expect_type(DURATION, t[0], c.condition.span, "`after`", diags)
                and _non_negative(DURATION, t[1], c.condition.span, "the time of `after`", diags)):
            cond = m.Compare(op=">=", left=m.Call(func="elapsed"), right=t[1])
    else:
        assert c.condition is not None
        t = check_expr(c.condition, scope, diags)
        cond = None
        if t is not None:
            if t[0] != BOOL:
                hint = "for time in the state write `after 2 s -> next`" if t[0] == DURATION else (
                    "compare it, like `... < 0.5 m`")
                diags.error("E015", f"a `when` clause needs a condition, this is {t[0].describe()}",
                            c.condition.span, hint)
            else:
                cond = t[1]
    branches = []
    probs: list[float | None] = []
    for b in c.branches:
        if b.target not in names:
            diags.error("E010", f"unknown state `{b.target}`", b.target_span,
                        did_you_mean(b.target, names) or "declare it with `state NAME = Skill(...)`, "
                        "`success state NAME` or `failure state NAME`")
            ok = False
        if b.probability is None:
            p_expr: m.Expr | None = m.Num(value=1.0)
            probs.append(1.0)
        else:
            pscope = replace(scope, allow_done=False, outcomes=False, where="in a probability")
            pt = check_expr(b.probability, pscope, diags)
            p_expr = None
            if pt is not None:
                if pt[0] != NUMBER:
                    diags.error("E015" if pt[0].kind != "scalar" else "E016",
                                f"a probability is a plain number, this is {pt[0].describe()}",
                                b.probability.span)
                else:
                    p_expr = pt[1]
                    v = fold(pt[1], defaults)  # type: ignore[arg-type]
                    if isinstance(v, float) and not (0.0 <= v <= 1.0):
                        via = "" if fold(pt[1]) is not None else " (with the parameters' defaults)"
                        diags.error("E020", f"probability {v:g}{via} is outside [0, 1]", b.probability.span,
                                    "write a number between 0 and 1")
                        p_expr = None
                    probs.append(v if isinstance(v, float) else None)
        if p_expr is None:
            ok = False
        else:
            branches.append(m.Branch(probability=p_expr, target=b.target))
    if ok and all(p is not None for p in probs):
        total = math.fsum(p for p in probs if p is not None)
        if abs(total - 1.0) > 1e-9:
            diags.error("E021", f"the probabilities of this clause sum to {total:g}, not 1", c.span,
                        "make the branches' probabilities add up to 1" if len(probs) > 1 else
                        "a clause with one target fires with probability 1: write `when ... -> target`")
            ok = False
    if not ok or cond is None:
        return None
    return m.Clause(condition=cond, branches=branches, text=_clause_text(c, source), line=c.span.line)


def _clause_text(c: ast.ClauseNode, source: str) -> str:
    if c.condition is None:
        return c.kind
    text = " ".join(source[c.condition.span.start:c.condition.span.end].split())
    if c.kind == "tries":
        return f"after {text} tries"
    return f"after {text}" if c.kind == "after" else text


def source_text(e: ast.Expr, source: str) -> str:
    return " ".join(source[e.span.start:e.span.end].split())


def graph_checks(tactic: m.Tactic, decl: ast.TacticDecl, diags: Diagnostics, registry: Registry | None = None
                 ) -> None:
    """Warnings about the automaton's shape: unreachable states, dead ends, clauses that never fire, states
    re-entered every frame."""
    spans = {s.name: s.name_span for s in decl.states} | {s.name: s.name_span for s in decl.terminals}
    reach, stack = {tactic.start}, [tactic.start]
    if tactic.timeout is not None:
        reach.add(tactic.timeout.target)
    by_name = {s.name: s for s in tactic.states}
    while stack:
        s = by_name.get(stack.pop())
        if s is None:
            continue
        for clause in s.clauses:
            for b in clause.branches:
                if b.target not in reach:
                    reach.add(b.target)
                    stack.append(b.target)
    for s in tactic.states:
        if s.name not in reach:
            diags.warning("W100", f"state `{s.name}` can never be reached from `{tactic.start}`",
                          spans[s.name], "add a clause leading to it, or remove it")
    for term in decl.terminals:
        if term.clauses or term.extra:
            first = term.clauses[0].span if term.clauses else term.extra[0]
            diags.warning("W103", f"{term.kind} state `{term.name}` ends the tactic: what its block says is "
                          "ignored", first, "remove the block, or make it a `state NAME = Skill(...)`")
    for st in decl.states:
        if not st.clauses and st.stay is None:
            sig = registry.skills.get(st.skill) if registry is not None else None
            if sig is not None and not sig.finishes:
                hint = (f"`{st.skill}` never finishes: write `stay` in the state's block if it should run the "
                        "skill for good, or add a clause on the world like `when has_ball -> next_state`")
            else:
                hint = ("add a clause like `when done -> next_state`, write `{ stay }` if the state should run "
                        "for good, or make it a `success state` / `failure state`")
            diags.warning("W101", f"state `{st.name}` has no way out: the tactic stays in it forever",
                          st.name_span, hint)
        for i, c in enumerate(st.clauses[:-1]):
            if _unconditional(c):
                nxt = st.clauses[i + 1]
                diags.warning("W102", "this clause never fires: an earlier clause always holds", nxt.span,
                              f"the clause at line {c.span.line} is unconditional; move it last")
                break
        for c in st.clauses:
            if _unconditional(c) and len(c.branches) == 1 and c.branches[0].target == st.name:
                diags.warning("W107", f"this clause re-enters `{st.name}` every frame: `elapsed` restarts, "
                              "samples are drawn again and the skill starts over", c.span,
                              "a state stays active until one of its clauses fires: remove this clause (write "
                              "`stay` if the state has no other clause)")
            if _unconditional(c):
                break


def _unconditional(c: ast.ClauseNode) -> bool:
    if c.kind == "otherwise":
        return True
    if c.kind == "when" and isinstance(c.condition, ast.BoolLit) and c.condition.value:
        return True
    return c.kind == "after" and isinstance(c.condition, ast.Quantity) and c.condition.value <= 0


# ---- plays -----------------------------------------------------------------------------------


def check_tactic_args(file: str, tactic_name: str, tspan: Span, args: list[ast.Arg], scope: Scope,
                      sym: Symbols, registry: Registry, diags: Diagnostics,
                      what: str = "tactic") -> dict[str, m.Expr] | None:
    decl = _lookup(sym.tactics, tactic_name, file, sym)  # type: ignore[arg-type]
    if decl is None:
        _unknown("tactic", sym.tactics, tactic_name, tspan, file, sym, diags,  # type: ignore[arg-type]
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


def check_play(file: str, p: ast.PlayDecl, sym: Symbols, registry: Registry,
               diags: Diagnostics, source: str = "") -> m.Play | None:
    n = len(diags.errors)
    params, ptypes = check_params(p.params, registry, diags)
    role_names = frozenset(r.name for r in p.roles)
    scope = Scope(registry, ptypes, where="in a play", roles=role_names)
    roles: list[m.Role] = []
    names: set[str] = set()
    pinned: dict[int, str] = {}
    for r in p.roles:
        if r.name in names:
            diags.error("E011", f"role `{r.name}` is declared twice", r.name_span)
        names.add(r.name)
        if r.robot is not None:
            if r.robot in pinned:
                diags.error("E011", f"robot {r.robot} is already given the role `{pinned[r.robot]}`", r.span)
            pinned[r.robot] = r.name
        args = check_tactic_args(file, r.tactic, r.tactic_span, r.args, scope, sym, registry, diags)
        if args is not None:
            roles.append(m.Role(name=r.name, tactic=_key(sym.tactics, r.tactic, file, sym),  # type: ignore[arg-type]
                                args=args, robot=r.robot))
    if not p.roles:
        diags.error("E048", f"play `{p.name}` has no roles", p.name_span,
                    "add `role NAME = tactic(...) on robot N`")
    start, states = _check_play_states(file, source, p, role_names, ptypes, params, sym, registry, diags)
    if len(diags.errors) > n:
        return None
    return m.Play(name=p.name, params=params, roles=roles, start=start, states=states, file=file,
                  line=p.span.line)


def _check_play_states(file: str, source: str, p: ast.PlayDecl, role_names: frozenset[str],
                       ptypes: dict[str, VType], params: list[m.ParamSpec], sym: Symbols, registry: Registry,
                       diags: Diagnostics) -> tuple[str | None, list[m.PlayState]]:
    """A play's state machine: one start state, each state's role assignments and clauses (checked as a
    tactic's, over the play's parameters and roles), unreachable states warned about (W100)."""
    if not p.states and not p.starts:
        return None, []
    names: dict[str, Span] = {}
    for st in p.states:
        if st.name in names:
            diags.error("E011", f"state `{st.name}` is declared twice (first at line {names[st.name].line})",
                        st.name_span, "rename one of them")
        else:
            names[st.name] = st.name_span
    if not p.starts:
        diags.error("E030", f"play `{p.name}` has states but no start state", p.name_span,
                    f"add `start {p.states[0].name}`")
    for extra in p.starts[1:]:
        diags.error("E032", "a play has one start state", extra.span, "remove all but one `start` line")
    start = p.starts[0].name if p.starts else None
    if start is not None and start not in names:
        diags.error("E031", f"start state `{start}` is not a state of play `{p.name}`", p.starts[0].span,
                    did_you_mean(start, names) or "declare it with `state NAME { ... }`")
    scope = Scope(registry, ptypes, where="in a play", roles=role_names)
    cscope = Scope(registry, ptypes, allow_done=False, where="in a play's clause (a play has no skill to be done)",
                   roles=role_names)
    defaults = {q.name: fold(q.default) for q in params if q.default is not None}
    out: list[m.PlayState] = []
    for st in p.states:
        assigns: list[m.RoleAssign] = []
        given: set[str] = set()
        for a in st.assigns:
            if a.role not in role_names:
                diags.error("E010", f"unknown role `{a.role}`", a.role_span,
                            did_you_mean(a.role, role_names) or "declare it with `role NAME = tactic(...)`")
                continue
            if a.role in given:
                diags.error("E014", f"role `{a.role}` is given a tactic twice in state `{st.name}`", a.role_span,
                            "keep one of them")
                continue
            given.add(a.role)
            args = check_tactic_args(file, a.tactic, a.tactic_span, a.args, scope, sym, registry, diags)
            if args is not None:
                assigns.append(m.RoleAssign(role=a.role, tactic=_key(sym.tactics, a.tactic, file, sym),  # type: ignore[arg-type]
                                            args=args))
        clauses = [c for c in (_check_clause(c, cscope, names, defaults, source, diags) for c in st.clauses)
                   if c is not None]
        out.append(m.PlayState(name=st.name, assigns=assigns, clauses=clauses, line=st.span.line))
    if start in names:
        reach, stack = {start}, [start]
        by_name = {s.name: s for s in out}
        while stack:
            cur = by_name.get(stack.pop())
            for c in (cur.clauses if cur is not None else []):
                for b in c.branches:
                    if b.target not in reach:
                        reach.add(b.target)
                        stack.append(b.target)
        for st in p.states:
            if st.name not in reach:
                diags.warning("W100", f"state `{st.name}` of play `{p.name}` can never be reached from `{start}`",
                              st.name_span, "add a clause leading to it, or remove it")
    return start, out


# ---- scenes ----------------------------------------------------------------------------------


def _const(e: ast.Expr, want: VType, what: str, registry: Registry, diags: Diagnostics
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


_SPEC_FIELDS = {
    "max_speed": SPEED, "max_accel": VType("scalar", units.ACCEL), "max_decel": VType("scalar", units.ACCEL),
    "max_angular_speed": VType("scalar", units.ANGULAR_SPEED),
    "max_angular_accel": VType("scalar", units.ANGULAR_ACCEL), "max_kick_speed": SPEED,
    "max_chip_speed": SPEED,
    "radius": LENGTH, "mass": NUMBER,
}


def check_scene(file: str, source: str, s: ast.SceneDecl, sym: Symbols, registry: Registry,
                diags: Diagnostics, root: Path | None = None, geometry: Geometry | None = None) -> m.Scene | None:
    n = len(diags.errors)
    for kind, span in s.repeated:
        diags.error("E040", f"`{kind}` is given twice in scene `{s.name}`", span, "keep one")
    fields: dict[str, object] = {"name": s.name, "file": file, "line": s.span.line if s.span else 0}
    if s.division is not None:
        div, dspan = s.division
        if div not in ("A", "B"):
            diags.error("E041", f"unknown division `{div}`", dspan, "write `division A` or `division B`")
        else:
            fields["division"] = div
    if s.ball is not None:
        pos, vel, _ = s.ball
        p = _const(pos, POINT, "the ball's position", registry, diags)
        if p is not None:
            fields["ball"] = p
        if vel is not None:
            v = _velocity_pair(vel, registry, diags)
            if v is not None:
                fields["ball_velocity"] = v
    placements = []
    spans: dict[tuple[bool, int], Span] = {}
    seen: set[tuple[bool, int]] = set()
    for r in s.robots:
        key = (r.opponent, r.id)
        if key in seen:
            diags.error("E040", f"{'opponent' if r.opponent else 'robot'} {r.id} is placed twice", r.span,
                        "keep one placement; give the other robot another number")
            continue
        seen.add(key)
        pl = _placement(file, r, sym, registry, diags)
        if pl is not None:
            placements.append(pl)
            spans[(pl.opponent, pl.id)] = r.position.span
    fields["robots"] = placements
    if s.play is not None:
        ourrobots = [r for r in s.robots if not r.opponent]
        if any(r.behaviour is not None for r in ourrobots):
            diags.error("E045", "a scene either runs a play or gives our robots tactics, not both",
                        s.play.span)
        play = _lookup(sym.plays, s.play.tactic, file, sym)  # type: ignore[arg-type]
        if play is None:
            _unknown("play", sym.plays, s.play.tactic, s.play.tactic_span, file, sym, diags,  # type: ignore[arg-type]
                     "declare it with `play NAME { ... }`")
        else:
            assert isinstance(play, ast.PlayDecl)
            ptypes = {p.name: TYPE_NAMES[p.type_name] for p in play.params if p.type_name in TYPE_NAMES}
            args: dict[str, m.Expr] = {}
            for a in s.play.args:
                if a.name not in ptypes:
                    diags.error("E012", f"play `{play.name}` has no parameter `{a.name}`", a.name_span,
                                did_you_mean(a.name, ptypes))
                    continue
                if a.sampled or not isinstance(a.value, ast.Expr):
                    diags.error("E015", "a play's arguments are values, not distributions", a.span)
                    continue
                t = check_expr(a.value, Scope(registry, where="in a scene"), diags)
                if t is not None and expect_type(ptypes[a.name], t[0], a.value.span, f"`{a.name}`", diags):
                    args[a.name] = t[1]
            fields["play"] = m.Runs(tactic=_key(sym.plays, s.play.tactic, file, sym), args=args)  # type: ignore[arg-type]
            pins = [r.robot for r in play.roles if r.robot is not None]
            ours = {r.id for r in ourrobots}
            unplaced = [pin for pin in pins if pin not in ours]
            for pin in unplaced:
                diags.error("E046", f"play `{play.name}` puts a role on robot {pin}, which the scene "
                            "does not place", s.play.span, f"add `robot {pin} at (x, y)`")
            if len(play.roles) > len(ours) and not unplaced:
                diags.error("E046", f"play `{play.name}` has {len(play.roles)} roles but the scene places "
                            f"{len(ours)} of our robots", s.play.span)
    if s.seed is not None:
        fields["seed"] = s.seed[0]
    if s.duration is not None:
        d = _const(s.duration, DURATION, "the duration", registry, diags)
        if isinstance(d, float):
            if d <= 0:
                diags.error("E017", "the duration must be positive", s.duration.span)
            fields["duration"] = d
    cond_scope = Scope(registry, where="in a scene condition")
    if s.goal is not None:
        t = check_expr(s.goal, cond_scope, diags)
        if t is not None and expect_type(BOOL, t[0], s.goal.span, "the goal", diags):
            fields["goal"] = t[1]
            fields["goal_text"] = source_text(s.goal, source)
    spec: dict[str, float] = {}
    for a in s.spec:
        want = _SPEC_FIELDS.get(a.name)
        if want is None:
            diags.error("E012", f"unknown robot spec field `{a.name}`", a.name_span,
                        did_you_mean(a.name, _SPEC_FIELDS) or f"fields: {', '.join(_SPEC_FIELDS)}")
            continue
        if a.sampled or not isinstance(a.value, ast.Expr):
            diags.error("E015", "spec values are constants", a.span)
            continue
        sv = _const(a.value, want, f"`{a.name}`", registry, diags)
        if isinstance(sv, float):
            if sv <= 0:
                diags.error("E017", f"`{a.name}` must be positive", a.value.span)
            spec[a.name] = sv
    fields["spec"] = spec
    radii: tuple[float | None, float | None] = (None, None)
    if s.spec_file is not None:
        fields["spec_file"], radii = _spec_file(file, *s.spec_file, diags, root, geometry)
    _check_room(fields, placements, spans, s, diags, geometry, radii)
    expects = []
    for e in s.expects:
        scene_length = fields.get("duration", m.Scene.model_fields["duration"].default)
        ex = _expectation(e, cond_scope, registry, source, diags,
                          scene_length if isinstance(scene_length, float) else None)
        if ex is not None:
            expects.append(ex)
    fields["expects"] = expects
    if not any(not r.opponent for r in s.robots):
        diags.error("E047", f"scene `{s.name}` places none of our robots", s.name_span,
                    "add `robot 0 at (x, y) runs TACTIC()`")
    if len(diags.errors) > n:
        return None
    return m.Scene(**fields)  # type: ignore[arg-type]


def _spec_file(file: str, name: str, span: Span, diags: Diagnostics, root: Path | None,
               geometry: Geometry | None = None) -> tuple[str | None, tuple[float | None, float | None]]:
    """`spec "FILE"`: the path (from the scene file's folder), held to the rule of `use` (a regular .spec file
    inside the project root, E004/E005, at most MAX_FILE_BYTES read) and checked by parsing it (E050) with the
    geometry's spec reader; also the robot and ball radii it gives (None: the default)."""
    import os

    from .loader import display, project_root, read_source, resolve_use

    importer = Path(os.path.realpath(file))
    real, code, problem, hint = resolve_use(importer, name, root or project_root(importer), (".spec",), "spec")
    if real is None:
        diags.error(code, problem, span, hint)
        return None, (None, None)
    path = display(real)
    text = read_source(real, path, diags, span)
    if text is None:
        return None, (None, None)
    read = (geometry or Geometry.default()).spec_radii
    try:
        radii = read(text, path)
    except ValueError as e:
        problems = getattr(e, "problems", None) or [(1, 1, str(e), None)]
        first = problems[0]
        more = f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""
        diags.error("E050", f"spec file `{name}` cannot be used: {getattr(e, 'path', path)}:{first[0]}:{first[1]}: "
                    f"{first[2]}{more}", span, first[3] or "spec files are described in docs/calibration.md")
        return None, (None, None)
    return path, radii


def _runtime_spec_radii(text: str, path: str) -> tuple[float | None, float | None]:
    """The built-in world's spec reader (runtime.world.spec): the robot and ball radii a spec file gives, or
    its ``SpecFileError`` (a ValueError listing the problems). Imported only for a scene that names a file."""
    from runtime.world.spec import parse_spec_text

    spec = parse_spec_text(text, path)
    return spec.robot.radius, spec.ball.radius


@record(frozen=True)
class Geometry:
    """What the scene checks need of the world: the wall positions (x, y) of each division and the default
    body radii. Handed in by the runtime (``compile_paths(..., geometry=...)``); the default is the runtime's
    own, recorded in ``builtins_table.GEOMETRY`` (a test keeps it current), so checking imports no runtime."""

    walls: dict[str, tuple[float, float]]
    robot_radius: float
    ball_radius: float
    # reads a spec file's text: (robot radius, ball radius), raising ValueError (with ``problems``) when bad
    spec_radii: Callable[[str, str], tuple[float | None, float | None]] = field(
        default=lambda text, path: _runtime_spec_radii(text, path))

    @staticmethod
    def default() -> Geometry:
        from .builtins_table import GEOMETRY

        return Geometry(dict(GEOMETRY["walls"]), GEOMETRY["robot_radius"], GEOMETRY["ball_radius"])


def _check_room(fields: dict[str, object], placements: list[m.Placement], spans: dict[tuple[bool, int], Span],
                s: ast.SceneDecl, diags: Diagnostics, geometry: Geometry | None = None,
                file_radii: tuple[float | None, float | None] = (None, None)) -> None:
    """The start must be physically possible: everything inside the field walls, no two bodies overlapping.
    The bodies have the sizes the run gives them (runtime.scene.build_scene): every robot the spec file's
    radius (else the world's default), ours the scene's `spec radius` on top; the ball the spec file's."""
    geo = geometry or Geometry.default()
    division = str(fields.get("division", "B"))
    wx, wy = geo.walls[division]
    spec = fields.get("spec")
    given = spec.get("radius") if isinstance(spec, dict) else None
    base = file_radii[0] if file_radii[0] is not None else geo.robot_radius
    ours = float(given) if isinstance(given, float) else base
    BALL_RADIUS = file_radii[1] if file_radii[1] is not None else geo.ball_radius  # noqa: N806

    def radius(p: m.Placement) -> float:
        return base if p.opponent else ours

    name = {False: "robot", True: "opponent"}
    for p in placements:
        ROBOT_RADIUS = radius(p)  # noqa: N806
        if abs(p.x) > wx - ROBOT_RADIUS or abs(p.y) > wy - ROBOT_RADIUS:
            diags.error("E043", f"{name[p.opponent]} {p.id} at ({p.x:g} m, {p.y:g} m) is outside the field walls",
                        spans[(p.opponent, p.id)],
                        f"the walls are at x = +-{wx:g} m and y = +-{wy:g} m (division {division})")
    for k, a in enumerate(placements):
        for b in placements[k + 1:]:
            apart = radius(a) + radius(b)
            if math.hypot(a.x - b.x, a.y - b.y) < apart:
                diags.error("E044", f"{name[b.opponent]} {b.id} overlaps {name[a.opponent]} {a.id} at the start",
                            spans[(b.opponent, b.id)], f"these robots need their centres {apart:g} m apart (their "
                            "radii added)")
    ball = fields.get("ball", (0.0, 0.0))
    assert isinstance(ball, tuple)
    bx, by = ball
    if abs(bx) > wx - BALL_RADIUS or abs(by) > wy - BALL_RADIUS:
        diags.error("E043", f"the ball at ({bx:g} m, {by:g} m) is outside the field walls",
                    s.ball[0].span if s.ball else s.name_span, f"the walls are at x = +-{wx:g} m and y = +-{wy:g} m")
    for p in placements:
        ROBOT_RADIUS = radius(p)  # noqa: N806
        if math.hypot(p.x - bx, p.y - by) < ROBOT_RADIUS + BALL_RADIUS:
            where = "" if s.ball is not None else (f", which starts at its default place ({bx:g} m, {by:g} m): "
                                                    f"scene `{s.name}` has no `ball at`")
            diags.error("E044", f"{name[p.opponent]} {p.id} overlaps the ball at the start{where}",
                        spans[(p.opponent, p.id)], f"put the robot at least {ROBOT_RADIUS + BALL_RADIUS:g} m "
                        "from the ball's centre" + ("" if s.ball is not None else
                                                    ", or place the ball with `ball at (x, y)`"))


def _velocity_pair(e: ast.Expr, registry: Registry, diags: Diagnostics) -> tuple[float, float] | None:
    if not isinstance(e, ast.PointLit):
        diags.error("E015", "a velocity is written `(vx, vy)` with speeds, like `(1 m/s, 0 m/s)`", e.span)
        return None
    vx = _const(e.x, SPEED, "a velocity component", registry, diags)
    vy = _const(e.y, SPEED, "a velocity component", registry, diags)
    if isinstance(vx, float) and isinstance(vy, float):
        return (vx, vy)
    return None


def _placement(file: str, r: ast.RobotPlace, sym: Symbols, registry: Registry, diags: Diagnostics
               ) -> m.Placement | None:
    pos = _const(r.position, POINT, "a robot's position", registry, diags)
    theta = _const(r.facing, ANGLE, "a heading", registry, diags) if r.facing is not None else 0.0
    vel = _velocity_pair(r.moving, registry, diags) if r.moving is not None else (0.0, 0.0)
    beh: m.Runs | m.PathBehaviour | m.Drives | None = None
    ok = isinstance(pos, tuple) and isinstance(theta, float) and vel is not None
    if isinstance(r.behaviour, ast.RunsNode):
        args = check_tactic_args(file, r.behaviour.tactic, r.behaviour.tactic_span, r.behaviour.args,
                                 Scope(registry, where="in a scene"), sym, registry, diags)
        if args is None:
            ok = False
        else:
            beh = m.Runs(tactic=_key(sym.tactics, r.behaviour.tactic, file, sym), args=args)  # type: ignore[arg-type]
    elif isinstance(r.behaviour, ast.PathNode):
        pts = [_const(p, POINT, "a path point", registry, diags) for p in r.behaviour.points]
        speed = (_const(r.behaviour.speed, SPEED, "the path speed", registry, diags)
                 if r.behaviour.speed else 1.0)
        if all(isinstance(p, tuple) for p in pts) and isinstance(speed, float):
            beh = m.PathBehaviour(points=pts, speed=speed, loop=r.behaviour.loop)  # type: ignore[arg-type]
        else:
            ok = False
    elif isinstance(r.behaviour, ast.DrivesNode):
        v = _velocity_pair(r.behaviour.velocity, registry, diags)
        if v is None:
            ok = False
        else:
            beh = m.Drives(vx=v[0], vy=v[1])
    if not ok:
        return None
    assert isinstance(pos, tuple) and isinstance(theta, float) and vel is not None
    return m.Placement(opponent=r.opponent, id=r.id, x=pos[0], y=pos[1], theta=theta, vx=vel[0], vy=vel[1],
                       behaviour=beh)


def _expectation(e: ast.ExpectNode, scope: Scope, registry: Registry, source: str,
                 diags: Diagnostics, duration: float | None) -> m.Expectation | None:
    t = check_expr(e.condition, scope, diags)
    if t is None or not expect_type(BOOL, t[0], e.condition.span, "an expectation", diags):
        return None
    time = None
    if e.time is not None:
        v = _const(e.time, DURATION, "the time", registry, diags)
        if not isinstance(v, float):
            return None
        time = v
    if e.probability is not None and not (0.0 <= e.probability <= 1.0):
        diags.error("E020", f"probability {e.probability:g} is outside [0, 1]", e.probability_span or e.span,
                    "write a number between 0 and 1")
        return None
    if e.seeds is not None and e.seeds < 1:
        diags.error("E017", "at least one seed is needed", e.seeds_span or e.span)
        return None
    if time is not None and duration is not None and time > duration + 1e-9:
        word = "window" if e.kind == "eventually" else "time"
        diags.error("E049", f"the expectation's {word} ({time:g} s) is longer than the scene ({duration:g} s)",
                    e.time.span if e.time is not None else e.span,
                    f"make it at most {duration:g} s, or lengthen the scene with `duration {time:g} s`")
        return None
    return m.Expectation(kind=e.kind, condition=t[1], text=source_text(e.condition, source),  # type: ignore[arg-type]
                         time=time, iterations=e.iterations, comparison=e.comparison,  # type: ignore[arg-type]
                         probability=e.probability, seeds=e.seeds, line=e.span.line)


# ---- whole-scene checks: robots named by tactics and expectations ----------------------------


_TEAM_FUNCS = {"robot": False, "opponent": True}  # function -> names the other team (from our side)


def _model_children(e: m.Expr) -> list[m.Expr]:
    if isinstance(e, m.PointExpr):
        return [e.x, e.y]
    if isinstance(e, m.Call):
        return list(e.args.values())
    if isinstance(e, m.Unary):
        return [e.operand]
    if isinstance(e, m.Binary | m.Compare):
        return [e.left, e.right]
    if isinstance(e, m.Logic):
        return list(e.operands)
    return []


def _named_robots(exprs: list[m.Expr], params: dict[str, float | bool | tuple[float, float]]
                  ) -> list[tuple[bool, int]]:
    """(other team?, shirt number) of every `robot(N)` / `opponent(N)` whose N is a constant (given the
    parameters' values), iteratively."""
    out, stack = [], list(exprs)
    while stack:
        e = stack.pop()
        if isinstance(e, m.Call) and e.func in _TEAM_FUNCS and "id" in e.args:
            v = fold(e.args["id"], params)
            if isinstance(v, float) and not isinstance(v, bool) and v.is_integer():
                out.append((_TEAM_FUNCS[e.func], int(v)))
        stack.extend(_model_children(e))
    return out


def _tactic_exprs(t: m.Tactic) -> list[tuple[str, int, m.Expr]]:
    """(state, line, expression) of every argument, condition and probability of a tactic."""
    out: list[tuple[str, int, m.Expr]] = []
    for let in t.lets:
        out.extend((t.start, let.line, x) for x in _let_exprs(let))
    for st in t.states:
        for let in st.lets:
            out.extend((st.name, let.line, x) for x in _let_exprs(let))
        if st.call is not None:
            for a in st.call.args.values():
                if isinstance(a, m.Value):
                    out.append((st.name, st.line, a.expr))
                elif isinstance(a, m.Sample):
                    out.extend((st.name, st.line, x) for x in a.args)
        for c in st.clauses:
            out.append((st.name, c.line, c.condition))
            out.extend((st.name, c.line, b.probability) for b in c.branches)
    return out


def _let_exprs(let: m.Let) -> list[m.Expr]:
    return [let.value.expr] if isinstance(let.value, m.Value) else list(let.value.args)


def _bound(params: list[m.ParamSpec], args: dict[str, m.Expr],
           outer: dict[str, float | bool | tuple[float, float]] | None = None
           ) -> dict[str, float | bool | tuple[float, float]]:
    vals: dict[str, float | bool | tuple[float, float]] = {}
    for p in params:
        e: m.Expr | None = args.get(p.name, p.default)
        v = fold(e, outer) if e is not None else None
        if v is not None:
            vals[p.name] = v
    return vals


def check_scene_robots(scene: m.Scene, decl: ast.SceneDecl, tactics: dict[str, m.Tactic],
                       plays: dict[str, m.Play], diags: Diagnostics) -> None:
    """E051: a tactic run in the scene, or an expectation or goal of it, names a robot or opponent by shirt
    number that the scene does not place (it would silently fall back at run time)."""
    placed = {(p.opponent, p.id) for p in scene.robots}
    word = {False: "robot", True: "opponent"}
    runs: list[tuple[bool, str, dict[str, m.Expr], dict[str, float | bool | tuple[float, float]] | None, Span]] = []
    spans = {(r.opponent, r.id): r.behaviour.span for r in decl.robots if isinstance(r.behaviour, ast.RunsNode)}
    for p in scene.robots:
        if isinstance(p.behaviour, m.Runs) and (p.opponent, p.id) in spans:
            runs.append((p.opponent, p.behaviour.tactic, p.behaviour.args, None, spans[(p.opponent, p.id)]))
    if scene.play is not None and decl.play is not None and scene.play.tactic in plays:
        play = plays[scene.play.tactic]
        play_values = _bound(play.params, scene.play.args)
        runs.extend((False, r.tactic, r.args, play_values, decl.play.span) for r in play.roles)
    reported: set[tuple[str, bool, int]] = set()
    work = [(side, tactics.get(name), args, outer, span) for side, name, args, outer, span in runs]
    while work:
        side, t, args, outer, span = work.pop()
        if t is None:
            continue
        name = t.name
        values = _bound(t.params, args, outer)
        for st in t.states:  # the sub-tactics it runs, with the arguments they are given here
            if st.sub is not None and st.sub.tactic in t.children:
                work.append((side, t.children[st.sub.tactic], st.sub.args, values, span))
        for state, line, e in _tactic_exprs(t):
            for other, n in _named_robots([e], values):
                team = side != other  # True: the opponents of the scene (from our side)
                if (team, n) in placed or (name, team, n) in reported:
                    continue
                reported.add((name, team, n))
                diags.error("E051", f"tactic `{name}` names {word[other]}({n}) (state `{state}`, {t.file}:{line}), "
                            f"which scene `{scene.name}` does not place as {word[team]} {n}", span,
                            f"place it with `{word[team]} {n} at (x, y)`, or give the tactic another robot")
    conds: list[ast.Expr] = [e.condition for e in decl.expects] + ([decl.goal] if decl.goal is not None else [])
    stack = list(conds)
    while stack:
        node = stack.pop()
        if isinstance(node, ast.Call) and node.func in _TEAM_FUNCS and len(node.args) == 1 and \
                isinstance(node.args[0].value, ast.Number) and float(node.args[0].value.value).is_integer():
            team, n = _TEAM_FUNCS[node.func], int(node.args[0].value.value)
            if (team, n) not in placed:
                diags.error("E051", f"`{node.func}({n})`: scene `{scene.name}` does not place {word[team]} {n}",
                            node.span, f"place it with `{word[team]} {n} at (x, y)`")
        stack.extend(_ast_children(node))


def _ast_children(e: ast.Expr) -> list[ast.Expr]:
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
