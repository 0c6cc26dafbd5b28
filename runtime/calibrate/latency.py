"""Latency in the loop (issue 16): plan from where the robots will be when the command arrives.

A frame seen now was captured ``vision_delay`` ago, and the command computed now acts ``command_delay`` from now.
:class:`LatencyCompensator` wraps a loop controller: it keeps the actions it handed out, and before each call
steps a private built-in world (the calibrated spec, no delay of its own) from the observed state through the
actions of the last ``round((vision_delay + command_delay) / dt)`` frames - the ones still in flight - with the
other robots moving at their observed velocity, then gives the controller that predicted state (a Smith
predictor). Its time is the observed time plus the prediction.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Mapping
from typing import Any

from runtime.world.field import Field
from runtime.world.physics import SimWorld
from runtime.world.spec import WorldSpec
from runtime.world.types import RobotAction, RobotId, WorldState

__all__ = ["LatencyCompensator"]


class LatencyCompensator:
    """A loop controller ``(WorldState) -> actions`` that predicts the world forward by the loop's latency.

    ``frames``: how many frames to predict (default from ``spec.total_delay`` and ``dt``). Attributes the
    loop or the command line read (``commit``, ``status``, ``reached``, counters) go to the wrapped controller.
    """

    def __init__(self, inner: Any, spec: WorldSpec, field: Field, dt: float = 1 / 60,
                 frames: int | None = None) -> None:
        self.inner = inner
        self.spec = spec
        self.field = field
        self.dt = dt
        self.frames = round(spec.total_delay / dt) if frames is None else frames
        self.robot_spec = spec.robot.model_copy(update={"command_delay": 0.0})
        self._sent: deque[dict[RobotId, RobotAction]] = deque(maxlen=max(1, self.frames))
        self._world: SimWorld | None = None
        self._ids: tuple[RobotId, ...] = ()
        self._last: dict[RobotId, RobotAction] = {}
        self.predictions = 0

    def predict(self, ws: WorldState) -> WorldState:
        """The observed world stepped through the actions in flight."""
        if self.frames <= 0 or not self._sent:
            return ws
        ids = tuple(sorted(ws.robots))
        if self._world is None or ids != self._ids:
            self._world = SimWorld(self.field, dict(ws.robots), ws.ball, robot_spec=self.robot_spec,
                                   ball_spec=self.spec.ball, t=ws.t)
            self._ids = ids
        w = self._world
        w.set_state(ws)
        history = list(self._sent)[-self.frames:]
        history = [{}] * (self.frames - len(history)) + history
        for acts in history:
            step: dict[RobotId, RobotAction] = {}
            for rid, rs in ws.robots.items():
                a = acts.get(rid)
                step[rid] = a if a is not None else RobotAction(rs.vx, rs.vy, rs.w, frame="field")
            w.step(step, self.dt)
        self.predictions += 1
        return w.state()

    def __call__(self, ws: WorldState) -> dict[RobotId, RobotAction]:
        acts = self.inner(self.predict(ws))
        self._last = dict(acts)
        self._sent.append(self._last)
        return acts

    def commit(self, sent: bool, actions: Mapping[RobotId, RobotAction] | None = None) -> None:
        """What went out (see LivePlanner.commit): as planned, stops instead, or ``actions`` for the robots
        the referee guard changed; the actions in flight are those."""
        if not sent and self._sent:
            if actions is None:  # stops went out instead: the robots got those
                self._sent[-1] = {rid: RobotAction() for rid in self._last}
            else:
                self._sent[-1] = {**self._last, **actions}
        c = getattr(self.inner, "commit", None)
        if c is not None:
            if actions is not None and not sent:
                c(sent, actions=actions)
            else:
                c(sent)

    def __getattr__(self, name: str) -> Any:
        return getattr(self.inner, name)
