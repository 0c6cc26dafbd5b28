"""The live planner's problem factory: the planner's world for an observed field and set of robots
(:class:`LiveProblem`), built from a scene (:func:`scene_problem_factory`) with the robots the scene lacks as
short constant-velocity obstacles (:class:`ObstacleAgent`)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..stp.team import mirror_world
from ..world.field import Field
from ..world.types import RobotAction, RobotId, WorldState
from .problem import Problem


@dataclass
class ObstacleAgent:
    """A robot the scene does not drive (an opponent, or one of ours without a tactic): in the planner it keeps
    its observed velocity for ``frames`` frames (a short constant-velocity prediction), then brakes."""

    robot: RobotId
    frames: int = 18
    ours: bool = False

    def initial(self, ctx: Any, rng: np.random.Generator) -> int:
        return self.frames

    def tick(self, ctx: Any, state: int, rng: np.random.Generator) -> tuple[RobotAction, int, bool, None]:
        if state <= 0:
            return RobotAction(frame="field"), 0, False, None
        r = ctx.world.robots[self.robot]
        return RobotAction(vx=r.vx, vy=r.vy, w=r.w, frame="field"), state - 1, False, None


ProblemFactory = Callable[[Field, WorldState, tuple[RobotId, ...]], "LiveProblem | None"]


@dataclass
class LiveProblem:
    """The planner's problem for one observed field and set of robots, plus a second controller for the
    loop's reactive fallback (controllers reuse per-agent contexts, so the two threads must not share one)."""

    problem: Problem
    reactive: Any  # runtime.stp.team.Controller over the same agents
    scene_agents: int  # the first agents are the scene's; the rest are obstacles
    key: tuple[Any, ...]

    def initial_ctrl(self, ws: WorldState, rng: np.random.Generator,
                     old: tuple[Any, ...] | None = None) -> tuple[Any, ...]:
        """Tactic states for ``ws``: the scene agents' from ``old`` where known, fresh ones for the rest
        (an agent whose robot is absent keeps None until it appears)."""
        ctl = self.reactive
        out = []
        for k, agent in enumerate(ctl.agents):
            prev = old[k] if old is not None and k < self.scene_agents and k < len(old) else None
            if prev is not None:
                out.append(prev)
            elif agent.robot in ws.robots:
                ctx = ctl._ctx(mirror_world(ws) if getattr(agent, "mirrored", False) else ws, agent.robot)
                out.append(agent.initial(ctx, rng))
            else:
                out.append(None)
        return tuple(out)


def scene_problem_factory(scene: Any, library: Any, goal: Any, goal_text: str, *,
                          predict_frames: int = 18) -> ProblemFactory:
    """Builds the planner's problem on a given field, holding the scene's robots that ``ws`` shows plus the
    ``extras`` (robots the scene lacks) as :class:`ObstacleAgent` s; None when none of our robots is present."""
    from ..scene import SceneRun, build_scene
    from ..stp.team import Controller
    from ..world.physics import SimWorld

    def make(field: Field, ws: WorldState, extras: tuple[RobotId, ...]) -> LiveProblem | None:
        run = build_scene(scene, library, field=field)
        scene_ids = run.world.robot_ids
        present = tuple(r for r in scene_ids if r in ws.robots)
        ours = [a.robot for a in run.controller.agents if a.ours]
        if not any(r in ws.robots for r in ours):
            return None
        robots = {rid: ws.robots[rid] for rid in (*present, *extras)}
        specs = {rid: s for rid, s in run.world.robot_specs.items() if rid in robots and rid.team == "blue"}
        calibrated = run.world_spec  # issue 16: the spec file's ball and robots (its delay is predicted away)
        world = SimWorld(field, robots, ws.ball, robot_specs=specs, t=ws.t,
                         robot_spec=calibrated.robot if calibrated is not None else None,
                         ball_spec=calibrated.ball if calibrated is not None else None)
        agents = list(run.controller.agents)
        n_scene = len(agents)
        agents += [ObstacleAgent(rid, predict_frames) for rid in extras]
        ctl = Controller(field, agents, specs=dict(world.robot_specs))
        # the loop's reactive fallback runs in the loop's thread, the search in its own: each has its own agents
        # (tactic objects keep compiled code and per-robot caches), built from the scene a second time
        mine = list(build_scene(scene, library, field=field).controller.agents)
        mine += [ObstacleAgent(rid, predict_frames) for rid in extras]
        reactive = Controller(field, mine, specs=dict(world.robot_specs))
        # the scene's goalkeeper stays exempt from the defense-area rule (it was dropped here: the live planner
        # refused every plan of the keeper re-entering its own area, and its trees died where it moved inside)
        live_run = SceneRun(run.scene, world, ctl, run.me, run.registry, goalkeeper=run.goalkeeper)
        problem = Problem.from_scene(live_run, goal, goal_text)
        return LiveProblem(problem, reactive, n_scene, (field, tuple(sorted(robots))))

    return make
