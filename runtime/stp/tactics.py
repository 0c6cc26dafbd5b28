"""Tactic execution: the transition function g and the per-robot tactic state (sigma_i, V_i, b_i).

A compiled ``model.Tactic`` is bound to a robot and its arguments once (``BoundTactic``); each tick
it evaluates the active state's clauses in order (first that holds fires, its target drawn by the
probabilities from the run's generator), entering a state re-samples the skill's distributions,
then the active skill's operator writes the robot's action. The per-robot state is an immutable
``TacticState`` value, so a planner node keeps it by reference.

Each state runs as one Python function compiled from its expression trees (runtime.stp.codegen) on the first
tick; the tree-walking closures of runtime.stp.closures stay as the reference (``reference_tactics``), which the
tests hold the compiled functions to, value for value.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, NamedTuple, Protocol

import numpy as np

from tactic_dsl import model as m
from tactic_dsl.registry import Registry

from ..world.types import STOP_ACTION, RobotAction, RobotId
from . import codegen
from .closures import EvaluationError, Fn, bind, bind_sample, is_constant, to_point
from .context import Context


class SkillImpl(Protocol):
    """The operator f of a skill: ``enter`` makes the variables V, ``tick`` -> (action, V', busy)."""

    def enter(self, ctx: Context, args: dict[str, Any]) -> Any: ...

    def tick(self, ctx: Context, args: dict[str, Any], v: Any) -> tuple[RobotAction, Any, bool]: ...


class TacticState(NamedTuple):
    """Per-robot tactic state: active state index (sigma), entry time, sampled arguments, skill variables
    (V), busy flag (b), and the tactic's memory (the values of its `let`s, by slot). For a state that runs a
    sub-tactic, ``vars`` is the child's TacticState (and so on down: the value holds the whole stack) and
    ``busy`` is true until the child ends."""

    state: int
    entered_at: float
    samples: tuple[Any, ...]
    vars: Any
    busy: bool
    memory: tuple[Any, ...] = ()

    def __repr__(self) -> str:  # without memory, as it was before memory existed (recorded digests use it)
        head = (f"TacticState(state={self.state!r}, entered_at={self.entered_at!r}, samples={self.samples!r}, "
                f"vars={self.vars!r}, busy={self.busy!r}")
        return head + (f", memory={self.memory!r})" if self.memory else ")")


@dataclass(frozen=True, slots=True)
class Switch:
    """One state change, for timelines: who, when, from, to, and why (the clause that fired)."""

    t: float
    robot: RobotId
    tactic: str
    source: str
    target: str
    why: str
    probability: float


# A `let`: (memory slot, name, value function or sampler, whether it is a sampler)
BoundLet = tuple[int, str, Callable[..., Any], bool]


@dataclass
class _BoundState:
    name: str
    kind: str
    skill: SkillImpl | None
    skill_name: str
    fixed: dict[str, Any]  # arguments with one value for the whole run (constants, left-out optionals)
    live: tuple[tuple[str, Fn, bool], ...]  # arguments over the world: (name, fn, is point), every tick
    sampled: tuple[tuple[str, int, bool], ...]  # arguments drawn on entry: (name, sample index, is point)
    samplers: list[Callable[[Context, np.random.Generator], Any]]
    clauses: list[tuple[Fn, list[tuple[Fn, int]], str]]
    lets: tuple[BoundLet, ...] = ()  # memory set on entry, before the arguments
    child: BoundTactic | None = None  # kind "tactic": the sub-tactic it runs
    model_clauses: tuple[m.Clause, ...] = ()  # the clauses as compiled (the timeout first, if any)


def _skill_instance(registry: Registry, name: str, cache: dict[str, SkillImpl]) -> SkillImpl:
    if name not in cache:
        sig = registry.skills.get(name)
        if sig is None or sig.impl is None:
            raise EvaluationError(f"skill `{name}` has no implementation in the registry")
        inst = sig.impl()
        if not (hasattr(inst, "enter") and hasattr(inst, "tick")):
            raise EvaluationError(f"skill `{name}` does not implement enter() and tick()")
        cache[name] = inst
    return cache[name]


class WorldParam:
    """A parameter bound to a world expression (e.g. ``target = ball``): callable like its closure, and
    keeping its tree and the parameters it was written with, so that the compiler can inline it."""

    __slots__ = ("expr", "env", "fn")

    def __init__(self, expr: m.Expr, env: dict[str, Any], registry: Registry):
        self.expr, self.env, self.fn = expr, env, bind(expr, env, registry)

    def __call__(self, ctx: Context) -> Any:
        return self.fn(ctx)


def bind_params(specs: list[m.ParamSpec], given: dict[str, m.Expr], outer: dict[str, Any], registry: Registry,
                what: str) -> dict[str, Any]:
    """Values for a tactic's or play's parameters: constants, or ``WorldParam`` for world expressions."""
    out: dict[str, Any] = {}
    for p in specs:
        expr = given.get(p.name, p.default)
        if expr is None:
            raise EvaluationError(f"{what}: parameter `{p.name}` has no value")
        if is_constant(expr, outer, registry):
            out[p.name] = bind(expr, outer, registry)(None)  # type: ignore[arg-type]
        else:
            out[p.name] = WorldParam(expr, outer, registry)
    unknown = set(given) - {p.name for p in specs}
    if unknown:
        raise EvaluationError(f"{what}: unknown parameter(s) {', '.join(sorted(unknown))}")
    return out


def _same(a: Any, b: Any) -> bool:
    """Identical or equal (a compile key's part: regions, field, spec)."""
    return a is b or a == b


class BoundTactic:
    """A tactic put on one robot with its arguments: ready to tick."""

    state_type = TacticState
    stop_action = STOP_ACTION

    def __init__(self, tactic: m.Tactic, robot: RobotId, args: dict[str, m.Expr], registry: Registry,
                 outer: dict[str, Any] | None = None):
        self.tactic = tactic
        self.robot = robot
        self.registry = registry
        params = bind_params(tactic.params, args, outer or {}, registry, f"tactic `{tactic.name}`")
        self.params = params
        self.reference = False  # True: tick with the reference closures instead of the compiled functions
        self._compiled_for: tuple[Any, ...] = ()
        self._run: list[Any] = []
        cache: dict[str, SkillImpl] = {}  # one instance of each skill per bound tactic
        index = {s.name: i for i, s in enumerate(tactic.states)}
        self.lets = tuple(self._bind_let(x, params) for x in tactic.lets)
        self.empty_memory: tuple[Any, ...] = (None,) * len(tactic.memory)
        self.timeout: m.Clause | None = None
        if tactic.timeout is not None:
            to = tactic.timeout
            if to.target not in index:
                raise EvaluationError(f"tactic `{tactic.name}`: unknown timeout state `{to.target}`")
            since = m.Binary(op="-", left=m.Call(func="time"), right=m.MemRef(name="timeout start", slot=to.slot))
            self.timeout = m.Clause(condition=m.Compare(op=">=", left=since, right=to.after),
                                    branches=[m.Branch(probability=m.Num(value=1.0), target=to.target)],
                                    text=to.text, line=to.line)
        self.states: list[_BoundState] = []
        for s in tactic.states:
            self.states.append(self._bind_state(s, index, params, cache))
        if tactic.start not in index:
            raise EvaluationError(f"tactic `{tactic.name}`: unknown start state `{tactic.start}`")
        self.start = index[tactic.start]

    def _bind_let(self, let: m.Let, params: dict[str, Any]) -> BoundLet:
        if isinstance(let.value, m.Value):
            return (let.slot, let.name, bind(let.value.expr, params, self.registry), False)
        return (let.slot, let.name, bind_sample(let.value, params, self.registry), True)

    def _bind_state(self, s: m.State, index: dict[str, int], params: dict[str, Any],
                    cache: dict[str, SkillImpl]) -> _BoundState:
        reg = self.registry
        skill = None
        fixed: dict[str, Any] = {}
        live: list[tuple[str, Fn, bool]] = []
        sampled: list[tuple[str, int, bool]] = []
        samplers: list[Callable[[Context, np.random.Generator], Any]] = []
        if s.call is not None:
            skill = _skill_instance(reg, s.call.skill, cache)
            sig = reg.skills[s.call.skill]
            for p in sig.params:
                a = s.call.args.get(p.name)
                is_point = p.type == "point"
                if a is None:
                    fixed[p.name] = None
                elif isinstance(a, m.Value):
                    fn = bind(a.expr, params, reg)
                    if is_constant(a.expr, params, reg) and not (is_point and type(fn(None)) is not tuple):  # type: ignore[arg-type]
                        fixed[p.name] = fn(None)  # type: ignore[arg-type]
                    else:
                        live.append((p.name, fn, is_point))
                else:
                    sampled.append((p.name, len(samplers), is_point))
                    samplers.append(bind_sample(a, params, reg))
        child = None
        if s.sub is not None:
            kid = self.tactic.children.get(s.sub.tactic)
            if kid is None:
                raise EvaluationError(f"tactic `{self.tactic.name}`, state `{s.name}`: the tactic `{s.sub.tactic}` "
                                      "it runs was not compiled with it")
            child = BoundTactic(kid, self.robot, s.sub.args, reg, outer=params)
        model_clauses = list(s.clauses)
        if self.timeout is not None and not s.terminal:
            model_clauses.insert(0, self.timeout)
        clauses = []
        for c in model_clauses:
            branches = [(bind(b.probability, params, reg), index[b.target]) for b in c.branches]
            if all(is_constant(b.probability, params, reg) for b in c.branches):
                probs = [float(f(None)) for f, _ in branches]  # type: ignore[arg-type]
                if any(not (0.0 <= p <= 1.0) for p in probs) or abs(math.fsum(probs) - 1.0) > 1e-9:
                    raise EvaluationError(f"tactic `{self.tactic.name}`, state `{s.name}`: the probabilities "
                                          f"{', '.join(f'{p:g}' for p in probs)} of the clause at line {c.line} "
                                          "must be in [0, 1] and sum to 1 with these arguments")
            clauses.append((bind(c.condition, params, reg), branches, c.text))
        skill_name = s.call.skill if s.call else (f"tactic {s.sub.tactic}" if s.sub else "")
        return _BoundState(s.name, s.kind, skill, skill_name, fixed, tuple(live), tuple(sampled),
                           samplers, clauses, tuple(self._bind_let(x, params) for x in s.lets), child,
                           tuple(model_clauses))

    # ---- the transition function g and the skill operator f

    def initial(self, ctx: Context, rng: np.random.Generator) -> TacticState:
        """Start the tactic: its own `let`s in order (memory), then enter the start state."""
        memory = self.empty_memory
        if self.lets:
            memory = self._run_lets(self.lets, memory, ctx, rng, None)
        return self._enter(self.start, ctx, rng, memory)

    def _run_lets(self, lets: tuple[BoundLet, ...], memory: tuple[Any, ...], ctx: Context,
                  rng: np.random.Generator, k: int | None) -> tuple[Any, ...]:
        """Set memory by the `let`s in order, each seeing the ones before it (a draw uses ``rng``)."""
        for slot, name, fn, sampled in lets:
            ctx.memory = memory
            v = fn(ctx, rng) if sampled else fn(ctx)
            if not codegen.finite(v):
                where = f"state `{self.states[k].name}`" if k is not None else "its start"
                raise EvaluationError(f"tactic `{self.tactic.name}` on {self.robot}, {where}: the memory value "
                                      f"`{name}` is not finite ({v!r}); is something divided by zero?")
            memory = (*memory[:slot], v, *memory[slot + 1:])
        ctx.memory = memory
        return memory

    def _enter(self, idx: int, ctx: Context, rng: np.random.Generator, memory: tuple[Any, ...] = ()
               ) -> TacticState:
        st = self.states[idx]
        ctx.entered_at = ctx.world.t
        if st.lets:
            memory = self._run_lets(st.lets, memory, ctx, rng, idx)
        elif memory:
            ctx.memory = memory
        samples = tuple(sampler(ctx, rng) for sampler in st.samplers)
        if not self.reference:
            for name, k, _ in st.sampled:
                if not codegen.finite(samples[k]):
                    self.bad_argument(idx, name, samples[k])
        if st.child is not None:
            t = ctx.world.t
            child = st.child.initial(ctx, rng)
            return TacticState(idx, t, samples, child, st.child.finished(child) is None, memory)
        if st.skill is None:
            return TacticState(idx, ctx.world.t, samples, None, False, memory)
        v = st.skill.enter(ctx, self._args(st, ctx, samples))
        return TacticState(idx, ctx.world.t, samples, v, True, memory)

    @staticmethod
    def _args(st: _BoundState, ctx: Context, samples: tuple[Any, ...]) -> dict[str, Any]:
        out = st.fixed.copy()
        for name, fn, is_point in st.live:
            v = fn(ctx)
            out[name] = to_point(ctx, v) if is_point else v
        for name, k, is_point in st.sampled:
            v = samples[k]
            out[name] = to_point(ctx, v) if is_point else v
        return out

    def tick(self, ctx: Context, ts: TacticState, rng: np.random.Generator, clauses: bool = True
             ) -> tuple[RobotAction, TacticState, Switch | None]:
        """One frame: clauses of the active state (first that holds fires), then the active skill (or
        sub-tactic). ``clauses=False``: the skill alone (the frame the state, or the parent's, was entered)."""
        key = self._compiled_for
        if not key or ctx.me is not key[0] or ctx.regions is not key[1] or ctx.field is not key[2] \
                or ctx.spec is not key[3]:
            if self.reference:
                return self.tick_reference(ctx, ts, rng, clauses)
            self._compile(ctx)
        return self._run[ts.state](ctx, ts, rng, clauses)  # type: ignore[no-any-return]

    def _compile(self, ctx: Context) -> None:
        key = self._compiled_for
        if key and ctx.me == key[0] and _same(ctx.regions, key[1]) and _same(ctx.field, key[2]) \
                and _same(ctx.spec, key[3]):
            # equal robot, regions, field and spec: the same code. Two controllers over one set of agents (the
            # live loop's planner and reactive fallback) each hold their own equal regions; comparing only
            # identities made them recompile every tactic each time the other had ticked it.
            self._compiled_for = (ctx.me, ctx.regions, ctx.field, ctx.spec)
            return
        self._run = codegen.compile_tactic(self, ctx)
        self._compiled_for = (ctx.me, ctx.regions, ctx.field, ctx.spec)

    def set_reference(self, on: bool = True) -> None:
        """Tick with the reference closures (``True``) or the compiled functions."""
        self.reference = on
        self._compiled_for = ()
        self._run = []
        for st in self.states:
            if st.child is not None:
                st.child.set_reference(on)

    def switch(self, ctx: Context, ts: TacticState, rng: np.random.Generator, k: int, ci: int
               ) -> tuple[RobotAction, TacticState, Switch | None]:
        """Clause ``ci`` of state ``k`` fired: draw its branch, enter the target and run the target's skill."""
        st = self.states[k]
        branches, text = st.clauses[ci][1], st.clauses[ci][2]
        target, prob = self._draw(branches, ctx, rng)
        switch = Switch(ctx.world.t, self.robot, self.tactic.name, st.name, self.states[target].name, text, prob)
        ts = self._enter(target, ctx, rng, ts.memory)
        if self.states[target].skill is None and self.states[target].child is None:
            return STOP_ACTION, ts, switch
        action, ts, _ = self._run[target](ctx, ts, rng, False)
        return action, ts, switch

    def check_finite(self, k: int, name: str, value: Any) -> None:
        if not codegen.finite(value):
            self.bad_argument(k, name, value)

    def bad_argument(self, k: int, name: str, value: Any) -> None:
        st = self.states[k]
        raise EvaluationError(f"tactic `{self.tactic.name}` on {self.robot}, state `{st.name}`: the argument "
                              f"`{name}` of {st.skill_name} is not finite ({value!r}); is something divided by "
                              "zero?")

    def bad_action(self, k: int, a: RobotAction) -> None:
        st = self.states[k]
        raise EvaluationError(f"tactic `{self.tactic.name}` on {self.robot}, state `{st.name}`: {st.skill_name} "
                              f"gave a non-finite command (vx {a.vx!r}, vy {a.vy!r}, w {a.w!r}, kick "
                              f"{a.kick_speed!r})")

    def tick_reference(self, ctx: Context, ts: TacticState, rng: np.random.Generator, clauses: bool = True
                       ) -> tuple[RobotAction, TacticState, Switch | None]:
        """The reference tick: the closures of runtime.stp.closures, the skill's argument dict."""
        st = self.states[ts.state]
        ctx.entered_at, ctx.busy, ctx.memory = ts.entered_at, ts.busy, ts.memory
        if st.child is not None:
            ctx.outcome = st.child.finished(ts.vars)
        switch = None
        for cond, branches, text in st.clauses if clauses else ():
            if cond(ctx):
                target, prob = self._draw(branches, ctx, rng)
                switch = Switch(ctx.world.t, self.robot, self.tactic.name, st.name, self.states[target].name, text,
                                prob)
                ts = self._enter(target, ctx, rng, ts.memory)
                st = self.states[target]
                clauses = False
                break
        if st.child is not None:
            action, child, inner = st.child.tick_reference(ctx, ts.vars, rng, clauses)
            return action, TacticState(ts.state, ts.entered_at, ts.samples, child, st.child.finished(child) is None,
                                       ts.memory), switch or inner
        if st.skill is None:
            return STOP_ACTION, ts, switch
        ctx.entered_at, ctx.busy, ctx.memory = ts.entered_at, ts.busy, ts.memory
        action, v, busy = st.skill.tick(ctx, self._args(st, ctx, ts.samples), ts.vars)
        return action, TacticState(ts.state, ts.entered_at, ts.samples, v, busy, ts.memory), switch

    @staticmethod
    def _draw(branches: list[tuple[Fn, int]], ctx: Context, rng: np.random.Generator) -> tuple[int, float]:
        if len(branches) == 1:
            return branches[0][1], 1.0
        u = float(rng.random())
        acc = 0.0
        for f, target in branches:
            p = float(f(ctx))
            acc += p
            if u < acc:
                return target, p
        return branches[-1][1], float(branches[-1][0](ctx))

    def state_name(self, ts: TacticState) -> str:
        """The active state's name; inside a sub-tactic, the path down to its state (``attack/get_ball``)."""
        st = self.states[ts.state]
        if st.child is not None and isinstance(ts.vars, TacticState):
            return f"{st.name}/{st.child.state_name(ts.vars)}"
        return st.name

    def finished(self, ts: TacticState) -> str | None:
        """``success``/``failure`` when the tactic is in a terminal state, else None."""
        kind = self.states[ts.state].kind
        return None if kind == "skill" else kind


def reference_tactics(controller: Any, on: bool = True) -> None:
    """Make every tactic of a controller tick with the reference closures (benchmarks and tests)."""
    for agent in controller.agents:
        bt = getattr(agent, "tactic", None)
        if isinstance(bt, BoundTactic):
            bt.set_reference(on)
