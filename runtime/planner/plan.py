"""The plan: the path root -> goal as time-stamped per-robot actions and skills; versioned JSON; replay."""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict

from ..stp.team import TacticAgent
from ..world.physics import SimWorld
from ..world.types import RobotAction, RobotId, Team, WorldState
from .planners import Result
from .problem import Problem

PLAN_VERSION: Literal[1] = 1


class _M(BaseModel):
    model_config = ConfigDict(extra="forbid")


class RobotCommand(_M):
    vx: float
    vy: float
    w: float
    frame: Literal["robot", "field"]
    kick_speed: float = 0.0
    chip: bool = False
    dribbler: bool = False
    state: str | None = None  # the tactic state (skill) that produced the command
    skill: str | None = None


class Pose(_M):
    x: float
    y: float
    theta: float


class Step(_M):
    t: float  # time at which the commands are applied
    commands: dict[str, RobotCommand]  # our robots, by name ("blue0")
    ball: tuple[float, float]  # positions after the step
    robots: dict[str, Pose]


class PlanStats(_M):
    iterations: int
    nodes: int
    rejected: int
    elapsed: float
    expansions_per_second: float
    widen: int = 0
    deepen: int = 0


class Plan(_M):
    version: Literal[1] = PLAN_VERSION
    scene: str
    goal: str
    planner: str
    seed: int
    dt: float
    solved: bool
    best_score: float  # >= 0 when the goal holds at the end
    start_time: float
    duration: float  # seconds of plan
    start_ball: tuple[float, float]
    start_robots: dict[str, Pose]
    steps: list[Step]
    stats: PlanStats
    rejections: dict[str, int] = {}

    @property
    def frames(self) -> int:
        return len(self.steps)


def _pose(ws: WorldState) -> dict[str, Pose]:
    return {str(k): Pose(x=r.x, y=r.y, theta=r.theta) for k, r in ws.robots.items()}


def extract(problem: Problem, result: Result) -> Plan:
    tree = result.tree
    path = result.path
    ours = set(problem.ours)
    names: dict[RobotId, TacticAgent] = {a.robot: a for a in problem.controller.tactic_agents()}
    agent_index = {a.robot: k for k, a in enumerate(problem.controller.agents)}
    steps: list[Step] = []
    for j in path[1:]:
        parent = tree.parent[j]
        acts = tree.action[j] or {}
        cmds: dict[str, RobotCommand] = {}
        for rid, a in acts.items():
            if rid not in ours:
                continue
            state = skill = None
            ag = names.get(rid)
            if ag is not None:
                ts = tree.ctrl[parent][agent_index[rid]]
                bound = ag.tactic.states[ts.state]
                state, skill = bound.name, bound.skill_name or None
            cmds[str(rid)] = RobotCommand(vx=a.vx, vy=a.vy, w=a.w, frame=a.frame, kick_speed=a.kick_speed,
                                          chip=a.chip, dribbler=a.dribbler, state=state, skill=skill)
        ws = tree.ws[j]
        steps.append(Step(t=tree.ws[parent].t, commands=cmds, ball=(ws.ball.x, ws.ball.y), robots=_pose(ws)))
    root = tree.ws[0]
    end = tree.ws[path[-1]]
    s = result.stats
    return Plan(scene=problem.name, goal=problem.goal_text, planner=result.planner, seed=result.seed, dt=problem.dt,
                solved=result.solved, best_score=result.best_score if math.isfinite(result.best_score) else -1e9,
                start_time=root.t, duration=end.t - root.t, start_ball=(root.ball.x, root.ball.y),
                start_robots=_pose(root), steps=steps,
                stats=PlanStats(iterations=s.iterations, nodes=s.nodes, rejected=s.rejected, elapsed=s.elapsed,
                                expansions_per_second=s.expansions_per_second, widen=s.widen, deepen=s.deepen),
                rejections=result.rejections)


def load_plan(text: str) -> Plan:
    return Plan.model_validate_json(text)


def _robot_id(name: str) -> RobotId:
    team: Team = "blue" if name.startswith("blue") else "yellow"
    return RobotId(team, int(name[len(team):]))


def replay(plan: Plan, problem: Problem, world: SimWorld, seed: int = 0) -> tuple[bool, list[WorldState]]:
    """Execute a plan open loop in ``world`` (at the plan's start state): our robots get the plan's
    commands frame by frame, the opponents their own behaviour. Returns (goal reached, states)."""
    rng = np.random.default_rng(seed)
    ws = world.state()
    ctrl = problem.controller.initial(ws, rng)
    ours = set(problem.ours)
    states = [ws]
    reached = problem.reached(ws)
    for step in plan.steps:
        if reached:
            break
        acts, ctrl, _, _ = problem.controller.act(ws, ctrl, rng)
        actions = {rid: a for rid, a in acts.items() if rid not in ours}
        for name, c in step.commands.items():
            actions[_robot_id(name)] = RobotAction(c.vx, c.vy, c.w, c.frame, c.kick_speed, c.chip, c.dribbler)
        world.step(actions, plan.dt)
        ws = world.state()
        states.append(ws)
        reached = problem.reached(ws)
    return reached, states
