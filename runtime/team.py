"""Who drives which robot: tactics (ours or an opponent's), scripted paths, velocity profiles; plays.

A ``Controller`` turns a world picture into every controlled robot's action each frame. Its state
is a tuple of per-agent values (immutable), so planners store it in a node by reference.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from dataclasses import field as dc_field
from typing import Any, Protocol

import numpy as np

from tactic_dsl import model as m
from tactic_dsl.registry import Registry

from .context import Context
from .evaluate import EvaluationError
from .tactics import BoundTactic, Switch, TacticState, bind_params
from .world.field import Field
from .world.types import BallState, RobotAction, RobotId, RobotState, WorldState


class Agent(Protocol):
    @property
    def robot(self) -> RobotId: ...

    @property
    def ours(self) -> bool:  # counted in b_AND and driven by the planner's tactics
        ...

    def initial(self, ctx: Context, rng: np.random.Generator) -> Any: ...

    def tick(self, ctx: Context, state: Any, rng: np.random.Generator) -> tuple[RobotAction, Any, bool,
                                                                                 Switch | None]: ...


@dataclass
class TacticAgent:
    """A robot running a tactic. ``mirrored``: an opponent's tactic sees the field from its side."""

    tactic: BoundTactic
    ours: bool = True
    mirrored: bool = False

    @property
    def robot(self) -> RobotId:
        return self.tactic.robot

    def initial(self, ctx: Context, rng: np.random.Generator) -> TacticState:
        return self.tactic.initial(ctx, rng)

    def tick(self, ctx: Context, state: TacticState, rng: np.random.Generator
             ) -> tuple[RobotAction, TacticState, bool, Switch | None]:
        a, s, sw = self.tactic.tick(ctx, state, rng)
        return a, s, s.busy, sw


_FIELD_STOP = RobotAction(frame="field")


@dataclass
class PathAgent:
    """Follows waypoints at a speed (field-frame velocity commands), optionally looping."""

    robot: RobotId
    points: list[tuple[float, float]]
    speed: float
    loop: bool = False
    ours: bool = False
    tolerance: float = 0.05

    def initial(self, ctx: Context, rng: np.random.Generator) -> int:
        return 0

    def tick(self, ctx: Context, state: int, rng: np.random.Generator) -> tuple[RobotAction, int, bool, None]:
        r = ctx.world.robots[self.robot]
        i = state
        while i < len(self.points):
            tx, ty = self.points[i]
            if math.hypot(tx - r.x, ty - r.y) > self.tolerance:
                break
            i += 1
            if i == len(self.points) and self.loop:
                i = 0
                break
        if i >= len(self.points):
            return _FIELD_STOP, i, False, None
        tx, ty = self.points[i]
        dx, dy = tx - r.x, ty - r.y
        d = math.hypot(dx, dy)
        v = min(self.speed, 2.0 * d)  # slow down near the point
        return _new(RobotAction, (v * dx / d, v * dy / d, 0.0, "field", 0.0, False, False)), i, True, None


@dataclass
class DrivesAgent:
    """Commands a constant field-frame velocity (a velocity profile)."""

    robot: RobotId
    vx: float
    vy: float
    ours: bool = False

    def initial(self, ctx: Context, rng: np.random.Generator) -> None:
        return None

    def tick(self, ctx: Context, state: None, rng: np.random.Generator) -> tuple[RobotAction, None, bool, None]:
        return _new(RobotAction, (self.vx, self.vy, 0.0, "field", 0.0, False, False)), None, True, None


@dataclass
class Controller:
    """All agents of a run. ``act`` is the per-frame step shared by `tactic sim`, the planner and scene tests."""

    field: Field
    agents: list[Agent]
    specs: dict[RobotId, Any] = dc_field(default_factory=dict)

    def __post_init__(self) -> None:
        self.regions = self.field.regions
        self._mirrored = tuple(bool(getattr(a, "mirrored", False)) for a in self.agents)
        self._any_mirrored = any(self._mirrored)
        # one context per agent, reused every frame (skills keep nothing of it between ticks); a tactic agent's
        # tactic is ticked directly
        self._slots = tuple((a.tactic.tick if isinstance(a, TacticAgent) else a.tick, isinstance(a, TacticAgent),
                             a.robot, a.ours, mir, self._ctx(None, a.robot))  # type: ignore[arg-type]
                            for a, mir in zip(self.agents, self._mirrored, strict=True))
        self._last_mirror: tuple[WorldState | None, WorldState | None] = (None, None)

    def _ctx(self, world: WorldState, robot: RobotId) -> Context:
        return Context(world, self.field, self.regions, robot, spec=self.specs.get(robot))

    def initial(self, world: WorldState, rng: np.random.Generator) -> tuple[Any, ...]:
        mirrored = mirror_world(world) if self._any_mirrored else world
        return tuple(a.initial(self._ctx(mirrored if mir else world, a.robot), rng)
                     for a, mir in zip(self.agents, self._mirrored, strict=True))

    def act(self, world: WorldState, states: tuple[Any, ...], rng: np.random.Generator
            ) -> tuple[dict[RobotId, RobotAction], tuple[Any, ...], bool, list[Switch]]:
        """Actions of every agent's robot, the next states, b_AND over our robots, and state switches."""
        actions: dict[RobotId, RobotAction] = {}
        new: list[Any] = []
        busy_all = True
        switches: list[Switch] = []
        mirrored = world
        if self._any_mirrored:
            last = self._last_mirror
            if last[0] is world:
                mirrored = last[1]  # type: ignore[assignment]
            else:
                mirrored = mirror_world(world)
                self._last_mirror = (world, mirrored)
        robots = world.robots
        memo: dict[int, Any] = {}  # world queries shared by the robots that see this picture
        memo_m: dict[int, Any] = {}
        for (tick, tactic, rid, ours, mir, ctx), st in zip(self._slots, states, strict=True):
            if rid not in robots:
                new.append(st)
                continue
            if mir:
                ctx.world = ctx.memo_world = mirrored
                ctx.memo = memo_m
            else:
                ctx.world = ctx.memo_world = world
                ctx.memo = memo
            if tactic:
                a, s, sw = tick(ctx, st, rng)  # type: ignore[misc]
                busy = s[4]
            else:
                a, s, busy, sw = tick(ctx, st, rng)  # type: ignore[misc]
            if mir and a[3] == "field":
                vx, vy, w, fr, kick, chip, drib = a
                a = _new(RobotAction, (-vx, -vy, w, fr, kick, chip, drib))
            actions[rid] = a
            new.append(s)
            if ours and not busy:
                busy_all = False
            if sw is not None:
                switches.append(sw)
        return actions, tuple(new), busy_all, switches

    def tactic_agents(self) -> list[TacticAgent]:
        return [a for a in self.agents if isinstance(a, TacticAgent)]


def mirror_world(w: WorldState) -> WorldState:
    """The world seen from the other team's side: rotated by 180 degrees about the centre spot.

    Robots and ball are built as the named tuples they are with ``tuple.__new__`` (no keyword parsing): this
    runs every frame a mirrored tactic is ticked."""
    b = w.ball
    new = _new
    state = RobotState
    pi, tau = math.pi, 2 * math.pi
    robots = {k: new(state, (-r.x, -r.y, (r.theta + pi + pi) % tau - pi, -r.vx, -r.vy, r.w, r.has_ball))
              for k, r in w.robots.items()}
    return WorldState(w.t, new(BallState, (-b.x, -b.y, -b.vx, -b.vy, b.z)), robots)


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


_new = tuple.__new__


def _role_anchor(role: m.Role, play_params: dict[str, Any], world: WorldState, registry: Registry
                 ) -> tuple[float, float]:
    """Where a role's robot should come from: the first constant point among the role's arguments (a
    receiver's spot), else the ball."""
    from .evaluate import bind, is_constant

    for expr in role.args.values():
        if is_constant(expr, play_params, registry):
            v = bind(expr, play_params, registry)(None)  # type: ignore[arg-type]
            if type(v) is tuple:
                return v  # type: ignore[no-any-return]
    return (world.ball.x, world.ball.y)


def assign_play(play: m.Play, args: dict[str, m.Expr], library: m.Library, robots: list[RobotId],
                world: WorldState, registry: Registry) -> list[TacticAgent]:
    """Put a play's tactics on robots: pinned roles by shirt number first; the other roles by cost, the
    assignment with the least total distance from the robots to their roles' anchors (a role's first
    constant point argument, else the ball); on a tie the earlier roles get the nearer robots."""
    params = bind_params(play.params, args, {}, registry, f"play `{play.name}`")
    free = sorted(robots)
    chosen: dict[str, RobotId] = {}
    for role in play.roles:
        if role.robot is not None:
            rid = next((r for r in free if r.id == role.robot), None)
            if rid is None:
                raise EvaluationError(f"play `{play.name}`: role `{role.name}` needs robot {role.robot}, which is "
                                      "not on the field")
            chosen[role.name] = rid
            free.remove(rid)
    open_roles = [r for r in play.roles if r.robot is None]
    if len(open_roles) > len(free):
        raise EvaluationError(f"play `{play.name}`: no robot left for role `{open_roles[len(free)].name}`")
    if open_roles:
        anchors = [_role_anchor(r, params, world, registry) for r in open_roles]
        best: tuple[tuple[float, tuple[float, ...]], tuple[RobotId, ...]] | None = None
        for perm in itertools.permutations(free, len(open_roles)):  # plays have a handful of roles
            dists = tuple(math.hypot(world.robots[rid].x - ax, world.robots[rid].y - ay)
                          for rid, (ax, ay) in zip(perm, anchors, strict=True))
            key = (round(sum(dists), 9), dists)  # least total; on a tie, earlier roles get nearer robots
            if best is None or key < best[0]:
                best = (key, perm)
        assert best is not None
        for role, rid in zip(open_roles, best[1], strict=True):
            chosen[role.name] = rid
    agents = []
    for role in play.roles:
        tactic = library.tactics.get(role.tactic)
        if tactic is None:
            raise EvaluationError(f"play `{play.name}`: unknown tactic `{role.tactic}`")
        agents.append(TacticAgent(BoundTactic(tactic, chosen[role.name], role.args, registry, outer=params)))
    return agents
