"""The compiler pipeline: load -> parse -> check passes -> compiled ``Library`` (plus diagnostics)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from . import model as m
from .checks import (
    Geometry,
    check_play,
    check_playbook,
    check_scene,
    check_scene_robots,
    check_skill_defs,
    check_tactic,
    collect_names,
)
from .diagnostics import CompileError, Diagnostics
from .exprs import Scope, check_expr, expect_type
from .lean_dataclass import record
from .loader import Loaded, collect_files, load
from .parser import parse_expression
from .registry import Registry, compiler_registry
from .types import BOOL


@record
class Result:
    library: m.Library
    diagnostics: Diagnostics
    sources: dict[str, str]

    @property
    def ok(self) -> bool:
        return not self.diagnostics.errors


def compile_loaded(loaded: Loaded, diags: Diagnostics, registry: Registry, geometry: Geometry | None = None
                   ) -> m.Library:
    sym = collect_names(loaded, diags)
    aliases = check_skill_defs(sym, registry, diags)
    tactics, plays, scenes = {}, {}, {}
    # each file is its own namespace (checks.Symbols): a name declared in several files is keyed `STEM.NAME`
    for name, (file, decl) in sym.tactics.items():
        t = check_tactic(file, loaded.sources[file], decl, sym, aliases, registry, diags)
        if t is not None:
            tactics[name] = t if t.name == name else t.model_copy(update={"name": name})
    tactics = with_children(tactics)
    for name, (file, pdecl) in sym.plays.items():
        p = check_play(file, pdecl, sym, registry, diags, loaded.sources[file])
        if p is not None:
            plays[name] = p if p.name == name else p.model_copy(update={"name": name})
    playbooks = {}
    for name, (file, bdecl) in sym.playbooks.items():
        b = check_playbook(file, loaded.sources[file], bdecl, sym, registry, diags)
        if b is not None:
            playbooks[name] = b if b.name == name else b.model_copy(update={"name": name})
    for name, (file, sdecl) in sym.scenes.items():
        s = check_scene(file, loaded.sources[file], sdecl, sym, registry, diags, loaded.root_of.get(file), geometry)
        if s is not None:
            s = s if s.name == name else s.model_copy(update={"name": name})
            scenes[name] = s
            check_scene_robots(s, sdecl, tactics, plays, diags)
    return m.Library(tactics=tactics, plays=plays, scenes=scenes, playbooks=playbooks, files=list(loaded.modules))


def with_children(tactics: dict[str, m.Tactic]) -> dict[str, m.Tactic]:
    """Each tactic with the tactics its states run (``Tactic.children``, recursively), so that a compiled
    tactic is bound without the library. A tactic whose child did not compile is left out (its error is
    reported); recursion was refused by the checker (E061)."""
    done: dict[str, m.Tactic | None] = {}

    def resolve(name: str, depth: int = 0) -> m.Tactic | None:
        if name in done:
            return done[name]
        t = tactics.get(name)
        if t is None or depth > len(tactics):
            return None
        kids: dict[str, m.Tactic] = {}
        for s in t.states:
            if s.sub is not None and s.sub.tactic not in kids:
                k = resolve(s.sub.tactic, depth + 1)
                if k is None:
                    done[name] = None
                    return None
                kids[s.sub.tactic] = k
        done[name] = t.model_copy(update={"children": kids}) if kids else t
        return done[name]

    out = {}
    for name in tactics:
        r = resolve(name)
        if r is not None:
            out[name] = r
    return out


def compile_paths(paths: Sequence[str | Path], registry: Registry | None = None, root: str | Path | None = None,
                  geometry: Geometry | None = None) -> Result:
    """Compile files and folders (every .tactic/.scene inside); never raises for bad input. ``root``: the
    folder `use` may read from (default: the nearest folder above each file holding pyproject.toml or .git).
    ``registry`` / ``geometry``: what to check against (default: the built-ins' signatures and the built-in
    world's geometry, without importing the runtime)."""
    diags = Diagnostics()
    root_path = Path(root) if root is not None else None
    files = collect_files([Path(p) for p in paths], diags, root_path)
    loaded = load(files, diags, root_path)
    library = compile_loaded(loaded, diags, registry or compiler_registry(), geometry)
    return Result(library, diags, loaded.sources)


def compile_file(path: str | Path, registry: Registry | None = None, root: str | Path | None = None
                 ) -> m.Library:
    """Compile one file (and what it uses); raise ``CompileError`` carrying every diagnostic on errors.
    A directory is an error here (E005): ``compile_paths`` is the one that searches folders."""
    diags = Diagnostics()
    loaded = load([Path(path)], diags, Path(root) if root is not None else None)
    library = compile_loaded(loaded, diags, registry or compiler_registry())
    if diags.errors:
        raise CompileError(diags, loaded.sources)
    return library


def compile_source(text: str, file: str = "<string>", registry: Registry | None = None) -> m.Library:
    """Compile text held in memory (no imports relative to a directory other than the current one)."""
    from .loader import Loaded
    from .parser import normalize_newlines, parse

    diags = Diagnostics()
    loaded = Loaded()
    text = normalize_newlines(text.removeprefix("\ufeff"))  # as for files: a BOM is not part of the text
    loaded.sources[file] = text
    mod = parse(text, file, diags)
    if mod is not None:
        if mod.uses:
            diags.error("E002", "`use` is not available when compiling a string", mod.uses[0].span,
                        "compile a file instead")
        loaded.modules[file] = mod
        loaded.imports[file] = []
    lib = compile_loaded(loaded, diags, registry or compiler_registry())
    if diags.errors:
        raise CompileError(diags, loaded.sources)
    return lib


def compile_condition(text: str, registry: Registry | None = None, where: str = "<goal>") -> m.Expr:
    """Compile a condition given on the command line (``--goal``)."""
    diags = Diagnostics()
    reg = registry or compiler_registry()
    tree = parse_expression(text, where, diags)
    out = None
    if tree is not None:
        t = check_expr(tree, Scope(reg, where="in a goal"), diags)
        if t is not None and expect_type(BOOL, t[0], tree.span, "the goal", diags):
            out = t[1]
    if out is None or diags.errors:
        raise CompileError(diags, {where: text})
    return out
