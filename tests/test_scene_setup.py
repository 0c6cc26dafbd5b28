"""Scenes whose tactics get arguments that break their probabilities fail with a clear message."""

from __future__ import annotations

from pathlib import Path

import pytest

from runtime.scene import SceneError, build_scene
from tactic_dsl import compile_paths
from tactic_dsl.cli import main

TACTICS = Path(__file__).resolve().parent.parent / "tactics"


def scene_file(tmp_path: Path, args: str) -> Path:
    f = tmp_path / "s.scene"
    f.write_text(f'use "{TACTICS / "attacker.tactic"}"\n'
                 f"scene s {{ ball at (1 m, 0 m) robot 0 at (0 m, 0 m) runs attacker({args}) goal has_ball }}\n")
    return f


@pytest.mark.parametrize("p", ["1.5", "-0.2"])
def test_a_probability_parameter_out_of_range_is_refused_when_the_scene_is_set_up(tmp_path, p):
    res = compile_paths([scene_file(tmp_path, f"p_goal = {p}")])
    assert res.ok  # the value is legal for a number parameter; its use as a probability is checked on binding
    with pytest.raises(SceneError, match=r"state `get_ball`: the probabilities .* must be in \[0, 1\] and sum to 1"):
        build_scene(res.library.scenes["s"], res.library)


def test_the_commands_report_it_without_a_traceback(tmp_path, capsys):
    f = str(scene_file(tmp_path, "p_goal = 1.5"))
    for cmd in (["sim", f, "--seconds", "0.2"], ["plan", f, "--iterations", "10"]):
        assert main(cmd) == 1
        err = capsys.readouterr().err
        assert "probabilities 1.5, -0.5" in err and "Traceback" not in err


def test_a_legal_probability_argument_runs(tmp_path):
    res = compile_paths([scene_file(tmp_path, "p_goal = 1")])
    build_scene(res.library.scenes["s"], res.library)
