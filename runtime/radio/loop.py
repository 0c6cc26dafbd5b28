"""The closed control loop: world source -> controller -> referee guard -> clamp -> transport, at 60 Hz.

:func:`run_loop` runs it with a watchdog: whenever the controller raises, overruns its frame budget,
vision goes silent, or the process is interrupted (Ctrl-C / SIGINT, SIGTERM), every robot of our team
that the loop knows about gets a stop command (zero velocity, no kick, dribbler off). Time is injectable
(``clock``/``sleep``) so tests run fast and deterministically.
"""

from __future__ import annotations

import concurrent.futures
import logging
import math
import queue
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterable, Mapping, Sequence, Set
from dataclasses import dataclass, field, replace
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


class KickLatch:
    """Keeps a kick armed for a few frames: a real kicker fires only while the ball touches it, so a kick sent
    in a single frame with the ball a little short is lost. A robot's kick is re-sent every frame until the
    ball is seen to leave it (farther by ``leave_distance``, or faster than ``leave_speed`` away from it),
    feedback reports the kick, or ``hold`` seconds pass."""

    def __init__(self, hold: float = 0.3, leave_distance: float = 0.05, leave_speed: float = 1.0) -> None:
        self.hold = hold
        self.leave_distance = leave_distance
        self.leave_speed = leave_speed
        self.armed: dict[int, tuple[float, bool, float, float]] = {}  # id -> (speed, chip, since, distance)
        self.resent = 0  # commands that carried a re-sent kick
        self.released: dict[str, int] = {}  # why latches ended

    @staticmethod
    def _ball(world: WorldState | None, team: Team, rid: int) -> tuple[float, float] | None:
        if world is None:
            return None
        r = world.robots.get(RobotId(team, rid))
        if r is None:
            return None
        dx, dy = world.ball.x - r.x, world.ball.y - r.y
        d = math.hypot(dx, dy)
        away = (world.ball.vx - r.vx) * dx / d + (world.ball.vy - r.vy) * dy / d if d > 1e-6 else 0.0
        return d, away

    def _end(self, rid: int, why: str) -> None:
        del self.armed[rid]
        self.released[why] = self.released.get(why, 0) + 1

    def apply(self, cmds: list[RobotCommand], world: WorldState | None, team: Team, now: float,
              kicked: Set[int] = frozenset()) -> list[RobotCommand]:
        out = []
        for c in cmds:
            arm = self.armed.get(c.id)
            if arm is not None:
                seen = self._ball(world, team, c.id)
                if c.id in kicked:
                    self._end(c.id, "feedback")
                elif now - arm[2] > self.hold:
                    self._end(c.id, "timeout")
                elif seen is not None and (seen[0] > arm[3] + self.leave_distance or seen[1] > self.leave_speed):
                    self._end(c.id, "ball-left")
            if c.kick_speed > 0:
                if c.id not in self.armed:
                    seen = self._ball(world, team, c.id)
                    self.armed[c.id] = (c.kick_speed, c.chip, now, seen[0] if seen is not None else 0.0)
            elif c.id in self.armed:
                speed, chip, _, _ = self.armed[c.id]
                c = replace(c, kick_speed=speed, chip=chip)
                self.resent += 1
            out.append(c)
        return out

    def clear(self) -> None:
        self.armed.clear()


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

    reason: str = ""  # goal | max-frames | duration | stopped | no-vision | interrupted | terminated | controller-error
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
    controller_errors: int = 0
    referee_failures: int = 0  # referee.poll raised
    feedback_failures: int = 0  # transport.poll_feedback (or the source's use of it) raised
    final_stop_failures: int = 0  # final stop frames that could not be sent
    signals_during_stop: int = 0  # SIGTERMs that arrived while the final stops went out (ignored)
    kicks_resent: int = 0  # commands that re-sent a kick (KickLatch)
    vanished_stops: int = 0  # stop commands sent once to our robots that left the world
    goal_at: float | None = None  # loop time (s since start) the goal / success state was seen
    source_text: str = ""  # the world source's counters (vision packets...) at the end

    @property
    def plan_time_mean(self) -> float:
        return self.plan_time_total / self.plan_calls if self.plan_calls else 0.0

    def summary(self) -> str:
        wd = ", ".join(f"{k} {v}" for k, v in sorted(self.watchdog.items())) or "none"
        text = (f"{self.frames} frames ({self.reason}); planning mean {self.plan_time_mean * 1e3:.2f} ms,"
                f" max {self.plan_time_max * 1e3:.2f} ms; watchdog stops: {wd}; {self.clamp.summary()}")
        fails = [f"{n} {k}" for k, n in (("controller errors", self.controller_errors),
                                          ("referee failures", self.referee_failures),
                                          ("feedback failures", self.feedback_failures),
                                          ("send failures", self.send_failures),
                                          ("final-stop failures", self.final_stop_failures)) if n]
        text += "; " + (", ".join(fails) if fails else "no failures")
        if self.kicks_resent:
            text += f"; kicks re-sent {self.kicks_resent}"
        if self.source_text:
            text += f"; {self.source_text}"
        return text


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


class CapturePace(Protocol):
    """The sender's clock the loop's frames can follow (``run_loop(pace=...)``)."""

    def capture_time(self, now: float) -> float | None:
        """Take in what arrived; the newest capture time (s, the sender's clock), None before any."""
        ...

    def wait(self, timeout: float) -> None:
        """Block until new input may have arrived, at most ``timeout`` s."""
        ...


def _follow_capture(pace: CapturePace, cap0: float, limit: float, step: float, clock: Callable[[], float]) -> None:
    """Wait until the capture clock passed ``cap0 + step`` (or went back: a restart), or ``clock()`` reached
    ``limit``."""
    while True:
        t = clock()
        if t >= limit:
            return
        c = pace.capture_time(t)
        if c is not None and (c >= cap0 + step or c < cap0):
            return
        pace.wait(min(0.004, limit - t))


def _note_goal(report: LoopReport, t: float) -> bool:
    report.goal_at = t
    return True


def run_loop(source: WorldSource, controller: Controller, transport: Transport, *, team: Team = "blue",
             referee: Any = None, guard: RefereeGuard | None = None, limits: CommandLimits | None = None,
             rate: float = 60.0, budget: float | None = None, vision_timeout: float = 0.08,
             max_frames: int | None = None, duration: float | None = None,
             clock: Callable[[], float] = time.monotonic, sleep: Callable[[float], None] = time.sleep,
             robot_ids: Iterable[int] = (), threaded: bool = False,
             max_consecutive_errors: int | None = None, install_signal_handlers: bool = True,
             stop_event: threading.Event | None = None, status: bool | None = None,
             status_stream: IO[str] | None = None, status_every: float = 0.5, final_stop_repeats: int = 3,
             on_frame: Callable[[FrameRecord], None] | None = None,
             until: Callable[[WorldState], bool] | None = None, first_world_timeout: float | None = None,
             kick_latch: KickLatch | None = None, timer: Callable[[], float] | None = None,
             stop_at_goal: bool = True, pace: CapturePace | None = None) -> LoopReport:
    """Run the control loop until ``max_frames``/``duration``/``stop_event``/``until``/interrupt; return a report.

    Each frame (``rate`` Hz): read the referee (``referee.poll()`` -> RefereeState or None) and the world
    (``source.poll(now)``); call ``controller(world)`` -> ``{RobotId: RobotAction}``; build robot
    commands for our ``team`` (field->robot frame, clamped to ``limits``), keep kicks armed
    (``kick_latch``, default a :class:`KickLatch`), let ``guard`` (default: a :class:`RefereeGuard` for
    ``team``) enforce HALT/STOP, send them with ``transport.send`` and hand them to ``source.actuate`` if
    the source has it (simulated world). A controller with ``commit(sent: bool)`` learns each frame
    whether its actions went out unchanged. Feedback from ``transport.poll_feedback()`` goes to
    ``source.on_feedback`` if the source has it.

    Our robots: the ids in ``robot_ids`` (or, without them, every robot the controller ever gave an
    action). Normal frames command those present in the world (a known robot without an action gets a
    stop; one that left the world gets a single stop). Watchdog frames stop every known robot: the
    controller raised; it took longer than ``budget`` (default one period); the source's
    ``last_update()`` is older than ``vision_timeout`` (default 80 ms, so robots stop within 100 ms of
    silence and no moving command comes from an older world); on exit for any reason, including
    KeyboardInterrupt and SIGTERM (``final_stop_repeats`` stop frames; further SIGTERMs are ignored while
    they go out).

    Endings (``LoopReport.reason``): ``goal`` (``until(world)`` held; with ``stop_at_goal=False`` the time
    is only noted in ``goal_at`` and the run goes on), ``max-frames``, ``duration``,
    ``stopped``, ``no-vision`` (no world within ``first_world_timeout`` s), ``controller-error``
    (``max_consecutive_errors`` in a row), ``interrupted`` (SIGINT), ``terminated`` (SIGTERM).

    ``threaded=True`` runs the controller in a worker thread so that even a controller that hangs
    cannot hold the loop: the loop keeps sending stops at ``rate`` until it returns (its late result
    is discarded). A controller that plans beside the loop itself (runtime.planner.closed_loop.LivePlanner)
    needs no thread here. The caller owns ``transport``/``source`` (not closed here).

    ``timer``: what measures the controller's time (default ``clock``; a virtual clock needs a real timer).

    ``pace``: the sender's clock (a :class:`CapturePace`, e.g. the :class:`~runtime.radio.vision.VisionSource`):
    once vision has come, each frame waits until the newest capture time advanced by most of a period
    instead of for the wall clock, at most ``max(period, vision_timeout)`` (then the watchdog's frame). A
    simulator slower than real time (grSim on a loaded machine: 25-50 steps per second) then gets one
    frame per step, and the planner's 1/60 s per frame is the simulator's; with real-time vision the
    frames come at ``rate`` as before.

    ``status``: print a status line (frame rate, planning time, state, vision counters) to
    ``status_stream`` (default stderr) every ``status_every`` s; None = only if that stream is a terminal.
    """
    period = 1.0 / rate
    budget = period if budget is None else budget
    limits = limits if limits is not None else CommandLimits()
    guard = guard if guard is not None else RefereeGuard(team)
    latch = kick_latch if kick_latch is not None else KickLatch()
    timer = timer if timer is not None else clock
    report = LoopReport()
    fixed = frozenset(int(i) for i in robot_ids)
    report.robots.update(fixed)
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
    on_feedback = getattr(source, "on_feedback", None)
    src_status = getattr(source, "status", None)
    ctl_status = getattr(controller, "status", None)
    ctl_commit = getattr(controller, "commit", None)
    present_before: set[int] = set()
    moving_last: set[int] = set()  # robots whose last command was not a stop

    def send(cmds: list[RobotCommand]) -> None:
        try:
            transport.send(cmds, team)
        except Exception as e:  # a transport must not raise, but a stop frame must never be skipped
            report.send_failures += 1
            report.last_error = f"transport.send failed: {e!r}"
            log.error("transport.send failed", exc_info=True)
        if actuate is not None:
            actuate(cmds, team)
        for c in cmds:
            if c.is_stop:
                moving_last.discard(c.id)
            else:
                moving_last.add(c.id)

    def watchdog(reason: str) -> list[RobotCommand]:
        report.stop_frames += 1
        report.watchdog[reason] = report.watchdog.get(reason, 0) + 1
        latch.clear()
        cmds = stop_all(report.robots)
        send(cmds)
        return cmds

    def note_error(e: BaseException) -> None:
        nonlocal consecutive_errors
        consecutive_errors += 1
        report.controller_errors += 1
        report.last_error = f"controller raised {type(e).__name__}: {e}"
        key = f"{type(e).__name__}: {e}"
        if key not in seen_errors:  # full traceback once per distinct error
            seen_errors.add(key)
            log.error("controller raised; robots stopped", exc_info=e)

    def source_text() -> str:
        if not callable(src_status):
            return ""
        try:
            return str(src_status())
        except Exception as e:  # status is cosmetic
            return f"source status failed: {e!r}"

    def status_text(fps: float) -> str:
        extra = ""
        if callable(ctl_status):
            try:
                extra = f" | plan {ctl_status()}"
            except Exception as e:  # status is cosmetic
                extra = f" | plan status failed: {e!r}"
        src = source_text()
        src = f" | {src}" if src else ""
        ref = guard.command or "-"
        ts = transport.stats
        fails = report.referee_failures + report.feedback_failures + report.send_failures
        return (f"[{transport.name}] {fps:5.1f} Hz | planning {report.plan_time_mean * 1e3:5.2f} ms"
                f" (max {report.plan_time_max * 1e3:.2f}) | {state}{extra}{src} | ref {ref}"
                f" | clamps {report.clamp.total} | sent {ts.frames} err {ts.send_errors + ts.sim_errors}"
                f" | failures {fails}")

    old_term: Any = None
    installed = False
    stopping = [False]
    if install_signal_handlers and threading.current_thread() is threading.main_thread():
        def _on_term(signum: int, frame: FrameType | None) -> None:
            if stopping[0]:  # the final stops are going out: do not abort them
                report.signals_during_stop += 1
                return
            stopping[0] = True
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
                    report.referee_failures += 1
                    report.last_error = f"referee poll failed: {e!r}"
                guard.update(ref)
                if ref is not None and on_referee is not None:
                    on_referee(ref.blue_team_on_positive_half)
            kicked: set[int] = set()
            try:
                fb = transport.poll_feedback()
                kicked = {r.id for r in fb.robots if (r.team is None or r.team == team)
                          and (r.flat_kick or r.chip_kick)}
                if on_feedback is not None:
                    on_feedback(fb, now)
            except Exception as e:
                report.feedback_failures += 1
                report.last_error = f"feedback failed: {e!r}"
            world = source.poll(now)
            last = source.last_update()
            cap0 = pace.capture_time(now) if pace is not None else None
            present = {r.id for r in world.robots if r.team == team} if world is not None else set()

            reason: str | None = None
            plan_time: float | None = None
            actions: Mapping[RobotId, RobotAction] | None = None
            if world is None or last is None:
                reason, state = NO_WORLD, "waiting for the world (no vision yet)"
                if first_world_timeout is not None and now - start >= first_world_timeout:
                    report.reason = "no-vision"
                    watchdog(reason)
                    break
            elif now - last > vision_timeout:
                reason, state = VISION_SILENT, f"STOPPED: vision silent for {now - last:.2f} s"
            elif until is not None and report.goal_at is None and until(world) and _note_goal(report, now - start) \
                    and stop_at_goal:
                report.reason = "goal"
                break
            elif executor is None:
                t0 = timer()
                try:
                    actions = controller(world)
                    consecutive_errors = 0
                except Exception as e:
                    note_error(e)
                    reason, state = CONTROLLER_ERROR, f"STOPPED: {report.last_error}"
                plan_time = timer() - t0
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

            sent_as_planned = False
            if reason is not None:
                cmds = watchdog(reason)
            else:
                assert actions is not None and world is not None
                try:
                    planned = build_commands(actions, world, team, limits, report.clamp)
                    if fixed:
                        planned = [c for c in planned if c.id in fixed]
                    planned = latch.apply(planned, world, team, now, kicked)
                    cmds = guard.apply(planned, world)
                except Exception as e:  # malformed controller output (e.g. not RobotActions)
                    note_error(e)
                    reason, state = CONTROLLER_ERROR, f"STOPPED: {report.last_error}"
                    cmds = watchdog(reason)
                else:
                    sent_as_planned = cmds == planned
                    commanded = {c.id for c in cmds}
                    report.robots.update(commanded)
                    # known robots in the world without an action: stop; a robot that just left: one stop
                    idle = {i for i in report.robots - commanded if i in present}
                    gone = {i for i in report.robots - commanded - present
                            if i in present_before or i in moving_last}
                    report.vanished_stops += len(gone)
                    cmds += stop_all(idle | gone)
                    cmds.sort(key=lambda c: c.id)
                    send(cmds)
                    mode = guard.mode
                    state = "running" if mode == "free" else f"running ({guard.command})"
            if ctl_commit is not None and world is not None and last is not None:
                try:
                    ctl_commit(sent_as_planned)
                except Exception as e:
                    note_error(e)
            present_before = present
            report.kicks_resent = latch.resent
            if on_frame is not None:
                on_frame(FrameRecord(frame_no, now, world, cmds, reason, plan_time))
            if line is not None:
                line.maybe_write(now, report.frames, status_text)
            if (reason == CONTROLLER_ERROR and max_consecutive_errors is not None
                    and consecutive_errors >= max_consecutive_errors):
                report.reason = "controller-error"
                break

            if pace is not None and cap0 is not None:  # one frame per step of the sender's clock
                _follow_capture(pace, cap0, now + max(period, vision_timeout), 0.75 * period, clock)
                deadline = clock()
            else:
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
        stopping[0] = True
        for _ in range(max(1, final_stop_repeats)):
            try:
                transport.send(stop_all(report.robots), team)
                report.final_stops_sent += 1
            except Exception as e:
                report.final_stop_failures += 1
                report.last_error = f"final stop failed: {e!r}"
        if actuate is not None:
            try:
                actuate(stop_all(report.robots), team)
            except Exception:
                report.final_stop_failures += 1
        if executor is not None:
            executor.shutdown()
        if installed:
            try:
                signal.signal(signal.SIGTERM, old_term if old_term is not None else signal.SIG_DFL)
            except (ValueError, OSError):
                pass
        if line is not None:
            line.finish()
        report.source_text = source_text()
    if not report.reason:
        report.reason = "error"
    return report
