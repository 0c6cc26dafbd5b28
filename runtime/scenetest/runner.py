"""Run scene expectations over seeds and read the result: the Python API behind the pytest plugin.

::

    from runtime.scenetest import run_scene, run_expectation
    for r in run_scene("tactics/test_attacker.scene", "attacker_scores"):
        print(r.report())                # observed rate, confidence interval, failure detail
    r = run_expectation("tactics/test_attacker.scene", "attacker_scores", line=12)
    r.assert_passed()                    # AssertionError carrying the report

A ``SceneRunner`` owns an executor and a result store: ``prefetch`` hands a whole suite's seeds to the
executor at once, ``result`` reads one expectation (waiting only for its own seeds).
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from contextlib import AbstractContextManager, nullcontext
from dataclasses import dataclass, field
from pathlib import Path
from typing import TextIO

from tactic_dsl import compile_condition
from tactic_dsl import model as m
from tactic_dsl.loader import project_root

from ..pictures.rollout import write_rollout_svg
from . import stats
from .executor import Executor, SerialExecutor, local_cores, make_executor, terminate
from .judge import ROLLOUT_KINDS, SeedOutcome, TimelineEntry, describe
from .worker import JobResult, SeedJob, load_scene, plan_run, run_job, simulate

DEFAULT_REPORT_DIR = ".tactic-test-reports"
TIMELINE_LIMIT = 40


def seeds_of(scene: m.Scene, e: m.Expectation) -> list[int]:
    """The scene's seed, or ``scene.seed .. scene.seed + N - 1`` for ``over N seeds``."""
    return list(range(scene.seed, scene.seed + (e.seeds or 1)))


def jobs_for(path: str, scene: m.Scene, expectations: Sequence[m.Expectation]) -> list[SeedJob]:
    """The seed jobs that decide ``expectations``: rollout expectations of a seed share one rollout; each
    ``plan`` expectation gets its own planning runs."""
    root = str(project_root(Path(path)))
    path = str(Path(path).resolve())
    rolls = [e for e in expectations if e.kind in ROLLOUT_KINDS]
    out: list[SeedJob] = []
    ranges = [range(scene.seed, scene.seed + (e.seeds or 1)) for e in rolls]  # O(1) membership
    seeds = sorted({s for r in ranges for s in r})
    for s in seeds:
        out.append(SeedJob(path, scene.name, s, tuple(e for e, r in zip(rolls, ranges, strict=True) if s in r),
                           root=root))
    for e in expectations:
        if e.kind == "plan":
            out.extend(SeedJob(path, scene.name, s, (e,), root=root) for s in seeds_of(scene, e))
    return out


# ---- results -------------------------------------------------------------------------------------


@dataclass
class Failure:
    """The first failing seed of an expectation, in detail."""

    outcome: SeedOutcome
    timeline: list[TimelineEntry] = field(default_factory=list)
    world: list[str] = field(default_factory=list)  # bodies at the failing time
    picture: Path | None = None
    note: str | None = None  # e.g. the re-run did not reproduce


@dataclass
class ExpectationResult:
    file: str
    scene: str
    expectation: m.Expectation
    outcomes: list[SeedOutcome]  # by seed, in seed order
    errors: list[str] = field(default_factory=list)
    failure: Failure | None = None
    seconds: float = 0.0  # summed worker time of the seeds

    @property
    def probabilistic(self) -> bool:
        return self.expectation.probability is not None

    @property
    def reading(self) -> stats.Reading:
        e = self.expectation
        k = sum(1 for o in self.outcomes if o.held and o.error is None)
        if e.probability is None:
            return stats.read(k, len(self.outcomes), ">=", 1.0)
        return stats.read(k, len(self.outcomes), e.comparison or ">=", e.probability)

    @property
    def passed(self) -> bool:
        return not self.errors and bool(self.outcomes) and self.reading.passed

    @property
    def title(self) -> str:
        where = f"{self.file}:{self.expectation.line}" if self.expectation.line else f"{self.file} (given in Python)"
        return f"{where}: scene `{self.scene}`: expect {describe(self.expectation)}"

    def summary(self) -> str:
        """One line: the verdict with the statistical reading."""
        if self.errors:
            return "ERROR: " + self.errors[0].splitlines()[0]
        if not self.probabilistic:
            o = self.outcomes[0]
            return f"{'PASS' if self.passed else 'FAIL'} on seed {o.seed}: {o.reason}"
        return self.reading.describe()

    def report(self, verdict_first: bool = False) -> str:
        """The full report; ``verdict_first`` puts the verdict line first (pytest's short summary shows it)."""
        lines = ["  " + self.summary(), self.title] if verdict_first else [self.title, "  " + self.summary()]
        if verdict_first:
            lines[0] = lines[0].strip()
        if self.errors:
            for err in self.errors:
                lines.extend("  " + x for x in err.splitlines())
            return "\n".join(lines)
        failed = [o for o in self.outcomes if not o.held or o.error]
        if failed and self.probabilistic:
            timed = self.expectation.kind != "plan"
            shown = ", ".join(f"{o.seed}" + (f" ({o.time:.2f} s)" if o.time is not None and timed else "")
                              for o in failed[:20])
            more = f" and {len(failed) - 20} more" if len(failed) > 20 else ""
            lines.append(f"  seeds that failed: {shown}{more}")
        if self.failure is not None and not self.passed:
            f = self.failure
            o = f.outcome
            if self.probabilistic:
                lines.append(f"  first failing seed {o.seed}: {o.reason}" + (f" ({o.error})" if o.error else ""))
            lines.extend("    " + v for v in o.values)
            if f.world:
                lines.append(f"  world at {o.time:.2f} s:" if o.time is not None else "  world:")
                lines.extend("    " + w for w in f.world)
            if f.timeline:
                lines.append(f"  skill timeline of seed {o.seed}:")
                lines.extend("    " + t for t in _clip_timeline(f.timeline, o.time))
            elif self.expectation.kind != "plan":
                lines.append(f"  skill timeline of seed {o.seed}: (no tactics run in this scene)")
            if f.picture is not None:
                lines.append(f"  picture: {_display(f.picture)}")
            if f.note:
                lines.append(f"  note: {f.note}")
        return "\n".join(lines)

    def assert_passed(self) -> None:
        if not self.passed:
            raise AssertionError(self.report())


def _clip_timeline(entries: list[TimelineEntry], t: float | None) -> list[str]:
    """Rendered entries with a marker at the failing time; long timelines keep the start and the switches
    around the failing time."""
    idx = list(range(len(entries)))
    if len(entries) > TIMELINE_LIMIT:
        if t is None:
            idx = idx[: TIMELINE_LIMIT // 2] + idx[-TIMELINE_LIMIT // 2:]
        else:
            before = [i for i, e in enumerate(entries) if e.t <= t]
            centre = before[-1] if before else 0
            lo = max(4, centre - TIMELINE_LIMIT + 12)
            idx = sorted(set(idx[:4]) | set(range(lo, min(len(entries), centre + 9))))
    out: list[str] = []
    last = -1
    marked = t is None
    for i in idx:
        if i > last + 1:
            out.append(f"... ({i - last - 1} switches left out)")
        if not marked and t is not None and entries[i].t > t:
            out.append(f"{t:7.2f} s  ---- the expectation failed here ----")
            marked = True
        out.append(entries[i].render())
        last = i
    if last < len(entries) - 1:
        out.append(f"... ({len(entries) - 1 - last} later switches left out)")
    if not marked and t is not None:
        out.append(f"{t:7.2f} s  ---- the expectation failed here ----")
    return out


# ---- progress ------------------------------------------------------------------------------------


class Progress:
    """Seeds done out of seeds asked for, on stderr. A terminal gets an in-place status after the cursor; a
    non-terminal (only with ``verbose``) a line every ~10%.

    ``guard``: a context manager factory wrapped around every write (pytest's capture manager
    ``global_and_fixture_disabled``, so the status reaches the terminal while a test runs)."""

    def __init__(self, enabled: bool | None = None, stream: TextIO | None = None, verbose: bool = False,
                 guard: Callable[[], AbstractContextManager[object]] | None = None):
        self._stream = stream
        self._enabled = enabled
        self.verbose = verbose
        self.guard = guard or nullcontext
        self.tty: bool | None = None  # decided at the first write (inside the guard)
        self.total = 0
        self.done = 0
        self._last_step = -1
        self._t0 = time.perf_counter()
        self._shown = False

    @property
    def stream(self) -> TextIO:
        return self._stream or sys.__stderr__ or sys.stderr

    def add(self, n: int) -> None:
        self.total += n

    def advance(self) -> None:
        self.done += 1
        if self._enabled is False or self.total < 2:
            return
        with self.guard():
            if self.tty is None:
                self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
            if not (self._enabled or self.tty or self.verbose):
                return
            msg = f"[scene seeds {self.done}/{self.total}, {time.perf_counter() - self._t0:.0f} s]"
            if self.tty:
                self.stream.write("\x1b7 " + msg + "\x1b8")  # save cursor, write, restore: pytest's line stays
                self._shown = True
            else:
                step = self.done * 10 // self.total
                if step == self._last_step:
                    return
                self._last_step = step
                self.stream.write(msg + "\n")
            self.stream.flush()

    def clear(self) -> None:
        if self._shown:
            with self.guard():
                self.stream.write("\x1b[K")
                self.stream.flush()
            self._shown = False


# ---- the runner -----------------------------------------------------------------------------------


class SceneRunner:
    """Runs seed jobs through an executor (``workers``: None = local cores, 0/1 = serial; ``executor_kind``:
    ``local``, ``ray`` or ``ray://HOST:PORT``) and reads results. Ctrl-C while waiting stops the executor
    at once (``abort``) and propagates."""

    def __init__(self, workers: int | None = None, report_dir: str | Path = DEFAULT_REPORT_DIR,
                 executor: Executor | None = None, progress: Progress | None = None,
                 pictures: bool = True, base_dir: str | Path | None = None, executor_kind: str = "local"):
        self.workers = workers
        self.executor_kind = executor_kind
        self.base_dir = Path(base_dir) if base_dir is not None else Path.cwd()
        self.report_dir = Path(report_dir)
        self.pictures = pictures
        self._executor = executor
        self._own_executor = executor is None
        self._done: dict[tuple[object, ...], JobResult] = {}
        self._streams: list[Iterator[JobResult]] = []
        self._pending: dict[tuple[object, ...], int] = {}  # job key -> stream index
        self.progress = progress or Progress(enabled=False)

    # -- executor
    def _executor_for(self, jobs: int) -> Executor:
        ex = self._executor
        cores = local_cores() if self.workers is None else self.workers
        if ex is None or (self._own_executor and isinstance(ex, SerialExecutor) and jobs > 1 and cores > 1):
            self._executor = make_executor(self.workers, jobs, self.executor_kind)
        assert self._executor is not None
        return self._executor

    def close(self) -> None:
        if self._executor is not None and self._own_executor:
            self._executor.close()
            self._executor = None
        self.progress.clear()

    def abort(self) -> None:
        """Stop the executor now (Ctrl-C): unfinished seeds are dropped; a later job starts a new one."""
        ex, self._executor = self._executor, None
        if ex is not None and self._own_executor:
            terminate(ex)
        elif ex is not None:
            self._executor = ex
        self._streams = [iter(()) for _ in self._streams]
        self._pending.clear()
        self.progress.clear()

    def __enter__(self) -> SceneRunner:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- jobs
    def prefetch(self, jobs: Iterable[SeedJob]) -> None:
        """Hand jobs to the executor now (results are read later, in any order)."""
        new: list[SeedJob] = []
        keys: set[tuple[object, ...]] = set()
        for j in jobs:
            if j.key not in self._done and j.key not in self._pending and j.key not in keys:
                new.append(j)
                keys.add(j.key)
        if not new:
            return
        idx = len(self._streams)
        self._streams.append(iter(self._executor_for(len(new)).map(run_job, new)))
        for j in new:
            self._pending[j.key] = idx
        self.progress.add(len(new))

    def job_result(self, job: SeedJob) -> JobResult:
        if job.key in self._done:
            return self._done[job.key]
        if job.key not in self._pending:
            self.prefetch([job])
        idx = self._pending[job.key]
        stream = self._streams[idx]
        try:
            while job.key not in self._done:
                r = next(stream)
                self._done[r.job.key] = r
                self._pending.pop(r.job.key, None)
                self.progress.advance()
        except KeyboardInterrupt:
            self.abort()
            raise
        self.progress.clear()
        return self._done[job.key]

    # -- expectations
    @staticmethod
    def jobs_needed(path: str | Path, scene: m.Scene, e: m.Expectation) -> list[SeedJob]:
        """The jobs that decide ``e``. For an expectation of the scene, a seed's rollout judges every rollout
        expectation of the scene that uses the seed (one rollout serves them all)."""
        if e.kind in ROLLOUT_KINDS and any(x is e for x in scene.expects):
            wanted = range(scene.seed, scene.seed + (e.seeds or 1))
            return [j for j in jobs_for(str(path), scene, scene.expects)
                    if j.seed in wanted and any(x is e for x in j.expectations)]
        return jobs_for(str(path), scene, [e])

    def resolve(self, path: str | Path) -> Path:
        p = Path(path)
        return p if p.is_absolute() else (self.base_dir / p)

    def run(self, path: str | Path, scene: str, which: int | m.Expectation | None = None, *,
            line: int | None = None) -> ExpectationResult:
        """One expectation of a scene: the ``which``-th (default: the first), the one written at ``line``,
        or an ``m.Expectation`` built with ``expectation(...)``."""
        full = self.resolve(path)
        _lib, sc = load_scene(str(full.resolve()), scene)
        if isinstance(which, m.Expectation):
            e = which
        elif line is not None:
            found = [x for x in sc.expects if x.line == line]
            if not found:
                raise ValueError(f"scene `{scene}` has no expectation at line {line} "
                                 f"(lines: {', '.join(str(x.line) for x in sc.expects) or 'none'})")
            e = found[0]
        else:
            if not sc.expects:
                raise ValueError(f"scene `{scene}` has no expectations")
            e = sc.expects[which or 0]
        return self.result(full, sc, e)

    def run_scene(self, path: str | Path, scene: str | None = None) -> list[ExpectationResult]:
        """Every expectation of one scene (or, with ``scene=None``, of every scene the file defines)."""
        from .worker import load_library

        full = self.resolve(path).resolve()
        lib = load_library(str(full))
        names = [scene] if scene is not None else [s.name for s in lib.scenes.values()
                                                   if Path(s.file).resolve() == full]
        scenes = [load_scene(str(full), n)[1] for n in names]
        for sc in scenes:
            self.prefetch(j for e in sc.expects for j in self.jobs_needed(full, sc, e))
        return [self.result(full, sc, e) for sc in scenes for e in sc.expects]

    def result(self, path: str | Path, scene: m.Scene, e: m.Expectation, shown: str | None = None
               ) -> ExpectationResult:
        """Run (or collect the prefetched seeds of) one expectation and read it."""
        jobs = self.jobs_needed(path, scene, e)
        self.prefetch(jobs)
        outcomes: list[SeedOutcome] = []
        errors: list[str] = []
        seconds = 0.0
        timelines: dict[int, list[TimelineEntry]] = {}
        for j in jobs:
            r = self.job_result(j)
            seconds += r.seconds
            if r.error is not None:
                if r.error not in errors:
                    errors.append(r.error)
                continue
            o = r.outcomes[_index(j.expectations, e)]
            outcomes.append(o)
            timelines[o.seed] = r.timeline
            if o.error and o.error not in errors and o.error.startswith("planner"):
                errors.append(o.error)
        res = ExpectationResult(shown or _display(path), scene.name, e, outcomes, errors, seconds=seconds)
        if not res.passed and not errors:
            first = next((o for o in outcomes if not o.held or o.error), None)
            if first is not None:
                res.failure = self._detail(path, scene, e, first, timelines.get(first.seed, []))
        return res

    def _detail(self, path: str | Path, scene: m.Scene, e: m.Expectation, o: SeedOutcome,
                tl: list[TimelineEntry]) -> Failure:
        """Re-run the failing seed in this process for the world at the failing time and the picture."""
        f = Failure(o, tl)
        job = SeedJob(str(Path(path).resolve()), scene.name, o.seed, (e,), root=str(project_root(Path(path))))
        try:
            if e.kind in ROLLOUT_KINDS:
                run, ro, outs = simulate(job)
                again, frames, fld = outs[0], ro.frames, run.world.field
                what = "rollout"
            else:
                again, prun, frames = plan_run(job, e)
                if prun is None:
                    return f
                fld = prun.world.field
                what = "planning run"
        except Exception as err:  # the worker ran it; say why the re-run could not
            f.note = f"could not re-run seed {o.seed} for the picture: {type(err).__name__}: {err}"
            return f
        if again.held != o.held or again.time != o.time:
            f.note = (f"re-running seed {o.seed} in this process gave a different outcome ({again.reason}): "
                      f"the {what} is not reproducible")
        if o.time is not None and frames:
            at = min(frames, key=lambda w: abs(w.t - (o.time or 0.0)))
            b = at.ball
            f.world.append(f"ball at ({b.x:.3f} m, {b.y:.3f} m) moving ({b.vx:.2f}, {b.vy:.2f}) m/s")
            for rid, r in sorted(at.robots.items()):
                f.world.append(f"{rid} at ({r.x:.3f} m, {r.y:.3f} m) facing {r.theta * 57.29578:.0f} deg, "
                               f"speed {(r.vx * r.vx + r.vy * r.vy) ** 0.5:.2f} m/s"
                               + (", has the ball" if r.has_ball else ""))
        if self.pictures:
            where = f"line{e.line}" if e.line else "python"
            name = f"{_safe(Path(path).stem)}-{_safe(scene.name)}-{where}-seed{o.seed}.svg"
            try:
                f.picture = write_rollout_svg(
                    self.report_dir / name, fld, frames, o.time,
                    title=f"{scene.name} seed {o.seed}: {describe(e)}",
                    notes=[o.reason] + (["paths: the best branch of the search tree"] if what != "rollout" else []))
            except OSError as err:
                f.note = f"could not write the picture: {err}"
        return f


def _index(exps: tuple[m.Expectation, ...], e: m.Expectation) -> int:
    for i, x in enumerate(exps):
        if x is e:
            return i
    return exps.index(e)


def _display(path: str | Path) -> str:
    try:
        rel = os.path.relpath(path)
    except ValueError:
        return str(path)
    return str(path) if rel.startswith("..") else rel


def _safe(s: str) -> str:
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in s)


# ---- the functional API ------------------------------------------------------------------------------


def expectation(kind: str, condition: str, time: float | None = None, probability: float | None = None,
                seeds: int | None = None, comparison: str = ">=") -> m.Expectation:
    """An expectation written in Python: ``expectation("eventually", "has_ball", time=3.0)``; the condition
    is the language's (compiled like ``--goal``)."""
    if kind not in ROLLOUT_KINDS:
        raise ValueError(f"kind must be one of {', '.join(ROLLOUT_KINDS)}")
    if kind in ("eventually", "at") and time is None:
        raise ValueError(f"`{kind}` needs a time")
    expr = compile_condition(condition, where="<expectation>")
    return m.Expectation(kind=kind, condition=expr, text=condition, time=time,  # type: ignore[arg-type]
                         comparison=comparison if probability is not None else None,  # type: ignore[arg-type]
                         probability=probability, seeds=seeds)


def run_expectation(path: str | Path, scene: str, which: int | m.Expectation | None = None, *,
                    line: int | None = None, workers: int | None = None,
                    report_dir: str | Path = DEFAULT_REPORT_DIR) -> ExpectationResult:
    """``SceneRunner.run`` with a runner of its own (closed afterwards)."""
    with SceneRunner(workers=workers, report_dir=report_dir) as r:
        return r.run(path, scene, which, line=line)


def run_scene(path: str | Path, scene: str | None = None, *, workers: int | None = None,
              report_dir: str | Path = DEFAULT_REPORT_DIR) -> list[ExpectationResult]:
    """``SceneRunner.run_scene`` with a runner of its own (closed afterwards)."""
    with SceneRunner(workers=workers, report_dir=report_dir) as r:
        return r.run_scene(path, scene)
