"""A ``BoundTactic`` described for the native automaton (native/src/tactic/): its states, clauses, branches,
``let``s, samplers and skills as plain tuples, each expression as a constant, a native program (n2's lowering,
runtime/native/lower.py, where it exists) or a call back into the reference closure of runtime/stp/closures.py,
each skill natively (n3's, runtime/native/skills.py) or as a call back into the Python skill (a plugin).

``native_tactic(bt)`` gives the native tactic; its ``python_part()`` says which part, if any, is called back
into Python (a plugin skill's enter/tick, an expression calling a plugin function, a normal draw): the agent stays
native and only those parts run in Python (runtime/native/controller.py).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from tactic_dsl import model as m

from ..stp import codegen
from ..stp.closures import EvaluationError, bind, is_constant
from ..stp.context import Context
from ..stp.tactics import BoundTactic, _BoundState
from ..world.spec import RobotSpec

__all__ = ["describe", "native_tactic"]


def _expr(e: m.Expr, fn: Any, bt: BoundTactic, root: int | None = None, prog: Any = None) -> tuple[str, Any]:
    """An expression: ("const", value) when the reference folds it, else n2's program root (``root`` of the
    tactic's lowered program ``prog``), else Python's closure ``fn``."""
    if is_constant(e, bt.params, bt.registry):
        return ("const", bind(e, bt.params, bt.registry)(None))  # type: ignore[arg-type]
    if root is not None and prog is not None:
        return ("native", (prog, root))
    return ("py", fn)


def _lowered(bt: BoundTactic, ctx: Context | None) -> Any:
    """n2's lowering of the whole tactic for the robot of ``ctx`` (one program), each expression without a native
    form (one calling a plugin function) left out: only its closure is called back; None without a context."""
    if ctx is None:
        return None
    from .lower import LowerError, lower_tactic

    try:
        return lower_tactic(bt, ctx, partial=True)
    except LowerError:  # (not an expression's: e.g. the native core not built) every expression called back
        return None


def _sampler(s: m.Sample, fn: Any, bt: BoundTactic, low: Any = None, prog: Any = None) -> tuple[Any, ...]:
    """A distribution: uniform, normal and choice over native or constant expressions (their draws natively,
    normal's by numpy), a region's uniform natively over a native region; else Python's sampler ``fn(ctx, rng)``.
    ``low``: n2's LoweredSample of it."""
    reg, params = bt.registry, bt.params
    roots = low.args if low is not None else [None] * len(s.args)
    parts = [_expr(a, bind(a, params, reg), bt, r, prog) for a, r in zip(s.args, roots, strict=True)]
    if s.dist == "choice":
        return ("choice", parts)
    if s.dist in ("uniform", "normal") and len(parts) == 2:
        return (s.dist, parts[0], parts[1])
    if s.dist == "uniform_in" and len(parts) == 1:
        return ("uniform_in", parts[0], fn)
    return ("py", fn)


def _lets(lets: list[m.Let], bound: tuple[Any, ...], bt: BoundTactic, low: Any = None, prog: Any = None
          ) -> list[tuple[Any, ...]]:
    out = []
    lows = low if low is not None else [None] * len(lets)
    for model, (slot, name, fn, sampled), lw in zip(lets, bound, lows, strict=True):
        r = lw[2] if lw is not None else None
        if sampled:
            assert isinstance(model.value, m.Sample)
            out.append((slot, name, "sample", _sampler(model.value, fn, bt, r, prog)))
        else:
            assert isinstance(model.value, m.Value)
            out.append((slot, name, "expr", _expr(model.value.expr, fn, bt, r, prog)))
    return out


def _py_skill(st: _BoundState, bt: BoundTactic, k: int) -> tuple[Any, ...]:
    """A skill called back in Python: ``enter(ctx, samples)``, ``tick(ctx, samples, V)`` with the argument dict
    made as ``BoundTactic._args`` makes it, live arguments checked finite as the compiled state checks them, and
    what the tick gives taken apart and checked as the compiled state does it (so a malformed result raises the
    Python core's error); a busy flag that is not a truth value is refused with a clear error (the protocol's
    ``bool``: the native state keeps a truth value, not an object)."""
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
        a, v, b = skill.tick(ctx, args, v)
        if (a[0] - a[0]) + (a[1] - a[1]) + (a[2] - a[2]) + (a[4] - a[4]) != 0.0:
            bt.bad_action(k, a)
        if type(b) is not bool and type(b) is not np.bool_:  # (numpy's truth value converts exactly)
            raise EvaluationError(f"tactic `{bt.tactic.name}` on {bt.robot}, state `{st.name}`: {st.skill_name} "
                                  f"gave busy {b!r} ({type(b).__name__}), not True or False: a skill's tick "
                                  "returns (RobotAction, V, busy) with busy a bool")
        return a, v, b

    return ("pyskill", enter, tick)


def _builtin(st: _BoundState, ms: m.State, ctx: Context | None) -> tuple[Any, ...] | None:
    """n3's native twin of the state's skill for the robot of ``ctx``: (name, spec, field, opponent goal's
    anchor), or None for a skill written in Python (a plugin, or a built-in's name taken by one)."""
    from .skills import NATIVE_SKILLS

    if ctx is None or ms.call is None or ms.call.skill not in NATIVE_SKILLS or st.skill is None:
        return None
    if not type(st.skill).__module__.startswith("runtime.stp.skills"):
        return None
    spec = ctx.spec if isinstance(ctx.spec, RobotSpec) else None
    return (ms.call.skill, spec, ctx.field, ctx.regions["opponent_goal"].anchor)


def _skill(st: _BoundState, ms: m.State, bt: BoundTactic, k: int, ctx: Context | None, low: Any = None,
           prog: Any = None) -> tuple[Any, ...]:
    """n3's native skill with its arguments in signature order, else the call back."""
    native = _builtin(st, ms, ctx)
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
            r = low.args.get(p.name) if low is not None else None
            args.append(("live", p.name, _expr(a.expr, fn, bt, r, prog), point))
        else:
            v = st.fixed.get(p.name)
            if v is not None:
                bt.check_finite(k, p.name, v)
            args.append(("fixed", v))
    return ("skill", native, args)


def describe(bt: BoundTactic, ctx: Context | None = None, lowered: Any = None) -> dict[str, Any]:
    """The native automaton's description of a bound tactic (and of its sub-tactics, recursively) for the robot
    of ``ctx``: its expressions natively where n2's lowering takes the tactic, else called back."""
    t = bt.tactic
    low = lowered if lowered is not None else _lowered(bt, ctx)
    prog = low.program.native if low is not None else None
    states = []
    for k, (st, ms) in enumerate(zip(bt.states, t.states, strict=True)):
        ls = low.states[k] if low is not None else None
        clauses = []
        for ci, (mc, (cond, branches, text)) in enumerate(zip(st.model_clauses, st.clauses, strict=True)):
            groot = ls.guards[ci] if ls is not None else None
            proots = ls.probabilities[ci] if ls is not None else [None] * len(branches)
            bs = [(_expr(mb.probability, f, bt, r, prog), target)
                  for mb, (f, target), r in zip(mc.branches, branches, proots, strict=True)]
            clauses.append((_expr(mc.condition, cond, bt, groot, prog), bs, text))
        samplers = []
        if ms.call is not None:
            for name, j, _ in st.sampled:
                a = ms.call.args[name]
                assert isinstance(a, m.Sample)
                samplers.append((j, _sampler(a, st.samplers[j], bt, ls.samples.get(name) if ls else None, prog)))
        samplers.sort(key=lambda x: x[0])
        if st.child is not None:
            child_low = ls.child if ls is not None else None
            body: tuple[Any, ...] = ("child", describe(st.child, ctx, child_low) if child_low is not None
                                     else describe(st.child, None))
        elif st.skill is not None:
            body = _skill(st, ms, bt, k, ctx, ls, prog)
        else:
            body = ("stop",)
        states.append({"name": st.name, "kind": st.kind, "skill_name": st.skill_name, "clauses": clauses,
                       "lets": _lets(ms.lets, st.lets, bt, ls.lets if ls else None, prog),
                       "samplers": [s for _, s in samplers],
                       "sampled": [(name, j) for name, j, _ in st.sampled], "body": body})
    return {"name": t.name, "robot": bt.robot, "robot_str": str(bt.robot), "start": bt.start,
            "n_memory": len(t.memory), "lets": _lets(t.lets, bt.lets, bt, low.lets if low else None, prog),
            "states": states}


def native_tactic(bt: BoundTactic, ctx: Context | None = None) -> Any:
    """The native automaton of a bound tactic for the robot of ``ctx`` (runtime._native.NativeTactic; without a
    context its expressions are called back); raises ImportError when the extension is not built."""
    from .. import core

    mod = core.native_module()
    if mod is None:
        raise ImportError("the native core is not built (pip install -e ., or scripts/build-native)")
    return mod.NativeTactic(describe(bt, ctx))
