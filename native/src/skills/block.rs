//! Block (runtime/stp/skills/block.py): stay on the line between the threat and the guarded point.

use super::common::*;
use super::{Pi, SkillEnv, SkillError, Value, Vars};
use crate::picture::Action;
use crate::pymath::hypot;

/// Args: threat, guard, distance, speed.
pub fn tick(env: &SkillEnv, args: &[Value], pi: Pi) -> Result<(Action, Vars, bool), SkillError> {
    let r = env.robot();
    let sp = env.spec;
    let (gx, gy) = args[1].point("guard")?;
    let (qx, qy) = args[0].point("threat")?;
    let (dx, dy) = (qx - gx, qy - gy);
    let n = hypot(dx, dy);
    let (tx, ty) = if n < 1e-6 {
        (gx, gy)
    } else {
        let mut reach = n - (sp.radius + 0.05);
        if !(reach > 0.0) {
            reach = 0.0;
        }
        let mut dist = args[2].num("distance")?;
        if reach < dist {
            dist = reach;
        }
        (gx + dx / n * dist, gy + dy / n * dist)
    };
    let (hx, hy) = (qx - r.x, qy - r.y);
    let heading = if hx * hx + hy * hy < 1e-8 {
        r.theta
    } else {
        py_atan2(hy, hx)
    };
    let (vx, vy, wr, pi) = pose_core(env.pic.t, r, sp, tx, ty, heading, args[3].num("speed")?, TURN_RATE, pi);
    Ok((field_action(vx, vy, wr, false), Vars::Pi(pi), true))
}
