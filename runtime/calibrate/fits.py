"""Model fits of `tactic calibrate`: the built-in world's own motion models, fitted to raw vision positions by least
squares (positions, not filtered velocities: a tracking filter lags and biases decelerations and delays).

* :func:`fit_step`: a robot's 1-D response to "go at v, then stop" along one axis (or its heading for turns):
  still until the command delay has passed, then a constant acceleration up to a plateau speed, then constant
  braking to rest (the built-in world's servo: capped force toward the commanded velocity).
* :func:`fit_ball`: the two-phase ball (slide at ``sliding_decel`` until ``switch_ratio`` of the starting speed,
  then roll at ``rolling_decel``) jointly over several shots of known starting speed.
* :func:`fit_kick_speeds` / :func:`fit_gain`: the kick speed of each kick (ball model known), then the gain.

Every fit returns a :class:`Fit` (value, residual, number of samples) and keeps what a plot needs.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import least_squares

__all__ = ["Fit", "StepFit", "BallFit", "step_positions", "ball_positions", "fit_step", "fit_ball",
           "fit_kick_speed", "fit_gain"]


@dataclass
class Fit:
    """One fitted value: ``key`` is its spec-file name (``section.name``), or "" for a figure only printed."""

    name: str
    key: str
    value: float
    unit: str
    residual: float  # RMS of the fit's residuals, in ``residual_unit``
    residual_unit: str
    samples: int
    note: str = ""
    plot: dict[str, Any] = field(default_factory=dict)  # x, y measured; xm, ym model; labels

    def line(self) -> str:
        extra = f" ({self.note})" if self.note else ""
        return (f"{self.name}: {self.value:.4g} {self.unit}  residual {self.residual:.3g} {self.residual_unit}, "
                f"{self.samples} samples{extra}")


# ------------------------------------------------------------------------------------------------------------
# robot steps

@dataclass
class StepFit:
    delay: float
    accel: float
    plateau: float
    decel: float
    s0: float
    residual: float
    samples: int
    t: np.ndarray
    s: np.ndarray
    t_go: float
    t_stop: float
    first_seen: float | None = None  # receive time of the first frame showing motion, after t_go (a stopwatch)


def step_positions(t: np.ndarray, t_go: float, t_stop: float, delay: float, accel: float, plateau: float,
                   decel: float, s0: float) -> np.ndarray:
    """Position along the axis: rest until ``t_go + delay``, accelerate to ``plateau``, brake from
    ``t_stop + delay`` to rest (all analytic)."""
    t1, t2 = t_go + delay, t_stop + delay
    accel, decel, plateau = max(accel, 1e-6), max(decel, 1e-6), max(plateau, 0.0)
    t_reach = t1 + plateau / accel

    def run(tt: np.ndarray) -> np.ndarray:  # distance covered by time tt in the go phase (tt <= t2)
        dt = np.clip(tt - t1, 0.0, None)
        ta = np.minimum(dt, t_reach - t1)
        return 0.5 * accel * ta**2 + plateau * (dt - ta)

    tt = np.asarray(t, dtype=float)
    go = run(np.minimum(tt, t2))
    v2 = min(plateau, accel * max(0.0, t2 - t1))
    db = np.clip(tt - t2, 0.0, v2 / decel)
    brake = v2 * db - 0.5 * decel * db**2
    return s0 + go + brake  # type: ignore[no-any-return]


def fit_step(t: ArrayLike, s: ArrayLike, t_go: float, t_stop: float, v_cmd: float,
             guess: tuple[float, float, float] = (0.05, 3.0, 4.0)) -> StepFit:
    """Fit delay, acceleration, plateau speed and braking to positions ``s`` at times ``t`` of one go/stop run."""
    ta, sa = np.asarray(t, float), np.asarray(s, float)
    if len(ta) < 10:
        raise ValueError(f"too few vision samples for a step fit ({len(ta)})")
    v_seen = float(np.max(np.abs(np.diff(sa) / np.maximum(np.diff(ta), 1e-3))))
    x0 = np.array([guess[0], guess[1], min(abs(v_cmd), v_seen), guess[2], sa[0]])

    def res(p: np.ndarray) -> np.ndarray:
        return step_positions(ta, t_go, t_stop, *p) - sa

    lo = [0.0, 0.05, 0.0, 0.05, -np.inf]
    hi = [0.5, 200.0, 100.0, 200.0, np.inf]
    best = None
    for d0 in (0.0, 0.04, 0.08, 0.15):  # the delay makes the problem non-smooth: a few starts
        x0[0] = d0
        r = least_squares(res, x0, bounds=(lo, hi), x_scale=[0.02, 1.0, 0.5, 1.0, 0.01])
        if best is None or r.cost < best.cost:
            best = r
    assert best is not None
    p = best.x
    rms = float(np.sqrt(np.mean(best.fun**2)))
    return StepFit(float(p[0]), float(p[1]), float(p[2]), float(p[3]), float(p[4]), rms,
                   len(ta), ta, sa, t_go, t_stop)


# ------------------------------------------------------------------------------------------------------------
# ball

@dataclass
class BallFit:
    sliding_decel: float
    switch_ratio: float
    rolling_decel: float
    residual: float
    samples: int
    shots: list[tuple[float, np.ndarray, np.ndarray, float, float]]  # v0, t, s, t0, s0


def ball_positions(t: np.ndarray, v0: float, t0: float, s0: float, a_s: float, ratio: float,
                   a_r: float) -> np.ndarray:
    """Distance along the shot: sliding from ``v0`` at ``t0`` down to ``ratio * v0``, then rolling to rest."""
    a_s, a_r = max(a_s, 1e-6), max(a_r, 1e-6)
    tt = np.clip(np.asarray(t, float) - t0, 0.0, None)
    t1 = (1.0 - ratio) * v0 / a_s
    ts = np.minimum(tt, t1)
    slide = v0 * ts - 0.5 * a_s * ts**2
    v1 = ratio * v0
    tr = np.clip(tt - t1, 0.0, v1 / a_r)
    roll = v1 * tr - 0.5 * a_r * tr**2
    return s0 + slide + roll  # type: ignore[no-any-return]


def fit_ball(shots: Sequence[tuple[float, float, ArrayLike, ArrayLike]],
             guess: tuple[float, float, float] = (5.0, 0.7, 0.5), free_speed: bool = False) -> BallFit:
    """Joint fit of (sliding decel, switch ratio, rolling decel) over shots ``(v0, s0, t, s)``: the ball placed at
    ``s0`` moving at ``v0`` (both known from the placement), ``s`` its distance along the shot at times ``t``; each
    shot also gets its start time (when the placement took effect). ``free_speed``: each shot's speed is fitted
    too (kicked balls on a real field; ``v0`` is the first guess)."""
    data = [(float(v0), float(s0), np.asarray(t, float), np.asarray(s, float)) for v0, s0, t, s in shots]
    data = [d for d in data if len(d[2]) >= 5]
    if not data:
        raise ValueError("no ball shot with enough vision samples")
    per = 2 if free_speed else 1

    def res(p: np.ndarray) -> np.ndarray:
        a_s, ratio, a_r = p[:3]
        out = []
        for k, (v0, s0, t, s) in enumerate(data):
            v = p[3 + per * k + 1] if free_speed else v0
            out.append(ball_positions(t, v, p[3 + per * k], s0, a_s, ratio, a_r) - s)
        return np.concatenate(out)

    x0 = [*guess]
    lo: list[float] = [0.05, 0.05, 0.01]
    hi: list[float] = [100.0, 0.99, 20.0]
    for v0, s0, t, s in data:
        x0.append(float(t[0] - max(0.0, s[0] - s0) / v0))
        lo.append(t[0] - 0.5)
        hi.append(t[0] + 0.1)
        if free_speed:
            x0.append(v0)
            lo.append(0.2 * v0)
            hi.append(2.0 * v0 + 1.0)
    best = None
    for a0, r0 in ((guess[0], guess[1]), (12.0, 0.6), (2.0, 0.8)):
        x0[0], x0[1] = a0, r0
        r = least_squares(res, np.array(x0), bounds=(lo, hi))
        if best is None or r.cost < best.cost:
            best = r
    assert best is not None
    p = best.x
    rms = float(np.sqrt(np.mean(best.fun**2)))
    kept = [(float(p[3 + per * k + 1]) if free_speed else v0, t, s, float(p[3 + per * k]), s0)
            for k, (v0, s0, t, s) in enumerate(data)]
    return BallFit(float(p[0]), float(p[1]), float(p[2]), rms, int(sum(len(d[2]) for d in data)), kept)


def fit_kick_speed(t: ArrayLike, s: ArrayLike, ball: BallFit) -> tuple[float, float, float, float]:
    """Speed the ball left the kicker with, given the ball model: (v0, t0, s0, rms)."""
    ta, sa = np.asarray(t, float), np.asarray(s, float)
    moved = np.nonzero(sa - sa[0] > 0.005)[0]
    if len(moved) == 0 or len(ta) - moved[0] < 5:
        raise ValueError("too few vision samples after the kick")
    first = max(0, int(moved[0]) - 3)
    ta, sa = ta[first:], sa[first:]

    def res(p: np.ndarray) -> np.ndarray:
        return ball_positions(ta, p[0], p[1], p[2], ball.sliding_decel, ball.switch_ratio, ball.rolling_decel) - sa

    v_seen = float(np.max(np.diff(sa) / np.maximum(np.diff(ta), 1e-3)))
    r = least_squares(res, [max(v_seen, 0.5), ta[0] - 0.01, sa[0]],
                      bounds=([0.05, ta[0] - 0.3, -np.inf], [20.0, ta[0] + 0.05, np.inf]))
    return float(r.x[0]), float(r.x[1]), float(r.x[2]), float(np.sqrt(np.mean(r.fun**2)))


def fit_gain(commanded: ArrayLike, measured: ArrayLike) -> tuple[float, float]:
    """Least-squares gain through the origin (measured = gain * commanded) and the RMS residual."""
    c, m = np.asarray(commanded, float), np.asarray(measured, float)
    g = float(np.dot(c, m) / np.dot(c, c))
    return g, float(np.sqrt(np.mean((m - g * c) ** 2)))
