"""Settings of one command run that reach the compiler from the command line without import costs."""

from __future__ import annotations

from contextvars import ContextVar
from pathlib import Path

# `tactic --root DIR ...`: the project root `use` and `spec` may read from (loader.project_root); the runtime's
# commands call compile_paths too, so the command line sets it for the whole run.
ROOT_OVERRIDE: ContextVar[Path | None] = ContextVar("tactic_root_override", default=None)
