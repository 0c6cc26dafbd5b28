"""Tactic states compiled to Python functions: the transition function g and the skill's arguments of one state
in one function, built from the checked expression trees (DESIGN section 4, issue 11).

For each state of a ``BoundTactic`` the compiler builds a Python ``ast`` made only of registry calls, constants
and locals (never the file's text) and compiles it once with ``compile()``:

* ``run(ctx, ts, rng)``: the state's clauses in order (the first that holds hands over to the tactic's switch,
  which draws the branch and enters the target), else the skill's operator with its arguments evaluated;
* ``skill(ctx, ts)``: the skill part alone, for the frame a state is entered.

What it saves against the closures of ``evaluate.bind`` (the reference, kept for conditions outside tactics
and as the specification in tests): one call per registry function instead of a closure per tree node, types
known at compile time (no dispatch on numbers, points, robots and regions), constants folded - including calls
of built-ins that only depend on the field (regions), on the robot (``self``, ``robot(1)``) or on constant
arguments - and world queries with constant arguments (``ball_in(own_half)``, ``ball_toward(own_goal)``) computed
once per world picture and shared by every robot that sees it (``Context.memo``). Skill arguments go to the
skill positionally (``run(ctx, V, *arguments)``) when it has that entry - or to the function its
``specialized_run(spec, constant arguments)`` gives for the robot, with the other arguments only (when that
function carries its text, ``__tactic_source__``, in the simple form ``_inline`` accepts, the text is written into
the state's function instead of called); a plugin skill gets its argument dict. A world query whose arguments are
constants may have a specializer (``tags.specializes``): its function of ``ctx`` alone is called instead.

Values are bit-identical to the reference: constants are folded by the reference evaluator itself, and every
operation is the same Python float operation in the same order. A non-finite argument or action (e.g. a
division by zero over the world) raises an ``EvaluationError`` naming the tactic, state and argument.

Dependency tags on built-in functions (``depends(kind)`` in runtime.stp.tags): ``pure`` (arguments only),
``me`` (the robot the tactic runs on), ``field`` (the field and its regions), ``world`` (the world picture and
the arguments, shared per frame); untagged functions (plugins) are called every time with generic conversions.
"""

from __future__ import annotations

import ast
import copy
import inspect
import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from tactic_dsl import model as m
from tactic_dsl.registry import Registry

from ..world.types import BallState, RobotAction, RobotId, RobotState
from .ast_lock import AST_LOCK  # every ast.parse and compile(tree) here runs under it
from .closures import EvaluationError, _bind, binary, divide, negate, to_point
from .context import Context, robot_spec
from .tags import SPECIALIZE_ATTR, depends_of, written_out_as

# What folding a constant may raise (a constant robot number beyond 64 bits, 1/0, int(inf)...): then the
# expression is not folded and raises when it is evaluated, in the world, as the reference closures do.
FOLD_ERRORS = (EvaluationError, ArithmeticError, ValueError, TypeError)

if TYPE_CHECKING:
    from .tactics import BoundTactic

INF = math.inf


# one slot number per shared world query (function, constant arguments), across all tactics
_SLOTS: dict[tuple[Any, ...], int] = {}


def _kind_of_value(v: Any) -> str:
    t = type(v)
    if t is bool:
        return "bool"
    if t is float or t is int:
        return "num"
    if t is tuple:
        return "point"
    if t is RobotId:
        return "robot"
    if hasattr(v, "contains") and hasattr(v, "anchor"):
        return "region"
    return "any"


_RETURN_KIND = {"scalar": "num", "bool": "bool", "point": "point", "region": "region", "robot": "robot"}


def robot_point(robots: dict[RobotId, Any], who: RobotId) -> tuple[float, float]:
    r = robots.get(who)
    if r is None:
        raise EvaluationError(f"robot {who} is not on the field")
    return (r.x, r.y)


_SIGNATURES: dict[Any, tuple[list[str], bool] | None] = {}


def _positional(impl: Callable[..., Any], names: list[str]) -> bool:
    """Whether ``impl`` takes (ctx, *these parameters in this order), so it can be called positionally."""
    if impl not in _SIGNATURES:
        try:
            ps = list(inspect.signature(impl).parameters.values())[1:]
            _SIGNATURES[impl] = ([p.name for p in ps], all(
                p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD) for p in ps))
        except (TypeError, ValueError):
            _SIGNATURES[impl] = None
    got = _SIGNATURES[impl]
    return got is not None and got[1] and got[0] == names


class _E:
    """A compiled expression: an ast node (or a constant value) and its kind."""

    __slots__ = ("node", "value", "const", "kind")

    def __init__(self, node: ast.expr | None, kind: str, value: Any = None, const: bool = False):
        self.node, self.kind, self.value, self.const = node, kind, value, const


def _name(n: str) -> ast.Name:
    return ast.Name(n, ast.Load())


def _call(f: str, *args: ast.expr, keywords: list[ast.keyword] | None = None) -> ast.Call:
    return ast.Call(_name(f), list(args), keywords or [])


_CMP_OPS: dict[str, type[ast.cmpop]] = {"<": ast.Lt, "<=": ast.LtE, ">": ast.Gt, ">=": ast.GtE, "==": ast.Eq,
                                        "!=": ast.NotEq}
_BIN_OPS: dict[str, type[ast.operator]] = {"+": ast.Add, "-": ast.Sub, "*": ast.Mult, "/": ast.Div}


class Generator:
    """Builds the functions of one bound tactic for one context (robot, field, regions)."""

    def __init__(self, tactic: BoundTactic, ctx: Context):
        self.bt = tactic
        self.reg: Registry = tactic.registry
        self.ctx = ctx
        self.ns: dict[str, Any] = {"__builtins__": {"bool": bool, "type": type, "tuple": tuple},
                                   "_rp": robot_point, "_tp": to_point, "_bin": binary, "_div": divide,
                                   "_neg": negate, "_U": _UNSET, "_INF": INF, "_finite": finite,
                                   "_hypot": math.hypot}
        self._consts: dict[int, str] = {}
        self.uses: set[str] = set()
        self._temps = 0

    def temp(self) -> int:
        self._temps += 1
        return self._temps

    # ---- constants and names

    def const(self, v: Any) -> ast.expr:
        if type(v) in (float, int, bool, str) or v is None:
            return ast.Constant(v)
        key = id(v)
        name = self._consts.get(key)
        if name is None:
            name = self._consts[key] = f"_k{len(self._consts)}"
            self.ns[name] = v
        return _name(name)

    def bind_name(self, prefix: str, v: Any) -> str:
        name = f"_{prefix}{len(self.ns)}"
        self.ns[name] = v
        return name

    def local(self, n: str) -> ast.Name:
        self.uses.add(n)
        return _name(n)

    def node(self, e: _E) -> ast.expr:
        if e.const:
            return self.const(e.value)
        assert e.node is not None
        return e.node

    # ---- expressions

    def expr(self, e: m.Expr, params: dict[str, Any]) -> _E:
        if _constant(e, params):  # folded by the reference evaluator itself: the same value
            try:
                v = _bind(e, params, self.reg)[0](None)  # type: ignore[arg-type]
            except FOLD_ERRORS:
                pass  # e.g. opponent(1e300): not folded, so it raises when evaluated, as the closures do
            else:
                return _E(None, _kind_of_value(v), v, True)
        if isinstance(e, m.ParamRef):
            pv = params[e.name]
            inner = getattr(pv, "expr", None)
            if inner is not None:  # a parameter bound to a world expression: inline its tree
                return self.expr(inner, pv.env)
            return _E(_call(self.bind_name("p", pv), self.local("ctx")), "any")
        if isinstance(e, m.Done):
            return _E(ast.UnaryOp(ast.Not(), _ts(4)), "bool")  # not ctx.busy (set from ts[4] at the top)
        if isinstance(e, m.MemRef):  # ctx.memory[slot]: the tactic's memory, set from the tactic state
            return _E(ast.Subscript(_attr(self.local("ctx"), "memory"), ast.Constant(e.slot), ast.Load()), "any")
        if isinstance(e, m.Outcome):  # ctx.outcome == "success": the sub-tactic's end, set from the tactic state
            return _E(ast.Compare(_attr(self.local("ctx"), "outcome"), [ast.Eq()], [ast.Constant(e.outcome)]),
                      "bool")
        if isinstance(e, m.PointExpr):
            x, y = self.expr(e.x, params), self.expr(e.y, params)
            return _E(ast.Tuple([self.node(x), self.node(y)], ast.Load()), "point")
        if isinstance(e, m.Call):
            return self.call(e, params)
        if isinstance(e, m.Unary):
            o = self.expr(e.operand, params)
            if e.op == "not":
                return _E(ast.UnaryOp(ast.Not(), _truth(self.node(o))), "bool")
            if o.kind == "num":
                return _E(ast.UnaryOp(ast.USub(), self.node(o)), "num")
            return _E(_call("_neg", self.local("ctx"), self.node(o)), "point")
        if isinstance(e, m.Binary):
            a, b = self.expr(e.left, params), self.expr(e.right, params)
            if a.kind == "num" and b.kind == "num":
                if e.op != "/":
                    return _E(ast.BinOp(self.node(a), _BIN_OPS[e.op](), self.node(b)), "num")
                if b.const and b.value != 0:
                    return _E(ast.BinOp(self.node(a), ast.Div(), self.node(b)), "num")
                return _E(_call("_div", self.node(a), self.node(b)), "num")
            return _E(_call("_bin", self.local("ctx"), ast.Constant(e.op), self.node(a), self.node(b)), "any")
        if isinstance(e, m.Compare):
            a, b = self.expr(e.left, params), self.expr(e.right, params)
            return _E(ast.Compare(self.node(a), [_CMP_OPS[e.op]()], [self.node(b)]), "bool")
        if isinstance(e, m.Logic):
            parts = [self.expr(o, params) for o in e.operands]
            op = ast.And() if e.op == "and" else ast.Or()
            return _E(_call("bool", ast.BoolOp(op, [_truth(self.node(p)) for p in parts])), "bool")
        raise AssertionError(f"unknown expression kind {e.kind}")

    def point(self, a: _E) -> _E:
        """The value as a point (a robot stands for its centre, a region for its anchor), as ``to_point``."""
        if a.const:
            if type(a.value) is tuple:
                return a
            if a.kind == "region":
                return _E(None, "point", a.value.anchor, True)
            if a.kind == "robot":
                # ((_r[0], _r[1]) if (_r := R.get(who)) is not None else _rp(R, who)): robot_point written out
                who = self.const(a.value)
                r = ast.NamedExpr(ast.Name("_r", ast.Store()),
                                  ast.Call(ast.Attribute(self.local("R"), "get", ast.Load()), [who], []))
                xy = ast.Tuple([_item(_name("_r"), RX), _item(_name("_r"), RY)], ast.Load())
                out = _E(ast.IfExp(ast.Compare(r, [ast.IsNot()], [ast.Constant(None)]), xy,
                                   _call("_rp", self.local("R"), who)), "point")
                out.value = a.value  # the robot, for _coords
                return out
        elif a.kind == "point":
            return a
        elif a.kind == "robot":
            return _E(_call("_rp", self.local("R"), self.node(a)), "point")
        elif a.kind == "region":
            return _E(ast.Attribute(self.node(a), "anchor", ast.Load()), "point")
        return _E(_call("_tp", self.local("ctx"), self.node(a)), "point")

    def call(self, e: m.Call, params: dict[str, Any]) -> _E:
        sig = self.reg.functions.get(e.func)
        if sig is None or sig.impl is None:
            raise EvaluationError(f"function `{e.func}` has no implementation in the registry")
        impl = sig.impl
        dep = depends_of(impl)
        ps = [p for p in sig.params if p.name in e.args]
        args = []
        for p in ps:
            a = self.expr(e.args[p.name], params)
            if p.type == "point":
                a = self.point(a)
            args.append(a)
        kind = _RETURN_KIND.get(sig.rtype.kind, "any") if dep is not None else "any"
        if dep in ("pure", "me", "field") and all(a.const for a in args):
            try:
                v = impl(self.ctx, **{p.name: a.value for p, a in zip(ps, args, strict=True)})
            except FOLD_ERRORS:
                pass  # raises when evaluated instead
            else:
                return _E(None, _kind_of_value(v) if kind == "any" else kind, v, True)
        inline = _INLINES.get(written_out_as(impl))
        if inline is not None:  # a few one-line built-ins, written out: the same operations
            return _E(inline(self, args), kind)
        names = [p.name for p in ps]
        shared = dep == "world" and all(a.const for a in args)  # one value per world picture
        key = (impl, *(a.value for a in args))
        call_impl, call_args = impl, args
        if shared:
            special = getattr(impl, SPECIALIZE_ATTR, None)
            fn = special(**{n: a.value for n, a in zip(names, args, strict=True)}) if special is not None else None
            if fn is not None:  # its own function of ctx for these constant arguments: no arguments to pass
                call_impl, call_args = fn, []
        f = self.bind_name("f", call_impl)
        if not call_args or _positional(call_impl, names):
            node: ast.expr = _call(f, self.local("ctx"), *[self.node(a) for a in call_args])
        else:
            node = _call(f, self.local("ctx"), keywords=[ast.keyword(n, self.node(a))
                                                        for n, a in zip(names, call_args, strict=True)])
        if shared:
            try:
                slot = _SLOTS.setdefault(key, len(_SLOTS))
            except TypeError:  # an unhashable constant: no sharing
                return _E(node, kind)
            # (_t if (_t := F.get(slot, _U)) is not _U else F.setdefault(slot, call))
            t = ast.Name("_t", ast.Store())
            got = ast.NamedExpr(t, ast.Call(ast.Attribute(self.local("F"), "get", ast.Load()),
                                            [ast.Constant(slot), _name("_U")], []))
            miss = ast.Call(ast.Attribute(self.local("F"), "setdefault", ast.Load()), [ast.Constant(slot), node], [])
            node = ast.IfExp(ast.Compare(got, [ast.IsNot()], [_name("_U")]), _name("_t"), miss)
        return _E(node, kind)


def _constant(e: m.Expr, params: dict[str, Any]) -> bool:
    """The reference evaluator's rule for a constant tree (``evaluate._bind``): no call, no ``done``, no
    parameter bound to a world expression."""
    if isinstance(e, m.Num | m.BoolConst):
        return True
    if isinstance(e, m.ParamRef):
        return e.name in params and not callable(params[e.name])
    if isinstance(e, m.Call | m.Done):
        return False
    if isinstance(e, m.PointExpr):
        return _constant(e.x, params) and _constant(e.y, params)
    if isinstance(e, m.Unary):
        return _constant(e.operand, params)
    if isinstance(e, m.Binary | m.Compare):
        return _constant(e.left, params) and _constant(e.right, params)
    if isinstance(e, m.Logic):
        return all(_constant(o, params) for o in e.operands)
    return False


def _truth(n: ast.expr) -> ast.expr:
    """``n`` where only its truth is used: without a ``bool(...)`` around it."""
    if isinstance(n, ast.Call) and isinstance(n.func, ast.Name) and n.func.id == "bool" and len(n.args) == 1:
        return n.args[0]
    return n


def _attr(base: ast.expr, name: str) -> ast.Attribute:
    return ast.Attribute(base, name, ast.Load())


def _item(base: ast.expr, i: int) -> ast.Subscript:
    return ast.Subscript(base, ast.Constant(i), ast.Load())


def _ts(i: int) -> ast.Name:
    """Field ``i`` of the tactic state, unpacked into ``_ts0`` .. ``_ts5`` at the top of a state function."""
    return _name(f"_ts{i}")


# named-tuple fields the generated code reads by index (a tuple subscript is cheaper than a field's descriptor)
BX, BY, BVX, BVY = 0, 1, 2, 3  # BallState
RX, RY, RHAS_BALL = 0, 1, 6  # RobotState
AVX, AVY, AW, AKICK = 0, 1, 2, 4  # RobotAction
assert BallState._fields[:4] == ("x", "y", "vx", "vy")
assert (RobotState._fields[RX], RobotState._fields[RY]) == ("x", "y")
assert RobotState._fields[RHAS_BALL] == "has_ball"
assert tuple(RobotAction._fields[i] for i in (AVX, AVY, AW, AKICK)) == ("vx", "vy", "w", "kick_speed")


def _pure(n: ast.expr) -> bool:
    """A node that reads a local, a constant or an attribute or constant index of one: evaluating it twice or in
    another order is the same."""
    while isinstance(n, ast.Attribute | ast.Subscript):
        if isinstance(n, ast.Subscript) and not isinstance(n.slice, ast.Constant):
            return False
        n = n.value
    return isinstance(n, ast.Name | ast.Constant)


def _coords(gen: Generator, e: _E) -> tuple[ast.expr, ast.expr]:
    """x and y of a point-valued compiled expression, evaluating it once."""
    if e.const:
        return gen.const(e.value[0]), gen.const(e.value[1])
    if e.kind == "point" and type(e.value) is RobotId:
        # a robot's centre: (_dN := R.get(who) or _rp(R, who))[0], _dN[1] (_rp raises: the robot is not there)
        tmp = f"_d{gen.temp()}"
        who = gen.const(e.value)
        got = ast.BoolOp(ast.Or(), [ast.Call(ast.Attribute(gen.local("R"), "get", ast.Load()), [who], []),
                                    _call("_rp", gen.local("R"), who)])
        return _item(ast.NamedExpr(ast.Name(tmp, ast.Store()), got), RX), _item(_name(tmp), RY)
    n = gen.node(e)
    if isinstance(n, ast.Tuple) and len(n.elts) == 2 and all(_pure(x) for x in n.elts):
        return n.elts[0], n.elts[1]
    tmp = f"_d{gen.temp()}"
    first = ast.Subscript(ast.NamedExpr(ast.Name(tmp, ast.Store()), n), ast.Constant(0), ast.Load())
    return first, ast.Subscript(_name(tmp), ast.Constant(1), ast.Load())


def _inline_ball(gen: Generator, args: list[_E]) -> ast.expr:
    b = gen.local("B")
    return ast.Tuple([_item(b, BX), _item(b, BY)], ast.Load())  # ball(): (ctx.world.ball.x, ...ball.y)


def _inline_ball_speed(gen: Generator, args: list[_E]) -> ast.expr:
    b = gen.local("B")
    return _call("_hypot", _item(b, BVX), _item(b, BVY))  # ball_speed(): math.hypot(b.vx, b.vy)


def _inline_elapsed(gen: Generator, args: list[_E]) -> ast.expr:
    # elapsed(): ctx.elapsed = ctx.world.t - ctx.entered_at
    return ast.BinOp(_attr(gen.local("w"), "t"), ast.Sub(), _ts(1))  # ctx.entered_at is ts[1]


def _inline_distance(gen: Generator, args: list[_E]) -> ast.expr:
    (ax, ay), (bx, by) = _coords(gen, args[0]), _coords(gen, args[1])
    # distance(a, b): math.hypot(a[0] - b[0], a[1] - b[1]); a is evaluated before b
    return _call("_hypot", ast.BinOp(ax, ast.Sub(), bx), ast.BinOp(ay, ast.Sub(), by))


def _inline_has_ball(gen: Generator, args: list[_E]) -> ast.expr:
    # has_ball(who): bool(r and r.has_ball) for r = ctx.world.robots.get(who)
    tmp = f"_h{gen.temp()}"
    got = ast.NamedExpr(ast.Name(tmp, ast.Store()),
                        ast.Call(ast.Attribute(gen.local("R"), "get", ast.Load()), [gen.node(args[0])], []))
    return _call("bool", ast.BoolOp(ast.And(), [got, _item(_name(tmp), RHAS_BALL)]))


# the writers of the built-ins tagged ``written_out(name)`` (runtime.stp.tags; a registry's own ``ball`` is called)
_INLINES: dict[str | None, Callable[[Generator, list[_E]], ast.expr]] = {
    "ball": _inline_ball, "ball_speed": _inline_ball_speed, "elapsed": _inline_elapsed, "distance": _inline_distance,
    "has_ball": _inline_has_ball}


class _Unset:
    __slots__ = ()

    def __repr__(self) -> str:
        return "<unset>"


_UNSET = _Unset()


def _prologue(uses: set[str]) -> list[ast.stmt]:
    """Locals the body reads: the world, its robots, the per-frame memo."""
    out: list[ast.stmt] = []

    def assign(name: str, value: ast.expr) -> None:
        out.append(ast.Assign([ast.Name(name, ast.Store())], value))

    if "R" in uses or "F" in uses or "w" in uses or "B" in uses:
        assign("w", ast.Attribute(_name("ctx"), "world", ast.Load()))
    if "R" in uses:
        assign("R", ast.Attribute(_name("w"), "robots", ast.Load()))
    if "B" in uses:
        assign("B", ast.Attribute(_name("w"), "ball", ast.Load()))
    if "F" in uses:
        # F = ctx.memo if ctx.memo_world is w else ctx.new_memo(w)
        assign("F", ast.IfExp(ast.Compare(ast.Attribute(_name("ctx"), "memo_world", ast.Load()), [ast.Is()],
                                          [_name("w")]),
                              ast.Attribute(_name("ctx"), "memo", ast.Load()),
                              ast.Call(ast.Attribute(_name("ctx"), "new_memo", ast.Load()), [_name("w")], [])))
    return out


def _args(names: list[str]) -> ast.arguments:
    return ast.arguments(posonlyargs=[], args=[ast.arg(n) for n in names], vararg=None, kwonlyargs=[],
                         kw_defaults=[], kwarg=None, defaults=[])


def compile_tactic(bt: BoundTactic, ctx: Context) -> list[Any]:
    """The function of every state of ``bt`` for robots seen through ``ctx``:
    ``run(ctx, ts, rng, clauses=True) -> (action, ts', None)``, or the clause's switch; ``clauses=False`` runs
    the skill alone (the frame the state is entered)."""
    assert len(bt.state_type._fields) == 6  # unpacked into _ts0 .. _ts5
    gen = Generator(bt, ctx)
    ns = gen.ns
    ns["_switch"] = bt.switch
    ns["_TS"] = bt.state_type
    ns["_new"] = tuple.__new__
    ns["_STOP"] = bt.stop_action
    ns["_bad_arg"] = bt.bad_argument
    ns["_bad_action"] = bt.bad_action
    module: list[ast.stmt] = []
    for k, (st, ms) in enumerate(zip(bt.states, bt.tactic.states, strict=True)):
        params = bt.params
        # the clauses, in order: the first that holds switches
        gen.uses = set()
        tests: list[ast.stmt] = []
        for ci, c in enumerate(st.model_clauses):
            cond = gen.expr(c.condition, params)
            test = gen.node(cond) if not cond.const else ast.Constant(bool(cond.value))
            test = _truth(test)  # truth is all an `if` needs
            tests.append(ast.If(test, [ast.Return(_call("_switch", _name("ctx"), _name("ts"), _name("rng"),
                                                        ast.Constant(k), ast.Constant(ci)))], []))
            if cond.const and cond.value:
                break  # later clauses can never fire
        skill = _skill_body(gen, bt, k, st, ms)
        head: list[ast.stmt] = [
            ast.Assign([ast.Tuple([ast.Name(f"_ts{i}", ast.Store()) for i in range(6)], ast.Store())], _name("ts")),
            ast.Assign([ast.Attribute(_name("ctx"), "entered_at", ast.Store())],
                       _ts(1)),
            ast.Assign([ast.Attribute(_name("ctx"), "busy", ast.Store())],
                       _ts(4))]
        if bt.tactic.memory:  # ctx.memory = ts[5]
            head.append(ast.Assign([ast.Attribute(_name("ctx"), "memory", ast.Store())],
                                   _ts(5)))
        if st.child is not None:  # ctx.outcome = child.finished(ts[3])
            fin = gen.bind_name("fin", st.child.finished)
            head.append(ast.Assign([ast.Attribute(_name("ctx"), "outcome", ast.Store())],
                                   _call(fin, _ts(3))))
        body = head + _prologue(gen.uses) + ([ast.If(_name("clauses"), tests, [])] if tests else []) + skill
        args = _args(["ctx", "ts", "rng", "clauses"])
        args.defaults = [ast.Constant(True)]
        module.append(ast.FunctionDef(f"run_{k}", args, body, [], None, None))
    tree = ast.Module(module, [])
    _locate(tree)
    with AST_LOCK:
        code = compile(tree, f"<tactic {bt.tactic.name} on {bt.robot}>", "exec")
    exec(code, ns)  # runs the definitions of the ast built above; no text of any file is executed
    return [ns[f"run_{k}"] for k in range(len(bt.states))]


def _locate(tree: ast.AST) -> None:
    """``ast.fix_missing_locations`` for a tree made here (every node on line 1), without its generic walk."""
    stack = [tree]
    while stack:
        n = stack.pop()
        if getattr(n, "_located", False):  # an inlined skill's copy: placed already
            continue
        if "lineno" in n._attributes:
            n.lineno = n.end_lineno = 1  # type: ignore[attr-defined]
            n.col_offset = n.end_col_offset = 0  # type: ignore[attr-defined]
        for f in n._fields:
            v = getattr(n, f, None)
            if isinstance(v, list):
                stack.extend(x for x in v if isinstance(x, ast.AST))
            elif isinstance(v, ast.AST):
                stack.append(v)


def _skill_body(gen: Generator, bt: BoundTactic, k: int, st: Any, ms: m.State) -> list[ast.stmt]:
    """Statements that evaluate the skill's arguments, check them, run the skill and return."""
    if st.child is not None:
        # a, c, sw = child.tick(ctx, ts[3], rng, clauses); return a, TS(ts[0..2], c, fin(c) is None, ts[5]), sw
        tick = gen.bind_name("child", st.child.tick)
        fin = gen.bind_name("fin", st.child.finished)
        unpack = ast.Tuple([ast.Name(n, ast.Store()) for n in ("a", "c", "sw")], ast.Store())
        run = ast.Assign([unpack], _call(tick, _name("ctx"), _ts(3),
                                         _name("rng"), _name("clauses")))
        busy = ast.Compare(_call(fin, _name("c")), [ast.Is()], [ast.Constant(None)])
        new = _call("_new", _name("_TS"), ast.Tuple(
            [_ts(i) for i in range(3)]
            + [_name("c"), busy, _ts(5)], ast.Load()))
        return [run, ast.Return(ast.Tuple([_name("a"), new, _name("sw")], ast.Load()))]
    if st.skill is None:
        return [ast.Return(ast.Tuple([_name("_STOP"), _name("ts"), ast.Constant(None)], ast.Load()))]
    sig = gen.reg.skills[ms.call.skill]  # type: ignore[union-attr]
    stmts: list[ast.stmt] = []
    values: list[ast.expr] = []
    fixed: dict[str, Any] = {}  # the arguments with one value for the run
    for i, p in enumerate(sig.params):
        a = ms.call.args.get(p.name)  # type: ignore[union-attr]
        is_point = p.type == "point"
        if a is None:
            values.append(ast.Constant(None))
            fixed[p.name] = None
            continue
        if isinstance(a, m.Value):
            e = gen.expr(a.expr, bt.params)
            if is_point:
                e = gen.point(e)
            if e.const:
                bt.check_finite(k, p.name, e.value)
                values.append(gen.const(e.value))
                fixed[p.name] = e.value
                continue
            node = gen.node(e)
            kind = e.kind
        else:  # drawn on entry: ts.samples[j]
            j = next(j for n, j, _ in st.sampled if n == p.name)
            node = ast.Subscript(_ts(2), ast.Constant(j), ast.Load())
            if is_point:
                # (_t if type(_t := sample) is tuple else _tp(ctx, _t))
                got = ast.NamedExpr(ast.Name("_t", ast.Store()), node)
                node = ast.IfExp(ast.Compare(_call("type", got), [ast.Is()], [_name("tuple")]), _name("_t"),
                                 _call("_tp", _name("ctx"), _name("_t")))
            kind = "sample"  # checked when drawn
        var = f"a{i}"
        stmts.append(ast.Assign([ast.Name(var, ast.Store())], node))
        values.append(_name(var))
        check = _nonfinite_test(var, kind)
        if check is not None:
            stmts.append(ast.If(check,
                                [ast.Expr(_call("_bad_arg", ast.Constant(k), ast.Constant(p.name), _name(var)))], []))
    skill = st.skill
    fast = getattr(skill, "run", None)
    ts_vars = _ts(3)
    special = getattr(skill, "specialized_run", None)
    specialized = special(robot_spec(gen.ctx), fixed) if special is not None else None
    inlined = None
    if specialized is not None:  # the skill's own function for this robot and these constant arguments
        fn, names = specialized
        pos = {p.name: i for i, p in enumerate(sig.params)}
        inputs = [_name("ctx"), ts_vars, *[values[pos[n]] for n in names]]
        inlined = _inline(gen, fn, inputs)
        if inlined is not None:  # its text written into this function: no call, the same statements
            stmts.extend(inlined[0])
            call = inlined[1]
        else:
            call = _call(gen.bind_name("s", fn), *inputs)
    elif fast is not None:
        f = gen.bind_name("s", fast)
        call = _call(f, _name("ctx"), ts_vars, *values)
    else:  # a plugin skill: the argument dict of the SkillImpl protocol
        f = gen.bind_name("s", skill.tick)
        d = ast.Dict([ast.Constant(p.name) for p in sig.params], values)
        call = _call(f, _name("ctx"), d, ts_vars)
    unpack = ast.Tuple([ast.Name("a", ast.Store()), ast.Name("v", ast.Store()), ast.Name("b", ast.Store())],
                       ast.Store())
    stmts.append(ast.Assign([unpack], call))
    # a non-finite action: (vx - vx) + ... is nan unless all are finite
    fields_of = _action_fields(gen, call) if inlined is not None else None
    if fields_of is not None:  # the inlined text builds the action from locals and constants: read those
        parts = [ast.BinOp(copy.copy(fields_of[i]), ast.Sub(), copy.copy(fields_of[i])) for i in (AVX, AVY, AW, AKICK)]
    else:
        parts = [ast.BinOp(_item(_name("a"), i), ast.Sub(), _item(_name("a"), i)) for i in (AVX, AVY, AW, AKICK)]
    total: ast.expr = parts[0]
    for q in parts[1:]:
        total = ast.BinOp(total, ast.Add(), q)
    stmts.append(ast.If(ast.Compare(total, [ast.NotEq()], [ast.Constant(0.0)]),
                        [ast.Expr(_call("_bad_action", ast.Constant(k), _name("a")))], []))
    fields: list[ast.expr] = [_ts(i) for i in range(3)]
    fields += [_name("v"), _name("b"), _ts(5)]
    new_ts = _call("_new", _name("_TS"), ast.Tuple(fields, ast.Load()))
    return [*stmts, ast.Return(ast.Tuple([_name("a"), new_ts, ast.Constant(None)], ast.Load()))]


_SCOPES = (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda, ast.ClassDef, ast.ListComp, ast.SetComp, ast.DictComp,
           ast.GeneratorExp, ast.Global, ast.Nonlocal, ast.Return, ast.Yield, ast.YieldFrom, ast.Await, ast.Try,
           ast.With, ast.For, ast.While, ast.Delete, ast.Import, ast.ImportFrom)


_TEMPLATES: dict[str, Any] = {}  # a skill's text -> (parameter names, body, returned expression, locals) or None


def _template(src: str) -> Any:
    """``src`` parsed once and checked for the simple form ``_inline`` writes in (None: not of that form)."""
    if src in _TEMPLATES:
        return _TEMPLATES[src]
    out = None
    try:
        with AST_LOCK:
            tree = ast.parse(src)
    except SyntaxError:
        tree = None
    fdef = tree.body[0] if tree is not None and len(tree.body) == 1 else None
    if isinstance(fdef, ast.FunctionDef) and not fdef.decorator_list:
        a = fdef.args
        body, last = fdef.body[:-1], fdef.body[-1]
        if not (a.posonlyargs or a.vararg or a.kwonlyargs or a.kwarg or a.defaults) \
                and isinstance(last, ast.Return) and last.value is not None:
            stored: set[str] = set()
            simple = True
            for n in (x for stmt in body for x in ast.walk(stmt)):
                if isinstance(n, _SCOPES):
                    simple = False
                elif isinstance(n, ast.Name) and not isinstance(n.ctx, ast.Load):
                    stored.add(n.id)
            if any(isinstance(n, (*_SCOPES, ast.NamedExpr)) for n in ast.walk(last.value)):
                simple = False
            params = tuple(x.arg for x in a.args)
            if simple and not stored & set(params):
                out = (params, body, last.value, frozenset(stored))
    _TEMPLATES[src] = out
    return out


def _located_copy(n: Any, rename: Callable[[ast.Name], ast.expr]) -> Any:
    """A copy of the tree ``n`` with every name replaced by ``rename(name)``, every node on line 1 (``_locate``
    leaves it alone)."""
    if isinstance(n, ast.Name):
        return rename(n)
    if not n._fields and not n._attributes:  # Load, Store, operators: shared
        return n
    new = n.__class__.__new__(n.__class__)
    for f in n._fields:
        v = getattr(n, f, None)
        if isinstance(v, list):
            v = [_located_copy(x, rename) if isinstance(x, ast.AST) else x for x in v]
        elif isinstance(v, ast.AST):
            v = _located_copy(v, rename)
        setattr(new, f, v)
    if n._attributes:
        new.lineno = new.end_lineno = 1
        new.col_offset = new.end_col_offset = 0
    new._located = True
    return new


def _at_line_1(n: ast.expr) -> ast.expr:
    n.lineno = n.end_lineno = 1  # type: ignore[attr-defined]
    n.col_offset = n.end_col_offset = 0  # type: ignore[attr-defined]
    n._located = True  # type: ignore[attr-defined]
    return n


def _inline(gen: Generator, fn: Any, inputs: list[ast.expr]) -> tuple[list[ast.stmt], ast.expr] | None:
    """``fn``'s body, from its ``__tactic_source__`` (a skill's text made from its fixed template), written into
    the state's function: its parameters replaced by ``inputs`` (names or constants), its locals renamed
    apart, the other names it reads bound to their values; -> (the statements before its return, the
    returned expression). None when the text is not of that simple form (one return, at the end; no loops,
    nested scopes or handlers; parameters never assigned): the function is called instead."""
    src = getattr(fn, "__tactic_source__", None)
    glob: dict[str, Any] | None = getattr(fn, "__globals__", None)
    if not isinstance(src, str) or glob is None:
        return None
    names_of: dict[str, Any] = glob
    t = _template(src)
    if t is None or len(t[0]) != len(inputs) or not all(isinstance(x, ast.Name | ast.Constant) for x in inputs):
        return None
    names, body, result, stored = t
    params = dict(zip(names, inputs, strict=True))
    prefix = f"_i{gen.temp()}_"
    builtins = names_of.get("__builtins__", {})
    builtins = builtins if isinstance(builtins, dict) else vars(builtins)
    free: dict[str, ast.expr] = {}

    def rename(n: ast.Name) -> ast.expr:
        if n.id in params:
            return _at_line_1(copy.copy(params[n.id]))
        if n.id in stored:
            return _at_line_1(ast.Name(prefix + n.id, n.ctx))
        if n.id not in free:
            if n.id in names_of:
                free[n.id] = gen.const(names_of[n.id])
            elif n.id in builtins:
                free[n.id] = gen.const(builtins[n.id])
            else:
                raise NameError(n.id)
        return _at_line_1(copy.copy(free[n.id]))

    try:
        out = [_located_copy(stmt, rename) for stmt in body]
        value = _located_copy(result, rename)
    except NameError:
        return None
    return out, value


def _action_fields(gen: Generator, result: ast.expr) -> list[ast.expr] | None:
    """The seven fields of the action in an inlined skill's returned ``(tuple.__new__(RobotAction, (...)), V,
    busy)`` when each is a name or a constant (evaluated once, before), else None."""
    if not (isinstance(result, ast.Tuple) and len(result.elts) == 3 and isinstance(result.elts[0], ast.Call)):
        return None
    c = result.elts[0]
    if not (isinstance(c.func, ast.Name) and gen.ns.get(c.func.id) is tuple.__new__ and len(c.args) == 2
            and not c.keywords and isinstance(c.args[0], ast.Name) and gen.ns.get(c.args[0].id) is RobotAction
            and isinstance(c.args[1], ast.Tuple) and len(c.args[1].elts) == len(RobotAction._fields)):
        return None
    elts = c.args[1].elts
    # (not the names the result is unpacked into)
    ok = all(isinstance(x, ast.Constant) or (isinstance(x, ast.Name) and x.id not in ("a", "v", "b")) for x in elts)
    return elts if ok else None


def _nonfinite_test(var: str, kind: str) -> ast.expr | None:
    """An expression that holds when the argument in ``var`` is not finite (None: nothing to check)."""
    # x - x is 0 exactly when the number x is finite (inf - inf and nan - nan are nan, which no sum undoes)
    def zero(x: ast.expr) -> ast.expr:
        return ast.BinOp(x, ast.Sub(), x)

    if kind == "num":
        return ast.Compare(zero(_name(var)), [ast.NotEq()], [ast.Constant(0.0)])
    if kind == "point":
        return ast.Compare(ast.BinOp(zero(_item(_name(var), 0)), ast.Add(), zero(_item(_name(var), 1))), [ast.NotEq()],
                           [ast.Constant(0.0)])
    if kind in ("bool", "robot", "region", "sample"):
        return None
    return ast.UnaryOp(ast.Not(), _call("_finite", _name(var)))


def finite(v: Any) -> bool:
    """Whether a value has no infinite or NaN number in it (numbers and points; anything else is finite)."""
    if isinstance(v, bool):
        return True
    if isinstance(v, float | int):
        return -INF < v < INF
    if type(v) is tuple:
        return all(finite(x) for x in v)
    return True

