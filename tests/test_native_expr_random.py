"""Random well-typed expression trees (numbers, truth values, points, robots, regions; every built-in, operator,
comparison, parameter, memory slot, `done` and sub-tactic outcome, nested) evaluate natively to the Python
codegen path's and the reference closures' values bit for bit, or raise the same error, on random worlds."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from test_native_expr import FIELD, MES, REG, TACTICS, _codegen_fn, _python, _same, worlds

from runtime import core
from runtime.native.lower import Lowering
from runtime.stp.closures import bind
from runtime.stp.context import Context
from runtime.stp.tactics import BoundTactic, TacticState, WorldParam
from runtime.world.field import REGION_NAMES
from runtime.world.types import WorldState
from tactic_dsl import model as m
from tactic_dsl.game_states import STATE_PREDICATES

pytestmark = pytest.mark.skipif(core.native_module() is None, reason="the native core is not built")

BT = BoundTactic(TACTICS["navigator"], MES[0], {}, REG)  # any bound tactic: codegen's Generator reads its registry
PARAMS: dict[str, Any] = {"k": 2.0, "spot": (1.0, -0.5), "aim": WorldParam(m.Call(func="ball"), {}, REG),
                          "far": WorldParam(m.Binary(op="*", left=m.Num(value=2.0), right=m.Call(func="ball_speed")),
                                            {}, REG)}
MEMORY_TYPES = ("num", "point", "bool", "robot")  # the memory slots' kinds: slot i holds MEMORY_TYPES[i]


def call(name: str, *args: m.Expr) -> m.Call:
    sig = REG.functions[name]
    return m.Call(func=name, args={p.name: a for p, a in zip(sig.params, args, strict=True)})


numbers = st.one_of(st.sampled_from([0.0, -0.0, 1.0, 0.5, -2.0, 3.0, 1e-12]), st.floats(-6, 6, width=64))


def _binary(t: Any) -> m.Expr:
    return m.Binary(op=t[0], left=t[1], right=t[2])


def _compare(t: Any) -> m.Expr:
    return m.Compare(op=t[0], left=t[1], right=t[2])


def _leaf(kind: str) -> st.SearchStrategy[m.Expr]:
    if kind == "num":
        return st.one_of(numbers.map(lambda v: m.Num(value=v)), st.just(m.ParamRef(name="k")),
                         st.just(m.ParamRef(name="far")), st.just(m.MemRef(name="n", slot=0)),
                         st.sampled_from([call(f) for f in ("ball_speed", "elapsed", "time", "game_state_time")]),
                         st.sampled_from([call(f, call("self")) for f in ("speed", "orientation")]))
    if kind == "point":
        return st.one_of(st.sampled_from([call("ball"), call("placement_target"), m.ParamRef(name="spot"),
                                          m.ParamRef(name="aim"), m.MemRef(name="p", slot=1)]),
                         st.tuples(numbers, numbers).map(lambda t: m.PointExpr(x=m.Num(value=t[0]),
                                                                               y=m.Num(value=t[1]))))
    if kind == "robot":
        return st.one_of(st.sampled_from([call(f) for f in ("self", "nearest_teammate", "nearest_opponent",
                                                             "opponent_nearest_ball")] + [m.MemRef(name="r", slot=3)]),
                         st.integers(-1, 7).map(lambda i: call("robot", m.Num(value=float(i)))),
                         st.integers(-1, 7).map(lambda i: call("opponent", m.Num(value=float(i)))))
    if kind == "region":
        return st.sampled_from([call(n) for n in REGION_NAMES])
    return st.one_of(st.booleans().map(lambda b: m.BoolConst(value=b)), st.just(m.Done()),
                     st.just(m.MemRef(name="b", slot=2)),
                     st.sampled_from([m.Outcome(outcome="success"), m.Outcome(outcome="failure")]),
                     st.sampled_from([call(f) for f in (*STATE_PREDICATES, "ball_in_play")]))


def expr(kind: str, depth: int) -> st.SearchStrategy[m.Expr]:
    """A well-typed tree of ``kind`` (num, point, robot, region, bool), at most ``depth`` levels."""
    if depth <= 0:
        return _leaf(kind)
    sub = depth - 1
    num, point, robot, region, boolean = (expr(k, sub) for k in ("num", "point", "robot", "region", "bool"))
    where = st.one_of(point, robot, region)  # what a point parameter takes (a robot's centre, a region's anchor)
    if kind == "num":
        return st.one_of(
            _leaf("num"),
            st.tuples(st.sampled_from("+-*/"), num, num).map(_binary),
            num.map(lambda a: m.Unary(op="-", operand=a)),
            st.tuples(where, where).map(lambda t: call("distance", *t)),
            st.tuples(st.sampled_from(["x", "y"]), where).map(lambda t: call(t[0], t[1])),
            st.tuples(st.sampled_from(["speed", "orientation"]), robot).map(lambda t: call(t[0], t[1])),
            st.tuples(where, robot).map(lambda t: call("heading_error", *t)))
    if kind == "point":
        return st.one_of(
            _leaf("point"),
            st.tuples(num, num).map(lambda t: m.PointExpr(x=t[0], y=t[1])),
            st.tuples(st.sampled_from("+-"), where, where).map(_binary),
            st.tuples(num, where).map(lambda t: m.Binary(op="*", left=t[0], right=t[1])),
            st.tuples(st.sampled_from("*/"), where, num).map(_binary),
            point.map(lambda a: m.Unary(op="-", operand=a)),
            region.map(lambda r: call("ball_crossing", r)))
    if kind in ("robot", "region"):
        if kind == "robot":
            return st.one_of(_leaf("robot"), num.map(lambda a: call("robot", a)),
                             num.map(lambda a: call("opponent", a)))
        return _leaf("region")
    return st.one_of(
        _leaf("bool"),
        st.tuples(st.sampled_from(["<", "<=", ">", ">=", "==", "!="]), num, num).map(_compare),
        st.tuples(st.sampled_from(["==", "!="]), point, point).map(_compare),
        st.tuples(st.sampled_from(["==", "!="]), robot, robot).map(_compare),
        st.tuples(st.sampled_from(["and", "or"]), st.lists(boolean, min_size=2, max_size=3)).map(
            lambda t: m.Logic(op=t[0], operands=t[1])),  # type: ignore[arg-type]
        boolean.map(lambda a: m.Unary(op="not", operand=a)),
        robot.map(lambda r: call("has_ball", r)),
        region.map(lambda r: call("ball_in", r)),
        st.tuples(where, region).map(lambda t: call("inside", *t)),
        st.tuples(where, num, robot).map(lambda t: call("aimed_at", *t)),
        st.tuples(where, where, num).map(lambda t: call("clear_path", *t)),
        st.tuples(region, num, num).map(lambda t: call("ball_toward", *t)))


@given(st.sampled_from(["num", "point", "robot", "bool", "bool"]).flatmap(lambda k: st.tuples(st.just(k), expr(k, 3))),
       worlds(), st.integers(0, 2**32 - 1), st.booleans())
@settings(max_examples=500, deadline=None)
def test_random_expressions_are_pythons(ke: tuple[str, m.Expr], w: tuple[WorldState, int], seed: int,
                                        as_point: bool) -> None:
    kind, e = ke
    ws, me_i = w
    me = MES[me_i]
    rng = np.random.default_rng(seed)
    is_point = as_point and kind in ("point", "robot")
    ctx0 = Context(None, FIELD, FIELD.regions, me)  # type: ignore[arg-type]
    lw = Lowering(REG, ctx0)
    root = lw.root(e, PARAMS, is_point)
    program = lw.program()
    memory = (float(rng.uniform(-3, 3)), (float(rng.uniform(-4, 4)), float(rng.uniform(-3, 3))),
              bool(rng.random() < 0.5), MES[int(rng.integers(2))])
    busy = bool(rng.random() < 0.5)
    entered_at = ws.t - float(rng.uniform(0, 4))
    outcome = [None, "success", "failure"][int(rng.integers(3))]
    ctx = Context(ws, FIELD, FIELD.regions, me, entered_at=entered_at, busy=busy, memory=memory, outcome=outcome)
    fn = _codegen_fn(BT, ctx0, e, PARAMS, is_point)
    want = _python(fn, ctx, TacticState(0, entered_at, (), None, busy, memory))
    closure = bind(e, PARAMS, REG)
    ref = _python(lambda c: closure(c), ctx)
    (got,) = program.evaluate_each([root], ctx)
    if not is_point:  # the closures give the value before a point argument's conversion
        assert _same(want, ref), (e, want, ref)
    if isinstance(want, tuple) and want[:1] == ("error",):
        assert got[:2] == want[:2] and (got[1] == "TypeError" or got[2] == want[2]), (e, want, got)
    else:
        assert _same(got, want), (e, ws, want, got)


@pytest.mark.parametrize("e", [
    call("opponent", m.Binary(op="/", left=m.ParamRef(name="k"), right=m.Num(value=1.8e-151))),  # folded: huge
    call("robot", m.Binary(op="/", left=m.MemRef(name="n", slot=0), right=m.Num(value=1.8e-151))),  # at run time
    call("opponent", m.Binary(op="/", left=m.ParamRef(name="k"), right=m.Num(value=0.0))),  # k / 0 when folded
])
def test_a_number_no_robot_has_raises_the_same_error_on_both_cores(e: m.Expr) -> None:
    """Shirt numbers beyond 64 bits (found by the random test): one EvaluationError everywhere, raised when the
    expression is evaluated (a constant that cannot be folded is not folded, on codegen and the lowering alike)."""
    ws = WorldState(t=1.0, ball=(0.0, 0.0, 0.0, 0.0, 0.0), robots={})  # type: ignore[arg-type]
    ctx0 = Context(None, FIELD, FIELD.regions, MES[0])  # type: ignore[arg-type]
    lw = Lowering(REG, ctx0)
    root = lw.root(e, PARAMS, False)
    memory = (1.0, (0.0, 0.0), False, MES[1])
    ctx = Context(ws, FIELD, FIELD.regions, MES[0], memory=memory)
    want = _python(_codegen_fn(BT, ctx0, e, PARAMS, False), ctx, TacticState(0, 0.0, (), None, False, memory))
    ref = _python(lambda c: bind(e, PARAMS, REG)(c), ctx)
    (got,) = lw.program().evaluate_each([root], ctx)
    assert want[:1] == ("error",) and want == ref and got == want, (want, ref, got)
