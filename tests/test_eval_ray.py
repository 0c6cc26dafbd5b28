"""The Ray executor on a local Ray instance with 2 CPUs: the same results as the local executors, for
`tactic eval` and for the pytest plugin (`--scene-executor ray`). One instance serves the whole module
(starting Ray takes seconds)."""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path

import pytest
from test_eval import CHOOSER, SCENE

from runtime.scenetest.executor import ProcessExecutor, RayExecutor, check_executor_name
from tactic_dsl.cli import main

ray = pytest.importorskip("ray", reason="the Ray executor needs the `scale` extra: pip install -e '.[scale]'")


@pytest.fixture(scope="module")
def ray_instance() -> Iterator[RayExecutor]:
    ex = RayExecutor(workers=2)
    assert ex.workers == 2
    yield ex
    ex.close()
    assert not ray.is_initialized()


@pytest.fixture
def project(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    (tmp_path / "pyproject.toml").write_text("")
    (tmp_path / "chooser.tactic").write_text(CHOOSER)
    (tmp_path / "test_choose.scene").write_text(SCENE)
    monkeypatch.chdir(tmp_path)
    return tmp_path


def test_ray_batches_keep_the_order(ray_instance: RayExecutor) -> None:
    items = list(range(-18, 19))  # a builtin as the work: the test module does not import in Ray's workers
    assert list(ray_instance.map(abs, items)) == [abs(x) for x in items]
    got = dict(ray_instance.completed(abs, items))
    assert got == {i: abs(x) for i, x in enumerate(items)}
    assert len(ray_instance._batches(items)) <= 8  # about 4 tasks per CPU, several seeds each


def test_ray_and_local_give_the_same_counts_over_200_seeds(ray_instance: RayExecutor, project: Path,
                                                          capsys: pytest.CaptureFixture[str]) -> None:
    args = ["eval", "test_choose.scene", "--scene", "choose", "--seeds", "200", "--param", "p=0.3,0.7",
            "--format", "json"]
    assert main([*args, "--executor", "ray"]) == 0
    on_ray = json.loads(capsys.readouterr().out)
    assert main([*args, "--executor", "local", "--workers", "2"]) == 0
    local = json.loads(capsys.readouterr().out)
    assert on_ray["executor"] == "ray" and on_ray["workers"] == 2
    assert on_ray["points"] == local["points"]
    first = on_ray["points"][0]["results"][0]
    assert first["seeds"] == 200 and 0 < first["successes"] < 200
    assert ray.is_initialized()  # an instance it did not start is left running


def test_pytest_plugin_sends_scene_tests_to_ray(ray_instance: RayExecutor, pytester: pytest.Pytester) -> None:
    pytester.makefile(".tactic", chooser=CHOOSER)
    pytester.makefile(".scene", test_choose=SCENE)
    local = pytester.runpytest_inprocess("-p", "no:cacheprovider", "--scene-workers", "2")
    on_ray = pytester.runpytest_inprocess("-p", "no:cacheprovider", "--scene-executor", "ray")
    local.assert_outcomes(passed=2, failed=1)  # `never x(self) < -0.3 m` on seed 0 (goes left)
    on_ray.assert_outcomes(passed=2, failed=1)
    readings = [[line for line in r.outlines if "rate" in line and "CI" in line] for r in (local, on_ray)]
    assert readings[0] == readings[1] and readings[0]


def test_executor_names() -> None:
    assert check_executor_name("ray://10.0.0.5:10001") == "ray://10.0.0.5:10001"
    with pytest.raises(ValueError, match="ray://HOST:PORT"):
        check_executor_name("ray://head")
    ProcessExecutor(1).close()
