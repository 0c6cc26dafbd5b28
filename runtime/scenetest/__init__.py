"""Scene tests: expectations about tactics in scripted scenes, judged over seeds, and a pytest plugin.

* ``run_scene(path, scene)`` / ``run_expectation(path, scene, ...)``: the Python API;
* ``SceneRunner``: an executor plus a result store, shared across a suite (``prefetch`` then ``result``);
* ``Executor`` / ``SerialExecutor`` / ``ProcessExecutor``: where seeds run;
* ``runtime.scenetest.plugin``: the pytest plugin (``test_*.scene`` files, the ``scene_runner`` fixture).

The reading of results over seeds is documented in docs/testing.md.
"""

from .executor import Executor, ProcessExecutor, SerialExecutor, make_executor
from .judge import SeedOutcome, TimelineEntry, describe
from .runner import (
    DEFAULT_REPORT_DIR,
    ExpectationResult,
    Failure,
    Progress,
    SceneRunner,
    expectation,
    jobs_for,
    run_expectation,
    run_scene,
    seeds_of,
)
from .stats import Reading, wilson_interval
from .worker import JobResult, SceneLoadError, SeedJob, run_job

__all__ = ["Executor", "ProcessExecutor", "SerialExecutor", "make_executor", "SeedOutcome", "TimelineEntry",
           "describe", "DEFAULT_REPORT_DIR", "ExpectationResult", "Failure", "Progress", "SceneRunner",
           "expectation", "jobs_for", "run_expectation", "run_scene", "seeds_of", "Reading", "wilson_interval",
           "JobResult", "SceneLoadError", "SeedJob", "run_job"]
