//! Wait (runtime/stp/skills/wait.py): hold the spot facing the ball for a duration.

use super::common::*;
use super::{Pi, SkillEnv, SkillError, Value, Vars, PI0};
use crate::picture::Action;

pub fn enter(env: &SkillEnv) -> Vars {
    let r = env.robot();
    Vars::Hold {
        home: (r.x, r.y),
        pi: PI0,
    }
}

/// Args: duration.
pub fn tick(env: &SkillEnv, args: &[Value], home: (f64, f64), pi: Pi) -> Result<(Action, Vars, bool), SkillError> {
    let r = env.robot();
    let b = &env.pic.ball;
    let heading = heading_to(r.x, r.y, b.x, b.y, r.theta);
    let busy = env.pic.t - env.entered_at < args[0].num("duration")? - 1e-9;
    if r.has_ball {
        return Ok((brake(env, BALL_ACCEL, true), Vars::Hold { home, pi }, busy));
    }
    let (vx, vy, w, pi) = pose_core(env.pic.t, r, env.spec, home.0, home.1, heading, 1.0, TURN_RATE, pi);
    Ok((field_action(vx, vy, w, false), Vars::Hold { home, pi }, busy))
}
