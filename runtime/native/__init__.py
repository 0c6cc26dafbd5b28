"""The Python side of the native core (issue 25): what turns the runtime's objects into the native core's and
back. ``tactics`` describes a bound tactic for the native automaton (runtime/_native's ``NativeTactic``);
``lower`` (n2) lowers expressions, ``skills`` (n3) the skills. The Python implementation stays the reference
(runtime/core.py chooses the core); every part here must give bit-identical results to it.
"""

from __future__ import annotations

from types import ModuleType

from .. import core

__all__ = ["module"]


def module() -> ModuleType | None:
    """The extension module, or None when it is not built (runtime.core says why)."""
    return core.native_module()
