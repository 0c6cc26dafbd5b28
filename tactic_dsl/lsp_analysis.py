"""The language server's analysis (``tactic_dsl.lsp`` turns it into LSP messages): what an editor asks of the
compiler, without the protocol. The analysis of an open document (diagnostics of it and of the files it `use`s),
the names it defines and refers to, and from those hover text, definitions, references, completions, symbols,
renames and quick fixes; everything here takes and gives 0-based (line, character) positions in Python
characters.

The index is built from the syntax tree of every file an analysis loaded (docs/language.md): tactics, plays,
scenes, states, parameters and skill aliases are definitions; `start`, clause targets, roles, `runs`, scene
`play`s, skills, world functions and parameter names in expressions are references to them or to the registry.
"""

from __future__ import annotations

import dataclasses
import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from . import syntax as ast
from .diagnostics import Diagnostic, Diagnostics, Span
from .loader import EXTENSIONS, Loaded, display, load
from .model import REFEREE_COMMANDS
from .parser import RESERVED, normalize_newlines, parse
from .registry import FunctionSig, Param, Registry, SkillSig, compiler_registry
from .settings import SOURCE_OVERLAY, SOURCE_PARSER
from .types import TYPE_NAMES
from .units import DISPLAY_UNIT, UNITS

Pos = tuple[int, int]  # 0-based line, character
Range = tuple[Pos, Pos]
Key = tuple[str, ...]  # what an occurrence names: ("state", file, tactic, name), ("skill", name), ...

NAME_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_DID_YOU_MEAN = re.compile(r"did you mean `([^`]+)`\?")


def span_range(s: Span) -> Range:
    """A compiler span (1-based, end exclusive) as 0-based positions."""
    return (max(0, s.line - 1), max(0, s.column - 1)), (max(0, s.end_line - 1), max(0, s.end_column - 1))


@dataclass(frozen=True)
class Occurrence:
    file: str  # the display path the compiler used
    range: Range
    key: Key
    definition: bool
    node: Any = field(default=None, repr=False, compare=False)  # the syntax node (definitions): hover, symbols
    owner: Any = field(default=None, repr=False, compare=False)  # the tactic / play / scene it is in


@dataclass
class Analysis:
    """One compile of a document and what it uses, with the index of its names."""

    path: Path  # the document's real path
    shown: str  # its display path (diagnostics' file)
    loaded: Loaded
    diagnostics: list[Diagnostic]
    registry: Registry
    real_paths: dict[str, Path] = field(default_factory=dict)  # display path -> real path
    _occurrences: list[Occurrence] | None = None

    @property
    def occurrences(self) -> list[Occurrence]:
        """Every name's definitions and references; indexed on first use, so that the diagnostics of an edit
        (published before any request) do not wait for the index."""
        if self._occurrences is None:
            self._occurrences = []
            _Indexer(self).run()
        return self._occurrences

    @property
    def module(self) -> ast.Module | None:
        return self.loaded.modules.get(self.shown)

    @property
    def text(self) -> str:
        return self.loaded.sources.get(self.shown, "")

    def diagnostics_by_file(self) -> dict[Path, list[Diagnostic]]:
        out: dict[Path, list[Diagnostic]] = {self.path: []}
        for d in self.diagnostics:
            out.setdefault(self.real_of(d.span.file), []).append(d)
        return out

    def real_of(self, shown: str) -> Path:
        return self.real_paths.get(shown) or Path(os.path.realpath(shown))

    def at(self, path: Path, pos: Pos) -> Occurrence | None:
        """The occurrence under the cursor in file ``path`` (the innermost when several overlap)."""
        best = None
        for o in self.occurrences:
            if self.real_of(o.file) != path:
                continue
            (sl, sc), (el, ec) = o.range
            if (sl, sc) <= pos <= (el, ec) and (best is None or o.range[0] >= best.range[0]):
                best = o
        return best

    def definitions(self, key: Key) -> list[Occurrence]:
        return [o for o in self.occurrences if o.key == key and o.definition]

    def references(self, key: Key) -> list[Occurrence]:
        return [o for o in self.occurrences if o.key == key]


# ---- parsing only what an edit touched ---------------------------------------------------------------------


_DECL_START = re.compile(r"[A-Za-z_]")
# a module's lists of declarations (uses, skills, tactics, plays, scenes, playbooks, and any kind added later)
_MODULE_LISTS = tuple(f.name for f in dataclasses.fields(ast.Module) if f.name != "file")
_CACHE_LIMIT = 4000  # declarations kept per cache (a few thousand-line files' worth); the oldest go first


class ParseCache:
    """Parse a file declaration by declaration, reusing what did not change (``tactic lsp`` keeps one per
    session). A file is cut before every line that starts a top-level declaration (outside braces, parentheses
    and brackets; comments and strings blanked); each piece's lark tree is kept by its text, so an edit re-parses
    the declaration it touched only, and the syntax objects by (text, line, offset), so the declarations before
    the edit are not even rebuilt. The result equals ``parser.parse`` of the whole text (tests/test_lsp.py holds
    it to that); any piece that does not parse on its own, and any text the parser's limits refuse, is parsed
    whole by ``parser.parse``, so the diagnostics are the compiler's exactly."""

    def __init__(self) -> None:
        self.trees: dict[str, Any] = {}
        self.built: dict[tuple[str, str, int, int], tuple[list[tuple[str, list[Any]]], list[Diagnostic]]] = {}
        self.pieces_parsed = 0  # how many pieces went through lark (the tests and the benchmark read it)

    def parse(self, text: str, file: str, diags: Diagnostics) -> ast.Module | None:
        from .parser import MAX_DEPTH, MAX_PIECES, _depth, pieces, too_deep

        if "\x00" in text or (len(text) > MAX_PIECES and pieces(text) > MAX_PIECES) or too_deep(text) is not None:
            return parse(text, file, diags)
        module = ast.Module(file)
        got: list[tuple[list[tuple[str, list[Any]]], list[Diagnostic]]] = []
        for piece, line0, pos0 in split_declarations(text):
            key = (file, piece, line0, pos0)
            built = self.built.get(key)
            if built is None:
                tree = self.trees.get(piece)
                if tree is None:
                    try:
                        tree = _lark_parse(piece)
                    except Exception:  # noqa: BLE001 - a syntax error: the whole text says it as the compiler does
                        return parse(text, file, diags)
                    self.pieces_parsed += 1
                    if _depth(tree)[0] > MAX_DEPTH:
                        return parse(text, file, diags)
                    _bounded_put(self.trees, piece, tree)
                d = Diagnostics()
                part = _ShiftedBuilder(file, d, line0, pos0).transform(tree)
                built = ([(k, list(getattr(part, k))) for k in _MODULE_LISTS], list(d.items))
                _bounded_put(self.built, key, built)
            got.append(built)
        for lists, ds in got:
            for k, items in lists:
                getattr(module, k).extend(items)
            diags.items.extend(ds)
        return module


def _bounded_put(cache: dict[Any, Any], key: Any, value: Any) -> None:
    if len(cache) >= _CACHE_LIMIT:
        for k in list(cache)[: _CACHE_LIMIT // 4]:
            del cache[k]
    cache[key] = value


def _lark_parse(text: str) -> Any:
    from .parser import _lark

    return _lark().parse(text, start="start")


def split_declarations(text: str) -> list[tuple[str, int, int]]:
    """The text cut into pieces that each hold whole top-level declarations: (piece, lines before it, characters
    before it). A piece starts at a line whose first character begins a name at depth 0 of `{ ( [`; comments and
    strings are blanked first so their brackets do not count. Unbalanced text gives fewer, larger pieces."""
    from .parser import _BLANK

    blanked = _BLANK.sub(lambda m: " " * len(m.group()), text) if ("#" in text or "/" in text or '"' in text) \
        else text
    cuts = [0]
    depth = 0
    offset = 0
    lines = blanked.split("\n")
    starts: list[int] = []
    for i, line in enumerate(lines):
        if i and depth == 0 and line[:1] and _DECL_START.match(line[:1]):
            cuts.append(offset)
            starts.append(i)
        depth += (line.count("{") + line.count("(") + line.count("[")
                  - line.count("}") - line.count(")") - line.count("]"))
        offset += len(line) + 1
    out = []
    line_of = [0, *starts]
    for k, c in enumerate(cuts):
        end = cuts[k + 1] if k + 1 < len(cuts) else len(text)
        out.append((text[c:end], line_of[k], c))
    return out


def _shifted_builder() -> type:
    from .parser import _Builder

    class Shifted(_Builder):  # type: ignore[misc, valid-type]
        """The parser's builder for a piece that starts ``line0`` lines and ``pos0`` characters into its file."""

        def __init__(self, file: str, diags: Diagnostics, line0: int, pos0: int) -> None:
            super().__init__(file, diags)
            self.line0, self.pos0 = line0, pos0

        def _s(self, meta: Any) -> Span:
            if getattr(meta, "empty", False):
                return Span.whole_file(self.file)
            return Span(self.file, meta.line + self.line0, meta.column, meta.end_line + self.line0, meta.end_column,
                        meta.start_pos + self.pos0, meta.end_pos + self.pos0)

        def _t(self, tok: Any) -> Span:
            return Span(self.file, (tok.line or 1) + self.line0, tok.column or 1, (tok.end_line or 1) + self.line0,
                        tok.end_column or 1, (tok.start_pos or 0) + self.pos0, (tok.end_pos or 0) + self.pos0)

    return Shifted


_SHIFTED: type | None = None


def _ShiftedBuilder(file: str, diags: Diagnostics, line0: int, pos0: int) -> Any:  # noqa: N802
    global _SHIFTED
    if _SHIFTED is None:
        _SHIFTED = _shifted_builder()
    return _SHIFTED(file, diags, line0, pos0)


def analyze(path: Path, overlay: dict[str, str], registry: Registry | None = None,
            cache: ParseCache | None = None) -> Analysis:
    """Compile the file at ``path`` (and what it uses), reading open documents from ``overlay`` (real path ->
    text). ``cache``: parse only the declarations that changed since the cache last saw these files (the
    language server's). Never raises for bad input."""
    from .compiler import compile_loaded

    reg = registry or compiler_registry()
    diags = Diagnostics()
    token = SOURCE_OVERLAY.set(overlay)
    ptoken = SOURCE_PARSER.set(cache.parse if cache is not None else None)
    try:
        loaded = load([path], diags, None)
        compile_loaded(loaded, diags, reg)
    finally:
        SOURCE_PARSER.reset(ptoken)
        SOURCE_OVERLAY.reset(token)
    shown = loaded.roots[0] if loaded.roots else display(path)
    a = Analysis(Path(os.path.realpath(path)), shown, loaded, diags.sorted(), reg)
    for f in loaded.sources:
        a.real_paths[f] = Path(os.path.realpath(f))
    a.real_paths[shown] = a.path
    return a


def parse_only(text: str, shown: str) -> ast.Module | None:
    """The syntax tree of a text, or None when it does not parse."""
    return parse(normalize_newlines(text.removeprefix("\ufeff")), shown, Diagnostics())


# ---- the index -----------------------------------------------------------------------------------------------


class _Indexer:
    def __init__(self, a: Analysis):
        self.a = a
        # kind -> name -> defs
        self.decls: dict[str, dict[str, list[tuple[str, Any]]]] = {"tactic": {}, "play": {}, "playbook": {}}
        self.aliases: set[str] = set()
        self.locals: dict[str, set[str]] = {}  # tactic -> the names it declares with `let`, `condition`, ...

    def add(self, file: str, span: Span, key: Key, definition: bool = False, node: Any = None,
            owner: Any = None) -> None:
        self.a.occurrences.append(Occurrence(file, span_range(span), key, definition, node, owner))

    def run(self) -> None:
        mods = self.a.loaded.modules
        for file, m in mods.items():
            for t in m.tactics:
                self.decls["tactic"].setdefault(t.name, []).append((file, t))
            for p in m.plays:
                self.decls["play"].setdefault(p.name, []).append((file, p))
            for b in m.playbooks:
                self.decls["playbook"].setdefault(b.name, []).append((file, b))
            self.aliases.update(s.name for s in m.skills)
        for file, m in mods.items():
            for u in m.uses:
                self.use(file, u)
            for s in m.skills:
                self.skill_def(file, s)
            for t in m.tactics:
                self.tactic(file, t)
            for p in m.plays:
                self.play(file, p)
            for sc in m.scenes:
                self.scene(file, sc)
            for b in m.playbooks:
                self.playbook(file, b)

    def resolve(self, kind: str, name: str, file: str) -> tuple[str, Any] | None:
        """The declaration a tactic or play name written in ``file`` means: `STEM.NAME` is NAME of the file
        STEM; a plain name is the file's own, else one of a file it uses, else any loaded one."""
        stem, _, short = name.rpartition(".")
        found = self.decls[kind].get(short, [])
        if stem:
            found = [d for d in found if Path(d[0]).stem == stem]
        if not found:
            return None
        uses = self.a.loaded.imports.get(file, [])
        return next((d for d in found if d[0] == file), None) or next((d for d in found if d[0] in uses), None) \
            or found[0]

    def use(self, file: str, u: ast.Use) -> None:
        from .loader import resolve_use

        importer = self.a.real_of(file)
        target, *_ = resolve_use(importer, u.path, _root_of(self.a, file))
        key: Key = ("use", str(target) if target is not None else "")
        self.add(file, u.span, key, node=u)

    def skill_def(self, file: str, s: ast.SkillDef) -> None:
        self.add(file, s.name_span, ("alias", s.name), True, s)
        self.add(file, s.primitive_span, ("skill", s.primitive))
        for a in s.args:
            self.add(file, a.name_span, ("arg", s.primitive, a.name))
            self.value(file, a.value, set(), None, None)

    def tactic(self, file: str, t: ast.TacticDecl) -> None:
        self.add(file, t.name_span, ("tactic", file, t.name), True, t)
        for local in _named_nodes(t):  # what a tactic declares besides states and parameters (memory, conditions)
            self.add(file, local.name_span, ("local", file, t.name, local.name), True, local, t)
            self.locals[t.name] = self.locals.get(t.name, set()) | {local.name}
        params = {p.name for p in t.params}
        for p in t.params:
            self.add(file, p.name_span, ("param", file, t.name, p.name), True, p, t)
            if p.default is not None:
                self.expr(file, p.default, set(), None, t)
        for s in t.starts:
            self.add(file, s.span, ("state", file, t.name, s.name), owner=t)
        for st in t.states:
            self.add(file, st.name_span, ("state", file, t.name, st.name), True, st, t)
            sub = self.resolve("tactic", st.skill, file) if st.skill not in self.a.registry.skills else None
            skill_key: Key = ("alias", st.skill) if st.skill in self.aliases else (
                ("tactic", sub[0], sub[1].name) if sub is not None else ("skill", st.skill))  # or a sub-tactic
            self.add(file, st.skill_span, skill_key, owner=t)
            for a in st.args:
                self.add(file, a.name_span, ("arg", st.skill, a.name), owner=t)
                self.value(file, a.value, params, t.name, t)
            self.clauses(file, st.clauses, params, t)
        for term in t.terminals:
            self.add(file, term.name_span, ("state", file, t.name, term.name), True, term, t)
            self.clauses(file, term.clauses, params, t)
        self.generic(file, t, params, t.name, t, skip={"params", "starts", "states", "terminals", "name_span",
                                                        "span"})

    def clauses(self, file: str, clauses: list[ast.ClauseNode], params: set[str], t: ast.TacticDecl) -> None:
        for c in clauses:
            if c.condition is not None:
                self.expr(file, c.condition, params, t.name, t)
            for b in c.branches:
                if b.probability is not None:
                    self.expr(file, b.probability, params, t.name, t)
                self.add(file, b.target_span, ("state", file, t.name, b.target), owner=t)

    def play(self, file: str, p: ast.PlayDecl) -> None:
        self.add(file, p.name_span, ("play", file, p.name), True, p)
        params = {q.name for q in p.params}
        for q in p.params:
            self.add(file, q.name_span, ("param", file, p.name, q.name), True, q, p)
            if q.default is not None:
                self.expr(file, q.default, set(), None, p)
        for r in p.roles:
            self.add(file, r.name_span, ("role", file, p.name, r.name), True, r, p)
            self.runs(file, r.tactic, r.tactic_span, r.args, params, p.name, p, "tactic")
        play_states = getattr(p, "states", [])  # a play as a state machine (docs/language.md, "Plays")
        for s in getattr(p, "starts", []):
            self.add(file, s.span, ("state", file, p.name, s.name), owner=p)
        for ps in play_states:
            self.add(file, ps.name_span, ("state", file, p.name, ps.name), True, ps, p)
            for asg in getattr(ps, "assigns", []):
                self.add(file, asg.role_span, ("role", file, p.name, asg.role), owner=p)
                self.runs(file, asg.tactic, asg.tactic_span, asg.args, params, p.name, p, "tactic")
            for c in getattr(ps, "clauses", []):
                if c.condition is not None:
                    self.expr(file, c.condition, params, p.name, p)
                for b in c.branches:
                    if b.probability is not None:
                        self.expr(file, b.probability, params, p.name, p)
                    self.add(file, b.target_span, ("state", file, p.name, b.target), owner=p)
        self.generic(file, p, params, p.name, p, skip={"params", "roles", "name_span", "span", "starts", "states"})

    def runs(self, file: str, name: str, span: Span, args: list[ast.Arg], params: set[str], owner_name: str | None,
             owner: Any, kind: str) -> None:
        target = self.resolve(kind, name, file)
        self.add(file, span, (kind, target[0], target[1].name) if target else (kind, "", name), owner=owner)
        for a in args:
            if target is not None:
                self.add(file, a.name_span, ("param", target[0], target[1].name, a.name), owner=owner)
            self.value(file, a.value, params, owner_name, owner)

    def scene(self, file: str, sc: ast.SceneDecl) -> None:
        if sc.span is not None:
            self.add(file, sc.name_span, ("scene", sc.name), True, sc)
        for r in sc.robots:
            if isinstance(r.behaviour, ast.RunsNode):
                self.runs(file, r.behaviour.tactic, r.behaviour.tactic_span, r.behaviour.args, set(), None, sc,
                          "tactic")
        if sc.play is not None:
            self.runs(file, sc.play.tactic, sc.play.tactic_span, sc.play.args, set(), None, sc, "play")
        if sc.playbook is not None:
            self.runs(file, sc.playbook[0], sc.playbook[1], [], set(), None, sc, "playbook")
        self.generic(file, sc, set(), None, sc, skip={"play", "playbook", "name_span", "span"}, runs_done=True)

    def playbook(self, file: str, b: ast.PlaybookDecl) -> None:
        """A playbook: its name, and each entry's play (definition, hover, references) and expressions."""
        self.add(file, b.name_span, ("playbook", file, b.name), True, b)
        for e in b.entries:
            self.runs(file, e.play, e.play_span, e.args, set(), None, b, "play")
            for x in (e.condition, e.priority, e.hold):
                if x is not None:
                    self.expr(file, x, set(), None, b)

    def value(self, file: str, v: Any, params: set[str], owner_name: str | None, owner: Any) -> None:
        if isinstance(v, ast.Dist):
            for e in v.args:
                self.expr(file, e, params, owner_name, owner)
        elif isinstance(v, ast.Expr):
            self.expr(file, v, params, owner_name, owner)

    def expr(self, file: str, e: ast.Expr, params: set[str], owner_name: str | None, owner: Any) -> None:
        stack: list[Any] = [e]
        while stack:
            n = stack.pop()
            if isinstance(n, ast.Name):
                if n.id in self.locals.get(owner_name or "", set()) and isinstance(owner, ast.TacticDecl):
                    self.add(file, n.span, ("local", file, owner_name or "", n.id), owner=owner)
                elif n.id in params and owner_name is not None:
                    self.add(file, n.span, ("param", file, owner_name, n.id), owner=owner)
                elif n.id in self.a.registry.functions:
                    self.add(file, n.span, ("function", n.id), owner=owner)
            elif isinstance(n, ast.Call):
                self.add(file, n.func_span, ("function", n.func), owner=owner)
                for a in n.args:
                    stack.append(a.value)
            elif dataclasses.is_dataclass(n) and not isinstance(n, type):
                for f in dataclasses.fields(n):
                    stack.extend(_children(getattr(n, f.name)))

    def generic(self, file: str, node: Any, params: set[str], owner_name: str | None, owner: Any,
                skip: set[str], runs_done: bool = False) -> None:
        """Expressions anywhere else in a declaration (scene items; constructs added to the language later)."""
        for f in dataclasses.fields(node):
            if f.name in skip:
                continue
            for child in _children(getattr(node, f.name)):
                if isinstance(child, ast.Expr):
                    self.expr(file, child, params, owner_name, owner)
                elif isinstance(child, ast.RunsNode) and runs_done:
                    continue
                elif isinstance(child, ast.RoleDecl) and owner_name is not None:  # roles nested in play states
                    self.add(file, child.name_span, ("role", file, owner_name, child.name), True, child, owner)
                    self.runs(file, child.tactic, child.tactic_span, child.args, params, owner_name, owner, "tactic")
                elif dataclasses.is_dataclass(child) and not isinstance(child, type) \
                        and not isinstance(child, Span):
                    self.generic(file, child, params, owner_name, owner, skip=set(), runs_done=runs_done)


_NOT_LOCAL = (ast.StateDecl, ast.TerminalDecl, ast.ParamDecl, ast.Arg, ast.Dist, ast.TacticDecl)


def _named_nodes(node: Any) -> list[Any]:
    """Declarations inside ``node`` with a ``name`` and a ``name_span`` that are not states, parameters or
    arguments: memory (`let`) and named conditions, and what the language declares that way later."""
    out: list[Any] = []
    stack = [c for f in dataclasses.fields(node) for c in _children(getattr(node, f.name))]
    while stack:
        n = stack.pop()
        if isinstance(n, ast.Expr):
            continue
        if isinstance(getattr(n, "name", None), str) and isinstance(getattr(n, "name_span", None), Span) \
                and not isinstance(n, _NOT_LOCAL):
            out.append(n)
        stack.extend(c for f in dataclasses.fields(n) for c in _children(getattr(n, f.name)))
    return sorted(out, key=lambda n: n.name_span.start)


def _children(value: Any) -> list[Any]:
    if isinstance(value, list | tuple):
        out: list[Any] = []
        for v in value:
            out.extend(_children(v))
        return out
    if dataclasses.is_dataclass(value) and not isinstance(value, type) and not isinstance(value, Span):
        return [value]
    return []


def _root_of(a: Analysis, file: str) -> Path:
    from .loader import project_root

    return a.loaded.root_of.get(file) or project_root(a.real_of(file))


# ---- hover ---------------------------------------------------------------------------------------------------


def _unit_of(type_name: str) -> str | None:
    t = TYPE_NAMES.get(type_name)
    if t is None or t.kind != "scalar" or t.dim not in DISPLAY_UNIT:
        return None
    return DISPLAY_UNIT[t.dim][0]


def param_line(p: Param) -> str:
    unit = _unit_of(p.type)
    parts = [f"`{p.name}`: {p.type}" + (f" ({unit})" if unit else "")]
    if p.default is not None:
        parts.append(f"default `{p.default}`")
    elif p.optional:
        parts.append("optional")
    else:
        parts.append("required")
    if p.min is not None and p.max is not None:
        parts.append(f"from {p.min} to {p.max}")
    elif p.min is not None or p.max is not None:
        parts.append(f"at least {p.min}" if p.min is not None else f"at most {p.max}")
    if p.sampled:
        parts.append("may be sampled (`~`)")
    return "- " + ", ".join(parts) + (f" - {p.doc}" if p.doc else "")


def signature(name: str, params: tuple[Param, ...], returns: str | None = None) -> str:
    from .exprs import signature_text

    return signature_text(name, params, returns)


def skill_hover(sig: SkillSig) -> str:
    lines = [f"```tactic\n{signature(sig.name, sig.params)}\n```", f"skill: {sig.doc}"]
    if not sig.finishes:
        lines.append("_never finishes: `done` does not hold in its states_")
    lines += [param_line(p) for p in sig.params]
    return "\n\n".join(lines[:2]) + ("\n\n" + "\n".join(lines[2:]) if lines[2:] else "")


def function_hover(sig: FunctionSig) -> str:
    kind = "predicate" if sig.returns == "bool" else "quantity"
    out = f"```tactic\n{signature(sig.name, sig.params, sig.returns)}\n```\n\n{kind}: {sig.doc}"
    if sig.params:
        out += "\n\n" + "\n".join(param_line(p) for p in sig.params)
    return out


def _source(a: Analysis, file: str, span: Span) -> str:
    text = a.loaded.sources.get(file, "")
    return " ".join(text[span.start:span.end].split()) if span.end > span.start else ""


def hover(a: Analysis, path: Path, pos: Pos) -> tuple[str, Range] | None:
    """Markdown for what is under the cursor, and the range it covers."""
    o = a.at(path, pos)
    if o is None:
        return None
    kind = o.key[0]
    text: str | None = None
    reg = a.registry
    if kind == "skill":
        sig = reg.skills.get(o.key[1])
        text = skill_hover(sig) if sig else None
    elif kind == "function":
        fsig = reg.functions.get(o.key[1])
        text = function_hover(fsig) if fsig else None
    elif kind == "arg":
        sig = reg.skills.get(o.key[1])
        alias = next((d for d in a.definitions(("alias", o.key[1]))), None)
        if sig is None and alias is not None:
            sig = reg.skills.get(alias.node.primitive)
        p = sig.param(o.key[2]) if sig else None
        text = f"argument of `{sig.name}`\n\n{param_line(p)}" if sig and p else None
    else:
        defs = a.definitions(o.key)
        if defs:
            text = _definition_hover(a, defs[0])
        elif kind == "use":
            text = f"`{o.key[1]}`" if o.key[1] else None
    return (text, o.range) if text else None


def _definition_hover(a: Analysis, d: Occurrence) -> str | None:
    n = d.node
    if isinstance(n, ast.StateDecl):
        call = Span(d.file, 0, 0, 0, 0, n.skill_span.start, _args_end(a, d.file, n))
        head = f"state {n.name} = {_source(a, d.file, call)}"
        lines = [f"```tactic\n{head}\n```"]
        sig = a.registry.skills.get(n.skill)
        if sig is not None:
            lines.append(f"skill `{sig.name}`: {sig.doc}")
        if n.clauses:
            lines.append("\n".join(f"- `{_source(a, d.file, c.span)}`" for c in n.clauses))
        else:
            lines.append("_no clauses: the tactic stays in this state_")
        if d.owner is not None:
            lines.append(f"state of tactic `{d.owner.name}`")
        return "\n\n".join(lines)
    if type(n).__name__ == "PlayStateDecl":
        assigns = "\n".join(f"- `{_source(a, d.file, x.span)}`" for x in getattr(n, "assigns", []))
        clauses = "\n".join(f"- `{_source(a, d.file, c.span)}`" for c in getattr(n, "clauses", []))
        return (f"```tactic\nstate {n.name}\n```\n\nstate of play `{d.owner.name}`"
                + (f"\n\n{assigns}" if assigns else "") + (f"\n\n{clauses}" if clauses else ""))
    if isinstance(n, ast.TerminalDecl):
        return f"```tactic\n{n.kind} state {n.name}\n```\n\nends tactic `{d.owner.name}` with {n.kind}"
    if isinstance(n, ast.ParamDecl):
        unit = _unit_of(n.type_name)
        default = f" = {_source(a, d.file, n.default.span)}" if n.default is not None else ""
        owner = d.owner
        what = "tactic" if isinstance(owner, ast.TacticDecl) else "play"
        return (f"```tactic\n{n.name}: {n.type_name}{default}\n```\n\nparameter of {what} `{owner.name}`"
                + (f", in {unit}" if unit else "") + ("" if default else "; required"))
    if isinstance(n, ast.TacticDecl):
        params = ", ".join(_source(a, d.file, p.span) for p in n.params)
        start = n.starts[0].name if n.starts else "(none)"
        return (f"```tactic\ntactic {n.name}({params})\n```\n\n{len(n.states)} state(s), "
                f"{len(n.terminals)} terminal; start `{start}`; in `{d.file}`")
    if isinstance(n, ast.PlayDecl):
        params = ", ".join(_source(a, d.file, p.span) for p in n.params)
        roles = "\n".join(f"- `{_source(a, d.file, r.span)}`" for r in n.roles)
        return f"```tactic\nplay {n.name}({params})\n```\n\n{roles}\n\nin `{d.file}`"
    if isinstance(n, ast.SceneDecl):
        return f"```tactic\nscene {n.name}\n```\n\n{len(n.robots)} robot(s), {len(n.expects)} expectation(s)"
    if isinstance(n, ast.PlaybookDecl):
        entries = "\n".join(f"- `{_source(a, d.file, e.span)}`" for e in n.entries)
        return (f"```tactic\nplaybook {n.name}\n```\n\nwhich play runs in which game state, chosen every frame "
                f"(highest priority first, then as written):\n\n{entries}\n\nin `{d.file}`")
    if isinstance(n, ast.SkillDef):
        return f"```tactic\n{_source(a, d.file, n.span)}\n```\n\nconfigured skill (an alias of `{n.primitive}`)"
    if isinstance(n, ast.RoleDecl):
        return f"```tactic\n{_source(a, d.file, n.span)}\n```"
    span = getattr(n, "span", None)
    if isinstance(span, Span):  # memory, a named condition, ...
        where = f"\n\nin tactic `{d.owner.name}`" if d.owner is not None else ""
        return f"```tactic\n{_source(a, d.file, span)}\n```{where}"
    return None


def _args_end(a: Analysis, file: str, st: ast.StateDecl) -> int:
    """Where `Skill(...)` of a state ends (before its clause block)."""
    text = a.loaded.sources.get(file, "")
    depth, i = 0, st.skill_span.end
    while i < min(len(text), st.span.end):
        ch = text[i]
        if ch == "(":
            depth += 1
        elif ch == ")":
            depth -= 1
            if depth == 0:
                return i + 1
        i += 1
    return st.skill_span.end


# ---- definition, references, rename ---------------------------------------------------------------------------


@dataclass(frozen=True)
class Location:
    path: Path
    range: Range


def definition(a: Analysis, path: Path, pos: Pos) -> list[Location]:
    o = a.at(path, pos)
    if o is None:
        return []
    if o.key[0] == "use":
        return [Location(Path(o.key[1]), ((0, 0), (0, 0)))] if o.key[1] else []
    return [Location(a.real_of(d.file), d.range) for d in a.definitions(o.key)]


def references(a: Analysis, path: Path, pos: Pos, include_declaration: bool = True) -> list[Location]:
    o = a.at(path, pos)
    if o is None or o.key[0] in ("use",):
        return []
    return [Location(a.real_of(r.file), r.range) for r in a.references(o.key)
            if include_declaration or not r.definition]


class RenameError(Exception):
    """A rename that cannot be done (not a state or parameter, or not a valid new name)."""


_RENAMABLE = ("state", "param", "local", "tactic", "play")


def rename(a: Analysis, path: Path, pos: Pos, new_name: str) -> dict[Path, list[tuple[Range, str]]]:
    """The edits renaming what is under the cursor, by file: a state, a parameter, a memory value or named
    condition (`let`, `condition`), a tactic or a play (its declaration and every use in the loaded files; a
    qualified use `file.name` keeps its `file.`)."""
    o = a.at(path, pos)
    if o is None or o.key[0] not in _RENAMABLE:
        raise RenameError("only a state, a parameter, a memory value (`let`), a named condition, a tactic or a "
                          "play can be renamed")
    if not NAME_RE.match(new_name) or new_name in RESERVED:
        raise RenameError(f"`{new_name}` is not a name (letters, digits, `_`; not a keyword)")
    kind = o.key[0]
    if kind in ("local", "param"):  # one namespace inside a tactic: its parameters and what it declares
        scope = o.key[1:-1]
        if a.definitions(("local", *scope, new_name)) or a.definitions(("param", *scope, new_name)):
            raise RenameError(f"`{new_name}` is already declared there")
        if new_name in a.registry.functions:
            raise RenameError(f"`{new_name}` is a predicate or quantity of the language; choose another name")
    elif kind in ("tactic", "play"):
        if any(oc.definition and oc.key[0] in ("tactic", "play") and oc.key[-1] == new_name
               for oc in a.occurrences):
            raise RenameError(f"a tactic or play named `{new_name}` is already declared")
        if new_name in a.registry.skills:
            raise RenameError(f"`{new_name}` is a skill; a tactic of that name could not be told apart from it")
    elif a.definitions(o.key[:-1] + (new_name,)):
        raise RenameError(f"`{new_name}` is already declared there")
    edits: dict[Path, list[tuple[Range, str]]] = {}
    for r in a.references(o.key):
        rng = r.range
        if kind in ("tactic", "play"):
            rng = _after_qualifier(a, r)
        edits.setdefault(a.real_of(r.file), []).append((rng, new_name))
    return edits


def _after_qualifier(a: Analysis, o: Occurrence) -> Range:
    """The range of a tactic or play name without the `file.` a qualified use writes before it."""
    (sl, sc), (el, ec) = o.range
    lines = a.loaded.sources.get(o.file, "").split("\n")
    if sl == el and 0 <= sl < len(lines):
        dot = lines[sl].rfind(".", sc, ec)
        if dot >= 0:
            return (sl, dot + 1), (el, ec)
    return o.range


def prepare_rename(a: Analysis, path: Path, pos: Pos) -> Range | None:
    o = a.at(path, pos)
    if o is None or o.key[0] not in _RENAMABLE:
        return None
    return _after_qualifier(a, o) if o.key[0] in ("tactic", "play") else o.range


# ---- symbols ---------------------------------------------------------------------------------------------------


@dataclass
class Symbol:
    name: str
    kind: str  # tactic, play, scene, state, parameter, role, skill
    detail: str
    range: Range  # the whole declaration
    selection: Range  # its name
    children: list[Symbol] = field(default_factory=list)


def document_symbols(module: ast.Module | None, text: str) -> list[Symbol]:
    if module is None:
        return []

    def src(span: Span) -> str:
        return " ".join(text[span.start:span.end].split())

    out: list[Symbol] = []
    for s in module.skills:
        out.append(Symbol(s.name, "skill", f"= {s.primitive}(...)", span_range(s.span), span_range(s.name_span)))
    for t in module.tactics:
        kids = [Symbol(p.name, "parameter", p.type_name, span_range(p.span), span_range(p.name_span))
                for p in t.params]
        kids += [Symbol(st.name, "state", st.skill, span_range(st.span), span_range(st.name_span))
                 for st in t.states]
        kids += [Symbol(term.name, "state", f"{term.kind} state", span_range(term.span), span_range(term.name_span))
                 for term in t.terminals]
        out.append(Symbol(t.name, "tactic", f"{len(t.states)} state(s)", span_range(t.span), span_range(t.name_span),
                          kids))
    for p in module.plays:
        kids = [Symbol(r.name, "role", src(r.span), span_range(r.span), span_range(r.name_span)) for r in p.roles]
        kids += [Symbol(ps.name, "state", "play state", span_range(ps.span), span_range(ps.name_span))
                 for ps in getattr(p, "states", [])]
        out.append(Symbol(p.name, "play", f"{len(p.roles)} role(s)", span_range(p.span), span_range(p.name_span),
                          kids))
    for b in module.playbooks:
        kids = [Symbol(e.play, "play", src(e.span), span_range(e.span), span_range(e.play_span)) for e in b.entries]
        out.append(Symbol(b.name, "play", f"playbook, {len(b.entries)} entr{'y' if len(b.entries) == 1 else 'ies'}",
                          span_range(b.span), span_range(b.name_span), kids))
    for sc in module.scenes:
        whole = span_range(sc.span) if sc.span is not None else span_range(sc.name_span)
        out.append(Symbol(sc.name, "scene", f"{len(sc.robots)} robot(s)", whole, span_range(sc.name_span)))
    return out


def folding_ranges(module: ast.Module | None, text: str) -> list[tuple[int, int]]:
    """Lines to fold: every declaration and state over several lines, and runs of comment lines."""
    out: list[tuple[int, int]] = []

    def walk(symbols: list[Symbol]) -> None:
        for s in symbols:
            if s.range[1][0] > s.range[0][0]:
                out.append((s.range[0][0], s.range[1][0]))
            walk(s.children)

    walk(document_symbols(module, text))
    start = None
    lines = text.split("\n")
    for i, line in enumerate([*lines, ""]):
        comment = line.lstrip().startswith(("#", "//"))
        if comment and start is None:
            start = i
        elif not comment and start is not None:
            if i - 1 > start:
                out.append((start, i - 1))
            start = None
    return sorted(set(out))


def workspace_files(folders: list[Path], limit: int = 2000) -> list[Path]:
    """The .tactic/.scene files under the workspace folders (hidden folders and node_modules skipped)."""
    out: list[Path] = []
    for folder in folders:
        for dirpath, dirnames, filenames in os.walk(folder):
            dirnames[:] = sorted(d for d in dirnames if not d.startswith(".") and d != "node_modules")
            for f in sorted(filenames):
                if f.endswith(EXTENSIONS):
                    out.append(Path(dirpath) / f)
                    if len(out) >= limit:
                        return out
    return out


# ---- completion ----------------------------------------------------------------------------------------------


@dataclass
class Completion:
    label: str
    kind: str  # skill, function, state, parameter, unit, tactic, play, keyword, argument
    detail: str = ""
    doc: str = ""
    insert: str | None = None


_KEYWORDS_IN_TACTIC = ["state", "start", "success state", "failure state", "let", "condition", "timeout"]
_KEYWORDS_IN_STATE = ["when", "after", "otherwise", "let", "stay"]
_TOP = ["tactic", "play", "playbook", "scene", "use", "skill"]
_SCENE = ["division", "ball at", "robot", "opponent", "play", "playbook", "seed", "duration", "goal", "spec",
          "expect", "referee", "goalkeeper"]
_UNIT_NAMES = list(UNITS)
_UNIT_AFTER = re.compile(r"(?<![A-Za-z_0-9.])(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?[ \t]*[A-Za-z/^]*$")


def _enclosing(text: str, offset: int) -> tuple[str | None, str | None, int]:
    """(kind, name, start offset) of the top-level declaration the offset is in, read from the text (it may not
    parse while being typed)."""
    best: tuple[str | None, str | None, int] = (None, None, 0)
    # a playbook at the start of its line only (a scene's `playbook NAME` line is indented)
    for m in re.finditer(r"^(?:[ \t]*(tactic|play|scene)|(playbook))[ \t]+([A-Za-z_][A-Za-z0-9_]*)", text, re.M):
        if m.start() > offset:
            break
        best = (m.group(1) or m.group(2), m.group(3), m.start())
    return best


def _states_in(text: str, start: int) -> list[str]:
    nxt = re.search(r"^(?:[ \t]*(?:tactic|play|scene)|playbook)\b", text[start + 1:], re.M)
    body = text[start:start + 1 + nxt.start()] if nxt else text[start:]
    return list(dict.fromkeys(re.findall(r"\bstate[ \t]+([A-Za-z_][A-Za-z0-9_]*)", body)))


def _params_in(text: str, start: int) -> list[tuple[str, str]]:
    m = re.match(r"[ \t]*(?:tactic|play)[ \t]+\w+[ \t]*\(([^)]*)\)", text[start:])
    if m is None:
        return []
    return re.findall(r"([A-Za-z_]\w*)[ \t]*:[ \t]*([A-Za-z_]\w*)", m.group(1))


def _open_call(before: str) -> str | None:
    """The name of the call whose `(` is open at the end of ``before`` (on this line), else None."""
    depth = 0
    for i in range(len(before) - 1, -1, -1):
        ch = before[i]
        if ch == ")":
            depth += 1
        elif ch == "(":
            if depth == 0:
                m = re.search(r"([A-Za-z_][A-Za-z0-9_]*)[ \t]*$", before[:i])
                return m.group(1) if m else None
            depth -= 1
    return None


def used_declarations(text: str, path: Path | None, overlay: dict[str, str] | None = None) -> dict[str, set[str]]:
    """The tactics, plays and skill aliases declared in the files a text `use`s (read from the `use` lines, so it
    works while the text does not parse), one level deep."""
    from .loader import project_root, read_source, resolve_use

    out: dict[str, set[str]] = {"tactic": set(), "play": set(), "alias": set()}
    if path is None:
        return out
    token = SOURCE_OVERLAY.set(overlay or {})
    try:
        root = project_root(path)
        for written in re.findall(r'^[ \t]*use[ \t]+"([^"\n]*)"', text, re.M)[:50]:
            target, *_ = resolve_use(path, written, root)
            if target is None:
                continue
            src = read_source(target, str(target), Diagnostics())
            if src is None:
                continue
            for kind, word in (("tactic", "tactic"), ("play", "play"), ("alias", "skill")):
                out[kind].update(re.findall(rf"^[ \t]*{word}[ \t]+([A-Za-z_]\w*)", src, re.M))
    finally:
        SOURCE_OVERLAY.reset(token)
    return out


def completions(text: str, pos: Pos, registry: Registry, analysis: Analysis | None = None,
                used: dict[str, set[str]] | None = None) -> list[Completion]:
    """What may be typed at ``pos``, from the text before the cursor (the document may not parse); ``used``:
    the names of the files it uses (``used_declarations``)."""
    lines = text.split("\n")
    line = lines[pos[0]] if 0 <= pos[0] < len(lines) else ""
    before = line[:pos[1]]
    offset = sum(len(x) + 1 for x in lines[:pos[0]]) + len(before)
    kind, owner, start = _enclosing(text, offset)
    used = used or {}
    known = {kind: {o.key[-1] for o in (analysis.occurrences if analysis else []) if o.key[0] == kind
                    and o.definition} | used.get(kind, set()) for kind in ("tactic", "play", "alias")}
    tactics = sorted(known["tactic"] | set(re.findall(r"^[ \t]*tactic[ \t]+(\w+)", text, re.M)))
    plays = sorted(known["play"] | set(re.findall(r"^[ \t]*play[ \t]+(\w+)", text, re.M)))
    aliases = sorted(known["alias"] | set(re.findall(r"^[ \t]*skill[ \t]+(\w+)", text, re.M)))
    word = re.search(r"[A-Za-z_0-9]*$", before)
    stem = before[:len(before) - len(word.group())] if word else before

    def skills() -> list[Completion]:
        out = [Completion(s.name, "skill", signature(s.name, s.params), s.doc, None) for s in registry.skills.values()]
        return out + [Completion(n, "skill", "configured skill") for n in aliases]

    def functions() -> list[Completion]:
        return [Completion(f.name, "function", signature(f.name, f.params, f.returns), f.doc)
                for f in registry.functions.values()]

    def params() -> list[Completion]:
        if kind not in ("tactic", "play"):
            return []
        out = [Completion(n, "parameter", t) for n, t in _params_in(text, start)]
        body = text[start:offset]
        names = dict.fromkeys(re.findall(r"\b(?:let|condition)[ \t]+([A-Za-z_]\w*)[ \t]*[=~]", body))
        return out + [Completion(n, "parameter", "declared in this tactic") for n in names]

    if _UNIT_AFTER.search(before) and not re.search(r"\b(?:robot|opponent|seed|over)[ \t]+[0-9]+[ \t]*\w*$", before):
        return [Completion(u, "unit", UNITS[u][1].describe()) for u in _UNIT_NAMES]
    if re.search(r"(?:\bruns|\brole[ \t]+\w+[ \t]*=)[ \t]*\w*$", before):
        return [Completion(t, "tactic", "tactic") for t in tactics]
    if re.search(r"^[ \t]*play[ \t]+\w*$", before) and kind == "scene":
        return [Completion(p, "play", "play") for p in plays]
    if kind == "playbook" and re.search(r"->[ \t]*\w*$", before):  # the play an entry runs
        return [Completion(p, "play", "play") for p in plays]
    if kind == "scene" and re.search(r"^[ \t]*playbook[ \t]+\w*$", before):
        books = sorted(set(re.findall(r"^[ \t]*playbook[ \t]+(\w+)", text, re.M)) | {
            o.key[-1] for o in (analysis.occurrences if analysis else []) if o.key[0] == "playbook" and o.definition})
        return [Completion(b, "play", "playbook") for b in books]
    if kind == "scene" and re.search(r"^[ \t]*referee[ \t]+\w*$", before):
        return [Completion(c, "keyword", "referee command") for c in REFEREE_COMMANDS]
    if re.search(r"(?:->|\bstart)[ \t]*\w*$", before) and kind in ("tactic", "play"):
        return [Completion(s, "state", "state") for s in _states_in(text, start)]
    if re.search(r"~[ \t]*\w*$", before):  # `let aim ~ `, `speed ~ `: a distribution
        return [Completion(n, "function", sig, doc, None) for n, sig, doc in DISTRIBUTIONS]
    if re.search(r"\bstate[ \t]+\w+[ \t]*=[ \t]*\w*$", before):  # a skill, or a tactic run as a sub-tactic
        own = owner if kind == "tactic" else None
        return skills() + [Completion(t, "tactic", "tactic (runs as a sub-tactic)") for t in tactics if t != own]
    if re.search(r"\bskill[ \t]+\w+[ \t]*=[ \t]*\w*$", before):
        return skills()
    call = _open_call(before)
    if call is not None and re.search(r"[(,][ \t]*\w*$", before):
        sig = registry.skills.get(call)
        if sig is not None:
            return [Completion(p.name, "argument", p.type, param_line(p), f"{p.name} = ") for p in sig.params]
        fsig = registry.functions.get(call)
        target = _declared(analysis, "tactic", call) or _declared(analysis, "play", call)
        if target and isinstance(target[0].node, ast.TacticDecl | ast.PlayDecl):
            return [Completion(p.name, "argument", p.type_name, insert=f"{p.name} = ") for p in target[0].node.params]
        if fsig is not None:
            return functions() + params()
    if not stem.strip():
        if kind is None or (kind and not _inside_braces(text, start, offset)):
            return [Completion(k, "keyword") for k in _TOP]
        if kind == "tactic":
            return [Completion(k, "keyword") for k in _KEYWORDS_IN_TACTIC + _KEYWORDS_IN_STATE] + skills()
        if kind == "scene":
            return [Completion(k, "keyword") for k in _SCENE]
        if kind == "play":
            return [Completion("role", "keyword")]
        if kind == "playbook":  # an entry, or the game-state predicates of its condition
            return [Completion(k, "keyword") for k in ("when", "otherwise", "priority", "hold")] + functions()
    return functions() + params() + skills() + [Completion(k, "keyword") for k in ("not", "and", "or", "done",
                                                                                   "true", "false", "succeeded",
                                                                                   "failed")]


# What may follow `~` (docs/language.md, "Sampled arguments"): (name, signature, documentation)
DISTRIBUTIONS = (
    ("uniform", "uniform(low, high) | uniform(region)",
     "A number uniformly in [low, high] (same unit for both), a point along the segment from one point to "
     "another, or a point in a region (`uniform(opponent_goal_mouth)`)."),
    ("normal", "normal(mean, sd)",
     "A number with a normal distribution; for a point mean, each coordinate with sd (a length)."),
    ("choice", "choice(a, b, ...)", "One of the options, each equally likely (`choice(0.5 s, 1 s, 2 s)`)."),
)


@dataclass
class SignatureHelp:
    label: str
    doc: str
    params: list[tuple[str, str]]  # (label, doc)
    active: int


def signature_help(text: str, pos: Pos, registry: Registry, analysis: Analysis | None = None
                   ) -> SignatureHelp | None:
    """The signature of the skill, world function, tactic or play whose argument list the cursor is in."""
    lines = text.split("\n")
    before = lines[pos[0]][:pos[1]] if 0 <= pos[0] < len(lines) else ""
    name = _open_call(before)
    if name is None:
        return None
    open_at = _open_paren(before)
    inner = before[open_at + 1:]
    depth, active = 0, 0
    for ch in inner:
        if ch == "(":
            depth += 1
        elif ch == ")":
            depth -= 1
        elif ch == "," and depth == 0:
            active += 1
    sig = registry.skills.get(name)
    if sig is not None:
        return SignatureHelp(signature(name, sig.params), sig.doc,
                             [(_param_label(p), param_line(p)) for p in sig.params], active)
    fsig = registry.functions.get(name)
    if fsig is not None:
        return SignatureHelp(signature(name, fsig.params, fsig.returns), fsig.doc,
                             [(_param_label(p), param_line(p)) for p in fsig.params], active)
    for kind in ("tactic", "play"):
        defs = _declared(analysis, kind, name)
        if defs and isinstance(defs[0].node, ast.TacticDecl | ast.PlayDecl):
            src = analysis.loaded.sources.get(defs[0].file, "") if analysis else ""
            ps = [" ".join(src[p.span.start:p.span.end].split()) for p in defs[0].node.params]
            return SignatureHelp(f"{name}({', '.join(ps)})", f"{kind} in `{defs[0].file}`",
                                 [(x, "") for x in ps], active)
    return None


def _declared(analysis: Analysis | None, kind: str, name: str) -> list[Occurrence]:
    """The declarations of the tactic or play ``name`` (``STEM.NAME`` too) among an analysis's files."""
    if analysis is None:
        return []
    stem, _, short = name.rpartition(".")
    return [o for o in analysis.occurrences if o.definition and o.key[0] == kind and o.key[-1] == short
            and (not stem or Path(o.file).stem == stem)]


def _param_label(p: Param) -> str:
    from .exprs import signature_text

    return signature_text("", [p])[1:-1]


def _open_paren(before: str) -> int:
    depth = 0
    for i in range(len(before) - 1, -1, -1):
        if before[i] == ")":
            depth += 1
        elif before[i] == "(":
            if depth == 0:
                return i
            depth -= 1
    return -1


def _inside_braces(text: str, start: int, offset: int) -> bool:
    return text.count("{", start, offset) > text.count("}", start, offset)


# ---- quick fixes -------------------------------------------------------------------------------------------------


@dataclass
class Fix:
    title: str
    path: Path
    edits: list[tuple[Range, str]]
    code: str
    preferred: bool = False


def _line_start(text: str, offset: int) -> int:
    return text.rfind("\n", 0, offset) + 1


def _offset_pos(text: str, offset: int) -> Pos:
    line = text.count("\n", 0, offset)
    return line, offset - _line_start(text, offset)


def fixes(a: Analysis, path: Path, wanted: Range | None = None) -> list[Fix]:
    """Quick fixes for the diagnostics of ``path`` (those overlapping ``wanted`` when given): the
    did-you-mean replacements, for W100 removing the state (of a tactic or a play), for W101 giving it a way
    out."""
    out: list[Fix] = []
    for d in a.diagnostics:
        if a.real_of(d.span.file) != path:
            continue
        r = span_range(d.span)
        if wanted is not None and (r[1] < wanted[0] or r[0] > wanted[1]):
            continue
        m = _DID_YOU_MEAN.search(d.help or "")
        if m and d.span.end_line == d.span.line:
            old = a.loaded.sources.get(d.span.file, "")[d.span.start:d.span.end]
            out.append(Fix(f"replace `{old}` with `{m.group(1)}`", path, [(r, m.group(1))], d.code, True))
        if d.code in ("W100", "W101"):
            out.extend(_state_fixes(a, d, path))
    return out


def _state_fixes(a: Analysis, d: Diagnostic, path: Path) -> list[Fix]:
    text = a.loaded.sources.get(d.span.file, "")
    mod = a.loaded.modules.get(d.span.file)
    if mod is None:
        return []
    if d.code == "W100":  # a tactic's state or a play's
        for st in [s for t in mod.tactics for s in t.states] + [s for p in mod.plays for s in p.states]:
            if st.name_span.start == d.span.start:
                return [_remove_state(text, st.name, st.span, d.code, path)]
        return []
    for t in mod.tactics:
        for st in t.states:
            if st.name_span.start != d.span.start:
                continue
            others = [s.name for s in t.states if s.name != st.name] + [s.name for s in t.terminals]
            start = t.starts[0].name if t.starts else None
            target = start if start and start != st.name else (others[0] if others else "next_state")
            indent = text[_line_start(text, st.span.start):st.span.start]
            indent = indent if not indent.strip() else ""
            block = f" {{\n{indent}  when done -> {target}\n{indent}}}"
            head_end = _args_end(a, d.span.file, st)
            return [Fix(f"add `when done -> {target}` to `{st.name}`", path,
                        [((_offset_pos(text, head_end), _offset_pos(text, st.span.end)), block)], d.code)]
    return []


def _remove_state(text: str, name: str, span: Span, code: str, path: Path) -> Fix:
    """Delete a state: its whole lines (with a comment after it) when no other code stands on them, else just
    its text."""
    begin = _line_start(text, span.start)
    end = text.find("\n", span.end)
    end = len(text) if end < 0 else end + 1
    if text[begin:span.start].strip():
        begin = span.start
    rest = text[span.end:end].strip()
    if rest and not rest.startswith(("#", "//")):  # code follows: keep the indentation, remove up to it
        begin = span.start
        end = span.end + len(text[span.end:end]) - len(text[span.end:end].lstrip(" \t"))
    return Fix(f"remove the unreachable state `{name}`", path,
               [((_offset_pos(text, begin), _offset_pos(text, end)), "")], code)


__all__ = ["Analysis", "analyze", "hover", "definition", "references", "rename", "prepare_rename",
           "document_symbols", "completions", "fixes", "workspace_files", "RenameError", "Location", "Symbol",
           "Completion", "Fix", "span_range", "parse_only", "Param"]
