"""No input whatsoever produces a traceback: the compiler only ever answers with diagnostics.

``compile_source`` returns a library or raises ``CompileError``; ``compile_paths`` never raises; ``tactic
check`` exits 0 or 1 and prints no traceback. Inputs: random bytes and text, text generated from the
grammar, library files with tokens deleted/inserted/swapped, and the extremes (a 1 MB line, 10,000 nested
parentheses, NUL bytes, an empty file, a directory).
"""

from __future__ import annotations

import io
import itertools
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from tactic_strategies import files, mutated

from tactic_dsl import compile_paths, compile_source
from tactic_dsl.cli import main
from tactic_dsl.diagnostics import CODES, CompileError, render_all

LIBRARY = sorted((Path(__file__).parent.parent / "tactics").glob("*.tactic"))
LIBRARY_TEXT = {p.name: p.read_text(encoding="utf-8") for p in LIBRARY}
FAST = settings(deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture,
                                                      HealthCheck.filter_too_much, HealthCheck.data_too_large])


def only_diagnostics(text: str, file: str = "fuzz.tactic") -> None:
    """compile_source either compiles or raises CompileError whose diagnostics render."""
    try:
        compile_source(text, file)
    except CompileError as e:
        assert e.diagnostics.errors, "CompileError without an error"
        for d in e.diagnostics:
            assert d.code in CODES and d.span.line >= 1 and d.span.column >= 1
        render_all(e.diagnostics.sorted(), e.sources)
        str(e)


_counter = itertools.count()


def check_file(tmp: Path, data: bytes) -> None:
    path = tmp / f"f{next(_counter)}.tactic"
    path.write_bytes(data)
    res = compile_paths([path])  # must not raise
    render_all(res.diagnostics.sorted(), res.sources)
    for d in res.diagnostics:
        assert d.code in CODES


@settings(FAST, max_examples=150)
@given(st.binary(max_size=400))
def test_random_bytes(tmp_path_factory: pytest.TempPathFactory, data: bytes) -> None:
    check_file(tmp_path_factory.getbasetemp(), data)


@settings(FAST, max_examples=150)
@given(st.text(max_size=300))
def test_random_text(text: str) -> None:
    only_diagnostics(text)


@settings(FAST, max_examples=150)
@given(st.text(alphabet="tactic state start when after otherwise -> : , ( ) { } ~ = 1 m/s 0.5 done not and or\n#",
               max_size=200))
def test_random_text_of_the_language_alphabet(text: str) -> None:
    only_diagnostics(text)


@settings(FAST, max_examples=250)
@given(files)
def test_text_generated_from_the_grammar(text: str) -> None:
    only_diagnostics(text)


@settings(FAST, max_examples=200)
@given(st.data())
def test_generated_then_mutated(data: st.DataObject) -> None:
    only_diagnostics(data.draw(mutated(data.draw(files))))


@settings(FAST, max_examples=300)
@given(st.sampled_from(sorted(LIBRARY_TEXT)), st.data())
def test_library_files_mutated(name: str, data: st.DataObject) -> None:
    only_diagnostics(data.draw(mutated(LIBRARY_TEXT[name])), name)


@settings(FAST, max_examples=25)
@given(st.one_of(files, st.sampled_from(sorted(LIBRARY_TEXT)).flatmap(lambda n: mutated(LIBRARY_TEXT[n])),
                 st.binary(max_size=200).map(lambda b: b.decode("latin-1"))))
def test_cli_check_exits_0_or_1(tmp_path_factory: pytest.TempPathFactory, text: str) -> None:
    path = tmp_path_factory.getbasetemp() / f"cli{next(_counter)}.tactic"
    path.write_bytes(text.encode("utf-8", "surrogatepass"))
    for argv in (["check", str(path)], ["check", "--format", "json", "--strict", str(path)]):
        out, err = io.StringIO(), io.StringIO()
        with redirect_stdout(out), redirect_stderr(err):
            code = main(argv)
        assert code in (0, 1)
        assert "Traceback" not in err.getvalue()


# ---- the extremes ------------------------------------------------------------------------------

EXTREMES = {
    "empty": "",
    "only_whitespace": " \n\t\r\n\f",
    "only_comment": "# nothing here",
    "one_mb_line": "tactic t() { start a state a = Stop() { when " + "has_ball and " * 80_000 + "has_ball -> a } }",
    "one_mb_junk": "x" * 1_000_000,
    "one_mb_name": "tactic t() { start a state " + "a" * 1_000_000 + " = Stop() { when done -> a } }",
    "one_mb_number": "tactic t(p: number = " + "9" * 1_000_000 + ") { start a state a = Stop() }",
    "nested_parentheses": "tactic t() { start a state a = Wait(duration = " + "(" * 10_000 + "1 s" + ")" * 10_000
                          + ") { when done -> a } }",
    "unclosed_parentheses": "tactic t() { start a state a = Wait(duration = " + "(" * 10_000,
    "nested_points": "tactic t() { start a state a = GoTo(target = " + "(" * 5_000 + "1 m" + ", 1 m)" * 5_000 + ") }",
    "nested_calls": "tactic t() { start a state a = GoTo(target = " + "x(" * 5_000 + "ball" + ")" * 5_000 + ") }",
    "nested_braces": "{" * 10_000,
    "nul": "tactic t() {\x00}",
    "nul_only": "\x00" * 100,
    "bom": "\ufefftactic t() { start a state a = Stop() { when done -> a } }",
    "surrogate_like": "tactic t\udcff() {}",
    "control_chars": "tactic t() {\x01\x02\x1b[31m}",
    "huge_int": "scene s { robot " + "9" * 5000 + " at (0 m, 0 m) }",
    "many_states": "tactic t() { start s0 " + " ".join(f"state s{i} = Stop() {{ when done -> s{i + 1} }}"
                                                      for i in range(2000)) + " success state s2000 }",
}


@pytest.mark.parametrize("name", sorted(EXTREMES))
def test_extreme_inputs(name: str, tmp_path: Path) -> None:
    text = EXTREMES[name]
    if len(text) < 500_000:  # the 1 MB ones take seconds each: through one entry point only
        only_diagnostics(text)
    check_file(tmp_path, text.encode("utf-8", "surrogatepass"))


def test_a_directory_and_a_missing_path(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)  # the project root (no pyproject.toml or .git above tmp_path)
    (tmp_path / "dir.tactic").mkdir()
    res = compile_paths([tmp_path / "dir.tactic"])
    assert res.ok  # a folder is searched: this one holds no files
    res = compile_paths([tmp_path / "missing.tactic"])
    assert [d.code for d in res.diagnostics] == ["E002"]
    (tmp_path / "u.tactic").write_text('use "dir.tactic"\nuse "http://example.com/x.tactic"\n')
    res = compile_paths([tmp_path / "u.tactic"])  # a URL is only ever a (missing) relative path
    assert [(d.code, d.span.line) for d in res.diagnostics.sorted()] == [("E005", 1), ("E002", 2)]
