//! GoTo (runtime/stp/skills/goto.py): drive to a pose with PI position and orientation control.

use super::common::*;
use super::{Pi, SkillEnv, SkillError, Value, Vars, PI0};
use crate::game::GameState;
use crate::pymath::hypot;
use crate::rules;

/// Args: target, orientation, speed, tolerance, angle_tolerance, face.
pub fn enter(env: &SkillEnv, args: &[Value]) -> Result<Vars, SkillError> {
    if !args[1].is_none() {
        return Ok(Vars::GoTo {
            heading: Some(args[1].num("orientation")?),
            pi: PI0,
        });
    }
    if !args[5].is_none() {
        return Ok(Vars::GoTo { heading: None, pi: PI0 });
    }
    let r = env.robot();
    let (tx, ty) = args[0].point("target")?;
    if hypot(tx - r.x, ty - r.y) < 0.05 {
        return Ok(Vars::GoTo {
            heading: Some(r.theta),
            pi: PI0,
        });
    }
    Ok(Vars::GoTo {
        heading: Some(py_atan2(ty - r.y, tx - r.x)),
        pi: PI0,
    })
}

pub fn tick(
    env: &SkillEnv,
    args: &[Value],
    heading0: Option<f64>,
    pi: Pi,
) -> Result<(crate::picture::Action, Vars, bool), SkillError> {
    let (mut tx, mut ty) = args[0].point("target")?;
    if env.game.state != GameState::Running {
        (tx, ty) = rules::legal_point(
            env.game,
            env.pic,
            env.field,
            env.me,
            (tx, ty),
            None,
            None,
            env.spec.radius,
            rules::MARGIN,
        );
    }
    let r = env.robot();
    let heading = match heading0 {
        Some(h) => h,
        None => {
            let (fx, fy) = args[5].point("face")?;
            heading_to(tx, ty, fx, fy, r.theta)
        }
    };
    let speed = args[2].num("speed")?;
    let (vx, vy, wr, pi) = pose_core(env.pic.t, r, env.spec, tx, ty, heading, speed, TURN_RATE, pi);
    let done = hypot(tx - r.x, ty - r.y) <= args[3].num("tolerance")?
        && wrap(heading - r.theta).abs() <= args[4].num("angle_tolerance")?
        && hypot(r.vx, r.vy) <= STOPPED_SPEED
        && r.w.abs() <= STOPPED_W;
    Ok((
        field_action(vx, vy, wr, false),
        Vars::GoTo { heading: heading0, pi },
        !done,
    ))
}
