"""`tactic render`: every state and every probability is drawn; formats; errors without tracebacks."""

from __future__ import annotations

import html
import io
import re
import shutil
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path

import pytest

from tactic_dsl import compile_paths
from tactic_dsl.cli import main
from tactic_dsl.pretty import format_expr
from tactic_dsl.render import library_graph, play_graph, tactic_graph

ROOT = Path(__file__).parent.parent
TACTICS = ROOT / "tactics"
LIBRARY = compile_paths([TACTICS]).library
HAVE_DOT = shutil.which("dot") is not None


def run(*argv: str) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        code = main(list(argv))
    return code, out.getvalue(), err.getvalue()


def node_ids(dot: str) -> set[str]:
    return set(re.findall(r'^\s*"?([\w.]+)"? \[label=', dot, re.M))


@pytest.mark.parametrize("name", sorted(LIBRARY.tactics))
def test_dot_has_every_state_and_every_probability(name: str) -> None:
    t = LIBRARY.tactics[name]
    dot = tactic_graph(t).source
    ids = node_ids(dot)
    for s in t.states:
        assert s.name in ids, s.name
        assert f"<b>{s.name}</b>" in dot
    for s in t.states:
        if s.call is not None:
            assert f"<i>{s.call.skill}</i>" in dot
        for i, c in enumerate(s.clauses, start=1):
            assert f"{i}: " in dot
            if len(c.branches) > 1:
                assert f"{s.name}__clause{i}" in ids  # the junction point grouping the branches
                for b in c.branches:
                    assert format_expr(b.probability) in dot
                    assert f'{s.name}__clause{i} -> {b.target}' in dot
            else:
                assert f"{s.name} -> {c.branches[0].target}" in dot
    assert f"__start__ -> {t.start}" in dot
    for s in t.states:
        if s.terminal:
            line = next(x for x in dot.splitlines() if x.strip().startswith(f"{s.name} [label="))
            assert "doublecircle" in line
            assert ("#2ca02c" if s.kind == "success" else "#d62728") in line


def test_probabilities_and_key_arguments_are_readable() -> None:
    t = LIBRARY.tactics["sampled_attacker"]
    dot = tactic_graph(t).source
    for p in ("<b>0.8</b>", "<b>0.1</b>"):
        assert p in dot
    i, clause = next((i, c) for i, c in enumerate(t.state("dribble").clauses, 1) if len(c.branches) > 1)
    assert dot.count(f"dribble__clause{i} ->") == len(clause.branches) == 3
    assert f"{i}: {html.escape(clause.text, quote=False)}" in dot
    assert "speed ~ uniform(4 m/s, 6.5 m/s)" in dot
    assert "target ~ uniform(opponent_goal_mouth)" in dot
    assert "speed ~ normal(1.5 m/s, 0.3 m/s)" in dot
    assert "elapsed &gt; 0.5 s" in dot  # guards are HTML-escaped
    att = tactic_graph(LIBRARY.tactics["attacker"]).source
    assert "<b>p_goal (= 0.8)</b>" in att and "<b>1 - p_goal (= 0.2)</b>" in att
    assert "speed = kick_speed" in att


def test_play_graph_roles_point_at_tactics() -> None:
    p = LIBRARY.plays["pass_and_shoot"]
    dot = play_graph(p, LIBRARY).source
    assert '"play.pass_and_shoot.passer" -> "tactic.passer"' in dot
    assert '"play.pass_and_shoot.shooter" -> "tactic.receiver"' in dot
    assert "receiver = role(shooter)" in dot and "any robot" in dot
    full = play_graph(p, LIBRARY, expand=True).source
    assert "cluster_passer" in full and "cluster_receiver" in full
    assert "lhead=cluster_passer" in full
    for t in ("passer", "receiver"):
        for s in LIBRARY.tactics[t].states:
            assert f'"{t}.{s.name}"' in full


def test_several_tactics_are_clusters() -> None:
    dot = library_graph(LIBRARY, ["passer", "receiver"], []).source
    assert "subgraph cluster_passer" in dot and "subgraph cluster_receiver" in dot
    assert '"passer.aim"' in dot and '"receiver.aim"' in dot  # the same state name in two tactics


def test_cli_dot_needs_no_graphviz_program(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("PATH", str(tmp_path))  # no `dot` anywhere
    out = tmp_path / "attacker.dot"
    code, _, err = run("render", str(TACTICS / "attacker.tactic"), "-o", str(out))
    assert code == 0, err
    assert out.read_text().startswith("digraph attacker {")
    code, stdout, _ = run("render", str(TACTICS / "passing.tactic"))
    assert code == 0 and "cluster_passer" in stdout and "cluster_receiver" in stdout
    code, stdout, _ = run("render", str(TACTICS / "passing.tactic"), "--tactic", "receiver", "-o", "-")
    assert code == 0 and stdout.startswith("digraph receiver {")


def test_cli_missing_dot_says_how_to_install(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("PATH", str(tmp_path))
    out = tmp_path / "attacker.svg"
    code, _, err = run("render", str(TACTICS / "attacker.tactic"), "-o", str(out))
    assert code == 1
    assert "apt-get install graphviz" in err and "brew install graphviz" in err and "attacker.dot" in err
    assert "Traceback" not in err and not out.exists()


@pytest.mark.skipif(not HAVE_DOT, reason="Graphviz's dot is not installed")
def test_cli_svg_and_png(tmp_path: Path) -> None:
    svg = tmp_path / "sampled.svg"
    code, _, err = run("render", str(TACTICS / "sampled_attacker.tactic"), "-o", str(svg))
    assert code == 0, err
    text = svg.read_text()
    assert text.lstrip().startswith("<?xml") and "<svg" in text
    for s in LIBRARY.tactics["sampled_attacker"].states:
        assert f">{s.name}<" in text
    for p in ("0.8", "0.1"):
        assert f">{p}<" in text
    png = tmp_path / "play.png"
    assert run("render", str(TACTICS / "plays.tactic"), "--expand", "-o", str(png))[0] == 0
    assert png.read_bytes().startswith(b"\x89PNG")
    assert not list(tmp_path.glob(".*.tmp*"))  # written atomically: no temporary file left


def test_cli_errors(tmp_path: Path) -> None:
    code, _, err = run("render", str(TACTICS / "passing.tactic"), "--tactic", "passr")
    assert code == 2 and "did you mean `passer`?" in err and "receiver" in err
    code, _, err = run("render", str(TACTICS / "passing.tactic"), "--play", "nope")
    assert code == 2 and "no play `nope`" in err
    assert run("render", str(TACTICS / "attacker.tactic"), "-o", str(tmp_path / "x.jpg"))[0] == 2
    assert run("render", str(tmp_path / "missing.tactic"))[0] == 2
    assert run("render", str(TACTICS))[0] == 2
    assert run("render", str(TACTICS / "attacker.tactic"), "-o", str(tmp_path / "no" / "x.dot"))[0] == 2
    bad = tmp_path / "bad.tactic"
    bad.write_text("tactic t() {\n  start a\n  state a = Nope()\n}\n")
    code, _, err = run("render", str(bad), "-o", str(tmp_path / "bad.dot"))
    assert code == 1 and "bad.tactic:3:13: error[E010]: unknown skill `Nope`" in err
    assert not (tmp_path / "bad.dot").exists()
    nothing = tmp_path / "nothing.tactic"
    nothing.write_text("# only a comment\n")
    code, _, err = run("render", str(nothing))
    assert code == 1 and "declares no tactic or play" in err
    code, out, _ = run("render", str(TACTICS.parent / "examples" / "attacker.scene"))
    assert code == 0 and "digraph attacker {" in out  # a scene file: what its scenes run, through its `use`
    warn = tmp_path / "warn.tactic"
    warn.write_text("tactic t() {\n  start a\n  state a = Stop()\n}\n")
    code, out, err = run("render", str(warn))
    assert code == 0 and "warning[W101]" in err and "digraph t {" in out


def test_names_that_need_quoting_and_escaping(tmp_path: Path) -> None:
    f = tmp_path / "q.tactic"
    f.write_text("tactic node() {\n  start edge\n  state edge = GetBall() {\n"
                 "    when ball_speed < 1 m/s and distance(ball, self) > 0.2 m: 0.25 -> graph, 0.75 -> edge\n  }\n"
                 "  failure state graph\n}\n")
    code, out, err = run("render", str(f))
    assert code == 0, err
    assert '"edge"' in out and '"graph"' in out  # DOT keywords are quoted
    assert "&lt; 1 m/s" in out and "&gt; 0.2 m" in out
    if HAVE_DOT:
        assert run("render", str(f), "-o", str(tmp_path / "q.svg"))[0] == 0

