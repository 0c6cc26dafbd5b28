"""Names across files: each file's namespace, what `use` brings in, and the messages for a name not found."""

from __future__ import annotations

import re
from dataclasses import field
from pathlib import Path

from .. import syntax as ast
from ..diagnostics import Diagnostics, Span, did_you_mean
from ..lean_dataclass import record
from ..loader import Loaded


@record
class Symbols:
    """Every declaration of the loaded files, and which file may see which (docs/language.md, "Namespaces").

    Each file has its own namespace: it sees its own declarations and those of the files it uses
    (transitively); a name declared in two files that one file both sees is written qualified there,
    ``STEM.NAME`` (the declaring file's name without its extension). The tables are keyed by the name in the
    compiled library: the plain name when one file of the run declares it, else ``STEM.NAME`` (``FILE:NAME``
    when two such files share their stem too)."""

    skills: dict[str, tuple[str, ast.SkillDef]] = field(default_factory=dict)
    tactics: dict[str, tuple[str, ast.TacticDecl]] = field(default_factory=dict)
    plays: dict[str, tuple[str, ast.PlayDecl]] = field(default_factory=dict)
    scenes: dict[str, tuple[str, ast.SceneDecl]] = field(default_factory=dict)
    playbooks: dict[str, tuple[str, ast.PlaybookDecl]] = field(default_factory=dict)
    visible: dict[str, set[str]] = field(default_factory=dict)  # file -> files whose names it sees
    # kind -> declared name -> [(file, key)]
    index: dict[str, dict[str, list[tuple[str, str]]]] = field(default_factory=dict)

    def kind_of(self, table: object) -> str:
        return next(k for k in ("skill", "tactic", "play", "scene", "playbook") if getattr(self, k + "s") is table)

    def candidates(self, kind: str, written: str, file: str) -> list[tuple[str, str]]:
        """The (file, key) declarations the name ``written`` can mean in ``file``: its own declaration if it
        has one, else those of the files it sees (one: resolved; several: ambiguous)."""
        table = self.index.get(kind, {})
        seen = self.visible.get(file, {file})
        if "." in written:
            stem, name = written.split(".", 1)
            return [(f, k) for f, k in table.get(name, []) if f in seen and file_stem(f) == stem]
        hits = table.get(written, [])
        own = [(f, k) for f, k in hits if f == file]
        return own or [(f, k) for f, k in hits if f in seen]

    def resolve(self, kind: str, written: str, file: str) -> str | None:
        """The library key of the declaration ``written`` means in ``file``, or None (unknown or ambiguous)."""
        c = self.candidates(kind, written, file)
        return c[0][1] if len(c) == 1 else None


def file_stem(file: str) -> str:
    import os

    return os.path.splitext(os.path.basename(file))[0]


def collect_names(loaded: Loaded, diags: Diagnostics) -> Symbols:
    """Pass 1: gather declarations, each file its own namespace; a name declared twice in one file is E011.
    Names declared in several files get qualified library keys (``STEM.NAME``)."""
    sym = Symbols()
    found: dict[str, list[tuple[str, str, object]]] = {}  # kind -> (name, file, decl) in load order
    for file, mod in loaded.modules.items():
        for kind, items in (("skill", mod.skills), ("tactic", mod.tactics), ("play", mod.plays),
                            ("scene", mod.scenes), ("playbook", mod.playbooks)):
            seen: dict[str, Span] = {}
            for it in items:
                name, span = it.name, it.name_span
                if name in seen:
                    prev = seen[name]
                    diags.error("E011", f"`{name}` is declared twice (first at {file}:{prev.line}:{prev.column})",
                                span, "rename one of them")
                    continue
                seen[name] = span
                found.setdefault(kind, []).append((name, file, it))
    for kind, decls in found.items():
        files_of: dict[str, list[str]] = {}
        for name, file, _ in decls:
            files_of.setdefault(name, []).append(file)
        table = getattr(sym, kind + "s")
        index = sym.index.setdefault(kind, {})
        for name, file, decl in decls:
            files = files_of[name]
            if len(files) == 1:
                key = name
            elif sum(1 for f in files if file_stem(f) == file_stem(file)) == 1:
                key = f"{file_stem(file)}.{name}"
            else:
                key = f"{file}:{name}"
            table[key] = (file, decl)
            index.setdefault(name, []).append((file, key))
    for file in loaded.modules:
        vis, stack = {file}, [file]
        while stack:
            for dep in loaded.imports.get(stack.pop(), []):
                if dep not in vis:
                    vis.add(dep)
                    stack.append(dep)
        sym.visible[file] = vis
    return sym


def lookup(table: dict[str, tuple[str, object]], name: str, file: str, sym: Symbols) -> object | None:
    key = sym.resolve(sym.kind_of(table), name, file)
    return None if key is None else table[key][1]


def library_key(table: dict[str, tuple[str, object]], name: str, file: str, sym: Symbols) -> str:
    """The library key of a name that ``lookup`` found."""
    key = sym.resolve(sym.kind_of(table), name, file)
    assert key is not None
    return key


def report_unknown(what: str, table: dict[str, tuple[str, object]], name: str, span: Span, file: str, sym: Symbols,
                   diags: Diagnostics, fallback: str) -> None:
    """A name ``lookup`` did not find: E052 when several files this one sees declare it, else E010."""
    kind = sym.kind_of(table)
    cands = sym.candidates(kind, name, file)
    if len(cands) > 1:
        plain = name.split(".", 1)[-1]
        files = sorted(f for f, _ in cands)
        diags.error("E052", f"`{name}` is declared in {' and '.join(files)}, which this file both uses", span,
                    "say which one: " + " or ".join(f"`{file_stem(f)}.{plain}`" for f in files)
                    if len({file_stem(f) for f in files}) == len(files) else "rename one of them")
        return
    shown = sorted({n for n in sym.index.get(kind, {}) if sym.resolve(kind, n, file) is not None})
    diags.error("E010", f"unknown {what} `{name}`", span, not_visible_hint(table, name, file, sym)
                or did_you_mean(name, shown) or fallback)


def not_visible_hint(table: dict[str, tuple[str, object]], name: str, file: str, sym: Symbols) -> str | None:
    kind = sym.kind_of(table)
    hits = sym.index.get(kind, {}).get(name.split(".", 1)[-1], [])
    seen = sym.visible.get(file, {file})
    if hits and not any(f in seen for f, _ in hits):
        return f'it is declared in {hits[0][0]}: add `use "{_rel(file, hits[0][0])}"` at the top of this file'
    if not hits:
        return library_hint(kind, name.split(".", 1)[-1], file)
    return None


_DECLARATION = re.compile(r"^[ \t]*(skill|tactic|play|scene)[ \t]+([A-Za-z_][A-Za-z0-9_]*)", re.MULTILINE)
_declared_in: dict[tuple[str, int, int], list[tuple[str, str]]] = {}  # (path, mtime_ns, size) -> (kind, name)


def library_hint(kind: str, name: str, file: str) -> str | None:
    """A name no loaded file declares, but a file of the project's library (the `tactics/` folder of the
    project root) does: the `use` that brings it in. The files are only scanned for declaration lines (not
    parsed), each read once while it is unchanged."""
    import os

    from ..loader import MAX_FILE_BYTES, project_root

    if not file or file.startswith("<"):
        return None
    here = Path(os.path.realpath(file))
    root = project_root(here)
    folder = root / "tactics"
    if not here.is_relative_to(root) or not folder.is_dir():  # a `use` may not leave the project (E004)
        return None
    found = []
    for path in sorted(folder.rglob("*.tactic"))[:500]:
        try:
            st = path.stat()
            key = (str(path), st.st_mtime_ns, st.st_size)
            if key not in _declared_in:
                if st.st_size > MAX_FILE_BYTES:
                    continue
                text = path.read_text(encoding="utf-8", errors="replace")
                _declared_in[key] = [(m.group(1), m.group(2)) for m in _DECLARATION.finditer(text)]
        except OSError:
            continue
        if (kind, name) in _declared_in[key] and os.path.realpath(path) != str(here):
            found.append(path)
    if not found:
        return None
    rel = os.path.relpath(found[0], here.parent)
    return f'`{name}` is declared in the library file {rel}: add `use "{rel}"` at the top of this file'


def _rel(frm: str, to: str) -> str:
    import os

    return os.path.relpath(to, os.path.dirname(frm) or ".")
