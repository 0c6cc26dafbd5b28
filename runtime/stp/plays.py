"""Plays: a play's tactics put on robots by role, and a play with states run as a state machine over its roles.

``assign_play`` chooses the robots (runtime/stp/assignment.py: pinned roles first, the others by cost with the
Hungarian method) and ``bind_play`` puts each role's tactic on its robot; `role(NAME)` in the play's arguments is
replaced by the robot the assignment gave role NAME. A play with states is a state machine over its roles: each
role is a ``RoleAgent`` whose value (``RoleState``) carries the play's active state next to the role's tactic
state, so the play's state is part of x like any tactic's sigma; the ``PlayDirector`` fires the play's clauses
once a frame, before the robots act (the controller calls its ``step``), and restarts the roles the entered state
gives a new tactic.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from tactic_dsl import model as m
from tactic_dsl.registry import Registry

from ..world.field import Field
from ..world.types import RobotAction, RobotId, WorldState
from .assignment import choose_roles, resolve_roles
from .closures import EvaluationError
from .context import Context
from .tactics import BoundTactic, Switch, TacticState, bind_params
from .team import TacticAgent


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
