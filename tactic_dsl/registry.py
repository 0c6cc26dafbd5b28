"""The one registry of primitive skills and world functions (predicates and quantities).

The compiler checks calls against these signatures, docs/skills.md is generated from them, and the
runtime binds the same entries to their Python implementations. This module does not know the runtime: the
built-ins register themselves in ``runtime.stp.skills`` and ``runtime.stp.predicates`` with the same decorators users
add their own with, and the runtime hands its registry over (``runtime.stp.registry.default_registry``)::

    from tactic_dsl import Param, skill

    @skill("Spin", params=[Param("speed", "angular_speed", default="5 rad/s")], doc="Spin in place.")
    class Spin(SkillBase): ...
"""

from __future__ import annotations

import importlib
import inspect
import traceback
from collections.abc import Callable, Iterable
from dataclasses import field
from typing import Any, TypeVar

from .lean_dataclass import record
from .types import TYPE_NAMES, VType

T = TypeVar("T")


@record(frozen=True)
class Param:
    """One parameter: its type name (see ``types.TYPE_NAMES``), an optional default written in the
    language (``"2 m/s"``, ``"opponent_goal"``), and a line of documentation.

    ``optional=True`` without a default means the argument may be left out (the implementation gets None).
    ``min`` / ``max``: the range of a constant argument, written in the language like a default (``"6.5 m/s"``);
    the checker refuses a constant outside it (E017) and docs/skills.md lists it.
    """

    name: str
    type: str
    default: str | None = None
    doc: str = ""
    optional: bool = False
    sampled: bool = True  # may be given as `name ~ distribution(...)`
    whole: bool = False  # a whole number (a shirt number): a constant with a fraction is an error
    min: str | None = None
    max: str | None = None

    def __post_init__(self) -> None:
        if self.type not in TYPE_NAMES:
            raise ValueError(f"parameter {self.name!r}: unknown type {self.type!r}; "
                             f"known: {', '.join(TYPE_NAMES)}")

    @property
    def vtype(self) -> VType:
        return TYPE_NAMES[self.type]

    @property
    def required(self) -> bool:
        return self.default is None and not self.optional


@record
class SkillSig:
    name: str
    params: tuple[Param, ...]
    doc: str
    impl: Any = None
    finishes: bool = True  # False: the skill never reports its objective reached (`done` never holds)

    def param(self, name: str) -> Param | None:
        return next((p for p in self.params if p.name == name), None)


@record
class FunctionSig:
    """A world function: a predicate (returns ``bool``) or a quantity (a number, point, region or robot).

    The implementation is called as ``impl(ctx, **args)`` where ``ctx`` gives the world, the robot
    the tactic runs on and the time in state.
    """

    name: str
    params: tuple[Param, ...]
    returns: str
    doc: str
    impl: Callable[..., Any] | None = None

    @property
    def rtype(self) -> VType:
        return TYPE_NAMES[self.returns]

    def param(self, name: str) -> Param | None:
        return next((p for p in self.params if p.name == name), None)


@record
class Registry:
    skills: dict[str, SkillSig] = field(default_factory=dict)
    functions: dict[str, FunctionSig] = field(default_factory=dict)

    def skill(self, name: str | None = None, *, params: Iterable[Param] = (),
              doc: str = "", finishes: bool = True) -> Callable[[T], T]:
        """Class decorator: register a primitive skill with its signature. ``finishes=False``: the skill never
        reports its objective reached, so the checker warns about `done` in its states."""

        def deco(impl: T) -> T:
            n = name if name else str(getattr(impl, "__name__", ""))
            _check_name(n, self.skills, "skill")
            self.skills[n] = SkillSig(n, tuple(params), doc or _first_line(impl), impl, finishes)
            return impl

        return deco

    def function(self, name: str | None = None, *, returns: str, params: Iterable[Param] = (),
                 doc: str = "") -> Callable[[T], T]:
        """Function decorator: register a predicate or quantity of the world."""
        if returns not in TYPE_NAMES:
            raise ValueError(f"unknown return type {returns!r}; known: {', '.join(TYPE_NAMES)}")

        def deco(impl: T) -> T:
            n = name if name else str(getattr(impl, "__name__", ""))
            _check_name(n, self.functions, "function")
            self.functions[n] = FunctionSig(n, tuple(params), returns, doc or _first_line(impl),
                                            impl)  # type: ignore[arg-type]
            return impl

        return deco

    def predicate(self, name: str | None = None, *, params: Iterable[Param] = (),
                  doc: str = "") -> Callable[[T], T]:
        return self.function(name, returns="bool", params=params, doc=doc)

    def copy(self) -> Registry:
        return Registry(dict(self.skills), dict(self.functions))


def _first_line(obj: object) -> str:
    return ((getattr(obj, "__doc__", None) or "").strip().splitlines() or [""])[0]


def _check_name(name: str, table: dict[str, Any], what: str) -> None:
    if not name.isidentifier():
        raise ValueError(f"{what} name {name!r} is not a valid identifier")
    if name in table:
        raise ValueError(f"{what} {name!r} is registered twice")


REGISTRY = Registry()
skill = REGISTRY.skill
function = REGISTRY.function
predicate = REGISTRY.predicate

PLUGIN_GROUP = "tactic_dsl.plugins"


def _plugin_entry_points() -> list[object]:
    if not _may_declare(PLUGIN_GROUP):
        return []
    from importlib.metadata import entry_points  # ~30 ms of imports (email, zipfile): only when needed

    return list(entry_points(group=PLUGIN_GROUP))


def _may_declare(group: str) -> bool:
    """Whether an installed distribution may declare entry points of ``group``: whether its name occurs in an
    ``entry_points.txt`` that importlib.metadata would read (the ``*.dist-info`` / ``*.egg-info`` folders of the
    sys.path folders, an egg's ``EGG-INFO``). importlib.metadata itself costs ~80 ms (it parses every package's
    entry points), the look ~2 ms; True whenever the look cannot tell (a zip file on sys.path, a finder of
    distributions other than the standard one)."""
    import os
    import sys
    from importlib.machinery import PathFinder

    if any(hasattr(f, "find_distributions") and f is not PathFinder for f in sys.meta_path):
        return True
    needle = group.encode()
    for entry in sys.path:
        root = os.fspath(entry) or "."
        try:
            with os.scandir(root) as it:
                names = [d.name for d in it]
        except NotADirectoryError:
            return True  # a zip file: importlib.metadata reads inside it
        except OSError:
            continue  # a folder that does not exist
        egg = os.path.basename(root).lower().endswith(".egg")
        for name in names:
            low = name.lower()
            if low.endswith((".dist-info", ".egg-info")) or (egg and low == "egg-info"):
                try:
                    with open(os.path.join(root, name, "entry_points.txt"), "rb") as f:
                        if needle in f.read():
                            return True
                except OSError:  # no entry points, or an .egg-info file
                    continue
    return False


_plugins_done: set[str] = set()  # entry points loaded into REGISTRY


def load_entry_point_plugins() -> None:
    """Import every installed plugin (entry points of ``tactic_dsl.plugins``) not yet loaded, each in a
    transaction: one that fails leaves REGISTRY as it was before it and raises; it is tried again next time."""
    for ep in _plugin_entry_points():
        key = f"{getattr(ep, 'name', '')}={getattr(ep, 'value', ep)}"
        if key in _plugins_done:
            continue
        _transaction(ep.load)  # type: ignore[attr-defined]
        _plugins_done.add(key)


def compiler_registry() -> Registry:
    """The signatures the compiler checks against, without importing the runtime: the built-ins from
    ``builtins_table`` (generated from the runtime's registry by ``python -m tactic_dsl.docs``; a test keeps
    it current) overlaid with everything registered in REGISTRY (plugins; the built-ins themselves once the
    runtime is imported). The runtime hands its own registry (``runtime.stp.registry.default_registry()``)
    where it needs the implementations."""
    from .builtins_table import FUNCTIONS, SKILLS

    load_entry_point_plugins()
    reg = Registry()
    for name, (params, doc, finishes) in SKILLS.items():
        reg.skills[name] = SkillSig(name, tuple(Param(**p) for p in params), doc, None, finishes)
    for name, (params, returns, doc) in FUNCTIONS.items():
        reg.functions[name] = FunctionSig(name, tuple(Param(**p) for p in params), returns, doc, None)
    reg.skills.update(REGISTRY.skills)
    reg.functions.update(REGISTRY.functions)
    return reg



def _transaction(load: Callable[[], object]) -> None:
    """Run a plugin's import; on failure restore REGISTRY to what it held before, then re-raise."""
    skills, functions = dict(REGISTRY.skills), dict(REGISTRY.functions)
    try:
        load()
    except BaseException:
        REGISTRY.skills.clear()
        REGISTRY.skills.update(skills)
        REGISTRY.functions.clear()
        REGISTRY.functions.update(functions)
        raise


def load_plugin(module: str) -> None:
    """Import a user's module that registers more skills or predicates (``tactic check --plugin mod``)."""
    _transaction(lambda: importlib.import_module(module))


def signature_table(registry: Registry) -> str:
    """The text of ``builtins_table.py``: the built-in signatures of ``registry`` as Python literals."""
    def params(ps: tuple[Param, ...]) -> list[dict[str, object]]:
        out = []
        for p in ps:
            d: dict[str, object] = {"name": p.name, "type": p.type}
            for k in ("default", "doc", "min", "max"):
                if getattr(p, k):
                    d[k] = getattr(p, k)
            for k, dflt in (("optional", False), ("sampled", True), ("whole", False)):
                if getattr(p, k) != dflt:
                    d[k] = getattr(p, k)
            out.append(d)
        return out

    def builtin(impl: object) -> bool:
        return str(getattr(impl, "__module__", "")).split(".")[0] == "runtime"

    lines = ['"""The built-in skills and world functions\' signatures (generated from the runtime\'s registry by',
             '`python -m tactic_dsl.docs`; do not edit by hand; tests/test_docs.py fails when it is out of date).',
             "",
             "The compiler checks against these without importing the runtime (registry.compiler_registry).",
             '"""', "", "# ruff: noqa: E501", "", "from typing import Any", "",
             "SKILLS: dict[str, tuple[list[dict[str, Any]], str, bool]] = {"]
    for s in registry.skills.values():
        if builtin(s.impl):
            lines.append(f"    {s.name!r}: ({params(s.params)!r}, {s.doc!r}, {s.finishes!r}),")
    lines += ["}", "", "FUNCTIONS: dict[str, tuple[list[dict[str, Any]], str, str]] = {"]
    for f in registry.functions.values():
        if builtin(f.impl):
            lines.append(f"    {f.name!r}: ({params(f.params)!r}, {f.returns!r}, {f.doc!r}),")
    lines += ["}", ""]
    return "\n".join(lines)


def plugin_error_lines(e: BaseException) -> list[str] | None:
    """The lines that report an exception raised in a plugin's own code (a skill, predicate or function of a
    ``--plugin`` module or an entry point), with the plugin's frames and the tactic it ran in; None when no
    plugin frame is on its traceback."""
    files = set()
    impls = [s.impl for s in REGISTRY.skills.values()] + [f.impl for f in REGISTRY.functions.values()]
    for impl in impls:
        mod = inspect.getmodule(impl) if impl is not None else None
        if mod is not None and mod.__name__.split(".")[0] not in ("runtime", "tactic_dsl"):
            files.add(getattr(mod, "__file__", None))
    frames = traceback.extract_tb(e.__traceback__)
    own = [f for f in frames if f.filename in files]
    if not own:
        return None
    tactic = next((f.filename[1:-1] for f in reversed(frames) if f.filename.startswith("<tactic ")), None)
    head = f"plugin code raised {type(e).__name__}: {e}"
    lines = [head + (f" (running {tactic})" if tactic else "")]
    lines += [f"  {f.filename}:{f.lineno}, in {f.name}: {(f.line or '').strip()}" for f in own]
    lines.append("  fix the plugin (the tool's own frames are left out of this report)")
    return lines
