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

from runtime.game.state import GameState, GameStateTracker
from runtime.world.types import RobotAction, RobotId, Team, WorldState

from .commands import ClampStats, CommandLimits, RobotCommand, build_commands, stop_all
from .loop_referee import RefereeSteps
from .referee import RefereeGuard
from .transport import Transport
from .watchdog import CONTROLLER_ERROR, LATE, NO_BALL, NO_WORLD, OVERRUN, VISION_SILENT, Watchdog

__all__ = ["CONTROLLER_ERROR", "LATE", "NO_BALL", "NO_WORLD", "OVERRUN", "VISION_SILENT", "CapturePace", "Controller",
           "FrameRecord", "KickLatch", "LoopReport", "SimWorldSource", "StatusLine", "Steppable", "WorldSource",
           "run_loop"]

log = logging.getLogger(__name__)

Controller = Callable[[WorldState], Mapping[RobotId, RobotAction]]
_Plan = concurrent.futures.Future[Mapping[RobotId, RobotAction]]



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
    late_stops: int = 0  # frames that started more than ``late_after`` after the previous one (robots stopped)
    longest_gap: float = 0.0  # s, the longest time between two frame starts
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
    hook_failures: int = 0  # on_frame (recording, animation capture) raised: counted, the run goes on
    transport_errors: int = 0  # the transport's own send errors (TransportStats.send_errors + sim_errors)
    transport_error: str | None = None  # the last of them
    vision_lost_at: float | None = None  # loop time vision had been silent for ``vision_lost_after`` s
    source_text: str = ""  # the world source's counters (vision packets...) at the end
    game_frames: dict[str, int] = field(default_factory=dict)  # game state -> frames with a world
    committed: dict[str, int] = field(default_factory=dict)  # game state -> frames the controller's step went out
    guarded: int = 0  # committed frames in which the guard changed some robot's command (per-robot commit)
    halted_time: float = 0.0  # s of HALT (the controller's clock stood still)
    referee_silences: int = 0  # times the referee went silent for more than the silence timeout
    referee_silent_max: float = 0.0  # the longest referee silence, s
    guard: dict[str, int] = field(default_factory=dict)  # guard corrections by rule
    guard_after_grace: dict[str, int] = field(default_factory=dict)  # the same, after a state's grace time
    guard_by_state: dict[str, dict[str, int]] = field(default_factory=dict)  # state -> rule -> after the grace
    guard_text: str = ""
    referee_text: str = ""  # the referee receiver's counters at the end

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
                                          ("send errors", self.transport_errors),
                                          ("final-stop failures", self.final_stop_failures),
                                          ("frame-hook failures", self.hook_failures)) if n]
        text += "; " + (", ".join(fails) if fails else "no failures")
        if self.transport_errors and self.transport_error:
            text += f" (last send error: {self.transport_error})"
        if self.late_frames or self.late_stops:
            text += (f"; late frames {self.late_frames}, stopped for lateness {self.late_stops}, longest gap"
                     f" {self.longest_gap * 1e3:.0f} ms")
        if self.kicks_resent:
            text += f"; kicks re-sent {self.kicks_resent}"
        if self.source_text:
            text += f"; {self.source_text}"
        return text + self.game_summary()

    def game_summary(self) -> str:
        """The game states, commits and guard corrections ("" when the whole run was open play, no referee)."""
        if set(self.game_frames) <= {"running"} and not self.referee_text and not self.guard:
            return ""
        states = ", ".join(f"{k} {self.committed.get(k, 0)}/{n}" for k, n in sorted(self.game_frames.items()))
        text = f"; game states (frames committed/with a world): {states or 'none'}"
        if self.guarded:
            text += f", {self.guarded} committed with guard changes"
        if self.halted_time:
            text += f"; halted {self.halted_time:.2f} s (tactic clocks paused)"
        if self.referee_text:
            text += f"; {self.referee_text}"
        if self.referee_silences:
            text += (f"; REFEREE SILENT {self.referee_silences} time(s), longest {self.referee_silent_max:.2f} s "
                     "(treated as STOP after 1 s, HALT after 10 s)")
        if self.guard_text:
            text += f"; {self.guard_text}"
        return text

    def to_dict(self) -> dict[str, Any]:
        """The report as plain JSON values (for ``--format json``)."""
        out = _jsonable(self)
        assert isinstance(out, dict)
        out["plan_time_mean"] = self.plan_time_mean
        return out


def _jsonable(v: Any) -> Any:
    """Dataclasses, sets, tuples and dicts as JSON values (non-finite floats as None)."""
    if hasattr(v, "__dataclass_fields__"):
        return {k: _jsonable(getattr(v, k)) for k in v.__dataclass_fields__}
    if isinstance(v, dict):
        return {str(k): _jsonable(x) for k, x in v.items()}
    if isinstance(v, (set, frozenset)):
        return sorted(_jsonable(x) for x in v)
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if v is None or isinstance(v, (bool, int, float, str)):
        return v
    return str(v)


class StatusLine:
    """A one-line status on a stream (rewritten in place on a terminal, one line per update otherwise).

    The loop only hands the text over: a writer thread writes it, so a stream that blocks (a pipe nobody
    reads) cannot hold the loop, and one that fails (a closed pipe) ends the status line, not the run."""

    def __init__(self, stream: IO[str] | None = None, every: float = 0.5) -> None:
        self.stream = stream if stream is not None else sys.stderr
        self.every = every
        self._tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self._last_t: float | None = None
        self._last_frames = 0
        self.last_text = ""
        self.broken = False  # the stream failed: no more status
        self.dropped = 0  # updates the writer had not caught up with
        self._q: queue.Queue[str | None] = queue.Queue(maxsize=16)
        self._thread: threading.Thread | None = None

    def maybe_write(self, now: float, frames: int, text_fn: Callable[[float], str]) -> None:
        if self.broken:
            return
        if self._last_t is None:
            self._last_t, self._last_frames = now, frames
            return
        span = now - self._last_t
        if span < self.every:
            return
        fps = (frames - self._last_frames) / span if span > 0 else 0.0
        self._last_t, self._last_frames = now, frames
        self.last_text = text_fn(fps)
        self._put(("\r\x1b[2K" + self.last_text) if self._tty else self.last_text + "\n")

    def _put(self, text: str | None) -> None:
        if self._thread is None:
            self._thread = threading.Thread(target=self._run, name="status-line", daemon=True)
            self._thread.start()
        try:
            self._q.put_nowait(text)
        except queue.Full:
            self.dropped += 1

    def _run(self) -> None:
        while True:
            text = self._q.get()
            if text is None:
                return
            if self.broken:
                continue
            try:
                self.stream.write(text)
                self.stream.flush()
            except (OSError, ValueError):
                self.broken = True

    def finish(self, timeout: float = 0.2) -> None:
        """End the line on a terminal; waits at most ``timeout`` s for the writer."""
        if self._thread is None:
            return
        if self._tty and self.last_text:
            self._put("\n")
        try:
            self._q.put(None, timeout=timeout)
        except queue.Full:
            return
        self._thread.join(timeout)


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


@dataclass(slots=True)
class _Decision:
    """What one frame decided: the actions to send, or the watchdog reason to stop instead."""

    reason: str | None = None
    actions: Mapping[RobotId, RobotAction] | None = None
    plan_time: float | None = None
    done: bool = False  # the run ends in this frame (report.reason set)
    halted: bool = False  # HALT: stops sent, the controller not called (its clock stands still)


@dataclass(slots=True)
class _Inputs:
    """What one frame read: the loop time, the world, feedback kicks and the capture clock."""

    now: float
    world: WorldState | None
    last: float | None
    kicked: set[int]
    cap0: float | None
    present: set[int]


class _Loop:
    """The state of one :func:`run_loop` run and its named steps (read inputs, decide, send, pace, stop)."""

    def __init__(self, source: WorldSource, controller: Controller, transport: Transport, *, team: Team,
                 referee: Any, guard: RefereeGuard | None, limits: CommandLimits | None, rate: float,
                 budget: float | None, vision_timeout: float, max_frames: int | None, duration: float | None,
                 clock: Callable[[], float], sleep: Callable[[float], None], robot_ids: Iterable[int],
                 threaded: bool, max_consecutive_errors: int | None, install_signal_handlers: bool,
                 stop_event: threading.Event | None, status: bool | None, status_stream: IO[str] | None,
                 status_every: float, final_stop_repeats: int, on_frame: Callable[[FrameRecord], None] | None,
                 until: Callable[[WorldState], bool] | None, first_world_timeout: float | None,
                 kick_latch: KickLatch | None, timer: Callable[[], float] | None, stop_at_goal: bool,
                 pace: CapturePace | None, late_after: float | None, vision_lost_after: float | None,
                 game: GameStateTracker | None = None, referee_silence: float | None = 1.0,
                 goalkeeper: int | None = None) -> None:
        self.source, self.controller, self.transport, self.team = source, controller, transport, team
        self.report = LoopReport()
        self.ref = RefereeSteps(team, referee, guard, game, referee_silence, goalkeeper, source, self.report)
        self.guard = self.ref.guard
        self.period = 1.0 / rate
        self.budget = self.period if budget is None else budget
        self.limits = limits if limits is not None else CommandLimits()
        self.latch = kick_latch if kick_latch is not None else KickLatch()
        self.clock, self.sleep = clock, sleep
        self.timer = timer if timer is not None else clock
        self.vision_timeout = vision_timeout
        self.max_frames, self.duration, self.stop_event = max_frames, duration, stop_event
        self.max_consecutive_errors = max_consecutive_errors
        self.install_signal_handlers = install_signal_handlers
        self.final_stop_repeats = final_stop_repeats
        self.on_frame, self.until, self.stop_at_goal = on_frame, until, stop_at_goal
        self.pace = pace
        self.dog = Watchdog(period=self.period, budget=self.budget, vision_timeout=vision_timeout,
                            vision_lost_after=vision_lost_after, late_after=late_after,
                            first_world_timeout=first_world_timeout, paced=pace is not None)
        self.last_frame: float | None = None
        self.hook_errors: set[str] = set()
        self.fixed = frozenset(int(i) for i in robot_ids)
        self.report.robots.update(self.fixed)
        stream = status_stream if status_stream is not None else sys.stderr
        if status is None:
            status = bool(getattr(stream, "isatty", lambda: False)())
        self.line = StatusLine(stream, status_every) if status else None
        self.executor = _Worker() if threaded else None
        self.inflight: _Plan | None = None
        self.inflight_t0 = 0.0
        self.state = "starting"
        self.consecutive_errors = 0
        self.seen_errors: set[str] = set()
        self.actuate = getattr(source, "actuate", None)
        self.on_feedback = getattr(source, "on_feedback", None)
        self.src_status = getattr(source, "status", None)
        self.ctl_status = getattr(controller, "status", None)
        self.ctl_commit = getattr(controller, "commit", None)
        self.commit_actions = _takes_actions(self.ctl_commit)
        self.present_before: set[int] = set()
        self.moving_last: set[int] = set()  # robots whose last command was not a stop
        self.old_term: Any = None
        self.installed = False
        self.stopping = False
        self.start = 0.0
        self.deadline = 0.0

    # -- sending ------------------------------------------------------------------------------------------
    def send(self, cmds: list[RobotCommand]) -> None:
        """Send one frame of commands (a failing transport is counted, never skips the simulated world)."""
        report = self.report
        try:
            self.transport.send(cmds, self.team)
        except Exception as e:  # a transport must not raise, but a stop frame must never be skipped
            report.send_failures += 1
            report.last_error = f"transport.send failed: {e!r}"
            log.error("transport.send failed", exc_info=True)
        if self.actuate is not None:
            self.actuate(cmds, self.team)
        for c in cmds:
            if c.is_stop:
                self.moving_last.discard(c.id)
            else:
                self.moving_last.add(c.id)

    def watchdog(self, reason: str) -> list[RobotCommand]:
        """Stop every known robot for ``reason`` (counted in the report)."""
        cmds = self.dog.stop(reason, self.report)
        self.latch.clear()
        self.send(cmds)
        return cmds

    def note_error(self, e: BaseException) -> None:
        """Count a controller error (its traceback logged once per distinct error)."""
        self.consecutive_errors += 1
        self.report.controller_errors += 1
        self.report.last_error = f"controller raised {type(e).__name__}: {e}"
        key = f"{type(e).__name__}: {e}"
        if key not in self.seen_errors:  # full traceback once per distinct error
            self.seen_errors.add(key)
            from tactic_dsl.registry import plugin_error_lines

            lines = plugin_error_lines(e)
            if lines is not None:  # the user's plugin: its own lines, not the tool's traceback
                log.error("controller raised; robots stopped: %s", "\n".join(lines))
            else:
                log.error("controller raised; robots stopped", exc_info=e)

    # -- status -------------------------------------------------------------------------------------------
    def source_text(self) -> str:
        if not callable(self.src_status):
            return ""
        try:
            return str(self.src_status())
        except Exception as e:  # status is cosmetic
            return f"source status failed: {e!r}"

    def status_text(self, fps: float) -> str:
        extra = ""
        if callable(self.ctl_status):
            try:
                extra = f" | plan {self.ctl_status()}"
            except Exception as e:  # status is cosmetic
                extra = f" | plan status failed: {e!r}"
        src = self.source_text()
        src = f" | {src}" if src else ""
        ref = self.ref.status_text()
        ts = self.transport.stats
        report = self.report
        fails = report.referee_failures + report.feedback_failures + report.send_failures
        return (f"[{self.transport.name}] {fps:5.1f} Hz | planning {report.plan_time_mean * 1e3:5.2f} ms"
                f" (max {report.plan_time_max * 1e3:.2f}) | {self.state}{extra}{src} | ref {ref}"
                f" | clamps {report.clamp.total} | sent {ts.frames} err {ts.send_errors + ts.sim_errors}"
                f" | failures {fails}")

    # -- signals ------------------------------------------------------------------------------------------
    def install_term_handler(self) -> None:
        """SIGTERM unwinds the loop (so the final stops go out); while they go out, further ones are ignored."""
        if not (self.install_signal_handlers and threading.current_thread() is threading.main_thread()):
            return

        def _on_term(signum: int, frame: FrameType | None) -> None:
            if self.stopping:  # the final stops are going out: do not abort them
                self.report.signals_during_stop += 1
                return
            self.stopping = True
            raise _Terminated()

        try:
            self.old_term = signal.signal(signal.SIGTERM, _on_term)
            self.installed = True
        except (ValueError, OSError):
            self.installed = False

    def restore_term_handler(self) -> None:
        if self.installed:
            try:
                signal.signal(signal.SIGTERM, self.old_term if self.old_term is not None else signal.SIG_DFL)
            except (ValueError, OSError):
                pass

    # -- one frame ----------------------------------------------------------------------------------------
    def ended(self, now: float) -> bool:
        """Whether the run ends before this frame (frames, duration, stop event); sets the report's reason."""
        report = self.report
        if self.max_frames is not None and report.frames >= self.max_frames:
            report.reason = "max-frames"
        elif self.duration is not None and now - self.start >= self.duration:
            report.reason = "duration"
        elif self.stop_event is not None and self.stop_event.is_set():
            report.reason = "stopped"
        else:
            return False
        return True

    def read_inputs(self, now: float) -> _Inputs:
        """Referee (into the guard), radio feedback (kicks seen), then the world and the capture clock."""
        report, team = self.report, self.team
        self.ref.poll()
        kicked: set[int] = set()
        try:
            fb = self.transport.poll_feedback()
            kicked = {r.id for r in fb.robots if (r.team is None or r.team == team) and (r.flat_kick or r.chip_kick)}
            if self.on_feedback is not None:
                self.on_feedback(fb, now)
        except Exception as e:
            report.feedback_failures += 1
            report.last_error = f"feedback failed: {e!r}"
        world = self.source.poll(now)
        if world is not None:
            world = self.ref.situate(world)
        last = self.source.last_update()
        cap0 = self.pace.capture_time(now) if self.pace is not None else None
        present = {r.id for r in world.robots if r.team == team} if world is not None else set()
        return _Inputs(now, world, last, kicked, cap0, present)

    def account_plan(self, plan_time: float) -> None:
        report = self.report
        report.plan_calls += 1
        report.plan_time_total += plan_time
        report.plan_time_max = max(report.plan_time_max, plan_time)

    def plan_inline(self, world: WorldState) -> _Decision:
        """Call the controller in the loop's thread; over ``budget`` its actions are dropped."""
        d = _Decision()
        t0 = self.timer()
        try:
            d.actions = self.controller(world)
            self.consecutive_errors = 0
        except Exception as e:
            self.note_error(e)
            d.reason, self.state = CONTROLLER_ERROR, f"STOPPED: {self.report.last_error}"
        d.plan_time = self.timer() - t0
        self.account_plan(d.plan_time)
        if d.reason is None and d.plan_time > self.budget:
            d.actions = None
            d.reason, self.state = OVERRUN, f"STOPPED: planning overran ({d.plan_time * 1e3:.1f} ms)"
        return d

    def plan_threaded(self, world: WorldState) -> _Decision:
        """Call the controller in the worker thread, waiting at most ``budget``; a late result is dropped."""
        d = _Decision()
        assert self.executor is not None
        clock = self.clock
        if self.inflight is None:
            self.inflight, self.inflight_t0 = self.executor.submit(self.controller, world), clock()
            fresh = True
        else:
            fresh = False  # still busy with a frame we already gave up on
        remaining = max(0.0, self.budget - (clock() - self.inflight_t0)) if fresh else 0.0
        done, _ = concurrent.futures.wait([self.inflight], timeout=remaining)
        if not done:
            d.reason, self.state = OVERRUN, "STOPPED: planning overran (still running)"
            return d
        fut, self.inflight = self.inflight, None
        d.plan_time = clock() - self.inflight_t0
        self.account_plan(d.plan_time)
        exc = fut.exception()
        if exc is not None:
            self.note_error(exc)
            d.reason, self.state = CONTROLLER_ERROR, f"STOPPED: {self.report.last_error}"
        elif not fresh or d.plan_time > self.budget:
            d.reason, self.state = OVERRUN, f"STOPPED: planning overran ({d.plan_time * 1e3:.1f} ms)"
        else:
            d.actions = fut.result()
            self.consecutive_errors = 0
        return d

    def decide(self, inp: _Inputs, gap: float) -> _Decision:
        """The watchdog's checks (no world, silent or lost vision, a late frame), the goal, else the
        controller's actions."""
        report, now, world = self.report, inp.now, inp.world
        v = self.dog.check(now, self.start, world is not None, inp.last, gap, report)
        if v is not None:
            if v.state is not None:
                self.state = v.state
            if v.done:
                self.watchdog(v.reason)
            return _Decision(reason=v.reason, done=v.done)
        assert world is not None
        if self.until is not None and report.goal_at is None and self.until(world):
            report.goal_at = now - self.start
            if self.stop_at_goal:
                report.reason = "goal"
                return _Decision(done=True)
        g = world.game
        if self.ref.halted(world):  # every robot stops at once; the tactics wait (their clocks paused)
            self.state = "HALT" + (" (referee silent)" if g.referee_silent else "")
            return _Decision(halted=True)
        if not g.ball_seen:
            self.state = "waiting for the ball (vision has never seen it)"
            return _Decision(reason=NO_BALL)
        cw = self.ref.controller_world(world)
        return self.plan_inline(cw) if self.executor is None else self.plan_threaded(cw)

    def send_planned(self, inp: _Inputs, actions: Mapping[RobotId, RobotAction]
                     ) -> tuple[list[RobotCommand], bool, str | None, dict[RobotId, RobotAction] | None]:
        """Build, latch, guard and send the controller's commands (plus stops for idle and vanished robots).

        Returns the commands sent, whether they went out as planned, the watchdog reason if malformed
        actions stopped the robots instead, and what went out for the robots whose command the guard changed
        (None when it changed none)."""
        report, team, world = self.report, self.team, inp.world
        assert world is not None
        try:
            planned = build_commands(actions, world, team, self.limits, report.clamp)
            if self.fixed:
                planned = [c for c in planned if c.id in self.fixed]
            planned = self.latch.apply(planned, world, team, inp.now, inp.kicked)
            cmds = self.guard.apply(planned, world)
        except Exception as e:  # malformed controller output (e.g. not RobotActions)
            self.note_error(e)
            self.state = f"STOPPED: {report.last_error}"
            return self.watchdog(CONTROLLER_ERROR), False, CONTROLLER_ERROR, None
        sent_as_planned = cmds == planned
        changed = None if sent_as_planned else {
            RobotId(team, c.id): c.to_action() for c, p in zip(cmds, planned, strict=True) if c != p}
        commanded = {c.id for c in cmds}
        report.robots.update(commanded)
        # known robots in the world without an action: stop; a robot that just left: one stop
        idle = {i for i in report.robots - commanded if i in inp.present}
        gone = {i for i in report.robots - commanded - inp.present
                if i in self.present_before or i in self.moving_last}
        report.vanished_stops += len(gone)
        cmds += stop_all(idle | gone)
        cmds.sort(key=lambda c: c.id)
        self.send(cmds)
        g = self.guard.game
        self.state = "running" if g.state is GameState.running else f"running ({g.state.value})"
        return cmds, sent_as_planned, None, changed

    def frame(self, now: float) -> bool:
        """One frame: read, decide, send, tell the controller and the hooks. True: the run ends here."""
        report = self.report
        frame_no = report.frames
        report.frames += 1
        gap = 0.0 if self.last_frame is None else now - self.last_frame
        self.last_frame = now
        report.longest_gap = max(report.longest_gap, gap)
        inp = self.read_inputs(now)
        d = self.decide(inp, self.dog.late_gap(inp.cap0, gap))
        if d.done:
            return True
        reason = d.reason
        sent_as_planned = False
        changed: dict[RobotId, RobotAction] | None = None
        if d.halted:
            self.latch.clear()
            cmds = stop_all(report.robots)
            self.send(cmds)
        elif reason is not None:
            cmds = self.watchdog(reason)
        else:
            assert d.actions is not None
            cmds, sent_as_planned, reason, changed = self.send_planned(inp, d.actions)
        if self.ctl_commit is not None and inp.world is not None and inp.last is not None and not d.halted:
            self.commit(sent_as_planned, changed if reason is None else None, inp.world.game.state.value)
        self.present_before = inp.present
        report.kicks_resent = self.latch.resent
        if self.on_frame is not None:
            self.call_hook(FrameRecord(frame_no, now, inp.world, cmds, reason, d.plan_time))
        if self.line is not None:
            self.line.maybe_write(now, report.frames, self.status_text)
        if (reason == CONTROLLER_ERROR and self.max_consecutive_errors is not None
                and self.consecutive_errors >= self.max_consecutive_errors):
            report.reason = "controller-error"
            return True
        self.wait_next(now, inp.cap0, inp.last)
        return False

    def call_hook(self, rec: FrameRecord) -> None:
        """``on_frame`` (recording, animation capture) is optional: its errors are counted and logged once."""
        assert self.on_frame is not None
        try:
            self.on_frame(rec)
        except Exception as e:
            self.report.hook_failures += 1
            key = f"{type(e).__name__}: {e}"
            if key not in self.hook_errors:
                self.hook_errors.add(key)
                log.error("on_frame raised (the run goes on): %s", key)

    def commit(self, sent: bool, changed: dict[RobotId, RobotAction] | None, state: str) -> None:
        """Tell the controller what went out: as planned, or changed by the guard for some robots (per-robot
        commit: the tactics advance with the step that went out), or nothing of it (a watchdog stop)."""
        report = self.report
        try:
            if changed is not None and self.commit_actions:
                assert self.ctl_commit is not None
                self.ctl_commit(False, actions=changed)
            else:
                assert self.ctl_commit is not None
                self.ctl_commit(sent)
        except Exception as e:
            self.note_error(e)
            return
        if sent or (changed is not None and self.commit_actions):
            report.committed[state] = report.committed.get(state, 0) + 1
            if not sent:
                report.guarded += 1

    def wait_next(self, now: float, cap0: float | None, last: float | None = None) -> None:
        """Pace the next frame: on the sender's capture clock (``pace``) or on the wall clock at ``rate``; either
        way the loop wakes when vision turns silent (``last`` + ``vision_timeout``), so the stop goes out then
        and not up to a period (or, following captures, a whole timeout) later."""
        silent_at = last + self.vision_timeout + 0.001 if last is not None else math.inf
        if self.pace is not None and cap0 is not None:  # one frame per step of the sender's clock
            limit = now + max(self.period, self.vision_timeout)
            limit = min(limit, silent_at) if silent_at > now else min(limit, now + self.period)
            _follow_capture(self.pace, cap0, limit, 0.75 * self.period, self.clock)
            self.deadline = self.clock()
            return
        self.deadline += self.period
        if now < silent_at < self.deadline:
            self.deadline = silent_at
        delay = self.deadline - self.clock()
        if delay > 0:
            self.sleep(delay)
        elif delay < -self.period:
            self.report.late_frames += 1
            self.deadline = self.clock()

    # -- the run ------------------------------------------------------------------------------------------
    def final_stops(self) -> None:
        """Whatever ended the run, robots must not keep driving: ``final_stop_repeats`` stop frames."""
        report = self.report
        self.stopping = True
        for _ in range(max(1, self.final_stop_repeats)):
            try:
                self.transport.send(stop_all(report.robots), self.team)
                report.final_stops_sent += 1
            except Exception as e:
                report.final_stop_failures += 1
                report.last_error = f"final stop failed: {e!r}"
        if self.actuate is not None:
            try:
                self.actuate(stop_all(report.robots), self.team)
            except Exception:
                report.final_stop_failures += 1

    def run(self) -> LoopReport:
        report = self.report
        self.install_term_handler()
        self.start = self.deadline = self.clock()
        try:
            while True:
                now = self.clock()
                if self.ended(now) or self.frame(now):
                    break
        except KeyboardInterrupt:
            report.reason = "interrupted"
        except _Terminated:
            report.reason = "terminated"
        finally:
            self.final_stops()
            if self.executor is not None:
                self.executor.shutdown()
            self.restore_term_handler()
            if self.line is not None:
                self.line.finish()
            report.source_text = self.source_text()
            ts = getattr(self.transport, "stats", None)
            if ts is not None:
                report.transport_errors = int(ts.send_errors + ts.sim_errors)
                report.transport_error = ts.last_error
            self.ref.finish()
        if not report.reason:
            report.reason = "error"
        return report


def run_loop(source: WorldSource, controller: Controller, transport: Transport, *, team: Team = "blue",
             referee: Any = None, guard: RefereeGuard | None = None, limits: CommandLimits | None = None,
             rate: float = 60.0, budget: float | None = None, vision_timeout: float = 0.07,
             max_frames: int | None = None, duration: float | None = None,
             clock: Callable[[], float] = time.monotonic, sleep: Callable[[float], None] = time.sleep,
             robot_ids: Iterable[int] = (), threaded: bool = False,
             max_consecutive_errors: int | None = None, install_signal_handlers: bool = True,
             stop_event: threading.Event | None = None, status: bool | None = None,
             status_stream: IO[str] | None = None, status_every: float = 0.5, final_stop_repeats: int = 3,
             on_frame: Callable[[FrameRecord], None] | None = None,
             until: Callable[[WorldState], bool] | None = None, first_world_timeout: float | None = None,
             kick_latch: KickLatch | None = None, timer: Callable[[], float] | None = None,
             stop_at_goal: bool = True, pace: CapturePace | None = None, late_after: float | None = None,
             vision_lost_after: float | None = None, game: GameStateTracker | None = None,
             referee_silence: float | None = 1.0, goalkeeper: int | None = None) -> LoopReport:
    """Run the control loop until ``max_frames``/``duration``/``stop_event``/``until``/interrupt; return a report.

    Each frame (``rate`` Hz): read the referee (``referee.poll()`` -> RefereeState or None) and the world
    (``source.poll(now)``); the ``game`` tracker (default a :class:`~runtime.game.state.GameStateTracker` for
    ``team``, referee silence after ``referee_silence`` s when there is a referee (None: never silent);
    ``goalkeeper``: our keeper's number whatever the referee says) sets ``world.game``; call
    ``controller(world)`` -> ``{RobotId: RobotAction}``; build robot
    commands for our ``team`` (field->robot frame, clamped to ``limits``), keep kicks armed
    (``kick_latch``, default a :class:`KickLatch`), let ``guard`` (default: a :class:`RefereeGuard` for
    ``team``) enforce HALT/STOP, send them with ``transport.send`` and hand them to ``source.actuate`` if
    the source has it (simulated world). A controller with ``commit(sent: bool)`` learns each frame
    whether its actions went out unchanged; one with ``commit(sent, actions=None)`` is told per robot what
    the guard changed (``actions``: what went out instead, the others as planned): its tactics advance with
    the step that went out, so they keep running under STOP. Under HALT every robot gets a stop in the frame
    the HALT is read, the controller is not called, and its clock (``world.t``, ``world.game.since``) leaves
    the halted time out, so no `after T` fires because of it. Before vision has seen the ball, robots are
    stopped (watchdog ``no-ball``). Feedback from ``transport.poll_feedback()`` goes to
    ``source.on_feedback`` if the source has it.

    Our robots: the ids in ``robot_ids`` (or, without them, every robot the controller ever gave an
    action). Normal frames command those present in the world (a known robot without an action gets a
    stop; one that left the world gets a single stop). Watchdog frames stop every known robot: the
    controller raised; it took longer than ``budget`` (default one period); the source's
    ``last_update()`` is older than ``vision_timeout`` (default 70 ms, so robots stop within 100 ms of
    silence and no moving command comes from an older world); on exit for any reason, including
    KeyboardInterrupt and SIGTERM (``final_stop_repeats`` stop frames; further SIGTERMs are ignored while
    they go out).

    Endings (``LoopReport.reason``): ``goal`` (``until(world)`` held; with ``stop_at_goal=False`` the time
    is only noted in ``goal_at`` and the run goes on), ``max-frames``, ``duration``,
    ``stopped``, ``no-vision`` (no world within ``first_world_timeout`` s), ``controller-error``
    (``max_consecutive_errors`` in a row), ``interrupted`` (SIGINT), ``terminated`` (SIGTERM).

    ``threaded=True`` runs the controller in a worker thread so that even a controller that hangs
    cannot hold the loop: the loop keeps sending stops at ``rate`` until it returns (its late result
    is discarded). A controller that plans beside the loop itself (runtime.planner.live.LivePlanner)
    needs no thread here. The caller owns ``transport``/``source`` (not closed here).

    ``timer``: what measures the controller's time (default ``clock``; a virtual clock needs a real timer).

    ``pace``: the sender's clock (a :class:`CapturePace`, e.g. the :class:`~runtime.radio.vision.VisionSource`):
    once vision has come, each frame waits until the newest capture time advanced by most of a period
    instead of for the wall clock, at most ``max(period, vision_timeout)`` (then the watchdog's frame). A
    simulator slower than real time (grSim on a loaded machine: 25-50 steps per second) then gets one
    frame per step, and the planner's 1/60 s per frame is the simulator's; with real-time vision the
    frames come at ``rate`` as before.

    ``late_after``: a frame that starts more than this many seconds after the previous one (default four
    periods, or never with an infinite ``budget``: the loop itself was held up) stops the robots
    (``loop-late``) instead of sending what it planned. ``vision_lost_after``: once vision has come, silence
    this long ends the run (``vision-lost``: the simulator or SSL-Vision died); None: silence only stops
    the robots.

    ``status``: print a status line (frame rate, planning time, state, vision counters) to
    ``status_stream`` (default stderr) every ``status_every`` s; None = only if that stream is a terminal.
    """
    return _Loop(source, controller, transport, team=team, referee=referee, guard=guard, limits=limits, rate=rate,
                 budget=budget, vision_timeout=vision_timeout, max_frames=max_frames, duration=duration, clock=clock,
                 sleep=sleep, robot_ids=robot_ids, threaded=threaded, max_consecutive_errors=max_consecutive_errors,
                 install_signal_handlers=install_signal_handlers, stop_event=stop_event, status=status,
                 status_stream=status_stream, status_every=status_every, final_stop_repeats=final_stop_repeats,
                 on_frame=on_frame, until=until, first_world_timeout=first_world_timeout, kick_latch=kick_latch,
                 timer=timer, stop_at_goal=stop_at_goal, pace=pace, late_after=late_after,
                 vision_lost_after=vision_lost_after, game=game, referee_silence=referee_silence,
                 goalkeeper=goalkeeper).run()


def _takes_actions(commit: Any) -> bool:
    """Whether a controller's ``commit`` takes ``actions=`` (per-robot commit) besides ``sent``."""
    if commit is None:
        return False
    import inspect

    try:
        return "actions" in inspect.signature(commit).parameters
    except (TypeError, ValueError):
        return False
