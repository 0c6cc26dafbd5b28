"""benchmarks/planning_quality.py: the rule for a new default (worse only when the 95% intervals do not overlap),
its configurations, and one tiny run with --save / --load / --compare."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "benchmarks"))
import planning_quality as pq  # noqa: E402


def test_worse_means_the_intervals_do_not_overlap():
    base = pq.Cell(solved=14, runs=20)  # 70 % [0.48, 0.85]
    assert pq.worse(base, pq.Cell(solved=1, runs=20))  # 5 % [0.01, 0.24]
    assert not pq.worse(base, pq.Cell(solved=9, runs=20))  # 45 % [0.26, 0.66]: overlaps
    assert not pq.worse(pq.Cell(solved=1, runs=20), base)  # better is never worse


def test_configurations_by_name_and_by_options():
    assert pq.parse_config("bgt-plain") == ("bgt-plain", "bgt", {"continuation": "busy", "decision_frames": None})
    assert pq.parse_config("c=bgt:widening=0.6,decision_frames=30") == (
        "c", "bgt", {"widening": 0.6, "decision_frames": 30.0})
    with pytest.raises(SystemExit, match="unknown configuration"):
        pq.parse_config("nope")


def test_a_tiny_run_saves_loads_and_compares(tmp_path, capsys):
    out = tmp_path / "q.json"
    argv = ["--seeds", "1", "--budget", "0.01", "--scene", "penalty", "--config", "bgt", "--save", str(out)]
    assert pq.main(argv) == 0
    data = json.loads(out.read_text())
    cell = data["results"]["bgt"]["penalty"]["0.01 s"]
    assert cell["runs"] == 1 and cell["errors"] == []
    assert pq.main(["--load", str(out), "--compare", "bgt", "bgt"]) == 0
    assert "no worse than bgt on any scene" in capsys.readouterr().out
