"""Problem definition for planning over tactics (OMPL style): world, initial state, controllers, goal set
X_obj, validity function V(x', L), time step, budgets."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Literal

from tactic_dsl import model as m

from ..game import rules as game_rules
from ..game.state import GameState
from ..scene import SceneRun
from ..stp.closures import bind
from ..stp.context import Context
from ..stp.team import Controller
from ..world.field import Field, Rect
from ..world.physics import SimWorld, Snapshot
from ..world.types import Contact, RobotId, WorldState

DT = 1.0 / 60.0
_RUNNING = GameState.running


@dataclass(frozen=True)
class Rules:
    """Switchable validity rules (the SSL rules a plan must keep)."""

    max_collision_speed: float | None = 1.5  # our robot vs opponent, relative speed, m/s; None: off
    inside_walls: bool = True  # robots and ball stay inside the field walls
    defense_area: bool = True  # only the goalkeeper in our defense area
    opponent_defense_area: bool = False  # none of ours in the opponent's defense area


RULES = ("collision", "walls", "defense_area", "opponent_defense_area")


@dataclass
class Validity:
    """V(x', L): is a new state allowed into the tree? A pure function of the state and the contacts.

    :meth:`check` names the first rule a state breaks and for which body; :meth:`violations` lists every
    state rule broken (not collisions, which are events of a step). A state rule broken by a body in the
    parent state may stay broken in the child (the start state already broke it: the robot may still
    leave, it is not frozen), see :meth:`allows`.
    """

    field: Field
    rules: Rules
    ours: tuple[RobotId, ...]
    goalkeeper: RobotId | None = None

    def __post_init__(self) -> None:
        self._ours_names = {str(r) for r in self.ours}
        self._opp_prefix = "yellow" if self.ours and self.ours[0].team == "blue" else "blue"
        reg = self.field.regions
        self._own_da = reg["own_defense_area"]
        self._opp_da = reg["opponent_defense_area"]
        self._wx, self._wy = self.field.wall_x, self.field.wall_y
        self._checked = tuple(r for r in self.ours if r != self.goalkeeper)
        self._by_keeper: dict[int, tuple[RobotId, ...]] = {}
        self.rejections: dict[str, int] = dict.fromkeys(RULES, 0)
        # the defense areas as boxes when they are rectangles (Rect.contains with no margin, inlined)
        self._own_box = _box(self._own_da)
        self._opp_box = _box(self._opp_da)

    def _exempting(self, ws: WorldState) -> tuple[RobotId, ...]:
        """Our robots the defense-area rule applies to: all but the goalkeeper, the referee's (``ws.game``) when
        it names one, else the scene's."""
        k = ws.game.our_goalkeeper
        if k is None or (self.goalkeeper is not None and self.goalkeeper.id == k):
            return self._checked
        c = self._by_keeper.get(k)
        if c is None:
            c = self._by_keeper[k] = tuple(r for r in self.ours if r.id != k)
        return c

    def __call__(self, ws: WorldState, contacts: list[Contact]) -> bool:
        """Whether the state is valid (counts refusals in ``rejections``; a game rule's name appears once one
        refused a state)."""
        bad = self.check(ws, contacts)
        if bad is not None:
            self.rejections[bad[0]] = self.rejections.get(bad[0], 0) + 1
        return bad is None

    def game_violations(self, ws: WorldState) -> set[tuple[str, str]]:
        """The game state's rules (runtime.game.rules) our robots break in ``ws``, as (rule, body name) pairs
        ("team" for the robot count); none in open play. No grace: a rule the parent state already broke may
        stay broken (``allows``), so a plan is never frozen by where the robots were when the command came."""
        g = ws.game
        if g.state is _RUNNING or not self.ours:
            return set()
        keeper = g.our_goalkeeper if g.our_goalkeeper is not None else \
            self.goalkeeper.id if self.goalkeeper is not None else None
        return {(v.rule, str(v.robot) if v.robot is not None else "team")
                for v in game_rules.violations(g, ws, self.field, self.ours[0].team, keeper=keeper, grace=0.0)}

    def check(self, ws: WorldState, contacts: list[Contact]) -> tuple[str, str] | None:
        """The first rule broken, as (rule, body name), or None when the state is valid."""
        r = self.rules
        if contacts:
            hit = self._collides(contacts)
            if hit is not None:
                return hit
        robots = ws.robots
        if r.inside_walls:
            wx, wy = self._wx, self._wy
            nwx, nwy = -wx, -wy
            b = ws.ball
            if abs(b.x) > wx or abs(b.y) > wy:
                return "walls", "ball"
            for rs in robots.values():  # x, y = rs[0], rs[1]; abs(v) > w is not -w <= v <= w (no NaN in states)
                if not (nwx <= rs[0] <= wx and nwy <= rs[1] <= wy):
                    for rid, rs in robots.items():
                        if abs(rs.x) > wx or abs(rs.y) > wy:
                            return "walls", str(rid)
        if ws.game.state is not _RUNNING:  # the game state's rules (none in open play)
            broken = self.game_violations(ws)
            if broken:
                return min(broken)
        da, oda = r.defense_area, r.opponent_defense_area
        if da or oda:
            own, opp = self._own_box, self._opp_box
            get = robots.get
            if own is not None and opp is not None:  # both rectangles (as in the SSL fields): the boxes unpacked
                ox0, oy0, ox1, oy1 = own
                px0, py0, px1, py1 = opp
                for rid in self._exempting(ws):
                    s = get(rid)
                    if s is None:
                        continue
                    x, y = s[0], s[1]
                    if da and ox0 <= x <= ox1 and oy0 <= y <= oy1:
                        return "defense_area", str(rid)
                    if oda and px0 <= x <= px1 and py0 <= y <= py1:
                        return "opponent_defense_area", str(rid)
                return None
            for rid in self._exempting(ws):
                s = get(rid)
                if s is None:
                    continue
                x, y = s[0], s[1]
                if da and (own[0] <= x <= own[2] and own[1] <= y <= own[3] if own is not None
                           else self._own_da.contains(x, y)):
                    return "defense_area", str(rid)
                if oda and (opp[0] <= x <= opp[2] and opp[1] <= y <= opp[3] if opp is not None
                            else self._opp_da.contains(x, y)):
                    return "opponent_defense_area", str(rid)
        return None

    def violations(self, ws: WorldState) -> set[tuple[str, str]]:
        """Every state rule the state breaks, as (rule, body name) pairs (the game state's rules too)."""
        out: set[tuple[str, str]] = self.game_violations(ws)
        r = self.rules
        if r.inside_walls:
            wx, wy = self._wx, self._wy
            if abs(ws.ball.x) > wx or abs(ws.ball.y) > wy:
                out.add(("walls", "ball"))
            out.update(("walls", str(rid)) for rid, s in ws.robots.items() if abs(s.x) > wx or abs(s.y) > wy)
        for rid in self._exempting(ws):
            s = ws.robots.get(rid)
            if s is None:
                continue
            if r.defense_area and self._own_da.contains(s.x, s.y):
                out.add(("defense_area", str(rid)))
            if r.opponent_defense_area and self._opp_da.contains(s.x, s.y):
                out.add(("opponent_defense_area", str(rid)))
        return out

    def allows(self, parent: WorldState, ws: WorldState, contacts: list[Contact]) -> tuple[str, str] | None:
        """None when the child state ``ws`` may enter the tree below ``parent``, else the (rule, body) that
        refuses it. A state rule the parent already broke for a body may stay broken for it."""
        bad = self.check(ws, contacts)
        if bad is None or bad[0] == "collision":
            return bad
        inherited = self.violations(parent)
        if not inherited:
            return bad
        for v in sorted(self.violations(ws)):
            if v not in inherited:
                return v
        return None  # collisions are checked first: `bad` was a state rule, and every one is inherited

    def _collides(self, contacts: list[Contact]) -> tuple[str, str] | None:
        r = self.rules
        if r.max_collision_speed is None:
            return None
        lim, ours, opp = r.max_collision_speed, self._ours_names, self._opp_prefix
        for c in contacts:
            if c.relative_speed > lim and (
                    (c.a in ours and c.b.startswith(opp)) or (c.b in ours and c.a.startswith(opp))):
                return "collision", c.a if c.a in ours else c.b
        return None


def _box(region: object) -> tuple[float, float, float, float] | None:
    """A rectangle region's bounds (what its ``contains`` tests with no margin), else None."""
    return (region.x0, region.y0, region.x1, region.y1) if type(region) is Rect else None


@dataclass(frozen=True)
class Budget:
    """When to stop: expansions (iterations), wall time, tree size; whichever comes first."""

    iterations: int = 5000
    seconds: float | None = None
    nodes: int | None = None

    def __post_init__(self) -> None:
        if self.iterations < 1:
            raise ValueError("the iteration budget must be at least 1")
        if self.seconds is not None and not self.seconds > 0:
            raise ValueError("the time budget must be positive")
        if self.nodes is not None and self.nodes < 2:
            raise ValueError("the node budget must be at least 2")


class Termination:
    """The budget applied to one solve (OMPL's termination condition)."""

    def __init__(self, budget: Budget, clock: Callable[[], float] = time.perf_counter):
        self.budget = budget
        self.clock = clock
        self.start = clock()
        self._deadline = None if budget.seconds is None else self.start + budget.seconds
        self._iterations = budget.iterations
        self._nodes = budget.nodes

    def done(self, iterations: int, nodes: int) -> bool:
        if iterations >= self._iterations:
            return True
        if self._nodes is not None and nodes >= self._nodes:
            return True
        return self._deadline is not None and (iterations & 15) == 0 and self.clock() >= self._deadline

    def elapsed(self) -> float:
        return self.clock() - self.start


@dataclass
class Problem:
    """Everything a planner needs (OMPL's ProblemDefinition): the world (the planner's simulator), the start
    state x_init (a snapshot of the world when the problem was made, or set by :meth:`set_start`), our and
    the opponents' controllers, the goal condition, the validity function and the time step.

    Every tree starts from ``start`` whatever the world holds: a second solve gives the same plan.
    """

    world: SimWorld
    controller: Controller
    goal: m.Expr
    goal_text: str
    me: RobotId
    validity: Validity
    dt: float = DT
    max_continuation: int = 60  # frames a busy chain may run before the node may branch anyway
    horizon: float | None = None  # longest plan considered, s of simulated time (None: no limit)
    registry: object = None
    name: str = ""
    extra: dict[str, object] = field(default_factory=dict)

    def __post_init__(self) -> None:
        from ..stp.registry import default_registry

        reg = self.registry or default_registry()
        self._goal_fn = bind(self.goal, {}, reg)  # type: ignore[arg-type]
        self._regions = self.world.field.regions
        self._score_fn: Callable[[Context], float] | None = None
        self._ctx: Context | None = None
        self.start: Snapshot = self.world.snapshot()
        self._prepared = False

    def prepare(self, ws: WorldState, states: tuple[object, ...]) -> None:
        """Compile every agent's tactic for its robot (what its first tick would do) by one frame of the
        controller at ``ws`` whose result is dropped, with a generator of its own: the planners call it
        before their clock starts, so that a one-time start-up cost (a few ms per tactic) is not taken from
        the first search's budget. Once per problem; the world is not touched."""
        if self._prepared:
            return
        import numpy as np

        self.controller.act(ws, states, np.random.default_rng(0))
        self._prepared = True

    def set_start(self, ws: WorldState | None = None) -> None:
        """Make ``ws`` (teleported into the world) the start state; None: what the world holds now."""
        if ws is not None:
            self.world.set_state(ws)
        self.start = self.world.snapshot()

    def context(self, ws: WorldState) -> Context:
        """The goal's context for ``ws`` (the last one made is reused for the same state; a context is never
        changed, so threads may share the problem: the live loop checks the goal beside a search)."""
        ctx = self._ctx
        if ctx is not None and ctx.world is ws:
            return ctx
        ctx = self._ctx = self.goal_context(ws)
        return ctx

    def goal_context(self, ws: WorldState) -> Context:
        """A new context for the goal at ``ws``, the caller's own: a tree points one at each new node in turn
        (``ctx.world = ws``) for :meth:`score_at` and :meth:`reached_at`."""
        return Context(ws, self.world.field, self._regions, self.me)

    def reached(self, ws: WorldState) -> bool:
        return bool(self._goal_fn(self.context(ws)))

    def reached_at(self, ctx: Context) -> bool:
        """:meth:`reached` for the state of a context the caller owns."""
        return bool(self._goal_fn(ctx))

    def score(self, ws: WorldState) -> float:
        """How near ``ws`` is to the goal: the goal's robustness margin (>= 0 in X_obj; ``heuristic.py``)."""
        return self.score_at(self.context(ws))

    def score_at(self, ctx: Context) -> float:
        """:meth:`score` for the state of a context the caller owns."""
        fn = self._score_fn
        if fn is None:
            from ..stp.registry import default_registry
            from .heuristic import robustness

            fn = self._score_fn = robustness(self.goal, self.registry or default_registry())  # type: ignore[arg-type]
        return fn(ctx)

    @property
    def ours(self) -> tuple[RobotId, ...]:
        return self.validity.ours

    @property
    def goalkeeper(self) -> RobotId | None:
        return self.validity.goalkeeper

    @staticmethod
    def from_scene(run: SceneRun, goal: m.Expr | None = None, goal_text: str | None = None,
                   rules: Rules | None = None, dt: float = DT, horizon: float | None = -1.0,
                   goalkeeper: RobotId | None | Literal["scene"] = "scene") -> Problem:
        """The scene's planning problem; ``horizon`` defaults to the scene's duration (None: unlimited);
        ``goalkeeper`` (exempt from the defense-area rule) defaults to the scene's (``SceneRun.goalkeeper``)."""
        g = goal if goal is not None else run.scene.goal
        if g is None:
            raise ValueError(f"scene `{run.scene.name}` has no goal: add `goal CONDITION` or pass --goal")
        text = goal_text or (run.scene.goal_text if goal is None else None) or "goal"
        ours = tuple(a.robot for a in run.controller.agents if a.ours) or (run.me,)
        keeper = run.goalkeeper if goalkeeper == "scene" else goalkeeper
        validity = Validity(run.world.field, rules or Rules(), ours, keeper)  # type: ignore[arg-type]
        if run.referee is not None:  # plan in the game state the scene's referee gives at the start (the live
            run.referee.reset()     # loop's planner gets each new one from its observations: set_state)
            run.world.set_game(run.referee.of(run.world.state()))
        if horizon is not None and horizon < 0:
            horizon = run.scene.duration
        return Problem(run.world, run.controller, g, text, run.me, validity, dt, registry=run.registry,
                       name=run.scene.name, horizon=horizon)
