"""What tactics and plays share: the states' clauses (`when`, `after`, `after N tries`, `otherwise`) and memory."""

from __future__ import annotations

import math
from dataclasses import replace

from .. import model as m
from .. import syntax as ast
from ..diagnostics import Diagnostics, Span, did_you_mean
from ..exprs import Scope, check_expr, expect_type, fold
from ..types import BOOL, NUMBER, VType, type_name
from .common import DURATION, non_negative


class Memory:
    """The memory of a tactic being checked: its slots (name, type) in the order declared."""

    def __init__(self) -> None:
        self.slots: list[m.MemorySlot] = []
        self.by_name: dict[str, tuple[VType, int]] = {}
        self.first: dict[str, Span] = {}

    def declare(self, name: str, vt: VType, span: Span | None) -> int:
        if name in self.by_name:
            return self.by_name[name][1]
        slot = len(self.slots)
        self.slots.append(m.MemorySlot(name=name, type=type_name(vt)))
        self.by_name[name] = (vt, slot)
        if span is not None:
            self.first[name] = span
        return slot


def check_clause(c: ast.ClauseNode, scope: Scope, names: dict[str, Span],
                 defaults: dict[str, float | bool | tuple[float, float] | None], source: str,
                 diags: Diagnostics, tries_slot: int | None = None, mem: Memory | None = None
                 ) -> m.Clause | None:
    ok = True
    cond: m.Expr | None
    if c.kind == "otherwise":
        cond = m.BoolConst(value=True)
    elif c.kind == "tries" and (tries_slot is None or mem is None):  # a play's state: no count of entries
        diags.error("E065", "`after N tries` counts the entries into a tactic's state; a play's state keeps no "
                    "such count", c.span, "count in the tactic the role runs (`after 3 tries -> gave_up` in "
                    "its state), or move on after a time (`after 5 s -> next`) or on a condition")
        return None
    elif c.kind == "tries":
        assert c.condition is not None and tries_slot is not None and mem is not None
        t = check_expr(c.condition, replace(scope, reads=None), diags)
        cond = None
        if t is not None and expect_type(NUMBER, t[0], c.condition.span, "the count of `after ... tries`", diags):
            n = fold(t[1], defaults)  # type: ignore[arg-type]
            if not isinstance(n, float) or isinstance(n, bool) or n < 1 or not n.is_integer():
                diags.error("E017", "`after N tries` needs a whole number N >= 1 (a constant)", c.condition.span,
                            "write `after 3 tries -> gave_up`")
            else:
                cond = m.Compare(op=">", left=m.MemRef(name=mem.slots[tries_slot].name, slot=tries_slot),
                                 right=t[1])
    elif c.kind == "after":
        assert c.condition is not None
        t = check_expr(c.condition, scope, diags)
        cond = None
        if (t is not None and expect_type(DURATION, t[0], c.condition.span, "`after`", diags)
                and non_negative(DURATION, t[1], c.condition.span, "the time of `after`", diags)):
            cond = m.Compare(op=">=", left=m.Call(func="elapsed"), right=t[1])
    else:
        assert c.condition is not None
        t = check_expr(c.condition, scope, diags)
        cond = None
        if t is not None:
            if t[0] != BOOL:
                hint = "for time in the state write `after 2 s -> next`" if t[0] == DURATION else (
                    "compare it, like `... < 0.5 m`")
                diags.error("E015", f"a `when` clause needs a condition, this is {t[0].describe()}",
                            c.condition.span, hint)
            else:
                cond = t[1]
    branches = []
    probs: list[float | None] = []
    for b in c.branches:
        if b.target not in names:
            diags.error("E010", f"unknown state `{b.target}`", b.target_span,
                        did_you_mean(b.target, names) or "declare it with `state NAME = Skill(...)`, "
                        "`success state NAME` or `failure state NAME`")
            ok = False
        if b.probability is None:
            p_expr: m.Expr | None = m.Num(value=1.0)
            probs.append(1.0)
        else:
            pscope = replace(scope, allow_done=False, outcomes=False, where="in a probability")
            pt = check_expr(b.probability, pscope, diags)
            p_expr = None
            if pt is not None:
                if pt[0] != NUMBER:
                    diags.error("E015" if pt[0].kind != "scalar" else "E016",
                                f"a probability is a plain number, this is {pt[0].describe()}",
                                b.probability.span)
                else:
                    p_expr = pt[1]
                    v = fold(pt[1], defaults)  # type: ignore[arg-type]
                    if isinstance(v, float) and not (0.0 <= v <= 1.0):
                        via = "" if fold(pt[1]) is not None else " (with the parameters' defaults)"
                        diags.error("E020", f"probability {v:g}{via} is outside [0, 1]", b.probability.span,
                                    "write a number between 0 and 1")
                        p_expr = None
                    probs.append(v if isinstance(v, float) else None)
        if p_expr is None:
            ok = False
        else:
            branches.append(m.Branch(probability=p_expr, target=b.target))
    if ok and all(p is not None for p in probs):
        total = math.fsum(p for p in probs if p is not None)
        if abs(total - 1.0) > 1e-9:
            diags.error("E021", f"the probabilities of this clause sum to {total:g}, not 1", c.span,
                        "make the branches' probabilities add up to 1" if len(probs) > 1 else
                        "a clause with one target fires with probability 1: write `when ... -> target`")
            ok = False
    if not ok or cond is None:
        return None
    return m.Clause(condition=cond, branches=branches, text=clause_text(c, source), line=c.span.line)


def clause_text(c: ast.ClauseNode, source: str) -> str:
    if c.condition is None:
        return c.kind
    text = " ".join(source[c.condition.span.start:c.condition.span.end].split())
    if c.kind == "tries":
        return f"after {text} tries"
    return f"after {text}" if c.kind == "after" else text


def unconditional(c: ast.ClauseNode) -> bool:
    if c.kind == "otherwise":
        return True
    if c.kind == "when" and isinstance(c.condition, ast.BoolLit) and c.condition.value:
        return True
    return c.kind == "after" and isinstance(c.condition, ast.Quantity) and c.condition.value <= 0


def reachable(start: str, targets: dict[str, list[str]], also: tuple[str, ...] = ()) -> set[str]:
    """The states reachable from ``start`` (and from ``also``) through ``targets`` (state -> its clauses'
    targets)."""
    reach = {start, *also}
    stack = [start]
    while stack:
        for nxt in targets.get(stack.pop(), []):
            if nxt not in reach:
                reach.add(nxt)
                stack.append(nxt)
    return reach


def clause_order(state: str, clauses: list[ast.ClauseNode], diags: Diagnostics, restarts: str) -> None:
    """W102: a clause after an unconditional one never fires; W107: an unconditional clause back to its own
    state re-enters it every frame (``restarts``: what starts over then). Tactics' and plays' states alike."""
    for i, c in enumerate(clauses[:-1]):
        if unconditional(c):
            nxt = clauses[i + 1]
            diags.warning("W102", "this clause never fires: an earlier clause always holds", nxt.span,
                          f"the clause at line {c.span.line} is unconditional; move it last")
            break
    for c in clauses:
        if unconditional(c) and len(c.branches) == 1 and c.branches[0].target == state:
            diags.warning("W107", f"this clause re-enters `{state}` every frame: `elapsed` restarts{restarts}",
                          c.span, "a state stays active until one of its clauses fires: remove this clause (write "
                          "`stay` if the state has no other clause)")
        if unconditional(c):
            break


def no_way_out(state: str, span: Span, clauses: list[ast.ClauseNode], stay: Span | None, machine: str,
               hint: str, diags: Diagnostics) -> None:
    """W101: a state with no clause and no `stay` (``machine``: "the tactic", "play `p`")."""
    if not clauses and stay is None:
        diags.warning("W101", f"state `{state}` has no way out: {machine} stays in it forever", span, hint)
