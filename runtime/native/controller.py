"""``Controller.act`` on the native core: runtime._native's ``NativeController`` made from a Python ``Controller``
(runtime/stp/team.py). A tactic agent runs on the native automaton (runtime/native/tactics.py) when every part of
its tactic is native - or, with ``callbacks=True``, also when parts call back into Python; any other agent (a
scripted path, a velocity profile, a tactic that is not a ``BoundTactic``, a part that is not native) keeps the
Python path, and ``python_reasons()`` says why per agent. Directors (plays, playbooks) and the game's rules run
in Python in the same order as ``act_loop``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..game.state import RUNNING
from ..stp.context import robot_spec
from ..stp.skills import obey_rules
from ..stp.tactics import BoundTactic, Switch
from ..stp.team import Controller, mirror_world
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


def native_controller(c: Controller, callbacks: bool = False) -> Any:
    """The native controller of ``c``'s agents (their contexts are ``c``'s own, so both paths see one state)."""
    from .. import core

    mod = core.native_module()
    if mod is None:
        raise ImportError("the native core is not built (pip install -e ., or scripts/build-native)")
    slots: list[dict[str, Any]] = []
    for (bt, _cell, tick, tactic, rid, ours, mir, ctx), obeys in zip(c._slots, c._obeys, strict=True):
        nt, why = None, None
        if bt is not None and type(bt) is BoundTactic:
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
            why = f"a {type(c.agents[len(slots)]).__name__}, not a tactic"
        slots.append({"robot": rid, "ours": ours, "mirrored": mir, "obeys": obeys, "ctx": ctx, "native": nt,
                      "tick": tick, "four": not tactic, "why": why, "field": ctx.field,
                      "radius": robot_spec(ctx).radius})
    return mod.NativeController(slots, _directors(c), obey_rules, mirror_world, RUNNING, callbacks)


