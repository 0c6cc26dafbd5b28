"""`play NAME { ... }`: roles and the play's state machine."""

from __future__ import annotations

from .. import model as m
from .. import syntax as ast
from ..diagnostics import Diagnostics, Span, did_you_mean
from ..exprs import Scope, fold
from ..registry import Registry
from ..types import VType
from .common import check_params, check_tactic_args
from .machine import check_clause, clause_order, no_way_out, reachable
from .use import Symbols, library_key


def check_play(file: str, p: ast.PlayDecl, sym: Symbols, registry: Registry,
               diags: Diagnostics, source: str = "") -> m.Play | None:
    n = len(diags.errors)
    params, ptypes = check_params(p.params, registry, diags)
    role_names = frozenset(r.name for r in p.roles)
    broken = frozenset(q.name for q in p.params if q.name not in ptypes)  # reported where declared
    scope = Scope(registry, ptypes, where="in a play", roles=role_names, broken=broken)
    roles: list[m.Role] = []
    names: set[str] = set()
    pinned: dict[int, str] = {}
    for r in p.roles:
        if r.name in names:
            diags.error("E011", f"role `{r.name}` is declared twice", r.name_span)
        names.add(r.name)
        if r.robot is not None:
            if r.robot in pinned:
                diags.error("E011", f"robot {r.robot} is already given the role `{pinned[r.robot]}`", r.span)
            pinned[r.robot] = r.name
        args = check_tactic_args(file, r.tactic, r.tactic_span, r.args, scope, sym, registry, diags)
        if args is not None:
            roles.append(m.Role(name=r.name, tactic=library_key(sym.tactics, r.tactic, file, sym),  # type: ignore[arg-type]
                                args=args, robot=r.robot))
    if not p.roles:
        diags.error("E048", f"play `{p.name}` has no roles", p.name_span,
                    "add `role NAME = tactic(...) on robot N`")
    start, states = _check_play_states(file, source, p, role_names, ptypes, params, sym, registry, diags)
    if len(diags.errors) > n:
        return None
    return m.Play(name=p.name, params=params, roles=roles, start=start, states=states, file=file,
                  line=p.span.line)


def _check_play_states(file: str, source: str, p: ast.PlayDecl, role_names: frozenset[str],
                       ptypes: dict[str, VType], params: list[m.ParamSpec], sym: Symbols, registry: Registry,
                       diags: Diagnostics) -> tuple[str | None, list[m.PlayState]]:
    """A play's state machine: one start state, each state's role assignments and clauses (checked as a
    tactic's, over the play's parameters and roles), unreachable states warned about (W100)."""
    if not p.states and not p.starts:
        return None, []
    names: dict[str, Span] = {}
    for st in p.states:
        if st.name in names:
            diags.error("E011", f"state `{st.name}` is declared twice (first at line {names[st.name].line})",
                        st.name_span, "rename one of them")
        else:
            names[st.name] = st.name_span
    if not p.starts:
        diags.error("E030", f"play `{p.name}` has states but no start state", p.name_span,
                    f"add `start {p.states[0].name}`")
    for extra in p.starts[1:]:
        diags.error("E032", "a play has one start state", extra.span, "remove all but one `start` line")
    start = p.starts[0].name if p.starts else None
    if start is not None and start not in names:
        diags.error("E031", f"start state `{start}` is not a state of play `{p.name}`", p.starts[0].span,
                    did_you_mean(start, names) or "declare it with `state NAME { ... }`")
    broken = frozenset(q.name for q in p.params if q.name not in ptypes)  # reported where declared
    scope = Scope(registry, ptypes, where="in a play", roles=role_names, broken=broken)
    cscope = Scope(registry, ptypes, allow_done=False, where="in a play's clause (a play has no skill to be done)",
                   roles=role_names, broken=broken)
    defaults = {q.name: fold(q.default) for q in params if q.default is not None}
    out: list[m.PlayState] = []
    for st in p.states:
        assigns: list[m.RoleAssign] = []
        given: set[str] = set()
        for a in st.assigns:
            if a.role not in role_names:
                diags.error("E010", f"unknown role `{a.role}`", a.role_span,
                            did_you_mean(a.role, role_names) or "declare it with `role NAME = tactic(...)`")
                continue
            if a.role in given:
                diags.error("E014", f"role `{a.role}` is given a tactic twice in state `{st.name}`", a.role_span,
                            "keep one of them")
                continue
            given.add(a.role)
            args = check_tactic_args(file, a.tactic, a.tactic_span, a.args, scope, sym, registry, diags)
            if args is not None:
                assigns.append(m.RoleAssign(role=a.role, tactic=library_key(sym.tactics, a.tactic, file, sym),  # type: ignore[arg-type]
                                            args=args))
        clauses = [c for c in (check_clause(c, cscope, names, defaults, source, diags) for c in st.clauses)
                   if c is not None]
        out.append(m.PlayState(name=st.name, assigns=assigns, clauses=clauses, line=st.span.line))
    for st in p.states:
        no_way_out(st.name, st.name_span, st.clauses, st.stay, f"play `{p.name}`",
                   "add a clause like `after 5 s -> next_state`, or write `stay` in its block if the play should "
                   "stay in it for good", diags)
        clause_order(st.name, st.clauses, diags, " and the roles it gives a tactic start it over")
    if start in names:
        targets = {s.name: [b.target for c in s.clauses for b in c.branches] for s in out}
        reach = reachable(start, targets)
        for st in p.states:
            if st.name not in reach:
                diags.warning("W100", f"state `{st.name}` of play `{p.name}` can never be reached from `{start}`",
                              st.name_span, "add a clause leading to it, or remove it")
    return start, out
