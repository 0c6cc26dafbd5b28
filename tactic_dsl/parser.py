"""Parse stage: source text -> syntax tree with spans, or syntax diagnostics in a user's words."""

from __future__ import annotations

import re
import sys
from functools import lru_cache
from pathlib import Path
from typing import Any


def _import_lark() -> None:
    """Import lark with the third-party `regex` package hidden: lark imports it when it is installed (~25 ms,
    a tenth of a `tactic check`) for its ``regex=True`` option and ``\\p{..}`` classes, which this parser does
    not use (the standard ``re`` runs it either way)."""
    if "lark" in sys.modules or "regex" in sys.modules:
        return
    sys.modules["regex"] = None  # type: ignore[assignment]  # makes `import regex` raise ImportError
    try:
        import lark  # noqa: F401
    finally:
        del sys.modules["regex"]


_import_lark()

from lark import Lark, Token, Transformer, Tree, v_args  # noqa: E402
from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, UnexpectedToken  # noqa: E402

from . import syntax as ast  # noqa: E402
from .diagnostics import Diagnostics, Span  # noqa: E402
from .units import UNITS  # noqa: E402

# Words of the structure of the language that cannot be declared as names. (Scene words such as `ball`,
# `speed`, `robot` or `duration` stay usable: they are also world functions and skill parameters.)
RESERVED = frozenset({"use", "skill", "tactic", "start", "state", "success", "failure", "when", "after",
                      "otherwise", "play", "playbook", "role", "scene", "expect", "not", "and", "or", "true", "false",
                      "done", "let", "stay"})

MAX_DEPTH = 100  # nesting limit for expressions (docs/language.md); deeper input is reported, never a crash
BALANCE_ABOVE = 16  # a sum (`+`/`-`) or product (all `*`) of more terms than this is grouped in halves
# The most words and symbols a file may have (docs/language.md, "Limits"): counted on the text before parsing,
# so that any file under the limits is checked in well under a second (benchmarks/check_limits.py).
MAX_PIECES = 40_000

_TERMINAL_WORDS = {
    "NAME": "a name",
    "QNAME": "a qualified name (like `passing.passer`)",
    "QUANTITY": "a quantity with a unit (like `2 m/s`)",
    "NUMBER": "a number",
    "INT": "a whole number",
    "STRING": 'a quoted path (like `"common.tactic"`)',
    "COMP_OP": "a comparison (`<`, `<=`, `>`, `>=`, `==`, `!=`)",
    "ADD_OP": "`+` or `-`",
    "MUL_OP": "`*` or `/`",
    "TERMINAL_KIND": "`success` or `failure`",
    "LOOP": "`loop`",
    "$END": "the end of the file",
}


class WholeWords:
    """Lark's contextual lexer matches only what the parser accepts next, so where a keyword is accepted but
    no name (after `goal x`, a scene line may start with `ball`), `ball_in` would be read as `ball` + `_in`.
    Accepting NAME everywhere reads every word whole (a keyword is still a keyword: lark turns a NAME that
    spells one into it); a name where none is accepted is then reported as that name."""

    always_accept = ("NAME",)

    def process(self, stream: Any) -> Any:
        return stream


@lru_cache(maxsize=1)
def _lark() -> Lark:
    """One LALR parser for both entry points (a file, a lone expression). Its tables are cached in the user's
    cache folder (keyed by a hash of the grammar, lark's version and Python's); no cache when that folder is
    not ours or cannot be written."""
    text = (Path(__file__).parent / "grammar.lark").read_text(encoding="utf-8")
    options: dict[str, Any] = dict(parser="lalr", lexer="contextual", propagate_positions=True,
                                   maybe_placeholders=True, start=["start", "expr_only"])
    folder = _cache_folder()
    if folder is not None:
        import hashlib

        import lark

        key = hashlib.sha256((text + repr(sorted(options.items())) + lark.__version__ + "+NAME").encode()
                             ).hexdigest()[:16]
        options["cache"] = str(folder / f"grammar-{key}.lark-cache")
    parser = Lark(text, postlex=WholeWords(), **options)
    _skip_unit_reductions(parser)
    return parser


def _skip_unit_reductions(parser: Lark) -> None:
    """Make the unit rules of the expression ladder (`?expr: or_expr`, `?or_expr: and_expr`, ... `?unary: atom`)
    hand their one child up as it is. Lark does that too, through a chain of wrappers whose position pass
    then writes the child's own positions back onto it: 68 % of the reductions of a file, about a fifth
    of its parse time, for the same tree and the same positions. Left to lark if its layout is not the one
    known here (lark 1.x)."""
    import operator

    callbacks = getattr(getattr(getattr(parser.parser, "parser", None), "parser", None), "callbacks", None)
    if not isinstance(callbacks, dict):
        return
    first = operator.itemgetter(0)
    for rule in list(callbacks):
        opts = getattr(rule, "options", None)
        if (opts is not None and opts.expand1 and not rule.alias and len(rule.expansion) == 1
                and not rule.expansion[0].is_term and not opts.empty_indices and not opts.keep_all_tokens):
            callbacks[rule] = first


def _cache_folder() -> Path | None:
    """``$XDG_CACHE_HOME/tactic-dsl`` (or ``~/.cache/tactic-dsl``), made private to this user; None when it
    cannot be used safely (another owner, writable by others) or made (a read-only home)."""
    import os
    import stat

    if os.environ.get("TACTIC_DSL_NO_CACHE"):
        return None
    try:
        base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
        folder = base / "tactic-dsl"
        folder.mkdir(mode=0o700, parents=True, exist_ok=True)
        st = folder.stat()
        getuid = getattr(os, "getuid", None)
        if getuid is not None and (st.st_uid != getuid() or st.st_mode & (stat.S_IWGRP | stat.S_IWOTH)):
            return None  # a pickle from a folder others can write is not loaded
        if not os.access(folder, os.W_OK | os.X_OK):
            return None
        return folder
    except (OSError, RuntimeError):  # RuntimeError: no home folder
        return None


def _describe_terminal(name: str) -> str:
    if name in _TERMINAL_WORDS:
        return _TERMINAL_WORDS[name]
    try:
        pattern = _lark().get_terminal(name).pattern
    except KeyError:
        return name.lower()
    if pattern.type == "str":
        return f"`{pattern.value}`"
    return name.lower()


def _expected_words(expected: set[str]) -> str:
    words = sorted({_describe_terminal(t) for t in expected if not t.startswith("__IGNORE")})
    if len(words) > 8:
        words = words[:8] + ["..."]
    return ", ".join(words) if words else "something else"


def normalize_newlines(text: str) -> str:
    """CR LF and a lone CR are line breaks, like LF: lines and columns then count as an editor shows them."""
    return text.replace("\r\n", "\n").replace("\r", "\n") if "\r" in text else text


_BLANK = re.compile(r'#[^\n]*|//[^\n]*|"[^"\n]*"')
_NOT_PAREN = re.compile(r"[^()]+")
_PREFIX_RUN = re.compile(r"(?:(?:\bnot\b|(?<![0-9.][eE])-(?!>))[ \t\n\f]*){" + str(MAX_DEPTH + 1) + ",}")


def too_deep(text: str) -> tuple[int, str] | None:
    """A cheap look at the text before parsing: (offset, what) of the first place nested deeper than
    MAX_DEPTH by parentheses or by a run of prefix operators (`not`, `-`), else None. Linear, in C loops."""
    if text.count("(") <= MAX_DEPTH and text.count("not") + text.count("-") <= MAX_DEPTH:
        return None
    blanked = _BLANK.sub(lambda m: " " * len(m.group()), text) if ("#" in text or "/" in text or '"' in text) \
        else text
    parens = _NOT_PAREN.sub("", blanked)
    if len(parens) > MAX_DEPTH:
        import itertools
        from array import array

        depths = array("b", parens.encode("ascii").translate(_PAREN_STEPS))
        running = list(itertools.accumulate(depths))
        if max(running) > MAX_DEPTH:
            nth = running.index(MAX_DEPTH + 1)
            where = next(itertools.islice(re.finditer(r"[()]", blanked), nth, None))
            return where.start(), "parentheses"
    m = _PREFIX_RUN.search(blanked)
    if m is not None:
        return m.start(), "`not` / `-` in a row"
    return None


_PAREN_STEPS = bytes.maketrans(b"()", b"\x01\xff")


def _deep_diagnostic(file: str, text: str, offset: int, what: str, diags: Diagnostics) -> None:
    line = text.count("\n", 0, offset) + 1
    col = offset - (text.rfind("\n", 0, offset) + 1) + 1
    diags.error("E001", f"expression nested too deeply (more than {MAX_DEPTH} levels of {what})",
                Span(file, line, col, line, col + 1, offset, offset + 1),
                f"keep expressions within {MAX_DEPTH} levels of nesting; name parts as tactic parameters")


_WORD_BYTES = bytes(range(ord("0"), ord("9") + 1)) + bytes(range(ord("A"), ord("Z") + 1)) + \
    bytes(range(ord("a"), ord("z") + 1)) + b"_. \t\n\f\r\v"


def pieces(text: str) -> int:
    """Words and symbols of a text, as the file limit counts them: the blank-separated words plus every
    character that is not a letter, digit, `_`, `.` or blank (operators, brackets, punctuation; a non-ASCII
    character counts once per UTF-8 byte); a comment or a quoted path is one word. Linear, in C loops."""
    if "#" in text or "/" in text or '"' in text:
        text = _BLANK.sub(" w ", text)
    data = text.encode("utf-8", "surrogatepass")
    return len(data.split()) + len(data.translate(None, _WORD_BYTES))


def too_many_pieces(file: str, text: str, diags: Diagnostics) -> bool:
    """E001 for a file over MAX_PIECES words and symbols (checked before anything is built from it)."""
    if len(text) <= MAX_PIECES:  # a piece is at least one character
        return False
    n = pieces(text)
    if n <= MAX_PIECES:
        return False
    diags.error("E001", f"the file is too large to check: {n} words and symbols, more than {MAX_PIECES}",
                Span(file, 1, 1, 1, 2, 0, 1), "split it into files that `use` each other (docs/language.md, "
                "\"Limits\")")
    return True


def parse(text: str, file: str, diags: Diagnostics) -> ast.Module | None:
    """Parse one file's text (line breaks normalised by the caller); on a syntax error, add a diagnostic and
    return None."""
    if "\x00" in text:
        line = text.count("\n", 0, text.index("\x00")) + 1
        col = text.index("\x00") - (text.rfind("\n", 0, text.index("\x00")) + 1) + 1
        diags.error("E001", "the file contains a NUL byte", Span(file, line, col, line, col + 1),
                    "tactic files are plain UTF-8 text; remove the binary content")
        return None
    if too_many_pieces(file, text, diags):
        return None
    deep = too_deep(text)
    if deep is not None:
        _deep_diagnostic(file, text, deep[0], deep[1], diags)
        return None
    try:
        tree = _lark().parse(text, start="start")
    except UnexpectedInput as e:
        diags.items.append(_syntax_diagnostic(e, text, file))
        return None
    except RecursionError:  # pragma: no cover - too_deep and the depth check below prevent this
        diags.error("E001", "the file is nested too deeply to read", Span.whole_file(file),
                    f"keep expressions within {MAX_DEPTH} levels of nesting")
        return None
    depth, where = _depth(tree)
    if depth > MAX_DEPTH:
        span = _span(file, where) if where is not None else Span.whole_file(file)
        diags.error("E001", f"expression nested too deeply ({depth} levels)", span,
                    f"keep expressions within {MAX_DEPTH} levels of nesting; name parts as tactic parameters")
        return None
    try:
        module: ast.Module = _Builder(file, diags).transform(tree)
    except RecursionError:  # pragma: no cover - the depth check above prevents this
        diags.error("E001", "the file is nested too deeply to read", Span.whole_file(file))
        return None
    module.file = file
    return module


_CHAINS = ("sum", "product")
# Nodes of the parse tree that become a level of the expression tree (a call is two levels in the JSON model:
# the call and its arguments). Declarations, argument lists and leaves add no level.
_LEVELS = {"or_expr": 1, "and_expr": 1, "not_op": 1, "comparison": 1, "neg": 1, "point": 1, "call": 2}


def _balanced(ops: list[str]) -> bool:
    """Whether a chain with these operators is grouped in halves: more than BALANCE_ABOVE terms, all `+`/`-`
    (a sum) or all `*` (a product; `/` does not regroup exactly)."""
    return len(ops) + 1 > BALANCE_ABOVE and (all(o in "+-" for o in ops) or all(o == "*" for o in ops))


def chain_levels(ops: list[str]) -> int:
    """Levels of the tree built for a chain `a op b op c ...` with these operators (see ``_Builder._chain``)."""
    n = len(ops) + 1
    if _balanced(ops):
        return (n - 1).bit_length()  # grouped in halves: ceil(log2(n))
    return n - 1


def _depth(tree: Tree) -> tuple[int, Any]:
    """Depth of the expression trees the parse tree will be built into, iteratively (a recursive walk would
    overflow on hostile input). Returns the deepest level and the node there."""
    best, where = 0, None
    stack: list[tuple[Any, int]] = [(tree, 0)]
    while stack:
        node, d = stack.pop()
        if isinstance(node, Tree):
            if node.data in _CHAINS:
                step = chain_levels([str(c) for c in node.children[1::2]])
            else:
                step = _LEVELS.get(str(node.data), 0)
            d += step
            if d > best:
                best, where = d, node
            stack.extend((c, d) for c in node.children)
    return best, where if isinstance(where, Tree | Token) else None


def _syntax_diagnostic(e: UnexpectedInput, text: str, file: str) -> Any:
    from .diagnostics import Diagnostic

    line = getattr(e, "line", 1) or 1
    col = getattr(e, "column", 1) or 1
    if isinstance(e, UnexpectedCharacters):
        pos = e.pos_in_stream if e.pos_in_stream is not None else -1
        ch = text[pos] if 0 <= pos < len(text) else "?"
        shown = ch if ch.isprintable() else repr(ch)
        msg = f"unexpected character `{shown}`"
        hint = f"expected {_expected_words(set(e.allowed))}" if e.allowed else None
        if ch == "\t":
            msg = "unexpected tab character"
        return Diagnostic("error", "E001", msg, Span(file, line, col, line, col + 1), hint)
    if isinstance(e, UnexpectedEOF):
        lines = text.split("\n")
        line = len(lines)
        col = len(lines[-1]) + 1
        return Diagnostic("error", "E001", "the file ends in the middle of a declaration",
                          Span(file, line, col, line, col + 1),
                          f"expected {_expected_words(set(e.expected))}; is a `}}` or `)` missing?")
    if isinstance(e, UnexpectedToken):
        tok = e.token
        called = _called_without_parentheses(e, text, file)
        if called is not None:
            return called
        if tok.type == "$END":
            lines = text.split("\n")
            line, col = len(lines), len(lines[-1]) + 1
            return Diagnostic("error", "E001", "the file ends in the middle of a declaration",
                              Span(file, line, col, line, col + 1),
                              f"expected {_expected_words(_accepted(e))}; is a `}}` or `)` missing?")
        value = str(tok)
        shown = value if len(value) < 40 else value[:37] + "..."
        end_col = (tok.end_column or col + len(value)) if tok.end_line == tok.line else col + 1
        accepted = _accepted(e)
        hint = f"expected {_expected_words(accepted)}"
        fix = _fix_hint(tok, text)
        if fix is not None:
            hint = fix
        elif tok.type == "NAME":
            from .builtins_table import FUNCTIONS, SKILLS
            from .diagnostics import did_you_mean

            typo = did_you_mean(value, _keywords(accepted)) if value not in FUNCTIONS and value not in SKILLS \
                else None
            if typo:
                hint = f"{typo} ({hint})"
        extra = _special_hint(tok, text, accepted) if fix is None else None
        if extra:
            hint += f"; {extra}"
        return Diagnostic("error", "E001", f"unexpected {_token_words(tok)} `{shown}`",
                          Span(file, line, col, tok.end_line or line, end_col), hint)
    return Diagnostic("error", "E001", "syntax error", Span(file, line, col, line, col + 1))


def _token_words(tok: Token) -> str:
    if tok.type in ("NAME",):
        return "name"
    if tok.type in ("NUMBER", "INT"):
        return "number"
    if tok.type == "QUANTITY":
        return "quantity"
    return "symbol" if not str(tok).isalnum() else "word"


_QUANTITY_PARTS = re.compile(r"^([0-9.eE+-]+)[ \t]*(.+)$", re.ASCII)
_NUM_THEN_WORD = re.compile(r"^[A-Za-z_/^]+$")


def _accepted(e: UnexpectedToken) -> set[str]:
    """What the parser would really accept here. LALR's ``expected`` is the lookahead set of a merged
    state (it lists scene keywords inside a tactic); ``accepts`` follows the reductions first."""
    return set(getattr(e, "accepts", None) or e.expected)


_WORD_AT_END = re.compile(r"([A-Za-z_][A-Za-z0-9_]*(?:\.[A-Za-z_][A-Za-z0-9_]*)?)$")


def _word_before(text: str, pos: int) -> tuple[str, int] | None:
    """The word (name or keyword) that ends the text before ``pos``, blanks and comments skipped, with its
    offset; None when a symbol comes first."""
    before = text[:pos]
    while True:
        stripped = before.rstrip()
        line_start = stripped.rfind("\n") + 1
        line = stripped[line_start:]
        cut = min((i for i in (line.find("#"), line.find("//")) if i >= 0), default=-1)
        if cut < 0 or '"' in line[:cut]:
            break
        before = stripped[:line_start + cut]
    m = _WORD_AT_END.search(stripped)
    return (m.group(1), m.start(1)) if m else None


def _offset_span(file: str, text: str, start: int, end: int) -> Span:
    line = text.count("\n", 0, start) + 1
    col = start - (text.rfind("\n", 0, start) + 1) + 1
    return Span(file, line, col, line, col + (end - start), start, end)


def _called_without_parentheses(e: UnexpectedToken, text: str, file: str) -> Any:
    """`runs goalkeeper` (or `= GetBall {`): where only `(` can follow a tactic's or skill's name, the problem
    is the name, not the next line's first word: reported at the name, with its call written out."""
    from .diagnostics import Diagnostic

    if _accepted(e) != {"LPAR"}:
        return None
    prev = _word_before(text, e.token.start_pos if e.token.type != "$END" else len(text))
    if prev is None or prev[0] in RESERVED:
        return None
    word, start = prev
    return Diagnostic("error", "E001", f"missing `()` after `{word}`", _offset_span(file, text, start,
                                                                                   start + len(word)),
                      f"write `{word}()`: a tactic or skill is run with its arguments in parentheses, even when it "
                      "takes none")


_TEMPORAL = ("never", "always", "eventually")


def _keywords(accepted: set[str]) -> list[str]:
    """The keywords (fixed words) among the accepted terminals."""
    out = []
    for name in accepted:
        if name == "TERMINAL_KIND":
            out += ["success", "failure"]
            continue
        try:
            pattern = _lark().get_terminal(name).pattern
        except KeyError:
            continue
        if pattern.type == "str" and str(pattern.value).isidentifier():
            out.append(str(pattern.value))
    return sorted(out)


def _fix_hint(tok: Token, text: str) -> str | None:
    """The fix, when the words before the unexpected token say what was meant (it replaces the list of what
    was expected): `robot 1` -> `robot(1)`; `goal never COND` -> `expect never COND`."""
    prev = _word_before(text, tok.start_pos or 0)
    if prev is None:
        return None
    if prev[0] in ("robot", "opponent") and tok.type in ("NUMBER", "INT") and str(tok).isdigit():
        return f"write `{prev[0]}({tok})`: a robot is named by its shirt number in parentheses"
    if prev[0] in _TEMPORAL and tok.type == "NAME":
        line = text[text.rfind("\n", 0, prev[1]) + 1:prev[1]].split()
        if line[:1] == ["goal"]:
            return (f"a `goal` is a condition, and `{prev[0]}` is a word of `expect`: write `expect {prev[0]} "
                    f"{tok}(...)`, or `goal not {tok}(...)` for a goal that holds when it does not")
    return None


def _special_hint(tok: Token, text: str, accepted: set[str]) -> str | None:
    if str(tok) == "=" and "COMP_OP" in accepted:
        return "to compare two values write `==`"
    before = text[: tok.start_pos or 0].rstrip(" \t")
    if tok.type == "NAME" and _NUM_THEN_WORD.match(str(tok)) and before[-1:].isdigit():
        return f"if `{tok}` is meant as a unit, the known units are: {', '.join(UNITS)}"
    return None


def _span(file: str, node: Any) -> Span:
    m = node.meta if isinstance(node, Tree) else node
    if isinstance(node, Tree) and getattr(m, "empty", False):
        return Span.whole_file(file)
    return Span(file, m.line, m.column, m.end_line, m.end_column, m.start_pos, m.end_pos)


@v_args(meta=True)
class _Builder(Transformer):
    """lark tree -> our syntax dataclasses, keeping spans."""

    def __init__(self, file: str, diags: Diagnostics | None = None):
        super().__init__()
        self.file = file
        self.diags = diags if diags is not None else Diagnostics()

    def transform(self, tree: Tree) -> Any:
        """What lark's ``Transformer.transform`` does here, bottom-up, with the methods looked up once per rule
        name: every method takes (meta, children) (``v_args(meta=True)``), a rule without one stays a Tree, and
        tokens are kept (no method is named after a terminal). lark's walk took a third more time."""
        methods = _BUILDER_METHODS

        def walk(t: Tree) -> Any:
            children = [walk(c) if isinstance(c, Tree) else c for c in t.children]
            f = methods.get(t.data)
            if f is None:
                f = methods[t.data] = _unbound(t.data)
            return f(self, t.meta, children)

        return walk(tree)

    def _decl(self, tok: Token, what: str) -> Token:
        """A declared name: the contextual lexer lets a keyword through where only a name fits
        (``state when = ...``); that reads too confusingly to allow."""
        if str(tok) in RESERVED:
            self.diags.error("E001", f"`{tok}` is a keyword of the language; it cannot name a {what}",
                             self._t(tok), "choose another name")
        return tok

    def _int(self, tok: Token) -> int:
        """A whole number from the text; absurdly long ones are reported (E017), not converted."""
        text = str(tok)
        if len(text) > 18:
            self.diags.error("E017", "number too large", self._t(tok), "write a whole number below 10^18")
            return 0
        return int(text)

    def _s(self, meta: Any) -> Span:
        if getattr(meta, "empty", False):
            return Span.whole_file(self.file)
        return Span(self.file, meta.line, meta.column, meta.end_line, meta.end_column, meta.start_pos,
                    meta.end_pos)

    def _t(self, tok: Token) -> Span:
        return Span(self.file, tok.line or 1, tok.column or 1, tok.end_line or 1, tok.end_column or 1,
                    tok.start_pos or 0, tok.end_pos or 0)

    # ---- top level
    def expr_only(self, meta: Any, c: list[Any]) -> ast.Expr:
        return c[0]  # type: ignore[no-any-return]

    def start(self, meta: Any, items: list[Any]) -> ast.Module:
        m = ast.Module(self.file)
        tables: dict[type, list[Any]] = {ast.Use: m.uses, ast.SkillDef: m.skills, ast.TacticDecl: m.tactics,
                                         ast.PlayDecl: m.plays, ast.SceneDecl: m.scenes,
                                         ast.PlaybookDecl: m.playbooks}
        for it in items:
            tables[type(it)].append(it)
        return m

    def use(self, meta: Any, c: list[Any]) -> ast.Use:
        return ast.Use(str(c[0])[1:-1], self._s(meta))

    def skill_def(self, meta: Any, c: list[Any]) -> ast.SkillDef:
        return ast.SkillDef(str(self._decl(c[0], "skill")), self._t(c[0]), str(c[1]), self._t(c[1]), c[2] or [],
                            self._s(meta))

    # ---- tactics
    def tactic(self, meta: Any, c: list[Any]) -> ast.TacticDecl:
        t = ast.TacticDecl(str(self._decl(c[0], "tactic")), self._t(c[0]), c[1] or [], [], [], [], self._s(meta))
        for it in c[2:]:
            if isinstance(it, ast.StartDecl):
                t.starts.append(it)
            elif isinstance(it, ast.StateDecl):
                t.states.append(it)
            elif isinstance(it, ast.LetDecl):
                t.lets.append(it)
            elif isinstance(it, ast.ConditionDecl):
                t.conditions.append(it)
            elif isinstance(it, ast.TimeoutDecl):
                t.timeouts.append(it)
            else:
                t.terminals.append(it)
        return t

    def let_value(self, meta: Any, c: list[Any]) -> ast.LetDecl:
        return ast.LetDecl(str(self._decl(c[0], "memory value")), self._t(c[0]), c[1], False, self._s(meta))

    def let_sample(self, meta: Any, c: list[Any]) -> ast.LetDecl:
        return ast.LetDecl(str(self._decl(c[0], "memory value")), self._t(c[0]), c[1], True, self._s(meta))

    def condition_decl(self, meta: Any, c: list[Any]) -> ast.ConditionDecl:
        return ast.ConditionDecl(str(self._decl(c[0], "condition")), self._t(c[0]), c[1], self._s(meta))

    def timeout_decl(self, meta: Any, c: list[Any]) -> ast.TimeoutDecl:
        return ast.TimeoutDecl(c[0], str(c[1]), self._t(c[1]), self._s(meta))

    def stay(self, meta: Any, c: list[Any]) -> tuple[str, Span]:
        return ("stay", self._s(meta))

    def params(self, meta: Any, c: list[Any]) -> list[ast.ParamDecl]:
        return [p for p in c if p is not None]

    def param(self, meta: Any, c: list[Any]) -> ast.ParamDecl:
        return ast.ParamDecl(str(self._decl(c[0], "parameter")), self._t(c[0]), str(c[1]), self._t(c[1]), c[2],
                             self._s(meta))

    def start_decl(self, meta: Any, c: list[Any]) -> ast.StartDecl:
        return ast.StartDecl(str(c[0]), self._t(c[0]))

    def state(self, meta: Any, c: list[Any]) -> ast.StateDecl:
        items = c[3] or []
        st = ast.StateDecl(str(self._decl(c[0], "state")), self._t(c[0]), str(c[1]), self._t(c[1]), c[2] or [],
                           [i for i in items if isinstance(i, ast.ClauseNode)], self._s(meta),
                           [i for i in items if isinstance(i, ast.LetDecl)])
        stays = [i[1] for i in items if isinstance(i, tuple)]
        if stays:
            st.stay = stays[0]
        return st

    def clauses(self, meta: Any, c: list[Any]) -> list[Any]:
        return list(c)

    def terminal(self, meta: Any, c: list[Any]) -> ast.TerminalDecl:
        items = c[2] or []
        extra = [i.span if isinstance(i, ast.LetDecl) else i[1] for i in items if not isinstance(i, ast.ClauseNode)]
        return ast.TerminalDecl(str(c[0]), str(self._decl(c[1], "state")), self._t(c[1]), self._s(meta),
                                [i for i in items if isinstance(i, ast.ClauseNode)], extra)

    def args(self, meta: Any, c: list[Any]) -> list[ast.Arg]:
        return [a for a in c if a is not None]

    def const_arg(self, meta: Any, c: list[Any]) -> ast.Arg:
        return ast.Arg(str(c[0]), self._t(c[0]), c[1], False, self._s(meta))

    def sampled_arg(self, meta: Any, c: list[Any]) -> ast.Arg:
        return ast.Arg(str(c[0]), self._t(c[0]), c[1], True, self._s(meta))

    def dist(self, meta: Any, c: list[Any]) -> ast.Dist:
        return ast.Dist(str(c[0]), self._t(c[0]), [a for a in c[1:] if a is not None], self._s(meta))

    def when_clause(self, meta: Any, c: list[Any]) -> ast.ClauseNode:
        return ast.ClauseNode("when", c[0], c[1], self._s(meta))

    def after_clause(self, meta: Any, c: list[Any]) -> ast.ClauseNode:
        return ast.ClauseNode("after", c[0], c[1], self._s(meta))

    def tries_clause(self, meta: Any, c: list[Any]) -> ast.ClauseNode:
        return ast.ClauseNode("tries", c[0], c[1], self._s(meta))

    def otherwise_clause(self, meta: Any, c: list[Any]) -> ast.ClauseNode:
        return ast.ClauseNode("otherwise", None, c[0], self._s(meta))

    def single_target(self, meta: Any, c: list[Any]) -> list[ast.BranchNode]:
        return [ast.BranchNode(None, str(c[0]), self._t(c[0]), self._t(c[0]))]

    def branches(self, meta: Any, c: list[Any]) -> list[ast.BranchNode]:
        return list(c)

    def branch(self, meta: Any, c: list[Any]) -> ast.BranchNode:
        return ast.BranchNode(c[0], str(c[1]), self._t(c[1]), self._s(meta))

    # ---- plays
    def play(self, meta: Any, c: list[Any]) -> ast.PlayDecl:
        items = list(c[2:])
        return ast.PlayDecl(str(self._decl(c[0], "play")), self._t(c[0]), c[1] or [],
                            [i for i in items if isinstance(i, ast.RoleDecl)], self._s(meta),
                            [i for i in items if isinstance(i, ast.StartDecl)],
                            [i for i in items if isinstance(i, ast.PlayStateDecl)])

    def play_state(self, meta: Any, c: list[Any]) -> ast.PlayStateDecl:
        stays = [i[1] for i in c[1:] if isinstance(i, tuple)]
        return ast.PlayStateDecl(str(self._decl(c[0], "state")), self._t(c[0]),
                                 [i for i in c[1:] if isinstance(i, ast.RoleAssign)],
                                 [i for i in c[1:] if isinstance(i, ast.ClauseNode)], self._s(meta),
                                 stays[0] if stays else None)

    def role_assign(self, meta: Any, c: list[Any]) -> ast.RoleAssign:
        return ast.RoleAssign(str(c[0]), self._t(c[0]), str(c[1]), self._t(c[1]), c[2] or [], self._s(meta))

    def role(self, meta: Any, c: list[Any]) -> ast.RoleDecl:
        return ast.RoleDecl(str(self._decl(c[0], "role")), self._t(c[0]), str(c[1]), self._t(c[1]), c[2] or [], c[3],
                            self._s(meta))

    def robot_pin(self, meta: Any, c: list[Any]) -> int:
        return self._int(c[0])

    # ---- playbooks
    def playbook(self, meta: Any, c: list[Any]) -> ast.PlaybookDecl:
        return ast.PlaybookDecl(str(self._decl(c[0], "playbook")), self._t(c[0]),
                                [e for e in c[1:] if isinstance(e, ast.PlaybookEntryDecl)], self._s(meta))

    def _entry(self, meta: Any, cond: ast.Expr | None, c: list[Any]) -> ast.PlaybookEntryDecl:
        e = ast.PlaybookEntryDecl(cond, str(c[0]), self._t(c[0]), c[1] or [], None, None, self._s(meta))
        for kind, value, span in c[2:]:
            if getattr(e, kind) is not None:
                e.repeated.append((kind, span))
            setattr(e, kind, value)
        return e

    def when_entry(self, meta: Any, c: list[Any]) -> ast.PlaybookEntryDecl:
        return self._entry(meta, c[0], c[1:])

    def otherwise_entry(self, meta: Any, c: list[Any]) -> ast.PlaybookEntryDecl:
        return self._entry(meta, None, c)

    def entry_priority(self, meta: Any, c: list[Any]) -> tuple[str, Any, Span]:
        return ("priority", c[0], self._s(meta))

    def entry_hold(self, meta: Any, c: list[Any]) -> tuple[str, Any, Span]:
        return ("hold", c[0], self._s(meta))

    # ---- scenes
    def scene(self, meta: Any, c: list[Any]) -> ast.SceneDecl:
        sc = ast.SceneDecl(str(self._decl(c[0], "scene")), self._t(c[0]), span=self._s(meta))
        for kind, value, span in c[1:]:
            if kind == "robot":
                sc.robots.append(value)
            elif kind == "expect":
                sc.expects.append(value)
            elif kind == "referee":
                sc.referee.append(value)
            elif kind == "spec":
                sc.spec.extend(value)
            else:
                if getattr(sc, kind) is not None:
                    sc.repeated.append((kind, span))
                setattr(sc, kind, value)
        return sc

    def division(self, meta: Any, c: list[Any]) -> tuple[str, Any, Span]:
        return ("division", (str(c[0]), self._t(c[0])), self._s(meta))

    def ball_place(self, meta: Any, c: list[Any]) -> tuple[str, Any, Span]:
        return ("ball", (c[0], c[1], self._s(meta)), self._s(meta))

    def our_robot(self, meta: Any, c: list[Any]) -> tuple[str, Any, Span]:
        place = ast.RobotPlace(False, self._int(c[0]), c[1], c[2], c[3], c[4], self._s(meta))
        return ("robot", place, self._s(meta))

    def opponent(self, meta: Any, c: list[Any]) -> tuple[str, Any, Span]:
        behaviour = c[4] if len(c) > 4 else None  # `[_behaviour]` is inlined: no placeholder when absent
        place = ast.RobotPlace(True, self._int(c[0]), c[1], c[2], c[3], behaviour, self._s(meta))
        return ("robot", place, self._s(meta))

    def facing(self, meta: Any, c: list[Any]) -> ast.Expr:
        return c[0]

    def moving(self, meta: Any, c: list[Any]) -> ast.Expr:
        return c[0]

    def runs(self, meta: Any, c: list[Any]) -> ast.RunsNode:
        return ast.RunsNode(str(c[0]), self._t(c[0]), c[1] or [], self._s(meta))

    def path(self, meta: Any, c: list[Any]) -> ast.PathNode:
        loop = c[-1] is not None
        speed = c[-2]
        return ast.PathNode(list(c[:-2]), speed, loop, self._s(meta))

    def drives(self, meta: Any, c: list[Any]) -> ast.DrivesNode:
        return ast.DrivesNode(c[0], self._s(meta))

    def scene_play(self, meta: Any, c: list[Any]) -> tuple[str, Any, Span]:
        return ("play", ast.RunsNode(str(c[0]), self._t(c[0]), c[1] or [], self._s(meta)), self._s(meta))

    def scene_playbook(self, meta: Any, c: list[Any]) -> tuple[str, Any, Span]:
        return ("playbook", (str(c[0]), self._t(c[0])), self._s(meta))

    def referee(self, meta: Any, c: list[Any]) -> tuple[str, Any, Span]:
        node = ast.RefereeNode(str(c[0]), self._t(c[0]), str(c[1]) if c[1] is not None else None,
                               self._t(c[1]) if c[1] is not None else None, c[2], c[3], self._s(meta))
        return ("referee", node, self._s(meta))

    def team(self, meta: Any, c: list[Any]) -> Token:
        return c[0]  # type: ignore[no-any-return]

    def referee_target(self, meta: Any, c: list[Any]) -> ast.PointLit:
        return ast.PointLit(self._s(meta), c[0], c[1])

    def seed(self, meta: Any, c: list[Any]) -> tuple[str, Any, Span]:
        return ("seed", (self._int(c[0]), self._s(meta)), self._s(meta))

    def scene_goalkeeper(self, meta: Any, c: list[Any]) -> tuple[str, Any, Span]:
        return ("goalkeeper", (self._int(c[0]), self._s(meta)), self._s(meta))

    def duration(self, meta: Any, c: list[Any]) -> tuple[str, Any, Span]:
        return ("duration", c[0], self._s(meta))

    def goal(self, meta: Any, c: list[Any]) -> tuple[str, Any, Span]:
        return ("goal", c[0], self._s(meta))

    def spec(self, meta: Any, c: list[Any]) -> tuple[str, Any, Span]:
        return ("spec", c[0] or [], self._s(meta))

    def spec_file(self, meta: Any, c: list[Any]) -> tuple[str, Any, Span]:
        return ("spec_file", (str(c[0])[1:-1], self._t(c[0])), self._s(meta))

    def expect(self, meta: Any, c: list[Any]) -> tuple[str, Any, Span]:
        node: ast.ExpectNode = c[0]
        node.span = self._s(meta)
        if c[1] is not None:
            node.comparison, node.probability, node.seeds, node.probability_span, node.seeds_span = c[1]
        return ("expect", node, node.span)

    def temporal(self, meta: Any, c: list[Any]) -> ast.ExpectNode:  # pragma: no cover - aliased below
        raise AssertionError

    def eventually(self, meta: Any, c: list[Any]) -> ast.ExpectNode:
        return ast.ExpectNode("eventually", c[0], c[1], None, None, None, None, self._s(meta))

    def always(self, meta: Any, c: list[Any]) -> ast.ExpectNode:
        return ast.ExpectNode("always", c[0], None, None, None, None, None, self._s(meta))

    def never(self, meta: Any, c: list[Any]) -> ast.ExpectNode:
        return ast.ExpectNode("never", c[0], None, None, None, None, None, self._s(meta))

    def at_time(self, meta: Any, c: list[Any]) -> ast.ExpectNode:
        return ast.ExpectNode("at", c[0], c[1], None, None, None, None, self._s(meta))

    def plan_reaches(self, meta: Any, c: list[Any]) -> ast.ExpectNode:
        its = self._int(c[1]) if c[1] is not None else None
        return ast.ExpectNode("plan", c[0], None, its, None, None, None, self._s(meta))

    def no_violations(self, meta: Any, c: list[Any]) -> ast.ExpectNode:
        return ast.ExpectNode("rules", ast.BoolLit(self._s(meta), True), None, None, None, None, None, self._s(meta))

    def placed(self, meta: Any, c: list[Any]) -> ast.ExpectNode:
        return ast.ExpectNode("placed", ast.BoolLit(self._s(meta), True), c[1], None, None, None, None,
                              self._s(meta), tolerance=c[0])

    def probability(self, meta: Any, c: list[Any]) -> tuple[str, float, int, Span, Span]:
        return (str(c[0]), float(c[1]), self._int(c[2]), self._t(c[1]), self._t(c[2]))

    # ---- expressions
    def or_expr(self, meta: Any, c: list[Any]) -> ast.Logic:
        return ast.Logic(self._s(meta), "or", list(c))

    def and_expr(self, meta: Any, c: list[Any]) -> ast.Logic:
        return ast.Logic(self._s(meta), "and", list(c))

    def not_op(self, meta: Any, c: list[Any]) -> ast.Unary:
        return ast.Unary(self._s(meta), "not", c[0])

    def comparison(self, meta: Any, c: list[Any]) -> ast.Expr:
        if c[1] is None:
            return c[0]  # type: ignore[no-any-return]
        return ast.Compare(self._s(meta), str(c[1]), c[0], c[2])

    def _chain(self, meta: Any, c: list[Any]) -> ast.Expr:
        """`a - b + c` left to right; a long chain (more than BALANCE_ABOVE terms) of `+` and `-`, or of `*`
        only, is grouped in halves so that its tree stays shallow (`a - b + c - d` = `(a - b) - (c - d)`...)."""
        ops = [str(o) for o in c[1::2]]
        if _balanced(ops):
            if ops[0] == "*":
                return self._halves(c[0::2], "*")
            return self._signed_halves(c[0::2], [True] + [o == "+" for o in ops])
        left = c[0]
        for i in range(1, len(c), 2):
            left = self._binary(str(c[i]), left, c[i + 1])
        return left  # type: ignore[no-any-return]

    def _binary(self, op: str, left: ast.Expr, right: ast.Expr) -> ast.Binary:
        span = Span(self.file, left.span.line, left.span.column, right.span.end_line, right.span.end_column,
                    left.span.start, right.span.end)
        return ast.Binary(span, op, left, right)

    def _halves(self, terms: list[ast.Expr], op: str) -> ast.Expr:
        if len(terms) == 1:
            return terms[0]
        mid = 1 << ((len(terms) - 1).bit_length() - 1)  # a power of two: depth ceil(log2(n)) exactly
        return self._binary(op, self._halves(terms[:mid], op), self._halves(terms[mid:], op))

    def _signed_halves(self, terms: list[ast.Expr], plus: list[bool]) -> ast.Expr:
        """The sum of +-terms (``plus[0]`` is True), as a tree of depth ceil(log2(n)): left half, then the right
        half added or (its signs flipped) subtracted, so each term keeps its sign exactly."""
        if len(terms) == 1:
            return terms[0]
        mid = 1 << ((len(terms) - 1).bit_length() - 1)
        left = self._signed_halves(terms[:mid], plus[:mid])
        right_plus = plus[mid:]
        if right_plus[0]:
            return self._binary("+", left, self._signed_halves(terms[mid:], right_plus))
        return self._binary("-", left, self._signed_halves(terms[mid:], [not q for q in right_plus]))

    sum = _chain
    product = _chain

    def neg(self, meta: Any, c: list[Any]) -> ast.Unary:
        return ast.Unary(self._s(meta), "-", c[0])

    def quantity(self, meta: Any, c: list[Any]) -> ast.Quantity:
        text = str(c[0])
        m = _QUANTITY_PARTS.match(text)
        if m is None or m.group(2) not in UNITS:  # pragma: no cover - the grammar's QUANTITY guarantees both
            self.diags.error("E001", f"cannot read the quantity `{text}`", self._t(c[0]))
            return ast.Quantity(self._t(c[0]), 0.0, UNITS["m"][1], text)
        factor, dim = UNITS[m.group(2)]
        return ast.Quantity(self._t(c[0]), float(m.group(1)) * factor, dim, text)

    def number(self, meta: Any, c: list[Any]) -> ast.Number:
        return ast.Number(self._t(c[0]), float(str(c[0])))

    def true(self, meta: Any, c: list[Any]) -> ast.BoolLit:
        return ast.BoolLit(self._s(meta), True)

    def false(self, meta: Any, c: list[Any]) -> ast.BoolLit:
        return ast.BoolLit(self._s(meta), False)

    def done(self, meta: Any, c: list[Any]) -> ast.DoneLit:
        return ast.DoneLit(self._s(meta))

    def name(self, meta: Any, c: list[Any]) -> ast.Name:
        return ast.Name(self._t(c[0]), str(c[0]))

    def call(self, meta: Any, c: list[Any]) -> ast.Call:
        return ast.Call(self._s(meta), str(c[0]), self._t(c[0]), c[1] or [])

    def call_args(self, meta: Any, c: list[Any]) -> list[ast.CallArg]:
        return [a for a in c if a is not None]

    def call_arg(self, meta: Any, c: list[Any]) -> ast.CallArg:
        return ast.CallArg(None, c[0], self._s(meta))

    def kw_arg(self, meta: Any, c: list[Any]) -> ast.CallArg:
        return ast.CallArg(str(c[0]), c[1], self._s(meta))

    def point(self, meta: Any, c: list[Any]) -> ast.PointLit:
        return ast.PointLit(self._s(meta), c[0], c[1])


_BUILDER_METHODS: dict[str, Any] = {}  # rule name -> the _Builder function building it, (self, meta, children)


def _unbound(rule: str) -> Any:
    """The function of ``_Builder`` for a rule (its v_args wrapper unwrapped), or one keeping the Tree."""
    f = getattr(_Builder, rule, None)
    if f is None or rule.startswith("_"):
        return lambda self, meta, children: Tree(rule, children, meta)
    return getattr(f, "base_func", f)


def parse_expression(text: str, file: str, diags: Diagnostics) -> ast.Expr | None:
    """Parse a lone expression (a `--goal` on the command line, a registry default)."""
    text = normalize_newlines(text)
    if too_many_pieces(file, text, diags):
        return None
    deep = too_deep(text)
    if deep is not None:
        _deep_diagnostic(file, text, deep[0], deep[1], diags)
        return None
    try:
        tree = _lark().parse(text, start="expr_only")
    except UnexpectedInput as e:
        diags.items.append(_syntax_diagnostic(e, text, file))
        return None
    except RecursionError:  # pragma: no cover - see parse()
        diags.error("E001", "the expression is nested too deeply", Span.whole_file(file))
        return None
    depth, _ = _depth(tree)
    if depth > MAX_DEPTH:
        diags.error("E001", f"expression nested too deeply ({depth} levels)", Span.whole_file(file))
        return None
    expr: ast.Expr = _Builder(file, diags).transform(tree)
    return expr
