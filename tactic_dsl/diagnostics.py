"""Diagnostics: every problem the compiler finds, with where it is and how to fix it.

All errors of the language live here (one module), like lark's ``exceptions``. Passes append
``Diagnostic`` values to a ``Diagnostics`` collector instead of raising, so a run reports every problem.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import field
from typing import Literal

from .lean_dataclass import record

Severity = Literal["error", "warning"]

# Codes are stable identifiers for editors, CI filters and docs/diagnostics.md.
CODES: dict[str, str] = {
    "E001": "syntax error",
    "E002": "file cannot be read (missing, unreadable, too large, not UTF-8)",
    "E003": "import cycle",
    "E004": "`use` outside the project root",
    "E005": "not a tactic file (a directory, device, pipe or wrong extension)",
    "E010": "unknown name (skill, predicate, quantity, state, tactic, parameter)",
    "E011": "duplicate name",
    "E012": "unknown argument",
    "E013": "missing argument",
    "E014": "duplicate argument",
    "E015": "wrong type",
    "E016": "wrong unit (dimension)",
    "E017": "bad value (out of range, not a number)",
    "E020": "probability outside [0, 1]",
    "E021": "probabilities of a clause do not sum to 1",
    "E030": "no start state",
    "E031": "unknown start state",
    "E032": "more than one start state",
    "E040": "given twice in a scene",
    "E041": "unknown division",
    "E042": "a scene value is not a constant",
    "E043": "outside the field walls",
    "E044": "bodies overlap at the start",
    "E045": "a play and per-robot tactics in one scene",
    "E046": "a play that does not fit the scene's robots",
    "E047": "a scene without our robots",
    "E048": "a play without roles",
    "E049": "an expectation longer than the scene",
    "E050": "a spec file that cannot be used",
    "E051": "a robot or opponent the scene does not place",
    "E052": "a name that two used files declare",
    "E060": "memory read before it is set",
    "E061": "a tactic that runs itself",
    "E062": "`succeeded` or `failed` outside a state that runs a tactic",
    "E063": "a bad timeout",
    "E064": "memory where it cannot be read",
    "E065": "`after N tries` in a play's state",
    "E070": "a playbook without entries",
    "E071": "a referee command that cannot be given",
    "E072": "`expect placed` without a ball placement",
    "W100": "unreachable state",
    "W101": "state with no way out",
    "W102": "clause after an unconditional clause never fires",
    "W103": "terminal state has outgoing clauses",
    "W104": "`done` in the state of a skill that never finishes",
    "W106": "a parameter hides a predicate",
    "W107": "a state re-entered every frame",
    "W108": "`succeeded` or `failed` that never holds",
    "W120": "a game state no entry of a playbook covers",
    "W121": "a playbook entry that can never apply",
}


@record(frozen=True, slots=True)
class Span:
    """A region of a source file: 1-based line and column of start and end; byte offsets into the text."""

    file: str
    line: int
    column: int
    end_line: int
    end_column: int
    start: int = 0
    end: int = 0

    @staticmethod
    def whole_file(file: str) -> Span:
        return Span(file, 1, 1, 1, 1, 0, 0)


@record(frozen=True, slots=True)
class Diagnostic:
    severity: Severity
    code: str
    message: str
    span: Span
    help: str | None = None

    def to_dict(self) -> dict[str, object]:
        s = self.span
        return {
            "severity": self.severity, "code": self.code, "message": self.message, "help": self.help,
            "file": s.file, "line": s.line, "column": s.column, "end_line": s.end_line,
            "end_column": s.end_column,
        }


@record
class Diagnostics:
    """Collects the problems of one run; passes add to it and keep going."""

    items: list[Diagnostic] = field(default_factory=list)

    def error(self, code: str, message: str, span: Span, help: str | None = None) -> None:
        if code not in CODES or not code.startswith("E"):
            raise ValueError(f"{code!r} is not an error code of the language (see diagnostics.CODES)")
        self.items.append(Diagnostic("error", code, message, span, help))

    def warning(self, code: str, message: str, span: Span, help: str | None = None) -> None:
        if code not in CODES or not code.startswith("W"):
            raise ValueError(f"{code!r} is not a warning code of the language (see diagnostics.CODES)")
        self.items.append(Diagnostic("warning", code, message, span, help))

    def extend(self, other: Iterable[Diagnostic]) -> None:
        self.items.extend(other)

    @property
    def errors(self) -> list[Diagnostic]:
        return [d for d in self.items if d.severity == "error"]

    @property
    def warnings(self) -> list[Diagnostic]:
        return [d for d in self.items if d.severity == "warning"]

    def __iter__(self) -> Iterator[Diagnostic]:
        return iter(self.items)

    def __len__(self) -> int:
        return len(self.items)

    def sorted(self) -> list[Diagnostic]:
        seen: set[tuple[object, ...]] = set()
        out = []
        for d in sorted(self.items, key=lambda d: (d.span.file, d.span.line, d.span.column, d.code)):
            key = (d.span.file, d.span.line, d.span.column, d.code, d.message)
            if key not in seen:
                seen.add(key)
                out.append(d)
        return out


class CompileError(Exception):
    """Raised by the public ``compile_*`` functions when a file has errors; carries all diagnostics."""

    def __init__(self, diagnostics: Diagnostics, sources: dict[str, str] | None = None):
        self.diagnostics = diagnostics
        self.sources = sources or {}
        super().__init__(render_all(diagnostics.sorted(), self.sources, color=False))


def did_you_mean(name: str, candidates: Iterable[str]) -> str | None:
    """A "did you mean X?" hint when a near name exists."""
    import difflib  # only when a name is unknown: its import is ~5 ms of a clean `tactic check`

    close = difflib.get_close_matches(name, list(candidates), n=1, cutoff=0.6)
    return f"did you mean `{close[0]}`?" if close else None


def render(d: Diagnostic, source: str | None, color: bool = False) -> str:
    """``file:line:col: error[CODE]: message``, the source line with a caret underline, then help."""
    s = d.span
    bold, red, yellow, cyan, reset = (
        ("\x1b[1m", "\x1b[31m", "\x1b[33m", "\x1b[36m", "\x1b[0m") if color else ("", "", "", "", ""))
    sev_color = red if d.severity == "error" else yellow
    where = f"{s.file}:{s.line}:{s.column}"
    out = [f"{bold}{where}: {sev_color}{d.severity}[{d.code}]{reset}{bold}: {d.message}{reset}"]
    if source is not None:
        lines = source.split("\n")
        if 1 <= s.line <= len(lines):
            text = lines[s.line - 1]
            shown, offset = _clip(text, s.column)
            gutter = f"{s.line} | "
            out.append(f"{cyan}{gutter}{reset}{shown}")
            width = (s.end_column - s.column) if s.end_line == s.line and s.end_column > s.column else 1
            width = max(1, min(width, len(shown) - (s.column - 1 - offset) + 1))
            pad = "".join("\t" if ch == "\t" else " " for ch in shown[: max(0, s.column - 1 - offset)])
            out.append(" " * len(gutter) + pad + sev_color + "^" * width + reset)
    if d.help:
        out.append(f"  {cyan}help{reset}: {d.help}")
    return "\n".join(out)


def _clip(text: str, column: int, limit: int = 160) -> tuple[str, int]:
    """Keep very long lines readable: show a window around the column. Returns (text, chars dropped)."""
    text = text.replace("\x00", "\\0")
    if len(text) <= limit:
        return text, 0
    start = max(0, column - 1 - limit // 2)
    return text[start:start + limit], start


def render_all(diags: list[Diagnostic], sources: dict[str, str], color: bool = False) -> str:
    return "\n\n".join(render(d, sources.get(d.span.file), color) for d in diags)
