"""Skill functions with their helpers written in, made from the one real definition of each (no text copies).

``@inlinable`` marks a helper whose body may be written into its callers: one straight body (``if`` allowed; no
loops, nested scopes, handlers) ending in its one ``return``, its parameters never assigned. ``written_out(fn)``
is ``fn`` with every ``x, y = helper(a, b)`` and ``return helper(a, b)`` of such a helper replaced by the helper's
body (its parameters replaced by the arguments, names or constants; its locals renamed apart), and the parameters
named in ``constants`` replaced by those values as literals: the same float operations in the same order, fewer
calls. The pose controller (``pose.pose_law``) is written this way into ``pose_core`` and into Block's run, and
the compiled tactics write a specialized skill's text (``__tactic_source__``) into a state's own function
(runtime.stp.codegen); ``source_function`` makes a function of such a text.
"""

from __future__ import annotations

import ast
import builtins
import copy
import inspect
import linecache
import math
import textwrap
from collections.abc import Callable, Mapping
from typing import Any, TypeVar

from ..ast_lock import AST_LOCK

F = TypeVar("F", bound=Callable[..., Any])

_INLINABLE: dict[Any, ast.FunctionDef] = {}  # helper -> its parsed definition (checked)
_SCOPES = (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda, ast.ClassDef, ast.ListComp, ast.SetComp, ast.DictComp,
           ast.GeneratorExp, ast.Global, ast.Nonlocal, ast.Yield, ast.YieldFrom, ast.Await, ast.Try, ast.With,
           ast.For, ast.While, ast.Delete, ast.Import, ast.ImportFrom, ast.NamedExpr)


class InlineError(ValueError):
    """A function that cannot be written out as asked (a programming error in the skills, raised at import)."""


def _definition(fn: Any) -> ast.FunctionDef:
    """``fn``'s definition: the text it was made from (``__tactic_source__``), else its source file's."""
    src = getattr(fn, "__tactic_source__", None)
    if not isinstance(src, str):
        src = textwrap.dedent(inspect.getsource(fn))
    with AST_LOCK:  # (Python 3.11: one thread at a time, runtime.stp.ast_lock)
        tree = ast.parse(src)
    fdef = tree.body[0] if len(tree.body) == 1 else None
    if not isinstance(fdef, ast.FunctionDef):
        raise InlineError(f"{fn.__qualname__}: not one function definition")
    a = fdef.args
    if a.posonlyargs or a.vararg or a.kwonlyargs or a.kwarg or a.defaults:
        raise InlineError(f"{fn.__qualname__}: only plain positional parameters can be written out")
    fdef.decorator_list = []
    fdef.returns = None
    for arg in a.args:
        arg.annotation = None
    if fdef.body and isinstance(fdef.body[0], ast.Expr) and isinstance(fdef.body[0].value, ast.Constant) \
            and isinstance(fdef.body[0].value.value, str):
        fdef.body = fdef.body[1:]  # the docstring
    return fdef


def _stored(nodes: list[ast.stmt]) -> set[str]:
    return {n.id for s in nodes for n in ast.walk(s) if isinstance(n, ast.Name) and not isinstance(n.ctx, ast.Load)}


def inlinable(fn: F) -> F:
    """Mark ``fn`` as a helper ``written_out`` writes into its callers (checked here: one straight body ending in
    its only return, parameters never assigned)."""
    fdef = _definition(fn)
    body, last = fdef.body[:-1], fdef.body[-1] if fdef.body else None
    if not isinstance(last, ast.Return) or last.value is None:
        raise InlineError(f"{fn.__qualname__}: an inlinable helper ends in its one return of a value")
    if any(isinstance(n, (*_SCOPES, ast.Return)) for s in body for n in ast.walk(s)) \
            or any(isinstance(n, _SCOPES) for n in ast.walk(last.value)):
        raise InlineError(f"{fn.__qualname__}: an inlinable helper is one straight body (no loops, nested scopes, "
                          "handlers or early returns)")
    if _stored(body) & {a.arg for a in fdef.args.args}:
        raise InlineError(f"{fn.__qualname__}: an inlinable helper never assigns its parameters")
    _INLINABLE[fn] = fdef
    return fn


class _Names(ast.NodeTransformer):
    """Names replaced by expressions (parameters by arguments or constants) or renamed (locals)."""

    def __init__(self, replace: Mapping[str, ast.expr], rename: Mapping[str, str]) -> None:
        self.replace, self.rename = replace, rename

    def visit_Name(self, node: ast.Name) -> ast.expr:
        if node.id in self.replace:
            if not isinstance(node.ctx, ast.Load):
                raise InlineError(f"a parameter replaced by a value is assigned: {node.id}")
            return copy.deepcopy(self.replace[node.id])
        if node.id in self.rename:
            return ast.Name(self.rename[node.id], node.ctx)
        return node


def _literal(v: Any) -> ast.expr:
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
        raise InlineError(f"only finite numbers are written as literals, not {v!r}")
    return ast.Constant(v)


class _Expander:
    """Writes the calls of inlinable helpers in a function body; collects the namespace the result reads."""

    def __init__(self, fn: Any, taken: set[str], local: set[str]) -> None:
        self.globs: dict[str, Any] = fn.__globals__
        self.taken = taken  # every name the caller reads or writes
        self.local = local  # the caller's parameters and locals
        self.ns: dict[str, Any] = {}
        self.count = 0

    def helper(self, value: ast.expr | None) -> tuple[Any, ast.Call] | None:
        if isinstance(value, ast.Call) and isinstance(value.func, ast.Name) and not value.keywords:
            h = self.globs.get(value.func.id)
            if h in _INLINABLE:
                return h, value
        return None

    def body(self, stmts: list[ast.stmt]) -> list[ast.stmt]:
        out: list[ast.stmt] = []
        for s in stmts:
            if isinstance(s, ast.If):
                s.body, s.orelse = self.body(s.body), self.body(s.orelse)
                out.append(s)
                continue
            call = self.helper(s.value) if isinstance(s, ast.Assign | ast.Return) else None
            if call is None:
                out.append(s)
                continue
            h, c = call
            stmts_in, result = self.expand(h, c)
            out.extend(stmts_in)
            if isinstance(s, ast.Return):
                out.append(ast.Return(result))
            else:
                assert isinstance(s, ast.Assign)
                out.extend(self.assign(s.targets, result))
        return out

    def assign(self, targets: list[ast.expr], result: ast.expr) -> list[ast.stmt]:
        """``targets = result``; a tuple into as many names, one by one when no element reads a target."""
        t = targets[0] if len(targets) == 1 else None
        if isinstance(t, ast.Tuple) and isinstance(result, ast.Tuple) and len(t.elts) == len(result.elts) \
                and all(isinstance(x, ast.Name) for x in t.elts):
            names = {x.id for x in t.elts if isinstance(x, ast.Name)}
            reads = {n.id for e in result.elts for n in ast.walk(e) if isinstance(n, ast.Name)}
            if not names & reads:
                return [ast.Assign([x], e) for x, e in zip(t.elts, result.elts, strict=True)]
        return [ast.Assign(targets, result)]

    def expand(self, h: Any, call: ast.Call) -> tuple[list[ast.stmt], ast.expr]:
        fdef = copy.deepcopy(_INLINABLE[h])
        params = [a.arg for a in fdef.args.args]
        if len(call.args) != len(params) or not all(isinstance(a, ast.Name | ast.Constant) for a in call.args):
            raise InlineError(f"{h.__qualname__}: written in only with one name or constant per parameter")
        body, last = fdef.body[:-1], fdef.body[-1]
        assert isinstance(last, ast.Return) and last.value is not None
        self.count += 1
        rename = {}
        for n in sorted(_stored(body)):
            new = f"{n}_{self.count}"
            while new in self.taken:
                new += "_"
            rename[n] = new
            self.taken.add(new)
        free = {n.id for s in [*body, last] for n in ast.walk(s) if isinstance(n, ast.Name)} - set(params) - set(rename)
        clash = free & self.local
        if clash:
            raise InlineError(f"{h.__qualname__}: its names {', '.join(sorted(clash))} are the caller's locals")
        tr = _Names(dict(zip(params, call.args, strict=True)), rename)
        out = [tr.visit(s) for s in body]
        result = tr.visit(last.value)
        # the helper's free names, from its own module (they must mean the same as the caller's)
        hglobs = h.__globals__
        local = set(rename.values()) | {a.id for a in call.args if isinstance(a, ast.Name)}
        for node in (x for s in [*out, result] for x in ast.walk(s)):
            if isinstance(node, ast.Name) and isinstance(node.ctx, ast.Load) and node.id not in local:
                self.bind(node.id, hglobs, h.__qualname__)
        return out, result  # (helpers inside a helper are not written in: it is called as written)

    def bind(self, name: str, globs: Mapping[str, Any], where: str) -> None:
        if name in globs:
            v = globs[name]
        elif hasattr(builtins, name):
            return
        else:
            raise InlineError(f"{where}: the name {name} is not defined where it is written out")
        if name in self.ns and self.ns[name] is not v:
            raise InlineError(f"{where}: the name {name} means another object in the caller")
        self.ns[name] = v


def written_out(fn: F) -> F:
    """``fn`` with its ``@inlinable`` helpers written in, made from ``fn``'s one definition (a decorator: the name
    means the written-out function); its text is its ``__tactic_source__``."""
    return _write_out(fn, {}, None)  # type: ignore[no-any-return]


def specialized(fn: Any, constants: Mapping[str, float], name: str) -> Any:
    """``written_out(fn)`` as the function ``name`` with the parameters in ``constants`` as literals (they leave
    the signature), e.g. a skill's run for one robot's spec and constant arguments. Made once per constants."""
    key = (fn, name, tuple(sorted((k, repr(v)) for k, v in constants.items())))
    out = _SPECIALIZED.get(key)
    if out is None:
        out = _SPECIALIZED[key] = _write_out(fn, constants, name)
    return out


_SPECIALIZED: dict[Any, Any] = {}


def _write_out(fn: Any, constants: Mapping[str, Any], name: str | None) -> Any:
    fdef = _definition(fn)
    params = [a.arg for a in fdef.args.args]
    missing = set(constants) - set(params)
    if missing:
        raise InlineError(f"{fn.__qualname__}: no parameter {', '.join(sorted(missing))}")
    fdef.args.args = [a for a in fdef.args.args if a.arg not in constants]
    fdef.name = name or fdef.name
    lits = {k: _literal(v) for k, v in constants.items()}
    fdef.body = [_Names(lits, {}).visit(s) for s in fdef.body]
    taken = {n.id for n in ast.walk(fdef) if isinstance(n, ast.Name)} | {a.arg for a in fdef.args.args}
    ex = _Expander(fn, taken, _stored(fdef.body) | {a.arg for a in fdef.args.args})
    fdef.body = ex.body(fdef.body)
    mod = ast.Module([fdef], [])
    ast.fix_missing_locations(mod)
    text = ast.unparse(mod) + "\n"
    # what the result reads: the caller's names, the helpers' (collected while writing them in), builtins
    local = _stored(fdef.body) | {a.arg for a in fdef.args.args}
    for n in ast.walk(fdef):
        if isinstance(n, ast.Name) and isinstance(n.ctx, ast.Load) and n.id not in local:
            if n.id not in ex.ns or n.id in fn.__globals__:  # (a helper's own name the caller may not have)
                ex.bind(n.id, fn.__globals__, fn.__qualname__)
    used = {n.id for n in ast.walk(fdef) if isinstance(n, ast.Name)}
    ns: dict[str, Any] = dict(ex.ns)
    ns["__builtins__"] = {k: getattr(builtins, k) for k in sorted(used - local - set(ex.ns)) if hasattr(builtins, k)}
    ns["__name__"] = fn.__module__
    out = source_function(text, fdef.name, ns)
    if name is None:
        out.__qualname__ = fn.__qualname__
        out.__doc__ = fn.__doc__
        out.__wrapped__ = fn  # the definition, calling its helpers (tests hold the two to each other)
    return out


def source_function(text: str, name: str, namespace: Mapping[str, Any] | None = None) -> Any:
    """The function ``name`` defined by ``text`` (made by ``written_out``, nothing from any file) in ``namespace``
    (default: no names but builtins); the text is kept as its ``__tactic_source__``. Made once per text."""
    ns = dict(namespace) if namespace is not None else {"__builtins__": {}}
    key = (text, name, tuple(sorted((k, id(v)) for k, v in ns.items() if k != "__builtins__")))
    fn = _SOURCE_FUNCTIONS.get(key)
    if fn is None:
        filename = f"<skills {name} {len(_SOURCE_FUNCTIONS)}>"
        linecache.cache[filename] = (len(text), None, text.splitlines(True), filename)  # tracebacks show the text
        exec(compile(text, filename, "exec"), ns)
        fn = _SOURCE_FUNCTIONS[key] = ns[name]
        fn.__tactic_source__ = text
    return fn


_SOURCE_FUNCTIONS: dict[Any, Any] = {}  # (text, name, namespace) -> the function (they keep nothing between calls)
