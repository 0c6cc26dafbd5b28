//! The approach to the ball (runtime/stp/skills/ball.py): `approach_ball` with its stages, the turn that keeps
//! clear of robots at the ball (`clear_of_holders`) and the way around robots in the path (`detour`).

use super::common::*;
use super::{Pi, SkillEnv};
use crate::picture::{Action, Robot};
use crate::pymath::{hypot, py_mod};

pub const AROUND: i64 = 0;
pub const BEHIND: i64 = 1;
pub const FINAL: i64 = 2;

/// `approach_ball`: drive to the ball so as to end with the dribbler on it facing `face` (None: as the robot
/// comes); -> (action, stage', PI').
pub fn approach_ball(env: &SkillEnv, face: Option<(f64, f64)>, speed: f64, stage: i64, pi: Pi) -> (Action, i64, Pi) {
    let sp = env.spec;
    let pic = env.pic;
    let r = env.robot();
    let (rx, ry, rtheta) = (r.x, r.y, r.theta);
    let (ball_x, ball_y, ball_vx, ball_vy) = (pic.ball.x, pic.ball.y, pic.ball.vx, pic.ball.vy);
    let hold = sp.center_to_dribbler + BALL_RADIUS;
    let d_ball = hypot(ball_x - rx, ball_y - ry);
    let mut q = if 0.5 > speed { 0.5 } else { speed };
    q = d_ball / q;
    let horizon = if q < 1.0 { q } else { 1.0 };
    let bs = hypot(ball_vx, ball_vy);
    let (bx, by) = if bs < 1e-6 || horizon <= 0.0 {
        (ball_x, ball_y)
    } else {
        let mut t = bs / 0.5;
        if !(t < horizon) {
            t = horizon;
        }
        let travel = bs * t - 0.5 * 0.5 * t * t;
        (ball_x + ball_vx / bs * travel, ball_y + ball_vy / bs * travel)
    };
    let (mut ux, mut uy) = match face {
        None => (bx - rx, by - ry),
        Some((fx, fy)) => (fx - bx, fy - by),
    };
    let mut n = hypot(ux, uy);
    if n < 1e-6 {
        ux = rtheta.cos();
        uy = rtheta.sin();
        n = 1.0;
    }
    ux /= n;
    uy /= n;
    let back = hold + 0.12;
    let lim_x = env.field.wall_x() - sp.radius - 0.015;
    let lim_y = env.field.wall_y() - sp.radius - 0.015;
    let out_x = (bx - ux * back).abs() > lim_x;
    let out_y = (by - uy * back).abs() > lim_y;
    if out_x || out_y {
        ux = if out_x { 1.0f64.copysign(bx) } else { 0.0 };
        uy = if out_y { 1.0f64.copysign(by) } else { 0.0 };
        n = hypot(ux, uy);
        ux /= n;
        uy /= n;
    }
    let (ux, uy) = clear_of_holders(&pic.robots, env.me, bx, by, ux, uy, hold, sp.radius);
    let heading = py_atan2(uy, ux);
    let (relx, rely) = (rx - bx, ry - by);
    let along = relx * ux + rely * uy;
    let lat = -relx * uy + rely * ux;
    let herr = (py_mod(heading - rtheta + PI, TAU) - PI).abs();
    let (sx, sy) = (bx - ux * back, by - uy * back);
    let (dx, dy) = (sx - rx, sy - ry);
    let n2 = dx * dx + dy * dy;
    let u = if n2 == 0.0 {
        0.0
    } else {
        let mut u = ((bx - rx) * dx + (by - ry) * dy) / n2;
        if !(u < 1.0) {
            u = 1.0;
        }
        if !(u > 0.0) {
            u = 0.0;
        }
        u
    };
    let clear = hypot(bx - (rx + u * dx), by - (ry + u * dy)) - (sp.radius + BALL_RADIUS);
    let mut stage = stage;
    if stage == FINAL && (lat.abs() > 0.06 || herr > DEG25 || along > -hold + 0.04 || along < -(hold + 0.35)) {
        stage = BEHIND;
    }
    if stage != FINAL {
        if stage == AROUND {
            stage = if clear > 0.06 { BEHIND } else { AROUND };
        } else if clear < 0.03 && along > -(hold + 0.03) {
            stage = AROUND;
        } else {
            stage = BEHIND;
        }
        if stage == BEHIND && lat.abs() < 0.025 && herr < DEG10 && along > -(hold + 0.25) {
            stage = FINAL;
        }
    }
    let dribbler = d_ball < DRIBBLER_RANGE;
    let (mut tx, mut ty) = if stage == AROUND {
        let side = if lat >= 0.0 { 1.0 } else { -1.0 };
        let c = hold + 0.2;
        (bx - ux * back - uy * side * c, by - uy * back + ux * side * c)
    } else {
        (sx, sy)
    };
    if stage != FINAL {
        (tx, ty) = detour(&pic.robots, env.me, rx, ry, tx, ty, bx, by, sp.radius);
        let (vx, vy, wr, pi) = pose_core(pic.t, r, sp, tx, ty, heading, speed, TURN_RATE, pi);
        return (field_action(vx, vy, wr, dribbler), stage, pi);
    }
    let (tx, ty) = (ball_x - ux * (hold - 0.01), ball_y - uy * (hold - 0.01));
    let slow = if FINAL_APPROACH < speed { FINAL_APPROACH } else { speed };
    let (vx, vy, wr, pi) = pose_core(pic.t, r, sp, tx, ty, heading, slow, TURN_RATE, pi);
    let (vx, vy) = clamp_norm(vx + ball_vx, vy + ball_vy, sp.max_speed);
    (field_action(vx, vy, wr, true), stage, pi)
}

/// `_clear_of_holders`: the approach direction turned just enough that the last stretch keeps clear of every
/// other robot at the ball.
#[allow(clippy::too_many_arguments)]
pub fn clear_of_holders(
    robots: &[Robot],
    me: usize,
    bx: f64,
    by: f64,
    ux: f64,
    uy: f64,
    hold: f64,
    radius: f64,
) -> (f64, f64) {
    let (mut ux, mut uy) = (ux, uy);
    let need = 2.0 * radius + 0.03;
    let back = hold + 0.12;
    let reach = back + need;
    for (i, o) in robots.iter().enumerate() {
        let (ox, oy) = (o.x - bx, o.y - by);
        if ox.abs() > reach || oy.abs() > reach || i == me {
            continue;
        }
        let a = hypot(ox, oy);
        if a >= reach || a < 1e-6 {
            continue;
        }
        let mut theta = 0.0f64;
        for s_ in [hold, back] {
            let c = (a * a + s_ * s_ - need * need) / (2.0 * a * s_);
            if c < 1.0 {
                let t_ = if c > -1.0 { c.acos() } else { PI };
                if t_ > theta {
                    theta = t_;
                }
            }
        }
        if a > need {
            let t_ = (need / a).asin();
            let q = a * t_.cos();
            if hold <= q && q <= back && t_ > theta {
                theta = t_;
            }
        } else if a * theta.cos() > hold {
            theta = (hold / a).acos();
        }
        let alpha = py_atan2(oy, ox);
        let beta = py_atan2(-uy, -ux);
        let off = py_mod(beta - alpha + PI, TAU) - PI;
        if off.abs() >= theta {
            continue;
        }
        let beta = alpha + if off >= 0.0 { theta } else { -theta };
        ux = -beta.cos();
        uy = -beta.sin();
    }
    (ux, uy)
}

/// `_detour`: where to drive on the way to (tx, ty): beside the first robot in the way, else the target.
#[allow(clippy::too_many_arguments)]
pub fn detour(
    robots: &[Robot],
    me: usize,
    rx: f64,
    ry: f64,
    tx: f64,
    ty: f64,
    bx: f64,
    by: f64,
    radius: f64,
) -> (f64, f64) {
    let (dx, dy) = (tx - rx, ty - ry);
    let n2 = dx * dx + dy * dy;
    if n2 < 1e-6 {
        return (tx, ty);
    }
    let clear = 2.0 * radius + 0.06;
    let keep = clear + 0.1;
    let mut best = 1.0;
    let (mut wx, mut wy) = (0.0, 0.0);
    for (i, o) in robots.iter().enumerate() {
        let u = ((o.x - rx) * dx + (o.y - ry) * dy) / n2;
        if !(0.0 < u && u < best) || i == me {
            continue;
        }
        let (ox, oy) = (o.x - rx, o.y - ry);
        let (mut px, mut py) = (u * dx - ox, u * dy - oy);
        let mut dist = hypot(px, py);
        if dist >= clear || hypot(o.x - tx, o.y - ty) < keep || hypot(o.x - bx, o.y - by) < keep {
            continue;
        }
        if dist < 1e-6 {
            px = -dy;
            py = dx;
            dist = n2.sqrt();
        }
        let (k, f) = ((clear + 0.05) / dist, 0.1 / n2.sqrt());
        best = u;
        wx = o.x + px * k + dx * f;
        wy = o.y + py * k + dy * f;
    }
    if best < 1.0 {
        (wx, wy)
    } else {
        (tx, ty)
    }
}
