"""The tactic language for RoboCup SSL: parse, check and compile tactics, skills, plays and scenes.

Public API::

    from tactic_dsl import compile_file, compile_source, CompileError
    library = compile_file("tactics/attacker.tactic")   # -> model.Library (pydantic)

Users extend the language with the registry decorators ``skill``, ``predicate`` and ``function``.
The runtime's registry (signatures with implementations) is ``runtime.stp.registry.default_registry``.
The names are imported on first use (PEP 562), so that `tactic --help` does not load the compiler.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .compiler import Result, compile_condition, compile_file, compile_paths, compile_source
    from .diagnostics import CompileError, Diagnostic, Span
    from .registry import Param, Registry, function, predicate, skill  # noqa: F401

_WHERE = {"compile_file": "compiler", "compile_source": "compiler", "compile_paths": "compiler",
          "compile_condition": "compiler", "Result": "compiler", "CompileError": "diagnostics",
          "Diagnostic": "diagnostics", "Span": "diagnostics", "Param": "registry", "Registry": "registry",
          "skill": "registry", "predicate": "registry", "function": "registry"}

__all__ = ["compile_file", "compile_source", "compile_paths", "compile_condition", "Result", "CompileError",
           "Diagnostic", "Span", "Param", "Registry", "skill", "predicate", "function"]


def __getattr__(name: str) -> Any:
    if name in _WHERE:
        value = getattr(importlib.import_module(f".{_WHERE[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
