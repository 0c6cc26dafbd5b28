"""`tactic eval`: how good is a tactic? Monte-Carlo over seeds and a grid of parameter values.

For every point of the grid (the product of the ``--param NAME=V1,V2,...`` values, the first parameter
slowest) the scene's expectations are judged on ``--seeds N`` seeds (``seed .. seed + N - 1``) - one
rollout per seed serves every rollout expectation, the scene's ``goal`` counts as ``eventually GOAL within
duration`` and ``--planner`` adds one planning run per seed - and read as successes / seeds with the 95 %
Wilson interval (``stats.wilson_interval``), the median time of the event on the seeds where it held, and
the seeds that failed (to replay with ``tactic sim FILE --scene S --seed N``).

A parameter is a tactic's or play's parameter (``attacker.p_goal`` or just ``p_goal`` when one tactic of
the scene has it); its values are compiled and checked by the language's own checks (type and unit:
``exprs.check_expr``; range: the scene is built with them, which checks branch probabilities, and a
magnitude given to a skill must not be negative) before any seed runs. Each seed's outcome depends only
on the scene, the point and the seed, so the executors (``local`` process pool, ``ray``) give the same
report in the same order. Ctrl-C stops the workers and prints what is done so far (exit 130).
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import os
import statistics
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tactic_dsl import model as m
from tactic_dsl.checks import MAGNITUDES, in_range
from tactic_dsl.diagnostics import Diagnostics, Span, did_you_mean, render_all
from tactic_dsl.exprs import Scope, check_expr, expect_type, fold
from tactic_dsl.loader import project_root
from tactic_dsl.parser import parse_expression
from tactic_dsl.registry import Registry
from tactic_dsl.types import TYPE_NAMES, VType
from tactic_dsl.units import NONE, Dim, format_quantity

from ..stp.registry import default_registry
from . import stats
from .executor import (
    SCALE_HINT,
    Executor,
    ExecutorUnavailable,
    check_executor_name,
    completed,
    local_cores,
    make_executor,
    terminate,
)
from .judge import ROLLOUT_KINDS, describe
from .worker import JobResult, ParamValue, SeedJob, apply_params, run_job

EXIT_OK, EXIT_PROBLEMS, EXIT_USAGE, EXIT_INTERRUPTED = 0, 1, 2, 130


class EvalUsageError(Exception):
    """A wrong parameter name, value or unit, or a wrong option (exit 2)."""


# ---- parameters ------------------------------------------------------------------------------------


@dataclass
class Sweep:
    """One ``--param``: the parameter and its checked values."""

    kind: str  # "tactic" or "play"
    owner: str
    param: str
    vtype: VType
    values: list[ParamValue]
    given: str  # the name as written

    @property
    def name(self) -> str:
        return f"{self.owner}.{self.param}"

    def numeric(self) -> list[float] | None:
        """The values in display units (for axes), or None when a value is not a constant number."""
        out = []
        for v in self.values:
            x = fold(v.value)
            if not isinstance(x, float) or isinstance(x, bool):
                return None
            out.append(_display_value(x, Dim(*self.vtype.dim)))
        return out


def _display_value(x: float, dim: Dim) -> float:
    if dim == NONE:
        return x
    text = format_quantity(x, dim).split()
    try:
        return float(text[0])
    except (ValueError, IndexError):
        return x


def _split_values(text: str) -> list[str]:
    """Values at the top level of ``V1,V2,...`` (a point's comma inside parentheses stays)."""
    out, depth, cur = [], 0, ""
    for ch in text:
        if ch in "([":
            depth += 1
        elif ch in ")]":
            depth -= 1
        if ch == "," and depth == 0:
            out.append(cur)
            cur = ""
        else:
            cur += ch
    out.append(cur)
    return [v.strip() for v in out]


def scene_parameters(lib: m.Library, sc: m.Scene) -> dict[str, tuple[str, str, str, str]]:
    """``OWNER.PARAM`` -> (kind, owner, param, type name) for every tactic and play the scene runs."""
    out: dict[str, tuple[str, str, str, str]] = {}
    tactics: list[str] = []
    for r in sc.robots:
        if isinstance(r.behaviour, m.Runs) and r.behaviour.tactic not in tactics:
            tactics.append(r.behaviour.tactic)
    if sc.play is not None and sc.play.tactic in lib.plays:
        play = lib.plays[sc.play.tactic]
        for p in play.params:
            out[f"{play.name}.{p.name}"] = ("play", play.name, p.name, p.type)
        for role in play.roles:
            if role.tactic not in tactics:
                tactics.append(role.tactic)
    for name in tactics:
        t = lib.tactics.get(name)
        if t is not None:
            for p in t.params:
                out[f"{t.name}.{p.name}"] = ("tactic", t.name, p.name, p.type)
    return out


def parse_param(spec: str, lib: m.Library, sc: m.Scene, registry: Registry) -> Sweep:
    """``NAME=V1,V2,...`` -> a Sweep with compiled values; EvalUsageError saying what is wrong and how to
    write it."""
    name, eq, rest = spec.partition("=")
    name = name.strip()
    known = scene_parameters(lib, sc)
    listing = ", ".join(known) or "none (the scene's tactics and plays take no parameters)"
    if not eq or not name:
        raise EvalUsageError(f"--param `{spec}`: write NAME=V1,V2,... (parameters of scene `{sc.name}`: "
                             f"{listing})")
    if name in known:
        key = name
    else:
        short = [k for k in known if k.split(".", 1)[1] == name]
        if len(short) == 1:
            key = short[0]
        elif len(short) > 1:
            raise EvalUsageError(f"--param `{name}` is a parameter of several tactics of scene `{sc.name}`: "
                                 f"write one of {', '.join(short)}")
        else:
            cands = list(known) + sorted({k.split(".", 1)[1] for k in known})
            hint = did_you_mean(name, cands)
            raise EvalUsageError(f"--param: scene `{sc.name}` has no parameter `{name}`; "
                                 + (f"{hint} " if hint else "") + f"(parameters: {listing})")
    kind, owner, param, tname = known[key]
    want = TYPE_NAMES.get(tname)
    if want is None:
        raise EvalUsageError(f"--param {key}: parameters of type `{tname}` cannot be swept")
    texts = _split_values(rest)
    if not any(texts):
        raise EvalUsageError(f"--param {key}: no values after `=` (write {key}=V1,V2,...)")
    values: list[ParamValue] = []
    for text in texts:
        where = f"--param {key}"
        if not text:
            raise EvalUsageError(f"{where}: an empty value in `{rest}`")
        diags = Diagnostics()
        tree = parse_expression(text, where, diags)
        typed = None
        if tree is not None:
            typed = check_expr(tree, Scope(registry, where="in --param"), diags)
            if typed is not None and not expect_type(want, typed[0], tree.span, f"`{param}` of `{owner}`",
                                                     diags):
                typed = None
        if typed is None or diags.errors:
            raise EvalUsageError("bad value for " + where + ":\n"
                                 + render_all(diags.sorted(), {where: text}))
        if text in [v.text for v in values]:
            raise EvalUsageError(f"{where}: the value `{text}` is given twice")
        values.append(ParamValue(kind, owner, param, typed[1], text))
    return Sweep(kind, owner, param, want, values, name)


def grid(sweeps: Sequence[Sweep]) -> list[tuple[ParamValue, ...]]:
    """Every combination of the sweeps' values, the first sweep slowest; one empty point without sweeps."""
    if not sweeps:
        return [()]
    return [tuple(p) for p in itertools.product(*(s.values for s in sweeps))]


def check_point(lib: m.Library, sc: m.Scene, point: tuple[ParamValue, ...], registry: Registry) -> None:
    """The range checks of the language with the point's values: a skill argument the value reaches is not
    a negative magnitude and is inside the skill parameter's range (E017 for constants), and the scene
    builds (branch probabilities in [0, 1] summing to 1)."""
    from ..scene import SceneError, build_scene
    from ..stp.closures import EvaluationError

    label = ", ".join(f"{p.name}={p.text}" for p in point)
    for pv in point:
        if pv.kind != "tactic":
            continue
        t = lib.tactics.get(pv.owner)
        v = fold(pv.value)
        if t is None or not isinstance(v, float) or isinstance(v, bool):
            continue
        for st in t.states:
            if st.call is None:
                continue
            sig = registry.skills.get(st.call.skill)
            for arg, a in st.call.args.items():
                if not isinstance(a, m.Value) or sig is None:
                    continue
                sp = sig.param(arg)
                if sp is None:
                    continue
                got = fold(a.expr, {pv.param: v})
                if not isinstance(got, float) or isinstance(got, bool) or fold(a.expr) is not None:
                    continue
                what = f"`{arg}` of `{st.call.skill}` in state `{st.name}` of `{t.name}`"
                ptype = TYPE_NAMES.get(sp.type)
                if ptype is not None and ptype.kind == "scalar" and ptype.dim in MAGNITUDES and got < 0:
                    raise EvalUsageError(
                        f"--param {pv.name}={pv.text}: {what} would be {format_quantity(got, ptype.dim)}; "
                        f"{ptype.describe()} there is a magnitude: use values that keep it >= 0")
                diags = Diagnostics()
                span = Span(f"--param {pv.name}", 1, 1, 1, len(pv.text) + 1, 0, len(pv.text))
                if not in_range(sp, m.Num(value=got, dim=tuple(sp.vtype.dim)), span,  # type: ignore[arg-type]
                                what, registry, diags):
                    raise EvalUsageError(f"--param {pv.name}={pv.text}: {diags.items[0].message}"
                                         + (f" ({diags.items[0].help})" if diags.items[0].help else ""))
    try:
        lib2, sc2 = apply_params(lib, sc, point)
        build_scene(sc2, lib2, registry)
    except (SceneError, EvaluationError) as e:
        raise EvalUsageError(f"--param {label}: {e}") from None


# ---- results -----------------------------------------------------------------------------------------


@dataclass
class Tally:
    """One expectation at one point, over the seeds done."""

    successes: int = 0
    n: int = 0
    times: list[float] = field(default_factory=list)  # event times on the seeds where it held
    failed: list[int] = field(default_factory=list)
    errors: list[str] = field(default_factory=list)

    @property
    def rate(self) -> float:
        return self.successes / self.n if self.n else 0.0

    @property
    def interval(self) -> tuple[float, float]:
        return stats.wilson_interval(self.successes, self.n)

    @property
    def median_time(self) -> float | None:
        return statistics.median(self.times) if self.times else None


@dataclass
class Target:
    """What is judged: an expectation of the scene, the scene's goal, or a planning run per seed."""

    label: str
    expectation: m.Expectation
    planner: str = "bgt"


@dataclass
class Evaluation:
    file: str
    scene: m.Scene
    sweeps: list[Sweep]
    points: list[tuple[ParamValue, ...]]
    targets: list[Target]
    seeds: list[int]
    jobs: list[SeedJob] = field(default_factory=list)
    slots: list[tuple[int, list[int]]] = field(default_factory=list)  # per job: point index, target indices
    tallies: list[list[Tally]] = field(default_factory=list)  # [point][target]
    done: int = 0
    seconds: float = 0.0
    executor: str = "local"
    workers: int = 1
    interrupted: bool = False
    _outcomes: dict[int, JobResult] = field(default_factory=dict)

    def add(self, index: int, r: JobResult) -> None:
        self._outcomes[index] = r
        self.done += 1

    def read(self) -> None:
        """Fold the job results (in job order, whatever order they came in) into the tallies."""
        self.tallies = [[Tally() for _ in self.targets] for _ in self.points]
        for i in sorted(self._outcomes):
            r = self._outcomes[i]
            pi, tis = self.slots[i]
            for k, ti in enumerate(tis):
                t = self.tallies[pi][ti]
                t.n += 1
                if r.error is not None:
                    t.failed.append(r.job.seed)
                    if r.error not in t.errors:
                        t.errors.append(r.error)
                    continue
                o = r.outcomes[k]
                if o.held and o.error is None:
                    t.successes += 1
                    if o.time is not None and self.targets[ti].expectation.kind in ("eventually", "plan", "placed"):
                        t.times.append(o.time)
                else:
                    t.failed.append(o.seed)
                    if o.error and o.error not in t.errors:
                        t.errors.append(o.error)

    def to_json(self) -> dict[str, Any]:
        return {
            "file": self.file, "scene": self.scene.name, "seeds": len(self.seeds),
            "first_seed": self.seeds[0] if self.seeds else 0, "executor": self.executor, "workers": self.workers,
            "seconds": round(self.seconds, 3), "seeds_done": self.done, "seeds_total": len(self.jobs),
            "seeds_per_second": round(self.done / self.seconds, 2) if self.seconds > 0 else None,
            "interrupted": self.interrupted,
            "parameters": [{"name": s.name, "values": [v.text for v in s.values]} for s in self.sweeps],
            "expectations": [{"label": t.label, "kind": t.expectation.kind, "line": t.expectation.line}
                             for t in self.targets],
            "points": [{"params": {p.name: p.text for p in point},
                        "results": [_tally_json(t, tg) for t, tg in zip(row, self.targets, strict=True)]}
                       for point, row in zip(self.points, self.tallies, strict=True)],
        }


def _tally_json(t: Tally, target: Target) -> dict[str, Any]:
    lo, hi = t.interval
    mt = t.median_time
    return {"expectation": target.label, "successes": t.successes, "seeds": t.n, "rate": t.rate,
            "interval": [lo, hi], "median_time": mt, "failed_seeds": t.failed, "errors": t.errors}


def targets_of(sc: m.Scene, planner: str | None) -> list[Target]:
    out = [Target(f"line {e.line}: {describe(e.model_copy(update={'probability': None}))}", e)
           for e in sc.expects]
    if sc.goal is not None:
        text = sc.goal_text or "the goal"
        out.append(Target(f"goal: eventually {text} within {sc.duration:g} s",
                          m.Expectation(kind="eventually", condition=sc.goal, text=text, time=sc.duration)))
    if planner is not None:
        if sc.goal is None:
            raise EvalUsageError(f"--planner needs a goal: scene `{sc.name}` has no `goal`")
        text = sc.goal_text or "the goal"
        out.append(Target(f"plan ({planner}): plan reaches {text}",
                          m.Expectation(kind="plan", condition=sc.goal, text=text), planner))
    if not out:
        raise EvalUsageError(f"scene `{sc.name}` has no expectations and no goal: nothing to evaluate")
    return out


def plan_jobs(ev: Evaluation, path: str, root: str | None = None) -> None:
    """The seed jobs: per point, one job per seed for the rollout targets, one per seed and plan target;
    ``root``: the project root `use` reads from (default: found from ``path`` here)."""
    if root is None:
        root = str(project_root(Path(path)))
    rolls = [i for i, t in enumerate(ev.targets) if t.expectation.kind in ROLLOUT_KINDS]
    plans = [i for i, t in enumerate(ev.targets) if t.expectation.kind == "plan"]
    for pi, point in enumerate(ev.points):
        if rolls:
            exps = tuple(ev.targets[i].expectation for i in rolls)
            for s in ev.seeds:
                ev.jobs.append(SeedJob(path, ev.scene.name, s, exps, point, root=root))
                ev.slots.append((pi, rolls))
        for ti in plans:
            tg = ev.targets[ti]
            for s in ev.seeds:
                ev.jobs.append(SeedJob(path, ev.scene.name, s, (tg.expectation,), point, tg.planner, root))
                ev.slots.append((pi, [ti]))


def run(ev: Evaluation, executor: Executor, progress: bool = False) -> Evaluation:
    """Run every job through ``executor``; Ctrl-C stops it and marks the evaluation interrupted (the
    results so far stay)."""
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(ev.jobs), unit="seed", desc="eval", file=sys.stderr, dynamic_ncols=True,
                   smoothing=0.1, leave=False)
    t0 = time.perf_counter()
    try:
        for i, r in completed(executor, run_job, ev.jobs):
            ev.add(i, r)
            if bar is not None:
                bar.update(1)
    except KeyboardInterrupt:
        ev.interrupted = True
        terminate(executor)
    finally:
        ev.seconds = time.perf_counter() - t0
        if bar is not None:
            bar.close()
    ev.read()
    return ev


# ---- text report ---------------------------------------------------------------------------------------


def render_text(ev: Evaluation) -> str:
    lines = []
    rate = f", {ev.done / ev.seconds:.0f} seeds/s" if ev.seconds > 0 and ev.done else ""
    first = ev.seeds[0] if ev.seeds else 0
    lines.append(f"scene `{ev.scene.name}` ({ev.file}): {len(ev.seeds)} seeds per point ({first}.."
                 f"{first + len(ev.seeds) - 1}), {len(ev.points)} point(s); executor {ev.executor} "
                 f"({ev.workers} worker(s)); {ev.done}/{len(ev.jobs)} seed runs in {ev.seconds:.1f} s{rate}")
    if ev.interrupted:
        lines.append(f"INTERRUPTED: partial results over the {ev.done} seed runs that finished")
    heads = [s.given for s in ev.sweeps]
    rows: list[list[str]] = []
    for point, row in zip(ev.points, ev.tallies, strict=True):
        for k, (t, tg) in enumerate(zip(row, ev.targets, strict=True)):
            lo, hi = t.interval
            mt = t.median_time
            failed = _seed_list(t.failed)
            rows.append([*(p.text if k == 0 else "" for p in point), tg.label, f"{t.successes}/{t.n}",
                         f"{t.rate:.3f}" if t.n else "-", f"[{lo:.3f}, {hi:.3f}]" if t.n else "-",
                         f"{mt:.2f} s" if mt is not None else "-", failed])
    header = [*heads, "expectation", "held", "rate", "95% Wilson", "median t", "failed seeds"]
    widths = [max(len(header[c]), *(len(r[c]) for r in rows)) if rows else len(header[c])
              for c in range(len(header) - 1)]
    lines.append("")
    lines.append("  ".join(h.ljust(w) for h, w in zip(header, widths, strict=False)) + "  " + header[-1])
    for r in rows:
        lines.append("  ".join(c.ljust(w) for c, w in zip(r, widths, strict=False)) + "  " + r[-1])
    errors = sorted({e.splitlines()[0] for row in ev.tallies for t in row for e in t.errors})
    for e in errors[:5]:
        lines.append(f"error: {e}")
    return "\n".join(lines)


def _seed_list(seeds: list[int], limit: int = 12) -> str:
    if not seeds:
        return "-"
    shown = " ".join(str(s) for s in seeds[:limit])
    return f"{len(seeds)}: {shown}" + (" ..." if len(seeds) > limit else "")


# ---- plots ------------------------------------------------------------------------------------------------


def write_plot(ev: Evaluation, path: Path) -> None:
    """Success rate with its 95 % interval against each swept parameter (one line per expectation, the other
    parameters pooled); with two parameters also a heat map of each expectation's rate. SVG or PNG by suffix;
    every expectation's series carries the SVG id ``series-<param>-<k>``."""
    plt = _pyplot()
    fig = plot_figure(ev)
    fmt = path.suffix.lower().lstrip(".")
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    try:
        fig.savefig(tmp, format=fmt)
        os.replace(tmp, path)
    except OSError as e:
        tmp.unlink(missing_ok=True)
        raise EvalUsageError(f"cannot write `{path}`: {e.strerror or e}") from None
    finally:
        plt.close(fig)


def _pyplot() -> Any:
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise EvalUsageError(f"--plot needs matplotlib, which is not installed: {SCALE_HINT}") from None
    return plt


def plot_figure(ev: Evaluation) -> Any:
    """The matplotlib figure of ``write_plot``: the title wrapped to the figure's width and laid out with the
    axes (constrained layout), so that no text is cut at the edges."""
    import textwrap

    plt = _pyplot()
    sweeps = ev.sweeps or []
    n_line = max(1, len(sweeps))
    n_heat = len(ev.targets) if len(sweeps) == 2 else 0
    cols = n_line + n_heat
    fig, axes = plt.subplots(1, cols, figsize=(5.5 * cols, 4.2), squeeze=False, layout="constrained")
    title = f"{ev.scene.name}: success rate over {len(ev.seeds)} seeds per point (95% Wilson)"
    if ev.interrupted:
        title += f" - interrupted, {ev.done}/{len(ev.jobs)} runs"
    fig.suptitle("\n".join(textwrap.wrap(title, max(20, int(5.5 * cols * 72 / 12 / 0.62)))), fontsize=12)
    for si in range(n_line):
        ax = axes[0][si]
        if sweeps:
            s = sweeps[si]
            xs_num = s.numeric()
            xs = xs_num if xs_num is not None else list(range(len(s.values)))
            unit = format_quantity(1.0, Dim(*s.vtype.dim)).split()[1:] if s.vtype.kind == "scalar" else []
            ax.set_xlabel(s.name + (f" [{unit[0]}]" if unit else ""))
            if xs_num is None:
                ax.set_xticks(xs, [v.text for v in s.values])
        else:
            s = None
            xs = [0.0]
            ax.set_xticks([0.0], ["scene"])
        for k, tg in enumerate(ev.targets):
            ys, lo, hi = [], [], []
            for vi in range(len(xs)):
                succ = n = 0
                for point, row in zip(ev.points, ev.tallies, strict=True):
                    if s is None or point[si].text == s.values[vi].text:
                        succ += row[k].successes
                        n += row[k].n
                a, b = stats.wilson_interval(succ, n)
                ys.append(succ / n if n else math.nan)
                lo.append(a)
                hi.append(b)
            err = [[max(0.0, y - a) if not math.isnan(y) else 0.0 for y, a in zip(ys, lo, strict=True)],
                   [max(0.0, b - y) if not math.isnan(y) else 0.0 for y, b in zip(ys, hi, strict=True)]]
            cont = ax.errorbar(xs, ys, yerr=err, marker="o", capsize=3, label=_short(tg.label))
            cont.lines[0].set_gid(f"series-{si}-{k}")
        ax.set_ylim(-0.02, 1.02)
        ax.set_ylabel("success rate")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    if n_heat:
        a_s, b_s = sweeps
        for k, tg in enumerate(ev.targets):
            ax = axes[0][n_line + k]
            data = [[math.nan] * len(a_s.values) for _ in b_s.values]
            for point, row in zip(ev.points, ev.tallies, strict=True):
                i = [v.text for v in a_s.values].index(point[0].text)
                j = [v.text for v in b_s.values].index(point[1].text)
                data[j][i] = row[k].rate if row[k].n else math.nan
            im = ax.imshow(data, vmin=0.0, vmax=1.0, cmap="viridis", origin="lower", aspect="auto")
            im.set_gid(f"heatmap-{k}")
            ax.set_xticks(range(len(a_s.values)), [v.text for v in a_s.values])
            ax.set_yticks(range(len(b_s.values)), [v.text for v in b_s.values])
            ax.set_xlabel(a_s.name)
            ax.set_ylabel(b_s.name)
            ax.set_title(_short(tg.label), fontsize=8)
            for j, line in enumerate(data):
                for i, v in enumerate(line):
                    if not math.isnan(v):
                        ax.text(i, j, f"{v:.2f}", ha="center", va="center", fontsize=7,
                                color="white" if v < 0.5 else "black")
            fig.colorbar(im, ax=ax, fraction=0.046)
    return fig


def _short(label: str, width: int = 60) -> str:
    return label if len(label) <= width else label[: width - 3] + "..."


# ---- the command -----------------------------------------------------------------------------------------


def register_commands(sub: Any) -> None:
    p = sub.add_parser(
        "eval", help="Monte-Carlo over seeds and parameters: success rates with intervals (local or Ray)",
        description="Judge a scene's expectations (and its goal) over N seeds for every point of a grid of "
        "tactic or play parameters; report per point and expectation the successes, the 95% Wilson "
        "interval, the median time of the event and the seeds that failed. Exit 0 when it ran, 1 on errors "
        "in the files, 2 on usage errors (a bad parameter name, value or unit), 130 when interrupted "
        "(partial results are printed).")
    p.add_argument("file", metavar="FILE", help="a .scene file (or .tactic file holding the scene)")
    p.add_argument("--scene", metavar="NAME", help="the scene (default: the only scene of FILE)")
    p.add_argument("--seeds", type=int, required=True, metavar="N", help="seeds per parameter point")
    p.add_argument("--param", action="append", default=[], metavar="NAME=V1,V2,...",
                   help="sweep a parameter of the scene's tactics or plays (TACTIC.PARAM or PARAM), values in "
                        "the language's units, e.g. kick_speed=4m/s,5m/s; repeat for a grid")
    p.add_argument("--executor", default="local", metavar="local|ray|ray://HOST:PORT",
                   help="where seeds run: local processes (default), a local Ray instance, or a running Ray "
                        "cluster (Ray needs the `scale` extra)")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="local processes (default: one per core; 0: in this process) or CPUs of a local Ray "
                        "instance")
    p.add_argument("--planner", choices=["bgt", "rrt"], default=None,
                   help="also plan to the scene's goal once per seed with this planner")
    p.add_argument("--format", choices=["text", "json"], default="text", help="report format on stdout")
    p.add_argument("--plot", metavar="OUT.svg|OUT.png", help="plot success rates with intervals (matplotlib)")
    p.add_argument("-o", "--output", metavar="FILE", help="write the results as JSON")
    g = p.add_mutually_exclusive_group()
    g.add_argument("-q", "--quiet", action="store_true", help="no progress bar (by default it shows on a terminal)")
    g.add_argument("--progress", action="store_true", help="show the progress bar on stderr even when it is not a "
                   "terminal")
    p.set_defaults(func=cmd_eval)


def cmd_eval(args: argparse.Namespace) -> int:
    try:
        return _cmd_eval(args)
    except EvalUsageError as e:
        print(f"tactic: error: {e}", file=sys.stderr)
        return EXIT_USAGE
    except ExecutorUnavailable as e:
        print(f"tactic: error: --executor {args.executor}: {e}", file=sys.stderr)
        return EXIT_USAGE


def _cmd_eval(args: argparse.Namespace) -> int:
    from tactic_dsl.cli import print_diagnostics, write_atomic
    from tactic_dsl.compiler import compile_paths

    try:
        kind = check_executor_name(args.executor)
    except ValueError as e:
        raise EvalUsageError(f"--executor: {e}") from None
    if args.seeds < 1:
        raise EvalUsageError("--seeds must be at least 1")
    if args.workers is not None and args.workers < 0:
        raise EvalUsageError("--workers must be 0 or more")
    if args.plot is not None:
        if Path(args.plot).suffix.lower() not in (".svg", ".png"):
            raise EvalUsageError(f"--plot writes .svg or .png files, not `{args.plot}`")
        if not Path(args.plot).parent.is_dir():
            raise EvalUsageError(f"output folder `{Path(args.plot).parent}` does not exist")
        import importlib.util

        if importlib.util.find_spec("matplotlib") is None:
            raise EvalUsageError(f"--plot needs matplotlib, which is not installed: {SCALE_HINT}")
    if args.output is not None and not Path(args.output).parent.is_dir():
        raise EvalUsageError(f"output folder `{Path(args.output).parent}` does not exist")
    path = Path(args.file)
    if not path.is_file():
        raise EvalUsageError(f"`{args.file}` does not exist")
    res = compile_paths([path])
    if res.diagnostics.errors:
        return print_diagnostics(res.diagnostics, res.sources, args.format)
    lib = res.library
    mine = path.resolve()
    own = [s for s in lib.scenes.values() if Path(s.file).resolve() == mine]
    if args.scene is not None:
        if args.scene not in lib.scenes:
            hint = did_you_mean(args.scene, lib.scenes) or ""
            raise EvalUsageError(f"no scene `{args.scene}` in `{args.file}`; {hint} (scenes: "
                                 f"{', '.join(s.name for s in own) or 'none'})".replace("; (", " ("))
        sc = lib.scenes[args.scene]
    elif len(own) == 1:
        sc = own[0]
    else:
        raise EvalUsageError(f"pick a scene with --scene NAME (scenes of `{args.file}`: "
                             f"{', '.join(s.name for s in own) or 'none'})")
    registry = default_registry()
    sweeps = [parse_param(spec, lib, sc, registry) for spec in args.param]
    seen: dict[str, str] = {}
    for s in sweeps:
        if s.name in seen:
            raise EvalUsageError(f"--param {s.name} is given twice")
        seen[s.name] = s.given
    points = grid(sweeps)
    for point in points:  # every value checked before anything runs
        check_point(lib, sc, point, registry)
    targets = targets_of(sc, args.planner)
    job_path = str(path.resolve())
    root = str(project_root(path))
    if kind.startswith("ray://"):  # the current folder is shipped as the job's working_dir: relative paths
        rel = os.path.relpath(path.resolve())
        if rel.startswith(".."):
            raise EvalUsageError(f"with a Ray cluster the scene file must be inside the current folder (it is "
                                 f"shipped to the cluster as the job's working_dir): `{args.file}` is not")
        job_path = rel
        root = os.path.relpath(root) if not os.path.relpath(root).startswith("..") else "."
    ev = Evaluation(_display(path), sc, sweeps, points, targets,
                    list(range(sc.seed, sc.seed + args.seeds)), executor=kind)
    plan_jobs(ev, job_path, root)
    executor = _executor(kind, args.workers, len(ev.jobs))
    ev.workers = int(getattr(executor, "workers", 1))
    show = args.progress or (not args.quiet and bool(getattr(sys.stderr, "isatty", lambda: False)()))
    try:
        run(ev, executor, progress=show)
    finally:
        if not ev.interrupted:
            executor.close()
    data = ev.to_json()
    if args.output is not None:
        write_atomic(Path(args.output), json.dumps(data, indent=2) + "\n")
    if args.plot is not None and ev.done:
        write_plot(ev, Path(args.plot))
    if args.format == "json":
        print(json.dumps(data, indent=2))
    else:
        print(render_text(ev))
        if args.plot is not None and ev.done:
            print(f"plot: {args.plot}")
    if ev.interrupted:
        print("tactic: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    return EXIT_OK


def _executor(kind: str, workers: int | None, jobs: int) -> Executor:
    if kind == "local":
        n = local_cores() if workers is None else workers
        return make_executor(n, jobs)
    return make_executor(workers, jobs, kind)


def _display(path: Path) -> str:
    try:
        rel = os.path.relpath(path)
    except ValueError:
        return str(path)
    return str(path) if rel.startswith("..") else rel
