"""`tactic NAME { ... }`: states, memory (`let`), named conditions, the timeout, and the automaton's shape."""

from __future__ import annotations

from dataclasses import field, replace

from .. import model as m
from .. import syntax as ast
from ..diagnostics import Diagnostics, Span, did_you_mean
from ..exprs import NamedCondition, Scope, check_expr, expect_type, fold
from ..lean_dataclass import record
from ..registry import Registry
from ..types import BOOL, NUMBER, POINT, REGION, VType
from .common import (
    DURATION,
    ast_children,
    check_params,
    check_sample,
    check_skill_args,
    check_tactic_args,
    complete_call,
    done_nodes,
    name_nodes,
    non_negative,
    source_text,
)
from .machine import Memory, check_clause, clause_order, no_way_out, reachable
from .skill import SkillAlias
from .use import Symbols, library_key, lookup, not_visible_hint


def _let_type(let: ast.LetDecl, scope: Scope) -> VType | None:
    """The type a `let` gives its name (checked quietly: the real check reports)."""
    quiet = Diagnostics()
    sc = replace(scope, reads=None)
    if not let.sampled:
        assert isinstance(let.value, ast.Expr)
        t = check_expr(let.value, sc, quiet)
        if t is None and let.name not in sc.memory and name_nodes(let.value, let.name):
            return _self_type(let.name, let.value, sc)
        return t[0] if t is not None else None
    assert isinstance(let.value, ast.Dist)
    d = let.value
    if not d.args:
        return None
    t = check_expr(d.args[0], sc, quiet)
    if t is None:
        return None
    if d.name == "uniform" and len(d.args) == 1:
        return POINT if t[0] == REGION else None
    if d.name in ("uniform", "normal"):
        return POINT if t[0].kind in ("point", "robot", "region") else t[0]
    return t[0]


def _self_type(name: str, value: ast.Expr, scope: Scope) -> VType | None:
    """The type of `let NAME = ...NAME...` that reads its own name (`let shots = shots + 1`): the type that
    the value keeps when NAME has it (tried: a number, a truth value, a point, the type of each part of the
    value), so that the read is reported as what it is, a read before the first value (E060), not as an
    unknown name."""
    quiet = Diagnostics()
    tried: list[VType] = [NUMBER, BOOL, POINT]
    stack = [value]
    while stack:
        node = stack.pop()
        got = check_expr(node, scope, quiet)
        if got is not None and got[0] not in tried:
            tried.append(got[0])
        stack.extend(ast_children(node))
    for vt in tried:
        got = check_expr(value, replace(scope, memory={**scope.memory, name: (vt, -1)}), quiet)
        if got is not None and got[0] == vt:
            return vt
    return None


def _untyped_lets(lets: list[ast.LetDecl], scope: Scope, params: set[str]) -> set[str]:
    """The memory names no `let` can give a type to, even reading the ones declared further down (their
    `let`s report why): uses of them are not reported again."""
    known = dict(scope.memory)
    changed = True
    while changed:
        changed = False
        for let in lets:
            if let.name in known or let.name in params:
                continue
            vt = _let_type(let, replace(scope, memory=known))
            if vt is not None:
                known[let.name] = (vt, -1)
                changed = True
    return {let.name for let in lets if let.name not in known and let.name not in params}


def _check_let(let: ast.LetDecl, scope: Scope, mem: Memory, diags: Diagnostics) -> m.Let | None:
    """A `let`: its value checked against the type of its name (declared by the name's first `let`)."""
    if let.name not in mem.by_name:  # its type needed a memory value declared further down
        vt0 = _let_type(let, scope)
        if vt0 is None:  # the value has errors of its own: report them
            if isinstance(let.value, ast.Expr):
                check_expr(let.value, scope, diags)
            elif not let.value.args:  # `uniform()`, `choice()`: the distribution says what it needs
                check_sample(let.value, NUMBER, scope, f"memory value `{let.name}`", diags, magnitudes=False)
            else:
                for a in let.value.args:
                    check_expr(a, scope, diags)
            return None
        mem.declare(let.name, vt0, let.name_span)
    vt, slot = mem.by_name[let.name]
    what = f"memory value `{let.name}`"
    value: m.Value | m.Sample | None = None
    if let.sampled:
        assert isinstance(let.value, ast.Dist)
        value = check_sample(let.value, vt, scope, what, diags, magnitudes=False)
    else:
        assert isinstance(let.value, ast.Expr)
        t = check_expr(let.value, scope, diags)
        if t is not None:
            if not vt.accepts(t[0]) or (vt.kind == "point" and t[0].kind != "point"):
                first = mem.first.get(let.name)
                where = f" (from its first `let`, line {first.line})" if first is not None else ""
                diags.error("E015", f"{what} is {vt.describe()}{where}, this is {t[0].describe()}",
                            let.value.span, "a memory value keeps the type of its first `let`")
            else:
                value = m.Value(expr=t[1])
    if value is None:
        return None
    return m.Let(slot=slot, name=let.name, value=value, line=let.span.line)


def _subtactic_children(decl: ast.TacticDecl, file: str, sym: Symbols, aliases: dict[str, SkillAlias],
                        registry: Registry) -> list[tuple[ast.StateDecl, str]]:
    """(state, tactic) of each state of ``decl`` that runs a tactic (a name that is not a skill)."""
    out = []
    for st in decl.states:
        if st.skill in registry.skills or lookup(sym.skills, st.skill, file, sym):  # type: ignore[arg-type]
            continue
        if lookup(sym.tactics, st.skill, file, sym) is not None:  # type: ignore[arg-type]
            out.append((st, library_key(sym.tactics, st.skill, file, sym)))  # type: ignore[arg-type]
    return out


def _recursion(t: ast.TacticDecl, file: str, sym: Symbols, aliases: dict[str, SkillAlias], registry: Registry
               ) -> tuple[ast.StateDecl, list[str]] | None:
    """A state of ``t`` whose tactic runs ``t`` again (directly or through others), with the chain of names."""
    me = sym.resolve("tactic", t.name, file) or t.name  # its library key (checks.Symbols)
    for st, child in _subtactic_children(t, file, sym, aliases, registry):
        seen: set[str] = set()
        stack: list[tuple[str, list[str]]] = [(child, [t.name, child])]
        while stack:
            name, chain = stack.pop()
            if name == me:
                return st, chain
            if name in seen or name not in sym.tactics:
                continue
            seen.add(name)
            cfile, cdecl = sym.tactics[name]
            for _, grand in _subtactic_children(cdecl, cfile, sym, aliases, registry):
                stack.append((grand, [*chain, grand]))
    return None


def check_tactic(file: str, source: str, t: ast.TacticDecl, sym: Symbols, aliases: dict[str, SkillAlias],
                 registry: Registry, diags: Diagnostics) -> m.Tactic | None:
    n_errors = len(diags.errors)
    params, ptypes = check_params(t.params, registry, diags)
    names: dict[str, Span] = {}
    declared: list[tuple[str, Span]] = [(s.name, s.name_span) for s in t.states]
    declared += [(s.name, s.name_span) for s in t.terminals]
    for name, name_span in declared:
        if name in names:
            prev = names[name]
            diags.error("E011", f"state `{name}` is declared twice (first at line {prev.line})", name_span,
                        "rename one of them")
        else:
            names[name] = name_span
    if not t.starts:
        diags.error("E030", f"tactic `{t.name}` has no start state", t.name_span,
                    f"add `start {t.states[0].name}`" if t.states else "add a state and `start NAME`")
    for extra in t.starts[1:]:
        diags.error("E032", "a tactic has one start state", extra.span, "remove all but one `start` line")
    start = t.starts[0].name if t.starts else ""
    if t.starts and start not in names:
        diags.error("E031", f"start state `{start}` is not a state of `{t.name}`", t.starts[0].span,
                    did_you_mean(start, names) or "declare it with `state NAME = Skill(...)`")
    rec = _recursion(t, file, sym, aliases, registry)
    if rec is not None:
        diags.error("E061", f"tactic `{t.name}` runs itself: {' -> '.join(rec[1])}", rec[0].skill_span,
                    "a state may run another tactic, but no tactic may (through others) run itself")
    # memory: every name is declared by its first `let` (tactic level first, then the states in order)
    mem = Memory()
    broken = {p.name for p in t.params if p.name not in ptypes}  # reported: their uses are not reported again
    base = Scope(registry, ptypes, where="in a skill argument", memory=mem.by_name, broken=frozenset(broken))
    for let in [*t.lets, *(x for st in t.states for x in st.lets)]:
        if let.name in mem.by_name:
            continue
        if let.name in ptypes:
            diags.error("E011", f"`{let.name}` is a parameter of `{t.name}`; memory needs another name",
                        let.name_span, "rename the memory value")
            continue
        vt = _let_type(let, base)
        if vt is not None:
            mem.declare(let.name, vt, let.name_span)
            f = registry.functions.get(let.name)
            if f is not None and f.returns == "bool":
                diags.warning("W106", f"memory value `{let.name}` hides the predicate `{let.name}`: in this "
                              f"tactic `{let.name}` is the memory value", let.name_span,
                              f"rename it, e.g. `{let.name}_value`")
    broken |= _untyped_lets([*t.lets, *(x for st in t.states for x in st.lets)], base, set(ptypes))
    base = replace(base, broken=frozenset(broken))
    tries_slots: dict[str, int] = {}
    for st in t.states:
        if any(c.kind == "tries" for c in st.clauses):
            tries_slots[st.name] = mem.declare(f"tries of {st.name}", NUMBER, None)
    timeout = None
    timeout_slot = None
    for extra_t in t.timeouts[1:]:
        diags.error("E063", "a tactic has one timeout", extra_t.span, "keep one `timeout` line")
    if t.timeouts:
        timeout_slot = mem.declare("timeout start", DURATION, None)
    # named conditions, in the order written (each sees the ones above it)
    conditions: dict[str, NamedCondition] = {}
    for cd in t.conditions:
        if cd.name in conditions or cd.name in ptypes or cd.name in mem.by_name:
            diags.error("E011", f"`{cd.name}` is already a name in `{t.name}`", cd.name_span,
                        "rename the condition")
            continue
        reads: list[tuple[int, Span]] = []
        csc = Scope(registry, ptypes, allow_done=True, where="in a condition", memory=mem.by_name,
                    conditions=dict(conditions), reads=reads, broken=frozenset(broken))
        ct = check_expr(cd.expr, csc, diags)
        if ct is None:
            broken.add(cd.name)
            continue
        if ct[0] != BOOL:
            diags.error("E015", f"a named condition is a condition, this is {ct[0].describe()}", cd.expr.span,
                        "compare it, like `... < 0.5 m`")
            broken.add(cd.name)
            continue
        conditions[cd.name] = NamedCondition(ct[1], bool(done_nodes(cd.expr)), sorted({r for r, _ in reads}),
                                             cd.span)
        f = registry.functions.get(cd.name)
        if f is not None and f.returns == "bool":
            diags.warning("W106", f"condition `{cd.name}` hides the predicate `{cd.name}`", cd.name_span,
                          f"rename it, e.g. `{cd.name}_now`")
    base = replace(base, conditions=conditions, broken=frozenset(broken))
    # tactic-level lets, in order: each reads only what the ones before it set
    tactic_lets: list[m.Let] = []
    assigned: set[int] = set()
    for let in t.lets:
        reads = []
        lt = _check_let(let, replace(base, where="in a `let`", reads=reads), mem, diags)
        for slot, span in reads:
            if slot not in assigned:
                read_before_set(mem, slot, span, "when the tactic starts", diags)
        if lt is not None:
            tactic_lets.append(lt)
            assigned.add(lt.slot)
    for slot in tries_slots.values():
        tactic_lets.append(m.Let(slot=slot, name=mem.slots[slot].name, value=m.Value(expr=m.Num(value=0.0))))
        assigned.add(slot)
    if t.timeouts:
        to = t.timeouts[0]
        assert timeout_slot is not None
        tactic_lets.append(m.Let(slot=timeout_slot, name="timeout start", value=m.Value(expr=m.Call(func="time")),
                                 line=to.span.line))
        assigned.add(timeout_slot)
        tt = check_expr(to.after, Scope(registry, ptypes, where="in a timeout", broken=frozenset(broken)), diags)
        terminals = {x.name for x in t.terminals}
        if to.target not in names:
            diags.error("E010", f"unknown state `{to.target}`", to.target_span,
                        did_you_mean(to.target, names) or "declare it with `failure state NAME`")
        elif to.target not in terminals:
            diags.error("E063", f"the timeout leads to `{to.target}`, which is not a success or failure state",
                        to.target_span, "a timeout ends the tactic: lead it to a `failure state` (or `success "
                        "state`)")
        elif tt is not None and expect_type(DURATION, tt[0], to.after.span, "`timeout`", diags) and \
                non_negative(DURATION, tt[1], to.after.span, "the time of `timeout`", diags) and \
                _positive_timeout(tt[1], to, diags):
            timeout = m.Timeout(after=tt[1], target=to.target, slot=timeout_slot,
                                text=f"timeout {source_text(to.after, source)}", line=to.span.line)
    states: list[m.State] = []
    flows: dict[str, _Flow] = {}
    for st in t.states:
        state, flow = _check_state(file, source, st, names, base, params, sym, aliases, registry, mem,
                                   tries_slots.get(st.name), diags, recursive=rec is not None)
        states.append(state)
        flows[st.name] = flow
    for term in t.terminals:
        states.append(m.State(name=term.name, kind=term.kind, line=term.span.line))  # type: ignore[arg-type]
    _check_memory_flow(start, states, flows, assigned, mem, diags)
    if len(diags.errors) > n_errors:
        return None
    tactic = m.Tactic(name=t.name, params=params, start=start, states=states, memory=mem.slots, lets=tactic_lets,
                      timeout=timeout, file=file, line=t.span.line)
    graph_checks(tactic, t, diags, registry)
    return tactic


def _positive_timeout(after: m.Expr, to: ast.TimeoutDecl, diags: Diagnostics) -> bool:
    """A timeout of 0 s would end the tactic in the frame it starts (E063)."""
    v = fold(after)
    if isinstance(v, float) and not isinstance(v, bool) and v <= 0:
        diags.error("E063", f"a timeout of 0 s ends the tactic as soon as it starts, in `{to.target}`",
                    to.after.span, f"give the tactic the time it may take, like `timeout 10 s -> {to.target}`, "
                    "or remove the timeout")
        return False
    return True


def never_ends(t: ast.TacticDecl) -> bool:
    """No success or failure state of ``t`` can be reached from its start (nor by its timeout): it never
    ends, so `done` on a state that runs it never holds."""
    if not t.starts:
        return False
    targets = {s.name: [b.target for c in s.clauses for b in c.branches] for s in t.states}
    reach = reachable(t.starts[0].name, targets, tuple(x.target for x in t.timeouts))
    return not any(x.name in reach for x in t.terminals)


def read_before_set(mem: Memory, slot: int, span: Span, when: str, diags: Diagnostics) -> None:
    name = mem.slots[slot].name
    diags.error("E060", f"memory value `{name}` may be read before it is set ({when})", span,
                f"give it a first value at the top of the tactic (`let {name} = ...`), or set it in every state "
                "that leads here")


@record
class _Flow:
    """What a state does with memory: the reads of each of its `let`s, the slots they set, and the reads of
    its arguments and clauses."""

    let_reads: list[list[tuple[int, Span]]] = field(default_factory=list)
    sets: list[int] = field(default_factory=list)
    reads: list[tuple[int, Span]] = field(default_factory=list)


def _check_memory_flow(start: str, states: list[m.State], flows: dict[str, _Flow], initial: set[int],
                       mem: Memory, diags: Diagnostics) -> None:
    """E060: a memory value read in a state must be set on every path to it (by the tactic's `let`s or by
    the `let`s of the states on the way, the state's own included)."""
    everything = set(range(len(mem.slots)))
    preds: dict[str, set[str]] = {s.name: set() for s in states}
    for s in states:
        for c in s.clauses:
            for b in c.branches:
                if b.target in preds:
                    preds[b.target].add(s.name)
    out: dict[str, set[int]] = {s.name: set(everything) for s in states}
    into: dict[str, set[int]] = {}
    changed = True
    while changed:
        changed = False
        for s in states:
            ins = set(initial) if s.name == start else set(everything)
            for p in preds[s.name]:
                ins &= out[p]
            if s.name != start and not preds[s.name]:
                ins = set(everything)  # unreachable: W100 says so
            into[s.name] = ins
            new = ins | set(flows[s.name].sets if s.name in flows else [])
            if new != out[s.name]:
                out[s.name], changed = new, True
    for s in states:
        flow = flows.get(s.name)
        if flow is None:
            continue
        have = set(into[s.name])
        reported: set[int] = set()
        for reads, slot in zip(flow.let_reads, flow.sets, strict=True):
            for r, span in reads:
                if r not in have and r not in reported:
                    reported.add(r)
                    read_before_set(mem, r, span, f"on entry to `{s.name}`", diags)
            have.add(slot)
        for r, span in flow.reads:
            if r not in have and r not in reported:
                reported.add(r)
                read_before_set(mem, r, span, f"in state `{s.name}`", diags)


def _check_state(file: str, source: str, st: ast.StateDecl, names: dict[str, Span], base: Scope,
                 params: list[m.ParamSpec], sym: Symbols, aliases: dict[str, SkillAlias], registry: Registry,
                 mem: Memory, tries_slot: int | None, diags: Diagnostics, recursive: bool = False
                 ) -> tuple[m.State, _Flow]:
    flow = _Flow()
    lets: list[m.Let] = []
    if tries_slot is not None:  # `after N tries`: count the entries first
        lets.append(m.Let(slot=tries_slot, name=mem.slots[tries_slot].name, value=m.Value(expr=m.Binary(
            op="+", left=m.MemRef(name=mem.slots[tries_slot].name, slot=tries_slot), right=m.Num(value=1.0)))))
        flow.let_reads.append([])
        flow.sets.append(tries_slot)
    for let in st.lets:
        reads: list[tuple[int, Span]] = []
        lt = _check_let(let, replace(base, where="in a `let`", reads=reads), mem, diags)
        if lt is not None:
            lets.append(lt)
            flow.let_reads.append(reads)
            flow.sets.append(lt.slot)
    scope = replace(base, allow_done=False, where="in a skill argument", reads=flow.reads)
    call = None
    sub = None
    skill_key = sym.resolve("skill", st.skill, file)
    alias = aliases.get(skill_key) if skill_key is not None else None
    sig = registry.skills.get(st.skill) or (alias.sig if alias else None)
    child = lookup(sym.tactics, st.skill, file, sym) if sig is None else None  # type: ignore[arg-type]
    if isinstance(child, ast.TacticDecl):
        args = check_tactic_args(file, st.skill, st.skill_span, st.args,
                                 replace(scope, where="in a sub-tactic's arguments",
                                         no_memory="in a sub-tactic's arguments (they are bound once)"),
                                 sym, registry, diags)
        if args is not None:
            sub = m.SubTactic(tactic=library_key(sym.tactics, st.skill, file, sym), args=args)  # type: ignore[arg-type]
    elif sig is None:
        if st.skill in registry.functions:
            hint = f"`{st.skill}` is a predicate or quantity; states run skills (or tactics)"
        else:
            hint = (not_visible_hint(sym.skills, st.skill, file, sym)  # type: ignore[arg-type]
                    or not_visible_hint(sym.tactics, st.skill, file, sym)  # type: ignore[arg-type]
                    or did_you_mean(st.skill, list(registry.skills) + list(aliases) + list(sym.tactics))
                    or "see docs/skills.md")
        diags.error("E010", f"unknown skill `{st.skill}`", st.skill_span, hint)
    else:
        got = check_skill_args(sig, st.args, scope, st.skill_span, diags, base=alias.args if alias else None)
        if got is not None:
            call = complete_call(sig, got, registry, st.skill if alias else None)
    clauses = []
    cscope = replace(base, allow_done=True, where="here", reads=flow.reads, outcomes=isinstance(child, ast.TacticDecl))
    defaults = {p.name: fold(p.default) for p in params if p.default is not None}
    never_done = sig is not None and not sig.finishes
    ends = {x.kind for x in child.terminals} if isinstance(child, ast.TacticDecl) else set()
    for c in st.clauses:
        if never_done and c.condition is not None:
            for d in done_nodes(c.condition):
                diags.warning("W104", f"`done` never holds here: `{sig.name}` never finishes"  # type: ignore[union-attr]
                              , d.span, "use a condition on the world (like `has_ball`), `after 2 s`, or "
                              "`stay` if the state should run the skill for good")
        if isinstance(child, ast.TacticDecl) and c.condition is not None and not recursive and never_ends(child):
            for d in done_nodes(c.condition):
                diags.warning("W104", f"`done` never holds here: tactic `{child.name}` never ends (none of its "
                              "success or failure states can be reached)", d.span, f"lead a clause of "
                              f"`{child.name}` to a `success state`, or use a condition on the world; write "
                              "`stay` if the state should run the tactic for good")
        if isinstance(child, ast.TacticDecl) and c.condition is not None:
            for word, kind in (("succeeded", "success"), ("failed", "failure")):
                for n in name_nodes(c.condition, word):
                    if kind not in ends and word not in base.params:
                        diags.warning("W108", f"`{word}` never holds here: tactic `{child.name}` has no {kind} "
                                      "state", n.span, f"add a `{kind} state` to `{child.name}`, or use another "
                                      "condition")
        cl = check_clause(c, cscope, names, defaults, source, diags, tries_slot, mem)
        if cl is not None:
            clauses.append(cl)
    kind = "tactic" if isinstance(child, ast.TacticDecl) else "skill"
    return m.State(name=st.name, kind=kind, call=call, sub=sub, lets=lets, clauses=clauses,  # type: ignore[arg-type]
                   stay=st.stay is not None, line=st.span.line), flow


def graph_checks(tactic: m.Tactic, decl: ast.TacticDecl, diags: Diagnostics, registry: Registry | None = None
                 ) -> None:
    """Warnings about the automaton's shape: unreachable states, dead ends, clauses that never fire, states
    re-entered every frame."""
    spans = {s.name: s.name_span for s in decl.states} | {s.name: s.name_span for s in decl.terminals}
    targets = {s.name: [b.target for c in s.clauses for b in c.branches] for s in tactic.states}
    reach = reachable(tactic.start, targets, (tactic.timeout.target,) if tactic.timeout is not None else ())
    for s in tactic.states:
        if s.name not in reach:
            diags.warning("W100", f"state `{s.name}` can never be reached from `{tactic.start}`",
                          spans[s.name], "add a clause leading to it, or remove it")
    for term in decl.terminals:
        if term.clauses or term.extra:
            first = term.clauses[0].span if term.clauses else term.extra[0]
            diags.warning("W103", f"{term.kind} state `{term.name}` ends the tactic: what its block says is "
                          "ignored", first, "remove the block, or make it a `state NAME = Skill(...)`")
    for st in decl.states:
        sig = registry.skills.get(st.skill) if registry is not None else None
        if sig is not None and not sig.finishes:
            hint = (f"`{st.skill}` never finishes: write `stay` in the state's block if it should run the "
                    "skill for good, or add a clause on the world like `when has_ball -> next_state`")
        else:
            hint = ("add a clause like `when done -> next_state`, write `{ stay }` if the state should run "
                    "for good, or make it a `success state` / `failure state`")
        no_way_out(st.name, st.name_span, st.clauses, st.stay, "the tactic", hint, diags)
        clause_order(st.name, st.clauses, diags, ", samples are drawn again and the skill starts over")
