//! The skills' shared controllers and helpers (runtime/stp/skills/common.py, pose.py): the gains, the pose
//! controller `pose_core`, braking, the with-ball command, all with Python's float operations in its order.

use std::f64::consts::PI as PI_;

use super::{Pi, SkillEnv, Spec};
use crate::field::py_min;
use crate::picture::{Action, Robot};
use crate::pymath::{hypot, py_mod};

pub const BALL_RADIUS: f64 = 0.0215;
pub const DT: f64 = 1.0 / 60.0;
pub const KP_POS: f64 = 5.0;
pub const BRAKE_FRACTION: f64 = 0.5;
pub const KI_POS: f64 = 2.0;
pub const I_POS_MAX: f64 = 0.05;
pub const I_POS_ZONE: f64 = 0.15;
pub const KP_ANG: f64 = 8.0;
pub const ANG_BRAKE_FRACTION: f64 = 0.5;
pub const KI_ANG: f64 = 2.0;
pub const I_ANG_MAX: f64 = 0.2;
pub const I_ANG_ZONE: f64 = 0.3;
pub const TURN_RATE: f64 = 8.0;
pub const STOPPED_SPEED: f64 = 0.1;
pub const STOPPED_W: f64 = 0.5;
pub const BALL_ACCEL: f64 = 1.5;
pub const BALL_ANG_ACCEL: f64 = 10.0;
pub const KP_BALL_ANG: f64 = 5.0;
pub const AIM_TURN_RATE: f64 = 3.0;
pub const FINAL_APPROACH: f64 = 0.5;
pub const DRIBBLER_RANGE: f64 = 0.5;
pub const RECEIVE_REACH: f64 = 0.6;
/// `math.radians(25)`, `math.radians(10)`: CPython multiplies by `pi / 180`.
pub const DEG25: f64 = 25.0 * (PI_ / 180.0);
pub const DEG10: f64 = 10.0 * (PI_ / 180.0);
pub const PI: f64 = PI_;
pub const TAU: f64 = 2.0 * PI_;
pub const I_POS_CAP: f64 = I_POS_MAX / KI_POS;
pub const I_ANG_LIM: f64 = I_ANG_MAX / KI_ANG;

/// `math.atan2(y, x)` as CPython computes it: a NaN argument gives the positive NaN (`Py_NAN`) where the C
/// library's atan2 passes the argument's NaN (and its sign, which `copysign` then sees) through.
#[inline]
pub fn py_atan2(y: f64, x: f64) -> f64 {
    if x.is_nan() || y.is_nan() {
        return f64::NAN;
    }
    y.atan2(x)
}

/// `wrap`: an angle wrapped to [-pi, pi).
#[inline]
pub fn wrap(a: f64) -> f64 {
    py_mod(a + PI, 2.0 * PI) - PI
}

/// Python's `min(a, b, c)` of floats.
#[inline]
pub fn min3(a: f64, b: f64, c: f64) -> f64 {
    py_min(py_min(a, b), c)
}

/// `_ramp`: `value` but at most `step` away from `current`.
#[inline]
pub fn ramp(value: f64, current: f64, step: f64) -> f64 {
    if value > current + step {
        return current + step;
    }
    if value < current - step {
        return current - step;
    }
    value
}

/// `_ramp2`.
#[inline]
pub fn ramp2(vx: f64, vy: f64, cx: f64, cy: f64, step: f64) -> (f64, f64) {
    let (dx, dy) = (vx - cx, vy - cy);
    let n = hypot(dx, dy);
    if n > step {
        let s = step / n;
        return (cx + dx * s, cy + dy * s);
    }
    (vx, vy)
}

/// `_clamp_norm`.
#[inline]
pub fn clamp_norm(x: f64, y: f64, cap: f64) -> (f64, f64) {
    let n = hypot(x, y);
    if n > cap && cap > 0.0 {
        return (x * cap / n, y * cap / n);
    }
    (x, y)
}

/// `_heading_to`.
#[inline]
pub fn heading_to(x: f64, y: f64, tx: f64, ty: f64, fallback: f64) -> f64 {
    let (dx, dy) = (tx - x, ty - y);
    if dx * dx + dy * dy < 1e-8 {
        return fallback;
    }
    py_atan2(dy, dx)
}

/// `pose_core`: both PI controllers of Algorithm 2 for robot `r` at time `t`; -> (vx, vy, w, PI').
/// Whether `hypot(x, y) <= lim` is certain from `x*x + y*y` alone: the sum of squares (a few roundings off)
/// clearly below `lim^2` puts the true norm, and so CPython's hypot (within an ulp of it), below `lim` - a
/// clamp that would not bite skips the hypot, with the same outcome as asking it. False when unsure (near
/// the limit, a non-finite or non-positive limit, NaN).
#[inline]
fn surely_within(x: f64, y: f64, lim: f64) -> bool {
    lim > 0.0 && lim.is_finite() && x * x + y * y < lim * lim * (1.0 - 1e-9)
}

/// `Some(hypot(x, y))` when `hypot(x, y) > lim && lim > 0` (the clamp bites), else None - the hypot only
/// when [`surely_within`] cannot tell.
#[inline]
fn clamp_norm_over(x: f64, y: f64, lim: f64) -> Option<f64> {
    if surely_within(x, y, lim) {
        return None;
    }
    let n = hypot(x, y);
    (n > lim && lim > 0.0).then_some(n)
}

#[allow(clippy::too_many_arguments)]
#[inline]
pub fn pose_core(
    t: f64,
    r: &Robot,
    sp: &Spec,
    tx: f64,
    ty: f64,
    heading: f64,
    vmax: f64,
    wmax: f64,
    pi: Pi,
) -> (f64, f64, f64, Pi) {
    let d_t = t - pi.t;
    let dt = if 0.0 < d_t && d_t <= 0.25 { d_t } else { DT };
    let ex = tx - r.x;
    let ey = ty - r.y;
    let d = hypot(ex, ey);
    let mut top = sp.max_speed;
    if vmax < top {
        top = vmax;
    }
    let mut v = top;
    let mut q = (2.0 * BRAKE_FRACTION * sp.max_decel * d).sqrt();
    if q < v {
        v = q;
    }
    q = KP_POS * d;
    if q < v {
        v = q;
    }
    let (mut vx, mut vy) = if d > 1e-9 { (v * ex / d, v * ey / d) } else { (0.0, 0.0) };
    let (ix, iy);
    if d < I_POS_ZONE {
        let x = pi.ix + ex * dt;
        let y = pi.iy + ey * dt;
        if let Some(n) = clamp_norm_over(x, y, I_POS_CAP) {
            ix = x * I_POS_CAP / n;
            iy = y * I_POS_CAP / n;
        } else {
            ix = x;
            iy = y;
        }
    } else {
        ix = 0.0;
        iy = 0.0;
    }
    let x = vx + KI_POS * ix;
    let y = vy + KI_POS * iy;
    if let Some(n) = clamp_norm_over(x, y, top) {
        vx = x * top / n;
        vy = y * top / n;
    } else {
        vx = x;
        vy = y;
    }
    let e = py_mod(heading - r.theta + PI, TAU) - PI;
    let a = e.abs();
    let mut wtop = sp.max_angular_speed;
    if wmax < wtop {
        wtop = wmax;
    }
    let mut m = wtop;
    q = (2.0 * ANG_BRAKE_FRACTION * sp.max_angular_accel * a).sqrt();
    if q < m {
        m = q;
    }
    q = KP_ANG * a;
    if q < m {
        m = q;
    }
    let mut w = m.copysign(e);
    let ia = if a < I_ANG_ZONE {
        let ia = pi.ia + e * dt;
        if ia < -I_ANG_LIM {
            -I_ANG_LIM
        } else if ia > I_ANG_LIM {
            I_ANG_LIM
        } else {
            ia
        }
    } else {
        0.0
    };
    w += KI_ANG * ia;
    w = if w < -wtop {
        -wtop
    } else if w > wtop {
        wtop
    } else {
        w
    };
    (vx, vy, w, Pi { t, ix, iy, ia })
}

/// A field-frame motion command without kick.
#[inline]
pub fn field_action(vx: f64, vy: f64, w: f64, dribbler: bool) -> Action {
    Action {
        vx,
        vy,
        w,
        robot_frame: false,
        kick_speed: 0.0,
        chip: false,
        dribbler,
    }
}

/// `brake`: slow down toward a standstill at `accel`.
pub fn brake(env: &SkillEnv, accel: f64, dribbler: bool) -> Action {
    let r = env.robot();
    let (vx, vy) = ramp2(0.0, 0.0, r.vx, r.vy, accel * DT);
    let w = ramp(0.0, r.w, BALL_ANG_ACCEL * DT);
    field_action(vx, vy, w, dribbler)
}

/// `is_stopped`.
pub fn is_stopped(env: &SkillEnv) -> bool {
    let r = env.robot();
    hypot(r.vx, r.vy) <= 0.05 && r.w.abs() <= 0.2
}

/// `hold_distance`: robot centre to the ball's centre when the ball sits at the dribbler.
#[inline]
pub fn hold_distance(sp: &Spec) -> f64 {
    sp.center_to_dribbler + BALL_RADIUS
}

/// `dribbler_point`.
pub fn dribbler_point(env: &SkillEnv) -> (f64, f64) {
    let r = env.robot();
    let h = hold_distance(env.spec);
    (r.x + h * r.theta.cos(), r.y + h * r.theta.sin())
}

/// `with_ball_command`: move the dribbler point at (pvx, pvy) while turning at `w_des`, keeping the ball.
pub fn with_ball_command(env: &SkillEnv, pvx: f64, pvy: f64, w_des: f64, accel: f64, ang_accel: f64) -> Action {
    let r = env.robot();
    let w = ramp(w_des, r.w, ang_accel * DT);
    let h = hold_distance(env.spec);
    let (s, c) = (r.theta.sin(), r.theta.cos());
    let (cur_px, cur_py) = (r.vx - r.w * h * s, r.vy + r.w * h * c);
    let (pvx, pvy) = ramp2(pvx, pvy, cur_px, cur_py, accel * DT);
    let (cvx, cvy) = (pvx + w * h * s, pvy - w * h * c);
    field_action(cvx, cvy, w, true)
}

/// `turn_rate_with_ball`.
#[inline]
pub fn turn_rate_with_ball(err: f64, top: f64) -> f64 {
    let a = err.abs();
    min3(top, (2.0 * BALL_ANG_ACCEL * a).sqrt(), KP_BALL_ANG * a).copysign(err)
}

/// `aim_with_ball`: pivot about the ball toward `target`; -> (action, aimed and nearly still).
pub fn aim_with_ball(env: &SkillEnv, target: (f64, f64), tol: f64, rate: f64) -> (Action, bool) {
    let r = env.robot();
    let (tx, ty) = target;
    let err = if hypot(tx - r.x, ty - r.y) < 0.1 {
        0.0
    } else {
        wrap(py_atan2(ty - r.y, tx - r.x) - r.theta)
    };
    let w = turn_rate_with_ball(err, rate);
    let a = with_ball_command(env, 0.0, 0.0, w, BALL_ACCEL, BALL_ANG_ACCEL);
    (a, err.abs() <= tol && r.w.abs() < 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_clamp_early_out_decides_as_the_hypot_does() {
        // seeded pairs around and far from the limit (the ratio of the norm to it from 0 to 2, densest at 1):
        // skipping the hypot must never change whether the clamp bites, nor its norm
        let mut s = 0x2545f4914f6cdd1du64;
        let mut next = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        for lim in [3.0, 0.7, 1e-3, I_POS_CAP, 0.0, -1.0, f64::INFINITY, f64::NAN] {
            for k in 0..100_000 {
                let a = next() * std::f64::consts::TAU;
                let r = match k % 3 {
                    0 => 2.0 * next(),
                    1 => 1.0 + (next() - 0.5) * 1e-8,
                    _ => 1.0 + (next() - 0.5) * 1e-14,
                };
                let m = if lim.is_finite() && lim > 0.0 { lim * r } else { 5.0 * r };
                let (x, y) = (m * a.cos(), m * a.sin());
                let n = hypot(x, y);
                let want = if n > lim && lim > 0.0 { Some(n.to_bits()) } else { None };
                assert_eq!(clamp_norm_over(x, y, lim).map(f64::to_bits), want, "({x:e}, {y:e}) against {lim}");
            }
        }
        assert_eq!(clamp_norm_over(f64::NAN, 0.0, 1.0), None);
        assert_eq!(clamp_norm_over(f64::INFINITY, 0.0, 1.0), Some(f64::INFINITY));
    }
}
