"""Which core runs the hot path: ``python`` (the reference, always there) or ``native`` (runtime._native, the
Rust extension built by ``pip install -e .``; issue 25). Both give bit-identical results; the native one is
faster. ``auto`` takes native when the extension is importable and says once, on stderr, when it is not.

The choice comes from ``--core`` where a command has it, else the environment variable ``TACTIC_CORE``
(``python``, ``native`` or ``auto``; CI runs the suite once with each).
"""

from __future__ import annotations

import os
import sys
from types import ModuleType
from typing import Literal

__all__ = ["CORES", "Core", "CoreError", "native_module", "resolve"]

Core = Literal["python", "native"]
CORES = ("auto", "python", "native")
ENV = "TACTIC_CORE"

_native: ModuleType | None = None
_tried = False
_noticed = False
_why = ""


class CoreError(RuntimeError):
    """``native`` was asked for but the extension is missing or out of date (a usage problem: exit 2)."""


def native_module() -> ModuleType | None:
    """The extension module, or None when it cannot be imported (the reason is kept for the notice)."""
    global _native, _tried, _why
    if not _tried:
        _tried = True
        try:
            from . import _native as mod  # type: ignore[attr-defined]
        except ImportError as e:
            _why = f"{e}"
        else:
            _native = mod
    return _native


def resolve(choice: str | None = None) -> Core:
    """The core to use for ``choice`` (``auto``/``python``/``native``; None: ``$TACTIC_CORE``, else auto)."""
    global _noticed
    if choice is None:
        choice = os.environ.get(ENV, "auto") or "auto"
    if choice not in CORES:
        raise CoreError(f"unknown core {choice!r}: use one of {', '.join(CORES)} (--core or ${ENV})")
    if choice == "python":
        return "python"
    if native_module() is not None:
        return "native"
    if choice == "native":
        raise CoreError(f"the native core is not built ({_why}); build it with `pip install -e .` "
                        "(or scripts/build-native in a work tree), or use --core python")
    if not _noticed:
        _noticed = True
        print("tactic: the native core is not built, using the Python core (pip install -e . builds it)",
              file=sys.stderr)
    return "python"
