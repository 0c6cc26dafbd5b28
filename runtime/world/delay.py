"""Command delay of the built-in world (issue 16): actions take effect ``RobotSpec.command_delay`` seconds after
they are given, as on a real robot or simulator (radio, firmware and simulator frame latency).

:class:`DelayedWorld` is a :class:`~runtime.world.physics.SimWorld` that queues each step's actions with their
issue time and, for every robot, applies the latest action issued at least ``command_delay`` before the
current instant (a stop before the first one arrives). When the effective action of some robot changes
inside a step, the step is split at that instant, so fractional delays (73 ms at 60 Hz) are exact. A kick
is a one-frame pulse: it is applied in the first piece in which its action is effective only. The queue is
part of the snapshot, so planning over this world stays exact.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from .physics import SimWorld, Snapshot
from .types import STOP_ACTION, Contact, RobotAction, RobotId, WorldState

__all__ = ["DelayedWorld", "make_world"]

_EPS = 1e-9


class DelayedWorld(SimWorld):
    """A SimWorld whose robots execute their commands ``command_delay`` (per robot spec) late."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._delays = [self.robot_specs[rid].command_delay for rid in self.robot_ids]
        # (issue time, actions in robot_ids order), oldest first
        self._queue: list[tuple[float, tuple[RobotAction | None, ...]]] = []

    @property
    def delays(self) -> tuple[float, ...]:
        """Each robot's command delay, s, in :attr:`robot_ids` order."""
        return tuple(self._delays)

    def _effective(self, k: int, at: float) -> tuple[int, RobotAction | None]:
        """Index in the queue and action of robot ``k`` in effect at time ``at`` (-1, None: none yet)."""
        d = self._delays[k]
        for i in range(len(self._queue) - 1, -1, -1):
            t_issue, acts = self._queue[i]
            if t_issue + d <= at + _EPS:
                return i, acts[k]
        return -1, None

    def step(self, actions: Mapping[RobotId, RobotAction] | Sequence[RobotAction | None],
             dt: float) -> list[Contact]:
        if not (dt > 0 and math.isfinite(dt)):
            raise ValueError(f"dt must be a positive finite number of seconds, got {dt!r}")
        ids = self.robot_ids
        if isinstance(actions, Mapping):
            acts = tuple(actions.get(rid) for rid in ids)
        else:
            acts = tuple(actions)
            if len(acts) != len(ids):
                raise ValueError(f"expected {len(ids)} actions in robot_ids order, got {len(acts)}")
        t0 = self.time
        self._queue.append((t0, acts))
        t1 = t0 + dt
        # instants inside the step where some robot's effective action changes
        cuts = sorted({t + d for t, _ in self._queue for d in self._delays if t0 + _EPS < t + d < t1 - _EPS})
        bounds = [t0, *cuts, t1]
        merged: dict[tuple[str, str], list[float]] = {}
        kicked: set[tuple[int, int]] = set()  # (queue index, robot) whose kick was applied
        for a, b in zip(bounds, bounds[1:], strict=False):
            seg: list[RobotAction | None] = []
            for k in range(len(ids)):
                i, act = self._effective(k, a)
                if act is not None and act.kick_speed > 0:
                    if (i, k) in kicked:
                        act = RobotAction(act.vx, act.vy, act.w, act.frame, 0.0, act.chip, act.dribbler)
                    else:
                        kicked.add((i, k))
                seg.append(act if act is not None else STOP_ACTION)
            for c in super().step(seg, b - a):
                rec = merged.setdefault((c.a, c.b), [0.0, 0.0])
                rec[0] += c.impulse
                rec[1] = max(rec[1], c.relative_speed)
        # the kick pulse of an action already applied must not fire again in a later step
        self._consume_kicks(kicked)
        self._prune()
        contacts = [Contact(x, y, imp, sp) for (x, y), (imp, sp) in sorted(merged.items())]
        self._last_contacts = contacts
        return contacts

    def _consume_kicks(self, kicked: set[tuple[int, int]]) -> None:
        for i, k in kicked:
            t, acts = self._queue[i]
            a = acts[k]
            if a is not None and a.kick_speed > 0:
                lst = list(acts)
                lst[k] = RobotAction(a.vx, a.vy, a.w, a.frame, 0.0, a.chip, a.dribbler)
                self._queue[i] = (t, tuple(lst))

    def _prune(self) -> None:
        """Drop entries no robot can need any more (superseded for every robot before now)."""
        now = self.time
        keep_from = min((max(self._effective(k, now)[0], 0) for k in range(len(self.robot_ids))), default=0)
        if keep_from > 0:
            del self._queue[:keep_from]

    def pending(self) -> list[tuple[float, tuple[RobotAction | None, ...]]]:
        """The queued actions (issue time, actions in robot_ids order) not yet superseded."""
        return list(self._queue)

    def clear_pending(self) -> None:
        """Forget the commands in flight (robots then get stops until new commands arrive)."""
        self._queue.clear()

    def snapshot(self) -> Snapshot:
        return (super().snapshot(), tuple(self._queue))

    def restore(self, snap: Snapshot) -> None:
        inner, queue = snap
        super().restore(inner)
        self._queue = list(queue)

    def state_of(self, snap: Snapshot) -> WorldState:
        return super().state_of(snap[0])


def make_world(*args: Any, **kwargs: Any) -> SimWorld:
    """A :class:`SimWorld`, or a :class:`DelayedWorld` if any robot spec has a command delay."""
    base = kwargs.get("robot_spec")
    specs = list((kwargs.get("robot_specs") or {}).values()) + ([base] if base is not None else [])
    if any(s.command_delay > 0 for s in specs):
        return DelayedWorld(*args, **kwargs)
    return SimWorld(*args, **kwargs)
