//! TurnWithBall (runtime/stp/skills/turn_with_ball.py): pivot about the ball until facing the target.

use super::common::*;
use super::{SkillEnv, SkillError, Value};
use crate::picture::Action;

/// Args: target, tolerance, angular_speed.
pub fn tick(env: &SkillEnv, args: &[Value]) -> Result<(Action, bool), SkillError> {
    let (a, aimed) = aim_with_ball(
        env,
        args[0].point("target")?,
        args[1].num("tolerance")?,
        args[2].num("angular_speed")?,
    );
    Ok((a, !aimed))
}
