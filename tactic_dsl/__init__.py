"""The tactic language for RoboCup SSL: parse, check and compile tactics, skills, plays and scenes.

Public API::

    from tactic_dsl import compile_file, compile_source, CompileError
    library = compile_file("tactics/attacker.tactic")   # -> model.Library (pydantic)

Users extend the language with the registry decorators ``skill``, ``predicate`` and ``function``.
"""

from .compiler import Result, compile_condition, compile_file, compile_paths, compile_source
from .diagnostics import CompileError, Diagnostic, Span
from .registry import Param, Registry, default_registry, function, predicate, skill

__all__ = ["compile_file", "compile_source", "compile_paths", "compile_condition", "Result", "CompileError",
           "Diagnostic", "Span", "Param", "Registry", "default_registry", "skill", "predicate", "function"]
