"""The corpus of broken files: each gives exactly the diagnostics its header announces.

A header line ``# expect: E010 5:12`` (or ``# expect: E003 other.tactic:2:1`` for a diagnostic in another
file, or ``# expect: none``) lists every diagnostic the file must produce, code and line:col. Checked through
the API (``compile_paths``) and through ``tactic check`` in both output formats, with its exit codes.
"""

from __future__ import annotations

import io
import json
import os
import re
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path

import pytest

from tactic_dsl import compile_paths, compile_source
from tactic_dsl.cli import main
from tactic_dsl.diagnostics import CODES, CompileError

CORPUS = Path(__file__).parent / "corpus"
FILES = sorted(CORPUS.glob("*.tactic"))
HEADER = re.compile(r"^# expect: (?:none|(?P<code>[EW]\d{3}) (?:(?P<file>[\w./-]+):)?(?P<line>\d+):(?P<col>\d+))\s*$")

Expected = set[tuple[str, str, int, int]]


def expected(path: Path) -> Expected:
    out: Expected = set()
    for line in path.read_bytes().decode("latin-1").splitlines():
        m = HEADER.match(line)
        if m and m.group("code"):
            out.add((m.group("code"), m.group("file") or path.name, int(m.group("line")), int(m.group("col"))))
    return out


def run_cli(*argv: str) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        code = main(list(argv))
    return code, out.getvalue(), err.getvalue()


@pytest.fixture(autouse=True)
def _in_corpus(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(CORPUS)  # diagnostics name files relative to the working directory


def test_corpus_has_a_file_for_every_check() -> None:
    announced = {code for p in FILES for code, *_ in expected(p)}
    missing = set(CODES) - announced
    assert not missing, f"no corpus file exercises {sorted(missing)}"
    assert all(HEADER.match(p.read_bytes().decode("latin-1").splitlines()[0]) for p in FILES if p.stat().st_size)


@pytest.mark.parametrize("path", FILES, ids=[p.stem for p in FILES])
def test_api_reports_exactly_the_expected_diagnostics(path: Path) -> None:
    res = compile_paths([path.name])
    got = {(d.code, d.span.file, d.span.line, d.span.column) for d in res.diagnostics}
    assert got == expected(path)
    for d in res.diagnostics:
        assert d.severity == ("error" if d.code.startswith("E") else "warning")
        assert d.message and d.code in CODES


@pytest.mark.parametrize("path", FILES, ids=[p.stem for p in FILES])
def test_cli_text_and_exit_codes(path: Path) -> None:
    exp = expected(path)
    has_errors = any(c.startswith("E") for c, *_ in exp)
    code, out, err = run_cli("check", path.name)
    assert code == (1 if has_errors else 0)
    for c, file, line, col in exp:
        sev = "error" if c.startswith("E") else "warning"
        assert f"{file}:{line}:{col}: {sev}[{c}]" in err
    assert "Traceback" not in err
    strict, _, _ = run_cli("check", "--strict", path.name)
    assert strict == (1 if exp else 0)


@pytest.mark.parametrize("path", FILES, ids=[p.stem for p in FILES])
def test_cli_json(path: Path) -> None:
    code, out, err = run_cli("check", "--format", "json", path.name)
    doc = json.loads(out)
    got = {(d["code"], d["file"], d["line"], d["column"]) for d in doc["diagnostics"]}
    exp = expected(path)
    assert got == exp
    assert doc["errors"] == sum(1 for c, *_ in exp if c.startswith("E"))
    assert doc["warnings"] == sum(1 for c, *_ in exp if c.startswith("W"))
    assert code == (1 if doc["errors"] else 0)
    for d in doc["diagnostics"]:
        assert set(d) >= {"severity", "code", "message", "help", "file", "line", "column", "end_line", "end_column"}
    _, out, _ = run_cli("check", "--format", "json", "--strict", path.name)
    assert json.loads(out)["errors"] == len(exp)


def test_text_output_shows_source_line_caret_and_help() -> None:
    code, _, err = run_cli("check", "unknown_predicate.tactic")
    assert code == 1
    lines = err.splitlines()
    i = lines.index("unknown_predicate.tactic:5:30: error[E010]: unknown name `has_bal`")
    assert lines[i + 1] == "5 |   state a = GetBall() { when has_bal -> a }"
    assert lines[i + 2] == " " * 33 + "^" * len("has_bal")
    assert lines[i + 3] == "  help: did you mean `has_ball`?"
    assert "1 error(s), 0 warning(s)" in err


def test_every_problem_of_a_run_is_reported() -> None:
    res = compile_paths(FILES)
    files_with_problems = {d.span.file for d in res.diagnostics}
    assert len(files_with_problems) >= len([p for p in FILES if expected(p)]) - 1


def test_checking_a_folder_and_usage_errors(tmp_path: Path) -> None:
    assert run_cli("check", str(Path(__file__).parent.parent / "tactics"))[0] == 0
    assert run_cli("check", "--strict", str(Path(__file__).parent.parent / "tactics"))[0] == 0
    assert run_cli("check", "no_such_file.tactic")[0] == 2
    empty = tmp_path / "empty"
    empty.mkdir()
    code, out, err = run_cli("check", str(empty))
    assert code == 2 and "no .tactic or .scene files" in err
    code, out, _ = run_cli("check", "--format", "json", str(empty))
    assert code == 2 and json.loads(out)["diagnostics"] == []
    with pytest.raises(SystemExit) as e, redirect_stderr(io.StringIO()):
        main(["check"])
    assert e.value.code == 2
    with pytest.raises(SystemExit) as e, redirect_stderr(io.StringIO()):
        main(["check", "--format", "xml", "empty.tactic"])
    assert e.value.code == 2
    assert run_cli()[0] == 2


def test_folder_with_broken_files_is_checked_recursively(tmp_path: Path) -> None:
    (tmp_path / "sub").mkdir()
    (tmp_path / "ok.tactic").write_text("tactic t() { start a state a = Stop() { when done -> a } }\n")
    (tmp_path / "sub" / "bad.tactic").write_text("tactic u() { start a state a = Stop() { when done -> b } }\n")
    code, out, _ = run_cli("check", "--format", "json", str(tmp_path))
    assert code == 1
    assert [d["code"] for d in json.loads(out)["diagnostics"]] == ["E010"]


def test_unreadable_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A file the user may not read (simulated: tests may run as root, who reads everything)."""
    locked = tmp_path / "locked.tactic"
    locked.write_text("tactic t() { start a state a = Stop() { when done -> a } }\n")
    (tmp_path / "main.tactic").write_text('use "locked.tactic"\n')
    real = os.open

    def os_open(path: str | os.PathLike[str], flags: int, *args: int) -> int:
        if Path(path).name == "locked.tactic":
            raise PermissionError(13, "Permission denied")
        return real(path, flags, *args)

    monkeypatch.setattr(os, "open", os_open)
    monkeypatch.chdir(tmp_path)
    res = compile_paths(["main.tactic"])
    assert [(d.code, d.span.file, d.span.line, d.span.column) for d in res.diagnostics] == [
        ("E002", "main.tactic", 1, 1)]
    assert "Permission denied" in res.diagnostics.items[0].message
    code, _, err = run_cli("check", "locked.tactic")
    assert code == 1 and "locked.tactic:1:1: error[E002]: cannot read `locked.tactic`: Permission denied" in err
    if os.geteuid() != 0:  # the real thing, where permissions apply
        monkeypatch.undo()
        locked.chmod(0)
        try:
            assert compile_paths([locked]).diagnostics.items[0].code == "E002"
        finally:
            locked.chmod(0o644)


def test_a_directory_given_as_a_file(tmp_path: Path) -> None:
    with pytest.raises(CompileError):
        compile_source('use "x"\n')
    res = compile_paths([tmp_path])  # a folder without tactic files: nothing to report
    assert res.ok and not res.sources
    from tactic_dsl.compiler import compile_file

    (tmp_path / "d.tactic").mkdir()
    with pytest.raises(CompileError) as e:
        compile_file(tmp_path / "d.tactic" / ".." / "d.tactic")
    assert [d.code for d in e.value.diagnostics] == ["E005"]


def test_nesting_too_deep_is_a_diagnostic() -> None:
    for text in ("tactic t() { start a state a = Stop() { when " + "not " * 10_000 + "has_ball -> a } }",
                 "tactic t() { start a state a = Wait(duration = 1 s" + " / 2 * 2" * 3_000 + ") }",
                 "tactic t() { start a state a = Wait(duration = " + "-" * 10_000 + "1 s) }"):
        with pytest.raises(CompileError) as e:
            compile_source(text)
        assert [d.code for d in e.value.diagnostics] == ["E001"]
        assert "nested too deeply" in e.value.diagnostics.items[0].message
