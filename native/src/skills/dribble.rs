//! Dribble (runtime/stp/skills/dribble.py): move with the ball held by the dribbler to a point.

use super::common::*;
use super::{SkillEnv, SkillError, Value};
use crate::picture::Action;
use crate::pymath::hypot;

const TURN: f64 = 2.0;

/// `Dribble.run` on plain values; -> (action, busy). Args: target, speed, tolerance. A target exactly at the
/// dribbler point of a moving robot brakes with the ball (no direction to go), as in Python.
pub fn run(env: &SkillEnv, target: (f64, f64), speed: f64, tolerance: f64) -> Result<(Action, bool), SkillError> {
    let r = env.robot();
    if !r.has_ball {
        return Ok((brake(env, BALL_ACCEL, true), true));
    }
    let (tx, ty) = target;
    let (px, py) = dribbler_point(env);
    let (ex, ey) = (tx - px, ty - py);
    let d = hypot(ex, ey);
    let tol = tolerance;
    if d <= tol && hypot(r.vx, r.vy) <= STOPPED_SPEED {
        return Ok((with_ball_command(env, 0.0, 0.0, 0.0, BALL_ACCEL, BALL_ANG_ACCEL), false));
    }
    let err = if d > 0.1 {
        wrap(heading_to(r.x, r.y, tx, ty, r.theta) - r.theta)
    } else {
        0.0
    };
    let w = turn_rate_with_ball(err, TURN);
    let top = crate::field::py_min(speed, env.spec.max_speed);
    let mut vmag = min3(top, (2.0 * 0.8 * BALL_ACCEL * d).sqrt(), KP_POS * 0.5 * d);
    vmag *= if err.abs() < PI / 2.0 {
        crate::field::py_max(0.0, err.cos()).powf(4.0)
    } else {
        0.0
    };
    if d == 0.0 {
        // the ball is on the target while the robot still moves: brake with it (as dribble.py)
        return Ok((with_ball_command(env, 0.0, 0.0, w, BALL_ACCEL, BALL_ANG_ACCEL), true));
    }
    let a = with_ball_command(env, vmag * ex / d, vmag * ey / d, w, BALL_ACCEL, BALL_ANG_ACCEL);
    Ok((a, true))
}

pub fn tick(env: &SkillEnv, args: &[Value]) -> Result<(Action, bool), SkillError> {
    run(
        env,
        args[0].point("target")?,
        args[1].num("speed")?,
        args[2].num("tolerance")?,
    )
}
