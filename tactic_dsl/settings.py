"""Settings of one command run that reach the compiler from the command line without import costs."""

from __future__ import annotations

from collections.abc import Callable
from contextvars import ContextVar
from pathlib import Path
from typing import Any

# `tactic --root DIR ...`: the project root `use` and `spec` may read from (loader.project_root); the runtime's
# commands call compile_paths too, so the command line sets it for the whole run.
ROOT_OVERRIDE: ContextVar[Path | None] = ContextVar("tactic_root_override", default=None)

# `tactic lsp`: the text of the files open in an editor, by real path; the loader reads these instead of the
# files on disk, so a document `use`s what its neighbour holds now, saved or not.
SOURCE_OVERLAY: ContextVar[dict[str, str] | None] = ContextVar("tactic_source_overlay", default=None)

# `tactic lsp`: how the loader parses a file's text (text, display path, diagnostics) -> module or None; the
# language server's parses only the declarations an edit touched (lsp_analysis.ParseCache). None: parser.parse.
SOURCE_PARSER: ContextVar[Callable[..., Any] | None] = ContextVar("tactic_source_parser", default=None)
