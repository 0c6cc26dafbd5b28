"""The one registry of primitive skills and world functions (predicates and quantities).

The compiler checks calls against these signatures, docs/skills.md is generated from them, and the
runtime binds the same entries to their Python implementations. Built-ins register themselves in
``runtime.skills`` and ``runtime.predicates``; users add their own with the same decorators::

    from tactic_dsl import Param, skill

    @skill("Spin", params=[Param("speed", "angular_speed", default="5 rad/s")], doc="Spin in place.")
    class Spin(SkillBase): ...
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from importlib.metadata import entry_points
from typing import Any, TypeVar

from .types import TYPE_NAMES, VType

T = TypeVar("T")


@dataclass(frozen=True)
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


@dataclass
class SkillSig:
    name: str
    params: tuple[Param, ...]
    doc: str
    impl: Any = None
    finishes: bool = True  # False: the skill never reports its objective reached (`done` never holds)

    def param(self, name: str) -> Param | None:
        return next((p for p in self.params if p.name == name), None)


@dataclass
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


@dataclass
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

_loaded = False
PLUGIN_GROUP = "tactic_dsl.plugins"


def default_registry() -> Registry:
    """The registry with the built-in skills and predicates and every installed plugin loaded."""
    global _loaded
    if not _loaded:
        _loaded = True
        importlib.import_module("runtime.predicates")
        importlib.import_module("runtime.skills")
        for ep in entry_points(group=PLUGIN_GROUP):
            ep.load()
    return REGISTRY


def load_plugin(module: str) -> None:
    """Import a user's module that registers more skills or predicates (``tactic check --plugin mod``)."""
    default_registry()
    importlib.import_module(module)
