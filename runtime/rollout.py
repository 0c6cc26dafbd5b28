"""Run a scene forward without planning (the reactive STP baseline): the loop shared by `tactic sim`,
scene tests and the planners' no-search baseline."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from .game.state import RUNNING
from .scene import SceneRun
from .stp.tactics import Switch
from .world.types import Contact, RobotAction, RobotId, WorldState

DT = 1.0 / 60.0


@dataclass
class Rollout:
    seed: int
    dt: float
    frames: list[WorldState] = field(default_factory=list)  # frames[0] is the initial state
    actions: list[dict[RobotId, RobotAction]] = field(default_factory=list)
    switches: list[Switch] = field(default_factory=list)
    contacts: list[tuple[float, Contact]] = field(default_factory=list)
    stopped_at: float | None = None  # time the stop condition held, if it did

    @property
    def duration(self) -> float:
        return self.frames[-1].t - self.frames[0].t if self.frames else 0.0


def rollout(run: SceneRun, seed: int, seconds: float, dt: float = DT,
            stop: Callable[[WorldState], bool] | None = None,
            on_frame: Callable[[WorldState, tuple[object, ...]], None] | None = None) -> Rollout:
    """Step the scene's world under its controller for ``seconds`` (or until ``stop`` holds).

    Every random choice comes from ``numpy.random.default_rng(seed)``: the same seed gives the same run.
    The world is restored to its initial snapshot first, so a SceneRun can be rolled out many times.
    """
    rng = np.random.default_rng(seed)
    world = run.world
    start = getattr(run, "_initial_snapshot", None)
    if start is None:
        start = world.snapshot()
        run._initial_snapshot = start  # type: ignore[attr-defined]
    world.restore(start)
    script = run.referee
    if script is not None:  # the scene's referee: world.game follows its script, frame by frame
        script.reset()
        world.set_game(script.of(world.state()))
    else:
        world.set_game(RUNNING)
    ws = world.state()
    states = run.controller.initial(ws, rng)
    out = Rollout(seed, dt, [ws])
    n = int(round(seconds / dt))
    for _ in range(n):
        if stop is not None and stop(ws):
            out.stopped_at = ws.t
            break
        actions, states, _busy, switches = run.controller.act(ws, states, rng)
        contacts = world.step(actions, dt)
        ws = world.state()
        if script is not None:
            game = script.of(ws)
            if game != ws.game:
                world.set_game(game)
                ws = world.state()
        out.frames.append(ws)
        out.actions.append(actions)
        out.switches.extend(switches)
        out.contacts.extend((ws.t, c) for c in contacts)
        if on_frame is not None:
            on_frame(ws, states)
    else:
        if stop is not None and stop(ws):
            out.stopped_at = ws.t
    return out
