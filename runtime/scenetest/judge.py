"""Judge expectations on one rollout: did ``eventually``/``always``/``never``/``at`` hold, when, and why.

One rollout serves every expectation of a scene for a seed; the frames are scanned once.

Semantics (times are world times from the start of the rollout, frames every 1/60 s; frame 0 is the
initial state):

* ``eventually C within T``: some frame with ``t <= T`` satisfies C (reported: the first such time);
* ``always C``: every frame of the scene's duration satisfies C (reported on failure: the first frame
  that does not);
* ``never C``: no frame of the scene's duration satisfies C (on failure: the first frame that does);
* ``C at T``: the frame nearest to T satisfies C.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

from tactic_dsl import model as m

from ..game.rules import BALL_RADIUS, PLACEMENT_TIME, PLACEMENT_TOLERANCE, RuleMonitor
from ..game.script import scene_calls
from ..rollout import Rollout
from ..scene import OURS, SceneRun
from ..stp.team import TacticAgent
from .explain import ClosestApproach, explain, pretty

ROLLOUT_KINDS = ("eventually", "always", "never", "at", "rules", "placed")
RULE_KINDS = ("rules", "placed")  # judged on the game's rules and the scripted referee (``_judge_rules``)
_EPS = 1e-9


@dataclass(frozen=True)
class SeedOutcome:
    """One expectation on one seed."""

    seed: int
    held: bool
    time: float | None  # the deciding time: first success (eventually), first violation (always/never), T (at)
    reason: str  # one line, e.g. "first violated at 1.23 s"
    values: tuple[str, ...] = ()  # the condition's parts at the deciding frame (failures only)
    error: str | None = None  # the scene could not be run or judged: the message


@dataclass(frozen=True)
class TimelineEntry:
    t: float
    robot: str
    tactic: str
    source: str | None  # None: the tactic's start state at t = 0
    target: str
    skill: str
    why: str
    probability: float

    def render(self) -> str:
        skill = f" [{self.skill}]" if self.skill else ""
        if self.source is None:
            return f"{self.t:7.2f} s  {self.robot:<8} {self.tactic}: starts in {self.target}{skill}"
        p = f" (p={self.probability:.2g})" if self.probability < 1.0 else ""
        return (f"{self.t:7.2f} s  {self.robot:<8} {self.tactic}: {self.source} -> {self.target}{skill}{p}"
                f"  when {self.why}")


@dataclass
class _Track:
    exp: m.Expectation
    fn: object
    done: bool = False
    outcome: SeedOutcome | None = None
    closest: ClosestApproach | None = None
    last_ctx: object = None
    extra: list[str] = field(default_factory=list)


def rollout_seconds(scene: m.Scene, expectations: Sequence[m.Expectation]) -> float:
    """How long to run so every expectation can be decided: the scene's duration or a later deadline."""
    t = scene.duration
    for e in expectations:
        if e.kind in ("eventually", "at") and e.time is not None:
            t = max(t, e.time)
        if e.kind == "placed" and e.time is not None:
            calls = [c.t for c in scene_calls(scene) if _placement_ours(c.command)]
            t = max([t] + [c + e.time for c in calls])
    return t


def timeline(run: SceneRun, ro: Rollout) -> list[TimelineEntry]:
    """Each tactic's start state, then every state switch of the rollout, in time order."""
    skills: dict[tuple[str, str], str] = {}
    out: list[TimelineEntry] = []
    t0 = ro.frames[0].t if ro.frames else 0.0
    for agent in run.controller.tactic_agents():
        bt = agent.tactic
        stack = [bt]  # the tactic and the sub-tactics its states run (their switches are in the timeline too)
        while stack:
            b = stack.pop()
            for st in b.states:
                skills[(b.tactic.name, st.name)] = st.skill_name or st.kind
                if st.child is not None:
                    stack.append(st.child)
        start = bt.states[bt.start]
        who = str(agent.robot) + ("" if agent.ours else " (opp)")
        out.append(TimelineEntry(t0, who, bt.tactic.name, None, start.name, start.skill_name or start.kind, "", 1.0))
    ours = {str(a.robot): a.ours for a in run.controller.agents if isinstance(a, TacticAgent)}
    for s in ro.switches:
        who = str(s.robot) + ("" if ours.get(str(s.robot), True) else " (opp)")
        out.append(TimelineEntry(s.t, who, s.tactic, s.source, s.target, skills.get((s.tactic, s.target), ""),
                                 s.why, s.probability))
    return out


def judge(run: SceneRun, ro: Rollout, expectations: Sequence[m.Expectation]) -> list[SeedOutcome]:
    """Decide every rollout expectation on the frames of ``ro``."""
    if any(e.kind in RULE_KINDS for e in expectations):
        ruled = {id(e): o for e, o in zip([e for e in expectations if e.kind in RULE_KINDS],
                                          _judge_rules(run, ro, [e for e in expectations if e.kind in RULE_KINDS]),
                                          strict=True)}
        plain = judge(run, ro, [e for e in expectations if e.kind not in RULE_KINDS])
        it = iter(plain)
        return [ruled[id(e)] if e.kind in RULE_KINDS else next(it) for e in expectations]
    reg = run.registry
    duration = run.scene.duration
    half = ro.dt / 2
    tracks: list[_Track] = []
    for e in expectations:
        if e.kind not in ROLLOUT_KINDS:
            raise ValueError(f"`{e.kind}` expectations are not judged on rollouts")
        tr = _Track(e, run.condition(e.condition))
        if e.kind == "eventually":
            tr.closest = ClosestApproach(e.condition, reg)
        tracks.append(tr)
    for ws in ro.frames:
        if all(tr.done for tr in tracks):
            break
        ctx = run.context(ws)
        t = ws.t
        for tr in tracks:
            if tr.done:
                continue
            e = tr.exp
            if e.kind == "eventually":
                deadline = e.time if e.time is not None else duration
                if t > deadline + _EPS:
                    tr.done = True
                    tr.outcome = _missed(ro.seed, e, deadline, tr)
                    continue
                if tr.fn(ctx):  # type: ignore[operator]
                    tr.done = True
                    tr.outcome = SeedOutcome(ro.seed, True, t, f"held at {t:.2f} s")
                    continue
                assert tr.closest is not None
                tr.closest.update(ctx)
                tr.last_ctx = ctx
            elif e.kind in ("always", "never"):
                if t > duration + _EPS:
                    tr.done = True
                    continue
                v = bool(tr.fn(ctx))  # type: ignore[operator]
                if v != (e.kind == "always"):
                    tr.done = True
                    what = "false" if e.kind == "always" else "true"
                    tr.outcome = SeedOutcome(ro.seed, False, t, f"`{e.text}` is first {what} at {t:.2f} s",
                                             tuple(explain(e.condition, ctx, reg)))
            else:  # at
                assert e.time is not None
                if t >= e.time - half:
                    tr.done = True
                    v = bool(tr.fn(ctx))  # type: ignore[operator]
                    tr.outcome = SeedOutcome(ro.seed, v, t, f"{'held' if v else 'did not hold'} at {t:.2f} s",
                                             () if v else tuple(explain(e.condition, ctx, reg)))
    out = []
    end = ro.frames[-1].t if ro.frames else 0.0
    for tr in tracks:
        e = tr.exp
        if tr.outcome is not None:
            out.append(tr.outcome)
        elif e.kind == "eventually":
            out.append(_missed(ro.seed, e, e.time if e.time is not None else duration, tr))
        elif e.kind == "at":
            out.append(SeedOutcome(ro.seed, False, end, f"the rollout ended at {end:.2f} s, before {e.time:g} s",
                                   error="rollout too short"))
        else:
            span = min(end, duration)
            out.append(SeedOutcome(ro.seed, True, None,
                                   f"{'held' if e.kind == 'always' else 'stayed false'} for all {span:.2f} s"))
    return out


def _placement_ours(command: str) -> bool:
    words = command.lower().replace("-", "_").split()
    return (words == ["ball_placement", "us"]) or command.upper() == f"BALL_PLACEMENT_{OURS.upper()}"


PLACED_SPEED = 0.1  # m/s: the ball is at rest below this
PLACED_CLEARANCE = 0.05  # m: after placing, our robots keep this far from the ball (the game controller's rule)


def _judge_rules(run: SceneRun, ro: Rollout, expectations: Sequence[m.Expectation]) -> list[SeedOutcome]:
    """`expect no rule violations`: no robot of ours breaks a rule of the game state (runtime.game.rules, with its
    grace after each command; touching and double touch over time) in any frame of the scene's duration.
    `expect placed within TOL within T`: after each `referee ball_placement us` line the ball comes to rest within
    TOL of its target, our robots 0.05 m clear of it, within T of the command."""
    duration = run.scene.duration
    field = run.world.field
    keeper = run.goalkeeper.id if run.goalkeeper is not None else None
    radius = max((sp.radius for rid, sp in run.world.robot_specs.items() if rid.team == OURS), default=0.09)
    out: list[SeedOutcome] = []
    for e in expectations:
        if e.kind == "rules":
            mon = RuleMonitor(field, OURS, keeper=keeper, radius=radius, division=run.scene.division)
            for ws in ro.frames:
                if ws.t > duration + _EPS:
                    break
                mon.feed(ws)
            if mon.found:
                first = mon.found[0]
                more = [str(v) for v in mon.found[:8]]
                if len(mon.found) > 8:
                    more.append(f"... {len(mon.found) - 8} more")
                out.append(SeedOutcome(ro.seed, False, first.t, f"first rule violation at {first.t:.2f} s: {first}",
                                       tuple(more)))
            else:
                span = min(ro.frames[-1].t if ro.frames else 0.0, duration)
                out.append(SeedOutcome(ro.seed, True, None, f"no rule violation by our robots in {span:.2f} s"))
            continue
        script = run.referee.calls if run.referee is not None else []
        calls = [c for c in script if _placement_ours(c.command)]
        if not calls:
            out.append(SeedOutcome(ro.seed, False, None, "the scene has no `referee ball_placement us` line",
                                   error="no placement to judge"))
            continue
        tol = getattr(e, "tolerance", None)  # `placed within TOL`
        tol = float(tol) if tol is not None else PLACEMENT_TOLERANCE
        limit = e.time if e.time is not None else PLACEMENT_TIME
        verdict: SeedOutcome | None = None
        last = 0.0
        for c in calls:
            target = c.target
            if target is None:
                verdict = SeedOutcome(ro.seed, False, c.t, f"`referee ball_placement us` at {c.t:g} s names no target",
                                      error="no target")
                break
            done_at = None
            best = math.inf
            for ws in ro.frames:
                if ws.t < c.t - _EPS:
                    continue
                if ws.t > c.t + limit + _EPS:
                    break
                b = ws.ball
                d = math.hypot(b.x - target[0], b.y - target[1])
                best = min(best, d)
                if d <= tol and math.hypot(b.vx, b.vy) < PLACED_SPEED and all(
                        math.hypot(r.x - b.x, r.y - b.y) - radius - BALL_RADIUS >= PLACED_CLEARANCE
                        for rid, r in ws.robots.items() if rid.team == OURS):
                    done_at = ws.t
                    break
            if done_at is None:
                verdict = SeedOutcome(ro.seed, False, c.t + limit,
                                      f"the ball was not placed within {tol:g} m of ({target[0]:g}, {target[1]:g}) "
                                      f"within {limit:g} s of {c.t:g} s (nearest {best:.3f} m)")
                break
            last = max(last, done_at)
        out.append(verdict or SeedOutcome(ro.seed, True, last, f"placed at {last:.2f} s"))
    return out


def _missed(seed: int, e: m.Expectation, deadline: float, tr: _Track) -> SeedOutcome:
    values: list[str] = []
    if tr.last_ctx is not None:
        ctx = tr.last_ctx
        values.append(f"at {ctx.world.t:.2f} s (the deadline):")  # type: ignore[attr-defined]
        values.extend("  " + line for line in explain(e.condition, ctx, tr.closest.registry))  # type: ignore[arg-type, union-attr]
    if tr.closest is not None:
        values.extend(tr.closest.lines())
    return SeedOutcome(seed, False, deadline, f"`{e.text}` did not hold within {deadline:g} s", tuple(values))


def describe(e: m.Expectation) -> str:
    """The expectation as written in a scene file (from the compiled tree)."""
    cond = e.text or pretty(e.condition)
    if e.kind == "eventually":
        s = f"eventually {cond} within {e.time:g} s"
    elif e.kind == "always":
        s = f"always {cond}"
    elif e.kind == "never":
        s = f"never {cond}"
    elif e.kind == "at":
        s = f"{cond} at {e.time:g} s"
    elif e.kind == "rules":
        s = "no rule violations"
    elif e.kind == "placed":
        tol = getattr(e, "tolerance", None)
        s = f"placed within {tol if tol is not None else PLACEMENT_TOLERANCE:g} m within {e.time:g} s"
    else:
        s = f"plan reaches {cond}" + (f" within {e.iterations} iterations" if e.iterations else "")
    if e.probability is not None:
        s += f" with probability {e.comparison or '>='} {e.probability:g} over {e.seeds or 1} seeds"
    return s
