"""Who drives which robot: tactics (ours or an opponent's), scripted paths, velocity profiles; plays.

A ``Controller`` turns a world picture into every controlled robot's action each frame. Its state
is a tuple of per-agent values (immutable), so planners store it in a node by reference.

A play puts tactics on robots by cost (``assign_play``: the roles chosen in runtime/stp/assignment.py, then bound
by ``bind_play``); `role(NAME)` in its arguments is replaced by the robot the assignment gave role NAME. A play
with states is a state machine over its roles: each role is a ``RoleAgent`` whose value (``RoleState``) carries
the play's active state next to the role's tactic state, so the play's state is part of x like any tactic's
sigma; the ``PlayDirector`` fires the play's clauses once a frame, before the robots act, and restarts the roles
the entered state gives a new tactic.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from dataclasses import field as dc_field
from typing import Any, NamedTuple, Protocol

import numpy as np

from tactic_dsl import model as m
from tactic_dsl.registry import Registry

from ..game.state import RUNNING
from ..world.field import Field
from ..world.types import BallState, RobotAction, RobotId, RobotState, WorldState
from .assignment import choose_roles, resolve_roles
from .closures import EvaluationError
from .context import Context
from .skills import obey_rules
from .tactics import BoundTactic, Switch, TacticState, bind_params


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
        # one context per agent, reused every frame (skills keep nothing of it between ticks). A bound tactic's
        # compiled state functions are called directly while its list of them is the one last seen for this
        # slot's context (a one-element cell per slot; any recompilation or reference switch makes a new list)
        self._slots = tuple((a.tactic if isinstance(a, TacticAgent) and type(a.tactic) is BoundTactic else None,
                             _cell(), a.tactic.tick if isinstance(a, TacticAgent) else a.tick,
                             isinstance(a, TacticAgent), a.robot, a.ours, mir, self._ctx(None, a.robot))  # type: ignore[arg-type]
                            for a, mir in zip(self.agents, self._mirrored, strict=True))
        # the agents whose robots keep the game's rules by obey_rules (tactics, plays, playbooks; not scripted paths)
        self._obeys = tuple(isinstance(a, TacticAgent) or bool(getattr(a, "obeys_rules", False)) for a in self.agents)
        self._last_mirror: tuple[WorldState | None, WorldState | None] = (None, None)
        # the plays with states among the agents, each with the indices of its roles' agents (in role order)
        directors: dict[int, tuple[PlayDirector, list[int]]] = {}
        for k, a in enumerate(self.agents):
            d = getattr(a, "director", None)  # a play's with states (RoleAgent) or a playbook's (stp/playbook.py)
            if d is not None:
                directors.setdefault(id(d), (d, []))[1].append(k)
        self._directors = tuple((d, tuple(idx)) for d, idx in directors.values())
        self._act: Any = self._first_act  # the written-out act, made on the first call

    def _first_act(self, world: WorldState, states: tuple[Any, ...], rng: np.random.Generator) -> Any:
        self._act = _unrolled_act(self)
        return self._act(world, states, rng)

    def _ctx(self, world: WorldState, robot: RobotId) -> Context:
        return Context(world, self.field, self.regions, robot, spec=self.specs.get(robot))

    def initial(self, world: WorldState, rng: np.random.Generator) -> tuple[Any, ...]:
        mirrored = mirror_world(world) if self._any_mirrored else world
        return tuple(a.initial(self._ctx(mirrored if mir else world, a.robot), rng)
                     for a, mir in zip(self.agents, self._mirrored, strict=True))

    def act(self, world: WorldState, states: tuple[Any, ...], rng: np.random.Generator
            ) -> tuple[dict[RobotId, RobotAction], tuple[Any, ...], bool, list[Switch]]:
        """Actions of every agent's robot, the next states, b_AND over our robots, and state switches."""
        return self._act(world, states, rng)  # type: ignore[no-any-return]

    def act_loop(self, world: WorldState, states: tuple[Any, ...], rng: np.random.Generator
                 ) -> tuple[dict[RobotId, RobotAction], tuple[Any, ...], bool, list[Switch]]:
        """``act`` as a loop over the agents: what the function ``act`` runs (``_unrolled_act``) does."""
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
        ruled = world.game is not RUNNING  # outside open play the tactics' actions keep the game's rules
        memo: dict[int, Any] = {}  # world queries shared by the robots that see this picture
        memo_m: dict[int, Any] = {}
        if self._directors:
            for director, idx in self._directors:
                states = director.step(world, states, idx, rng, switches)
        for (bt, cell, tick, tactic, rid, ours, mir, ctx), obeys, st in zip(self._slots, self._obeys, states,
                                                                            strict=True):
            if rid not in robots:
                new.append(st)
                continue
            if mir:
                ctx.world = ctx.memo_world = mirrored
                ctx.memo = memo_m
            else:
                ctx.world = ctx.memo_world = world
                ctx.memo = memo
            if bt is not None:
                runs = bt._run
                if runs is cell[0]:
                    a, s, sw = runs[st[0]](ctx, st, rng)
                else:
                    a, s, sw = tick(ctx, st, rng)  # type: ignore[misc]
                    if not bt.reference:  # compiled for this context now
                        cell[0] = bt._run
                busy = s[4]
            elif tactic:
                a, s, sw = tick(ctx, st, rng)  # type: ignore[misc]
                busy = s[4]
            else:
                a, s, busy, sw = tick(ctx, st, rng)  # type: ignore[misc]
            if ruled and obeys:  # in the tactic's own frame, before un-mirroring
                a = obey_rules(ctx, a)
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


def _slow_tick(bt: BoundTactic, cell: list[Any], ctx: Context, st: TacticState, rng: np.random.Generator
               ) -> tuple[RobotAction, TacticState, Switch | None]:
    """A bound tactic's tick through ``BoundTactic.tick`` (it compiles for ``ctx``), remembering its list of
    compiled functions in the slot's cell."""
    out = bt.tick(ctx, st, rng)
    if not bt.reference:  # compiled for this context now
        cell[0] = bt._run
    return out


def _unrolled_act(c: Controller) -> Any:
    """``Controller.act_loop`` for this controller's agents written out, one block per agent (its robot, context,
    tactic, side and whether it counts in b_AND are constants of the block): the same calls in the same order,
    without the loop's per-agent bookkeeping. The code (``_act_code``: fixed text and agent indices only) is
    compiled once per shape of the agents; the agents' objects are the names of this controller's copy."""
    ns: dict[str, Any] = {"__builtins__": {}, "C": c, "mirror_world": mirror_world, "_new": _new,
                          "_A": RobotAction, "_slow": _slow_tick, "DIRECTORS": c._directors, "RUNNING": RUNNING,
                          "OBEY": obey_rules}
    for k, (bt, cell, tick, _tactic, rid, _ours, _mir, ctx) in enumerate(c._slots):
        ns.update({f"R{k}": rid, f"c{k}": ctx, f"b{k}": bt, f"cell{k}": cell, f"tick{k}": tick})
    shape = (c._any_mirrored, bool(c._directors),
             tuple((bt is not None, tactic, ours, mir, obeys)
                   for (bt, _, _, tactic, _, ours, mir, _), obeys in zip(c._slots, c._obeys, strict=True)))
    code = _ACT_CODE.get(shape)
    if code is None:
        code = _ACT_CODE[shape] = _act_code(shape)
    exec(code, ns)  # the text of _act_code: fixed statements and agent indices, nothing from any file
    return ns["act"]


_ACT_CODE: dict[tuple[Any, ...], Any] = {}  # compiled act functions by the shape of the controller's agents


def _act_code(shape: tuple[Any, ...]) -> Any:
    any_mirrored, directors, slots = shape
    n = len(slots)
    names = ", ".join(f"s{k}" for k in range(n))
    lines = ["def act(world, states, rng):",
             "    actions = {}",
             "    busy_all = True",
             "    switches = []",
             "    robots = world.robots"]
    if any_mirrored:
        lines += ["    last = C._last_mirror",
                  "    if last[0] is world:",
                  "        mirrored = last[1]",
                  "    else:",
                  "        mirrored = mirror_world(world)",
                  "        C._last_mirror = (world, mirrored)",
                  "    memo_m = {}"]
    lines.append("    memo = {}")
    if any(obeys for *_, obeys in slots):
        lines.append("    ruled = world.game is not RUNNING")
    if directors:
        lines += ["    for director, idx in DIRECTORS:",
                  "        states = director.step(world, states, idx, rng, switches)"]
    lines.append(f"    ({names}{',' if n == 1 else ''}) = states" if n else "    () = states")
    for k, (bound, tactic, ours, mir, obeys) in enumerate(slots):
        picture, memo = ("mirrored", "memo_m") if mir else ("world", "memo")
        lines += [f"    if R{k} in robots:",
                  f"        c{k}.world = c{k}.memo_world = {picture}",
                  f"        c{k}.memo = {memo}"]
        if bound:
            lines += [f"        runs = b{k}._run",
                      f"        if runs is cell{k}[0]:",
                      f"            a, s{k}, sw = runs[s{k}[0]](c{k}, s{k}, rng)",
                      "        else:",
                      f"            a, s{k}, sw = _slow(b{k}, cell{k}, c{k}, s{k}, rng)"]
            busy = f"s{k}[4]"
        elif tactic:
            lines.append(f"        a, s{k}, sw = tick{k}(c{k}, s{k}, rng)")
            busy = f"s{k}[4]"
        else:
            lines.append(f"        a, s{k}, busy, sw = tick{k}(c{k}, s{k}, rng)")
            busy = "busy"
        if obeys:  # the game's rules, in the tactic's own frame (before un-mirroring)
            lines += ["        if ruled:", f"            a = OBEY(c{k}, a)"]
        if mir:
            lines += ["        if a[3] == 'field':",
                      "            vx, vy, w, fr, kick, chip, drib = a",
                      "            a = _new(_A, (-vx, -vy, w, fr, kick, chip, drib))"]
        lines.append(f"        actions[R{k}] = a")
        if ours:
            lines += [f"        if not {busy}:", "            busy_all = False"]
        lines += ["        if sw is not None:", "            switches.append(sw)"]
    lines.append(f"    return actions, ({names}{',' if n == 1 else ''}), busy_all, switches")
    return compile("\n".join(lines) + "\n", "<controller act>", "exec")


def mirror_world(w: WorldState) -> WorldState:
    """The world seen from the other team's side: rotated by 180 degrees about the centre spot.

    Robots and ball are built as the named tuples they are with ``tuple.__new__`` (no keyword parsing), their
    fields unpacked rather than read by name: this runs every frame a mirrored tactic is ticked."""
    new = _new
    state = RobotState
    pi, tau = math.pi, 2 * math.pi
    robots = {}
    for k, (x, y, theta, vx, vy, om, has_ball) in w.robots.items():
        robots[k] = new(state, (-x, -y, (theta + pi + pi) % tau - pi, -vx, -vy, om, has_ball))
    bx, by, bvx, bvy, bz = w.ball
    return WorldState(w.t, new(BallState, (-bx, -by, -bvx, -bvy, bz)), robots, w.game.mirrored())


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


_new = tuple.__new__


def _cell() -> list[Any]:
    return [None]


def assign_play(play: m.Play, args: dict[str, m.Expr], library: m.Library, robots: list[RobotId],
                world: WorldState, registry: Registry, field: Field | None = None) -> list[TacticAgent]:
    """Put a play's tactics on robots: pinned roles by shirt number first; the other roles by cost, the
    assignment with the least total distance from the robots to their roles' anchors (a role's first
    constant point argument, else the ball); on a tie the earlier roles get the nearer robots. Then every
    `role(NAME)` is resolved to the robot of role NAME. A play with states gives ``RoleAgent``s sharing one
    ``PlayDirector`` (``field``: the field its conditions are evaluated on)."""
    params = bind_params(play.params, args, {}, registry, f"play `{play.name}`")
    return bind_play(play, params, choose_roles(play, params, robots, world, registry), library, registry, field)


def bind_play(play: m.Play, params: dict[str, Any], chosen: dict[str, RobotId], library: m.Library,
              registry: Registry, field: Field | None = None) -> list[TacticAgent]:
    """The agents of a play whose roles have their robots (``chosen``, role name -> robot; a role without one is
    left out): each role's tactic bound to its robot, `role(NAME)` resolved; for a play with states,
    ``RoleAgent``s sharing one ``PlayDirector``."""
    def bound(role: str, tactic_name: str, role_args: dict[str, m.Expr]) -> BoundTactic:
        tactic = library.tactics.get(tactic_name)
        if tactic is None:
            raise EvaluationError(f"play `{play.name}`: unknown tactic `{tactic_name}`")
        resolved = {k: resolve_roles(v, chosen) for k, v in role_args.items()}
        return BoundTactic(tactic, chosen[role], resolved, registry, outer=params)

    if not play.states:
        return [TacticAgent(bound(role.name, role.tactic, role.args)) for role in play.roles if role.name in chosen]
    missing = [role.name for role in play.roles if role.name not in chosen]
    if missing:
        raise EvaluationError(f"play `{play.name}`: no robot for role `{missing[0]}` (a play with states needs "
                              "every role)")
    director = PlayDirector(play, params, chosen, registry, field or Field.division("B"))
    agents: list[TacticAgent] = []
    for i, role in enumerate(play.roles):
        tactics = [bound(role.name, role.tactic, role.args)]
        for k, st in enumerate(play.states):
            for a in st.assigns:
                if a.role == role.name:
                    director.assign[k][i] = len(tactics)
                    tactics.append(bound(role.name, a.tactic, a.args))
        director.roles.append(RoleTactics(tactics))
        agents.append(RoleAgent(director.roles[-1], director=director, role=i))  # type: ignore[arg-type]
    return agents


class RoleState(NamedTuple):
    """A role's value in a play with states: its tactic's state (``state``: an index into all the role's
    tactics' states, ``entered_at``, ``busy`` at index 4 as in ``TacticState``), the play's active state and
    when it was entered, and which of the role's tactics runs (``ts`` None: entered on the next tick)."""

    state: int
    entered_at: float
    play: int
    play_entered_at: float
    busy: bool
    tactic: int
    ts: TacticState | None


class RoleTactics:
    """The tactics one role can run in a play (its role line's first, then those states assign it), with the
    read side of ``BoundTactic`` (names, finished, the states list) over a ``RoleState``."""

    def __init__(self, bound: list[BoundTactic]):
        self.bound = bound
        self.tactic = bound[0].tactic
        self.robot = bound[0].robot
        self.offsets: list[int] = []
        self.states: list[Any] = []
        for b in bound:
            self.offsets.append(len(self.states))
            self.states.extend(b.states)

    def initial_state(self, ctx: Context, rng: np.random.Generator, play: int, k: int) -> RoleState:
        ts = self.bound[k].initial(ctx, rng)
        return RoleState(self.offsets[k] + ts.state, ts.entered_at, play, ctx.world.t, ts.busy, k, ts)

    def tick(self, ctx: Context, rs: RoleState, rng: np.random.Generator
             ) -> tuple[RobotAction, RoleState, Switch | None]:
        b = self.bound[rs.tactic]
        ts = rs.ts if rs.ts is not None else b.initial(ctx, rng)
        a, ts, sw = b.tick(ctx, ts, rng)
        return a, RoleState(self.offsets[rs.tactic] + ts.state, ts.entered_at, rs.play, rs.play_entered_at,
                            ts.busy, rs.tactic, ts), sw

    def state_name(self, rs: RoleState) -> str:
        return str(self.states[rs.state].name)

    def finished(self, rs: RoleState) -> str | None:
        kind = self.states[rs.state].kind
        return None if kind == "skill" else str(kind)

    def running(self, rs: RoleState) -> BoundTactic:
        return self.bound[rs.tactic]

    def set_reference(self, on: bool = True) -> None:
        for b in self.bound:
            b.set_reference(on)


@dataclass
class RoleAgent(TacticAgent):
    """One role of a play with states: runs the tactic the play's active state gives it."""

    director: PlayDirector | None = None
    role: int = 0

    def initial(self, ctx: Context, rng: np.random.Generator) -> RoleState:  # type: ignore[override]
        d = self.director
        assert d is not None
        return self.tactic.initial_state(ctx, rng, d.start, d.assign[d.start].get(self.role, 0))  # type: ignore[attr-defined, no-any-return]


class PlayDirector:
    """The transition function of a play's state machine: once a frame, before the robots act, the active
    state's clauses (first that holds fires, its target drawn by the probabilities); entering a state restarts
    the roles it gives a tactic. `self` in a play's conditions is the robot of its first role; `elapsed` is the
    time in the play's state."""

    def __init__(self, play: m.Play, params: dict[str, Any], chosen: dict[str, RobotId], registry: Registry,
                 field: Field):
        from .closures import bind

        self.play = play
        self.names = [s.name for s in play.states]
        index = {n: i for i, n in enumerate(self.names)}
        self.start = index[play.start or self.names[0]]
        self.assign: list[dict[int, int]] = [{} for _ in play.states]  # state -> role index -> tactic index
        self.clauses = [[(bind(resolve_roles(c.condition, chosen), params, registry),
                          [(bind(resolve_roles(b.probability, chosen), params, registry), index[b.target])
                           for b in c.branches], c.text) for c in st.clauses] for st in play.states]
        self.me = chosen[play.roles[0].name]
        self.roles: list[RoleTactics] = []  # each role's tactics, in role order (filled by assign_play)
        self.ctx = Context(None, field, field.regions, self.me)  # type: ignore[arg-type]

    def state_name(self, rs: RoleState) -> str:
        return self.names[rs.play]

    def step(self, world: WorldState, states: tuple[Any, ...], idx: tuple[int, ...], rng: np.random.Generator,
             switches: list[Switch]) -> tuple[Any, ...]:
        first = states[idx[0]]
        clauses = self.clauses[first.play]
        if not clauses:
            return states
        ctx = self.ctx
        ctx.world, ctx.entered_at = world, first.play_entered_at
        ctx.new_memo(world)
        for cond, branches, text in clauses:
            if cond(ctx):
                target, prob = BoundTactic._draw(branches, ctx, rng)
                switches.append(Switch(world.t, self.me, f"play {self.play.name}", self.names[first.play],
                                       self.names[target], text, prob))
                new = list(states)
                gives = self.assign[target]
                for role, k in enumerate(idx):
                    rs: RoleState = states[k]
                    if role in gives:  # a new tactic for this role: entered on its next tick
                        rt = self.roles[role]
                        b = rt.bound[gives[role]]
                        new[k] = RoleState(rt.offsets[gives[role]] + b.start, world.t, target, world.t, True,
                                           gives[role], None)
                        switches.append(Switch(world.t, rt.robot, b.tactic.name, rt.state_name(rs),
                                               b.tactic.start, f"play state {self.names[target]}", 1.0))
                    else:
                        new[k] = rs._replace(play=target, play_entered_at=world.t)
                return tuple(new)
        return states
