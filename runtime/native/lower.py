"""Tactic expressions lowered to the native core's flat program (native/src/expr, issue 25).

``lower_tactic(bt, ctx)`` turns the checked and bound expression trees of a ``BoundTactic`` - the guards of its
clauses (the timeout first, as the tactic runs them), the branch probabilities, the skill arguments, the
distributions' arguments and the `let`s of the tactic and of each state, and the same of every sub-tactic - into
one ``Program``: nodes (opcode and up to three operands, children before parents), numbers and regions, handed to
Rust once. The trees are walked as runtime/stp/codegen.py walks them: parameters bound (a parameter bound to a
world expression inlined with its own parameters), constants folded by the reference evaluator itself, calls of
built-ins that depend only on their arguments, the robot or the field folded by calling the built-in with the
robot's context, point arguments converted as ``to_point`` does. So a native value is the Python value, bit for bit.

Plugin world functions (registered by users in Python, or a built-in's name given another implementation) are
not native: the lowering raises ``LowerError`` naming the function. ``lower_tactic(bt, ctx, partial=True)``
lowers every other expression and leaves None for each one that has none: the native automaton calls only those
back into Python (runtime/native/tactics.py), the native evaluator itself never calls Python.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from runtime import core
from runtime.game.state import GameState
from runtime.stp import predicates as p
from runtime.stp.closures import _bind
from runtime.stp.codegen import FOLD_ERRORS, _constant
from runtime.stp.context import Context
from runtime.stp.tactics import BoundTactic
from runtime.stp.tags import depends_of
from runtime.world.field import Circle, Rect, Segment
from runtime.world.types import RobotId
from tactic_dsl import model as m
from tactic_dsl.game_states import STATE_PREDICATES
from tactic_dsl.registry import REGISTRY, Registry

__all__ = ["LowerError", "LoweredTactic", "Lowering", "Program", "lower_expr", "lower_tactic"]


class LowerError(ValueError):
    """A tactic (or expression) has no native form: it calls a Python plugin function, or names something the
    native core does not know. The tactic then runs in Python."""


_OPS: dict[str, tuple[int, int]] = {}


def opcodes() -> dict[str, tuple[int, int]]:
    """The native opcodes by name: (opcode, number of child nodes), from the extension itself."""
    if not _OPS:
        native = core.native_module()
        if native is None:
            raise LowerError("the native core is not built (scripts/build-native)")
        _OPS.update(native.expr_opcodes())
    return _OPS


# built-in implementation -> the opcode's name; the arguments are passed in the signature's order
_BUILTINS: dict[Any, str] = {
    p.ball: "ball", p.nearest_teammate: "nearest_teammate", p.nearest_opponent: "nearest_opponent",
    p.opponent_nearest_ball: "opponent_nearest_ball", p.robot: "robot_of", p.opponent: "opponent_of",
    p.self_: "self", p.has_ball: "has_ball", p.ball_in: "ball_in", p.inside: "inside", p.aimed_at: "aimed_at",
    p.clear_path: "clear_path", p.ball_toward: "ball_toward", p.ball_crossing: "ball_crossing",
    p.distance: "distance", p.ball_speed: "ball_speed", p.speed: "speed", p.orientation: "orientation",
    p.heading_error: "heading_error", p.elapsed: "elapsed", p.time: "time", p.x: "x", p.y: "y",
    p.ball_in_play: "ball_in_play", p.placement_target: "placement_target", p.game_state_time: "game_state_time",
}
_GAME_ORDER = {s.value: i for i, s in enumerate(GameState)}  # the native GameState's order (native/src/game.rs)
# the game-state predicates' implementations (made in a loop in runtime.stp.predicates) -> their states' bit mask
_STATE_MASKS: dict[Any, int] = {
    REGISTRY.functions[name].impl: sum(1 << _GAME_ORDER[s] for s in states)
    for name, (states, _) in STATE_PREDICATES.items()
}
_CMP = ("<", "<=", ">", ">=", "==", "!=")
_UNSET = object()


@dataclass(slots=True)
class _L:
    """A lowered expression: its node, or (not yet a node) its constant value; the kind when known."""

    node: int | None
    value: Any = _UNSET
    kind: str = "any"

    @property
    def const(self) -> bool:
        return self.node is None


@dataclass
class Program:
    """A lowered program: nodes (opcode, a, b, c), numbers and regions, and the native object built from them."""

    nodes: list[tuple[int, int, int, int]]
    nums: list[float]
    regions: list[Any]
    _native: Any = None

    @property
    def native(self) -> Any:
        """The ``runtime._native.NativeProgram`` of these arrays (built once)."""
        if self._native is None:
            mod = core.native_module()
            if mod is None:
                raise LowerError("the native core is not built (scripts/build-native)")
            self._native = mod.NativeProgram(self.nodes, self.nums, self.regions)
        return self._native

    # ---- values between Python and the native program (tests, benchmarks)

    def tagged(self, v: Any) -> tuple[Any, ...]:
        """A Python value in the native program's tagged form."""
        t = type(v)
        if t is bool:
            return ("bool", v)
        if t is float or t is int:
            return ("num", float(v))
        if t is RobotId:
            return ("robot", v.team, v.id)
        if t is tuple and len(v) == 2:
            return ("point", float(v[0]), float(v[1]))
        if v is None:
            return ("none",)
        for i, r in enumerate(self.regions):
            if r is v or r == v:
                return ("region", i)
        raise LowerError(f"value {v!r} has no native form in this program")

    def untagged(self, v: tuple[Any, ...]) -> Any:
        """A tagged native value as the Python value."""
        tag = v[0]
        if tag in ("num", "bool"):
            return v[1]
        if tag == "point":
            return (v[1], v[2])
        if tag == "robot":
            return RobotId(v[1], v[2])
        if tag == "region":
            return self.regions[v[1]]
        if tag == "none":
            return None
        raise AssertionError(f"unknown native value {v!r}")

    def evaluate(self, roots: list[int], ctx: Context) -> list[Any]:
        """The values of ``roots`` natively in ``ctx`` (its world, robot, entered_at, busy, memory, outcome);
        raises as Python would."""
        out = self.native.eval(roots, ctx.world, (ctx.me.team, ctx.me.id), ctx.entered_at, ctx.busy,
                               [self.tagged(v) for v in ctx.memory], ctx.outcome)
        return [self.untagged(v) for v in out]

    def evaluate_each(self, roots: list[int], ctx: Context) -> list[Any]:
        """Like ``evaluate``, an error given as ("error", exception class name, message) in its place."""
        out = self.native.eval_each(roots, ctx.world, (ctx.me.team, ctx.me.id), ctx.entered_at, ctx.busy,
                                    [self.tagged(v) for v in ctx.memory], ctx.outcome)
        return [v if v[0] == "error" else self.untagged(v) for v in out]


class Lowering:
    """Builds one program from expression trees, for one robot's context (its field, regions and robot)."""

    def __init__(self, registry: Registry, ctx: Context):
        self.reg = registry
        self.ctx = ctx
        self.ops = opcodes()
        self.nodes: list[tuple[int, int, int, int]] = []
        self.nums: list[float] = []
        self.regions: list[Any] = []
        self._num_index: dict[str, int] = {}  # float.hex -> index (-0.0 and 0.0 apart)
        self._dedup: dict[tuple[int, int, int, int], int] = {}

    def program(self) -> Program:
        return Program(list(self.nodes), list(self.nums), list(self.regions))

    # ---- nodes and constants

    def emit(self, name: str, a: int = 0, b: int = 0, c: int = 0) -> int:
        key = (self.ops[name][0], a, b, c)
        got = self._dedup.get(key)
        if got is None:
            got = self._dedup[key] = len(self.nodes)
            self.nodes.append(key)
        return got

    def num(self, v: float) -> int:
        k = float(v).hex()
        i = self._num_index.get(k)
        if i is None:
            i = self._num_index[k] = len(self.nums)
            self.nums.append(float(v))
        return i

    def region(self, r: Any) -> int:
        for i, x in enumerate(self.regions):
            if x is r:
                return i
        self.regions.append(r)
        return len(self.regions) - 1

    def const(self, v: Any) -> int:
        """The node of a constant value."""
        t = type(v)
        if t is bool:
            return self.emit("bool", int(v))
        if t is float or t is int:
            if t is int and abs(v) > 2**53:
                raise LowerError(f"the whole number {v} has no exact native form")
            return self.emit("num", self.num(v))
        if t is tuple and len(v) == 2 and all(type(x) in (float, int) and type(x) is not bool for x in v):
            return self.emit("point_const", self.num(v[0]), self.num(v[1]))
        if t is RobotId:
            if v.team not in ("blue", "yellow") or abs(v.id) > 2**53:
                raise LowerError(f"robot {v} has no native form")
            return self.emit("robot", 0 if v.team == "blue" else 1, self.num(v.id))
        if t in (Rect, Circle, Segment):
            return self.emit("region", self.region(v))
        if v is None:
            return self.emit("none")
        raise LowerError(f"the constant {v!r} ({t.__name__}) has no native form")

    def node(self, e: _L) -> int:
        return self.const(e.value) if e.node is None else e.node

    # ---- expressions (the walk of codegen.Generator.expr)

    def root(self, e: m.Expr, params: dict[str, Any], is_point: bool = False) -> int:
        """The node of an expression (as a point when ``is_point``: a robot's centre, a region's anchor)."""
        x = self.expr(e, params)
        if is_point:
            x = self.point(x)
        return self.node(x)

    def expr(self, e: m.Expr, params: dict[str, Any]) -> _L:
        if _constant(e, params):  # folded by the reference evaluator itself: the same value
            try:
                v = _bind(e, params, self.reg)[0](None)  # type: ignore[arg-type]
            except FOLD_ERRORS:
                pass  # not folded, as codegen: it raises when evaluated
            else:
                return _L(None, v, _kind(v))
        if isinstance(e, m.ParamRef):
            pv = params[e.name]
            inner = getattr(pv, "expr", None)
            if inner is None:
                raise LowerError(f"parameter `{e.name}` is bound to a Python function ({pv!r})")
            return self.expr(inner, pv.env)
        if isinstance(e, m.Done):
            return _L(self.emit("done"), kind="bool")
        if isinstance(e, m.MemRef):
            return _L(self.emit("mem", e.slot))
        if isinstance(e, m.Outcome):
            if e.outcome not in ("success", "failure"):
                raise LowerError(f"unknown sub-tactic outcome {e.outcome!r}")
            return _L(self.emit("outcome", 1 if e.outcome == "success" else 2), kind="bool")
        if isinstance(e, m.PointExpr):
            x, y = self.expr(e.x, params), self.expr(e.y, params)
            return _L(self.emit("point", self.node(x), self.node(y)), kind="point")
        if isinstance(e, m.Call):
            return self.call(e, params)
        if isinstance(e, m.Unary):
            o = self.expr(e.operand, params)
            if e.op == "not":
                return _L(self.emit("not", self.node(o)), kind="bool")
            return _L(self.emit("neg", self.node(o)), kind="num" if o.kind == "num" else "point")
        if isinstance(e, m.Binary):
            a, b = self.expr(e.left, params), self.expr(e.right, params)
            kind = "num" if a.kind == "num" and b.kind == "num" else "any"
            return _L(self.emit(e.op, self.node(a), self.node(b)), kind=kind)
        if isinstance(e, m.Compare):
            a, b = self.expr(e.left, params), self.expr(e.right, params)
            if e.op not in _CMP:
                raise LowerError(f"unknown comparison {e.op!r}")
            return _L(self.emit(e.op, self.node(a), self.node(b)), kind="bool")
        if isinstance(e, m.Logic):
            parts = [self.node(self.expr(o, params)) for o in e.operands]
            if not parts:
                raise LowerError(f"`{e.op}` of nothing")
            out = parts[-1]  # a and b and c = a and (b and c): the same truth, evaluated left to right
            for q in reversed(parts[:-1]):
                out = self.emit(e.op, q, out)
            if len(parts) == 1:  # bool(a)
                out = self.emit("not", self.emit("not", out))
            return _L(out, kind="bool")
        raise LowerError(f"the expression kind `{e.kind}` has no native form")

    def point(self, a: _L) -> _L:
        """The value as a point (``codegen.Generator.point``): a constant region's anchor folded."""
        if a.const:
            if type(a.value) is tuple:
                return a
            if a.kind == "region":
                return _L(None, a.value.anchor, "point")
        elif a.kind == "point":
            return a
        return _L(self.emit("to_point", self.node(a)), kind="point")

    def call(self, e: m.Call, params: dict[str, Any]) -> _L:
        sig = self.reg.functions.get(e.func)
        if sig is None or sig.impl is None:
            raise LowerError(f"function `{e.func}` has no implementation in the registry")
        impl = sig.impl
        dep = depends_of(impl)
        ps = [q for q in sig.params if q.name in e.args]
        args = []
        for q in ps:
            a = self.expr(e.args[q.name], params)
            if q.type == "point":
                a = self.point(a)
            args.append(a)
        if dep in ("pure", "me", "field") and all(a.const for a in args):
            try:
                v = impl(self.ctx, **{q.name: a.value for q, a in zip(ps, args, strict=True)})
            except FOLD_ERRORS:
                pass  # not folded, as codegen
            else:
                return _L(None, v, _kind(v))
        mask = _STATE_MASKS.get(impl)
        if mask is not None:
            return _L(self.emit("state_in", mask), kind="bool")
        name = _BUILTINS.get(impl)
        if name is None:
            raise LowerError(f"function `{e.func}` is a Python plugin (or a built-in's name given another "
                             "implementation): it has no native form, the tactic runs in Python")
        if len(ps) != len(sig.params) or len(ps) != self.ops[name][1]:
            missing = ", ".join(q.name for q in sig.params if q.name not in e.args)
            raise LowerError(f"function `{e.func}` is called without its argument(s) {missing}")
        kids = [self.node(a) for a in args] + [0] * (3 - len(args))
        return _L(self.emit(name, *kids), kind=_RETURNS.get(sig.returns, "any"))


_RETURNS = {"bool": "bool", "point": "point", "robot": "robot", "region": "region"}


def _kind(v: Any) -> str:
    t = type(v)
    if t is bool:
        return "bool"
    if t is float or t is int:
        return "num"
    if t is tuple:
        return "point"
    if t is RobotId:
        return "robot"
    if t in (Rect, Circle, Segment):
        return "region"
    return "any"


@dataclass
class LoweredSample:
    """A distribution's draw (``uniform``, ``normal``, ``choice``, ``uniform_in``) and its arguments' roots."""

    dist: str
    args: list[int | None]  # None: no native form (lowered with ``partial``)


@dataclass
class LoweredState:
    """One state's roots: guards and branch probabilities by clause, skill arguments and lets."""

    name: str
    # the roots; None for an expression with no native form (only when lowered with ``partial``)
    guards: list[int | None] = field(default_factory=list)  # by clause, as the tactic runs them (the timeout first)
    probabilities: list[list[int | None]] = field(default_factory=list)  # by clause, by branch
    args: dict[str, int] = field(default_factory=dict)  # skill arguments evaluated each tick (points as points)
    samples: dict[str, LoweredSample] = field(default_factory=dict)  # skill arguments drawn on entry
    lets: list[tuple[int, str, int | LoweredSample | None]] = field(default_factory=list)  # (slot, name, root/draw)
    child: LoweredTactic | None = None  # a state that runs a sub-tactic


@dataclass
class LoweredTactic:
    """A bound tactic's expressions as roots of one program (shared with its sub-tactics)."""

    name: str
    program: Program
    lets: list[tuple[int, str, int | LoweredSample | None]]
    states: list[LoweredState]


def _root(lw: Lowering, e: m.Expr, params: dict[str, Any], is_point: bool, partial: bool) -> int | None:
    """``lw.root``; with ``partial`` None instead of ``LowerError`` (the nodes made before the error stay in the
    program, unreachable from any root)."""
    if not partial:
        return lw.root(e, params, is_point)
    try:
        return lw.root(e, params, is_point)
    except LowerError:
        return None


def _lower_value(lw: Lowering, a: m.Value | m.Sample, params: dict[str, Any], is_point: bool = False,
                 partial: bool = False) -> int | LoweredSample | None:
    if isinstance(a, m.Value):
        return _root(lw, a.expr, params, is_point, partial)
    return LoweredSample(a.dist, [_root(lw, x, params, False, partial) for x in a.args])


def _lower_into(lw: Lowering, bt: BoundTactic, partial: bool = False) -> LoweredTactic:
    params = bt.params
    t = bt.tactic
    lets = [(x.slot, x.name, _lower_value(lw, x.value, params, False, partial)) for x in t.lets]
    states = []
    for st, ms in zip(bt.states, t.states, strict=True):
        out = LoweredState(st.name)
        for c in st.model_clauses:
            out.guards.append(_root(lw, c.condition, params, False, partial))
            out.probabilities.append([_root(lw, b.probability, params, False, partial) for b in c.branches])
        out.lets = [(x.slot, x.name, _lower_value(lw, x.value, params, False, partial)) for x in ms.lets]
        if ms.call is not None:
            sig = bt.registry.skills[ms.call.skill]
            for q in sig.params:
                a = ms.call.args.get(q.name)
                if a is None:
                    continue
                v = _lower_value(lw, a, params, q.type == "point", partial)
                if isinstance(v, LoweredSample):
                    out.samples[q.name] = v
                elif v is not None:
                    out.args[q.name] = v
        if st.child is not None:
            out.child = _lower_into(lw, st.child, partial)
        states.append(out)
    return LoweredTactic(t.name, Program([], [], []), lets, states)


def lower_tactic(bt: BoundTactic, ctx: Context, partial: bool = False) -> LoweredTactic:
    """Every expression of ``bt`` (and its sub-tactics) for the robot of ``ctx``, as one native program;
    raises ``LowerError`` when one has no native form (a plugin function) - or, with ``partial``, gives None as
    the root of each such expression (called back into Python by the native automaton)."""
    lw = Lowering(bt.registry, ctx)
    out = _lower_into(lw, bt, partial)
    prog = lw.program()

    def share(x: LoweredTactic) -> None:
        x.program = prog
        for s in x.states:
            if s.child is not None:
                share(s.child)

    share(out)
    return out


def lower_expr(e: m.Expr, params: dict[str, Any], registry: Registry, ctx: Context | None = None,
               is_point: bool = False) -> tuple[Any, int] | None:
    """One expression as ``(NativeProgram, root)`` for the robot of ``ctx`` (its robot and field fold the calls
    of ``self``, ``robot(n)`` and the regions, as codegen folds them), a point argument as a point when
    ``is_point``; None when it has no native form (a plugin function) or no context is given."""
    if ctx is None:
        return None
    lw = Lowering(registry, ctx)
    try:
        root = lw.root(e, params, is_point)
    except LowerError:
        return None
    return lw.program().native, root
