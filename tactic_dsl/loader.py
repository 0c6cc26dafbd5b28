"""Load stage: read files and follow `use` imports, reporting cycles and bad files.

`use` is confined (docs/language.md, "Imports: use"): it reads only regular ``.tactic`` / ``.scene`` files
inside the project root - the nearest folder at or above a file named on the command line that holds a
project marker (``pyproject.toml``, ``.git``), else the current folder, or ``--root DIR``. Symbolic links are
resolved and the target is held to the same rule; at most ``MAX_FILE_BYTES`` are ever read from any file, and
a refused file is never opened, so no diagnostic can show its contents.
"""

from __future__ import annotations

import os
import stat
from dataclasses import field
from pathlib import Path

from . import syntax as ast
from .diagnostics import Diagnostics, Span
from .lean_dataclass import record
from .parser import normalize_newlines, parse
from .settings import ROOT_OVERRIDE, SOURCE_OVERLAY, SOURCE_PARSER

MAX_FILE_BYTES = 8 * 1024 * 1024
EXTENSIONS = (".tactic", ".scene")
PROJECT_MARKERS = ("pyproject.toml", ".git")



@record
class Loaded:
    modules: dict[str, ast.Module] = field(default_factory=dict)  # by display path, in load order
    sources: dict[str, str] = field(default_factory=dict)
    roots: list[str] = field(default_factory=list)  # files named on the command line
    imports: dict[str, list[str]] = field(default_factory=dict)  # file -> files it uses
    root_of: dict[str, Path] = field(default_factory=dict)  # file -> the project root its reads are held to


def display(path: Path) -> str:
    try:
        rel = os.path.relpath(path)
    except ValueError:  # other drive on Windows
        return str(path)
    return str(path) if rel.startswith("..") else rel


def project_root(path: Path, override: Path | None = None) -> Path:
    """The folder `use` may read from for files reached from ``path`` (resolved)."""
    if override is None:
        override = ROOT_OVERRIDE.get()
    if override is not None:
        return Path(os.path.realpath(override))
    start = Path(os.path.realpath(path))
    for folder in ([start] if start.is_dir() else []) + list(start.parents):
        if any((folder / marker).exists() for marker in PROJECT_MARKERS):
            return folder
    return Path(os.path.realpath(os.getcwd()))


def _inside(path: Path, root: Path) -> bool:
    return path == root or root in path.parents


def read_source(path: Path, shown: str, diags: Diagnostics, at: Span | None = None) -> str | None:
    """The text of a regular file of at most MAX_FILE_BYTES, or None with an E002/E005 diagnostic.
    Opens without blocking (a FIFO) and reads at most MAX_FILE_BYTES + 1 bytes (``/dev/zero``)."""
    span = at or Span.whole_file(shown)
    overlay = SOURCE_OVERLAY.get()
    if overlay is not None:
        held = overlay.get(os.path.realpath(path))
        if held is not None:  # open in an editor (tactic lsp): its unsaved text
            return normalize_newlines(held.removeprefix("\ufeff"))
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0) | getattr(os, "O_BINARY", 0)
    try:
        fd = os.open(path, flags)
    except FileNotFoundError:
        diags.error("E002", f"file `{shown}` does not exist", span,
                    "check the path (relative to the importing file)" if at is not None else None)
        return None
    except IsADirectoryError:
        _not_a_file(shown, "a directory", span, diags)
        return None
    except OSError as e:
        diags.error("E002", f"cannot read `{shown}`: {e.strerror or e}", span)
        return None
    try:
        st = os.fstat(fd)
        if stat.S_ISDIR(st.st_mode):
            _not_a_file(shown, "a directory", span, diags)
            return None
        if not stat.S_ISREG(st.st_mode):
            _not_a_file(shown, "not a regular file (a device, pipe or socket)", span, diags)
            return None
        if st.st_size > MAX_FILE_BYTES:
            _too_large(shown, span, diags)
            return None
        chunks, got = [], 0
        while got <= MAX_FILE_BYTES:
            chunk = os.read(fd, min(1 << 20, MAX_FILE_BYTES + 1 - got))
            if not chunk:
                break
            chunks.append(chunk)
            got += len(chunk)
        if got > MAX_FILE_BYTES:  # grew while being read, or a size the file system does not report
            _too_large(shown, span, diags)
            return None
        data = b"".join(chunks)
    except OSError as e:
        diags.error("E002", f"cannot read `{shown}`: {e.strerror or e}", span)
        return None
    finally:
        os.close(fd)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        line = data.count(b"\n", 0, e.start) + 1
        col = e.start - (data.rfind(b"\n", 0, e.start) + 1) + 1
        where = Span(shown, line, col, line, col + 1) if at is None else span
        diags.error("E002", f"`{shown}` is not UTF-8 text (byte 0x{data[e.start]:02x} at offset {e.start})",
                    where, "save the file as UTF-8")
        return None
    return normalize_newlines(text.removeprefix("\ufeff"))


def _not_a_file(shown: str, what: str, span: Span, diags: Diagnostics) -> None:
    diags.error("E005", f"`{shown}` is {what}, not a tactic file", span,
                "name a .tactic or .scene file; to check every file of a folder, pass the folder to `tactic check`")


def _too_large(shown: str, span: Span, diags: Diagnostics) -> None:
    diags.error("E002", f"`{shown}` is larger than {MAX_FILE_BYTES} bytes, too large to be a tactic file", span,
                "split it into files that `use` each other")


def load(paths: list[Path], diags: Diagnostics, root: Path | None = None) -> Loaded:
    """Parse the given files and, transitively, the files they `use` (confined to each file's project root)."""
    out = Loaded()
    for p in paths:
        shown = display(p)
        out.roots.append(shown)
        _load(Path(os.path.realpath(p)), shown, out, diags, stack=[], at=None, root=project_root(p, root))
    return out


def resolve_use(importer: Path, written: str, root: Path, extensions: tuple[str, ...] = EXTENSIONS,
                keyword: str = "use") -> tuple[Path | None, str, str, str]:
    """Where `use "written"` (or `spec "written"`) in the file ``importer`` points: (resolved path, "", "", "")
    when it may be read, else (None, code, message, help), decided from the path alone: a refused file is never
    opened."""
    given = Path(written)
    kinds = " or ".join(extensions)
    if not written or written.strip() != written:
        return None, "E005", f'`{keyword} "{written}"` does not name a file', f"write the path of a {kinds} file"
    target = importer.parent / given
    real = Path(os.path.realpath(target))
    link = os.path.normpath(target) != str(real)
    if not _inside(real, root):
        via = " (through a symbolic link)" if link and _inside(Path(os.path.normpath(target)), root) else ""
        return None, "E004", f'`{keyword} "{written}"` points outside the project root `{display(root)}`{via}', (
            f"`{keyword}` reads only files inside the project root (the nearest folder above the checked files that "
            "holds pyproject.toml or .git): copy the file in, or pass `--root DIR`")
    if given.suffix not in extensions or real.suffix not in extensions:
        what = f"a `{real.suffix}` file" if real.suffix else "a file without an extension"
        if given.suffix in extensions and link:
            what += " (through a symbolic link)"
        return None, "E005", f'`{keyword} "{written}"` names {what}; `{keyword}` reads only {kinds} files', (
            f"rename the file to end in {kinds}")
    return real, "", "", ""


def _load(real: Path, shown: str, out: Loaded, diags: Diagnostics, stack: list[str], at: Span | None,
          root: Path) -> None:
    if shown in out.sources or shown in out.modules:
        return
    text = read_source(real, shown, diags, at)
    if text is None:
        return
    out.sources[shown] = text
    out.root_of[shown] = root
    module = (SOURCE_PARSER.get() or parse)(text, shown, diags)
    if module is None:
        return
    out.modules[shown] = module
    out.imports[shown] = []
    stack = stack + [shown]
    for use in module.uses:
        target, code, problem, hint = resolve_use(real, use.path, root)
        if target is None:
            diags.error(code, problem, use.span, hint)
            continue
        tshown = display(target)
        if tshown in stack:
            cycle = " -> ".join(stack[stack.index(tshown):] + [tshown])
            diags.error("E003", f"import cycle: {cycle}", use.span,
                        "move the shared declarations into a third file that both use")
            continue
        out.imports[shown].append(tshown)
        _load(target, tshown, out, diags, stack, use.span, root)


def collect_files(paths: list[Path], diags: Diagnostics, root: Path | None = None) -> list[Path]:
    """Expand directories into their .tactic and .scene files (sorted), keep files as they are. A file found in
    a folder that is a symbolic link to somewhere outside both the folder and the project root is refused
    (E004), like a `use` of it."""
    files: list[Path] = []
    for p in paths:
        if p.is_dir():
            allowed = (Path(os.path.realpath(p)), project_root(p, root))
            for q in sorted(q for q in p.rglob("*") if q.suffix in EXTENSIONS):
                real = Path(os.path.realpath(q))
                if not any(_inside(real, a) for a in allowed) or real.suffix not in EXTENSIONS:
                    diags.error("E004", f"`{display(q)}` is a symbolic link to a file outside the folder and the "
                                "project root; it is not read", Span.whole_file(display(q)),
                                "copy the file into the project, or pass `--root DIR`")
                elif q.is_file():
                    files.append(q)
        else:
            files.append(p)
    return files
