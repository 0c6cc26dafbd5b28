"""`playbook NAME { when GUARD -> PLAY(ARGS) [priority P] [hold T] ... }`: which play runs in which game state.

Each entry's play and arguments are checked as a scene's `play` line, its guard as a condition, `priority` as a
constant number and `hold` as a constant duration. Then the guards are evaluated over every game state
(tactic_dsl/game_states.py), three-valued: a game-state predicate is true or false in a state, anything else
about the world is unknown. A game state in which no entry can apply is warned about (W120, listing the states);
so is an entry that can never apply (W121): its guard holds in no game state, or in every state where it could
hold an entry ranked above it (higher priority, or the same priority written earlier) surely holds.
"""

from __future__ import annotations

import math

from .. import model as m
from .. import syntax as ast
from ..diagnostics import Diagnostics, Span, did_you_mean
from ..exprs import Scope, check_expr, expect_type, fold
from ..game_states import GAME_STATES, truth_in
from ..registry import Registry
from ..types import BOOL, NUMBER, TYPE_NAMES
from .common import DURATION, source_text
from .use import Symbols, library_key, lookup, report_unknown


def check_play_args(file: str, written: str, span: Span, args: list[ast.Arg], scope: Scope, sym: Symbols,
                    diags: Diagnostics) -> tuple[str, ast.PlayDecl, dict[str, m.Expr]] | None:
    """`PLAY(ARGS)` where a play is named (a playbook's entry): the play's library key, its declaration and the
    checked arguments (values of its parameters' types, every parameter without a default given)."""
    play = lookup(sym.plays, written, file, sym)  # type: ignore[arg-type]
    if play is None:
        report_unknown("play", sym.plays, written, span, file, sym, diags,  # type: ignore[arg-type]
                       "declare it with `play NAME { ... }`")
        return None
    assert isinstance(play, ast.PlayDecl)
    ptypes = {p.name: TYPE_NAMES[p.type_name] for p in play.params if p.type_name in TYPE_NAMES}
    out: dict[str, m.Expr] = {}
    ok = True
    for a in args:
        if a.name not in ptypes:
            diags.error("E012", f"play `{play.name}` has no parameter `{a.name}`", a.name_span,
                        did_you_mean(a.name, ptypes) or ("parameters: " + ", ".join(ptypes) if ptypes
                                                         else "it takes no parameters"))
            ok = False
            continue
        if a.name in out:
            diags.error("E014", f"argument `{a.name}` given twice", a.name_span)
            ok = False
            continue
        if a.sampled or not isinstance(a.value, ast.Expr):
            diags.error("E015", "a play's arguments are values, not distributions", a.span)
            ok = False
            continue
        t = check_expr(a.value, scope, diags)
        if t is None or not expect_type(ptypes[a.name], t[0], a.value.span, f"`{a.name}`", diags):
            ok = False
            continue
        out[a.name] = t[1]
    for p in play.params:
        if ok and p.default is None and p.name not in out:
            diags.error("E013", f"play `{play.name}` needs the argument `{p.name}`", span)
            ok = False
    if not ok:
        return None
    return library_key(sym.plays, written, file, sym), play, out  # type: ignore[arg-type]


def _number(e: ast.Expr, want: object, what: str, registry: Registry, diags: Diagnostics) -> float | None:
    t = check_expr(e, Scope(registry, where=f"in a playbook's {what}"), diags)
    if t is None or not expect_type(want, t[0], e.span, f"the {what}", diags):  # type: ignore[arg-type]
        return None
    v = fold(t[1])
    if not isinstance(v, float) or isinstance(v, bool):
        diags.error("E042", f"the {what} must be a constant", e.span, "write a number"
                    + (" with a unit, like `0.5 s`" if what == "hold time" else ", like `10`"))
        return None
    if not math.isfinite(v):
        diags.error("E017", f"the {what} is not a finite number", e.span)
        return None
    return v


def check_playbook(file: str, source: str, pb: ast.PlaybookDecl, sym: Symbols, registry: Registry,
                   diags: Diagnostics) -> m.Playbook | None:
    n = len(diags.errors)
    guard_scope = Scope(registry, where="in a playbook's condition")
    arg_scope = Scope(registry, where="in a playbook")
    entries: list[m.PlaybookEntry] = []
    spans: list[Span] = []
    for e in pb.entries:
        for kind, span in e.repeated:
            diags.error("E014", f"`{kind}` is given twice in one entry", span, "keep one")
        cond: m.Expr | None = m.BoolConst(value=True)
        text = "otherwise"
        if e.condition is not None:
            t = check_expr(e.condition, guard_scope, diags)
            cond = t[1] if t is not None and expect_type(BOOL, t[0], e.condition.span, "a playbook's condition",
                                                          diags) else None
            text = source_text(e.condition, source)
        called = check_play_args(file, e.play, e.play_span, e.args, arg_scope, sym, diags)
        priority = _number(e.priority, NUMBER, "priority", registry, diags) if e.priority is not None else 0.0
        hold = _number(e.hold, DURATION, "hold time", registry, diags) if e.hold is not None else 0.0
        if hold is not None and hold < 0:
            diags.error("E017", "the hold time must not be negative", e.hold.span if e.hold else e.span)
            hold = None
        if cond is None or called is None or priority is None or hold is None:
            continue
        entries.append(m.PlaybookEntry(condition=cond, text=text, play=called[0], args=called[2],
                                       priority=priority, hold=hold, otherwise=e.condition is None,
                                       line=e.span.line))
        spans.append(e.span)
    if not pb.entries:
        diags.error("E070", f"playbook `{pb.name}` has no entries", pb.name_span,
                    "add `when CONDITION -> PLAY()` lines, e.g. `when stopped -> stop_formation()`")
    if len(diags.errors) > n:
        return None
    _coverage(pb, entries, spans, diags)
    return m.Playbook(name=pb.name, entries=entries, file=file, line=pb.span.line)


def truth(e: m.Expr, state: str) -> bool | None:
    """The value of a guard in game state ``state`` when it follows from the state alone, else None (unknown)."""
    if isinstance(e, m.BoolConst):
        return e.value
    if isinstance(e, m.Call):
        return truth_in(e.func, state) if not e.args else None
    if isinstance(e, m.Unary) and e.op == "not":
        v = truth(e.operand, state)
        return None if v is None else not v
    if isinstance(e, m.Logic):
        values = [truth(o, state) for o in e.operands]
        if e.op == "and":
            return False if False in values else (None if None in values else True)
        return True if True in values else (None if None in values else False)
    folded = fold(e)
    return folded if isinstance(folded, bool) else None


def rank(entries: list[m.PlaybookEntry]) -> list[int]:
    """The entries' indices from the first chosen to the last: higher priority first, then as written."""
    return sorted(range(len(entries)), key=lambda i: (-entries[i].priority, i))


def _coverage(pb: ast.PlaybookDecl, entries: list[m.PlaybookEntry], spans: list[Span], diags: Diagnostics) -> None:
    table = [[truth(e.condition, s) for s in GAME_STATES] for e in entries]
    uncovered = [s for k, s in enumerate(GAME_STATES) if all(row[k] is False for row in table)]
    if uncovered and entries:
        diags.warning("W120", f"playbook `{pb.name}` has no entry for the game state"
                      f"{'s' if len(uncovered) > 1 else ''} {', '.join(uncovered)}", pb.name_span,
                      "add entries for them, or `otherwise -> PLAY()` last (our robots stand still in a game "
                      "state no entry covers)")
    order = rank(entries)
    for pos, i in enumerate(order):
        possible = [k for k in range(len(GAME_STATES)) if table[i][k] is not False]
        if not possible:
            diags.warning("W121", f"this entry of playbook `{pb.name}` can never apply: `{entries[i].text}` holds "
                          "in no game state", spans[i], "check the condition (two game states at once?)")
            continue
        above = order[:pos]
        shadows = {j for k in possible for j in above if table[j][k] is True}
        if all(any(table[j][k] is True for j in above) for k in possible):
            lines = ("lines " if len(shadows) > 1 else "line ") + ", ".join(str(entries[j].line)
                                                                              for j in sorted(shadows))
            diags.warning("W121", f"this entry of playbook `{pb.name}` can never apply: wherever "
                          f"`{entries[i].text}` holds, an entry ranked above it holds too ({lines})", spans[i],
                          "give it a higher priority, move it up, or narrow the entry above it")
