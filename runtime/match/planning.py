"""A team of a match planned by BK-BGT on the virtual clock (``tactic match --plan N``).

Each team gets its own :class:`~runtime.planner.closed_loop.LivePlanner` in lockstep (``threaded=False``): every
frame it follows the newest plan step whose prediction matches the team's view of the world, else the team's
own tactics on the observed world (the live planner's commit/fallback semantics, as ``tactic run`` has them),
and after the frame is sent one search cycle of exactly ``N`` expansions runs. The budget counts expansions,
never CPU seconds, so the same seed gives the same match bit for bit however loaded the machine is.

The planner's world is the team's view (it attacks +x there) with the team's robots blue; its agents are the
team's own (its playbook, play or lineup, built a second time for the planner's robots) and the opponents are
short constant-velocity obstacles (``ObstacleAgent``). The goal is ``ball_in(opponent_goal)``: a plan that scores
is followed to the end; otherwise the best node by the goal's robustness (the ball nearer their goal).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from runtime.planner.closed_loop import LivePlanner, LiveProblem, ObstacleAgent
from runtime.planner.planners import BGTPlanner
from runtime.planner.problem import Budget, Problem, Rules, Validity
from runtime.stp.team import Controller
from runtime.world.field import Field
from runtime.world.physics import SimWorld
from runtime.world.types import RobotId, Team, WorldState
from tactic_dsl.registry import Registry

GOAL_TEXT = "ball_in(opponent_goal)"
_BLUE: Team = "blue"


def _goal(registry: Registry | None) -> Any:
    from tactic_dsl.compiler import compile_condition

    return compile_condition(GOAL_TEXT, where="the match planner's goal")


def team_planner(setup: Any, fld: Field, reg: Registry, specs: dict[RobotId, Any], expansions: int, seed: int,
                 agents_of: Any, max_obstacles: int = 8, min_plan: int = 10) -> LivePlanner:
    """A lockstep live planner for the team ``setup`` (a ``TeamSetup``) with ``expansions`` per frame.

    ``agents_of(setup, view, registry, field, specs)`` builds the team's agents (the match's ``_agents``);
    ``max_obstacles``: the opponents the planner keeps, nearest first; ``min_plan``: frames a plan is continued
    along the tactics when the search found nothing better (forced expansions beyond the budget)."""
    if expansions < 1:
        raise ValueError(f"a planner budget of {expansions} expansions per frame: give at least 1 (0: no planner)")
    goal = _goal(reg)
    mine = dataclasses.replace(setup, colour=_BLUE)
    spec_of = {rid.id: s for rid, s in specs.items() if rid.team == setup.colour}

    def make(field: Field, ws: WorldState, extras: tuple[RobotId, ...]) -> LiveProblem | None:
        ours = tuple(sorted(r for r in ws.robots if r.team == _BLUE))
        if not ours:
            return None
        robots = {rid: ws.robots[rid] for rid in (*ours, *extras)}
        blue_specs = {rid: spec_of[rid.id] for rid in ours if rid.id in spec_of}
        world = SimWorld(field, robots, ws.ball, robot_specs=blue_specs, t=ws.t)
        world.set_game(ws.game)
        view = WorldState(ws.t, ws.ball, robots, ws.game)

        def controller() -> Controller:
            agents: list[Any] = list(agents_of(mine, view, reg, field, dict(world.robot_specs)))
            agents += [ObstacleAgent(rid) for rid in extras]
            return Controller(field, agents, specs=dict(world.robot_specs))

        ctl = controller()
        n_team = len(ctl.agents) - len(extras)
        keeper = RobotId(_BLUE, 0) if RobotId(_BLUE, 0) in ours else None
        validity = Validity(field, Rules(), ours, keeper)
        problem = Problem(world, ctl, goal, GOAL_TEXT, ours[0], validity, registry=reg, name=f"match {setup.colour}")
        return LiveProblem(problem, controller(), n_team, (field, tuple(sorted(robots))))

    ids = tuple(RobotId(_BLUE, rid.id) for rid in sorted(specs) if rid.team == setup.colour)
    return LivePlanner(make, BGTPlanner(), Budget(iterations=expansions), seed=seed, team=setup.colour, field=fld,
                       threaded=False, scene_ids=ids, max_obstacles=max_obstacles, min_plan=min_plan)


def planner_stats(planners: list[LivePlanner]) -> dict[str, Any]:
    """What the report says of a team's planners (the one playing and those it replaced): frames that followed a
    plan, frames that fell back to the tactics and why, trees, cycles."""
    misses: dict[str, int] = {}
    for p in planners:
        for k, n in p.misses.items():
            misses[k] = misses.get(k, 0) + n
    return {"followed": sum(p.followed for p in planners), "reactive": sum(p.reactive_frames for p in planners),
            "idle": sum(p.idle_frames for p in planners), "trees": sum(p.replans for p in planners),
            "trees_reaching_goal": sum(p.solved_replans for p in planners),
            "cycles": sum(p.cycles for p in planners), "rebuilds": sum(p.rebuilds for p in planners),
            "guarded": sum(p.guarded for p in planners), "misses": dict(sorted(misses.items()))}


def seed_for(match_seed: int, team: Team) -> int:
    """The team planner's seed: fixed by the match's seed and the colour (two streams, never the same)."""
    return int(np.random.SeedSequence([match_seed, 0 if team == "blue" else 1]).generate_state(1)[0])
