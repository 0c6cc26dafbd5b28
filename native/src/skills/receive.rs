//! Receive (runtime/stp/skills/receive.py): wait facing the ball, move onto its path and catch it.

use super::ball::{approach_ball, BEHIND};
use super::common::*;
use super::{Pi, SkillEnv, SkillError, Value, Vars, PI0};
use crate::picture::Action;
use crate::pymath::hypot;

/// Args: position, speed.
pub fn enter(env: &SkillEnv, args: &[Value]) -> Result<Vars, SkillError> {
    let home = if args[0].is_none() {
        let r = env.robot();
        (r.x, r.y)
    } else {
        args[0].point("position")?
    };
    Ok(Vars::Receive { home, pi: PI0 })
}

pub fn tick(env: &SkillEnv, args: &[Value], home0: (f64, f64), pi: Pi) -> Result<(Action, Vars, bool), SkillError> {
    let r = env.robot();
    if r.has_ball {
        return Ok((
            brake(env, BALL_ACCEL, true),
            Vars::Receive { home: home0, pi: PI0 },
            false,
        ));
    }
    let sp = env.spec;
    let b = &env.pic.ball;
    let speed = args[1].num("speed")?;
    let (hx, hy) = if args[0].is_none() {
        home0
    } else {
        args[0].point("position")?
    };
    let bs = hypot(b.vx, b.vy);
    let hold = hold_distance(sp);
    let t = env.pic.t;
    if bs > 0.3 {
        let (ux, uy) = (b.vx / bs, b.vy / bs);
        let s = (hx - b.x) * ux + (hy - b.y) * uy;
        let (qx, qy) = (b.x + ux * s, b.y + uy * s);
        let off = hypot(qx - hx, qy - hy);
        if s > 0.0 && off < 1.0 {
            let heading = py_atan2(-uy, -ux);
            let (tx, ty) = (qx + ux * hold, qy + uy * hold);
            let (mut vx, mut vy, w, pi) = pose_core(t, r, sp, tx, ty, heading, speed, TURN_RATE, pi);
            let gap = (r.x - b.x) * ux + (r.y - b.y) * uy - hold;
            if gap < 0.3 * bs + 0.05 {
                let give = 0.5 * bs;
                (vx, vy) = clamp_norm(vx + ux * give, vy + uy * give, sp.max_speed);
            }
            return Ok((field_action(vx, vy, w, true), Vars::Receive { home: home0, pi }, true));
        }
    }
    let heading = heading_to(r.x, r.y, b.x, b.y, r.theta);
    if bs <= 0.5 && hypot(b.x - hx, b.y - hy) < RECEIVE_REACH {
        let (a, _, pi) = approach_ball(env, None, FINAL_APPROACH, BEHIND, pi);
        return Ok((a, Vars::Receive { home: home0, pi }, true));
    }
    let (vx, vy, w, pi) = pose_core(t, r, sp, hx, hy, heading, speed, TURN_RATE, pi);
    Ok((field_action(vx, vy, w, true), Vars::Receive { home: home0, pi }, true))
}
