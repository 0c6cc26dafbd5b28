"""The runtime's registry: the built-in skills and world functions with their implementations, plus plugins.

The language (tactic_dsl) knows only signatures; the runtime owns the implementations and hands this registry
to the compiler and to everything that runs tactics (``compile_paths(..., registry=default_registry())``).
Importing ``runtime.stp.predicates`` and ``runtime.stp.skills`` registers the built-ins into
``tactic_dsl.registry.REGISTRY`` through the same decorators a plugin uses; installed plugins (entry points of
``tactic_dsl.plugins``) load after them, each in a transaction (a plugin that fails leaves the registry as it was
before it).
"""

from __future__ import annotations

import importlib

from tactic_dsl.registry import REGISTRY, Registry, load_entry_point_plugins

# The runtime modules whose decorators register the built-in skills and world functions into REGISTRY.
BUILTIN_MODULES = ("runtime.stp.predicates", "runtime.stp.skills")

_loaded = False


def default_registry() -> Registry:
    """The registry with the built-in skills and predicates and every installed plugin loaded. Marked loaded
    only once everything loaded: when a plugin fails to import, the registry keeps the built-ins and the
    plugins before it (the failing one's partial registrations removed), the error propagates, and the next
    call tries the remaining plugins again."""
    global _loaded
    if not _loaded:
        for mod in BUILTIN_MODULES:
            importlib.import_module(mod)
        load_entry_point_plugins()
        _loaded = True
    return REGISTRY
