"""The closed control loop: world source -> controller -> referee guard -> clamp -> transport, at 60 Hz.

:func:`run_loop` runs it with a watchdog: whenever the controller raises, overruns its frame budget,
vision goes silent, or the process is interrupted (Ctrl-C / SIGINT, SIGTERM), every robot of our team
that the loop knows about gets a stop command (zero velocity, no kick, dribbler off). Time is injectable
(``clock``/``sleep``) so tests run fast and deterministically.
"""

from __future__ import annotations

import concurrent.futures
import logging
import queue
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from types import FrameType
from typing import IO, Any, Protocol

from runtime.world.types import RobotAction, RobotId, Team, WorldState

from .commands import ClampStats, CommandLimits, RobotCommand, build_commands, stop_all
from .referee import RefereeGuard, RefereeState
from .transport import Transport

log = logging.getLogger(__name__)

Controller = Callable[[WorldState], Mapping[RobotId, RobotAction]]
_Plan = concurrent.futures.Future[Mapping[RobotId, RobotAction]]

# watchdog reasons
CONTROLLER_ERROR = "controller-error"
OVERRUN = "overrun"
VISION_SILENT = "vision-silent"
NO_WORLD = "no-world"


class WorldSource(Protocol):
    """Where the loop gets the world from (vision tracker or a simulated world)."""

    def poll(self, now: float) -> WorldState | None:
        """Latest world state (None if there is none yet). Must not block."""
        ...

    def last_update(self) -> float | None:
        """Clock time of the last fresh observation (None: never)."""
        ...


class Steppable(Protocol):
    """Anything with the PhysicsWorld protocol's ``step``/``state`` (e.g. runtime.world.physics.SimWorld)."""

    def step(self, actions: Mapping[RobotId, RobotAction], dt: float) -> Any: ...

    def state(self) -> WorldState: ...


class SimWorldSource:
    """World source over a simulated world: the commands the loop sends are what the world executes.

    Every :meth:`poll` after the first steps the world by ``dt`` with the commands given to
    :meth:`actuate` since the previous poll (robots without one get the world's stop command), so the
    simulated robots obey the watchdog and the referee guard exactly as real ones would.
    """

    def __init__(self, world: Steppable, dt: float = 1 / 60) -> None:
        self.world = world
        self.dt = dt
        self._pending: dict[RobotId, RobotAction] = {}
        self._started = False
        self._last: float | None = None
        self.steps = 0

    def poll(self, now: float) -> WorldState | None:
        if self._started:
            self.world.step(self._pending, self.dt)
            self.steps += 1
        self._started = True
        self._pending = {}
        self._last = now
        return self.world.state()

    def last_update(self) -> float | None:
        return self._last

    def actuate(self, commands: Sequence[RobotCommand], team: Team) -> None:
        for c in commands:
            self._pending[RobotId(team, c.id)] = c.to_action()


class _Worker:
    """One daemon thread running controller calls (a hung controller cannot block interpreter exit)."""

    def __init__(self) -> None:
        self._q: queue.Queue[Any] = queue.Queue()
        self._thread = threading.Thread(target=self._run, name="controller", daemon=True)
        self._thread.start()

    def submit(self, fn: Controller, world: WorldState) -> _Plan:
        fut: _Plan = concurrent.futures.Future()
        self._q.put((fut, fn, world))
        return fut

    def _run(self) -> None:
        while True:
            item = self._q.get()
            if item is None:
                return
            fut, fn, world = item
            if not fut.set_running_or_notify_cancel():
                continue
            try:
                fut.set_result(fn(world))
            except BaseException as e:  # delivered to the loop, which stops the robots
                fut.set_exception(e)

    def shutdown(self) -> None:
        self._q.put(None)


class _Terminated(BaseException):
    """Raised from the SIGTERM handler so that the loop unwinds and stops the robots."""


@dataclass(slots=True)
class FrameRecord:
    """What happened in one frame (passed to ``on_frame``)."""

    frame: int
    t: float  # loop clock
    world: WorldState | None
    commands: list[RobotCommand]
    watchdog: str | None  # reason the frame sent stop commands, None if the controller's commands went out
    plan_time: float | None  # seconds the controller took (None if not called or still running)


@dataclass(slots=True)
class LoopReport:
    """Summary of a :func:`run_loop` run."""

    reason: str = ""  # max-frames | duration | stopped | interrupted | terminated | controller-error
    frames: int = 0
    stop_frames: int = 0  # frames in which the watchdog sent stops
    watchdog: dict[str, int] = field(default_factory=dict)  # reason -> frames
    plan_calls: int = 0
    plan_time_total: float = 0.0
    plan_time_max: float = 0.0
    late_frames: int = 0  # frames that started more than one period late
    send_failures: int = 0  # transport.send raised (should not happen; counted, not fatal)
    final_stops_sent: int = 0  # stop frames sent on exit
    robots: set[int] = field(default_factory=set)  # our robot ids the loop knew (stopped on exit)
    last_error: str | None = None
    clamp: ClampStats = field(default_factory=ClampStats)

    @property
    def plan_time_mean(self) -> float:
        return self.plan_time_total / self.plan_calls if self.plan_calls else 0.0

    def summary(self) -> str:
        wd = ", ".join(f"{k} {v}" for k, v in sorted(self.watchdog.items())) or "none"
        return (f"{self.frames} frames ({self.reason}); planning mean {self.plan_time_mean * 1e3:.2f} ms,"
                f" max {self.plan_time_max * 1e3:.2f} ms; watchdog stops: {wd}; {self.clamp.summary()}")


class StatusLine:
    """A one-line status on a stream (rewritten in place on a terminal, one line per update otherwise)."""

    def __init__(self, stream: IO[str] | None = None, every: float = 0.5) -> None:
        self.stream = stream if stream is not None else sys.stderr
        self.every = every
        self._tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self._last_t: float | None = None
        self._last_frames = 0
        self.last_text = ""

    def maybe_write(self, now: float, frames: int, text_fn: Callable[[float], str]) -> None:
        if self._last_t is None:
            self._last_t, self._last_frames = now, frames
            return
        span = now - self._last_t
        if span < self.every:
            return
        fps = (frames - self._last_frames) / span if span > 0 else 0.0
        self._last_t, self._last_frames = now, frames
        self.last_text = text_fn(fps)
        try:
            if self._tty:
                self.stream.write("\r\x1b[2K" + self.last_text)
            else:
                self.stream.write(self.last_text + "\n")
            self.stream.flush()
        except (OSError, ValueError):
            pass

    def finish(self) -> None:
        if self._tty and self.last_text:
            try:
                self.stream.write("\n")
                self.stream.flush()
            except (OSError, ValueError):
                pass


def run_loop(source: WorldSource, controller: Controller, transport: Transport, *, team: Team = "blue",
             referee: Any = None, guard: RefereeGuard | None = None, limits: CommandLimits | None = None,
             rate: float = 60.0, budget: float | None = None, vision_timeout: float = 0.5,
             max_frames: int | None = None, duration: float | None = None,
             clock: Callable[[], float] = time.monotonic, sleep: Callable[[float], None] = time.sleep,
             robot_ids: Iterable[int] = (), threaded: bool = False,
             max_consecutive_errors: int | None = None, install_signal_handlers: bool = True,
             stop_event: threading.Event | None = None, status: bool | None = None,
             status_stream: IO[str] | None = None, status_every: float = 0.5, final_stop_repeats: int = 3,
             on_frame: Callable[[FrameRecord], None] | None = None) -> LoopReport:
    """Run the control loop until ``max_frames``/``duration``/``stop_event``/interrupt; return a report.

    Each frame (``rate`` Hz): read the referee (``referee.poll()`` -> RefereeState or None) and the world
    (``source.poll(now)``); call ``controller(world)`` -> ``{RobotId: RobotAction}``; build robot
    commands for our ``team`` (field->robot frame, clamped to ``limits``), let ``guard`` (default: a
    :class:`RefereeGuard` for ``team``) enforce HALT/STOP, send them with ``transport.send`` and hand
    them to ``source.actuate`` if the source has it (simulated world).

    Watchdog (stop commands to every known robot: ids in ``robot_ids``, ever seen in the world, or ever
    commanded): the controller raised; it took longer than ``budget`` (default one period); the
    source's ``last_update()`` is older than ``vision_timeout``; on exit for any reason, including
    KeyboardInterrupt and SIGTERM (``final_stop_repeats`` stop frames). Known robots the controller gave
    no action get a stop command in every frame.

    ``threaded=True`` runs the controller in a worker thread so that even a controller that hangs
    cannot hold the loop: the loop keeps sending stops at ``rate`` until it returns (its late result
    is discarded). ``max_consecutive_errors``: end the run after that many controller exceptions in a
    row (None: keep going, sending stops). The caller owns ``transport``/``source`` (not closed here).

    ``status``: print a status line (frame rate, planning time, state) to ``status_stream`` (default
    stderr) every ``status_every`` s; None = only if that stream is a terminal. If the controller has a
    ``status()`` method its text is included as the plan state.
    """
    period = 1.0 / rate
    budget = period if budget is None else budget
    limits = limits if limits is not None else CommandLimits()
    guard = guard if guard is not None else RefereeGuard(team)
    report = LoopReport()
    report.robots.update(int(i) for i in robot_ids)
    stream = status_stream if status_stream is not None else sys.stderr
    if status is None:
        status = bool(getattr(stream, "isatty", lambda: False)())
    line = StatusLine(stream, status_every) if status else None
    executor = _Worker() if threaded else None
    inflight: _Plan | None = None
    inflight_t0 = 0.0
    state = "starting"
    consecutive_errors = 0
    seen_errors: set[str] = set()
    actuate = getattr(source, "actuate", None)
    on_referee = getattr(source, "on_referee", None)
    ctl_status = getattr(controller, "status", None)

    def send(cmds: list[RobotCommand]) -> None:
        try:
            transport.send(cmds, team)
        except Exception as e:  # a transport must not raise, but a stop frame must never be skipped
            report.send_failures += 1
            report.last_error = f"transport.send failed: {e!r}"
            log.error("transport.send failed", exc_info=True)
        if actuate is not None:
            actuate(cmds, team)

    def watchdog(reason: str) -> list[RobotCommand]:
        report.stop_frames += 1
        report.watchdog[reason] = report.watchdog.get(reason, 0) + 1
        cmds = stop_all(report.robots)
        send(cmds)
        return cmds

    def note_error(e: BaseException) -> None:
        nonlocal consecutive_errors
        consecutive_errors += 1
        report.last_error = f"controller raised {type(e).__name__}: {e}"
        key = f"{type(e).__name__}: {e}"
        if key not in seen_errors:  # full traceback once per distinct error
            seen_errors.add(key)
            log.error("controller raised; robots stopped", exc_info=e)

    def status_text(fps: float) -> str:
        extra = ""
        if callable(ctl_status):
            try:
                extra = f" | plan {ctl_status()}"
            except Exception as e:  # status is cosmetic
                extra = f" | plan status failed: {e!r}"
        ref = guard.command or "-"
        ts = transport.stats
        return (f"[{transport.name}] {fps:5.1f} Hz | planning {report.plan_time_mean * 1e3:5.2f} ms"
                f" (max {report.plan_time_max * 1e3:.2f}) | {state}{extra} | ref {ref}"
                f" | clamps {report.clamp.total} | sent {ts.frames} err {ts.send_errors + ts.sim_errors}")

    old_term: Any = None
    installed = False
    if install_signal_handlers and threading.current_thread() is threading.main_thread():
        def _on_term(signum: int, frame: FrameType | None) -> None:
            raise _Terminated()

        try:
            old_term = signal.signal(signal.SIGTERM, _on_term)
            installed = True
        except (ValueError, OSError):
            installed = False

    start = clock()
    deadline = start
    try:
        while True:
            if max_frames is not None and report.frames >= max_frames:
                report.reason = "max-frames"
                break
            now = clock()
            if duration is not None and now - start >= duration:
                report.reason = "duration"
                break
            if stop_event is not None and stop_event.is_set():
                report.reason = "stopped"
                break
            frame_no = report.frames
            report.frames += 1

            ref: RefereeState | None = None
            if referee is not None:
                try:
                    ref = referee.poll()
                except Exception as e:
                    report.last_error = f"referee poll failed: {e!r}"
                guard.update(ref)
                if ref is not None and on_referee is not None:
                    on_referee(ref.blue_team_on_positive_half)
            world = source.poll(now)
            if world is not None:
                report.robots.update(r.id for r in world.robots if r.team == team)
            try:
                transport.poll_feedback()
            except Exception as e:
                report.last_error = f"transport.poll_feedback failed: {e!r}"
            last = source.last_update()

            reason: str | None = None
            plan_time: float | None = None
            actions: Mapping[RobotId, RobotAction] | None = None
            if world is None or last is None:
                reason, state = NO_WORLD, "waiting for the world (no vision yet)"
            elif now - last > vision_timeout:
                reason, state = VISION_SILENT, f"STOPPED: vision silent for {now - last:.2f} s"
            elif executor is None:
                t0 = clock()
                try:
                    actions = controller(world)
                    consecutive_errors = 0
                except Exception as e:
                    note_error(e)
                    reason, state = CONTROLLER_ERROR, f"STOPPED: {report.last_error}"
                plan_time = clock() - t0
                report.plan_calls += 1
                report.plan_time_total += plan_time
                report.plan_time_max = max(report.plan_time_max, plan_time)
                if reason is None and plan_time > budget:
                    actions = None
                    reason, state = OVERRUN, f"STOPPED: planning overran ({plan_time * 1e3:.1f} ms)"
            else:
                if inflight is None:
                    inflight, inflight_t0 = executor.submit(controller, world), clock()
                    fresh = True
                else:
                    fresh = False  # still busy with a frame we already gave up on
                remaining = max(0.0, budget - (clock() - inflight_t0)) if fresh else 0.0
                done, _ = concurrent.futures.wait([inflight], timeout=remaining)
                if done:
                    fut, inflight = inflight, None
                    plan_time = clock() - inflight_t0
                    report.plan_calls += 1
                    report.plan_time_total += plan_time
                    report.plan_time_max = max(report.plan_time_max, plan_time)
                    exc = fut.exception()
                    if exc is not None:
                        note_error(exc)
                        reason, state = CONTROLLER_ERROR, f"STOPPED: {report.last_error}"
                    elif not fresh or plan_time > budget:
                        reason, state = OVERRUN, f"STOPPED: planning overran ({plan_time * 1e3:.1f} ms)"
                    else:
                        actions = fut.result()
                        consecutive_errors = 0
                else:
                    reason, state = OVERRUN, "STOPPED: planning overran (still running)"

            if reason is not None:
                cmds = watchdog(reason)
            else:
                assert actions is not None
                try:
                    cmds = build_commands(actions, world, team, limits, report.clamp)
                    cmds = guard.apply(cmds, world)
                except Exception as e:  # malformed controller output (e.g. not RobotActions)
                    note_error(e)
                    reason, state = CONTROLLER_ERROR, f"STOPPED: {report.last_error}"
                    cmds = watchdog(reason)
                else:
                    commanded = {c.id for c in cmds}
                    report.robots.update(commanded)
                    cmds += stop_all(report.robots - commanded)
                    cmds.sort(key=lambda c: c.id)
                    send(cmds)
                    mode = guard.mode
                    state = "running" if mode == "free" else f"running ({guard.command})"
            if on_frame is not None:
                on_frame(FrameRecord(frame_no, now, world, cmds, reason, plan_time))
            if line is not None:
                line.maybe_write(now, report.frames, status_text)
            if (reason == CONTROLLER_ERROR and max_consecutive_errors is not None
                    and consecutive_errors >= max_consecutive_errors):
                report.reason = "controller-error"
                break

            deadline += period
            delay = deadline - clock()
            if delay > 0:
                sleep(delay)
            elif delay < -period:
                report.late_frames += 1
                deadline = clock()
    except KeyboardInterrupt:
        report.reason = "interrupted"
    except _Terminated:
        report.reason = "terminated"
    finally:
        # whatever happened (including exceptions we do not handle), robots must not keep driving
        for _ in range(max(1, final_stop_repeats)):
            try:
                transport.send(stop_all(report.robots), team)
                report.final_stops_sent += 1
            except Exception as e:
                report.last_error = f"final stop failed: {e!r}"
        if actuate is not None:
            try:
                actuate(stop_all(report.robots), team)
            except Exception:
                pass
        if executor is not None:
            executor.shutdown()
        if installed:
            try:
                signal.signal(signal.SIGTERM, old_term if old_term is not None else signal.SIG_DFL)
            except (ValueError, OSError):
                pass
        if line is not None:
            line.finish()
    if not report.reason:
        report.reason = "error"
    return report

