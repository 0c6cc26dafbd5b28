"""The unit of work of scene tests: one scene, one seed -> outcomes of its expectations.

A ``SeedJob`` is plain data (a file path, a scene name, a seed, the expectations, and for ``tactic eval``
the parameter values that replace the scene's tactic or play arguments), so it pickles to any executor:
the worker recompiles the file (cached per process, keyed by the file's path and mtime), builds the scene
fresh, rolls it out and judges the expectations. ``run_job`` never raises: a scene
that cannot be compiled, built or run comes back as a ``JobResult`` with ``error`` set.
"""

from __future__ import annotations

import hashlib
import os
import time
import traceback
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

from tactic_dsl import compile_paths
from tactic_dsl import model as m
from tactic_dsl.diagnostics import render_all

from ..rollout import DT, Rollout, rollout
from ..scene import SceneError, SceneRun, build_scene
from ..stp.closures import EvaluationError
from ..world.types import WorldState
from .explain import explain
from .judge import ROLLOUT_KINDS, SeedOutcome, TimelineEntry, judge, rollout_seconds, timeline


@dataclass(frozen=True)
class ParamValue:
    """One argument of the scene replaced: parameter ``param`` of tactic or play ``owner`` (every robot or
    role running that tactic gets it) is ``value`` (compiled, SI), written ``text`` on the command line."""

    kind: str  # "tactic" or "play"
    owner: str
    param: str
    value: m.Expr
    text: str

    @property
    def name(self) -> str:
        return f"{self.owner}.{self.param}"


@dataclass(frozen=True)
class SeedJob:
    """Run scene ``scene`` of ``path`` with ``seed`` and judge ``expectations`` (all of one kind family:
    rollout expectations, or one ``plan`` expectation, planned with ``planner``), the scene's arguments
    replaced by ``params``."""

    path: str
    scene: str
    seed: int
    expectations: tuple[m.Expectation, ...]
    params: tuple[ParamValue, ...] = ()
    planner: str = "bgt"
    root: str | None = None  # the project root `use` reads from, decided by the caller (a Ray worker's
    # current folder is not the caller's, so the worker must not guess it)

    @cached_property
    def key(self) -> tuple[str, str, int, str]:
        """Identifies the work (the expectations by content, so ad-hoc ones without a line differ)."""
        text = "\n".join([e.model_dump_json() for e in self.expectations]
                         + [f"{p.kind} {p.name} {p.value.model_dump_json()}" for p in self.params]
                         + ([self.planner] if self.planner != "bgt" else []))
        return (self.path, self.scene, self.seed, hashlib.sha1(text.encode()).hexdigest())


@dataclass
class JobResult:
    job: SeedJob
    outcomes: list[SeedOutcome] = field(default_factory=list)  # one per expectation, same order
    timeline: list[TimelineEntry] = field(default_factory=list)  # kept when some expectation failed
    error: str | None = None  # the whole job failed: why (diagnostics, scene error, traceback)
    seconds: float = 0.0  # wall time of the job
    pid: int = 0


class SceneLoadError(Exception):
    """A scene file with errors, or a scene name the file does not define; the message says which."""


PLAN_ITERATIONS = 5000  # budget of `plan reaches C` without `within N iterations`

_LIBRARIES: dict[tuple[str, int, str | None], m.Library] = {}


def load_library(path: str, root: str | None = None) -> m.Library:
    """Compile ``path`` once per process (recompiled when the file changes); ``root``: the project root
    (default: found from the file, see ``tactic_dsl.loader.project_root``)."""
    p = Path(path)
    try:
        mtime = p.stat().st_mtime_ns
    except OSError as e:
        raise SceneLoadError(f"cannot read {path}: {e.strerror or e}") from None
    key = (str(p.resolve()), mtime, root)
    lib = _LIBRARIES.get(key)
    if lib is None:
        res = compile_paths([p], root=root)
        if not res.ok:
            raise SceneLoadError(render_all(res.diagnostics.sorted(), res.sources))
        lib = res.library
        if len(_LIBRARIES) > 64:
            _LIBRARIES.clear()
        _LIBRARIES[key] = lib
    return lib


def load_scene(path: str, scene: str, root: str | None = None) -> tuple[m.Library, m.Scene]:
    lib = load_library(path, root)
    sc = lib.scenes.get(scene)
    if sc is None:
        known = ", ".join(sorted(lib.scenes)) or "none"
        raise SceneLoadError(f"{path}: no scene `{scene}` (scenes: {known})")
    return lib, sc


def apply_params(lib: m.Library, sc: m.Scene, params: tuple[ParamValue, ...]) -> tuple[m.Library, m.Scene]:
    """The library and scene with ``params`` in place of the scene's arguments: a tactic's parameter on
    every robot of the scene and every role of its play running that tactic; a play's on the scene's play."""
    if not params:
        return lib, sc
    robots = list(sc.robots)
    play = sc.play
    plays = dict(lib.plays)
    for pv in params:
        if pv.kind == "play":
            if play is not None and play.tactic == pv.owner:
                play = play.model_copy(update={"args": {**play.args, pv.param: pv.value}})
            continue
        for i, r in enumerate(robots):
            b = r.behaviour
            if isinstance(b, m.Runs) and b.tactic == pv.owner:
                robots[i] = r.model_copy(update={"behaviour": b.model_copy(
                    update={"args": {**b.args, pv.param: pv.value}})})
        if play is not None and play.tactic in plays:
            pl = plays[play.tactic]
            roles = [ro.model_copy(update={"args": {**ro.args, pv.param: pv.value}}) if ro.tactic == pv.owner
                     else ro for ro in pl.roles]
            plays[play.tactic] = pl.model_copy(update={"roles": roles})
    sc = sc.model_copy(update={"robots": robots, "play": play})
    lib = lib.model_copy(update={"plays": plays, "scenes": {**lib.scenes, sc.name: sc}})
    return lib, sc


_POINTS: dict[tuple[str, str, str], tuple[m.Library, tuple[m.Library, m.Scene]]] = {}


def load_job_scene(job: SeedJob) -> tuple[m.Library, m.Scene]:
    """``load_scene`` with the job's parameter values applied (cached per process and parameter point)."""
    lib, sc = load_scene(job.path, job.scene, job.root)
    if not job.params:
        return lib, sc
    key = (job.path, job.scene, job.key[3])
    got = _POINTS.get(key)
    if got is None or got[0] is not lib:  # new point, or the file was recompiled
        if len(_POINTS) > 256:
            _POINTS.clear()
        got = _POINTS[key] = (lib, apply_params(lib, sc, job.params))
    return got[1]


def simulate(job: SeedJob) -> tuple[SceneRun, Rollout, list[SeedOutcome]]:
    """Build the scene, roll it out for as long as its expectations need, judge them. Raises on errors."""
    lib, sc = load_job_scene(job)
    run = build_scene(sc, lib)
    seconds = rollout_seconds(sc, job.expectations)
    ro = rollout(run, job.seed, seconds, DT)
    return run, ro, judge(run, ro, job.expectations)


def run_job(job: SeedJob) -> JobResult:
    """The picklable work function given to executors."""
    t0 = time.perf_counter()
    res = JobResult(job, pid=os.getpid())
    try:
        if any(e.kind == "plan" for e in job.expectations):
            res.outcomes = [plan_outcome(job, e) for e in job.expectations]
        else:
            run, ro, res.outcomes = simulate(job)
            if not all(o.held for o in res.outcomes):
                res.timeline = timeline(run, ro)
    except (SceneLoadError, SceneError, EvaluationError) as e:
        res.error = str(e)
    except Exception:  # a bug in a skill or the runtime: report it with its traceback, keep the suite going
        res.error = "internal error while running the scene:\n" + traceback.format_exc()
    res.seconds = time.perf_counter() - t0
    return res


def plan_outcome(job: SeedJob, e: m.Expectation) -> SeedOutcome:
    """``plan reaches C [within N iterations]``: one BK-BGT planning run with ``job.seed``; held when the
    planner finds a node satisfying C within the iteration budget (default ``PLAN_ITERATIONS``)."""
    return plan_run(job, e)[0]


def plan_run(job: SeedJob, e: m.Expectation) -> tuple[SeedOutcome, SceneRun | None, list[WorldState]]:
    """The planning run behind ``plan_outcome``, with the world states along the best path found."""
    lib, sc = load_job_scene(job)
    try:
        from ..planner import Budget, Problem, make_planner
    except ImportError as err:
        return SeedOutcome(job.seed, False, None, "planner not available",
                           error=f"planner not available ({err}): `plan reaches` expectations cannot be "
                                 "judged"), None, []
    run = build_scene(sc, lib)
    problem = Problem.from_scene(run, goal=e.condition, goal_text=e.text)
    iterations = e.iterations or PLAN_ITERATIONS
    result = make_planner(job.planner).solve(problem, Budget(iterations=iterations), seed=job.seed)
    st = result.stats
    frames = [result.tree.ws[i] for i in result.path]
    if result.solved and result.goal_node is not None:
        t = result.tree.ws[result.goal_node].t
        return SeedOutcome(job.seed, True, t, f"the planner reached `{e.text}` after {st.iterations} iterations "
                                              f"({st.nodes} nodes); the plan is {t:.2f} s long"), run, frames
    best = result.tree.ws[result.best_node]
    values = [f"best node (score {result.best_score:.3g}) at {best.t:.2f} s of plan:"]
    values.extend("  " + line for line in explain(e.condition, run.context(best), run.registry))
    if result.rejections:
        rej = ", ".join(f"{k} {v}" for k, v in sorted(result.rejections.items()) if v)
        if rej:
            values.append(f"states rejected by the validity rules: {rej}")
    return SeedOutcome(job.seed, False, best.t, f"no plan reaching `{e.text}` within {iterations} iterations "
                                                f"({st.nodes} nodes, {st.elapsed:.1f} s)", tuple(values)), run, frames


def rollout_expectations(sc: m.Scene) -> list[m.Expectation]:
    return [e for e in sc.expects if e.kind in ROLLOUT_KINDS]
