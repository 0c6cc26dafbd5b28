"""Messages that teach (issue 27): each says what is wrong where it is wrong and how to fix it. Every test
asserts the exact message, position and help."""

from __future__ import annotations

from pathlib import Path

from tactic_dsl import compile_paths

Diag = tuple[str, str, int, int, str | None]


def diagnostics(text: str, folder: Path, name: str = "f.tactic") -> list[Diag]:
    """(code, message, line, column, help) of every diagnostic of ``text`` as a file, in order."""
    path = folder / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text, encoding="utf-8")
    res = compile_paths([path])
    return [(d.code, d.message, d.span.line, d.span.column, d.help) for d in res.diagnostics.sorted()]


def test_a_word_that_starts_with_a_keyword_is_one_name(tmp_path: Path) -> None:
    """`ball_in` was read as the scene keyword `ball` + `_in` ("unexpected name `_in`", "expected `at`")."""
    text = "scene s {\n  robot 0 at (1 m, 0 m)\n  goal never ball_in(opponent_goal)\n}\n"
    assert diagnostics(text, tmp_path, "s.scene") == [(
        "E001", "unexpected name `ball_in`", 3, 14,
        "a `goal` is a condition, and `never` is a word of `expect`: write `expect never ball_in(...)`, or "
        "`goal not ball_in(...)` for a goal that holds when it does not")]


def test_runs_without_parentheses_is_reported_at_the_name(tmp_path: Path) -> None:
    """It was reported on the next line ("unexpected word `goal`", "expected `(`")."""
    text = "scene s {\n  robot 0 at (1 m, 0 m) runs goalkeeper\n  goal has_ball\n}\n"
    assert diagnostics(text, tmp_path, "s.scene") == [(
        "E001", "missing `()` after `goalkeeper`", 2, 30,
        "write `goalkeeper()`: a tactic or skill is run with its arguments in parentheses, even when it takes none")]


def test_a_skill_without_parentheses_at_the_end_of_the_file(tmp_path: Path) -> None:
    text = "tactic t() {\n  start a\n  state a = GetBall"
    assert diagnostics(text, tmp_path) == [(
        "E001", "missing `()` after `GetBall`", 3, 13,
        "write `GetBall()`: a tactic or skill is run with its arguments in parentheses, even when it takes none")]


def test_robot_and_a_number_suggests_the_call(tmp_path: Path) -> None:
    """It listed the expected tokens."""
    text = "scene s {\n  robot 0 at (1 m, 0 m)\n  goal has_ball(robot 1)\n}\n"
    assert diagnostics(text, tmp_path, "s.scene") == [(
        "E001", "unexpected number `1`", 3, 23, "write `robot(1)`: a robot is named by its shirt number in "
        "parentheses")]


def test_a_keyword_typo_gets_a_did_you_mean(tmp_path: Path) -> None:
    text = "tactic t() {\n  start a\n  state a = GetBall() { wehn has_ball -> b }\n  success state b\n}\n"
    assert diagnostics(text, tmp_path) == [(
        "E001", "unexpected name `wehn`", 3, 25,
        "did you mean `when`? (expected `after`, `let`, `otherwise`, `stay`, `when`, `}`)")]


def test_an_unknown_tactic_of_the_library_suggests_its_use(tmp_path: Path) -> None:
    """It said "declare it with `tactic NAME { ... }`"."""
    (tmp_path / "pyproject.toml").write_text("")
    (tmp_path / "tactics").mkdir()
    (tmp_path / "tactics" / "attacker.tactic").write_text(
        "tactic attacker() {\n  start a\n  state a = GetBall() { when has_ball -> won }\n  success state won\n}\n")
    text = "scene s {\n  robot 0 at (1 m, 0 m) runs attacker()\n}\n"
    assert diagnostics(text, tmp_path / "scenes", "s.scene") == [(
        "E010", "unknown tactic `attacker`", 2, 30,
        '`attacker` is declared in the library file ../tactics/attacker.tactic: add `use '
        '"../tactics/attacker.tactic"` at the top of this file')]


def test_the_uses_of_a_broken_condition_are_not_reported_again(tmp_path: Path) -> None:
    """They were "unknown name `open`, did you mean `opponent`?", once per use."""
    text = """tactic t() {
  condition open = distance(self, ball) < 1
  start a
  state a = GetBall() { when open -> b }
  state b = GetBall() { when open and has_ball -> c }
  success state c
}
"""
    assert diagnostics(text, tmp_path) == [(
        "E016", "cannot compare a length with a plain number", 2, 20, "add a unit to the number, like `m`")]


def test_the_uses_of_a_parameter_of_an_unknown_type_are_not_reported_again(tmp_path: Path) -> None:
    text = "tactic t(d: lenght = 1 m) {\n  start a\n  state a = GoTo(target = (d, d)) { when done -> a }\n}\n"
    assert [(c, line, col) for c, _, line, col, _ in diagnostics(text, tmp_path)] == [("E010", 1, 13)]


def test_a_memory_value_read_in_its_own_first_let_is_read_before_set(tmp_path: Path) -> None:
    """`let shots = shots + 1` without a first value said "unknown name `shots`"."""
    text = """tactic t() {
  start a
  state a = GetBall() {
    let shots = shots + 1
    when has_ball -> b
  }
  success state b
}
"""
    assert diagnostics(text, tmp_path) == [(
        "E060", "memory value `shots` may be read before it is set (on entry to `a`)", 4, 17,
        "give it a first value at the top of the tactic (`let shots = ...`), or set it in every state that leads "
        "here")]


def test_a_timeout_of_0_s_is_an_error_with_a_fix(tmp_path: Path) -> None:
    """It passed, and the tactic ended at 0.000 s."""
    text = """tactic t() {
  timeout 0 s -> lost
  start a
  state a = GetBall() { when has_ball -> won }
  success state won
  failure state lost
}
"""
    assert diagnostics(text, tmp_path) == [(
        "E063", "a timeout of 0 s ends the tactic as soon as it starts, in `lost`", 2, 11,
        "give the tactic the time it may take, like `timeout 10 s -> lost`, or remove the timeout")]


def test_done_on_a_sub_tactic_that_never_ends_is_warned_about(tmp_path: Path) -> None:
    text = """tactic mark() {
  start near
  state near = GoTo(target = ball) { after 1 s -> near }
}
tactic t() {
  start a
  state a = mark() { when done -> b }
  state b = GetBall() { when has_ball -> won }
  success state won
}
"""
    assert diagnostics(text, tmp_path) == [(
        "W104", "`done` never holds here: tactic `mark` never ends (none of its success or failure states can be "
        "reached)", 7, 27, "lead a clause of `mark` to a `success state`, or use a condition on the world; write "
        "`stay` if the state should run the tactic for good")]


def test_render_expand_draws_the_tactics_only_a_plays_state_assigns() -> None:
    from tactic_dsl import compile_source
    from tactic_dsl.render import library_graph, play_graph

    lib = compile_source("""tactic fetch() {
  start get
  state get = GetBall() { when has_ball -> got }
  success state got
}
tactic mark() {
  start near
  state near = GoTo(target = ball) { stay }
}
play p() {
  role a = fetch()
  start s
  state s {
    after 2 s -> t
  }
  state t {
    a = mark()
    stay
  }
}
""")
    for g in (play_graph(lib.plays["p"], lib, expand=True), library_graph(lib, [], ["p"], expand=True)):
        assert "cluster_mark" in g.source and "cluster_fetch" in g.source
        assert '"play.p.state.t" -> "mark.__start__"' in g.source  # the dashed edge into its cluster
