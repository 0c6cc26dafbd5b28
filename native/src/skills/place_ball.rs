//! PlaceBall (runtime/stp/skills/place_ball.py): bring the ball to a target, release it and back off.

use super::ball::{approach_ball, BEHIND};
use super::common::*;
use super::{dribble, Pi, SkillEnv, SkillError, Value, Vars, PI0};
use crate::field::{py_max, py_min};
use crate::picture::Action;
use crate::pymath::hypot;

const GET: i64 = 0;
const CARRY: i64 = 1;
const RELEASE: i64 = 2;
const BACK: i64 = 3;

pub fn enter(env: &SkillEnv) -> Vars {
    Vars::Place {
        stage: GET,
        approach: BEHIND,
        since: env.pic.t,
        pi: PI0,
    }
}

/// Args: target, tolerance, speed, back_off.
#[allow(clippy::too_many_arguments)]
pub fn tick(
    env: &SkillEnv,
    args: &[Value],
    stage0: i64,
    approach: i64,
    since: f64,
    pi: Pi,
) -> Result<(Action, Vars, bool), SkillError> {
    let r = env.robot();
    let b = &env.pic.ball;
    let t = env.pic.t;
    let (tx, ty) = args[0].point("target")?;
    let tol = args[1].num("tolerance")?;
    let speed = args[2].num("speed")?;
    let back_off = args[3].num("back_off")?;
    let sp = env.spec;
    let hold = hold_distance(sp);
    let off = hypot(b.x - tx, b.y - ty);
    let (mut v_stage, mut v_approach, mut v_since, mut v_pi) = (stage0, approach, since, pi);
    let mut stage = v_stage;
    if stage == BACK && off > py_max(2.0 * tol, 0.1) {
        stage = GET;
    }
    if stage == GET && off <= tol && hypot(b.vx, b.vy) < 0.1 && !r.has_ball {
        stage = BACK;
    }
    if stage == GET && r.has_ball {
        stage = CARRY;
    }
    if stage == CARRY && !r.has_ball {
        stage = GET;
    }
    if stage != v_stage {
        (v_stage, v_approach, v_since, v_pi) = (stage, BEHIND, t, PI0);
    }
    if stage == GET {
        let (a, approach, pi) = approach_ball(env, Some((tx, ty)), 1.0, v_approach, v_pi);
        return Ok((
            a,
            Vars::Place {
                stage,
                approach,
                since: v_since,
                pi,
            },
            true,
        ));
    }
    let same = Vars::Place {
        stage: v_stage,
        approach: v_approach,
        since: v_since,
        pi: v_pi,
    };
    if stage == CARRY {
        let (a, busy) = dribble::run(env, (tx, ty), speed, py_min(tol, 0.04))?;
        if !busy {
            return Ok((
                brake(env, BALL_ACCEL, false),
                Vars::Place {
                    stage: RELEASE,
                    approach: BEHIND,
                    since: t,
                    pi: PI0,
                },
                true,
            ));
        }
        return Ok((a, same, true));
    }
    if stage == RELEASE {
        if t - v_since < 0.3 || !is_stopped(env) {
            return Ok((brake(env, BALL_ACCEL, false), same, true));
        }
        (v_since, v_pi) = (t, PI0);
    }
    let (dx, dy) = (r.x - b.x, r.y - b.y);
    let n = hypot(dx, dy);
    let (ux, uy) = if n > 1e-6 {
        (dx / n, dy / n)
    } else {
        (-r.theta.cos(), -r.theta.sin())
    };
    let want = hold + back_off;
    let (bx, by) = (b.x + ux * want, b.y + uy * want);
    let heading = py_atan2(-uy, -ux);
    let (vx, vy, wr, pi) = pose_core(t, r, sp, bx, by, heading, 0.5, TURN_RATE, v_pi);
    let done = n >= want - 0.02 && off <= tol;
    Ok((
        field_action(vx, vy, wr, false),
        Vars::Place {
            stage: BACK,
            approach: BEHIND,
            since: v_since,
            pi,
        },
        !done,
    ))
}
