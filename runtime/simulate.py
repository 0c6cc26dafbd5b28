"""`tactic sim` without the command line: put a tactic or play on a scene's robots, run it forward (no
planning), and describe the run as a versioned trajectory document (docs/runtime.md, "Trajectory JSON").

Overriding a scene's assignment (``override``):

* a **tactic** replaces the behaviour of one of our robots (``robot``: its shirt number; default the
  scene's ``self``, our lowest-numbered robot). Our other robots keep what the scene gives them; when
  the scene runs a play, the play is dropped and our other robots stand still.
* a **play** replaces the scene's play and every ``runs`` of our robots; its roles are assigned as
  usual (pinned roles by shirt number, the rest nearest-to-the-ball first).

Opponents always keep their scene behaviour.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from tactic_dsl import model as m

from .pictures.canvas import field_doc
from .rollout import DT, Rollout, rollout
from .scene import OURS, THEIRS, SceneError, SceneRun
from .stp.playbook import PlaybookAgent
from .stp.plays import RoleAgent
from .stp.team import DrivesAgent, PathAgent, TacticAgent
from .world.types import RobotId, WorldState

TRAJECTORY_FORMAT = "tactic-sim-trajectory"
TRAJECTORY_VERSION = 1
BALL_COLUMNS = ("x", "y", "vx", "vy", "z")
ROBOT_COLUMNS = ("x", "y", "theta", "vx", "vy", "w", "has_ball")
ACTION_COLUMNS = ("vx", "vy", "w", "frame", "kick_speed", "chip", "dribbler")


def override(scene: m.Scene, library: m.Library, name: str, robot: int | None = None) -> m.Scene:
    """The scene with tactic, play or playbook ``name`` put on our robot(s) instead of its own assignment."""
    ours = sorted(p.id for p in scene.robots if not p.opponent)
    if name in library.plays or name in library.playbooks:
        robots = [p.model_copy(update={"behaviour": None}) if not p.opponent else p for p in scene.robots]
        if name in library.plays:
            return scene.model_copy(update={"robots": robots, "play": m.Runs(tactic=name), "playbook": None})
        return scene.model_copy(update={"robots": robots, "play": None, "playbook": name})
    if name not in library.tactics:
        raise KeyError(name)
    who = ours[0] if robot is None else robot
    if who not in ours:
        raise SceneError(f"scene `{scene.name}` places no robot {who} of ours (ours: "
                         f"{', '.join(map(str, ours)) or 'none'})")
    robots = []
    for p in scene.robots:
        if not p.opponent and p.id == who:
            p = p.model_copy(update={"behaviour": m.Runs(tactic=name)})
        elif not p.opponent and (scene.play is not None or scene.playbook is not None):
            p = p.model_copy(update={"behaviour": None})
        robots.append(p)
    return scene.model_copy(update={"robots": robots, "play": None, "playbook": None})


def describe_agents(run: SceneRun) -> dict[RobotId, str]:
    """What drives each robot, in words (robots with no agent stand still)."""
    out: dict[RobotId, str] = {rid: "stands still" for rid in run.world.robot_ids}
    for a in run.controller.agents:
        if isinstance(a, RoleAgent) and a.director is not None:
            names = sorted({b.tactic.name for b in a.director.roles[a.role].bound})
            out[a.robot] = (f"play {a.director.play.name}, role {a.director.play.roles[a.role].name} (tactics "
                            f"{', '.join(names)})")
        elif isinstance(a, PlaybookAgent):
            plays = sorted({e.play for e in a.director.entries})
            out[a.robot] = f"playbook {a.director.playbook.name} (plays {', '.join(plays)})"
        elif isinstance(a, TacticAgent):
            out[a.robot] = f"tactic {a.tactic.tactic.name}" + (" (its side of the field)" if a.mirrored else "")
        elif isinstance(a, PathAgent):
            out[a.robot] = f"path of {len(a.points)} point(s) at {a.speed:g} m/s" + (", looping" if a.loop else "")
        elif isinstance(a, DrivesAgent):
            out[a.robot] = f"drives ({a.vx:g}, {a.vy:g}) m/s"
    return out


def agent_role(a: Any) -> str:
    """The short name a picture labels a robot with: its play role, its playbook or its tactic ("" otherwise)."""
    if isinstance(a, RoleAgent) and a.director is not None:
        return str(a.director.play.roles[a.role].name)
    if isinstance(a, PlaybookAgent):
        return str(a.director.playbook.name)
    if isinstance(a, TacticAgent):
        return str(a.tactic.tactic.name)
    return ""


@dataclass
class SimResult:
    """A forward run: the rollout plus what `tactic sim` reports about it."""

    run: SceneRun
    rollout: Rollout
    seconds: float
    states: list[dict[RobotId, str]] = field(default_factory=list)  # active tactic state per frame
    goal_at: float | None = None  # first frame time the scene's goal held
    finished: dict[RobotId, tuple[str, str, float]] = field(default_factory=dict)  # terminal (state, kind, t)
    expectations: list[dict[str, Any]] = field(default_factory=list)  # the scene's expectations on this run


def judge_expectations(run: SceneRun, ro: Rollout) -> list[dict[str, Any]]:
    """The scene's rollout expectations (eventually/always/never/at) judged on this one run.

    Scene tests judge them over many seeds (runtime.scenetest); this is the verdict for the run's seed.
    """
    from .scenetest.judge import ROLLOUT_KINDS, describe, judge

    exps = [e for e in run.scene.expects if e.kind in ROLLOUT_KINDS]
    if not exps or not ro.frames:
        return []
    out = []
    for e, o in zip(exps, judge(run, ro, exps), strict=True):
        out.append({"expectation": describe(e), "line": e.line, "held": o.held, "time": o.time, "reason": o.reason})
    return out


def simulate(run: SceneRun, seed: int, seconds: float, *, dt: float = DT, stop_at_goal: bool = False,
             progress: Callable[[float, float], None] | None = None) -> SimResult:
    """Run the scene forward (the reactive STP baseline); track states, the goal and finished tactics.

    ``states[i]`` is each tactic's active state when the action of frame i was chosen (after the clauses
    of frame i fired); the last frame repeats the state carried into it. ``progress(done_s, total_s)`` is
    called after every frame.
    """
    agents = run.controller.agents
    tactic_idx = [(k, a) for k, a in enumerate(agents) if isinstance(a, TacticAgent)]
    goal = run.condition(run.scene.goal) if run.scene.goal is not None else None
    states: list[dict[RobotId, str]] = []
    finished: dict[RobotId, tuple[str, str, float]] = {}
    goal_at: list[float] = []
    frame = [0]

    def reached(ws: WorldState) -> None:
        if goal is not None and not goal_at and goal(run.context(ws)):
            goal_at.append(ws.t)

    def note(ws: WorldState, tstates: tuple[Any, ...]) -> None:
        names = {}
        for k, a in tactic_idx:
            ts = tstates[k]
            names[a.robot] = a.tactic.state_name(ts)
            kind = a.tactic.finished(ts)
            if kind is not None and a.robot not in finished:
                finished[a.robot] = (names[a.robot], kind, ts.entered_at)
        states.append(names)
        reached(ws)
        frame[0] += 1
        if progress is not None:
            progress(frame[0] * dt, seconds)

    def stop(ws: WorldState) -> bool:
        if not frame[0]:
            reached(ws)
        return stop_at_goal and bool(goal_at)

    ro = rollout(run, seed, seconds, dt=dt, stop=stop if goal is not None else None, on_frame=note)
    if states:
        states.append(states[-1])
    else:
        states.append({a.robot: a.tactic.tactic.start for _, a in tactic_idx})
    return SimResult(run, ro, seconds, states, goal_at[0] if goal_at else None, finished,
                     judge_expectations(run, ro))


def _num(v: float) -> float | None:
    return v if math.isfinite(v) else None


def trajectory(res: SimResult, *, include_contacts: bool = True) -> dict[str, Any]:
    """The run as the versioned trajectory document (plain JSON values; floats at full precision)."""
    run, ro = res.run, res.rollout
    sc = run.scene
    f = run.world.field
    agents = describe_agents(run)
    ours = {a.robot for a in run.controller.agents if a.ours}
    robots = []
    for rid in run.world.robot_ids:
        sp = run.world.robot_specs.get(rid)
        robots.append({"name": str(rid), "team": rid.team, "id": rid.id, "ours": rid.team == OURS,
                       "planned": rid in ours, "behaviour": agents[rid],
                       "radius": sp.radius if sp else 0.09,
                       "center_to_dribbler": sp.center_to_dribbler if sp else 0.073})
    frames = []
    refereed = run.referee is not None
    for i, ws in enumerate(ro.frames):
        fr: dict[str, Any] = {
            "t": ws.t,
            "ball": [ws.ball.x, ws.ball.y, ws.ball.vx, ws.ball.vy, ws.ball.z],
            "robots": {str(k): [r.x, r.y, r.theta, r.vx, r.vy, r.w, r.has_ball] for k, r in ws.robots.items()},
            "states": {str(k): v for k, v in (res.states[i] if i < len(res.states) else {}).items()},
        }
        if refereed:  # the game state of the frame (the pictures' timeline row; only for a scripted referee)
            fr["game"] = ws.game.state.value
        if i < len(ro.actions):
            fr["actions"] = {str(k): [a.vx, a.vy, a.w, a.frame, a.kick_speed, a.chip, a.dribbler]
                             for k, a in ro.actions[i].items()}
        frames.append(fr)
    doc: dict[str, Any] = {
        "format": TRAJECTORY_FORMAT,
        "version": TRAJECTORY_VERSION,
        "scene": {"name": sc.name, "file": sc.file, "line": sc.line, "division": sc.division},
        "seed": ro.seed,
        "dt": ro.dt,
        "seconds": res.seconds,
        "duration": ro.duration,
        "stopped_at_goal": ro.stopped_at,
        "field": field_doc(f, run.world.ball_spec.radius),
        "teams": {"ours": OURS, "theirs": THEIRS},
        "columns": {"ball": list(BALL_COLUMNS), "robot": list(ROBOT_COLUMNS), "action": list(ACTION_COLUMNS)},
        "robots": robots,
        "frames": frames,
        "switches": [{"t": s.t, "robot": str(s.robot), "tactic": s.tactic, "from": s.source, "to": s.target,
                      "why": s.why, "probability": s.probability} for s in ro.switches],
        "goal": None if sc.goal is None else {"text": sc.goal_text, "reached_at": res.goal_at},
        "finished": {str(k): {"state": v[0], "kind": v[1], "t": v[2]} for k, v in sorted(res.finished.items())},
        "expectations": res.expectations,
    }
    if refereed:  # the scripted referee's commands (docs/runtime.md: the frames' `game` and this list)
        doc["referee"] = [{"t": c.t, "command": c.command, "target": list(c.target) if c.target else None}
                          for c in run.referee.calls]  # type: ignore[union-attr]
    if include_contacts:
        doc["contacts"] = [{"t": t, "a": c.a, "b": c.b, "impulse": _num(c.impulse),
                            "speed": _num(c.relative_speed)} for t, c in ro.contacts]
    return doc


def same_run(a: Rollout, b: Rollout) -> bool:
    """Bit-for-bit equality of two rollouts' frames, actions and switches."""
    return a.frames == b.frames and a.actions == b.actions and a.switches == b.switches
