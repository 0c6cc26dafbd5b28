"""`tactic fmt`: the one canonical layout of tactic-language text (docs/language.md, "Layout").

The formatter works on the parse tree of the grammar itself (grammar.lark parsed with every token kept), not on
a list of known declarations, so a construct added to the grammar is laid out without a change here:

- a rule whose children hold a `{ ... }` is a block: each child between the braces starts its own line, one
  level (two spaces) deeper; a child tree that is only a wrapper of trees (no token of its own) lends its
  children as the lines;
- everything else of a declaration stays on one line, tokens separated by one space, except no space inside
  `( )`, before `,` `:` `)`, between a name and its `(`, around `.`, and after a unary `-`;
- a quantity is written `5 m/s` (number, one space, unit);
- top-level declarations are separated by one blank line, except in a run of one-line declarations of one kind
  (`use` lines, `skill` lines); there, and inside a block, a blank line of the source is kept (several become
  one), none after `{` or before `}`;
- comments stay where they were: at the end of the line of the token before them, or on their own line,
  indented like the line that follows. A comment inside a declaration that the layout puts on one line breaks
  it there, the rest continued four spaces deeper.

The result is checked before it is returned: re-lexed, it must give the same tokens (apart from the spacing of
quantities) and the same comments, so formatting can never change what a file means. Formatting formatted text
gives the same text.
"""

from __future__ import annotations

import argparse
import re
import sys
import threading
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

from lark import Lark, Token, Tree
from lark.exceptions import LarkError

from .diagnostics import Diagnostic, Diagnostics
from .parser import WholeWords, normalize_newlines, parse

INDENT = "  "
CONTINUATION = 2  # extra levels of a line a comment or the width broke
WIDTH = 100  # a longer line is broken: after a `,`, before `->` / `and` / `or` or a keyword; least nested first
MIN_REST = 16  # a break leaving fewer characters than this on the next line is taken only when no other fits
_BREAK_BEFORE = {"->", "and", "or"}
_NO_BREAK_BEFORE = {"not", "true", "false", "done"}

_NUMBER = re.compile(r"([0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_TIGHT_BEFORE = {")", ",", ":", "."}
_TIGHT_AFTER = {"(", "."}


class FormatError(Exception):
    """The text cannot be formatted: it does not parse (the diagnostics say where), or (a bug) the layout would
    change its tokens."""

    def __init__(self, diagnostics: list[Diagnostic], message: str = ""):
        self.diagnostics = diagnostics
        super().__init__(message or "; ".join(d.message for d in diagnostics))


_lock = threading.Lock()
_comments: list[Token] = []


@lru_cache(maxsize=1)
def _full_lark() -> Lark:
    """The grammar with every token kept (keywords, braces, commas) and comments handed to ``_comments``."""
    text = (Path(__file__).parent / "grammar.lark").read_text(encoding="utf-8")
    return Lark(text, parser="lalr", lexer="contextual", keep_all_tokens=True, maybe_placeholders=False,
                postlex=WholeWords(), start="start", lexer_callbacks={"COMMENT": _comments.append})


def _parse_full(text: str) -> tuple[Tree, list[Token]]:
    with _lock:
        _comments.clear()
        try:
            tree = _full_lark().parse(text)
            return tree, list(_comments)
        finally:
            _comments.clear()


@lru_cache(maxsize=1)
def _keyword_types() -> frozenset[str]:
    """The terminals that are fixed words or symbols of the grammar (`tactic`, `when`, `(`), not names."""
    return frozenset(t.name for t in _full_lark().terminals if t.pattern.type == "str")


_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_.]*")


def _is_name(tok: Token) -> bool:
    """A name (`GetBall`, a qualified `passing.passer`): its `(` follows without a space."""
    return tok.type not in _keyword_types() and _IDENT.fullmatch(str(tok)) is not None


def quantity_text(text: str) -> str:
    """``5m/s`` -> ``5 m/s``: the number, one space, the unit."""
    m = _NUMBER.match(text)
    if m is None:  # pragma: no cover - the grammar's QUANTITY starts with a number
        return text
    unit = text[m.end():].strip(" \t")
    return f"{m.group()} {unit}"


def _leaves(tree: Tree) -> list[Token]:
    out: list[Token] = []
    stack: list[Any] = [tree]
    while stack:
        node = stack.pop()
        if isinstance(node, Token):
            out.append(node)
        else:
            stack.extend(reversed(node.children))
    return out


def _token_key(tok: Token) -> tuple[str, str]:
    value = quantity_text(str(tok)) if tok.type == "QUANTITY" else str(tok)
    return tok.type, value


def _is_brace(node: Any, value: str) -> bool:
    return isinstance(node, Token) and node.type != "STRING" and str(node) == value


class _Out:
    """Lines being written, with breaks requested lazily so a comment can still join the line before it."""

    def __init__(self, comments: list[Token]):
        self.lines: list[str] = []
        self.cur: str | None = None
        self.indent = 0
        self.brk = 0  # pending break: 0 none, 1 new line, 2 blank line
        self.gap = True  # a blank line of the source may be kept at the pending break
        self.cont = False  # the pending break is one a comment forced (continuation)
        self.last_line = 0  # source line where the last thing written ends
        self.tight = True  # no space before the next token
        self.prev: Token | None = None
        self.comments = comments
        self.ci = 0
        self.depth = 0  # open parentheses
        self.ops: list[tuple[int, int]] = []  # where the current line may be broken: (offset, rank)

    def request(self, kind: int, gap: bool = True) -> None:
        if kind > self.brk or self.cont:
            self.gap = gap
        else:
            self.gap = self.gap and gap
        self.brk = max(self.brk, kind)
        self.cont = False

    def _force(self) -> None:
        if self.brk == 0:
            self.brk, self.cont, self.gap = 1, True, False

    def _end_line(self) -> None:
        """Append the current line, broken where it may be when it is wider than WIDTH."""
        assert self.cur is not None
        line, ops = self.cur.rstrip(), self.ops
        lead = len(line) - len(line.lstrip(" "))
        pad = " " * (lead + len(INDENT) * CONTINUATION) if not line.lstrip().startswith(("#", "//")) else ""
        while len(line) > WIDTH and pad:
            fits = [(r, len(line) - o < MIN_REST, -o) for o, r in ops if lead + 1 < o <= WIDTH]
            if not fits:
                later = [(r, o) for o, r in ops if o > WIDTH]
                if not later:
                    break
                at = min(later)[1]
            else:
                at = -min(fits)[2]
            head, rest = line[:at].rstrip(), line[at:].lstrip(" ")
            if not rest:
                break
            self.lines.append(head)
            shift = len(pad) - at - (len(line[at:]) - len(rest))
            line = pad + rest
            ops = [(o + shift, d) for o, d in ops if o > at]
            lead = len(pad)
        self.lines.append(line)
        self.ops = []

    def _break(self, src_line: int) -> None:
        blank = self.brk == 2 or (self.gap and self.brk >= 1 and src_line - self.last_line > 1)
        if self.cur is not None:
            self._end_line()
        if blank and self.lines and self.lines[-1] != "":
            self.lines.append("")
        level = self.indent + (CONTINUATION if self.cont else 0)
        self.cur = INDENT * level
        self.brk, self.gap, self.cont, self.tight = 0, True, False, True

    def flush_comments(self, before: int) -> None:
        while self.ci < len(self.comments) and (self.comments[self.ci].start_pos or 0) < before:
            c = self.comments[self.ci]
            self.ci += 1
            text = str(c).rstrip()
            line = c.line or 0
            if self.cur is not None and self.prev is not None and line == self.last_line and self.cur.strip():
                self.cur += "  " + text  # at the end of its line, as it was
                self._force()
                continue
            structural = self.brk > 0 and not self.cont
            if self.cur is not None and self.brk == 0:
                self._force()  # a comment of its own line inside a declaration: the line breaks there
            self._break(line)
            self.cur = (self.cur or "") + text
            self.last_line = line
            self.brk, self.gap, self.cont = 1, True, not structural

    def token(self, tok: Token, text: str, tight_after: bool = False) -> None:
        self.flush_comments(tok.start_pos or 0)
        if self.cur is None or self.brk:
            self._break(tok.line or 0)
        assert self.cur is not None
        value = str(tok)
        space = not (self.tight or value in _TIGHT_BEFORE
                     or (value == "(" and self.prev is not None and _is_name(self.prev)))
        if self.cur.strip() and self._may_break_before(tok, value):
            rank = 0 if value in _BREAK_BEFORE else {"COMP_OP": 2, "ADD_OP": 3}.get(tok.type, 1)
            self.ops.append((len(self.cur), 4 * self.depth + rank))
        self.cur += (" " if space else "") + text
        if value == "(":
            self.depth += 1
        elif value == ")":
            self.depth = max(0, self.depth - 1)
        elif value == ",":
            self.ops.append((len(self.cur), 4 * self.depth))
        self.tight = tight_after or value in _TIGHT_AFTER
        self.prev = tok
        self.last_line = tok.end_line or tok.line or self.last_line

    def _may_break_before(self, tok: Token, value: str) -> bool:
        """Before `->`, `and`, `or`, a binary operator or a keyword (not one right after a keyword or a number,
        as in `with probability`, `10 seeds`)."""
        if tok.type in ("STRING", "NAME"):
            return False
        if value in _BREAK_BEFORE:
            return True
        prev = self.prev
        after_keyword = prev is not None and prev.type != "NAME" and str(prev).isalpha()
        if tok.type in ("COMP_OP", "ADD_OP"):
            return not after_keyword and not self.tight
        return value.isalpha() and value not in _NO_BREAK_BEFORE and not after_keyword and not (
            prev is not None and prev.type in ("INT", "NUMBER"))

    def finish(self) -> str:
        self.request(1)
        self.flush_comments(1 << 62)
        if self.cur is not None:
            self._end_line()
        while self.lines and not self.lines[-1]:
            self.lines.pop()
        return "\n".join(self.lines) + "\n" if self.lines else ""


def _items(nodes: list[Any]) -> list[Any]:
    """The lines of a block: its child trees (a wrapper tree of trees only lends its children)."""
    out: list[Any] = []
    for n in nodes:
        if isinstance(n, Tree) and n.children and all(isinstance(c, Tree) for c in n.children) \
                and not _has_block(n):
            out.extend(_items(n.children))
        else:
            out.append(n)
    return out


def _has_block(tree: Tree) -> bool:
    return any(_is_brace(c, "{") for c in tree.children)


def _first_line(node: Any) -> int:
    if isinstance(node, Token):
        return node.line or 0
    leaves = _leaves(node)
    return (leaves[0].line or 0) if leaves else 0


def _one_liner(node: Any) -> bool:
    return isinstance(node, Tree) and not any(_is_brace(t, "{") for t in _leaves(node))


class _Layout:
    def __init__(self, out: _Out):
        self.o = out

    def node(self, node: Any, parent: Tree | None = None, index: int = 0) -> None:
        if isinstance(node, Token):
            text = quantity_text(str(node)) if node.type == "QUANTITY" else str(node)
            tight = parent is not None and parent.data == "neg" and index == 0
            self.o.token(node, text, tight_after=tight)
            return
        kids = node.children
        if not _has_block(node):
            for i, c in enumerate(kids):
                self.node(c, node, i)
            return
        i_open = next(i for i, c in enumerate(kids) if _is_brace(c, "{"))
        i_close = max(i for i, c in enumerate(kids) if _is_brace(c, "}"))
        for i in range(i_open):
            self.node(kids[i], node, i)
        self.node(kids[i_open], node, i_open)
        body = kids[i_open + 1:i_close]
        close = kids[i_close]
        inside = any((c.start_pos or 0) < (close.start_pos or 0) for c in self.o.comments[self.o.ci:])
        if not body and not inside:
            self.o.tight = True
            self.o.token(close, "}")
        else:
            self.o.indent += 1
            first = True
            for item in _items(body):
                if isinstance(item, Token) and str(item) in (",", ";"):
                    self.node(item, node)
                    continue
                self.o.request(1, gap=not first)
                first = False
                self.node(item, node)
            self.o.request(1, gap=not first)
            self.o.flush_comments(close.start_pos or 0)
            self.o.indent -= 1
            self.o.request(1, gap=False)
            self.node(close, node, i_close)
        for i in range(i_close + 1, len(kids)):
            self.node(kids[i], node, i)

    def module(self, tree: Tree) -> None:
        prev = None
        for item in tree.children:
            if prev is None:
                self.o.request(1)
            elif _one_liner(prev) and _one_liner(item) and prev.data == item.data:
                self.o.request(1)  # a run of `use` lines (or of `skill` lines): blank lines as in the source
            else:
                self.o.request(2)
            self.node(item, tree)
            prev = item


def format_text(text: str, file: str = "<text>") -> str:
    """The text in the canonical layout. Raises ``FormatError`` (with E001 diagnostics) when it does not parse."""
    text = normalize_newlines(text.removeprefix("\ufeff"))
    diags = Diagnostics()
    if parse(text, file, diags) is None or diags.errors:
        raise FormatError(diags.sorted() or [], f"`{file}` does not parse")
    tree, comments = _parse_full(text)
    out = _Out(comments)
    _Layout(out).module(tree)
    result = out.finish()
    _verify(tree, comments, result, file)
    return result


def _verify(tree: Tree, comments: list[Token], result: str, file: str) -> None:
    """The layout changed spacing only: the same tokens and comments, in the same order."""
    try:
        tree2, comments2 = _parse_full(result)
    except LarkError as e:
        raise FormatError([], f"internal error: the formatted `{file}` does not parse ({e}); please report it"
                          ) from None
    if [_token_key(t) for t in _leaves(tree)] != [_token_key(t) for t in _leaves(tree2)] \
            or [str(c).rstrip() for c in comments] != [str(c) for c in comments2]:
        raise FormatError([], f"internal error: formatting `{file}` would change its tokens; please report it")


# ---- command line ---------------------------------------------------------------------------------------------


@dataclass
class FileResult:
    path: str
    changed: bool
    error: str | None = None


def format_paths(paths: list[Path], check: bool) -> tuple[list[FileResult], list[Diagnostic], dict[str, str]]:
    """Format (or with ``check`` only compare) every .tactic/.scene file of ``paths``; files are written
    atomically and only when they change."""
    from .cli import write_atomic
    from .loader import collect_files, display, read_source

    diags = Diagnostics()
    results: list[FileResult] = []
    sources: dict[str, str] = {}
    problems: list[Diagnostic] = []
    for f in collect_files(paths, diags):
        shown = display(f)
        text = read_source(f, shown, diags)
        if text is None:
            results.append(FileResult(shown, False, "cannot be read"))
            continue
        raw = f.read_bytes().decode("utf-8", errors="replace")
        sources[shown] = text
        try:
            new = format_text(text, shown)
        except FormatError as e:
            results.append(FileResult(shown, False, str(e)))
            problems.extend(e.diagnostics)
            continue
        changed = new != raw
        results.append(FileResult(shown, changed))
        if changed and not check:
            write_atomic(f, new)
    problems.extend(diags.items)
    return results, problems, sources


def cmd_fmt(args: argparse.Namespace) -> int:
    import json

    from .cli import EXIT_OK, EXIT_PROBLEMS, EXIT_USAGE, UsageError
    from .diagnostics import render_all

    if args.paths == ["-"]:  # a filter for editors: stdin -> stdout
        text = sys.stdin.read()
        try:
            new = format_text(text, "<stdin>")
        except FormatError as e:
            if e.diagnostics:
                print(render_all(e.diagnostics, {"<stdin>": normalize_newlines(text)}), file=sys.stderr)
            else:
                print(f"tactic: error: {e}", file=sys.stderr)
            return EXIT_PROBLEMS
        if args.check:
            return EXIT_PROBLEMS if new != text else EXIT_OK
        sys.stdout.write(new)
        return EXIT_OK
    paths = [Path(p) for p in args.paths]
    for p in paths:
        if not p.exists():
            raise UsageError(f"`{p}` does not exist")
    results, problems, sources = format_paths(paths, args.check)
    if not results and not problems:
        print("tactic: error: no .tactic or .scene files found in " + ", ".join(args.paths), file=sys.stderr)
        return EXIT_USAGE
    changed = [r.path for r in results if r.changed]
    failed = [r for r in results if r.error]
    if args.format == "json":
        print(json.dumps({"files": len(results), "changed" if not args.check else "would_change": changed,
                          "errors": [{"file": r.path, "error": r.error} for r in failed],
                          "diagnostics": [d.to_dict() for d in problems]}, indent=2))
    else:
        if problems:
            print(render_all(problems, sources), file=sys.stderr)
        for r in failed:
            if not any(d.span.file == r.path for d in problems):
                print(f"tactic: error: {r.path}: {r.error}", file=sys.stderr)
        for path in changed:
            print(f"would reformat {path}" if args.check else f"reformatted {path}")
        if args.verbose or (args.check and changed):
            verb = "would be reformatted" if args.check else "reformatted"
            print(f"{len(changed)} of {len(results)} file(s) {verb}", file=sys.stderr)
    if failed or problems:
        return EXIT_PROBLEMS
    return EXIT_PROBLEMS if args.check and changed else EXIT_OK


def register_commands(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    f = sub.add_parser(
        "fmt", help="format tactic files in the one canonical layout",
        description="Rewrite .tactic/.scene files (folders are searched recursively) in the canonical layout: "
        "indentation, spacing, one clause per line, comments kept where they were, blank lines between "
        "declarations. The meaning never changes (the tokens are checked). With --check nothing is written: "
        "the files that would change are listed. Exit 0 when done (or, with --check, when every file is "
        "formatted), 1 when a file would change (--check) or does not parse, 2 on usage errors.")
    f.add_argument("paths", nargs="+", help="files or folders; `-` formats stdin to stdout")
    f.add_argument("--check", action="store_true", help="write nothing; exit 1 and list the files that would change")
    f.add_argument("--format", choices=["text", "json"], default="text", help="report format")
    f.add_argument("-v", "--verbose", action="store_true", help="say how many files were looked at")
    f.set_defaults(func=cmd_fmt)


__all__ = ["format_text", "format_paths", "FormatError", "quantity_text", "register_commands"]
