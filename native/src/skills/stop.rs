//! Stop (runtime/stp/skills/stop.py): brake to a standstill, dribbler off; done when stopped.

use super::common::*;
use super::SkillEnv;
use crate::picture::Action;

pub fn tick(env: &SkillEnv) -> (Action, bool) {
    (field_action(0.0, 0.0, 0.0, false), !is_stopped(env))
}
