"""A ``BoundTactic`` described for the native automaton (native/src/tactic/): its states, clauses, branches,
``let``s, samplers and skills as plain tuples, each expression as a constant, a native program (n2's lowering,
runtime/native/lower.py, where it exists) or a call back into the reference closure of runtime/stp/closures.py,
each skill natively (n3's, runtime/native/skills.py) or as a call back into the Python skill (a plugin).

``native_tactic(bt)`` gives the native tactic; its ``python_part()`` says which part, if any, still runs in
Python (then the controller keeps the agent on the Python path: ``why_python``).
"""

from __future__ import annotations

from typing import Any

from tactic_dsl import model as m

from ..stp import codegen
from ..stp.closures import bind, is_constant
from ..stp.context import Context
from ..stp.tactics import BoundTactic, _BoundState

__all__ = ["describe", "native_tactic"]


def _expr(e: m.Expr, fn: Any, bt: BoundTactic, params: dict[str, Any] | None = None) -> tuple[str, Any]:
    """An expression: ("const", value) when the reference folds it, else n2's program, else Python's closure."""
    params = bt.params if params is None else params
    if is_constant(e, params, bt.registry):
        return ("const", bind(e, params, bt.registry)(None))  # type: ignore[arg-type]
    native = _lowered(e, params, bt)
    if native is not None:
        return ("native", native)
    return ("py", fn)


def _lowered(e: m.Expr, params: dict[str, Any], bt: BoundTactic) -> Any:
    """n2's native program for the expression, or None where there is none (yet)."""
    try:
        from . import lower  # type: ignore[attr-defined]
    except ImportError:
        return None
    f = getattr(lower, "lower_expr", None)
    return None if f is None else f(e, params, bt.registry)


def _sampler(s: m.Sample, fn: Any, bt: BoundTactic) -> tuple[Any, ...]:
    """A distribution: uniform, normal and choice over native or constant expressions (their draws natively,
    normal's by numpy); a region's uniform (and anything else) by Python's sampler ``fn(ctx, rng)``."""
    reg, params = bt.registry, bt.params
    if s.dist in ("uniform", "normal", "choice"):
        parts = [_expr(a, bind(a, params, reg), bt) for a in s.args]
        if s.dist == "choice":
            return ("choice", parts)
        if len(parts) == 2:
            return (s.dist, parts[0], parts[1])
    if s.dist == "uniform_in" and len(s.args) == 1:
        return ("uniform_in", _expr(s.args[0], bind(s.args[0], params, reg), bt), fn)
    return ("py", fn)


def _lets(lets: list[m.Let], bound: tuple[Any, ...], bt: BoundTactic) -> list[tuple[Any, ...]]:
    out = []
    for model, (slot, name, fn, sampled) in zip(lets, bound, strict=True):
        if sampled:
            assert isinstance(model.value, m.Sample)
            out.append((slot, name, "sample", _sampler(model.value, fn, bt)))
        else:
            assert isinstance(model.value, m.Value)
            out.append((slot, name, "expr", _expr(model.value.expr, fn, bt)))
    return out


def _py_skill(st: _BoundState, bt: BoundTactic, k: int) -> tuple[Any, ...]:
    """A skill called back in Python: ``enter(ctx, samples)``, ``tick(ctx, samples, V)`` with the argument dict
    made as ``BoundTactic._args`` makes it, live arguments checked finite as the compiled state checks them."""
    skill = st.skill
    assert skill is not None
    args_of = BoundTactic._args
    live = tuple(name for name, _, _ in st.live)

    def enter(ctx: Context, samples: tuple[Any, ...]) -> Any:
        return skill.enter(ctx, args_of(st, ctx, samples))

    def tick(ctx: Context, samples: tuple[Any, ...], v: Any) -> Any:
        args = args_of(st, ctx, samples)
        for name in live:
            if not codegen.finite(args[name]):
                bt.bad_argument(k, name, args[name])
        return skill.tick(ctx, args, v)

    return ("pyskill", enter, tick)


def _skill(st: _BoundState, ms: m.State, bt: BoundTactic, k: int) -> tuple[Any, ...]:
    """n3's native skill with its arguments in signature order, else the call back."""
    try:
        from . import skills  # type: ignore[attr-defined]
    except ImportError:
        return _py_skill(st, bt, k)
    f = getattr(skills, "native_skill", None)
    native = None if f is None or ms.call is None else f(ms.call.skill, bt.registry)
    if native is None:
        return _py_skill(st, bt, k)
    sig = bt.registry.skills[ms.call.skill]  # type: ignore[union-attr]
    live = {name: (fn, point) for name, fn, point in st.live}
    sampled = {name: (j, point) for name, j, point in st.sampled}
    args: list[tuple[Any, ...]] = []
    for p in sig.params:
        if p.name in sampled:
            j, point = sampled[p.name]
            args.append(("sampled", j, point))
        elif p.name in live:
            fn, point = live[p.name]
            a = ms.call.args[p.name]  # type: ignore[union-attr]
            assert isinstance(a, m.Value)
            args.append(("live", p.name, _expr(a.expr, fn, bt), point))
        else:
            args.append(("fixed", st.fixed.get(p.name)))
    return ("skill", native, args)


def describe(bt: BoundTactic) -> dict[str, Any]:
    """The native automaton's description of a bound tactic (and of its sub-tactics, recursively)."""
    t = bt.tactic
    states = []
    for k, (st, ms) in enumerate(zip(bt.states, t.states, strict=True)):
        clauses = []
        for mc, (cond, branches, text) in zip(st.model_clauses, st.clauses, strict=True):
            bs = [(_expr(mb.probability, f, bt), target)
                  for mb, (f, target) in zip(mc.branches, branches, strict=True)]
            clauses.append((_expr(mc.condition, cond, bt), bs, text))
        samplers = []
        if ms.call is not None:
            for name, j, _ in st.sampled:
                a = ms.call.args[name]
                assert isinstance(a, m.Sample)
                samplers.append((j, _sampler(a, st.samplers[j], bt)))
        samplers.sort(key=lambda x: x[0])
        if st.child is not None:
            body: tuple[Any, ...] = ("child", describe(st.child))
        elif st.skill is not None:
            body = _skill(st, ms, bt, k)
        else:
            body = ("stop",)
        states.append({"name": st.name, "kind": st.kind, "skill_name": st.skill_name, "clauses": clauses,
                       "lets": _lets(ms.lets, st.lets, bt), "samplers": [s for _, s in samplers],
                       "sampled": [(name, j) for name, j, _ in st.sampled], "body": body})
    return {"name": t.name, "robot": bt.robot, "robot_str": str(bt.robot), "start": bt.start,
            "n_memory": len(t.memory), "lets": _lets(t.lets, bt.lets, bt), "states": states}


def native_tactic(bt: BoundTactic) -> Any:
    """The native automaton of a bound tactic (runtime._native.NativeTactic); raises ImportError when the
    extension is not built."""
    from .. import core

    mod = core.native_module()
    if mod is None:
        raise ImportError("the native core is not built (pip install -e ., or scripts/build-native)")
    return mod.NativeTactic(describe(bt))
