"""Plays and tactics share one set of checks for what they share (tactic_dsl/checks/machine.py): `stay`,
retries, reachability, no way out, clauses that never fire; and `after N tries` in a play's state, which once
crashed every command with an AssertionError, is an error with a fix (issue 27)."""

from __future__ import annotations

import io
import json
import sys
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path

import pytest

from tactic_dsl import compile_paths, compile_source
from tactic_dsl.cli import main

ROOT = Path(__file__).resolve().parent.parent

FETCH = """tactic fetch() {
  start get
  state get = GetBall() { when has_ball -> got }
  success state got
}
"""
TRIES_IN_PLAY = FETCH + """play p() {
  role a = fetch()
  start s
  state s {
    after 3 tries -> s
  }
}
"""


def diagnostics(text: str, tmp_path: Path) -> list[tuple[str, str, int, int, str | None]]:
    """(code, message, line, column, help) of every diagnostic of ``text`` as a file, in order."""
    path = tmp_path / "f.tactic"
    path.write_text(text, encoding="utf-8")
    res = compile_paths([path])
    return [(d.code, d.message, d.span.line, d.span.column, d.help) for d in res.diagnostics.sorted()]


def run(*argv: str) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        try:
            code = main(list(argv))
        except SystemExit as e:  # argparse
            code = int(e.code or 0)
    return code, out.getvalue(), err.getvalue()


def test_after_n_tries_in_a_plays_state_is_an_error_with_a_fix(tmp_path: Path) -> None:
    assert diagnostics(TRIES_IN_PLAY, tmp_path) == [(
        "E065", "`after N tries` counts the entries into a tactic's state; a play's state keeps no such count",
        10, 5, "count in the tactic the role runs (`after 3 tries -> gave_up` in its state), or move on after a "
        "time (`after 5 s -> next`) or on a condition")]


@pytest.mark.parametrize("command", [["check"], ["check", "--format", "json"], ["compile"], ["render"], ["sim"]])
def test_every_command_reports_it_instead_of_a_traceback(command: list[str], tmp_path: Path) -> None:
    path = tmp_path / "crash.tactic"
    path.write_text(TRIES_IN_PLAY + "scene sc {\n  ball at (1 m, 1 m)\n  robot 0 at (0 m, 0 m)\n  play p()\n}\n",
                    encoding="utf-8")
    code, out, err = run(*command, str(path))
    assert code == 1 and "Traceback" not in out + err and "E065" in out + err
    if "json" in command:
        assert [d["code"] for d in json.loads(out)["diagnostics"]] == ["E065"]


def test_the_language_server_publishes_it() -> None:
    from tactic_dsl.lsp_analysis import analyze

    a = analyze(ROOT / "crash.tactic", {str(ROOT / "crash.tactic"): TRIES_IN_PLAY})
    assert [d.code for d in a.diagnostics] == ["E065"]


def test_stay_in_a_plays_state_says_it_is_meant_to_last() -> None:
    text = FETCH + """play p() {
  role a = fetch()
  start s
  state s {
    after 1 s -> t
  }
  state t {
    stay
  }
}
"""
    lib = compile_source(text, "f.tactic")
    assert [s.name for s in lib.plays["p"].states] == ["s", "t"]


def test_a_plays_state_with_no_way_out_is_warned_about(tmp_path: Path) -> None:
    path = tmp_path / "p.tactic"
    path.write_text(FETCH + """play p() {
  role a = fetch()
  start s
  state s {
    a = fetch()
  }
}
""", encoding="utf-8")
    code, out, err = run("check", "--strict", "--format", "json", str(path))
    got = [(d["code"], d["message"], d["line"], d["column"], d["help"]) for d in json.loads(out)["diagnostics"]]
    assert code == 1 and got == [("W101", "state `s` has no way out: play `p` stays in it forever", 9, 9,
                                  "add a clause like `after 5 s -> next_state`, or write `stay` in its block if the "
                                  "play should stay in it for good")]


def test_a_plays_clause_after_an_unconditional_one_and_a_state_re_entered_every_frame(tmp_path: Path) -> None:
    path = tmp_path / "p.tactic"
    path.write_text(FETCH + """play p() {
  role a = fetch()
  start s
  state s {
    otherwise -> s
    after 1 s -> s
  }
}
""", encoding="utf-8")
    code, out, _ = run("check", "--format", "json", str(path))
    got = [(d["code"], d["line"], d["column"]) for d in json.loads(out)["diagnostics"]]
    assert code == 0 and sorted(got) == [("W102", 11, 5), ("W107", 10, 5)]


def test_the_fuzzers_v2_inputs_give_diagnostics_only() -> None:
    """A lean run of benchmarks/fuzz_v2.py (100,000 inputs there; 300 here, seeded): compile, and render and
    format what compiles, without a traceback."""
    sys.path.insert(0, str(ROOT / "benchmarks"))
    try:
        from fuzz_v2 import inputs, run_one
    finally:
        sys.path.remove(str(ROOT / "benchmarks"))
    compiled = sum(run_one(text) for text in inputs(300, seed=27))
    assert compiled > 20  # the tame half reaches the render and the formatter
