//! Kick, Chip and Pass (runtime/stp/skills/kick.py): get the ball, turn with it until aimed, then kick.

use super::ball::{approach_ball, FINAL};
use super::common::*;
use super::{Pi, SkillEnv, SkillError, Value, Vars, PI0};
use crate::field::py_min;
use crate::picture::Action;

/// `kick_tick`.
pub fn kick_tick(
    env: &SkillEnv,
    target: (f64, f64),
    speed: f64,
    tol: f64,
    chip: bool,
    fired: bool,
    stage: i64,
    pi: Pi,
) -> (Action, Vars, bool) {
    let r = env.robot();
    let sp = env.spec;
    if r.has_ball {
        let err = wrap(heading_to(r.x, r.y, target.0, target.1, r.theta) - r.theta);
        let settling = err * r.w > 0.0 && r.w.abs() > 0.02 && err.abs() > 0.5 * tol;
        if err.abs() <= tol && r.w.abs() < 1.5 && !settling {
            let ks = py_min(speed, if chip { sp.max_chip_speed } else { sp.max_kick_speed });
            let mut a = with_ball_command(env, 0.0, 0.0, 0.0, BALL_ACCEL, BALL_ANG_ACCEL);
            a.kick_speed = ks;
            a.chip = chip;
            a.dribbler = false;
            return (
                a,
                Vars::Kick {
                    fired: true,
                    stage: FINAL,
                    pi: PI0,
                },
                false,
            );
        }
        let (a, _) = aim_with_ball(env, target, tol, AIM_TURN_RATE);
        return (
            a,
            Vars::Kick {
                fired,
                stage: FINAL,
                pi: PI0,
            },
            true,
        );
    }
    if fired {
        return (brake(env, sp.max_decel, false), Vars::Kick { fired, stage, pi }, false);
    }
    let (a, stage, pi) = approach_ball(env, Some(target), 1.5, stage, pi);
    (
        a,
        Vars::Kick {
            fired: false,
            stage,
            pi,
        },
        true,
    )
}

/// Kick and Chip. Args: target, speed, tolerance.
pub fn tick(
    env: &SkillEnv,
    args: &[Value],
    chip: bool,
    fired: bool,
    stage: i64,
    pi: Pi,
) -> Result<(Action, Vars, bool), SkillError> {
    Ok(kick_tick(
        env,
        args[0].point("target")?,
        args[1].num("speed")?,
        args[2].num("tolerance")?,
        chip,
        fired,
        stage,
        pi,
    ))
}

/// `_receiver_point`: a teammate's (any other robot's) position, a point, else the opponent goal's anchor.
fn receiver_point(env: &SkillEnv, who: &Value) -> (f64, f64) {
    match *who {
        Value::Robot(team, id) => match env.pic.find(team, id) {
            Some(i) if i != env.me => (env.pic.robots[i].x, env.pic.robots[i].y),
            _ => env.opp_goal,
        },
        Value::Point(x, y) => (x, y),
        _ => env.opp_goal,
    }
}

/// Pass. Args: receiver, speed, tolerance.
pub fn tick_pass(
    env: &SkillEnv,
    args: &[Value],
    fired: bool,
    stage: i64,
    pi: Pi,
) -> Result<(Action, Vars, bool), SkillError> {
    Ok(kick_tick(
        env,
        receiver_point(env, &args[0]),
        args[1].num("speed")?,
        args[2].num("tolerance")?,
        false,
        fired,
        stage,
        pi,
    ))
}
