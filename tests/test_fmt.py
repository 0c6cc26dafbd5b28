"""`tactic fmt`: one canonical layout, idempotent, comments kept, the compiled model unchanged.

Checked over the library and examples (already in the layout: respaced copies come back to the same text), the
corpus's files that parse, and programs generated from the grammar (tests/tactic_strategies.py).
"""

from __future__ import annotations

import io
import json
import re
import shutil
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from tactic_strategies import files, mutated

from tactic_dsl import compile_paths, compile_source
from tactic_dsl.cli import main
from tactic_dsl.diagnostics import CompileError
from tactic_dsl.fmt import FormatError, format_text

ROOT = Path(__file__).resolve().parent.parent
LIBRARY = sorted([*(ROOT / "tactics").glob("*.tactic"), *(ROOT / "tactics").glob("*.scene"),
                  *(ROOT / "examples").glob("*.scene")])
CORPUS = sorted((ROOT / "tests" / "corpus").rglob("*.tactic"))
FAST = settings(deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much,
                                                      HealthCheck.data_too_large])


def run_cli(*argv: str) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        code = main(list(argv))
    return code, out.getvalue(), err.getvalue()


def without_positions(value: Any) -> Any:
    """The compiled model with lines and file names dropped, and the condition texts without their spacing."""
    if isinstance(value, dict):
        return {k: (re.sub(r"\s+", "", v) if k == "text" and isinstance(v, str) else without_positions(v))
                for k, v in value.items() if k not in ("line", "file", "files")}
    if isinstance(value, list):
        return [without_positions(v) for v in value]
    return value


def compiled(text: str) -> tuple[Any, list[str]]:
    try:
        return without_positions(compile_source(text, "f.tactic").model_dump()), []
    except CompileError as e:
        return None, sorted(d.code for d in e.diagnostics.items)


def parses(text: str) -> bool:
    try:
        format_text(text)
    except FormatError:
        return False
    return True


def respaced(text: str, seed: int) -> str:
    """The text with the spaces between its tokens changed (more, fewer where a token ends), comments kept."""
    rng = np.random.default_rng(seed)
    out = []
    for line in text.split("\n"):
        code, sep, comment = line.partition("#") if '"' not in line else (line, "", "")
        parts = re.split(r"( +)", code)
        for i, p in enumerate(parts):
            if p.startswith(" ") and i > 0:
                before, after = parts[i - 1][-1:], parts[i + 1][:1] if i + 1 < len(parts) else ""
                tight_ok = not (re.match(r"\w", before) and re.match(r"\w", after)) and before not in ".<>=!-" \
                    and not (before.isdigit() and after.isalpha()) and after not in ">=-"
                parts[i] = " " * int(rng.integers(0 if tight_ok else 1, 4))
        out.append("".join(parts) + sep + comment)
    return "\n".join(out)


@pytest.mark.parametrize("path", LIBRARY, ids=[p.name for p in LIBRARY])
def test_the_library_is_in_the_layout_and_respaced_copies_come_back(path: Path) -> None:
    text = path.read_text(encoding="utf-8")
    assert format_text(text) == text, f"{path.name} is not formatted: run `tactic fmt {path}`"
    for seed in range(3):
        messy = respaced(text, seed)
        assert format_text(messy) == text


def test_formatting_the_library_compiles_to_the_same_model(tmp_path: Path) -> None:
    for folder in ("tactics", "examples"):
        shutil.copytree(ROOT / folder, tmp_path / folder)
    (tmp_path / "pyproject.toml").write_text("")
    for p in sorted(tmp_path.rglob("*.tactic")) + sorted(tmp_path.rglob("*.scene")):
        p.write_text(respaced(p.read_text(encoding="utf-8"), 7), encoding="utf-8")
    before = compile_paths([tmp_path / "tactics", tmp_path / "examples"], root=tmp_path)
    assert before.ok, [d.message for d in before.diagnostics.errors]
    code, out, err = run_cli("fmt", str(tmp_path / "tactics"), str(tmp_path / "examples"))
    assert code == 0, err
    assert "reformatted" in out
    after = compile_paths([tmp_path / "tactics", tmp_path / "examples"], root=tmp_path)
    assert without_positions(after.library.model_dump()) == without_positions(before.library.model_dump())
    for p in sorted(tmp_path.rglob("*.scene")):
        assert p.read_text(encoding="utf-8") == (ROOT / p.relative_to(tmp_path)).read_text(encoding="utf-8")


@pytest.mark.parametrize("path", CORPUS, ids=[p.name for p in CORPUS])
def test_corpus_files_that_parse_format_idempotently_to_the_same_model(path: Path) -> None:
    text = path.read_bytes().decode("utf-8", errors="replace")
    if not parses(text):
        return  # the syntax-error files: fmt refuses them (test_fmt_refuses_a_file_that_does_not_parse)
    once = format_text(text)
    assert format_text(once) == once
    assert compiled(once) == compiled(text)


@settings(FAST, max_examples=150)
@given(files)
def test_generated_programs_format_idempotently_to_the_same_model(text: str) -> None:
    if not parses(text):
        return
    once = format_text(text)
    assert format_text(once) == once
    assert compiled(once) == compiled(text)


@settings(FAST, max_examples=100)
@given(mutated("\n\n".join(p.read_text(encoding="utf-8") for p in LIBRARY[:3])))
def test_broken_library_text_formats_or_is_refused(text: str) -> None:
    if not parses(text):
        return
    once = format_text(text)
    assert format_text(once) == once
    assert compiled(once) == compiled(text)


def test_comments_stay_where_they_were() -> None:
    text = """# header


use "a.tactic"
use "b.tactic"
tactic   t( p : number=1,   q: speed = 2m/s ) {   # trailing on tactic
  start a
  // own line before state


  state a = GetBall( ) { when has_ball->b   # after clause
    # before otherwise
    otherwise : 0.5->a , 0.5 -> b
    # last in block
  }
  state b = Kick(target = opponent_goal, # mid comment
     speed = -q) {}
  success   state won
}
skill Fast = GoTo(speed=3 m/s)
skill Slow = GoTo(speed=1 m/s)
play pl() {
}
# trailing file comment
"""
    assert format_text(text) == """# header

use "a.tactic"
use "b.tactic"

tactic t(p: number = 1, q: speed = 2 m/s) {  # trailing on tactic
  start a
  // own line before state

  state a = GetBall() {
    when has_ball -> b  # after clause
    # before otherwise
    otherwise: 0.5 -> a, 0.5 -> b
    # last in block
  }
  state b = Kick(target = opponent_goal,  # mid comment
      speed = -q) {}
  success state won
}

skill Fast = GoTo(speed = 3 m/s)
skill Slow = GoTo(speed = 1 m/s)

play pl() {}
# trailing file comment
"""


def test_long_lines_break_at_the_least_nested_place() -> None:
    text = ("tactic t() {\n  start a\n  state a = Block(threat = ball, guard = ball_crossing(own_goal_mouth), "
            "distance = 0.5 m, speed = 3 m/s) {\n    when distance(ball, self) < 1 m and ball_in(own_half) and "
            "distance(ball, own_goal) > 2 m and has_ball -> a\n  }\n}\n")
    assert format_text(text) == """tactic t() {
  start a
  state a = Block(threat = ball, guard = ball_crossing(own_goal_mouth), distance = 0.5 m,
      speed = 3 m/s) {
    when distance(ball, self) < 1 m and ball_in(own_half) and distance(ball, own_goal) > 2 m
        and has_ball -> a
  }
}
"""


def test_fmt_check_lists_the_files_that_would_change_and_writes_nothing(tmp_path: Path) -> None:
    good = tmp_path / "good.tactic"
    good.write_text("tactic t() {\n  start a\n  state a = GetBall()\n}\n")
    bad = tmp_path / "bad.tactic"
    bad.write_text("tactic t(){start a\nstate a=GetBall()}")
    code, out, err = run_cli("fmt", "--check", str(tmp_path))
    assert code == 1
    assert out.strip() == f"would reformat {bad}" and "1 of 2 file(s) would be reformatted" in err
    assert bad.read_text() == "tactic t(){start a\nstate a=GetBall()}"
    code, out, _ = run_cli("fmt", "--check", "--format", "json", str(tmp_path))
    assert code == 1 and json.loads(out)["would_change"] == [str(bad)]
    code, out, _ = run_cli("fmt", str(tmp_path))
    assert code == 0 and out.strip() == f"reformatted {bad}"
    assert bad.read_text() == good.read_text()
    assert run_cli("fmt", "--check", str(tmp_path))[0] == 0


def test_fmt_refuses_a_file_that_does_not_parse(tmp_path: Path) -> None:
    broken = tmp_path / "broken.tactic"
    broken.write_text("tactic t() {\n  state a = GetBall(\n}\n")
    code, out, err = run_cli("fmt", str(broken))
    assert code == 1 and out == ""
    assert f"{broken}:3:1: error[E001]" in err and "Traceback" not in err
    assert broken.read_text() == "tactic t() {\n  state a = GetBall(\n}\n"


def test_fmt_usage_errors() -> None:
    assert run_cli("fmt", "does/not/exist.tactic")[0] == 2
    with pytest.raises(SystemExit) as e:
        run_cli("fmt")
    assert e.value.code == 2


def test_fmt_filters_stdin_to_stdout(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr("sys.stdin", io.StringIO("tactic t(){start a\nstate a=GetBall()}"))
    code, out, _ = run_cli("fmt", "-")
    assert code == 0 and out == "tactic t() {\n  start a\n  state a = GetBall()\n}\n"
    monkeypatch.setattr("sys.stdin", io.StringIO("tactic t() {"))
    code, out, err = run_cli("fmt", "-")
    assert code == 1 and out == "" and "<stdin>:1:13: error[E001]" in err
