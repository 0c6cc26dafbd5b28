"""Scenes: a compiled ``model.Scene`` becomes a world, a controller and the scene's conditions.

Our team is blue and attacks +x; opponents are yellow. In a scene's conditions (goal, expectations)
`self` is our robot with the lowest shirt number.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from tactic_dsl import model as m
from tactic_dsl.registry import Registry

from .game.script import ScriptedReferee, ScriptError, scene_calls
from .game.state import KEEPER_ROLES
from .stp.closures import EvaluationError, Fn, bind
from .stp.context import Context
from .stp.plays import assign_play
from .stp.registry import default_registry
from .stp.tactics import BoundTactic
from .stp.team import Agent, Controller, DrivesAgent, PathAgent, TacticAgent
from .world.delay import make_world
from .world.field import Field
from .world.physics import SimWorld
from .world.spec import RobotSpec, SpecError, SpecFileError, WorldSpec, load_spec_file
from .world.types import BallState, RobotId, RobotState, Team, WorldState

OURS: Team = "blue"
THEIRS: Team = "yellow"


class SceneError(ValueError):
    """A scene that compiles but cannot be set up (e.g. a play needing more robots); message says why."""


@dataclass
class SceneRun:
    """Everything needed to run or plan a scene from its initial state."""

    scene: m.Scene
    world: SimWorld
    controller: Controller
    me: RobotId  # `self` in the scene's conditions
    registry: Registry
    world_spec: WorldSpec | None = None  # the spec file in force (scene's `spec "FILE"` or --spec), if any
    goalkeeper: RobotId | None = None  # ours allowed in our defense area (see `keeper_of`)
    referee: ScriptedReferee | None = None  # the scene's scripted referee (`referee ... at T` lines), if any

    def condition(self, expr: m.Expr) -> Fn:
        """A scene condition as ``fn(ctx) -> bool``; build the context with ``context(world_state)``."""
        return bind(expr, {}, self.registry)

    def context(self, ws: WorldState) -> Context:
        return Context(ws, self.world.field, self.controller.regions, self.me)

    def initial(self, rng: np.random.Generator) -> tuple[Any, ...]:
        return self.controller.initial(self.world.state(), rng)


def build_scene(scene: m.Scene, library: m.Library, registry: Registry | None = None,
                field: Field | None = None, world_spec: WorldSpec | None = None,
                command_delay: bool = True) -> SceneRun:
    """The scene's world and controller. ``world_spec`` (e.g. ``--spec FILE``) replaces the scene's own
    ``spec "FILE"``; the file's robot values apply to every robot, the scene's ``spec name = value`` lines on
    top to ours. ``command_delay=False`` drops the robots' command delay (a planner that predicts it away)."""
    reg = registry or default_registry()
    fld = field or Field.division(scene.division)
    if world_spec is None and scene.spec_file:
        try:
            world_spec = load_spec_file(scene.spec_file)
        except SpecFileError as e:
            raise SceneError(f"scene `{scene.name}` ({scene.file}:{scene.line}): {e}") from None
    base = world_spec.robot if world_spec is not None else RobotSpec()
    if not command_delay and base.command_delay:
        base = base.model_copy(update={"command_delay": 0.0})
    try:
        spec = RobotSpec.build(**(base.model_dump() | scene.spec)) if scene.spec else base
    except SpecError as e:
        raise SceneError(f"scene `{scene.name}` ({scene.file}:{scene.line}): robot spec: {e}") from None
    robots: dict[RobotId, RobotState] = {}
    for p in scene.robots:
        rid = RobotId(THEIRS if p.opponent else OURS, p.id)
        robots[rid] = RobotState(p.x, p.y, p.theta, p.vx, p.vy, 0.0)
    ours = sorted(r for r in robots if r.team == OURS)
    if not ours:
        raise SceneError(f"scene `{scene.name}` places none of our robots")
    specs = {rid: spec for rid in ours}
    try:
        world = make_world(fld, robots, BallState(scene.ball[0], scene.ball[1], *scene.ball_velocity),
                           robot_spec=base, robot_specs=specs,
                           ball_spec=world_spec.ball if world_spec is not None else None)
    except (ValueError, SpecError) as e:
        raise SceneError(f"scene `{scene.name}` ({scene.file}:{scene.line}): {e}") from None
    ws = world.state()
    agents: list[Agent] = []
    try:
        if scene.playbook is not None:  # plays chosen every frame by the game state (runtime/stp/playbook.py)
            from .stp.playbook import playbook_agents

            book = library.playbooks.get(scene.playbook)
            if book is None:
                raise SceneError(f"scene `{scene.name}`: unknown playbook `{scene.playbook}`")
            agents.extend(playbook_agents(book, library, ours, reg, fld, specs))
        if scene.play is not None:
            play = library.plays.get(scene.play.tactic)
            if play is None:
                raise SceneError(f"scene `{scene.name}`: unknown play `{scene.play.tactic}`")
            agents.extend(assign_play(play, scene.play.args, library, ours, ws, reg, fld))
        for p in scene.robots:
            rid = RobotId(THEIRS if p.opponent else OURS, p.id)
            b = p.behaviour
            if isinstance(b, m.Runs):
                tactic = library.tactics.get(b.tactic)
                if tactic is None:
                    raise SceneError(f"scene `{scene.name}`: unknown tactic `{b.tactic}`")
                agents.append(TacticAgent(BoundTactic(tactic, rid, b.args, reg), ours=not p.opponent,
                                          mirrored=p.opponent))
            elif isinstance(b, m.PathBehaviour):
                agents.append(PathAgent(rid, list(b.points), b.speed, b.loop, ours=not p.opponent))
            elif isinstance(b, m.Drives):
                agents.append(DrivesAgent(rid, b.vx, b.vy, ours=not p.opponent))
    except EvaluationError as e:
        raise SceneError(f"scene `{scene.name}` ({scene.file}:{scene.line}): {e}") from None
    controller = Controller(fld, agents, specs=dict(world.robot_specs))
    keeper = keeper_of(scene, library, agents)
    return SceneRun(scene, world, controller, ours[0], reg, world_spec, keeper, scripted_referee(scene, keeper))


def scripted_referee(scene: m.Scene, keeper: RobotId | None) -> ScriptedReferee | None:
    """The scene's `referee` lines as a scripted referee (our goalkeeper the scene's), or None without any."""
    calls = scene_calls(scene)
    if not calls:
        return None
    try:
        return ScriptedReferee(calls, team=OURS, division=scene.division,
                               keeper=keeper.id if keeper is not None else None)
    except ScriptError as e:
        raise SceneError(f"scene `{scene.name}` ({scene.file}:{scene.line}): {e}") from None


def keeper_of(scene: m.Scene, library: m.Library, agents: list[Agent]) -> RobotId | None:
    """Our goalkeeper, the one robot of ours the defense-area rule exempts (in a game: the shirt number the
    team announces to the game controller, which a live run takes from the referee's ``TeamInfo``): the scene's
    `goalkeeper N`; else under a playbook, the robot its plays pin a `goalkeeper` or `keeper` role on (`on robot
    N`, the same in every play); else the robot a play's role of that name is on; None when there is none or
    several (a tactic's name does not make a keeper)."""
    if scene.goalkeeper is not None:
        return RobotId(OURS, scene.goalkeeper)
    book = library.playbooks.get(scene.playbook) if scene.playbook is not None else None
    if book is not None:  # a playbook: the robot its plays pin a keeper role on (the same in every play)
        pins = {r.robot for e in book.entries for r in library.plays[e.play].roles
                if e.play in library.plays and r.name in KEEPER_ROLES and r.robot is not None}
        ours = {a.robot for a in agents if a.ours}
        keeper = next((rid for rid in ours if pins == {rid.id}), None)
        return keeper
    play = library.plays.get(scene.play.tactic) if scene.play is not None else None
    if play is not None:  # the play's agents come first, in the order of its roles
        by_role = [a.robot for role, a in zip(play.roles, agents, strict=False) if role.name in KEEPER_ROLES]
        if by_role:
            return by_role[0] if len(by_role) == 1 else None
    return None
