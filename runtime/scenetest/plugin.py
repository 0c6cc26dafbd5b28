"""pytest plugin: scene test files (``test_*.scene``) become tests, one per expectation.

Registered through the ``pytest11`` entry point (``tactic_scenes``). A file ``tactics/test_attacker.scene``
with scene ``attacker_scores`` and an ``expect`` at line 12 gives the test
``tactics/test_attacker.scene::attacker_scores::line12-eventually``. A file with errors is reported as a
collection error showing the compiler's diagnostics (file:line:col, caret, help), with no traceback.

The first scene test to run hands the seeds of every selected scene test to the executor (a process
pool on the local cores by default), so the pool works ahead while results are read in order.

Options: ``--scene-workers N`` (0: run seeds in the pytest process), ``--scene-executor local|ray|ray://HOST:PORT``
(where seeds run: the local process pool, a local Ray instance or a Ray cluster), ``--scene-report-dir DIR``
(where pictures of failing rollouts go; default ``.tactic-test-reports`` under the rootdir). Ctrl-C stops
the workers at once and pytest exits with code 2 (interrupted).

For tests written in Python, the ``scene_runner`` fixture gives the session's ``SceneRunner``::

    def test_keeper(scene_runner):
        scene_runner.run("test_goalkeeper.scene", "keeper_saves", line=9).assert_passed()
"""

from __future__ import annotations

import importlib.util
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from tactic_dsl import compile_paths
from tactic_dsl import model as m
from tactic_dsl.diagnostics import render_all

from .executor import SCALE_HINT, ExecutorUnavailable, check_executor_name
from .judge import describe
from .runner import DEFAULT_REPORT_DIR, ExpectationResult, Progress, SceneRunner

_RUNNER = pytest.StashKey[SceneRunner]()
_RESULTS = pytest.StashKey[list[tuple[str, ExpectationResult]]]()
_PREFETCHED = pytest.StashKey[bool]()


def pytest_addoption(parser: pytest.Parser) -> None:
    group = parser.getgroup("tactic-scenes", "scene tests of tactics (test_*.scene)")
    group.addoption("--scene-workers", type=int, default=None, metavar="N",
                    help="processes running scene seeds (default: one per local core; 0: in the pytest process)")
    group.addoption("--scene-executor", default="local", metavar="local|ray|ray://HOST:PORT",
                    help="where scene seeds run: local processes (default), a local Ray instance (`ray`, needs the "
                         "`scale` extra) or a running Ray cluster (`ray://HOST:PORT`)")
    group.addoption("--scene-report-dir", default=None, metavar="DIR",
                    help=f"where pictures of failing rollouts are written (default: {DEFAULT_REPORT_DIR} under the "
                         "rootdir)")


def pytest_configure(config: pytest.Config) -> None:
    config.stash[_RESULTS] = []
    config.stash[_PREFETCHED] = False
    kind = config.getoption("scene_executor", "local")
    try:
        check_executor_name(kind)
    except ValueError as e:
        raise pytest.UsageError(f"--scene-executor: {e}") from None
    if kind != "local" and importlib.util.find_spec("ray") is None:
        raise pytest.UsageError(f"--scene-executor {kind}: Ray is not installed; {SCALE_HINT}")
    _CONFIGS.append(config)


_CONFIGS: list[pytest.Config] = []  # the configured sessions (one, except under pytester in-process runs)


def pytest_keyboard_interrupt(excinfo: pytest.ExceptionInfo[BaseException]) -> None:
    """Ctrl-C: stop the scene workers now (pytest then reports the interruption and exits with code 2)."""
    for config in _CONFIGS:
        runner = config.stash.get(_RUNNER, None)
        if runner is not None:
            runner.abort()


def _runner(config: pytest.Config) -> SceneRunner:
    if _RUNNER not in config.stash:
        workers = config.getoption("scene_workers", None)
        report = config.getoption("scene_report_dir", None)
        report_dir = Path(report) if report else Path(config.rootpath) / DEFAULT_REPORT_DIR
        verbose = config.getoption("verbose", 0) > 0
        capman = config.pluginmanager.getplugin("capturemanager")
        guard = capman.global_and_fixture_disabled if capman is not None else None
        config.stash[_RUNNER] = SceneRunner(workers=workers, report_dir=report_dir,
                                            progress=Progress(verbose=verbose, guard=guard),
                                            base_dir=config.invocation_params.dir,
                                            executor_kind=config.getoption("scene_executor", "local"))
    return config.stash[_RUNNER]


def pytest_unconfigure(config: pytest.Config) -> None:
    if config in _CONFIGS:
        _CONFIGS.remove(config)
    runner = config.stash.get(_RUNNER, None)
    if runner is not None:
        runner.close()
        del config.stash[_RUNNER]


def pytest_collect_file(file_path: Path, parent: pytest.Collector) -> pytest.Collector | None:
    if file_path.suffix == ".scene" and file_path.name.startswith("test_"):
        return SceneFile.from_parent(parent, path=file_path)
    return None


class SceneFileError(Exception):
    """The scene file does not compile: the message is the rendered diagnostics."""


class SceneFile(pytest.File):
    def collect(self) -> Iterator[pytest.Item | pytest.Collector]:
        res = compile_paths([self.path])
        if not res.ok:
            raise SceneFileError(render_all(res.diagnostics.sorted(), res.sources))
        for d in res.diagnostics.warnings:
            s = d.span
            self.warn(pytest.PytestWarning(f"{s.file}:{s.line}:{s.column}: warning[{d.code}]: {d.message}"))
        mine = self.path.resolve()
        scenes = [sc for sc in res.library.scenes.values() if Path(sc.file).resolve() == mine]
        for sc in sorted(scenes, key=lambda s: s.line):
            yield SceneNode.from_parent(self, name=sc.name, scene=sc)

    def repr_failure(self, excinfo: pytest.ExceptionInfo[BaseException],  # type: ignore[override]
                     style: Any = None) -> Any:
        if isinstance(excinfo.value, SceneFileError):
            return str(excinfo.value)
        return super().repr_failure(excinfo)


class SceneNode(pytest.Collector):
    """One scene of a file: its expectations are the tests."""

    def __init__(self, *, scene: m.Scene, **kwargs: Any):
        super().__init__(**kwargs)
        self.scene = scene

    def collect(self) -> Iterator[pytest.Item]:
        seen: dict[str, int] = {}
        for e in self.scene.expects:
            name = f"line{e.line}-{e.kind}"
            seen[name] = seen.get(name, 0) + 1
            if seen[name] > 1:
                name += f"-{seen[name]}"
            yield SceneItem.from_parent(self, name=name, scene=self.scene, expectation=e)


class ExpectationFailed(Exception):
    def __init__(self, result: ExpectationResult):
        super().__init__(result.summary())
        self.result = result


class SceneItem(pytest.Item):
    """One expectation of a scene, judged over its seeds."""

    def __init__(self, *, scene: m.Scene, expectation: m.Expectation, **kwargs: Any):
        super().__init__(**kwargs)
        self.scene = scene
        self.expectation = expectation
        self.result: ExpectationResult | None = None

    def _prefetch_session(self) -> None:
        config = self.config
        if config.stash[_PREFETCHED]:
            return
        config.stash[_PREFETCHED] = True
        runner = _runner(config)
        jobs = []
        for item in self.session.items:
            if isinstance(item, SceneItem):
                jobs.extend(runner.jobs_needed(item.path, item.scene, item.expectation))
        try:
            runner.prefetch(jobs)
        except ExecutorUnavailable as e:
            pytest.exit(f"--scene-executor: {e}", returncode=2)

    def runtest(self) -> None:
        self._prefetch_session()
        runner = _runner(self.config)
        shown = self.nodeid.split("::", 1)[0]
        try:
            result = runner.result(self.path, self.scene, self.expectation, shown=shown)
        except ExecutorUnavailable as e:
            pytest.exit(f"--scene-executor: {e}", returncode=2)
        except KeyboardInterrupt:
            # a fresh exception without the runner's frames: pytest renders the traceback of an interrupt
            # with every frame's arguments, and the runner's hold the whole suite's seed jobs (seconds)
            interrupted = True
        else:
            interrupted = False
        if interrupted:
            raise KeyboardInterrupt
        self.result = result
        self.config.stash[_RESULTS].append((self.nodeid, result))
        self.user_properties.append(("scene_reading", result.summary()))
        if not result.passed:
            raise ExpectationFailed(result)

    def repr_failure(self, excinfo: pytest.ExceptionInfo[BaseException],  # type: ignore[override]
                     style: Any = None) -> Any:
        if isinstance(excinfo.value, ExpectationFailed):
            return excinfo.value.result.report(verdict_first=True) + f"\n  rerun: pytest '{self.nodeid}'"
        return super().repr_failure(excinfo)

    def reportinfo(self) -> tuple[Path, int, str]:
        return self.path, max(0, self.expectation.line - 1), f"{self.scene.name}: expect {describe(self.expectation)}"


def pytest_terminal_summary(terminalreporter: Any, exitstatus: int, config: pytest.Config) -> None:
    """The statistical reading of every expectation judged over several seeds (passes included)."""
    rows = [(nid, r) for nid, r in config.stash.get(_RESULTS, []) if r.probabilistic and not r.errors]
    if not rows:
        return
    terminalreporter.section("scene expectations over seeds")
    for nid, r in rows:
        rd = r.reading
        lo, hi = rd.interval
        terminalreporter.write_line(
            f"{'PASS' if r.passed else 'FAIL'} {rd.successes:>3}/{rd.n:<3} rate {rd.rate:.2f} "
            f"[95% CI {lo:.2f}, {hi:.2f}] {rd.comparison} {rd.bound:g} ({rd.confidence}) {nid}")


@pytest.fixture
def scene_runner(request: pytest.FixtureRequest) -> SceneRunner:
    """The session's scene runner (shared executor and results); relative paths are resolved against the
    requesting test file's directory."""
    runner = _runner(request.config)
    runner.base_dir = Path(request.path).parent
    return runner
