"""Native expressions (native/src/expr, runtime/native/lower.py) give the Python codegen path's values bit for bit:
every guard, branch probability, skill argument, distribution argument and `let` of a corpus tactic that calls
every built-in (and of every tactic of tactics/, examples/ and benchmarks/scenes.tactic), over random worlds of
both teams with random game situations, tactic states and memory; errors where Python raises the same error."""

from __future__ import annotations

import ast
import dataclasses
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from runtime import core
from runtime.game.state import GameSituation, GameState
from runtime.native.lower import LowerError, lower_expr, lower_tactic
from runtime.stp import codegen
from runtime.stp.closures import EvaluationError, bind, to_point
from runtime.stp.context import Context
from runtime.stp.plays import RoleTactics, bind_play
from runtime.stp.registry import default_registry
from runtime.stp.tactics import BoundTactic, TacticState, bind_params
from runtime.world.field import Field
from runtime.world.types import BallState, RobotId, RobotState, WorldState
from tactic_dsl import compile_paths, compile_source
from tactic_dsl import model as m
from tactic_dsl.registry import Param

pytestmark = pytest.mark.skipif(core.native_module() is None, reason="the native core is not built")

ROOT = Path(__file__).resolve().parent.parent
REG = default_registry()
FIELD = Field.division("B")

# every built-in world function, in several argument forms; operators on numbers and points; comparisons
CORPUS = """
tactic corpus(k: number = 2, reach: length = 0.4 m, target: point = (1 m, -0.5 m), who: robot = robot(1)) {
  start s
  state s = GoTo(target = ball + (0.3 m, 0 m), face = nearest_opponent) {
    let spot = ball
    let tally = elapsed * k
    when distance(ball, self) < reach and ball_in(own_half) -> t
    when has_ball or has_ball(nearest_teammate) or has_ball(opponent(2)) or has_ball(robot(3)) -> t
    when ball_in(field) and not ball_in(opponent_half) and ball_in(center_circle) -> t
    when ball_in(own_goal) or ball_in(opponent_goal) or ball_in(own_defense_area) -> t
    when ball_in(opponent_defense_area) or ball_in(own_goal_mouth) or ball_in(opponent_goal_mouth) -> t
    when inside(self, own_half) and inside(nearest_opponent, opponent_half) and inside(target, field) -> t
    when inside(ball + (1 m, 0 m), center_circle) or inside(who, own_defense_area) -> t
    when aimed_at(ball) or aimed_at(opponent_goal, 20 deg) or aimed_at(target, 45 deg, nearest_teammate) -> t
    when clear_path(self, opponent_goal) and clear_path(ball, target, 0.3 m) -> t
    when clear_path(ball, ball) or clear_path(self, nearest_teammate, 0 m) -> t
    when ball_toward(own_goal) or ball_toward(opponent_goal, 0.2 m, 0.5 m/s) -> t
    when ball_toward(center_circle, 0.3 m) or ball_toward(own_goal_mouth, 0 m, 0 m/s) -> t
    when ball_toward(field) or ball_toward(own_half, min_speed = 2 m/s) -> t
    when distance(ball_crossing(own_goal_mouth), own_goal) < 0.3 m -> t
    when x(ball_crossing(opponent_goal)) > 0 m or y(ball_crossing(center_circle)) < 0 m -> t
    when x(ball_crossing(own_half)) > y(ball_crossing(opponent_goal_mouth)) -> t
    when ball_speed > 1 m/s and speed < 0.5 m/s or speed(nearest_opponent) >= speed(who) -> t
    when orientation > 1 rad or orientation(opponent_nearest_ball) < -1 rad -> t
    when heading_error(ball) > 0.2 rad or heading_error(target, nearest_teammate) <= -0.1 rad -> t
    when elapsed > 1 s and time > 3 s -> t
    when x(self) - y(ball) * k > 1 m or -x(ball) / k < y(self) -> t
    when distance(self, opponent_nearest_ball) / distance(ball, ball) > 1 -> t
    when x(ball / (distance(ball, ball) / 1 m)) > 0 m or x(self) / (time - time) > 0 m/s -> t
    when y((self - ball) / k) < 0.1 m or x(2 * ball) > x(ball * 2) -> t
    when x(-ball) > x(-(self + (0 m, 0 m))) or x(self + nearest_teammate) > 1 m or y(self - target) < 0 m -> t
    when distance(ball, nearest_teammate) - distance(ball, nearest_opponent) > 0 m -> t
    when halted or stopped or running or our_kickoff or their_kickoff -> t
    when our_penalty or their_penalty or our_free_kick or their_free_kick -> t
    when our_ball_placement or their_ball_placement or our_timeout or their_timeout -> t
    when preparing or game_break or not ball_in_play -> t
    when distance(placement_target, ball) < 0.5 m or game_state_time > 2 s -> t
    when done and not (ball_speed == 0 m/s) or ball_speed != ball_speed -> t
    when distance(spot, ball) > 0.1 m or tally > 3 s -> t
    when nearest_teammate == self or nearest_opponent != opponent(0) -> t
    when has_ball(robot(x(ball) / 1 m)) or speed(opponent(y(ball) * 2 / 1 m)) > 1 m/s -> t
    when ball_toward(center_circle, 0 m, 0 m/s) -> t
    when has_ball(robot((1 m + x(ball)) / distance(ball, ball))) -> t
    when has_ball(opponent((time - time) / 1 s * ((1 m + x(ball)) / distance(ball, ball)))) -> t
  }
  state t = GetBall(speed = 1 m/s, face = target - ball) {
    when done -> s
    when elapsed > 2 s: 0.5 -> s, 0.5 -> u
  }
  success state u
}
tactic inner(spot: point = (0 m, 0 m), fast: speed = 1 m/s) {
  timeout 3 s -> missed
  start a
  state a = GoTo(target = spot, speed = fast) {
    when distance(self, spot) < 0.1 m -> ok
    after 2 tries -> missed
  }
  success state ok
  failure state missed
}
tactic outer() {
  let tries = 0
  start run
  state run = inner(spot = ball + (0.5 m, 0 m), fast = ball_speed + 1 m/s) {
    let tries = tries + 1
    when succeeded -> park
    when failed and tries < 3 -> run
    when failed -> park
  }
  state park = Block(distance = 0.5 m) { stay }
}
"""
TACTICS = dict(compile_source(CORPUS, registry=REG).tactics)
LIBRARY = compile_paths([ROOT / "tactics", ROOT / "examples", ROOT / "benchmarks" / "scenes.tactic",
                         ROOT / "tests" / "corpus" / "clean_structure.tactic"], registry=REG).library
TACTICS.update(LIBRARY.tactics)
MES = (RobotId("blue", 0), RobotId("yellow", 1))


def _codegen_fn(bt: BoundTactic, ctx: Context, e: m.Expr, params: dict[str, Any], is_point: bool) -> Any:
    """One expression compiled as codegen.compile_tactic compiles a state's: ``f(ctx, ts) -> value``."""
    gen = codegen.Generator(bt, ctx)
    gen.uses = set()
    x = gen.expr(e, params)
    if is_point:
        x = gen.point(x)
    node = gen.node(x)
    names: list[ast.expr] = [ast.Name(f"_ts{i}", ast.Store()) for i in range(6)]
    head: list[ast.stmt] = [
        ast.Assign([ast.Tuple(names, ast.Store())], ast.Name("ts", ast.Load())),
        ast.Assign([ast.Attribute(ast.Name("ctx", ast.Load()), "entered_at", ast.Store())],
                   ast.Name("_ts1", ast.Load())),
        ast.Assign([ast.Attribute(ast.Name("ctx", ast.Load()), "busy", ast.Store())], ast.Name("_ts4", ast.Load())),
        ast.Assign([ast.Attribute(ast.Name("ctx", ast.Load()), "memory", ast.Store())],
                   ast.Name("_ts5", ast.Load()))]
    body = head + codegen._prologue(gen.uses) + [ast.Return(node)]
    tree = ast.Module([ast.FunctionDef("f", codegen._args(["ctx", "ts"]), body, [], None, None)], [])
    codegen._locate(tree)
    exec(compile(tree, "<expr>", "exec"), gen.ns)  # an ast built by codegen's own Generator
    return gen.ns["f"]


class Case:
    """Every expression of one tactic bound to one robot: Python (codegen and the closures) and native roots."""

    def __init__(self, tactic: m.Tactic | BoundTactic, me: RobotId, field: Field = FIELD):
        self.bt = tactic if isinstance(tactic, BoundTactic) else BoundTactic(tactic, me, {}, REG)
        self.field = field
        self.ctx = Context(None, field, field.regions, me)  # type: ignore[arg-type]
        self.lowered = lower_tactic(self.bt, self.ctx)
        self.program = self.lowered.program
        # (tactic the expression belongs to, what, root, codegen fn, closure, is point)
        self.exprs: list[tuple[BoundTactic, str, int, Any, Any, bool]] = []
        self._walk(self.bt, self.lowered)

    def _add(self, bt: BoundTactic, what: str, e: m.Expr, root: int, is_point: bool = False) -> None:
        fn = _codegen_fn(bt, self.ctx, e, bt.params, is_point)
        self.exprs.append((bt, what, root, fn, bind(e, bt.params, REG), is_point))

    def _value(self, bt: BoundTactic, what: str, a: Any, got: Any, is_point: bool = False) -> None:
        if isinstance(a, m.Value):
            self._add(bt, what, a.expr, got, is_point)
        else:
            for i, (x, r) in enumerate(zip(a.args, got.args, strict=True)):
                self._add(bt, f"{what} draw arg {i}", x, r)

    def _walk(self, bt: BoundTactic, lt: Any) -> None:
        t = bt.tactic
        for x, (_, _, got) in zip(t.lets, lt.lets, strict=True):
            self._value(bt, f"{t.name} let {x.name}", x.value, got)
        for bs, ms, ls in zip(bt.states, t.states, lt.states, strict=True):
            where = f"{t.name}.{bs.name}"
            for ci, c in enumerate(bs.model_clauses):
                self._add(bt, f"{where} guard {ci} `{c.text}`", c.condition, ls.guards[ci])
                for bi, b in enumerate(c.branches):
                    self._add(bt, f"{where} guard {ci} branch {bi}", b.probability, ls.probabilities[ci][bi])
            for x, (_, _, got) in zip(ms.lets, ls.lets, strict=True):
                self._value(bt, f"{where} let {x.name}", x.value, got)
            if ms.call is not None:
                for q in REG.skills[ms.call.skill].params:
                    a = ms.call.args.get(q.name)
                    if a is not None:
                        got = ls.args.get(q.name) if isinstance(a, m.Value) else ls.samples[q.name]
                        self._value(bt, f"{where} arg {q.name}", a, got, q.type == "point")
            if bs.child is not None:
                self._walk(bs.child, ls.child)


_CASES: dict[tuple[str, RobotId], Case] = {}


def case(name: str, me: RobotId) -> Case:
    if (name, me) not in _CASES:
        _CASES[name, me] = Case(TACTICS[name], me)
    return _CASES[name, me]


def _memory_value(type_name: str, rng: np.random.Generator) -> Any:
    if type_name == "point":
        return (float(rng.uniform(-4.5, 4.5)), float(rng.uniform(-3, 3)))
    if type_name == "bool":
        return bool(rng.random() < 0.5)
    return float(rng.uniform(0, 5))


def _same(a: Any, b: Any) -> bool:
    """Bit-identical values: numbers by float.hex (and the same bool-ness), points item by item."""
    if isinstance(a, bool) or isinstance(b, bool):
        return type(a) is type(b) and a == b
    if isinstance(a, float | int) and isinstance(b, float | int):
        return float(a).hex() == float(b).hex()
    if type(a) is tuple and type(b) is tuple and len(a) == len(b) == 2:
        return all(_same(x, y) for x, y in zip(a, b, strict=True))
    return type(a) is type(b) and a == b


def _python(f: Any, *args: Any) -> Any:
    try:
        return f(*args)
    except (EvaluationError, KeyError, TypeError, ValueError, OverflowError, ZeroDivisionError) as e:
        msg = repr(e.args[0]) if isinstance(e, KeyError) else str(e)
        return ("error", type(e).__name__, msg)


def _reference(closure: Any, is_point: bool, ctx: Context) -> Any:
    """The reference evaluator's value (a point argument as ``to_point`` makes it)."""
    return to_point(ctx, closure(ctx)) if is_point else closure(ctx)


def check(c: Case, ws: WorldState, rng: np.random.Generator) -> int:
    """Every expression of the case on ``ws`` with a random tactic state: native == codegen == closures."""
    entered_at = ws.t - float(rng.uniform(0, 5))
    busy = bool(rng.random() < 0.6)
    outcome = [None, "success", "failure"][int(rng.integers(3))]
    memories: dict[int, tuple[Any, ...]] = {}
    n = 0
    for bt, what, root, fn, closure, is_point in c.exprs:
        mem = memories.get(id(bt))
        if mem is None:
            mem = memories[id(bt)] = tuple(_memory_value(s.type, rng) for s in bt.tactic.memory)
        ctx = Context(ws, c.field, c.ctx.regions, c.bt.robot, entered_at=entered_at, busy=busy, memory=mem,
                      outcome=outcome)
        ts = TacticState(0, entered_at, (), None, busy, mem)
        want = _python(fn, ctx, ts)
        ref = _python(_reference, closure, is_point, ctx)
        (got,) = c.program.evaluate_each([root], ctx)
        assert _same(want, ref), (what, want, ref)
        if isinstance(want, tuple) and want[:1] == ("error",):
            assert got[:2] == want[:2] and (got[1] == "TypeError" or got[2] == want[2]), (what, want, got)
        else:
            assert _same(got, want), (what, ws, want, got)
        n += 1
    return n


# ---- random worlds: both teams, the ball on region edges or anywhere, still or rolling along an axis

_SPOTS = [(0.0, 0.0), (-4.5, 0.0), (4.5, 0.0), (-4.5, 0.5), (4.5, -0.5), (-3.5, 1.0), (3.5, -1.0), (0.5, 0.0),
          (0.0, 3.0), (-4.68, 0.2), (4.6, 0.49)]


@st.composite
def worlds(draw: st.DrawFn) -> tuple[WorldState, int]:
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)

    def u(a: float, b: float) -> float:
        return float(rng.uniform(a, b))

    ball_at = draw(st.one_of(st.sampled_from(_SPOTS), st.tuples(st.floats(-4.8, 4.8), st.floats(-3.3, 3.3))))
    motion = draw(st.sampled_from(["still", "x", "y", "free", "tiny"]))
    vx, vy = {"still": (0.0, 0.0), "x": (u(-5, 5), 0.0), "y": (0.0, u(-5, 5)), "free": (u(-5, 5), u(-5, 5)),
              "tiny": (1e-13, u(-1, 1))}[motion]
    ball = BallState(ball_at[0], ball_at[1], vx, vy, 0.0)
    robots: dict[RobotId, RobotState] = {}
    for team in ("blue", "yellow"):
        n = draw(st.integers(0, 6))
        ids = sorted(rng.choice(11, size=n, replace=False).tolist())
        for i in ids:
            if rng.random() < 0.25:
                x, y = ball.x + u(-0.15, 0.15), ball.y + u(-0.15, 0.15)
            elif robots and rng.random() < 0.2:  # on top of another robot: ties in `nearest`
                x, y, *_ = list(robots.values())[int(rng.integers(len(robots)))]
            else:
                x, y = u(-4.6, 4.6), u(-3.1, 3.1)
            robots[RobotId(team, int(i))] = RobotState(x, y, u(-math.pi, math.pi), u(-2, 2) * (rng.random() < 0.8),
                                                       u(-2, 2) * (rng.random() < 0.8), u(-5, 5),
                                                       bool(rng.random() < 0.3))
    me = draw(st.integers(0, 1))
    if draw(st.integers(0, 9)) > 0:  # mostly, the robot the tactic runs on is on the field
        r = MES[me]
        robots.setdefault(r, RobotState(u(-4.6, 4.6), u(-3.1, 3.1), u(-math.pi, math.pi), u(-2, 2), u(-2, 2)))
        robots = dict(sorted(robots.items()))
    t = u(0, 20)
    target = draw(st.one_of(st.none(), st.tuples(st.floats(-4, 4), st.floats(-3, 3))))
    game = GameSituation(state=draw(st.sampled_from(list(GameState))), since=u(0, t),
                         ball_in_play=draw(st.booleans()), placement_target=target)
    return WorldState(t, ball, robots, game), me


@given(worlds())
@settings(max_examples=400, deadline=None)
def test_corpus_every_builtin_is_pythons(w: tuple[WorldState, int]) -> None:
    ws, me = w
    c = case("corpus", MES[me])
    assert check(c, ws, np.random.default_rng(int(ws.t * 1e6))) == len(c.exprs)


@given(worlds())
@settings(max_examples=150, deadline=None)
def test_corpus_on_division_a_is_pythons(w: tuple[WorldState, int]) -> None:
    """The regions folded into the program are the field's: Division A's (a larger field, wider goals)."""
    ws, me = w
    key = ("corpus A", MES[me])
    if key not in _CASES:
        _CASES[key] = Case(TACTICS["corpus"], MES[me], Field.division("A"))
    c = _CASES[key]
    assert check(c, ws, np.random.default_rng(int(ws.t * 1e6))) == len(c.exprs)


def test_corpus_covers_every_builtin() -> None:
    """The corpus calls every built-in world function of the registry (so the test above checks them all)."""
    called: set[str] = set()

    def walk(x: Any) -> None:
        if isinstance(x, list | tuple):
            for y in x:
                walk(y)
        elif isinstance(x, dict):
            for y in x.values():
                walk(y)
        elif dataclasses.is_dataclass(x):
            if isinstance(x, m.Call):
                called.add(x.func)
            for f in dataclasses.fields(x):
                walk(getattr(x, f.name))

    walk(TACTICS["corpus"])
    assert called >= set(REG.functions), sorted(set(REG.functions) - called)
    assert len(case("corpus", MES[0]).exprs) > 40


def test_sub_tactic_outcomes_and_bound_arguments_are_pythons() -> None:
    """A state running a sub-tactic: its outcome guards, and the child's arguments bound to world expressions."""
    c = case("outer", MES[0])
    whats = [w for _, w, *_ in c.exprs]
    assert any("inner.a arg target" in w for w in whats) and any("`succeeded`" in w for w in whats)
    rng = np.random.default_rng(11)
    for _ in range(300):
        ws, _ = _numpy_world(rng, 0)
        assert check(c, ws, rng) == len(c.exprs)


@pytest.mark.parametrize("name", sorted(LIBRARY.plays))
def test_play_bound_tactics_are_pythons(name: str) -> None:
    """The tactics a play puts on its robots (arguments bound to the play's parameters and to `role(NAME)`)."""
    play = LIBRARY.plays[name]
    chosen = {r.name: RobotId("blue", i) for i, r in enumerate(play.roles)}
    params = bind_params(play.params, {}, {}, REG, f"play `{name}`")
    bound: list[BoundTactic] = []
    for agent in bind_play(play, params, chosen, LIBRARY, REG):
        t = agent.tactic
        bound.extend(t.bound if isinstance(t, RoleTactics) else [t])
    rng = np.random.default_rng(sum(map(ord, name)))
    n = 0
    for bt in bound:
        c = Case(bt, bt.robot)
        for _ in range(60):
            ws, _ = _numpy_world(rng, 0)
            n += check(c, ws, rng)
    assert bound and n == 60 * sum(len(Case(bt, bt.robot).exprs) for bt in bound)


@pytest.mark.parametrize("name", sorted(n for n in TACTICS if n != "corpus"))
def test_library_tactics_are_pythons(name: str) -> None:
    rng = np.random.default_rng(sum(map(ord, name)))
    n = 0
    for i, me in enumerate(MES):
        c = case(name, me)
        for _ in range(150):
            ws, _ = _numpy_world(rng, i)
            n += check(c, ws, rng)
    assert n == 150 * sum(len(case(name, me).exprs) for me in MES)


def _numpy_world(rng: np.random.Generator, me: int) -> tuple[WorldState, int]:
    """A random world of both teams for the library tactics (the ball rolling or still, random game states)."""
    def u(a: float, b: float) -> float:
        return float(rng.uniform(a, b))

    still = rng.random() < 0.3
    ball = BallState(u(-4.6, 4.6), u(-3.1, 3.1), 0.0 if still else u(-5, 5), 0.0 if still else u(-5, 5))
    robots = {}
    for team in ("blue", "yellow"):
        for i in range(int(rng.integers(0, 6))):
            robots[RobotId(team, i)] = RobotState(u(-4.6, 4.6), u(-3.1, 3.1), u(-math.pi, math.pi), u(-2, 2),
                                                  u(-2, 2), u(-5, 5), bool(rng.random() < 0.3))
    robots.setdefault(MES[me], RobotState(u(-4.6, 4.6), u(-3.1, 3.1), u(-math.pi, math.pi)))
    states = list(GameState)
    game = GameSituation(state=states[int(rng.integers(len(states)))], since=u(0, 3),
                         ball_in_play=bool(rng.random() < 0.5),
                         placement_target=(u(-4, 4), u(-3, 3)) if rng.random() < 0.5 else None)
    return WorldState(u(3, 20), ball, dict(sorted(robots.items())), game), me


def test_every_library_tactic_lowers() -> None:
    """Coverage: every tactic of the library has a native form for robots of either team (none calls a plugin)."""
    for name, t in TACTICS.items():
        for me in MES:
            lowered = lower_tactic(BoundTactic(t, me, {}, REG), Context(None, FIELD, FIELD.regions, me))  # type: ignore[arg-type]
            assert len(lowered.states) == len(t.states), name


def test_plugin_function_is_not_lowerable() -> None:
    reg = REG.copy()
    reg.function("lucky", returns="bool", params=[Param("p", "number")], doc="a plugin")(lambda ctx, p: p > 0.5)
    t = compile_source("tactic t() {\n  start s\n  state s = Stop() {\n    when lucky(0.7) or has_ball -> s\n  }\n}\n",
                       registry=reg).tactics["t"]
    bt = BoundTactic(t, MES[0], {}, reg)
    with pytest.raises(LowerError, match="function `lucky` is a Python plugin"):
        lower_tactic(bt, Context(None, FIELD, FIELD.regions, MES[0]))  # type: ignore[arg-type]


def test_malformed_program_is_refused() -> None:
    native = core.native_module()
    assert native is not None
    ops = native.expr_opcodes()
    with pytest.raises(ValueError, match="node 0: child 1 does not come before it"):
        native.NativeProgram([(ops["not"][0], 1, 0, 0), (ops["bool"][0], 1, 0, 0)], [], [])
    with pytest.raises(ValueError, match="unknown opcode 200"):
        native.NativeProgram([(200, 0, 0, 0)], [], [])
    with pytest.raises(ValueError, match="operand out of range"):
        native.NativeProgram([(ops["num"][0], 3, 0, 0)], [1.0], [])


def test_robot_not_on_the_field_is_pythons_error() -> None:
    c = case("corpus", MES[0])
    ws = WorldState(5.0, BallState(0.0, 0.0), {MES[0]: RobotState(1.0, 1.0, 0.0)})
    ctx = Context(ws, FIELD, FIELD.regions, MES[0], memory=((0.0, 0.0), 1.0))
    guard = next(r for _, what, r, *_ in c.exprs if "speed(who)" in what)
    with pytest.raises(EvaluationError, match="robot blue1 is not on the field"):
        c.program.evaluate([guard], ctx)


def test_lower_expr_one_expression() -> None:
    """``lower_expr``: one expression's own program, the value Python gives; None without a context or for a plugin."""
    t = TACTICS["defender"]
    bt = BoundTactic(t, MES[0], {}, REG)
    cond = bt.states[0].model_clauses[0].condition
    ctx0 = Context(None, FIELD, FIELD.regions, MES[0])  # type: ignore[arg-type]
    got = lower_expr(cond, bt.params, REG, ctx0)
    assert got is not None and lower_expr(cond, bt.params, REG) is None
    prog, root = got
    rng = np.random.default_rng(5)
    for _ in range(50):
        ws, _ = _numpy_world(rng, 0)
        ctx = Context(ws, FIELD, FIELD.regions, MES[0])
        (v,) = prog.eval([root], ws, ("blue", 0))
        assert v == ("bool", bind(cond, bt.params, REG)(ctx))
