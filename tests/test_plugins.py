"""Users' own skills and predicates: registered by a plugin module, known to the checker and run by the
runtime (each case in a fresh interpreter, so the plugin does not leak into the shared registry)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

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
