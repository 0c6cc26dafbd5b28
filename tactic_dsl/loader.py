"""Load stage: read files and follow `use` imports (relative paths only), reporting cycles and bad files."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

from . import syntax as ast
from .diagnostics import Diagnostics, Span
from .parser import parse

MAX_FILE_BYTES = 8 * 1024 * 1024


@dataclass
class Loaded:
    modules: dict[str, ast.Module] = field(default_factory=dict)  # by display path, in load order
    sources: dict[str, str] = field(default_factory=dict)
    roots: list[str] = field(default_factory=list)  # files named on the command line
    imports: dict[str, list[str]] = field(default_factory=dict)  # file -> files it uses


def display(path: Path) -> str:
    try:
        rel = os.path.relpath(path)
    except ValueError:  # other drive on Windows
        return str(path)
    return str(path) if rel.startswith("..") else rel


def read_source(path: Path, shown: str, diags: Diagnostics, at: Span | None = None) -> str | None:
    span = at or Span.whole_file(shown)
    try:
        if path.is_dir():
            diags.error("E002", f"`{shown}` is a directory, not a tactic file", span,
                        "name a .tactic file, or pass the directory to `tactic check` to check every "
                        "file in it")
            return None
        size = path.stat().st_size
        if size > MAX_FILE_BYTES:
            diags.error("E002", f"`{shown}` is too large ({size} bytes) to be a tactic file", span)
            return None
        data = path.read_bytes()
    except FileNotFoundError:
        diags.error("E002", f"file `{shown}` does not exist", span,
                    "check the path (relative to the importing file)")
        return None
    except OSError as e:
        diags.error("E002", f"cannot read `{shown}`: {e.strerror or e}", span)
        return None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        line = data.count(b"\n", 0, e.start) + 1
        col = e.start - (data.rfind(b"\n", 0, e.start) + 1) + 1
        where = Span(shown, line, col, line, col + 1) if at is None else span
        diags.error("E002", f"`{shown}` is not UTF-8 text (byte 0x{data[e.start]:02x} at offset {e.start})",
                    where, "save the file as UTF-8")
        return None
    return text.removeprefix("\ufeff")


def load(paths: list[Path], diags: Diagnostics) -> Loaded:
    """Parse the given files and, transitively, the files they `use`."""
    out = Loaded()
    for p in paths:
        shown = display(p)
        out.roots.append(shown)
        _load(p.resolve(), shown, out, diags, stack=[], at=None)
    return out


def _load(real: Path, shown: str, out: Loaded, diags: Diagnostics, stack: list[str], at: Span | None) -> None:
    if shown in out.sources or shown in out.modules:
        return
    text = read_source(real, shown, diags, at)
    if text is None:
        return
    out.sources[shown] = text
    module = parse(text, shown, diags)
    if module is None:
        return
    out.modules[shown] = module
    out.imports[shown] = []
    stack = stack + [shown]
    for use in module.uses:
        target = (real.parent / use.path).resolve()
        tshown = display(target)
        if tshown in stack:
            cycle = " -> ".join(stack[stack.index(tshown):] + [tshown])
            diags.error("E003", f"import cycle: {cycle}", use.span,
                        "move the shared declarations into a third file that both use")
            continue
        out.imports[shown].append(tshown)
        _load(target, tshown, out, diags, stack, use.span)


def collect_files(paths: list[Path], diags: Diagnostics) -> list[Path]:
    """Expand directories into their .tactic and .scene files (sorted), keep files as they are."""
    files: list[Path] = []
    for p in paths:
        if p.is_dir():
            found = sorted(q for q in p.rglob("*") if q.suffix in (".tactic", ".scene") and q.is_file())
            files.extend(found)
        else:
            files.append(p)
    return files
