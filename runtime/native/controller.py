"""``Controller.act`` on the native core: runtime._native's ``NativeController`` made from a Python ``Controller``
(runtime/stp/team.py). A tactic agent runs on the native automaton (runtime/native/tactics.py), its parts that are
not native (a plugin skill's enter/tick, an expression calling a plugin function, a normal draw) called back into
Python one by one (``python_callbacks()`` names the first per agent) - or, with ``callbacks=False``, only when
every part is native; scripted paths and velocity profiles run natively too; any other agent (a play's role, a
tactic that is not a ``BoundTactic``, one bound with the reference closures) keeps the Python path, and
``python_reasons()`` says why per agent. Directors (plays, playbooks) run in Python first, as in ``act_loop``; the
game's rules natively for native agents.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..game.state import RUNNING
from ..stp.context import robot_spec
from ..stp.skills import obey_rules
from ..stp.tactics import BoundTactic, Switch
from ..stp.team import Controller, DrivesAgent, PathAgent, mirror_world
from ..world.types import WorldState
from .tactics import native_tactic

__all__ = ["native_controller"]


def _directors(c: Controller) -> Any:
    if not c._directors:
        return None
    directors = c._directors

    def run(world: WorldState, states: tuple[Any, ...], rng: np.random.Generator, switches: list[Switch]
            ) -> tuple[Any, ...]:
        for director, idx in directors:
            states = director.step(world, states, idx, rng, switches)
        return states

    return run


def _floats(*xs: Any) -> bool:
    return all(type(x) is float for x in xs)


def native_controller(c: Controller, callbacks: bool = True) -> Any:
    """The native controller of ``c``'s agents (their contexts are ``c``'s own, so both paths see one state).
    ``callbacks=False``: an agent whose tactic has a part in Python takes the Python path for its whole tactic
    (the behaviour before the call backs; for comparisons)."""
    from .. import core
    from ..planner.live_problem import ObstacleAgent  # (here: the planner package imports this module's users)

    mod = core.native_module()
    if mod is None:
        raise ImportError("the native core is not built (pip install -e ., or scripts/build-native)")
    slots: list[dict[str, Any]] = []
    for (bt, _cell, tick, tactic, rid, ours, mir, ctx), obeys in zip(c._slots, c._obeys, strict=True):
        nt, why = None, None
        script: tuple[Any, ...] | None = None
        agent = c.agents[len(slots)]
        if type(agent) is PathAgent and _floats(agent.speed, agent.tolerance, *(v for p in agent.points for v in p)):
            script = ("path", list(agent.points), agent.speed, bool(agent.loop), agent.tolerance)
        elif type(agent) is DrivesAgent and _floats(agent.vx, agent.vy):  # (an int would stay an int in Python)
            script = ("drive", agent.vx, agent.vy)
        elif type(agent) is ObstacleAgent and type(agent.frames) is int and abs(agent.frames) < 2**62:
            script = ("obstacle",)  # the live planner's robots the scene lacks (native/src/obstacle.rs)
        elif bt is not None and type(bt) is BoundTactic:
            if bt.reference:
                why = "the tactic ticks with the reference closures"
            else:
                try:
                    nt = native_tactic(bt, ctx)
                except Exception as e:  # a part the description cannot take: the Python path, and why
                    why = f"tactic `{bt.tactic.name}`: {e}"
        elif tactic:
            why = "the tactic is not a BoundTactic"
        else:
            why = f"a {type(agent).__name__}, not a tactic"
        slots.append({"robot": rid, "ours": ours, "mirrored": mir, "obeys": obeys, "ctx": ctx, "native": nt,
                      "tick": tick, "four": not tactic, "why": why, "script": script, "field": ctx.field,
                      "radius": robot_spec(ctx).radius})
    return mod.NativeController(slots, _directors(c), obey_rules, mirror_world, RUNNING, callbacks)


