//! GetBall (runtime/stp/skills/get_ball.py): approach the ball and capture it with the dribbler.

use super::ball::{approach_ball, FINAL};
use super::common::*;
use super::{Pi, SkillEnv, SkillError, Value, Vars, PI0};
use crate::picture::Action;

/// Args: speed, face.
pub fn tick(env: &SkillEnv, args: &[Value], stage: i64, pi: Pi) -> Result<(Action, Vars, bool), SkillError> {
    if env.robot().has_ball {
        return Ok((
            brake(env, BALL_ACCEL, true),
            Vars::GetBall { stage: FINAL, pi: PI0 },
            false,
        ));
    }
    let (a, stage, pi) = approach_ball(env, Some(args[1].point("face")?), args[0].num("speed")?, stage, pi);
    Ok((a, Vars::GetBall { stage, pi }, true))
}
