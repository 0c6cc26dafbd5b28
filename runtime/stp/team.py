"""Who drives which robot: tactics (ours or an opponent's), scripted paths, velocity profiles; mirroring.

A ``Controller`` turns a world picture into every controlled robot's action each frame. Its state
is a tuple of per-agent values (immutable), so planners store it in a node by reference.

Plays run on top of it: runtime/stp/plays.py puts a play's roles on robots (the choice of robots is
runtime/stp/assignment.py) and runs a play with states; runtime/stp/playbook.py chooses the play by the game state
every frame. Both hook in through an agent's ``director``: once a frame, before the robots act, the controller
calls each director's ``step`` over the states of its agents.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from dataclasses import field as dc_field
from typing import Any, Protocol

import numpy as np

from ..core import resolve as resolve_core
from ..game.state import RUNNING
from ..world.field import Field
from ..world.types import BallState, RobotAction, RobotId, RobotState, WorldState
from .context import Context
from .skills import obey_rules
from .tactics import BoundTactic, Switch, TacticState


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
    # which core runs ``act``: "python", "native", "auto" or None ($TACTIC_CORE, else auto; runtime/core.py). On
    # the native core each tactic agent runs in runtime._native (bit-identical), the parts of its tactic written in
    # Python (plugins) called back one by one (``native_callbacks`` names them per agent); agents that are not
    # tactics keep the Python path, and ``native_reasons`` says why per agent after the first ``act``
    core: str | None = None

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
        # the directors among the agents (a play's with states, a playbook's), each with its agents' indices
        directors: dict[int, tuple[Any, list[int]]] = {}
        for k, a in enumerate(self.agents):
            d = getattr(a, "director", None)  # a play's with states (RoleAgent) or a playbook's (stp/playbook.py)
            if d is not None:
                directors.setdefault(id(d), (d, []))[1].append(k)
        self._directors = tuple((d, tuple(idx)) for d, idx in directors.values())
        self._act: Any = self._first_act  # the written-out act (or the native one), made on the first call
        self.native_reasons: list[str | None] | None = None  # per agent on the native core: None = native
        self.native_callbacks: list[str | None] | None = None  # per native agent: a part called back into Python

    def _first_act(self, world: WorldState, states: tuple[Any, ...], rng: np.random.Generator) -> Any:
        self._act = None
        if resolve_core(self.core) == "native":
            from ..native.controller import native_controller  # (imports this module)

            nat = native_controller(self)
            self.native_reasons = nat.python_reasons()
            self.native_callbacks = nat.python_callbacks()
            if any(r is None for r in self.native_reasons):  # else the written-out Python act is the faster
                self._act = nat.act
        if self._act is None:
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


_MOVED_TO_PLAYS = ("assign_play", "bind_play", "RoleState", "RoleTactics", "RoleAgent", "PlayDirector")


def __getattr__(name: str) -> Any:
    """The play machinery moved to runtime/stp/plays.py; its names are still found here (imported on use, so
    that plays.py may import this module)."""
    if name in _MOVED_TO_PLAYS:
        from . import plays

        return getattr(plays, name)
    if name == "resolve_roles":
        from .assignment import resolve_roles

        return resolve_roles
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
