"""The scripted test motions of `tactic calibrate` and how their fits become a spec (issue 16).

Order: robot steps forward and sideways (delay, acceleration, top speed, braking), a turn (angular
acceleration and top speed), ball shots placed with a velocity (sliding and rolling decelerations, switch ratio),
kicks at several commanded speeds (kick gain), a held ball (dribbler distance, has_ball reach) and turns with the
ball at rising rates (the rate at which it is lost -> ``dribbler_max_accel``).

Safety: the robot under test must stay inside the safe box (field coordinates, m); runs brake early enough to stop
inside it, and a robot seen outside it, a simulator error or vision silent for ``vision_timeout`` stops the robot
(stop commands, like `tactic run`'s watchdog) and ends the calibration with :class:`RigFault`.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from runtime.radio.commands import RobotCommand
from runtime.world.spec import BallSpec, LoopSpec, RobotSpec, WorldSpec

from .fits import BallFit, Fit, StepFit, ball_positions, fit_ball, fit_gain, fit_kick_speed, fit_step, step_positions
from .rig import Detection, Rig, RigFault

__all__ = ["SafeBox", "Calibration", "CalibrationResult", "Trace"]


class _Stalled(Exception):
    """A motion whose timing a stall spoiled (retried)."""


@dataclass(frozen=True)
class SafeBox:
    """Axis-aligned box the robot under test must stay in (its centre, m)."""

    x0: float
    y0: float
    x1: float
    y1: float

    def __post_init__(self) -> None:
        if not (self.x1 - self.x0 >= 2.0 and self.y1 - self.y0 >= 1.0):
            raise ValueError(f"safe box {self} is too small: it needs at least 2 m along x and 1 m along y")

    def contains(self, x: float, y: float, margin: float = 0.0) -> bool:
        return self.x0 - margin <= x <= self.x1 + margin and self.y0 - margin <= y <= self.y1 + margin

    @property
    def cx(self) -> float:
        return 0.5 * (self.x0 + self.x1)

    @property
    def cy(self) -> float:
        return 0.5 * (self.y0 + self.y1)

    @staticmethod
    def parse(text: str) -> SafeBox:
        """``X0,Y0,X1,Y1`` in metres."""
        try:
            x0, y0, x1, y1 = (float(v) for v in text.split(","))
        except ValueError:
            raise ValueError(f"safe box must be X0,Y0,X1,Y1 in metres, got {text!r}") from None
        return SafeBox(min(x0, x1), min(y0, y1), max(x0, x1), max(y0, y1))


@dataclass
class Trace:
    """Commands sent (local send time, command) and detections received during one motion."""

    sent: list[tuple[float, RobotCommand]] = field(default_factory=list)
    seen: list[Detection] = field(default_factory=list)

    def clock(self) -> tuple[float, float]:
        """(rate, offset): local time = rate * t_capture + offset, the lower envelope of the receive times.

        A simulator's capture clock need not run at the local clock's rate: grSim steps 1/60 s of simulation
        time per 17 ms timer tick, so its t_capture runs about 2 % slow (20 ms per second). Mapping with an
        offset alone (``Detection.t``) then dates late frames early and biases the command delay by up to a
        window's drift; the rate and offset fitted over the motion's own frames do not. Kinematics come out
        in local (real) seconds, the time the planner runs in.
        """
        tc = np.array([d.t_capture for d in self.seen], float)
        tr = np.array([d.t_recv for d in self.seen], float)
        if len(tc) < 10 or float(np.ptp(tc)) < 0.5:
            return 1.0, float(np.min(tr - tc)) if len(tc) else 0.0
        rate = 1.0
        keep = np.ones(len(tc), bool)
        for _ in range(3):  # slope through the frames received soon after capture (the envelope), not the polls
            rate = float(np.clip(np.polyfit(tc[keep], tr[keep], 1)[0], 0.8, 1.25))
            lag = tr - rate * tc
            near = lag - np.min(lag) < 0.004
            if near.sum() < 5 or float(np.ptp(tc[near])) < 0.3:
                break
            keep = near
        return rate, float(np.min(tr - rate * tc))

    def times(self, dets: list[Detection]) -> np.ndarray:
        """Local capture times of ``dets`` (from this trace's :meth:`clock`)."""
        rate, off = self.clock()
        return np.array([rate * d.t_capture + off for d in dets], float)

    def robot(self) -> tuple[np.ndarray, np.ndarray]:
        """Times and (x, y, heading) rows of the detections that saw the robot."""
        dets = [d for d in self.seen if d.robot is not None]
        return self.times(dets), np.array([d.robot for d in dets], float).reshape(-1, 3)

    def first_motion_seen(self, t_go: float, threshold: float = 0.002, axis: int = 0) -> float | None:
        """Receive time of the first frame showing ``threshold`` of motion toward +``axis`` (from where the robot
        was in the 0.2 s before ``t_go``), minus ``t_go``: the figure a stopwatch on vision gives. It includes
        the ramp up to ``threshold`` and the vision poll; the model's ``command_delay`` is the dead time before
        the response starts."""
        before = [d.robot[axis] for d in self.seen if d.robot is not None and t_go - 0.2 <= d.t_recv <= t_go]
        if not before:
            return None
        s0 = float(np.median(before))
        for d in self.seen:
            if d.robot is not None and d.t_recv > t_go and d.robot[axis] - s0 > threshold:
                return d.t_recv - t_go
        return None

    def stalls(self, limit: float = 0.1) -> float:
        """The longest gap between consecutive detections or between commands sent, s (a stall of the simulator
        or of this process spoils a run's timing)."""
        gaps = [0.0]
        for seq in ([d.t_capture for d in self.seen], [d.t_recv for d in self.seen], [t for t, _ in self.sent]):
            if len(seq) > 1:
                gaps.append(float(np.max(np.diff(np.sort(np.array(seq))))))
        return max(gaps)

    def ball(self) -> tuple[np.ndarray, np.ndarray]:
        """Times and (x, y) of the ball, on the capture clock (shifted to the local one): a free ball's physics
        runs in the simulator's own time, and no command time is compared with it."""
        dets = [d for d in self.seen if d.ball is not None]
        off = min((d.t_recv - d.t_capture for d in self.seen), default=0.0)
        return (np.array([d.t_capture + off for d in dets], float),
                np.array([d.ball for d in dets], float).reshape(-1, 2))


@dataclass
class CalibrationResult:
    spec: WorldSpec
    fits: list[Fit]
    skipped: list[str]

    def notes(self) -> dict[str, str]:
        return {f.key: f"{f.name}: residual {f.residual:.3g} {f.residual_unit}, {f.samples} samples"
                for f in self.fits if f.key}


class Calibration:
    """Runs the motions on ``rig`` and fits them. ``base``: the spec the values not measured come from."""

    def __init__(self, rig: Rig, box: SafeBox, base: WorldSpec | None = None, *, v_brake: float = 2.0,
                 v_top: float = 4.0, w_test: float = 8.0, w_top: float = 30.0,
                 shots: tuple[float, ...] = (2.0, 3.0, 4.0, 5.0, 6.0, 6.5), kicks: tuple[float, ...] = (3.0, 5.0, 6.5),
                 vision_timeout: float = 0.5, log: Callable[[str], None] = lambda s: None,
                 only: set[str] | None = None, max_gap: float = 0.1, max_rate: float = 1.06) -> None:
        self.rig, self.box = rig, box
        self.base = base or WorldSpec()
        self.v_brake, self.v_top, self.w_test, self.w_top = v_brake, v_top, w_test, w_top
        self.shots, self.kicks = shots, kicks
        self.vision_timeout = vision_timeout
        self.log = log
        self.only = only
        self.max_gap = max_gap
        self.max_rate = max_rate  # local seconds per capture second a motion may show (grSim: 1.02 when healthy)
        self.fits: list[Fit] = []
        self.skipped: list[str] = []
        self._pose: tuple[float, float, float] | None = None
        self._ball_seen: tuple[float, float] | None = None
        self._last_seen = self._last_frame = rig.now()
        self._unseen = 0  # frames in a row without the robot
        self._ball_fit: BallFit | None = None

    # ---- frames with the watchdog --------------------------------------------------------------------------
    def _frame(self, cmd: RobotCommand, trace: Trace | None, check_box: bool = True) -> list[Detection]:
        rig = self.rig
        t = rig.now()
        if t - self._last_frame > self.vision_timeout:
            self._last_seen = t  # we were not listening (fitting between runs): silence counts from now
        dets = rig.frame(cmd)
        self._last_frame = rig.now()
        if trace is not None:
            trace.sent.append((t, cmd))
            trace.seen.extend(dets)
        self._unseen += 1
        for d in dets:
            if d.robot is not None:
                self._pose = d.robot
                self._last_seen = rig.now()
                self._unseen = 0
            if d.ball is not None:
                self._ball_seen = d.ball
        faults = rig.faults()
        if faults:
            self._abort(f"the simulator reported: {'; '.join(faults)}")
        # silent: no robot in the frames of the last vision_timeout (a stall of this process alone is not silence)
        if rig.now() - self._last_seen > self.vision_timeout and self._unseen * rig.period > self.vision_timeout:
            self._abort(f"vision has not seen robot {rig.robot} for {rig.now() - self._last_seen:.2f} s "
                        f"({self._unseen} frames, {len(dets)} detections in the last)")
        if check_box and self._pose is not None and not self.box.contains(self._pose[0], self._pose[1], 0.05):
            self._abort(f"robot {rig.robot} left the safe box at ({self._pose[0]:.2f}, {self._pose[1]:.2f}) m")
        return dets

    def _abort(self, why: str) -> None:
        for _ in range(5):
            try:
                self.rig.frame(RobotCommand(self.rig.robot.id))
            except Exception:  # the stop frames are best effort; the fault below is what matters
                break
        raise RigFault(why + ": robot stopped, calibration ended")

    def _stop(self, seconds: float, trace: Trace | None = None, dribbler: bool = False) -> None:
        for _ in range(max(1, round(seconds / self.rig.period))):
            self._frame(RobotCommand(self.rig.robot.id, dribbler=dribbler), trace)

    def _place(self, robot: tuple[float, float, float] | None, ball: tuple[float, float, float, float] | None,
               settle: float = 0.4, aside: bool = False) -> None:
        """Put the robot and the ball where a motion starts. A rig that cannot teleport (a real field) drives
        the robot there and has a person put the ball down (checked by vision); ``aside``: the ball only has
        to be out of the way (on a real field it stays where it is unless it lies in the motion's path)."""
        rig = self.rig
        if robot is not None and not rig.can_teleport:
            self._drive_to(robot)
            robot = None
        if ball is not None and aside and not rig.can_teleport and not self._ball_in_the_way(robot_path=True):
            ball = None
        if robot is None and ball is None:
            self._stop(settle)
            return
        if not rig.place(robot, ball):
            raise RigFault("this rig cannot place the robot or the ball (use a grsim:// or sslsim:// radio URL, "
                           "or --place prompt on a real field)")
        if ball is not None and not rig.can_teleport:
            self._confirm_ball(ball[:2])
        self._stop(settle)

    def _ball_in_the_way(self, robot_path: bool) -> bool:
        """The ball last seen inside the box, away from its corners (the robot motions run along the middle)."""
        b = self._ball_seen
        if b is None:
            return False
        box = self.box
        return box.contains(b[0], b[1], 0.1) and abs(b[1] - box.cy) < 0.5 * (box.y1 - box.y0) - 0.3

    def _confirm_ball(self, at: tuple[float, float], tol: float = 0.05, wait: float = 10.0, asks: int = 3) -> None:
        """Wait until vision shows the ball at ``at`` for 10 frames in a row; ask again (``asks`` times)."""
        rid = self.rig.robot.id
        for k in range(asks):
            ok = 0
            for _ in range(round(wait / self.rig.period)):
                dets = self._frame(RobotCommand(rid), None)
                for d in dets:
                    if d.ball is not None:
                        ok = ok + 1 if math.hypot(d.ball[0] - at[0], d.ball[1] - at[1]) < tol else 0
                if ok >= 10:
                    return
            if k + 1 < asks:
                seen = "not seen" if self._ball_seen is None else \
                    f"seen at ({self._ball_seen[0]:.2f}, {self._ball_seen[1]:.2f})"
                self.log(f"   the ball is {seen}, not within {tol * 100:.0f} cm of ({at[0]:.2f}, {at[1]:.2f}): "
                         "asking again")
                self.rig.place(None, (at[0], at[1], 0.0, 0.0))
        raise RigFault(f"the ball was not put down at ({at[0]:.2f}, {at[1]:.2f}) m")

    def _drive_to(self, pose: tuple[float, float, float], tol: float = 0.02, atol: float = 0.03,
                  timeout: float = 20.0, v_max: float = 1.0) -> None:
        """Drive the robot to ``pose`` by vision (a rig that cannot teleport it): proportional control at up to
        ``v_max``, braking early enough for the measured (or default) deceleration."""
        rid, dec = self.rig.robot.id, min(self._get("robot.max_decel") or self.base.robot.max_decel, 3.0)
        still = 0
        for _ in range(round(timeout / self.rig.period)):
            if self._pose is None:
                self._frame(RobotCommand(rid), None, check_box=False)
                continue
            x, y, th = self._pose
            dx, dy = pose[0] - x, pose[1] - y
            dth = math.atan2(math.sin(pose[2] - th), math.cos(pose[2] - th))
            d = math.hypot(dx, dy)
            if d < tol and abs(dth) < atol:
                still += 1
                if still >= 10:
                    self._stop(0.3)
                    return
                self._frame(RobotCommand(rid), None, check_box=False)
                continue
            still = 0
            v = min(v_max, 2.0 * d, math.sqrt(dec * d))
            vx, vy = (dx / d * v, dy / d * v) if d > 1e-9 else (0.0, 0.0)
            fwd, left = math.cos(th) * vx + math.sin(th) * vy, -math.sin(th) * vx + math.cos(th) * vy
            w = max(-3.0, min(3.0, 4.0 * dth))
            self._frame(RobotCommand(rid, forward=fwd, left=left, angular=w), None, check_box=False)
        raise RigFault(f"could not drive robot {self.rig.robot} to ({pose[0]:.2f}, {pose[1]:.2f}) m in "
                       f"{timeout:g} s")

    # ---- the calibration --------------------------------------------------------------------------------
    def run(self) -> CalibrationResult:
        parts: list[tuple[str, Callable[[], None]]] = [
            ("robot", self._robot_steps), ("turn", self._turn), ("ball", self._ball), ("kick", self._kick),
            ("dribbler", self._dribbler)]
        for name, fn in parts:
            if self.only is not None and name not in self.only:
                continue
            self.log(f"-- {name}")
            try:
                self._retry(name, fn)
            except ValueError as e:  # a fit without enough data: report it, go on
                self.skipped.append(f"{name}: {e}")
                self.log(f"   skipped: {e}")
        self._stop(0.2)
        return CalibrationResult(self._spec(), self.fits, self.skipped)

    def _add(self, fit: Fit) -> Fit:
        self.fits.append(fit)
        self.log("   " + fit.line())
        return fit

    def _get(self, key: str) -> float | None:
        for f in reversed(self.fits):
            if f.key == key:
                return f.value
        return None

    def _spec(self) -> WorldSpec:
        r: dict[str, float] = {}
        b: dict[str, float] = {}
        for f in self.fits:
            if not f.key:
                continue
            sec, name = f.key.split(".", 1)
            (r if sec == "robot" else b)[name] = f.value
        robot = RobotSpec.model_validate(self.base.robot.model_dump() | r)
        ball = BallSpec.model_validate(self.base.ball.model_dump() | b)
        return WorldSpec(robot=robot, ball=ball, loop=LoopSpec.model_validate(self.base.loop.model_dump()))

    # ---- robot steps ------------------------------------------------------------------------------------
    def _retry(self, what: str, fn: Callable[[], Any], tries: int = 6) -> Any:
        """Run a motion again when its timing was spoiled by a stall (simulator or this process)."""
        for k in range(tries):
            try:
                return fn()
            except _Stalled as e:
                self.log(f"   {what}: {e}; again ({k + 1}/{tries})")
        raise ValueError(f"{what}: every try stalled (the machine is too loaded for real-time calibration)")

    def _check(self, tr: Trace) -> None:
        gap = tr.stalls()
        if gap > self.max_gap:
            raise _Stalled(f"a {gap * 1000:.0f} ms gap in the frames")
        rate, _ = tr.clock()
        if rate > self.max_rate:  # a loaded simulator falling behind real time without a gap
            raise _Stalled(f"the simulator ran at {100 / rate:.0f} % of real time")

    def _step_run(self, sideways: bool, v_cmd: float) -> StepFit:
        return self._retry(f"{'sideways' if sideways else 'forward'} {v_cmd:g} m/s",  # type: ignore[no-any-return]
                           lambda: self._step_run1(sideways, v_cmd))

    def _step_run1(self, sideways: bool, v_cmd: float) -> StepFit:
        """Start at the box's low-x end, move toward +x (forward: facing +x; sideways: facing -y, moving left),
        brake so as to stop inside the box; fit positions along x."""
        box, rid = self.box, self.rig.robot.id
        heading = -math.pi / 2 if sideways else 0.0
        self._place((box.x0 + 0.3, box.cy, heading), (box.x0 + 0.1, box.y0 + 0.1, 0.0, 0.0), aside=True)
        tr = Trace()
        self._stop(0.3, tr)
        go = RobotCommand(rid, left=v_cmd) if sideways else RobotCommand(rid, forward=v_cmd)
        d_guess = self.base.robot.max_decel * 0.8
        t_go = self.rig.now()
        last: list[tuple[float, float]] = []
        for _ in range(round(6.0 / self.rig.period)):
            dets = self._frame(go, tr)
            for d in dets:
                if d.robot is not None:
                    last = (last + [(d.t, d.robot[0])])[-4:]
            if len(last) >= 2:
                v = (last[-1][1] - last[0][1]) / max(last[-1][0] - last[0][0], 1e-3)
                stop_at = last[-1][1] + v * 0.15 + v * v / (2 * d_guess) + 0.25
                if stop_at >= box.x1:
                    break
        t_stop = self.rig.now()
        self._stop(1.2, tr)
        self._check(tr)
        t, pose = tr.robot()
        fit = fit_step(t, pose[:, 0], t_go, t_stop, v_cmd)
        fit.t_go, fit.t_stop = t_go, t_stop
        fit.first_seen = tr.first_motion_seen(t_go)
        return fit

    def _robot_steps(self) -> None:
        fwd = self._step_run(False, self.v_brake)
        top = self._step_run(False, self.v_top)
        side = self._step_run(True, self.v_brake)
        delays = [fwd.delay, top.delay, side.delay]  # medians over the runs: one run spoiled by a late frame
        # (a simulator braking when a command comes late) must not move the value
        runs = [fwd, top, side]
        n = sum(f.samples for f in runs)
        rms = float(np.sqrt(np.mean([f.residual**2 for f in runs])))
        plot = _step_plot(runs, ["forward 2 m/s", f"forward {self.v_top:g} m/s", "sideways 2 m/s"])
        self._add(Fit("command to first motion", "robot.command_delay", float(np.median(delays)), "s", rms, "m", n,
                      note="runs: " + ", ".join(f"{1000 * d:.0f} ms" for d in delays), plot=plot))
        seen = [f.first_seen for f in runs if f.first_seen is not None]
        if seen:  # the stopwatch figure (issue 16's table: 73 ms in grSim, 33 ms in the built-in world)
            self._add(Fit("first motion seen (2 mm, vision receive time) after the command", "",
                          float(np.median(seen)), "s", 0.0, "", len(seen),
                          note="runs: " + ", ".join(f"{1000 * d:.0f} ms" for d in seen) + "; includes the ramp to "
                          "2 mm and the vision poll, not a dead time"))
        acc = [fwd.accel, side.accel] + ([top.accel] if top.plateau > 0.5 else [])
        self._add(Fit("acceleration", "robot.max_accel", float(np.median(acc)), "m/s^2", rms, "m", n,
                      note="runs: " + ", ".join(f"{a:.2f}" for a in acc), plot=plot))
        dec = [fwd.decel, side.decel, top.decel]
        self._add(Fit("braking", "robot.max_decel", float(np.median(dec)), "m/s^2", rms, "m", n,
                      note="runs: " + ", ".join(f"{a:.2f}" for a in dec), plot=plot))
        saturated = top.plateau < 0.97 * self.v_top
        self._add(Fit("top speed", "robot.max_speed" if saturated else "", top.plateau, "m/s", top.residual, "m",
                      top.samples, note="limited below the command" if saturated else
                      f"not limited up to the {self.v_top:g} m/s commanded: not written", plot=plot))
        self._add(Fit("top speed sideways at 2 m/s", "", side.plateau, "m/s", side.residual, "m", side.samples,
                      plot=plot))
        # the stopping distance from v_brake, measured (for the report) and as the fitted model gives it
        v2 = min(fwd.plateau, fwd.accel * (fwd.t_stop - fwd.t_go))
        self._add(Fit(f"stopping distance from {v2:.2f} m/s (model, after the delay)", "", v2 * v2 / (2 * fwd.decel),
                      "m", fwd.residual, "m", fwd.samples, plot=plot))

    def _turn(self) -> None:
        box, rid = self.box, self.rig.robot.id
        self._place((box.cx, box.cy, 0.0), (box.x0 + 0.1, box.y0 + 0.1, 0.0, 0.0), aside=True)
        fits = []
        for w in (self.w_test, self.w_top):
            tr = Trace()
            self._stop(0.3, tr)
            t_go = self.rig.now()
            for _ in range(round(1.0 / self.rig.period)):
                self._frame(RobotCommand(rid, angular=w), tr)
            t_stop = self.rig.now()
            self._stop(1.0, tr)
            self._check(tr)
            t, pose = tr.robot()
            fits.append(fit_step(t, np.unwrap(pose[:, 2]), t_go, t_stop, w, guess=(0.05, 40.0, 40.0)))
        slow, fast = fits
        plot = _step_plot(fits, [f"{self.w_test:g} rad/s", f"{self.w_top:g} rad/s"], unit="rad")
        n = slow.samples + fast.samples
        rms = float(np.sqrt((slow.residual**2 + fast.residual**2) / 2))
        self._add(Fit("angular acceleration", "robot.max_angular_accel", float(np.mean([slow.accel, fast.accel])),
                      "rad/s^2", rms, "rad", n, note=f"runs: {slow.accel:.1f}, {fast.accel:.1f}", plot=plot))
        saturated = fast.plateau < 0.97 * self.w_top
        self._add(Fit("top angular speed", "robot.max_angular_speed" if saturated else "", fast.plateau, "rad/s",
                      fast.residual, "rad", fast.samples,
                      note="" if saturated else f"not limited up to {self.w_top:g} rad/s: not written", plot=plot))

    # ---- ball ------------------------------------------------------------------------------------------
    def _ball_run(self, v0: float, start: tuple[float, float], limit: float = 8.0) -> tuple[np.ndarray, np.ndarray]:
        """Place the ball moving +x at ``v0``; distance along x until it stops or leaves the box."""
        box = self.box
        tr = Trace()
        self.rig.place(None, (start[0], start[1], v0, 0.0))
        still = 0
        prev: float | None = None
        for _ in range(round(limit / self.rig.period)):
            dets = self._frame(RobotCommand(self.rig.robot.id), tr)
            xs = [d.ball[0] for d in dets if d.ball is not None]
            if xs:
                if xs[-1] > box.x1 - 0.15:
                    break
                still = still + 1 if prev is not None and abs(xs[-1] - prev) < 1e-3 else 0
                prev = xs[-1]
                if still > round(0.3 / self.rig.period) and xs[-1] - start[0] > 0.2:
                    break
        self._check(tr)
        t, b = tr.ball()
        keep = np.ones(len(t), bool)
        # detections from before the placement took effect show the ball elsewhere: from the first one near
        # the start on
        near = np.nonzero(np.hypot(b[:, 0] - start[0], b[:, 1] - start[1]) < 0.1 + 0.05 * v0)[0]
        if len(near) == 0:
            raise _Stalled(f"the ball placed at {start} moving at {v0} m/s was not seen near its start")
        keep[: near[0]] = False
        keep &= np.cumsum(b[:, 0] >= box.x1 - 0.15) == 0
        return t[keep], b[keep, 0]

    def _ball(self) -> None:
        box = self.box
        shots = []
        if self.rig.can_throw:
            self._place((box.cx, box.y1 - 0.15, math.pi / 2), None)
            for v0 in self.shots:
                start = (box.x0 + 0.2, box.cy - 0.3)
                t, s = self._retry(f"shot at {v0:g} m/s", functools.partial(self._ball_run, v0, start))
                shots.append((v0, start[0], t, s))
            bf = self._ball_fit = fit_ball(shots)
        else:  # a real field: the robot kicks the shots; each shot's speed is fitted too
            for v in self.shots:
                t, s = self._retry(f"kick at {v:g} m/s", functools.partial(self._kick_run, v, 8.0))
                moved = np.nonzero(s - s[0] > 0.005)[0]
                if len(moved) == 0:
                    raise ValueError(f"the ball did not move after a {v:g} m/s kick")
                first = max(0, int(moved[0]) - 2)
                shots.append((v * self.base.robot.kick_gain, float(np.median(s[:first + 1])), t[first:],
                              s[first:]))
            bf = self._ball_fit = fit_ball(shots, free_speed=True)
        plot = {"kind": "ball", "shots": [(v0, t, s, ball_positions(t, v0, t0, s0, bf.sliding_decel,
                                                                     bf.switch_ratio, bf.rolling_decel))
                                          for v0, t, s, t0, s0 in bf.shots]}
        args = ("m", bf.samples)
        self._add(Fit("ball sliding deceleration", "ball.sliding_decel", bf.sliding_decel, "m/s^2", bf.residual, *args,
                      plot=plot))
        self._add(Fit("sliding-to-rolling speed ratio", "ball.switch_ratio", bf.switch_ratio, "", bf.residual, *args,
                      plot=plot))
        self._add(Fit("ball rolling deceleration", "ball.rolling_decel", bf.rolling_decel, "m/s^2", bf.residual,
                      *args, plot=plot))
        v1 = bf.switch_ratio * 2.0
        dist = (4.0 - v1 * v1) / (2 * bf.sliding_decel) + v1 * v1 / (2 * bf.rolling_decel)
        self._add(Fit("distance of a free ball from 2 m/s (model)", "", dist, "m", bf.residual, *args))

    # ---- kicker ----------------------------------------------------------------------------------------
    def _kick_run(self, v: float, limit: float = 2.0) -> tuple[np.ndarray, np.ndarray]:
        """The robot at the box's low-x end facing +x, the ball at its kicker; kick at ``v``: times and ball x
        until it stops or nears the box's end (``limit`` s after the kick at most)."""
        box, rid = self.box, self.rig.robot.id
        x0, y0 = box.x0 + 0.3, box.cy
        self._place((x0, y0, 0.0), (x0 + self._touch() + 0.011, y0, 0.0, 0.0))
        tr = Trace()
        self._stop(0.1, tr)
        fired = False
        for k in range(round(1.5 / self.rig.period)):
            creep = 0.0 if k < round(0.3 / self.rig.period) else 0.1
            dets = self._frame(RobotCommand(rid, forward=creep, kick_speed=v), tr)
            if any(d.ball is not None and d.ball[0] > x0 + self._touch() + 0.05 for d in dets):
                fired = True
                break
        if not fired:
            raise ValueError(f"the kicker did not fire at {v} m/s within 1.5 s")
        still, prev = 0, None
        for _ in range(round(limit / self.rig.period)):
            dets = self._frame(RobotCommand(rid), tr)
            xs = [d.ball[0] for d in dets if d.ball is not None]
            if any(x > box.x1 - 0.15 for x in xs):
                break
            if xs:
                still = still + 1 if prev is not None and abs(xs[-1] - prev) < 1e-3 else 0
                prev = xs[-1]
                if still > round(0.3 / self.rig.period):
                    break
        self._check(tr)
        t, b = tr.ball()
        keep = np.cumsum(b[:, 0] >= box.x1 - 0.15) == 0
        return t[keep], b[keep, 0]

    def _touch(self) -> float:
        r = self.base.robot
        return r.center_to_dribbler + self.base.ball.radius

    def _kick(self) -> None:
        bf = self._ball_fit
        if bf is None:
            bf = BallFit(self.base.ball.sliding_decel, self.base.ball.switch_ratio, self.base.ball.rolling_decel,
                         0.0, 0, [])
        measured, commanded, rows = [], [], []
        after: dict[float, tuple[float, float, int]] = {}
        for v in self.kicks:
            t, s = self._kick_run(v)
            v0, t0, s0, rms = fit_kick_speed(t, s, bf)
            late = (t >= t0 + 0.25) & (t <= t0 + 0.35)
            if late.sum() >= 3:  # the ball's speed 0.3 s after the kick, straight from vision (issue 16's figure)
                after[v] = (float(np.polyfit(t[late], s[late], 1)[0]), v0, int(late.sum()))
            measured.append(v0)
            commanded.append(v)
            rows.append((v, t, s, ball_positions(t, v0, t0, s0, bf.sliding_decel, bf.switch_ratio,
                                                 bf.rolling_decel)))
        g, rms = fit_gain(commanded, measured)
        self._add(Fit("kick speed gain", "robot.kick_gain", g, "", rms, "m/s", len(commanded),
                      note="measured " + ", ".join(f"{m:.2f} for {c:g}" for c, m in zip(commanded, measured,
                                                                                      strict=True)),
                      plot={"kind": "ball", "shots": rows, "gain": (commanded, measured, g)}))
        if after:
            v = max(after)
            seen, v0, n = after[v]
            model = _ball_speed(g * v, 0.3, bf)
            self._add(Fit(f"ball speed 0.3 s after a {v:g} m/s kick", "", seen, "m/s", abs(seen - model), "m/s", n,
                          note=f"the fitted ball model and gain give {model:.2f} m/s"))

    # ---- dribbler --------------------------------------------------------------------------------------
    def _capture(self) -> tuple[float, float]:
        """Place the ball in front, drive onto it with the dribbler on, hold still: (x, y) of the robot."""
        box, rid = self.box, self.rig.robot.id
        x0, y0 = box.cx - 0.5, box.cy
        self._place((x0, y0, 0.0), (x0 + self._touch() + 0.02, y0, 0.0, 0.0), settle=0.2)
        for _ in range(round(0.3 / self.rig.period)):
            self._frame(RobotCommand(rid, forward=0.2, dribbler=True), None)
        self._stop(0.4, dribbler=True)
        return x0, y0

    @staticmethod
    def _ball_in_robot_frame(tr: Trace) -> np.ndarray:
        """Rows (t, forward, left) of the ball seen from the robot, for detections that saw both."""
        rows = []
        for d in tr.seen:
            if d.robot is not None and d.ball is not None:
                x, y, th = d.robot
                dx, dy = d.ball[0] - x, d.ball[1] - y
                rows.append((d.t, math.cos(th) * dx + math.sin(th) * dy, -math.sin(th) * dx + math.cos(th) * dy))
        return np.array(rows, float).reshape(-1, 3)

    def _dribbler(self) -> None:
        self._capture()
        tr = Trace()
        self._stop(1.0, tr, dribbler=True)
        rel = self._ball_in_robot_frame(tr)
        if len(rel) < 10 or np.median(np.hypot(rel[:, 1], rel[:, 2])) > 0.2:
            raise ValueError("the dribbler did not capture the ball")
        dist = np.hypot(rel[:, 1], rel[:, 2])
        hold = float(np.median(dist))
        r = self.base.robot
        touch = self._touch()
        reach = float(np.max(dist))
        depth = max(reach - touch + 0.003, hold - touch + 0.005, 0.005)
        self._add(Fit("held ball, distance from robot centre", "robot.dribbler_hold_distance", hold, "m",
                      float(np.std(dist)), "m", len(dist),
                      plot={"kind": "hold", "t": rel[:, 0], "d": dist, "hold": hold}))
        self._add(Fit("has_ball reach beyond the touching ball", "robot.possession_depth", depth, "m",
                      float(np.std(dist)), "m", len(dist), note=f"farthest held ball {reach:.4f} m"))
        # turn with the ball: the highest rate at which it stays held
        alpha = self._get("robot.max_angular_accel") or r.max_angular_accel
        # the first turn is commanded at the top test rate: a simulator or firmware caps it (grSim at 20 rad/s,
        # reached after ~1 s), and vision tells the rate reached
        w_max = self.w_top
        trials: list[tuple[float, bool]] = []  # (turn rate seen by vision, ball kept)
        seen_rate: dict[float, float] = {}

        def kept(w: float) -> bool:
            self._capture()
            tr = Trace()
            ramp = min(w, self._get("robot.max_angular_speed") or w) / alpha
            for _ in range(round((ramp + 1.0) / self.rig.period)):
                self._frame(RobotCommand(self.rig.robot.id, angular=w, dribbler=True), tr)
            self._stop(0.3, tr, dribbler=True)
            rel = self._ball_in_robot_frame(tr)
            ok = bool(len(rel) and np.max(np.hypot(rel[:, 1], rel[:, 2])) < hold + 0.05)
            seen_rate[w] = _turn_rate(tr, w)
            trials.append((seen_rate[w], ok))
            self.log(f"   turning with the ball at {w:.2f} rad/s commanded, {seen_rate[w]:.2f} rad/s seen: "
                     f"{'kept' if ok else 'lost'}")
            return ok

        if kept(w_max):
            w_th = seen_rate[w_max]  # the rate the robot reached (a simulator caps it: grSim at 20 rad/s)
            note = f"kept up to {w_th:.2f} rad/s (the fastest reached, {w_max:.1f} commanded): a lower bound"
        else:
            lo, hi = 1.0, w_max
            if not kept(lo):
                raise ValueError(f"the ball is lost even turning at {lo} rad/s")
            for _ in range(6):
                mid = 0.5 * (lo + hi)
                if kept(mid):
                    lo = mid
                else:
                    hi = mid
            w_th = 0.5 * (seen_rate[lo] + seen_rate[hi])
            note = f"lost above {w_th:.2f} rad/s (kept {seen_rate[lo]:.2f}, lost {seen_rate[hi]:.2f}, as seen)"
        amax = math.hypot(alpha * hold, w_th * w_th * hold)
        self._add(Fit("dribbler: strongest acceleration on the held ball", "robot.dribbler_max_accel", amax, "m/s^2",
                      0.0, "", len(trials), note=note, plot={"kind": "turn", "trials": trials, "w": w_th}))


def _ball_speed(v0: float, t: float, bf: BallFit) -> float:
    """Speed of a ball kicked at ``v0``, ``t`` seconds later, in the two-phase model ``bf``."""
    v1 = bf.switch_ratio * v0
    t1 = (v0 - v1) / bf.sliding_decel
    if t <= t1:
        return v0 - bf.sliding_decel * t
    return max(0.0, v1 - bf.rolling_decel * (t - t1))


def _turn_rate(tr: Trace, w_cmd: float) -> float:
    """The robot's turn rate as vision saw it: the median over the frames of the fastest half second (a
    simulator or firmware may cap the commanded rate)."""
    t, pose = tr.robot()
    t, first = np.unique(t, return_index=True)  # one row per frame (a robot near an axis is in several cameras)
    pose = pose[first]
    if len(t) < 6:
        return abs(w_cmd)
    th = np.unwrap(pose[:, 2])
    k = max(1, int(np.searchsorted(t, t[0] + 0.05)))  # differences over ~50 ms: vision noise is per frame
    dt = t[k:] - t[:-k]
    ok = dt > 1e-3
    if not ok.any():
        return abs(w_cmd)
    rate = np.abs(th[k:][ok] - th[:-k][ok]) / dt[ok]
    top = np.sort(rate)[-max(1, int(0.5 / max(float(np.median(np.diff(t))), 1e-3))):]
    return float(np.median(top))


def _step_plot(runs: list[StepFit], labels: list[str], unit: str = "m") -> dict[str, object]:
    rows = []
    for f, lab in zip(runs, labels, strict=True):
        model = step_positions(f.t, f.t_go, f.t_stop, f.delay, f.accel, f.plateau, f.decel, f.s0)
        rows.append((lab, f.t - f.t_go, f.s - f.s0, model - f.s0))
    return {"kind": "step", "runs": rows, "unit": unit}
