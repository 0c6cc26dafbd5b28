"""``record``: a dataclass that costs little to define.

``dataclasses.dataclass`` compiles Python source for up to six methods of every class when the class is
defined (``__init__``, ``__repr__``, ``__eq__``, ``__hash__``, ``__setattr__``, ``__delattr__``): for the
~90 classes of the syntax tree, the compiled model and the checker, ~400 small compilations, a fifth of a
`tactic check` run's CPU. A record is a real dataclass (``dataclasses.fields``, ``replace``, ``asdict``,
pydantic's validation of dataclasses all work) with the same behaviour, but ``__repr__``, ``__eq__``,
``__hash__`` and the frozen ``__setattr__`` are shared functions that read the class's fields, and the
``__init__`` methods of all the records defined so far are compiled together, in one piece of source, when
the first record is made.
"""

from __future__ import annotations

import dataclasses
import threading
from collections.abc import Callable
from typing import Any, TypeVar, dataclass_transform, overload

_T = TypeVar("_T")

_PENDING: list[type] = []  # records whose __init__ is not compiled yet
_LOCK = threading.Lock()


def _repr(self: Any) -> str:
    cls = type(self)
    return f"{cls.__qualname__}({', '.join(f'{n}={getattr(self, n)!r}' for n in cls.__record_repr__)})"


def _values(self: Any) -> tuple[Any, ...]:
    return tuple([getattr(self, n) for n in type(self).__record_compare__])


def _eq(self: Any, other: object) -> Any:
    """As dataclass's ``(self.a, ...) == (other.a, ...)``: field by field, identical objects equal."""
    names: tuple[str, ...] = type(self).__record_compare__
    if other.__class__ is not self.__class__:
        return NotImplemented
    for name in names:
        a, b = getattr(self, name), getattr(other, name)
        if a is not b and not a == b:
            return False
    return True


def _hash(self: Any) -> int:
    return hash(_values(self))


def _frozen_setattr(self: Any, name: str, value: object) -> None:
    raise dataclasses.FrozenInstanceError(f"cannot assign to field {name!r}")


def _frozen_delattr(self: Any, name: str) -> None:
    raise dataclasses.FrozenInstanceError(f"cannot delete field {name!r}")


def _getstate(self: Any) -> list[Any]:
    return [getattr(self, f.name) for f in dataclasses.fields(self)]


def _setstate(self: Any, state: list[Any]) -> None:
    for f, value in zip(dataclasses.fields(self), state, strict=True):
        object.__setattr__(self, f.name, value)


def _first_init(cls: type) -> Callable[..., None]:
    def __init__(self: Any, *args: Any, **kwargs: Any) -> None:
        build_pending()
        cls.__init__(self, *args, **kwargs)  # type: ignore[misc]

    return __init__


def build_pending() -> None:
    """Compile the ``__init__`` of every record defined since the last call, in one piece of source."""
    with _LOCK:  # another thread's first record waits until the methods are in place
        if _PENDING:
            _compile(list(_PENDING))
            _PENDING.clear()


def _compile(classes: list[type]) -> None:
    names: dict[str, Any] = {"_set": object.__setattr__, "_MISSING": dataclasses.MISSING}
    source = []
    for i, cls in enumerate(classes):
        frozen = cls.__record_frozen__  # type: ignore[attr-defined]
        params: list[str] = []
        kw_params: list[str] = []
        body: list[str] = []
        for f in dataclasses.fields(cls):
            value = f.name
            if f.default is not dataclasses.MISSING:
                names[f"_d{i}_{f.name}"] = f.default
                default = f"=_d{i}_{f.name}"
            elif f.default_factory is not dataclasses.MISSING:
                names[f"_f{i}_{f.name}"] = f.default_factory
                default = "=_MISSING"
                value = f"_f{i}_{f.name}() if {f.name} is _MISSING else {f.name}"
            else:
                default = ""
            if not f.init:
                if default == "":
                    continue
                value = f"_f{i}_{f.name}()" if default == "=_MISSING" else f"_d{i}_{f.name}"
            else:
                (kw_params if f.kw_only else params).append(f.name + default)
            body.append(f"_set(self, {f.name!r}, {value})" if frozen else f"self.{f.name} = {value}")
        if hasattr(cls, "__post_init__"):
            body.append("self.__post_init__()")
        signature = ", ".join(["self", *params, *(["*", *kw_params] if kw_params else [])])
        source.append(f"def _init{i}({signature}):\n    " + ("\n    ".join(body) or "pass"))
    exec("\n".join(source), names)  # the source is made above from the classes' field names only
    for i, cls in enumerate(classes):
        init = names[f"_init{i}"]
        init.__qualname__ = f"{cls.__qualname__}.__init__"
        init.__name__ = "__init__"
        init.__module__ = cls.__module__
        cls.__init__ = init  # type: ignore[misc]


@overload
def record(cls: type[_T], /) -> type[_T]: ...


@overload
def record(*, frozen: bool = False, slots: bool = False, kw_only: bool = False
           ) -> Callable[[type[_T]], type[_T]]: ...


@dataclass_transform(field_specifiers=(dataclasses.field,))
def record(cls: type[_T] | None = None, /, *, frozen: bool = False, slots: bool = False, kw_only: bool = False
           ) -> type[_T] | Callable[[type[_T]], type[_T]]:
    """Like ``@dataclass`` / ``@dataclass(frozen=..., slots=..., kw_only=...)`` (eq on, order off): a frozen
    record is hashable by its fields and cannot be assigned to; an unfrozen one is unhashable."""

    def wrap(c: type[_T]) -> type[_T]:
        own = set(c.__dict__)
        documented = bool(c.__doc__)
        if not documented:  # else dataclass writes one from inspect.signature, a third of its cost here
            c.__doc__ = "-"
        made: Any = dataclasses.dataclass(c, init=False, repr=False, eq=False, slots=slots, kw_only=kw_only)
        fields = dataclasses.fields(made)
        if not documented:  # what dataclass would write: the constructor's signature
            made.__doc__ = f"{made.__name__}({', '.join(f'{f.name}: {f.type!r}' for f in fields if f.init)})"
        made.__record_repr__ = tuple(f.name for f in fields if f.repr)
        made.__record_compare__ = tuple(f.name for f in fields if f.compare)
        made.__record_frozen__ = frozen
        methods: dict[str, Any] = {"__init__": _first_init(made), "__repr__": _repr, "__eq__": _eq,
                                   "__hash__": _hash if frozen else None}
        if frozen:
            methods |= {"__setattr__": _frozen_setattr, "__delattr__": _frozen_delattr}
            if slots:
                methods |= {"__getstate__": _getstate, "__setstate__": _setstate}
        for name, method in methods.items():
            if name not in own:
                setattr(made, name, method)
        if "__init__" not in own:
            _PENDING.append(made)
        return made  # type: ignore[no-any-return]

    return wrap if cls is None else wrap(cls)
