"""`tactic lsp`: a language server for .tactic and .scene files over stdio (pygls, lsprotocol types).

It hands an editor what the compiler knows (tactic_dsl.lsp_analysis does the work): the diagnostics of
`tactic check` on open and on every change (only the declarations an edit touched are parsed again:
lsp_analysis.ParseCache; the name index is built on the first request that needs it), for the document, the
files it `use`s and the open documents that use it; hover from the registry and the syntax tree; definitions
and references; completion (distributions after `~`, skills and the file's tactics after `state x =`);
document and workspace symbols; rename of states, parameters, memory values, named conditions, tactics and
plays; formatting (`tactic fmt`); quick fixes for the did-you-mean hints and for W100 / W101. A broken document
never stops it: every request answers, and a handler that fails is logged and answered with an error (pygls's
JSON-RPC layer), never an exit.

Needs the `lsp` extra: ``pip install 'tactic-dsl[lsp]'``.
"""

from __future__ import annotations

import argparse
import asyncio
import logging
import os
import signal
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from . import lsp_analysis as ed

if TYPE_CHECKING:  # pragma: no cover
    from pygls.lsp.server import LanguageServer

log = logging.getLogger("tactic_dsl.lsp")

# seconds after the last change before a document is checked again. 0: at once, after the changes already
# received (a burst of keystrokes is checked once); a check of tactics/attacker.tactic takes ~10 ms, of a
# 2,000-line file ~60-100 ms with the parse cache (benchmarks/lsp_latency.py)
DEFAULT_DEBOUNCE = 0.0
_SEVERITY = {"error": 1, "warning": 2}
_SYMBOL_KIND = {"tactic": 5, "play": 5, "scene": 2, "state": 12, "parameter": 13, "role": 7, "skill": 12}
_COMPLETION_KIND = {"skill": 3, "function": 3, "state": 12, "parameter": 6, "unit": 11, "tactic": 7, "play": 7,
                    "keyword": 14, "argument": 5}


def _path_of(uri: str) -> Path:
    from pygls.uris import to_fs_path

    if uri.startswith("file:"):
        fs = to_fs_path(uri)
        if fs:
            return Path(os.path.realpath(fs))
    return Path(os.path.realpath(f"untitled-{abs(hash(uri))}.tactic"))


def _uri_of(path: Path) -> str:
    from pygls.uris import from_fs_path

    return from_fs_path(str(path)) or path.as_uri()


class TacticServer:
    """The state of one editor session: open documents, their analyses, pending checks."""

    def __init__(self, server: LanguageServer):
        self.ls = server
        self.analyses: dict[Path, ed.Analysis] = {}  # by the real path of an open document
        self.uris: dict[Path, str] = {}
        self.pending: dict[Path, asyncio.TimerHandle] = {}
        self.published: dict[Path, set[Path]] = {}  # open document -> the files it published diagnostics for
        self.debounce = float(os.environ.get("TACTIC_LSP_DEBOUNCE", DEFAULT_DEBOUNCE))
        self.symbol_cache: dict[Path, tuple[float, list[ed.Symbol]]] = {}
        self.parse_cache = ed.ParseCache()  # the declarations parsed so far, by their text (every document's)

    # ---- documents and diagnostics
    def overlay(self) -> dict[str, str]:
        out = {}
        for path, uri in self.uris.items():
            try:
                out[str(path)] = self.ls.workspace.get_text_document(uri).source
            except Exception:  # noqa: BLE001 - a document closed meanwhile
                continue
        return out

    def text_of(self, path: Path) -> str:
        uri = self.uris.get(path)
        if uri is not None:
            return self.ls.workspace.get_text_document(uri).source
        a = next((a for a in self.analyses.values() if path in a.real_paths.values()), None)
        if a is not None:
            for shown, real in a.real_paths.items():
                if real == path:
                    return a.loaded.sources.get(shown, "")
        try:
            return path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError):
            return ""

    def lines_of(self, path: Path) -> list[str]:
        return self.text_of(path).split("\n")

    def check(self, path: Path) -> None:
        """Analyse an open document now and publish the diagnostics of every file it loaded."""
        if path not in self.uris:
            return
        try:
            a = ed.analyze(path, self.overlay(), cache=self.parse_cache)
        except Exception:  # a bug in the compiler must not stop the server; the document keeps its last analysis
            log.exception("checking %s failed", path)
            return
        self.analyses[path] = a
        by_file = a.diagnostics_by_file()
        before = self.published.get(path, set())
        for f in before - set(by_file):
            if f not in self.uris or f == path:
                self.publish(f, [])
        for f, diags in by_file.items():
            if f != path and f in self.uris and f in self.analyses:
                continue  # an open file publishes its own diagnostics
            self.publish(f, [self.diagnostic(f, d, a) for d in diags])
        self.published[path] = set(by_file)

    def publish(self, path: Path, diagnostics: list[Any]) -> None:
        from lsprotocol import types as t

        uri = self.uris.get(path) or _uri_of(path)
        self.ls.text_document_publish_diagnostics(t.PublishDiagnosticsParams(uri=uri, diagnostics=diagnostics))

    def diagnostic(self, path: Path, d: Any, a: ed.Analysis) -> Any:
        from lsprotocol import types as t

        message = d.message + (f"\nhelp: {d.help}" if d.help else "")
        return t.Diagnostic(range=self.to_range(path, ed.span_range(d.span)), message=message, code=d.code,
                            severity=t.DiagnosticSeverity(_SEVERITY.get(d.severity, 1)), source="tactic",
                            code_description=None, data={"help": d.help})

    def schedule(self, path: Path) -> None:
        """Check ``path`` and the open documents that use it once the changes stop for ``debounce`` seconds."""
        loop = asyncio.get_event_loop()
        for p in {path} | self.dependents(path):
            handle = self.pending.pop(p, None)
            if handle is not None:
                handle.cancel()
            self.pending[p] = loop.call_later(self.debounce, self._run_pending, p)

    def _run_pending(self, path: Path) -> None:
        self.pending.pop(path, None)
        self.check(path)

    def dependents(self, path: Path) -> set[Path]:
        return {p for p, a in self.analyses.items() if p != path and path in a.real_paths.values()}

    # ---- positions
    def to_pos(self, path: Path, pos: ed.Pos) -> Any:
        from lsprotocol import types as t

        lines = self.lines_of(path)
        return self.ls.workspace.position_codec.position_to_client_units(lines, t.Position(*pos))

    def to_range(self, path: Path, r: ed.Range) -> Any:
        from lsprotocol import types as t

        return t.Range(start=self.to_pos(path, r[0]), end=self.to_pos(path, r[1]))

    def from_pos(self, path: Path, p: Any) -> ed.Pos:
        lines = self.lines_of(path)
        sp = self.ls.workspace.position_codec.position_from_client_units(lines, p)
        return sp.line, sp.character

    def analysis(self, uri: str) -> tuple[Path, ed.Analysis | None]:
        path = _path_of(uri)
        a = self.analyses.get(path)
        if a is None and path in self.uris:
            self.check(path)
            a = self.analyses.get(path)
        return path, a

    def location(self, loc: ed.Location) -> Any:
        from lsprotocol import types as t

        return t.Location(uri=self.uris.get(loc.path) or _uri_of(loc.path), range=self.to_range(loc.path, loc.range))


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("tactic-dsl")
    except PackageNotFoundError:  # pragma: no cover - run from a source tree
        return "0"


def build_server() -> LanguageServer:
    """The pygls server with every feature registered."""
    from lsprotocol import types as t
    from pygls.lsp.server import LanguageServer

    from .fmt import FormatError, format_text

    server = LanguageServer("tactic-lsp", _version(), text_document_sync_kind=t.TextDocumentSyncKind.Incremental)
    state = TacticServer(server)
    server.tactic = state  # type: ignore[attr-defined]

    @server.feature(t.INITIALIZE)
    def initialize(params: t.InitializeParams) -> None:
        opts = params.initialization_options
        if isinstance(opts, dict) and isinstance(opts.get("debounce"), int | float):
            state.debounce = max(0.0, float(opts["debounce"]))

    @server.feature(t.TEXT_DOCUMENT_DID_OPEN)
    def did_open(params: t.DidOpenTextDocumentParams) -> None:
        path = _path_of(params.text_document.uri)
        state.uris[path] = params.text_document.uri
        state.check(path)
        for p in state.dependents(path):
            state.schedule(p)

    @server.feature(t.TEXT_DOCUMENT_DID_CHANGE)
    def did_change(params: t.DidChangeTextDocumentParams) -> None:
        state.schedule(_path_of(params.text_document.uri))

    @server.feature(t.TEXT_DOCUMENT_DID_SAVE)
    def did_save(params: t.DidSaveTextDocumentParams) -> None:
        state.schedule(_path_of(params.text_document.uri))

    @server.feature(t.TEXT_DOCUMENT_DID_CLOSE)
    def did_close(params: t.DidCloseTextDocumentParams) -> None:
        path = _path_of(params.text_document.uri)
        handle = state.pending.pop(path, None)
        if handle is not None:
            handle.cancel()
        state.analyses.pop(path, None)
        for f in state.published.pop(path, set()):
            if f == path or f not in state.uris:
                state.publish(f, [])
        state.uris.pop(path, None)
        for p in state.dependents(path):
            state.schedule(p)

    @server.feature(t.WORKSPACE_DID_CHANGE_WATCHED_FILES)
    def watched_files_changed(params: t.DidChangeWatchedFilesParams) -> None:
        """A file changed on disk (saved elsewhere, checked out): check the open documents that use it again."""
        for change in params.changes:
            path = _path_of(change.uri)
            state.symbol_cache.pop(path, None)
            for p in state.dependents(path) | ({path} if path in state.uris else set()):
                state.schedule(p)

    @server.feature(t.TEXT_DOCUMENT_HOVER)
    def hover(params: t.HoverParams) -> t.Hover | None:
        path, a = state.analysis(params.text_document.uri)
        if a is None:
            return None
        got = ed.hover(a, path, state.from_pos(path, params.position))
        if got is None:
            return None
        text, r = got
        return t.Hover(contents=t.MarkupContent(kind=t.MarkupKind.Markdown, value=text),
                       range=state.to_range(path, r))

    @server.feature(t.TEXT_DOCUMENT_DEFINITION)
    def definition(params: t.DefinitionParams) -> list[t.Location]:
        path, a = state.analysis(params.text_document.uri)
        if a is None:
            return []
        return [state.location(loc) for loc in ed.definition(a, path, state.from_pos(path, params.position))]

    @server.feature(t.TEXT_DOCUMENT_REFERENCES)
    def references(params: t.ReferenceParams) -> list[t.Location]:
        path, a = state.analysis(params.text_document.uri)
        if a is None:
            return []
        pos = state.from_pos(path, params.position)
        found = ed.references(a, path, pos, params.context.include_declaration)
        # the same name in other open documents' analyses (a tactic used by several scenes)
        o = a.at(path, pos)
        if o is not None and o.key[0] in ("tactic", "play"):
            for other_path, other in state.analyses.items():
                if other_path != path:
                    found += [ed.Location(other.real_of(r.file), r.range) for r in other.references(o.key)
                              if params.context.include_declaration or not r.definition]
        return [state.location(loc) for loc in dict.fromkeys(found)]

    @server.feature(t.TEXT_DOCUMENT_COMPLETION, t.CompletionOptions(trigger_characters=[" ", "(", ",", ">"]))
    def completion(params: t.CompletionParams) -> t.CompletionList:
        path = _path_of(params.text_document.uri)
        text = state.text_of(path)
        pos = state.from_pos(path, params.position)
        a = state.analyses.get(path)
        items = ed.completions(text, pos, a.registry if a is not None else ed.compiler_registry(), a,
                               ed.used_declarations(text, path, state.overlay()))
        return t.CompletionList(is_incomplete=False, items=[
            t.CompletionItem(label=c.label, kind=t.CompletionItemKind(_COMPLETION_KIND.get(c.kind, 1)),
                             detail=c.detail or None,
                             documentation=t.MarkupContent(kind=t.MarkupKind.Markdown, value=c.doc) if c.doc
                             else None, insert_text=c.insert) for c in items])

    @server.feature(t.TEXT_DOCUMENT_SIGNATURE_HELP, t.SignatureHelpOptions(trigger_characters=["(", ","]))
    def signature_help(params: t.SignatureHelpParams) -> t.SignatureHelp | None:
        path = _path_of(params.text_document.uri)
        a = state.analyses.get(path)
        got = ed.signature_help(state.text_of(path), state.from_pos(path, params.position),
                                a.registry if a is not None else ed.compiler_registry(), a)
        if got is None:
            return None
        info = t.SignatureInformation(
            label=got.label, documentation=t.MarkupContent(kind=t.MarkupKind.Markdown, value=got.doc),
            parameters=[t.ParameterInformation(label=lab, documentation=t.MarkupContent(
                kind=t.MarkupKind.Markdown, value=d) if d else None) for lab, d in got.params])
        return t.SignatureHelp(signatures=[info], active_signature=0,
                               active_parameter=min(got.active, max(0, len(got.params) - 1)))

    @server.feature(t.TEXT_DOCUMENT_DOCUMENT_SYMBOL)
    def document_symbol(params: t.DocumentSymbolParams) -> list[t.DocumentSymbol]:
        path = _path_of(params.text_document.uri)
        text = state.text_of(path)
        module = ed.parse_only(text, str(path))
        if module is None and path in state.analyses:
            module = state.analyses[path].module  # the last text that parsed
        return [_doc_symbol(state, path, s) for s in ed.document_symbols(module, text)]

    @server.feature(t.TEXT_DOCUMENT_FOLDING_RANGE)
    def folding_range(params: t.FoldingRangeParams) -> list[t.FoldingRange]:
        path = _path_of(params.text_document.uri)
        text = state.text_of(path)
        module = ed.parse_only(text, str(path)) or (state.analyses[path].module if path in state.analyses else None)
        return [t.FoldingRange(start_line=a, end_line=b) for a, b in ed.folding_ranges(module, text)]

    @server.feature(t.WORKSPACE_SYMBOL)
    def workspace_symbol(params: t.WorkspaceSymbolParams) -> list[t.WorkspaceSymbol]:
        folders = [Path(_path_of(f.uri)) for f in (state.ls.workspace.folders or {}).values()]
        if not folders and state.ls.workspace.root_path:
            folders = [Path(state.ls.workspace.root_path)]
        files = set(ed.workspace_files(folders)) | set(state.uris)
        query = params.query.lower()
        out = []
        for f in sorted(files):
            for s in _symbols_of(state, Path(os.path.realpath(f))):
                for sym, container in [(s, None), *((c, s.name) for c in s.children)]:
                    if query in sym.name.lower():
                        out.append(t.WorkspaceSymbol(
                            name=sym.name, kind=t.SymbolKind(_SYMBOL_KIND.get(sym.kind, 13)),
                            container_name=container,
                            location=t.Location(uri=state.uris.get(f) or _uri_of(f),
                                                range=state.to_range(f, sym.selection))))
        return out[:500]

    @server.feature(t.TEXT_DOCUMENT_PREPARE_RENAME)
    def prepare_rename(params: t.PrepareRenameParams) -> t.Range | None:
        path, a = state.analysis(params.text_document.uri)
        if a is None:
            return None
        r = ed.prepare_rename(a, path, state.from_pos(path, params.position))
        return state.to_range(path, r) if r is not None else None

    @server.feature(t.TEXT_DOCUMENT_RENAME)
    def rename(params: t.RenameParams) -> t.WorkspaceEdit | None:
        from pygls.exceptions import JsonRpcInvalidParams

        path, a = state.analysis(params.text_document.uri)
        if a is None:
            return None
        pos = state.from_pos(path, params.position)
        try:
            edits = ed.rename(a, path, pos, params.new_name)
        except ed.RenameError as e:
            raise JsonRpcInvalidParams(str(e)) from None
        o = a.at(path, pos)
        for other_path, other in state.analyses.items():  # open documents that use it (a scene's arguments)
            if other_path != path and o is not None:
                for r in other.references(o.key):
                    got = edits.setdefault(other.real_of(r.file), [])
                    if (r.range, params.new_name) not in got:
                        got.append((r.range, params.new_name))
        return t.WorkspaceEdit(changes={
            state.uris.get(p) or _uri_of(p): [t.TextEdit(range=state.to_range(p, r), new_text=new) for r, new in es]
            for p, es in edits.items()})

    @server.feature(t.TEXT_DOCUMENT_FORMATTING)
    def formatting(params: t.DocumentFormattingParams) -> list[t.TextEdit] | None:
        path = _path_of(params.text_document.uri)
        text = state.text_of(path)
        try:
            new = format_text(text, str(path))
        except FormatError:
            return None  # a document that does not parse is left as it is (its diagnostics say why)
        if new == text:
            return []
        lines = text.split("\n")
        end = state.ls.workspace.position_codec.position_to_client_units(
            lines, t.Position(line=len(lines) - 1, character=len(lines[-1])))
        return [t.TextEdit(range=t.Range(start=t.Position(line=0, character=0), end=end), new_text=new)]

    @server.feature(t.TEXT_DOCUMENT_CODE_ACTION,
                    t.CodeActionOptions(code_action_kinds=[t.CodeActionKind.QuickFix]))
    def code_action(params: t.CodeActionParams) -> list[t.CodeAction]:
        path, a = state.analysis(params.text_document.uri)
        if a is None:
            return []
        wanted = (state.from_pos(path, params.range.start), state.from_pos(path, params.range.end))
        out = []
        for fix in ed.fixes(a, path, wanted):
            uri = state.uris.get(fix.path) or _uri_of(fix.path)
            related = [d for d in params.context.diagnostics if d.code == fix.code]
            out.append(t.CodeAction(
                title=fix.title, kind=t.CodeActionKind.QuickFix, is_preferred=fix.preferred or None,
                diagnostics=related or None,
                edit=t.WorkspaceEdit(changes={uri: [t.TextEdit(range=state.to_range(fix.path, r), new_text=new)
                                                    for r, new in fix.edits]})))
        return out

    return server


def _symbols_of(state: TacticServer, path: Path) -> list[ed.Symbol]:
    if path in state.uris:
        text = state.text_of(path)
        return ed.document_symbols(ed.parse_only(text, str(path)), text)
    try:
        mtime = path.stat().st_mtime
    except OSError:
        return []
    cached = state.symbol_cache.get(path)
    if cached is not None and cached[0] == mtime:
        return cached[1]
    text = state.text_of(path)
    syms = ed.document_symbols(ed.parse_only(text, str(path)), text)
    state.symbol_cache[path] = (mtime, syms)
    return syms


def _doc_symbol(state: TacticServer, path: Path, s: ed.Symbol) -> Any:
    from lsprotocol import types as t

    return t.DocumentSymbol(name=s.name, kind=t.SymbolKind(_SYMBOL_KIND.get(s.kind, 13)), detail=s.detail or None,
                            range=state.to_range(path, s.range), selection_range=state.to_range(path, s.selection),
                            children=[_doc_symbol(state, path, c) for c in s.children] or None)


def cmd_lsp(args: argparse.Namespace) -> int:
    from .cli import EXIT_OK, UserFileError

    try:
        import lsprotocol  # noqa: F401
        import pygls  # noqa: F401
    except ImportError:
        raise UserFileError("`tactic lsp` needs pygls and lsprotocol: pip install 'tactic-dsl[lsp]'") from None
    logging.basicConfig(level=logging.DEBUG if args.verbose else logging.WARNING, stream=sys.stderr,
                        format="tactic lsp: %(levelname)s %(name)s: %(message)s")
    if args.debounce is not None:
        os.environ["TACTIC_LSP_DEBOUNCE"] = str(args.debounce)
    server = build_server()
    interrupted = False

    def on_sigint(signum: int, frame: object) -> None:
        nonlocal interrupted
        interrupted = True
        raise KeyboardInterrupt

    # pygls ends its loop on KeyboardInterrupt and returns as after `exit`: remember the Ctrl-C, so that the
    # command exits 130 as every other command does (cli.main), not 0
    previous = signal.signal(signal.SIGINT, on_sigint)
    try:
        server.start_io()
    finally:
        signal.signal(signal.SIGINT, previous)
    if interrupted:
        raise KeyboardInterrupt
    return EXIT_OK


def register_commands(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = sub.add_parser(
        "lsp", help="language server for editors (LSP over stdio)",
        description="Run the tactic language server on stdin/stdout (Language Server Protocol): diagnostics, "
        "hover, go to definition, references, completion, symbols, rename, formatting and quick fixes for "
        ".tactic and .scene files. Editors start it themselves (editors/vscode). Needs the `lsp` extra "
        "(pygls). Logs go to stderr.")
    p.add_argument("--stdio", action="store_true", help="talk over stdin/stdout (the default and only transport; "
                   "accepted because editors pass it)")
    p.add_argument("--debounce", type=float, metavar="SECONDS", help=f"wait this long after the last change "
                   f"before checking again (default {DEFAULT_DEBOUNCE})")
    p.add_argument("-v", "--verbose", action="store_true", help="log every message to stderr")
    p.set_defaults(func=cmd_lsp)


__all__ = ["build_server", "register_commands", "TacticServer"]
