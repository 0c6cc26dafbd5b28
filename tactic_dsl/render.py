"""`tactic render`: draw compiled tactics, plays and playbooks as Graphviz graphs (DOT, SVG, PNG, PDF).

One node per state, labelled with its name, its skill and its key arguments (``speed = 5 m/s``,
``target ~ uniform(opponent_goal_mouth)``) and the memory it sets on entry (``let aim ~ ...``); a state that
runs a sub-tactic is a cluster with the child drawn inside (nested clusters); an entry arrow from a point
marks the start state (and a dotted one the tactic's timeout); success states are green double circles,
failure states red ones. Each clause is an edge labelled with its
order in the state and its guard (``1: has_ball``); the branches of a probabilistic clause leave one
small junction point, drawn in one colour, each labelled with its probability. A play is drawn as its
roles, each pointing at the tactic it runs.

The DOT text is built in Python (no Graphviz program needed for ``-o graph.dot``); SVG and PNG need
Graphviz's ``dot`` program.
"""

from __future__ import annotations

import argparse
import html
import sys
import textwrap
from collections.abc import Iterable
from pathlib import Path

import graphviz

from . import model as m
from .diagnostics import did_you_mean
from .exprs import fold
from .pretty import format_arg, format_expr, format_number, key_args
from .registry import Registry, compiler_registry

FORMATS = {".dot": None, ".gv": None, ".svg": "svg", ".png": "png", ".pdf": "pdf"}
INSTALL_HINT = ("Graphviz's `dot` program is needed to write {fmt}: install it with `apt-get install graphviz` "
                "(Debian/Ubuntu), `brew install graphviz` (macOS) or from https://graphviz.org/download/; "
                "or write DOT text, which needs no program: `-o {stem}.dot`")

_CLAUSE_COLORS = ["#1f77b4", "#d62728", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf", "#7f7f7f"]
_SUCCESS, _FAILURE = "#2ca02c", "#d62728"
_WRAP = 32


# ---- building graphs ------------------------------------------------------------------------------

def _h(text: str) -> str:
    return html.escape(text, quote=False)


def _lines(text: str, width: int = _WRAP) -> list[str]:
    return textwrap.wrap(text, width, break_long_words=False, break_on_hyphens=False) or [text]


def _html_label(rows: Iterable[str]) -> str:
    return "<" + "<br/>".join(rows) + ">"


def _signature(kind: str, name: str, params: list[m.ParamSpec], registry: Registry) -> str:
    parts = []
    for p in params:
        s = f"{p.name}: {p.type}"
        if p.default is not None:
            s += f" = {format_expr(p.default, registry)}"
        parts.append(s)
    return f"{kind} {name}({', '.join(parts)})"


def _defaults(params: list[m.ParamSpec]) -> dict[str, float | bool | tuple[float, float]]:
    out: dict[str, float | bool | tuple[float, float]] = {}
    for p in params:
        if p.default is not None:
            v = fold(p.default)
            if v is not None:
                out[p.name] = v
    return out


def _let_rows(lets: list[m.Let], registry: Registry) -> list[str]:
    """``let aim ~ uniform(opponent_goal_mouth)`` rows; memory the compiler made (names with a space) is not
    written by the user and left out."""
    rows = []
    for x in lets:
        if " " in x.name:
            continue
        for line in _lines(f"let {format_arg(x.value, x.name, registry)}", 40):
            rows.append(f'<font point-size="10" color="#6a3d9a">{_h(line)}</font>')
    return rows


def _state_label(s: m.State, registry: Registry) -> str:
    rows = [f"<b>{_h(s.name)}</b>"]
    if s.call is not None:
        skill = s.call.skill if s.call.alias is None else f"{s.call.alias} ({s.call.skill})"
        rows.append(f'<font point-size="11"><i>{_h(skill)}</i></font>')
        for name, arg in key_args(s.call, registry):
            for line in _lines(format_arg(arg, name, registry), 40):
                rows.append(f'<font point-size="10">{_h(line)}</font>')
    rows += _let_rows(s.lets, registry)
    if s.stay:
        rows.append('<font point-size="9"><i>stay</i></font>')
    return _html_label(rows)


def _sub_label(s: m.State, registry: Registry) -> str:
    """The label of a sub-tactic's cluster: the state, the tactic it runs with its arguments, its `let`s."""
    assert s.sub is not None
    args = ", ".join(f"{k} = {format_expr(v, registry)}" for k, v in s.sub.args.items())
    rows = [f"<b>{_h(s.name)}</b>", f'<font point-size="11"><i>runs {_h(s.sub.tactic)}({_h(args)})</i></font>']
    rows += _let_rows(s.lets, registry)
    return _html_label(rows)


def _probability_text(p: m.Expr, defaults: dict[str, float | bool | tuple[float, float]],
                      registry: Registry) -> str:
    text = format_expr(p, registry)
    if not isinstance(p, m.Num):
        v = fold(p, defaults)
        if isinstance(v, float) and not isinstance(v, bool):
            text += f" (= {format_number(round(v, 6))})"
    return text


def _is_certain(c: m.Clause) -> bool:
    """One target with probability exactly 1: drawn as a plain edge, no junction."""
    if len(c.branches) != 1:
        return False
    p = c.branches[0].probability
    return isinstance(p, m.Num) and p.value == 1.0


def add_tactic(g: graphviz.Digraph, t: m.Tactic, registry: Registry | None = None, prefix: str = "") -> str:
    """Draw ``t`` into ``g`` (a graph or a cluster); node ids start with ``prefix``. Returns the id of the
    entry point (the dot with the arrow into the start state). A state that runs a sub-tactic is a cluster
    holding the child drawn the same way (nested clusters); edges into and out of it end at its border."""
    reg = registry if registry is not None else compiler_registry()
    defaults = _defaults(t.params)
    nid = {s.name: f"{prefix}{s.name}" for s in t.states}
    cluster: dict[str, str] = {}  # state running a sub-tactic -> its cluster's name
    entry = f"{prefix}__start__"
    g.node(entry, label="", shape="point", width="0.12", tooltip=f"start of {t.name}")
    lets = _let_rows(t.lets, reg)
    if lets:
        g.node(f"{prefix}__memory__", label=_html_label(['<font point-size="9"><i>on start</i></font>', *lets]),
               shape="note", style="filled", fillcolor="#f3eefa", color="#6a3d9a", tooltip=f"memory of {t.name}")
    for s in t.states:
        if s.kind == "success":
            g.node(nid[s.name], label=_html_label([f"<b>{_h(s.name)}</b>", '<font point-size="9">success</font>']),
                   shape="doublecircle", color=_SUCCESS, fontcolor=_SUCCESS, penwidth="2",
                   style="filled", fillcolor="#e8f5e9", tooltip=f"success state {s.name}")
        elif s.kind == "failure":
            g.node(nid[s.name], label=_html_label([f"<b>{_h(s.name)}</b>", '<font point-size="9">failure</font>']),
                   shape="doublecircle", color=_FAILURE, fontcolor=_FAILURE, penwidth="2",
                   style="filled", fillcolor="#fdecea", tooltip=f"failure state {s.name}")
        elif s.sub is not None and s.sub.tactic in t.children:
            name = f"cluster_{prefix}{s.name}"
            with g.subgraph(name=name) as sub:
                start = s.name == t.start
                sub.attr(label=_sub_label(s, reg), style="rounded,filled", fillcolor="#f2f7ee" if start else
                         "#fafafa", color="#5b8c3a", penwidth="2" if start else "1",
                         tooltip=f"state {s.name} runs tactic {s.sub.tactic}")
                nid[s.name] = add_tactic(sub, t.children[s.sub.tactic], reg, prefix=f"{prefix}{s.name}.")
            cluster[s.name] = name
        else:
            start = s.name == t.start
            g.node(nid[s.name], label=_state_label(s, reg), shape="box", style="rounded,filled",
                   fillcolor="#eef4fb" if start else "#f7f7f7", penwidth="2" if start else "1",
                   tooltip=f"state {s.name}" + (" (start)" if start else ""))

    def ends(a: str, b: str) -> dict[str, str]:
        out: dict[str, str] = {}
        if a == b:  # a loop on a cluster: drawn at its entry point
            return out
        if a in cluster:
            out["ltail"] = cluster[a]
        if b in cluster:
            out["lhead"] = cluster[b]
        return out

    if t.start in nid:
        g.edge(entry, nid[t.start], label=_html_label(["<i>start</i>"]), penwidth="1.5",
               **({"lhead": cluster[t.start]} if t.start in cluster else {}))
    if t.timeout is not None and t.timeout.target in nid:
        g.edge(entry, nid[t.timeout.target], label=_html_label([f"<i>{_h(t.timeout.text)}</i>"]), style="dotted",
               color="#777777", fontcolor="#777777", tooltip=f"{t.timeout.text} -> {t.timeout.target}")
    color_i = 0
    for s in t.states:
        for i, c in enumerate(s.clauses, start=1):
            guard = _lines(f"{i}: {c.text}")
            if _is_certain(c):
                b = c.branches[0]
                g.edge(nid[s.name], nid[b.target], label=_html_label(_h(x) for x in guard),
                       tooltip=f"{s.name}, clause {i}: {c.text}", **ends(s.name, b.target))
                continue
            color = _CLAUSE_COLORS[color_i % len(_CLAUSE_COLORS)]
            color_i += 1
            junction = f"{prefix}{s.name}__clause{i}"
            g.node(junction, label="", shape="point", width="0.1", color=color,
                   tooltip=f"{s.name}, clause {i}: {c.text}")
            g.edge(nid[s.name], junction, label=_html_label(_h(x) for x in guard), color=color, fontcolor=color,
                   arrowhead="none", tooltip=f"{s.name}, clause {i}: {c.text}",
                   **({"ltail": cluster[s.name]} if s.name in cluster else {}))
            for b in c.branches:
                p = _probability_text(b.probability, defaults, reg)
                g.edge(junction, nid[b.target], label=_html_label([f"<b>{_h(p)}</b>"]), color=color,
                       fontcolor=color, style="dashed", tooltip=f"probability {p} -> {b.target}",
                       **({"lhead": cluster[b.target]} if b.target in cluster else {}))
    return entry


def _new_graph(name: str, rankdir: str) -> graphviz.Digraph:
    g = graphviz.Digraph(name=name)
    g.attr(rankdir=rankdir, compound="true", fontname="Helvetica", labelloc="t", nodesep="0.35",
           ranksep="0.45")
    g.attr("node", fontname="Helvetica", fontsize="12")
    g.attr("edge", fontname="Helvetica", fontsize="10")
    return g


def tactic_graph(t: m.Tactic, registry: Registry | None = None, rankdir: str = "TB") -> graphviz.Digraph:
    """A whole graph for one tactic."""
    reg = registry if registry is not None else compiler_registry()
    g = _new_graph(t.name, rankdir)
    g.attr(label=_h(_signature("tactic", t.name, t.params, reg)), fontsize="14")
    add_tactic(g, t, reg)
    return g


def _cluster(g: graphviz.Digraph, t: m.Tactic, reg: Registry) -> str:
    with g.subgraph(name=f"cluster_{t.name}") as sub:
        sub.attr(label=_h(_signature("tactic", t.name, t.params, reg)), style="rounded", color="#999999",
                 fontsize="13")
        return add_tactic(sub, t, reg, prefix=f"{t.name}.")


def add_play(g: graphviz.Digraph, p: m.Play, library: m.Library, registry: Registry,
             drawn: dict[str, str] | None = None) -> None:
    """Draw the play's roles, each pointing at its tactic: into the tactic's cluster when ``drawn`` has it
    (tactic name -> node id of its entry point), else at a box naming the tactic."""
    drawn = drawn if drawn is not None else {}
    with g.subgraph(name=f"cluster_play_{p.name}") as sub:
        sub.attr(label=_h(_signature("play", p.name, p.params, registry)), style="rounded,filled",
                 fillcolor="#fffbe6", color="#c9a400", fontsize="13")
        for r in p.roles:
            rows = [f"<b>role {_h(r.name)}</b>"]
            rows.append(f'<font point-size="10">on robot {r.robot}</font>' if r.robot is not None else
                        '<font point-size="10">any robot</font>')
            sub.node(f"play.{p.name}.{r.name}", label=_html_label(rows), shape="box", style="filled",
                     fillcolor="#fff3b0", color="#c9a400")
    boxes: set[str] = set()
    for r in p.roles:
        args = [f"{k} = {format_expr(v, registry)}" for k, v in r.args.items()]
        label = _html_label([_h(x) for a in args for x in _lines(a)] or ["<i>runs</i>"])
        src = f"play.{p.name}.{r.name}"
        if r.tactic in drawn:
            g.edge(src, drawn[r.tactic], label=label, lhead=f"cluster_{r.tactic}", color="#c9a400",
                   penwidth="1.5")
            continue
        box = f"tactic.{r.tactic}"
        if box not in boxes:
            boxes.add(box)
            t = library.tactics.get(r.tactic)
            rows = [f"<b>tactic {_h(r.tactic)}</b>"]
            if t is not None:
                for q in t.params:
                    dflt = f" = {format_expr(q.default, registry)}" if q.default is not None else ""
                    rows.append(f'<font point-size="10">{_h(f"{q.name}: {q.type}{dflt}")}</font>')
                rows.append(f'<font point-size="9"><i>{len(t.states)} states, start {_h(t.start)}</i></font>')
            g.node(box, label=_html_label(rows), shape="box3d", style="filled", fillcolor="#eef4fb")
        g.edge(src, box, label=label, color="#c9a400", penwidth="1.5")
    if p.states:
        add_play_states(g, p, registry, drawn)


def play_tactics(p: m.Play) -> list[str]:
    """The tactics a play runs: its roles' and those its states give roles, in order, once each."""
    return list(dict.fromkeys([*(r.tactic for r in p.roles), *(a.tactic for st in p.states for a in st.assigns)]))


def add_play_states(g: graphviz.Digraph, p: m.Play, registry: Registry, drawn: dict[str, str] | None = None
                    ) -> None:
    """A play's state machine: a node per state listing the tactics it gives roles, edges labelled with the
    clauses (and their probabilities) as in a tactic's graph; the start state has an entry arrow. A tactic a
    state gives a role that is drawn (``drawn``) gets a dashed edge from the state into its cluster."""
    with g.subgraph(name=f"cluster_play_states_{p.name}") as sub:
        sub.attr(label=_h(f"play {p.name}: states"), style="rounded", color="#c9a400", fontsize="12")
        start = f"play.{p.name}.state.__start"
        sub.node(start, label="", shape="point", width="0.12")
        for st in p.states:
            rows = [f"<b>{_h(st.name)}</b>"]
            for a in st.assigns:
                args = ", ".join(f"{k} = {format_expr(v, registry)}" for k, v in a.args.items())
                rows.append(f'<font point-size="10">{_h(f"{a.role} = {a.tactic}({args})")}</font>')
            sub.node(f"play.{p.name}.state.{st.name}", label=_html_label(rows), shape="box", style="rounded,filled",
                     fillcolor="#fff3b0", color="#c9a400")
        if p.start:
            sub.edge(start, f"play.{p.name}.state.{p.start}")
        for st in p.states:
            for c in st.clauses:
                for b in c.branches:
                    prob = format_expr(b.probability, registry)
                    label = c.text if prob in ("1", "1.0") else f"{c.text} [{prob}]"
                    sub.edge(f"play.{p.name}.state.{st.name}", f"play.{p.name}.state.{b.target}", label=_h(label),
                             fontsize="10")
    for st in p.states:
        for a in st.assigns:
            if drawn and a.tactic in drawn:
                g.edge(f"play.{p.name}.state.{st.name}", drawn[a.tactic], label=_h(a.role), style="dashed",
                       lhead=f"cluster_{a.tactic}", color="#c9a400", fontsize="10")


def add_playbook(g: graphviz.Digraph, pb: m.Playbook, library: m.Library, registry: Registry,
                 drawn_plays: Iterable[str] = ()) -> None:
    """A playbook: its entries in the order they are tried (highest priority first, then as written), each with
    its condition, priority and hold time, chained by "else" edges, each pointing at the play it runs (into the
    play's cluster when it is drawn in the same graph, else at a box naming the play and its roles)."""
    drawn = set(drawn_plays)
    order = sorted(range(len(pb.entries)), key=lambda i: (-pb.entries[i].priority, i))
    base = f"playbook.{pb.name}"
    with g.subgraph(name=f"cluster_playbook_{pb.name}") as sub:
        sub.attr(label=_h(f"playbook {pb.name}"), style="rounded,filled", fillcolor="#eefaf0", color="#2e8b57",
                 fontsize="13")
        sub.node(f"{base}.__frame", label="each frame", shape="oval", style="filled", fillcolor="#d9f2e0",
                 color="#2e8b57", fontsize="10")
        prev = f"{base}.__frame"
        for k, i in enumerate(order):
            e = pb.entries[i]
            rows = ["<b>otherwise</b>" if e.otherwise else f"<b>when</b> {_h(e.text)}"]
            extra = [f"priority {e.priority:g}"] if e.priority else []
            if e.hold:
                extra.append(f"hold {e.hold:g} s")
            if extra:
                rows.append(f'<font point-size="10">{_h(", ".join(extra))}</font>')
            node = f"{base}.{i}"
            sub.node(node, label=_html_label(rows), shape="box", style="rounded,filled", fillcolor="#d9f2e0",
                     color="#2e8b57")
            sub.edge(prev, node, label="" if k == 0 else "else", style="solid" if k == 0 else "dashed",
                     color="#2e8b57", fontsize="9")
            prev = node
    boxes: set[str] = set()
    for i, e in enumerate(pb.entries):
        args = [f"{k} = {format_expr(v, registry)}" for k, v in e.args.items()]
        label = _html_label([_h(x) for a in args for x in _lines(a)]) if args else ""
        if e.play in drawn:
            play = library.plays[e.play]
            target = f"play.{e.play}.{play.roles[0].name}" if play.roles else f"playbook.play.{e.play}"
            g.edge(f"{base}.{i}", target, label=label, lhead=f"cluster_play_{e.play}", color="#2e8b57",
                   penwidth="1.5")
            continue
        box = f"{base}.play.{e.play}"
        if box not in boxes:
            boxes.add(box)
            found = library.plays.get(e.play)
            rows = [f"<b>play {_h(e.play)}</b>"]
            if found is not None:
                for r in found.roles:
                    rows.append(f'<font point-size="10">{_h(f"role {r.name} = {r.tactic}()")}</font>')
            g.node(box, label=_html_label(rows), shape="box3d", style="filled", fillcolor="#fff3b0")
        g.edge(f"{base}.{i}", box, label=label, color="#2e8b57", penwidth="1.5")


def playbook_graph(pb: m.Playbook, library: m.Library, registry: Registry | None = None, rankdir: str = "TB",
                   expand: bool = False) -> graphviz.Digraph:
    """A playbook: its entries -> the plays they run (``expand``: each play drawn with its roles)."""
    reg = registry if registry is not None else compiler_registry()
    g = _new_graph(pb.name, rankdir)
    plays = list(dict.fromkeys(e.play for e in pb.entries if e.play in library.plays)) if expand else []
    for name in plays:
        add_play(g, library.plays[name], library, reg)
    add_playbook(g, pb, library, reg, plays)
    return g


def play_graph(p: m.Play, library: m.Library, registry: Registry | None = None, expand: bool = False,
               rankdir: str = "TB") -> graphviz.Digraph:
    """A play: its roles -> the tactics they run (``expand``: each tactic drawn in full as a cluster)."""
    reg = registry if registry is not None else compiler_registry()
    g = _new_graph(p.name, rankdir)
    drawn: dict[str, str] = {}
    if expand:
        for name in play_tactics(p):
            t = library.tactics.get(name)
            if t is not None:
                drawn[name] = _cluster(g, t, reg)
    add_play(g, p, library, reg, drawn)
    return g


def library_graph(library: m.Library, tactics: Iterable[str], plays: Iterable[str],
                  registry: Registry | None = None, name: str = "tactics", rankdir: str = "TB",
                  expand: bool = False, playbooks: Iterable[str] = ()) -> graphviz.Digraph:
    """Several tactics (each a cluster), plays and playbooks in one graph; a play's roles point into the
    clusters of the tactics drawn, a playbook's entries into the plays drawn (with ``expand``, every tactic a
    play uses is drawn)."""
    reg = registry if registry is not None else compiler_registry()
    g = _new_graph(name, rankdir)
    plays = list(plays)
    names = list(dict.fromkeys(tactics))
    if expand:
        for p in plays:
            names += [x for x in play_tactics(library.plays[p]) if x not in names]
    drawn: dict[str, str] = {}
    for t in names:
        if t in library.tactics:
            drawn[t] = _cluster(g, library.tactics[t], reg)
    for p in plays:
        add_play(g, library.plays[p], library, reg, drawn)
    for b in playbooks:
        add_playbook(g, library.playbooks[b], library, reg, plays)
    return g


# ---- output ------------------------------------------------------------------------------------------

class DotMissing(Exception):
    """Graphviz's `dot` program is not installed."""


def render_bytes(g: graphviz.Digraph, fmt: str | None) -> bytes:
    """DOT text (``fmt`` None) or an image drawn by Graphviz's `dot` (``svg``, ``png``, ``pdf``)."""
    if fmt is None:
        return g.source.encode("utf-8")
    try:
        return g.pipe(format=fmt)
    except graphviz.ExecutableNotFound as e:
        raise DotMissing(str(e)) from None


# ---- command line ------------------------------------------------------------------------------------

def cmd_render(args: argparse.Namespace) -> int:
    from .cli import EXIT_OK, EXIT_PROBLEMS, UsageError, UserFileError, print_diagnostics, write_atomic
    from .compiler import compile_paths
    from .loader import display

    src = Path(args.file)
    if not src.exists():
        raise UsageError(f"`{args.file}` does not exist")
    if src.is_dir():
        raise UsageError(f"`{args.file}` is a directory: render one .tactic file (`tactic render FILE`)")
    out = args.output
    fmt: str | None = None
    if out not in (None, "-"):
        ext = Path(out).suffix.lower()
        if ext not in FORMATS:
            raise UsageError(f"cannot tell the format of `{out}` from its extension; use one of "
                             + ", ".join(FORMATS))
        fmt = FORMATS[ext]
    res = compile_paths([src])
    if not res.ok:
        return print_diagnostics(res.diagnostics, res.sources, "text")
    if res.diagnostics.items:  # warnings: show them, draw anyway
        print_diagnostics(res.diagnostics, res.sources, "text")
    lib, reg = res.library, compiler_registry()
    here = display(src.resolve())
    own_tactics = [n for n, t in lib.tactics.items() if t.file == here]
    own_plays = [n for n, p in lib.plays.items() if p.file == here]
    own_books = [n for n, b in lib.playbooks.items() if b.file == here]
    rankdir = args.rankdir
    if args.playbook:
        if args.playbook not in lib.playbooks:
            raise UsageError(f"no playbook `{args.playbook}` in {args.file}; "
                             + _choices("playbooks", list(lib.playbooks), args.playbook))
        g = playbook_graph(lib.playbooks[args.playbook], lib, reg, rankdir=rankdir, expand=args.expand)
    elif args.tactic or args.play:
        if args.tactic and args.tactic not in lib.tactics:
            raise UsageError(f"no tactic `{args.tactic}` in {args.file}; "
                             + _choices("tactics", list(lib.tactics), args.tactic))
        if args.play and args.play not in lib.plays:
            raise UsageError(f"no play `{args.play}` in {args.file}; "
                             + _choices("plays", list(lib.plays), args.play))
        if args.tactic and args.play:
            g = library_graph(lib, [args.tactic], [args.play], reg, name=src.stem, rankdir=rankdir,
                              expand=args.expand)
        elif args.tactic:
            g = tactic_graph(lib.tactics[args.tactic], reg, rankdir=rankdir)
        else:
            g = play_graph(lib.plays[args.play], lib, reg, expand=args.expand, rankdir=rankdir)
    else:
        if not own_tactics and not own_plays and not own_books:  # a scene file: what its scenes run
            for sc in (sc for sc in lib.scenes.values() if sc.file == here):
                if sc.playbook is not None and sc.playbook not in own_books:
                    own_books.append(sc.playbook)
                for pl in sc.robots:
                    if isinstance(pl.behaviour, m.Runs) and pl.behaviour.tactic not in own_tactics:
                        own_tactics.append(pl.behaviour.tactic)
                if sc.play is not None and sc.play.tactic not in own_plays:
                    own_plays.append(sc.play.tactic)
        if not own_tactics and not own_plays and not own_books:
            raise UserFileError(f"{args.file} declares no tactic or play to draw (nor a playbook), and runs "
                                "none in a scene")
        if len(own_books) == 1 and not own_tactics and not own_plays:
            g = playbook_graph(lib.playbooks[own_books[0]], lib, reg, rankdir=rankdir, expand=args.expand)
        elif len(own_tactics) == 1 and not own_plays and not own_books:
            g = tactic_graph(lib.tactics[own_tactics[0]], reg, rankdir=rankdir)
        elif len(own_plays) == 1 and not own_tactics and not own_books:
            g = play_graph(lib.plays[own_plays[0]], lib, reg, expand=args.expand, rankdir=rankdir)
        else:
            g = library_graph(lib, own_tactics, own_plays, reg, name=src.stem, rankdir=rankdir,
                              expand=args.expand, playbooks=own_books)
    try:
        data = render_bytes(g, fmt)
    except DotMissing:
        stem = Path(out).with_suffix("").name if out else "graph"
        print("tactic: error: " + INSTALL_HINT.format(fmt=(fmt or "").upper(), stem=stem), file=sys.stderr)
        return EXIT_PROBLEMS
    except graphviz.CalledProcessError as e:
        err = e.stderr.decode("utf-8", "replace").strip() if isinstance(e.stderr, bytes) else str(e.stderr)
        print(f"tactic: error: Graphviz failed to draw the graph: {err}", file=sys.stderr)
        return EXIT_PROBLEMS
    if out in (None, "-"):
        sys.stdout.write(data.decode("utf-8"))
        sys.stdout.flush()
    else:
        write_atomic(Path(out), data)
        if args.verbose:
            print(f"wrote {out}", file=sys.stderr)
    return EXIT_OK


def _choices(what: str, names: list[str], given: str) -> str:
    hint = did_you_mean(given, names)
    listed = f"{what} there: {', '.join(sorted(names))}" if names else f"it has no {what}"
    return f"{hint} {listed}" if hint else listed


def register_commands(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    r = sub.add_parser(
        "render", help="draw tactics and plays as graphs (dot, svg, png)",
        description="Draw the tactics and plays of a file as a graph: one node per state with its skill and "
        "key arguments, the start and terminal states marked, clauses as edges with their order, guard and "
        "probabilities; a playbook as its entries in the order they are tried, each pointing at its play. "
        "Without --tactic/--play/--playbook, everything the file declares is drawn (tactics as "
        "clusters). The output format follows the extension of -o (.dot needs no Graphviz program; .svg, "
        ".png and .pdf need `dot`); without -o, DOT text goes to stdout. Exit 0 when drawn, 1 on errors in "
        "the file or when Graphviz is missing, 2 on usage errors.")
    r.add_argument("file", help="a .tactic file")
    r.add_argument("--tactic", metavar="NAME", help="draw only this tactic")
    r.add_argument("--play", metavar="NAME", help="draw only this play")
    r.add_argument("--playbook", metavar="NAME", help="draw only this playbook (with --expand: its plays' roles)")
    r.add_argument("--expand", action="store_true", help="draw the tactics a play uses in full")
    r.add_argument("--rankdir", choices=["TB", "LR"], default="TB", help="layout direction (default TB)")
    r.add_argument("-o", "--output", metavar="FILE", help="graph.svg, graph.png, graph.pdf or graph.dot "
                   "(default: DOT text on stdout)")
    r.add_argument("-v", "--verbose", action="store_true", help="say which file was written")
    r.set_defaults(func=cmd_render)


__all__ = ["tactic_graph", "play_graph", "playbook_graph", "library_graph", "add_tactic", "add_play",
           "add_playbook", "render_bytes",
           "register_commands", "DotMissing"]
