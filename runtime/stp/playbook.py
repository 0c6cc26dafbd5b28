"""Play selection: a playbook chooses, every frame, which play our robots run in the game state.

Each of our robots is a ``PlaybookAgent``; its value in the controller's state tuple is a ``PlaybookState``: the
active entry of the playbook, when it was chosen, the assignment of the entry's play (role -> robot), and the
robot's own state in that play (its role's tactic state). So the selection is part of the planner's x like a
play's state. Once a frame, before the robots act, the ``PlaybookDirector``:

1. evaluates the entries' conditions (over the game state, ``world.game``, and the world);
2. takes the applicable entry ranked first (highest ``priority``, then the first written); the active entry stays
   while it has run less than its ``hold`` time, unless the new one has a higher priority (hysteresis: HALT
   still takes effect at once when its entry has the highest priority);
3. on a switch, assigns the new play's roles to the robots on the field (runtime/stp/assignment.py, the
   Hungarian method; a role named as one of the old play's keeps that robot unless another is ``STICKINESS``
   nearer) and starts every robot's tactic afresh; when a robot of ours leaves the field or comes back
   under the same entry, or the referee names another goalkeeper, assigns the roles again, the roles' previous
   robots charged ``STICKINESS`` less (the robots that keep their role keep their tactic's state).

With no applicable entry our robots stand still (the checker warns about game states no entry covers, W120);
a robot the play has no role for stands still too. A play with states runs as in a scene's `play`: its
director fires its clauses once a frame over its roles (every role needs a robot).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar, NamedTuple

import numpy as np

from tactic_dsl import model as m
from tactic_dsl.registry import Registry

from ..game.state import KEEPER_ROLES
from ..world.field import Field
from ..world.types import STOP_ACTION, RobotAction, RobotId, WorldState
from .assignment import choose_roles, constant_anchor
from .closures import EvaluationError, bind
from .context import Context
from .plays import PlayDirector, RoleAgent, bind_play
from .tactics import Switch, bind_params
from .team import TacticAgent

STICKINESS = 0.5  # m: a role's previous robot is charged this much less when the roles are assigned again

Chosen = tuple[tuple[str, RobotId], ...]  # role name -> robot, in role order


class PlaybookState(NamedTuple):
    """A robot's value under a playbook: the active entry (-1: none applies, -2: not chosen yet), when it was
    chosen, the play's assignment, this robot's role in it (-1: none) and its state there (the role's tactic
    state)."""

    entry: int
    since: float
    chosen: Chosen
    role: int
    inner: Any
    busy: bool = True


UNCHOSEN = PlaybookState(-2, 0.0, (), -1, None, True)


@dataclass
class _Binding:
    """One play put on robots: its agents (in role order, the roles without a robot left out) and, for a play
    with states, its director and the agents' indices."""

    agents: list[TacticAgent]
    robots: list[RobotId]
    director: PlayDirector | None


class PlaybookDirector:
    """The transition function of play selection (see the module's docstring); pure: the choice lives in the
    states, the director only caches the plays it has bound (by entry and assignment)."""

    def __init__(self, playbook: m.Playbook, library: m.Library, robots: list[RobotId], registry: Registry,
                 field: Field, specs: dict[RobotId, Any] | None = None):
        self.playbook = playbook
        self.library = library
        self.robots = sorted(robots)
        self.registry = registry
        self.field = field
        self.specs = specs or {}
        self.entries = playbook.entries
        self.order = sorted(range(len(self.entries)), key=lambda i: (-self.entries[i].priority, i))
        self.guards = [bind(e.condition, {}, registry) for e in self.entries]
        self.plays: list[m.Play] = []
        self.params: list[dict[str, Any]] = []
        for e in self.entries:
            play = library.plays.get(e.play)
            if play is None:
                raise EvaluationError(f"playbook `{playbook.name}`: unknown play `{e.play}`")
            self.plays.append(play)
            self.params.append(bind_params(play.params, e.args, {}, registry, f"play `{play.name}`"))
        self._bound: dict[tuple[int, Chosen], _Binding] = {}
        self.regions = field.regions  # made once (a property that builds them)
        self.anchors = [{r.name: constant_anchor(r, params, registry) for r in play.roles}
                        for play, params in zip(self.plays, self.params, strict=True)]

    # ---- the choice
    def _context(self, world: WorldState, me: RobotId) -> Context:
        return Context(world, self.field, self.regions, me, spec=self.specs.get(me))

    def applicable(self, world: WorldState) -> int:
        """The entry ranked first among those whose condition holds (-1: none). `self` is our robot with the
        lowest shirt number on the field."""
        present = [r for r in self.robots if r in world.robots]
        ctx = self._context(world, present[0] if present else self.robots[0])
        for i in self.order:
            if self.guards[i](ctx):
                return i
        return -1

    def choose(self, world: WorldState, current: int, since: float) -> int:
        """The entry to run this frame, given the active one (hysteresis: its hold time, unless a higher
        priority applies)."""
        candidate = self.applicable(world)
        if candidate == current or current < 0:
            return candidate
        if candidate >= 0 and self.entries[candidate].priority > self.entries[current].priority:
            return candidate
        if world.t - since < self.entries[current].hold - 1e-9:
            return current
        return candidate

    # ---- binding plays
    def binding(self, entry: int, chosen: Chosen) -> _Binding:
        key = (entry, chosen)
        b = self._bound.get(key)
        if b is None:
            play = self.plays[entry]
            agents = bind_play(play, self.params[entry], dict(chosen), self.library, self.registry, self.field)
            director = next((a.director for a in agents if isinstance(a, RoleAgent) and a.director is not None),
                            None)
            b = self._bound[key] = _Binding(agents, [a.robot for a in agents], director)
        return b

    def assign(self, entry: int, world: WorldState, keep: Chosen | None) -> Chosen:
        play = self.plays[entry]
        present = [r for r in self.robots if r in world.robots]
        chosen = choose_roles(play, self.params[entry], present, world, self.registry, partial=not play.states,
                              keep=dict(keep) if keep else None, stickiness=STICKINESS if keep else 0.0,
                              anchors=self.anchors[entry])
        return tuple((r.name, chosen[r.name]) for r in play.roles if r.name in chosen)

    # ---- once a frame
    def _enter(self, world: WorldState, entry: int, since: float, chosen: Chosen, old: list[PlaybookState] | None,
               rng: np.random.Generator, switches: list[Switch] | None = None) -> list[PlaybookState]:
        """Every robot's value for ``entry`` with ``chosen`` (assigned here when empty): a robot that keeps its
        role under the same entry keeps its state; the others start their role's tactic now (each start a
        timeline entry in ``switches``: the tactic, its start state, the play and role)."""
        if entry < 0:
            return [PlaybookState(-1, since, (), -1, None, False) for _ in self.robots]
        if not chosen:
            chosen = self.assign(entry, world, None)
        b = self.binding(entry, chosen)
        out = []
        for k, rid in enumerate(self.robots):
            role = b.robots.index(rid) if rid in b.robots else -1
            prev = old[k] if old is not None else None
            if role < 0:
                out.append(PlaybookState(entry, since, chosen, -1, None, False))
            elif prev is not None and prev.entry == entry and prev.role >= 0 and prev.inner is not None \
                    and self._role_name(prev) == self._role_name_of(entry, chosen, role):
                out.append(PlaybookState(entry, since, chosen, role, prev.inner, prev.busy))
            elif rid in world.robots:
                agent = b.agents[role]
                inner = agent.initial(self._context(world, rid), rng)
                out.append(PlaybookState(entry, since, chosen, role, inner, True))
                if switches is not None:
                    bound = agent.tactic
                    why = f"play {self.plays[entry].name}, role {self._role_name_of(entry, chosen, role)}"
                    switches.append(Switch(world.t, rid, bound.tactic.name, "(start)",
                                           str(bound.states[inner.state].name), why, 1.0))
            else:
                out.append(PlaybookState(entry, since, chosen, role, None, True))
        return out

    def _role_name(self, s: PlaybookState) -> str | None:
        return self._role_name_of(s.entry, s.chosen, s.role)

    def _role_name_of(self, entry: int, chosen: Chosen, role: int) -> str | None:
        b = self.binding(entry, chosen)
        rid = b.robots[role]
        return next((name for name, r in chosen if r == rid), None)

    def step(self, world: WorldState, states: tuple[Any, ...], idx: tuple[int, ...], rng: np.random.Generator,
             switches: list[Switch]) -> tuple[Any, ...]:
        """The controller's hook (as ``PlayDirector.step``): choose the entry, switch or reassign, then let a
        play with states fire its clauses; ``idx``: the indices of this playbook's agents in ``states``."""
        mine: list[PlaybookState] = [states[k] if states[k] is not None else UNCHOSEN for k in idx]
        # the robots share the entry; a robot the live loop has just seen again starts unchosen (None or UNCHOSEN)
        first = next((st for st in mine if st.entry != -2), UNCHOSEN)
        entry = self.choose(world, first.entry, first.since)
        new = mine
        if entry != first.entry:
            switches.append(Switch(world.t, self.robots[0], f"playbook {self.playbook.name}",
                                   self._name(first.entry), self._name(entry),
                                   self.entries[entry].text if entry >= 0 else "no entry applies", 1.0))
            # roles of the new play named as in the old one (`keeper`, `first`, ...) keep their robots where that
            # costs little (hysteresis across plays: robots do not swap places for nothing)
            chosen = self.assign(entry, world, first.chosen or None) if entry >= 0 else ()
            new = self._enter(world, entry, world.t, chosen, None, rng, switches)
        elif entry >= 0:
            present = tuple(r for r in self.robots if r in world.robots)
            assigned = {r for _, r in first.chosen}
            wanted = len(self.plays[entry].roles)
            keeper = world.game.our_goalkeeper  # the referee's goalkeeper takes the keeper role (assignment.py)
            moved = keeper is not None and any(r.id == keeper for r in present) and any(
                name in KEEPER_ROLES and r.id != keeper for name, r in first.chosen)
            if moved or any(r not in world.robots for r in assigned) or (
                    len(assigned) < wanted and any(r not in assigned for r in present)):
                chosen = self.assign(entry, world, first.chosen)
                if chosen != first.chosen:
                    why = "the referee's goalkeeper changed" if moved else "robots changed"
                    switches.append(Switch(world.t, self.robots[0], f"playbook {self.playbook.name}",
                                           self._name(entry), self._name(entry), f"{why}: roles assigned again",
                                           1.0))
                    new = self._enter(world, entry, first.since, chosen, mine, rng, switches)
        if entry >= 0 and new[0].chosen:
            b = self.binding(entry, new[0].chosen)
            if b.director is not None:
                new = self._play_step(b, world, new, rng, switches)
        if new is mine:
            return states
        out = list(states)
        for k, s in zip(idx, new, strict=True):
            out[k] = s
        return tuple(out)

    def _play_step(self, b: _Binding, world: WorldState, mine: list[PlaybookState], rng: np.random.Generator,
                   switches: list[Switch]) -> list[PlaybookState]:
        """A play with states: its director over the inner states of its roles' robots."""
        assert b.director is not None
        pos = {rid: k for k, rid in enumerate(self.robots)}
        robots_idx = [pos[rid] for rid in b.robots]
        if any(mine[k].inner is None for k in robots_idx):
            return mine
        inner = tuple(mine[k].inner for k in robots_idx)
        stepped = b.director.step(world, inner, tuple(range(len(inner))), rng, switches)
        if stepped is inner:
            return mine
        out = list(mine)
        for k, s in zip(robots_idx, stepped, strict=True):
            out[k] = out[k]._replace(inner=s)
        return out

    def _name(self, entry: int) -> str:
        if entry < 0:
            return "(start)" if entry == -2 else "(none)"
        e = self.entries[entry]
        return f"{e.play} [{e.text}]" if sum(1 for x in self.entries if x.play == e.play) > 1 else e.play

    def entry_name(self, s: PlaybookState) -> str:
        return self._name(s.entry)


@dataclass
class PlaybookAgent:
    """One of our robots under a playbook: runs its role of the active entry's play (stands still without)."""

    robot: RobotId
    director: PlaybookDirector
    slot: int = 0  # its index in ``director.robots``
    ours: bool = True
    mirrored: bool = False
    obeys_rules: ClassVar[bool] = True  # the controller makes its actions keep the game's rules (obey_rules)

    def initial(self, ctx: Context, rng: np.random.Generator) -> PlaybookState:
        """Not chosen yet: the director chooses the entry for all the robots at once in its first step (before
        the robots act), drawing in robot order."""
        return UNCHOSEN

    def tick(self, ctx: Context, state: PlaybookState, rng: np.random.Generator
             ) -> tuple[RobotAction, PlaybookState, bool, Switch | None]:
        if state is None or state.role < 0:  # no role (or not chosen yet): stand still
            state = state if state is not None else UNCHOSEN
            return STOP_ACTION, state, False, None
        agent = self.director.binding(state.entry, state.chosen).agents[state.role]
        inner = state.inner if state.inner is not None else agent.initial(ctx, rng)
        a, inner, busy, sw = agent.tick(ctx, inner, rng)
        return a, state._replace(inner=inner, busy=busy), busy, sw


def playbook_agents(playbook: m.Playbook, library: m.Library, robots: list[RobotId], registry: Registry,
                    field: Field, specs: dict[RobotId, Any] | None = None) -> list[PlaybookAgent]:
    """One agent per robot of ours, sharing the playbook's director."""
    director = PlaybookDirector(playbook, library, robots, registry, field, specs)
    return [PlaybookAgent(rid, director, k) for k, rid in enumerate(director.robots)]
