"""What the built-in functions and predicates tell the tactic compiler about themselves, as attributes on them.

The one module both sides import: runtime.stp.predicates tags its built-ins here and runtime.stp.codegen reads the
tags, so neither imports the other (the compiler used to import the predicates it writes out, and the predicates
the compiler's tag names).

* ``depends(kind)``: what a built-in reads besides its arguments - ``pure`` (arguments only), ``me`` (the robot the
  tactic runs on), ``field`` (the field and its regions), ``world`` (the world picture and the arguments, shared
  per frame), ``live`` (the tactic's own state or the world, every call); untagged functions (plugins) are called
  every time with generic conversions.
* ``specializes(general)``: a world query's specializer for constant arguments.
* ``written_out(name)``: a one-line built-in the compiler writes out itself (its writer of that name in codegen)
  instead of calling it: the same operations.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar

F = TypeVar("F", bound=Callable[..., Any])

DEPENDS_ATTR = "__tactic_depends__"
SPECIALIZE_ATTR = "__tactic_specialize__"  # a world query's specializer for constant arguments (specializes)
WRITTEN_OUT_ATTR = "__tactic_written_out__"  # the name of the compiler's writer for a built-in (written_out)
KINDS = ("pure", "me", "field", "world", "live")


def depends(kind: str) -> Callable[[F], F]:
    """Tag a built-in with what it reads besides its arguments: pure, me, field, world or live (see above)."""
    assert kind in KINDS

    def deco(f: F) -> F:
        setattr(f, DEPENDS_ATTR, kind)
        return f

    return deco


def depends_of(impl: Any) -> str | None:
    """The ``depends`` tag of a built-in (None: untagged, a plugin's)."""
    return getattr(impl, DEPENDS_ATTR, None)


def specializes(general: Any) -> Callable[[F], F]:
    """Register ``f`` as ``general``'s specializer: ``f(**constant arguments)`` -> a function of ``ctx`` alone that
    gives what ``general(ctx, **those arguments)`` gives, bit for bit, or None (the compiled tactics then call
    ``general``). For world queries whose arguments are constants (the region and its bounds read once)."""

    def deco(f: F) -> F:
        setattr(general, SPECIALIZE_ATTR, f)
        return f

    return deco


def written_out(name: str) -> Callable[[F], F]:
    """Tag a built-in the compiler writes out itself, with its writer ``name`` (runtime.stp.codegen)."""

    def deco(f: F) -> F:
        setattr(f, WRITTEN_OUT_ATTR, name)
        return f

    return deco


def written_out_as(impl: Any) -> str | None:
    """The name of the compiler's writer for ``impl`` (None: called)."""
    return getattr(impl, WRITTEN_OUT_ATTR, None)
