"""Users' own skills and predicates: registered by a plugin module, known to the checker and run by the
runtime (each case in a fresh interpreter, so the plugin does not leak into the shared registry)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from runtime.core import native_module

ROOT = Path(__file__).resolve().parent.parent
PLUGINS = ROOT / "docs" / "plugin-example"


def tactic(*args: str) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(PLUGINS), str(ROOT)]))
    return subprocess.run([sys.executable, "-m", "tactic_dsl", *args], capture_output=True, text=True,
                          env=env, cwd=ROOT, timeout=120)


def test_without_the_plugin_its_names_are_unknown():
    r = tactic("check", "docs/plugin-example/spin.tactic")
    assert r.returncode == 1
    assert "unknown skill `Spin`" in r.stderr and "unknown function `ball_far`" in r.stderr
    assert "Traceback" not in r.stderr


def test_the_plugin_is_checked_against_and_runs():
    r = tactic("--plugin", "spin_plugin", "check", "--strict", "docs/plugin-example/spin.tactic")
    assert r.returncode == 0, r.stderr
    r = tactic("--plugin", "spin_plugin", "sim", "docs/plugin-example/spin.tactic", "--seconds", "4")
    assert r.returncode == 0, r.stderr
    assert "spin" in r.stdout and "chase" in r.stdout  # the plugin skill finished and its predicate held


def test_a_plugin_that_cannot_be_imported_is_a_usage_error():
    r = tactic("--plugin", "no_such_plugin_module", "check", "docs/plugin-example/spin.tactic")
    assert r.returncode == 2
    assert "cannot import plugin `no_such_plugin_module`" in r.stderr and "Traceback" not in r.stderr


BAD_PLUGIN = '''
from runtime.world.types import RobotAction
from tactic_dsl import Param, skill

@skill("Bad", params=[Param("speed", "number", default="1", doc="unused")])
class Bad:
    """Fails on its third tick."""
    def enter(self, ctx, args):
        return 0
    def tick(self, ctx, args, n):
        if n >= 2:
            raise ZeroDivisionError("my plugin divided by zero")
        return RobotAction(), n + 1, True
'''
BAD_TACTIC = """tactic t() {
  start s
  state s = Bad() { when done -> s }
}
scene sc {
  ball at (2 m, 0 m)
  robot 0 at (0 m, 0 m) runs t()
  duration 2 s
}
"""


@pytest.mark.parametrize("core", ["python", pytest.param("native", marks=pytest.mark.skipif(
    native_module() is None, reason="the native core is not built"))])
@pytest.mark.parametrize("command", [["sim"], ["plan", "--goal", "has_ball"], ["run", "--sim", "--seconds", "1"]])
def test_an_error_in_a_plugin_is_reported_with_its_own_lines_not_a_traceback(tmp_path, core, command):
    """A plugin's bug is the user's: exit 1 and the plugin's file:line, not the tool's traceback (both cores)."""
    (tmp_path / "bad_plugin.py").write_text(BAD_PLUGIN)
    (tmp_path / "bad.tactic").write_text(BAD_TACTIC)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(tmp_path), str(ROOT)]))
    r = subprocess.run([sys.executable, "-m", "tactic_dsl", "--core", core, "--plugin", "bad_plugin", command[0],
                        str(tmp_path / "bad.tactic"), *command[1:]], capture_output=True, text=True, env=env,
                       cwd=ROOT, timeout=120)
    assert r.returncode == 1, r.stderr
    assert "plugin code raised ZeroDivisionError: my plugin divided by zero" in r.stderr
    assert f"{tmp_path / 'bad_plugin.py'}:12, in tick" in r.stderr and "Traceback" not in r.stderr
