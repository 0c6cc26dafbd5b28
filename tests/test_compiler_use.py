"""`use` is confined to regular .tactic/.scene files inside the project root and reads a bounded number of bytes.

Each refusal is a diagnostic (E002 / E004 / E005) that never shows the refused file's contents.
"""

from __future__ import annotations

import io
import os
import sys
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path

import pytest

from tactic_dsl import compile_paths
from tactic_dsl.cli import main
from tactic_dsl.loader import MAX_FILE_BYTES, project_root

ROOT = Path(__file__).resolve().parent.parent
SECRET = "tactic_secret_hunter2"
CLEAN = "tactic t() { start a state a = Stop() { when done -> a } }\n"


def run_cli(*argv: str) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        code = main(list(argv))
    return code, out.getvalue(), err.getvalue()


@pytest.fixture
def project(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A project folder (with pyproject.toml) inside tmp_path, and a secret file outside it."""
    proj = tmp_path / "proj"
    proj.mkdir()
    (proj / "pyproject.toml").write_text("")
    (tmp_path / "outside.tactic").write_text(f"{SECRET} is the first line\n")
    monkeypatch.chdir(proj)
    return proj


def codes(text: str, proj: Path, name: str = "main.tactic", **kw: object) -> list[tuple[str, int]]:
    (proj / name).write_text(text)
    res = compile_paths([proj / name], **kw)  # type: ignore[arg-type]
    for d in res.diagnostics:
        assert SECRET not in d.message and SECRET not in (d.help or "")
    assert not any(SECRET in s for s in res.sources.values())
    return [(d.code, d.span.line) for d in res.diagnostics.sorted()]


def test_the_root_is_the_nearest_folder_with_a_marker(project: Path, tmp_path: Path) -> None:
    (project / "sub").mkdir()
    assert project_root(project / "sub" / "x.tactic") == project.resolve()
    assert project_root(project) == project.resolve()
    assert project_root(ROOT / "examples" / "attacker.scene") == ROOT
    assert project_root(tmp_path / "loose.tactic") == project.resolve()  # no marker above: the current folder
    assert project_root(project / "x.tactic", override=tmp_path) == tmp_path.resolve()


def test_the_examples_uses_inside_the_project_keep_working() -> None:
    res = compile_paths([ROOT / "examples" / "attacker.scene"])
    assert res.ok and "attacker" in res.library.tactics


@pytest.mark.parametrize("path", ["/etc/passwd", "/proc/self/environ", "/dev/zero", "../outside.tactic",
                                  "../../../../../../../../etc/shadow", "sub/../../outside.tactic"])
def test_paths_outside_the_root_are_refused_unread(project: Path, path: str) -> None:
    assert codes(f'use "{path}"\n', project) == [("E004", 1)]


def test_an_absolute_path_inside_the_root_is_allowed(project: Path) -> None:
    (project / "lib.tactic").write_text(CLEAN)
    assert codes(f'use "{project / "lib.tactic"}"\n', project) == []


def test_a_symbolic_link_out_of_the_root_is_refused(project: Path, tmp_path: Path) -> None:
    (project / "link.tactic").symlink_to(tmp_path / "outside.tactic")
    (project / "dev.tactic").symlink_to("/dev/zero")
    (project / "lib.tactic").write_text(CLEAN)
    (project / "inside.tactic").symlink_to(project / "lib.tactic")
    assert codes('use "link.tactic"\nuse "dev.tactic"\nuse "inside.tactic"\n', project) == [("E004", 1),
                                                                                          ("E004", 2)]
    code, out, err = run_cli("check", "main.tactic")
    assert code == 1 and "through a symbolic link" in err and SECRET not in err + out


def test_a_symbolic_link_to_another_extension_is_refused(project: Path) -> None:
    (project / "notes.txt").write_text(CLEAN)
    (project / "notes.tactic").symlink_to(project / "notes.txt")
    assert codes('use "notes.tactic"\nuse "notes.txt"\n', project) == [("E005", 1), ("E005", 2)]


def test_a_symbolic_link_in_a_checked_folder_is_held_to_the_rule(project: Path, tmp_path: Path) -> None:
    (project / "lib").mkdir()
    (project / "lib" / "ok.tactic").write_text(CLEAN)
    (project / "lib" / "leak.tactic").symlink_to(tmp_path / "outside.tactic")
    code, out, err = run_cli("check", "lib")
    assert code == 1 and "lib/leak.tactic:1:1: error[E004]" in err and SECRET not in err + out


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs on this system")
def test_a_fifo_does_not_block(project: Path) -> None:
    os.mkfifo(project / "pipe.tactic")  # nobody ever writes to it: opening it for reading would block
    assert codes('use "pipe.tactic"\n', project) == [("E005", 1)]
    code, _, err = run_cli("check", "pipe.tactic")  # named on the command line: same
    assert code == 1 and "not a regular file" in err


def test_a_device_named_on_the_command_line_is_not_read() -> None:
    if not Path("/dev/zero").exists():
        pytest.skip("no /dev/zero")
    code, _, err = run_cli("check", "/dev/zero")
    assert code == 1 and "error[E005]" in err


def test_a_directory_and_a_wrong_extension(project: Path) -> None:
    (project / "d.tactic").mkdir()
    (project / "notes.md").write_text(f"{SECRET}\n")
    assert codes('use "d.tactic"\nuse "notes.md"\nuse ""\n', project) == [("E005", 1), ("E005", 2), ("E005", 3)]


def test_a_file_over_the_size_limit_is_refused(project: Path) -> None:
    with open(project / "big.tactic", "wb") as f:
        f.truncate(MAX_FILE_BYTES + 1)  # sparse: no disk space used
    assert codes('use "big.tactic"\n', project) == [("E002", 1)]
    with open(project / "edge.tactic", "wb") as f:
        f.write(b"#" * MAX_FILE_BYTES)  # exactly the limit: read
    assert codes('use "edge.tactic"\n', project) == []


def test_a_file_that_reports_no_size_is_read_at_most_to_the_limit(project: Path,
                                                                  monkeypatch: pytest.MonkeyPatch) -> None:
    """Like /proc files (size 0): the loop stops after MAX_FILE_BYTES + 1 bytes however much is there."""
    from tactic_dsl import loader

    real_fstat, reads = os.fstat, []

    def fstat(fd: int) -> os.stat_result:
        st = real_fstat(fd)
        return os.stat_result((st.st_mode, st.st_ino, st.st_dev, st.st_nlink, st.st_uid, st.st_gid, 0,
                               int(st.st_atime), int(st.st_mtime), int(st.st_ctime)))

    real_read = os.read

    def read(fd: int, n: int) -> bytes:
        reads.append(n)
        return real_read(fd, n)

    with open(project / "big.tactic", "wb") as f:
        f.truncate(3 * MAX_FILE_BYTES)
    monkeypatch.setattr(loader.os, "fstat", fstat)
    monkeypatch.setattr(loader.os, "read", read)
    assert codes('use "big.tactic"\n', project) == [("E002", 1)]
    assert sum(reads) <= MAX_FILE_BYTES + 1 + (1 << 20) * 2  # main.tactic's own reads included


def test_root_option_widens_and_narrows(project: Path, tmp_path: Path) -> None:
    (tmp_path / "shared.tactic").write_text(CLEAN)
    (project / "main.tactic").write_text('use "../shared.tactic"\n')
    assert run_cli("check", "main.tactic")[0] == 1
    assert run_cli("check", "--root", str(tmp_path), "main.tactic")[0] == 0
    assert run_cli("--root", str(tmp_path), "check", "main.tactic")[0] == 0
    assert compile_paths([project / "main.tactic"], root=tmp_path).ok
    assert run_cli("check", "--root", str(tmp_path / "nope"), "main.tactic")[0] == 2


def test_nothing_of_a_refused_file_reaches_any_output(project: Path, tmp_path: Path) -> None:
    (project / "link.tactic").symlink_to(tmp_path / "outside.tactic")
    (project / "main.tactic").write_text('use "../outside.tactic"\nuse "link.tactic"\nuse "/etc/passwd"\n')
    for fmt in ("text", "json"):
        code, out, err = run_cli("check", "--format", fmt, "main.tactic")
        assert code == 1 and SECRET not in out + err and "root:" not in out + err
    if sys.platform.startswith("linux"):
        os.environ["TACTIC_TEST_SECRET"] = SECRET
        try:
            (project / "env.tactic").write_text('use "/proc/self/environ"\n')
            code, out, err = run_cli("check", "env.tactic")
            assert code == 1 and SECRET not in out + err
        finally:
            del os.environ["TACTIC_TEST_SECRET"]
