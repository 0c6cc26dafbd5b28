"""docs/tutorial.md stays true: every file it shows (a ```tactic block with title="PATH") is written and every
command it shows (the lines of a ```sh block) is run, in the page's order, in an empty folder, with this source
tree's `tactic` and `pytest`; each must exit 0 and leave what the page says it leaves. (The install line in the
page's prose, `pip install -e .`, is the README's first command, which CI runs.)"""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PAGE = ROOT / "docs" / "tutorial.md"
BLOCK = re.compile(r'^```(\w+)([^\n]*)\n(.*?)^```[ \t]*$', re.M | re.S)
HANG = 600  # seconds: a guard against a hung command, never a speed limit


def steps() -> list[tuple[str, str, str]]:
    """('file', path, text) and ('run', command, '') in the page's order."""
    out: list[tuple[str, str, str]] = []
    for lang, info, body in BLOCK.findall(PAGE.read_text(encoding="utf-8")):
        if lang == "tactic":
            m = re.search(r'title="([^"]+)"', info)
            assert m, f"a tactic block without title=\"PATH\": {body[:60]!r}"
            out.append(("file", m.group(1), body))
        elif lang == "sh":
            out += [("run", line.strip(), "") for line in body.splitlines()
                    if line.strip() and not line.lstrip().startswith("#")]
    return out


def test_the_page_shows_what_the_issue_asks_for() -> None:
    runs = " ".join(s[1] for s in steps() if s[0] == "run")
    files = [s[1] for s in steps() if s[0] == "file"]
    for cmd in ("tactic check", "tactic sim", "pytest", "tactic plan", "tactic run", "--sim", "tactic eval",
                "tactic lsp"):
        assert cmd in runs, cmd
    assert any(f.endswith(".tactic") for f in files) and any(Path(f).name.startswith("test_") for f in files)
    text = PAGE.read_text(encoding="utf-8")
    assert "play give_and_go" in text and "expect " in text and "editors/neovim" in text


def test_every_file_and_command_of_the_tutorial_works(tmp_path: Path) -> None:
    bin_dir = tmp_path / ".bin"  # `tactic` and `pytest` of this source tree and interpreter
    bin_dir.mkdir()
    for name, module in (("tactic", "tactic_dsl"), ("pytest", "pytest")):
        shim = bin_dir / name
        shim.write_text(f"#!/bin/sh\nexec {shlex.quote(sys.executable)} -m {module} \"$@\"\n")
        shim.chmod(0o755)
    work = tmp_path / "work"
    work.mkdir()
    env = dict(os.environ, PATH=f"{bin_dir}{os.pathsep}{os.environ.get('PATH', '')}",
               PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    env.pop("PYTEST_ADDOPTS", None)
    outputs: dict[str, str] = {}
    for kind, what, body in steps():
        if kind == "file":
            (work / what).parent.mkdir(parents=True, exist_ok=True)
            (work / what).write_text(body, encoding="utf-8")
            continue
        proc = subprocess.run(["bash", "-c", what], cwd=work, env=env, capture_output=True, text=True,
                              timeout=HANG)
        assert proc.returncode == 0, f"`{what}` exited {proc.returncode}:\n{proc.stdout}\n{proc.stderr}"
        outputs[" ".join(what.split()[:2])] = proc.stdout + proc.stderr
    for made in ("striker.svg", "run.svg", "plan.json", "plan.svg", "run.html", "eval.svg"):
        assert (work / made).stat().st_size > 0, made
    assert "3 passed" in outputs["pytest my_team"]
    assert "open-loop replay reaches the goal" in outputs["tactic plan"]
    assert "goal reached" in outputs["tactic run"]
    assert "shot_speed" in outputs["tactic eval"]
