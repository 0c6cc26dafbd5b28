//! The SSL world's step natively (issue 25): what `SimWorld.step`, `snapshot`, `restore` and the body read do
//! in runtime/world/physics.py, around the same pymunk space, with the same float operations in the same order,
//! so that both cores give bit-identical snapshots, contacts and states. Python builds the space (bodies,
//! shapes, filters) and hands over pointers and the per-robot constants; this module owns the step.
//!
//! Rust callers (the native tactics and tree) use [`World`] directly: [`World::step`] with one [`Action`] per
//! robot, [`World::picture`] for the state, [`World::snapshot`] / [`World::restore`] for tree nodes.

pub mod py;

use std::cell::Cell;
use std::collections::{BTreeMap, HashMap};
use std::ffi::c_void;
use std::sync::Arc as Rc;

use crate::chipmunk::{Batch, Chipmunk, ShapeFilter, Vect};
use crate::picture::{Action, Ball, Picture, Robot};
use crate::pymath::hypot;

/// The servo brakes (`max_decel`) where dv . v is below this (physics.py `_BRAKING`).
const BRAKING: f64 = -1e-9;
/// Viscous damping (1/s) of a ball inside a goal moving back toward the field (physics.py `_NET_DAMPING`).
const NET_DAMPING: f64 = 40.0;

/// Per-robot numbers of physics.py's `_RobotConsts`, in its `__slots__` order (Python computes them).
#[derive(Clone, Debug, Default)]
pub struct RobotConsts {
    pub mass: f64,
    pub inertia: f64,
    pub amax: f64,
    pub dmax: f64,
    pub alpha: f64,
    pub vmax: f64,
    pub vmax2: f64,
    pub wmax: f64,
    pub ldamp: f64,
    pub adamp: f64,
    pub damped: bool,
    pub max_kick: f64,
    pub max_chip: f64,
    pub chip_cos: f64,
    pub chip_sin: f64,
    pub recharge: f64,
    pub box_x0: f64,
    pub box_x1: f64,
    pub box_y: f64,
    pub rel_x1: f64,
    pub rel_y: f64,
    pub reach: f64,
    pub reach2: f64,
    pub hold_x: f64,
    pub hold_kp: f64,
    pub hold_amax: f64,
    pub hold_amax2: f64,
    pub kick_gain: f64,
}

/// Number of values in `RobotConsts::from_slice` (the slots of `_RobotConsts`).
pub const ROBOT_CONSTS: usize = 28;

impl RobotConsts {
    /// From the 28 values of `_RobotConsts.__slots__`, in order (`damped` as 0/1).
    pub fn from_slice(v: &[f64]) -> Result<RobotConsts, String> {
        if v.len() != ROBOT_CONSTS {
            return Err(format!("robot constants: expected {ROBOT_CONSTS} values, got {}", v.len()));
        }
        Ok(RobotConsts {
            mass: v[0],
            inertia: v[1],
            amax: v[2],
            dmax: v[3],
            alpha: v[4],
            vmax: v[5],
            vmax2: v[6],
            wmax: v[7],
            ldamp: v[8],
            adamp: v[9],
            damped: v[10] != 0.0,
            max_kick: v[11],
            max_chip: v[12],
            chip_cos: v[13],
            chip_sin: v[14],
            recharge: v[15],
            box_x0: v[16],
            box_x1: v[17],
            box_y: v[18],
            rel_x1: v[19],
            rel_y: v[20],
            reach: v[21],
            reach2: v[22],
            hold_x: v[23],
            hold_kp: v[24],
            hold_amax: v[25],
            hold_amax2: v[26],
            kick_gain: v[27],
        })
    }
}

/// The ball's numbers (`BallSpec`) the step uses, and Chipmunk's inverse mass of the ball body.
#[derive(Clone, Debug, Default)]
pub struct BallConsts {
    pub mass: f64,
    pub radius: f64,
    pub damping: f64,
    pub switch_ratio: f64,
    pub sliding_decel: f64,
    pub rolling_decel: f64,
    pub gravity: f64,
    pub bounce_restitution: f64,
    pub min_bounce_speed: f64,
    pub m_inv: f64,
}

/// One touching pair of a step, by body index (0 ball, 1..=n robots, n+1 wall, n+2 goal; `a < b`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact {
    pub a: usize,
    pub b: usize,
    pub impulse: f64,
    pub relative_speed: f64,
}

/// A robot's parsed command as the dribbler, kicker and per-substep servo read it (physics.py `_cmds`).
#[derive(Clone, Copy, Debug, Default)]
struct Cmd {
    rf: bool,
    tx: f64,
    ty: f64,
    cw: f64,
    kick: f64,
    chip: bool,
    drib: bool,
}

/// A row of a pair layout (physics.py `_pair_layout`): one body pair touching through one or more arbiters.
#[derive(Clone, Debug)]
struct Row {
    pos: usize,
    more: Vec<(usize, bool)>,
    flip: bool,
    ja: usize,
    jb: usize,
    lo: usize,
    hi: usize,
}

#[derive(Clone, Debug)]
struct Layout {
    rows: Vec<Row>,
    fold: Vec<usize>,
}

/// A run of substeps touching the same pairs: the arbiters' body ids, the impulses summed over the run, the
/// arbiter floats (jx, jy, nx, ny) of its first substep.
struct Run {
    ids: Vec<usize>,
    imp: Vec<f64>,
    flts: Vec<f64>,
}

/// How a world is built (everything but the Chipmunk objects' pointers).
pub struct Config {
    pub consts: Vec<RobotConsts>,
    pub ball: BallConsts,
    pub net: (f64, f64),
    pub substeps: usize,
    pub max_ball_travel: f64,
    pub servo_every_substep: bool,
    pub reach_box: f64,
    pub ground_filter: ShapeFilter,
    pub air_filter: ShapeFilter,
    /// (team 0 blue / 1 yellow, shirt number) per robot, in body order
    pub teams: Vec<(u8, u8)>,
}

/// The Chipmunk objects of a world (pymunk's, kept alive by the Python `SimWorld`).
pub struct Handles {
    pub space: *mut c_void,
    /// every body in Chipmunk's iteration order: ball, robots, wall, goal
    pub bodies: Vec<*mut c_void>,
    /// the dynamic shapes (ball, robots) re-added at every canonical reset
    pub dyn_shapes: Vec<*mut c_void>,
    /// each body's user data (pymunk's `Body.id`), as the arbiters report bodies
    pub body_ids: Vec<usize>,
    /// the shape-id counter after the static shapes
    pub id_base: usize,
}

/// What a body index of [`Contact`] names.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Body {
    Ball,
    /// (team 0 blue / 1 yellow, shirt number)
    Robot(u8, u8),
    Wall,
    Goal,
}

/// Why a step did not run.
#[derive(Clone, Debug, PartialEq)]
pub enum StepError {
    /// `dt` is not a positive finite number
    BadDt(f64),
    /// wrong number of actions
    Count { expected: usize, got: usize },
    /// robot `k`'s action has a non-finite number
    NonFinite(usize),
}

/// The native SSL world over a pymunk space. All mutable state a snapshot saves lives here.
pub struct World {
    cp: Chipmunk,
    h: Handles,
    cfg: Config,
    n: usize,
    nb: usize,
    // --- mutable state (saved in snapshots) ---
    pub t: f64,
    pub ball_z: f64,
    pub ball_vz: f64,
    pub airborne: bool,
    pub slide_ref: f64,
    pub held: Vec<bool>,
    pub cooldown: Vec<f64>,
    fired: bool,
    cmds: Vec<Cmd>,
    /// the read buffer holds the bodies as they are (no step, restore or teleport since the last read)
    read_valid: Cell<bool>,
    // --- pymunk batch buffers ---
    get: Batch,
    set: Batch,
    force: Batch,
    arb: Batch,
    vel_get: Batch,
    vel_zero: Batch,
    pairs: HashMap<Vec<usize>, Rc<Layout>>,
    vals0: Vec<f64>,
    cur: Vec<f64>,
    pub last_contacts: Vec<Contact>,
}

// SAFETY: a World is used under the GIL (or by one thread owning it); its pointers are pymunk's objects, which
// the Python SimWorld keeps alive and nobody else steps concurrently.
unsafe impl Send for World {}
// SAFETY: as above; shared references only read (the pyclass borrow flag guards mutation).
unsafe impl Sync for World {}

impl World {
    /// A world over pymunk's space `h`, stepping it with the functions of `cp`.
    ///
    /// # Safety
    /// `h`'s pointers must be the live Chipmunk objects of one space laid out as `SimWorld` builds it (bodies in
    /// iteration order), alive as long as the world is used.
    pub unsafe fn new(cp: Chipmunk, h: Handles, cfg: Config) -> Result<World, String> {
        let n = cfg.consts.len();
        let nb = h.bodies.len();
        if nb != n + 3 || h.dyn_shapes.len() != n + 1 || h.body_ids.len() != nb || cfg.teams.len() != n {
            return Err(format!(
                "native world: {n} robots need {} bodies, {} dynamic shapes and {n} team entries (got {nb}, {}, {})",
                n + 3,
                n + 1,
                h.dyn_shapes.len(),
                cfg.teams.len()
            ));
        }
        let ns = 6 * nb;
        let get = Batch::new(cp, ns, 4, cp.f_state);
        let set = Batch::new(cp, ns, 4, cp.f_state);
        let force = Batch::new(cp, 3 * nb, 4, cp.f_force);
        let arb = Batch::new(cp, 64, 32, cp.f_arbiter);
        let vel_get = Batch::new(cp, 3 * nb, 4, cp.f_velocity);
        let vel_zero = Batch::new(cp, 3 * nb, 4, cp.f_velocity);
        let w = World {
            cp,
            h,
            cfg,
            n,
            nb,
            t: 0.0,
            ball_z: 0.0,
            ball_vz: 0.0,
            airborne: false,
            slide_ref: 0.0,
            held: vec![false; n],
            cooldown: vec![0.0; n],
            fired: false,
            cmds: vec![Cmd { rf: false, ..Cmd::default() }; n],
            read_valid: Cell::new(false),
            get,
            set,
            force,
            arb,
            vel_get,
            vel_zero,
            pairs: HashMap::new(),
            vals0: vec![0.0; ns],
            cur: vec![0.0; ns],
            last_contacts: Vec::new(),
        };
        // the direct reads and writes (look, push_forces) take `h.bodies` as the space's iteration order
        let batched = w.look_batched();
        w.look();
        w.read_valid.set(false);
        if w.get.floats(ns).iter().zip(&batched).any(|(a, b)| a.to_bits() != b.to_bits()) {
            return Err("native world: the bodies are not in the space's iteration order".into());
        }
        Ok(w)
    }

    /// Number of robots.
    pub fn robots(&self) -> usize {
        self.n
    }

    /// The body a [`Contact`] index names (0 ball, 1..=n the robots in body order, then wall and goal).
    pub fn body(&self, i: usize) -> Body {
        match i {
            0 => Body::Ball,
            i if i <= self.n => {
                let (team, id) = self.cfg.teams[i - 1];
                Body::Robot(team, id)
            }
            i if i == self.n + 1 => Body::Wall,
            _ => Body::Goal,
        }
    }

    /// The force buffer (fx, fy, torque per body, in body order): the last step's servo forces, which
    /// `bare_step` applies as they stand (benchmarks write their own).
    pub fn forces_mut(&mut self) -> &mut [f64] {
        self.force.floats_mut(3 * self.nb)
    }

    /// The minimum number of substeps per step (more when the ball is fast).
    pub fn min_substeps(&self) -> usize {
        self.cfg.substeps
    }

    /// Bytes of a snapshot: 6 doubles per body, then t, z, vz, slide, the cooldowns, the flight flag and holds.
    pub fn snapshot_len(&self) -> usize {
        8 * 6 * self.nb + 8 * (4 + self.n) + 1 + self.n
    }

    /// The bodies change outside the world (a teleport through pymunk): the read buffer is stale.
    pub fn invalidate(&mut self) {
        self.read_valid.set(false);
    }

    /// Read every body's (angle, x, y, vx, vy, w) into the read buffer (physics.py `_look`): Chipmunk's own
    /// getters per body, in the space's iteration order (`h.bodies`, checked against pymunk's batched reader
    /// when the world is made) - the very fields pymunk's batched iterator copies, without its per-value
    /// cursor and growth checks.
    fn look(&self) {
        let nb = self.nb;
        let cp = self.cp;
        // SAFETY: the buffer holds 6 * nb floats (and headroom); nothing else uses it during the read
        let out = unsafe { std::slice::from_raw_parts_mut((*self.get.floats).arr, 6 * nb) };
        for (k, &b) in self.h.bodies.iter().enumerate() {
            // SAFETY: live bodies of the space (World::new's contract)
            let (a, p, v, w) = unsafe {
                ((cp.body_get_angle)(b), (cp.body_get_position)(b), (cp.body_get_velocity)(b),
                 (cp.body_get_angular_velocity)(b))
            };
            let o = &mut out[6 * k..6 * k + 6];
            o[0] = a;
            o[1] = p.x;
            o[2] = p.y;
            o[3] = v.x;
            o[4] = v.y;
            o[5] = w;
        }
        self.get.set_float_num(6 * nb as i32);
        self.read_valid.set(true);
    }

    /// pymunk's batched reader of the same (angle, x, y, vx, vy, w): what `look` must equal.
    fn look_batched(&self) -> Vec<f64> {
        self.get.set_float_num(0);
        let d = self.get.data_ptr();
        unsafe { (self.cp.space_each_body)(self.h.space, self.cp.body_get_batched, d) };
        self.read_valid.set(false);
        self.get.floats(6 * self.nb).to_vec()
    }

    /// The bodies as they are: (angle, x, y, vx, vy, w) per body, in body order (statics last).
    pub fn bodies(&self) -> &[f64] {
        if !self.read_valid.get() {
            self.look();
        }
        self.get.floats(6 * self.nb)
    }

    /// Set the shape filter of the ball (in flight it passes over robots).
    fn ball_filter(&mut self, air: bool) {
        let f = if air { self.cfg.air_filter } else { self.cfg.ground_filter };
        unsafe { (self.cp.shape_set_filter)(self.h.dyn_shapes[0], f) };
    }

    fn set_ball_velocity(&mut self, vx: f64, vy: f64) {
        unsafe { (self.cp.body_set_velocity)(self.h.bodies[0], Vect { x: vx, y: vy }) };
    }

    fn canonical_reset(&mut self) {
        let sp = self.h.space;
        unsafe {
            for &s in &self.h.dyn_shapes {
                (self.cp.space_remove_shape)(sp, s);
            }
            (self.cp.space_set_shape_id_counter)(sp, self.h.id_base);
            for &s in &self.h.dyn_shapes {
                (self.cp.space_add_shape)(sp, s);
            }
        }
    }

    /// The force buffer onto the bodies: `cpBodySetForce` then `cpBodySetTorque` per body in iteration order,
    /// the calls pymunk's batched setter makes for FORCE | TORQUE, without the iterator around them.
    fn push_forces(&mut self) {
        let cp = self.cp;
        let f = self.force.floats(3 * self.nb);
        for (k, &b) in self.h.bodies.iter().enumerate() {
            // SAFETY: live bodies of the space (World::new's contract)
            unsafe {
                (cp.body_set_force)(b, Vect { x: f[3 * k], y: f[3 * k + 1] });
                (cp.body_set_torque)(b, f[3 * k + 2]);
            }
        }
    }

    /// The floor of a step, for benchmarks (physics.py `bare_step`): the canonical reset, the force buffer as it
    /// stands and `substeps` Chipmunk steps.
    pub fn bare_step(&mut self, dt: f64) {
        self.canonical_reset();
        let h = dt / self.cfg.substeps as f64;
        for _ in 0..self.cfg.substeps {
            self.push_forces();
            unsafe { (self.cp.space_step)(self.h.space, h) };
        }
        self.read_valid.set(false);
    }

    /// The bare Chipmunk part alone: `substeps` calls of `cpSpaceStep` (no reset, no forces), for benchmarks.
    pub fn chipmunk_steps(&mut self, dt: f64) {
        let h = dt / self.cfg.substeps as f64;
        for _ in 0..self.cfg.substeps {
            unsafe { (self.cp.space_step)(self.h.space, h) };
        }
        self.read_valid.set(false);
    }

    /// Advance by `dt` seconds under one action per robot (body order); returns the contacts, one per pair
    /// of bodies that touched, sorted by body (physics.py `SimWorld.step`).
    pub fn step(&mut self, acts: &[Action], dt: f64) -> Result<&[Contact], StepError> {
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(StepError::BadDt(dt));
        }
        if acts.len() != self.n {
            return Err(StepError::Count { expected: self.n, got: acts.len() });
        }
        for (k, a) in acts.iter().enumerate() {
            if !(a.vx + a.vy + a.w + a.kick_speed).is_finite() {
                return Err(StepError::NonFinite(k));
            }
        }
        if !self.read_valid.get() {
            self.look();
        }
        let ns = 6 * self.nb;
        let mut vals0 = std::mem::take(&mut self.vals0);
        vals0.copy_from_slice(self.get.floats(ns));
        let (active, max_kick) = self.commands(acts, dt, &vals0);
        let (nsub, h) = self.substep_count(&vals0, max_kick, dt);
        let cand = self.near_ball(&active, &vals0, max_kick, dt);
        self.canonical_reset();
        let (mut runs, touched, run_imp, run_flts) = self.substeps(&vals0, &cand, nsub, h);
        let layout = self.fold_corrections(touched, run_imp, run_flts, &mut runs, h);
        let _ = layout;
        if self.n > 0 && self.cooldown.iter().fold(f64::NEG_INFINITY, |m, &c| if c > m { c } else { m }) > 0.0 {
            for c in self.cooldown.iter_mut() {
                if *c > 0.0 {
                    let v = *c - dt;
                    *c = if v > 0.0 { v } else { 0.0 };
                }
            }
        }
        self.t += dt;
        let contacts = self.contacts(&runs, &vals0);
        self.last_contacts = contacts;
        self.vals0 = vals0;
        self.read_valid.set(false);
        Ok(&self.last_contacts)
    }

    /// The robots' commands clamped and the firmware servo over the step (physics.py `_commands`).
    fn commands(&mut self, acts: &[Action], dt: f64, vals0: &[f64]) -> (Vec<usize>, f64) {
        let per_sub = self.cfg.servo_every_substep;
        let horizon = dt;
        let mut max_kick = 0.0;
        let mut active = Vec::new();
        let n = self.n;
        let forces = self.force.floats_mut(3 * self.nb);
        for k in 0..n {
            let c = &self.cfg.consts[k];
            let a = &acts[k];
            let (vmax, vmax2, wmax, nwmax) = (c.vmax, c.vmax2, c.wmax, -c.wmax);
            let amax_h = c.amax * horizon;
            let dmax_h = c.dmax * horizon;
            let q = c.mass / horizon;
            let alim = c.alpha * horizon;
            let nalim = -alim;
            let inertia = c.inertia;
            let mld = c.mass * c.ldamp;
            let iad = c.inertia * c.adamp;
            let j = 6 + 6 * k;
            let (ang, vx, vy, w) = (vals0[j], vals0[j + 3], vals0[j + 4], vals0[j + 5]);
            let (mut tx, mut ty, mut cw, ks) = (a.vx, a.vy, a.w, a.kick_speed);
            let sp2 = tx * tx + ty * ty;
            if sp2 > vmax2 {
                let sc = vmax / sp2.sqrt();
                tx *= sc;
                ty *= sc;
            }
            if cw > wmax {
                cw = wmax;
            } else if cw < nwmax {
                cw = nwmax;
            }
            let mut kick = 0.0;
            if ks > 0.0 && self.cooldown[k] <= 0.0 {
                kick = if a.chip { c.max_chip } else { c.max_kick };
                if ks < kick {
                    kick = ks;
                }
                kick *= c.kick_gain;
                if kick > max_kick {
                    max_kick = kick;
                }
            }
            let rf = a.robot_frame;
            if a.dribbler || kick != 0.0 || self.held[k] {
                active.push(k);
                self.cmds[k] = Cmd { rf, tx, ty, cw, kick, chip: a.chip, drib: a.dribbler };
            } else if per_sub {
                self.cmds[k] = Cmd { rf, tx, ty, cw, kick, chip: a.chip, drib: a.dribbler };
            }
            if rf && (tx != 0.0 || ty != 0.0) {
                let ca = ang.cos();
                let sa = ang.sin();
                let (ntx, nty) = (ca * tx - sa * ty, sa * tx + ca * ty);
                tx = ntx;
                ty = nty;
            }
            let (fx, fy, tq) = servo_force(tx, ty, cw, vx, vy, w, amax_h, dmax_h, q, alim, nalim, inertia, horizon,
                                           c.damped, mld, iad);
            let i3 = 3 + 3 * k;
            forces[i3] = fx;
            forces[i3 + 1] = fy;
            forces[i3 + 2] = tq;
        }
        (active, max_kick)
    }

    /// The per-substep servo from the parsed commands (physics.py `_servo`, `servo_every_substep`).
    fn servo(&mut self, vals: &[f64], horizon: f64) {
        let forces = self.force.floats_mut(3 * self.nb);
        for k in 0..self.n {
            let c = &self.cfg.consts[k];
            let cmd = &self.cmds[k];
            let amax_h = c.amax * horizon;
            let dmax_h = c.dmax * horizon;
            let q = c.mass / horizon;
            let alim = c.alpha * horizon;
            let mld = c.mass * c.ldamp;
            let iad = c.inertia * c.adamp;
            let j = 9 + 6 * k;
            let (vx, vy, w) = (vals[j], vals[j + 1], vals[j + 2]);
            let (mut tx, mut ty) = (cmd.tx, cmd.ty);
            if cmd.rf && (tx != 0.0 || ty != 0.0) {
                let ang = vals[j - 3];
                let ca = ang.cos();
                let sa = ang.sin();
                let (ntx, nty) = (ca * tx - sa * ty, sa * tx + ca * ty);
                tx = ntx;
                ty = nty;
            }
            let (fx, fy, tq) = servo_force(tx, ty, cmd.cw, vx, vy, w, amax_h, dmax_h, q, alim, -alim, c.inertia,
                                           horizon, c.damped, mld, iad);
            let i3 = 3 + 3 * k;
            forces[i3] = fx;
            forces[i3 + 1] = fy;
            forces[i3 + 2] = tq;
        }
    }

    fn substep_count(&self, vals0: &[f64], max_kick: f64, dt: f64) -> (usize, f64) {
        let (bvx, bvy) = (vals0[3], vals0[4]);
        let s = (bvx * bvx + bvy * bvy).sqrt();
        let fast = if max_kick > s { max_kick } else { s };
        let mut nsub = self.cfg.substeps;
        if fast * dt > nsub as f64 * self.cfg.max_ball_travel {
            nsub = (fast * dt / self.cfg.max_ball_travel).ceil() as usize;
        }
        (nsub, dt / nsub as f64)
    }

    fn near_ball(&self, active: &[usize], vals0: &[f64], max_kick: f64, dt: f64) -> Vec<usize> {
        let mut cand = Vec::new();
        if active.is_empty() {
            return cand;
        }
        let (bx, by, bvx, bvy) = (vals0[1], vals0[2], vals0[3], vals0[4]);
        let bspd = bvx.abs() + bvy.abs() + max_kick;
        for &k in active {
            let j = 6 + 6 * k;
            let dx = bx - vals0[j + 1];
            let dy = by - vals0[j + 2];
            let reach = self.cfg.consts[k].reach + (vals0[j + 3].abs() + vals0[j + 4].abs() + bspd) * dt + 0.01;
            if self.held[k] || dx * dx + dy * dy < reach * reach {
                cand.push(k);
            }
        }
        cand
    }

    /// The substeps (physics.py `_substeps`): returns the closed runs, the last substep's pairs and that open
    /// run's impulses and arbiter data.
    fn substeps(&mut self, vals0: &[f64], cand: &[usize], nsub: usize, h: f64)
                -> (Vec<Run>, Vec<usize>, Vec<f64>, Vec<f64>) {
        let ns = 6 * self.nb;
        let mut cur = std::mem::take(&mut self.cur);
        let mut use_cur = false; // vals is vals0 until the first look
        let (mut bx, mut by, mut bvx, mut bvy) = (vals0[1], vals0[2], vals0[3], vals0[4]);
        let (net_x, net_y) = self.cfg.net;
        let per_sub = self.cfg.servo_every_substep;
        let bm = self.cfg.ball.mass;
        let m_inv = self.cfg.ball.m_inv;
        let ball_damping = self.cfg.ball.damping;
        let mut runs: Vec<Run> = Vec::new();
        let mut touched: Vec<usize> = Vec::new();
        let mut run_imp: Vec<f64> = Vec::new();
        let mut run_flts: Vec<f64> = Vec::new();
        let mut na = 0usize;
        let mut ball_fx = 0.0;
        let mut ball_fy = 0.0;
        self.fired = false;
        let ball_ptr = self.h.bodies[0];

        for sub in 0..nsub {
            if sub > 0 {
                if per_sub || !cand.is_empty() {
                    self.look();
                    cur.copy_from_slice(self.get.floats(ns));
                    use_cur = true;
                    bx = cur[1];
                    by = cur[2];
                    bvx = cur[3];
                    bvy = cur[4];
                } else if bvx != 0.0 || bvy != 0.0 || self.airborne {
                    if na > 0 {
                        let v = unsafe { (self.cp.body_get_velocity)(ball_ptr) };
                        bvx = v.x;
                        bvy = v.y;
                    } else {
                        bvx = bvx + (0.0 + ball_fx * m_inv) * h;
                        bvy = bvy + (0.0 + ball_fy * m_inv) * h;
                    }
                }
            }
            let vals: &[f64] = if use_cur { &cur } else { vals0 };
            if per_sub {
                self.servo(vals, h);
            }
            let (ball_held, kicked);
            if !cand.is_empty() {
                let r = self.ball_contact(cand, vals, bx, by, bvx, bvy, h, nsub - sub);
                bvx = r.0;
                bvy = r.1;
                ball_fx = r.2;
                ball_fy = r.3;
                ball_held = r.4;
                kicked = r.5;
            } else {
                ball_fx = 0.0;
                ball_fy = 0.0;
                ball_held = false;
                kicked = false;
            }
            if !(ball_held || self.airborne || kicked) {
                if bvx != 0.0 || bvy != 0.0 {
                    let r = self.ball_drag(bvx, bvy, h, ball_fx, ball_fy);
                    ball_fx = r.0;
                    ball_fy = r.1;
                    bvx = r.2;
                    bvy = r.3;
                } else {
                    self.slide_ref = 0.0;
                }
            }
            if ball_damping != 0.0 {
                ball_fx -= bm * ball_damping * bvx;
                ball_fy -= bm * ball_damping * bvy;
            }
            if ((bx > net_x && bvx < 0.0) || (bx < -net_x && bvx > 0.0)) && -net_y < by && by < net_y {
                ball_fx -= bm * NET_DAMPING * bvx;
                ball_fy -= bm * NET_DAMPING * bvy;
            }
            {
                let forces = self.force.floats_mut(2);
                forces[0] = ball_fx;
                forces[1] = ball_fy;
            }
            self.push_forces();
            unsafe { (self.cp.space_step)(self.h.space, h) };

            if self.airborne {
                self.fly(h);
            }

            self.arb.set_int_num(0);
            self.arb.set_float_num(0);
            let d = self.arb.data_ptr();
            unsafe { (self.cp.space_each_cached_arbiter)(self.h.space, self.cp.arbiter_batched, d) };
            na = self.arb.int_num() >> 1;
            if na > 0 {
                let ids = self.arb.ints(2 * na);
                let flts = self.arb.floats(4 * na);
                if ids == touched.as_slice() {
                    for (i, acc) in run_imp.iter_mut().enumerate() {
                        *acc += hypot(flts[4 * i], flts[4 * i + 1]);
                    }
                } else {
                    let ids = ids.to_vec();
                    let flts = flts.to_vec();
                    let imp: Vec<f64> = (0..na).map(|i| hypot(flts[4 * i], flts[4 * i + 1])).collect();
                    if !touched.is_empty() {
                        runs.push(Run {
                            ids: std::mem::take(&mut touched),
                            imp: std::mem::take(&mut run_imp),
                            flts: std::mem::take(&mut run_flts),
                        });
                    }
                    touched = ids;
                    run_flts = flts;
                    run_imp = imp;
                }
            } else if !touched.is_empty() {
                runs.push(Run {
                    ids: std::mem::take(&mut touched),
                    imp: std::mem::take(&mut run_imp),
                    flts: std::mem::take(&mut run_flts),
                });
            }
        }
        self.cur = cur;
        (runs, touched, run_imp, run_flts)
    }

    /// One substep of the dribblers and kickers of `cand` (physics.py `_ball_contact`).
    #[allow(clippy::too_many_arguments)]
    fn ball_contact(&mut self, cand: &[usize], vals: &[f64], bx: f64, by: f64, mut bvx: f64, mut bvy: f64, h: f64,
                    left: usize) -> (f64, f64, f64, f64, bool, bool) {
        let bm = self.cfg.ball.mass;
        let mut ball_fx = 0.0;
        let mut ball_fy = 0.0;
        let mut ball_held = false;
        let mut kicked = false;
        let mut airborne = self.airborne;
        for &k in cand {
            let cmd = self.cmds[k];
            let c = &self.cfg.consts[k];
            let j = 6 + 6 * k;
            let (px, py) = (vals[j + 1], vals[j + 2]);
            let dx = bx - px;
            let dy = by - py;
            if dx * dx + dy * dy >= c.reach2 {
                if self.held[k] {
                    self.held[k] = false;
                    self.slide_ref = hypot(bvx, bvy);
                }
                continue;
            }
            let ang = vals[j];
            let ca = ang.cos();
            let sa = ang.sin();
            let lx = ca * dx + sa * dy;
            let ly = -sa * dx + ca * dy;
            let inbox = !airborne && c.box_x0 <= lx && lx <= c.box_x1 && -c.box_y <= ly && ly <= c.box_y;
            if cmd.kick != 0.0 && !self.fired && inbox {
                self.fired = true;
                kicked = true;
                self.cmds[k].kick = 0.0;
                self.held[k] = false;
                self.cooldown[k] = c.recharge + h * left as f64;
                let hs;
                let (chip_cos, chip_sin) = (c.chip_cos, c.chip_sin);
                if cmd.chip {
                    hs = cmd.kick * chip_cos;
                    self.ball_vz = cmd.kick * chip_sin;
                    self.ball_z = 0.0;
                    self.airborne = true;
                    airborne = true;
                    self.ball_filter(true);
                } else {
                    hs = cmd.kick;
                }
                bvx = ca * hs;
                bvy = sa * hs;
                self.set_ball_velocity(bvx, bvy);
                self.slide_ref = hs;
                continue;
            }
            if self.held[k] {
                let inside = c.box_x0 <= lx && lx <= c.rel_x1 && -c.rel_y <= ly && ly <= c.rel_y;
                if !cmd.drib || airborne || !inside {
                    self.held[k] = false;
                    self.slide_ref = hypot(bvx, bvy);
                }
            } else if cmd.drib && inbox {
                self.held[k] = true;
            }
            if self.held[k] {
                let c = &self.cfg.consts[k];
                let (vx, vy, w) = (vals[j + 3], vals[j + 4], vals[j + 5]);
                let ox = ca * c.hold_x;
                let oy = sa * c.hold_x;
                let mut ax = (vx - w * oy - bvx) / h + c.hold_kp * (px + ox - bx);
                let mut ay = (vy + w * ox - bvy) / h + c.hold_kp * (py + oy - by);
                let a2 = ax * ax + ay * ay;
                if a2 > c.hold_amax2 {
                    let s = c.hold_amax / a2.sqrt();
                    ax *= s;
                    ay *= s;
                }
                ball_fx += bm * ax;
                ball_fy += bm * ay;
                ball_held = true;
            }
        }
        (bvx, bvy, ball_fx, ball_fy, ball_held, kicked)
    }

    /// The free ball's rolling and sliding over one substep (physics.py `_ball_drag`).
    fn ball_drag(&mut self, mut bvx: f64, mut bvy: f64, h: f64, mut ball_fx: f64, mut ball_fy: f64)
                 -> (f64, f64, f64, f64) {
        let bs = &self.cfg.ball;
        let spd = (bvx * bvx + bvy * bvy).sqrt();
        if spd > self.slide_ref {
            self.slide_ref = spd;
        }
        let thr = bs.switch_ratio * self.slide_ref;
        let dec;
        if spd > thr {
            let sliding_decel = bs.sliding_decel;
            let mut d = sliding_decel;
            if d * h > spd - thr {
                d = (spd - thr + bs.rolling_decel * (h - (spd - thr) / sliding_decel)) / h;
            }
            dec = d;
        } else {
            dec = bs.rolling_decel;
        }
        let bm = bs.mass;
        if spd <= dec * h {
            if spd < 1e-9 {
                self.set_ball_velocity(0.0, 0.0);
                bvx = 0.0;
                bvy = 0.0;
                self.slide_ref = 0.0;
            } else {
                ball_fx = -bm * bvx / h;
                ball_fy = -bm * bvy / h;
            }
        } else {
            let q = bm * dec / spd;
            ball_fx = -q * bvx;
            ball_fy = -q * bvy;
        }
        (ball_fx, ball_fy, bvx, bvy)
    }

    fn fly(&mut self, h: f64) {
        let bs = &self.cfg.ball;
        let g = bs.gravity;
        let mut z = self.ball_z + self.ball_vz * h - 0.5 * g * h * h;
        let mut vz = self.ball_vz - g * h;
        if z <= 0.0 && vz < 0.0 {
            vz = -vz * bs.bounce_restitution;
            z = 0.0;
            if vz < bs.min_bounce_speed {
                self.land();
                return;
            }
        }
        self.ball_z = z;
        self.ball_vz = vz;
    }

    fn land(&mut self) {
        self.ball_z = 0.0;
        self.ball_vz = 0.0;
        self.airborne = false;
        self.ball_filter(false);
        let v = unsafe { (self.cp.body_get_velocity)(self.h.bodies[0]) };
        self.slide_ref = hypot(v.x, v.y);
    }

    fn layout(&mut self, ids: &[usize]) -> Rc<Layout> {
        if let Some(l) = self.pairs.get(ids) {
            return l.clone();
        }
        let index = |bid: usize| self.h.body_ids.iter().position(|&b| b == bid).expect("arbiter of a body not in the world");
        let mut groups: Vec<((usize, usize), usize, Vec<(usize, bool)>, bool)> = Vec::new();
        let mut fold = Vec::new();
        for pos in 0..ids.len() / 2 {
            let (ida, idb) = (ids[2 * pos], ids[2 * pos + 1]);
            let key = if ida < idb { (ida, idb) } else { (idb, ida) };
            match groups.iter_mut().find(|g| g.0 == key) {
                None => groups.push((key, pos, Vec::new(), ida > idb)),
                Some(g) => g.2.push((pos, ida > idb)),
            }
            for bid in [ida, idb] {
                let i = index(bid);
                if i <= self.n && !fold.contains(&i) {
                    fold.push(i);
                }
            }
        }
        let mut rows: Vec<Row> = groups
            .into_iter()
            .map(|((ida, idb), pos, more, flip)| {
                let (ia, ib) = (index(ida), index(idb));
                let (lo, hi) = if ia < ib { (ia, ib) } else { (ib, ia) };
                Row { pos, more, flip, ja: 6 * ia + 3, jb: 6 * ib + 3, lo, hi }
            })
            .collect();
        rows.sort_by_key(|r| (r.lo, r.hi));
        let l = Rc::new(Layout { rows, fold });
        if self.pairs.len() >= 4096 {
            self.pairs.clear();
        }
        self.pairs.insert(ids.to_vec(), l.clone());
        l
    }

    /// Close the open run and fold the last substep's pending position corrections into the positions of the
    /// bodies that touched in it (physics.py `_fold_corrections`).
    fn fold_corrections(&mut self, touched: Vec<usize>, run_imp: Vec<f64>, run_flts: Vec<f64>, runs: &mut Vec<Run>,
                        h: f64) -> Option<Rc<Layout>> {
        if touched.is_empty() {
            return None;
        }
        let conf = self.layout(&touched);
        runs.push(Run { ids: touched, imp: run_imp, flts: run_flts });
        let fold = &conf.fold;
        let cp = self.cp;
        if fold.len() == 1 {
            let p = self.h.bodies[fold[0]];
            unsafe {
                let v = (cp.body_get_velocity)(p);
                let w = (cp.body_get_angular_velocity)(p);
                (cp.body_set_velocity)(p, Vect { x: 0.0, y: 0.0 });
                (cp.body_set_angular_velocity)(p, 0.0);
                (cp.body_update_position)(p, h);
                (cp.body_set_velocity)(p, v);
                (cp.body_set_angular_velocity)(p, w);
            }
        } else if !fold.is_empty() {
            let sp = self.h.space;
            unsafe {
                self.vel_get.set_float_num(0);
                (cp.space_each_body)(sp, cp.body_get_batched, self.vel_get.data_ptr());
                self.vel_zero.set_float_num(0);
                (cp.space_each_body)(sp, cp.body_set_batched, self.vel_zero.data_ptr());
                for &i in fold {
                    (cp.body_update_position)(self.h.bodies[i], h);
                }
                self.vel_get.set_float_num(0);
                (cp.space_each_body)(sp, cp.body_set_batched, self.vel_get.data_ptr());
            }
        }
        Some(conf)
    }

    /// The step's contacts (physics.py `_contacts`): per body pair, impulses summed over the substeps, the
    /// normal of its first run, the approach speed from the bodies at the start of the step.
    fn contacts(&mut self, runs: &[Run], vals0: &[f64]) -> Vec<Contact> {
        if runs.is_empty() {
            return Vec::new();
        }
        let mut acc: BTreeMap<(usize, usize), (f64, f64, f64, usize, usize)> = BTreeMap::new();
        for run in runs {
            let lay = self.layout(&run.ids);
            for r in &lay.rows {
                let key = (r.lo, r.hi);
                match acc.get_mut(&key) {
                    None => {
                        let (imp, nx, ny) = if !r.more.is_empty() {
                            canonical_pair(r.pos, r.flip, &r.more, r.ja < r.jb, &run.imp, &run.flts, 0.0)
                        } else {
                            let q = 4 * r.pos;
                            let (mut nx, mut ny) = (run.flts[q + 2], run.flts[q + 3]);
                            if r.flip {
                                nx = -nx;
                                ny = -ny;
                            }
                            (run.imp[r.pos], nx, ny)
                        };
                        acc.insert(key, (imp, nx, ny, r.ja, r.jb));
                    }
                    Some(rec) => {
                        if !r.more.is_empty() {
                            rec.0 = canonical_pair(r.pos, r.flip, &r.more, r.ja < r.jb, &run.imp, &run.flts, rec.0).0;
                        } else {
                            rec.0 += run.imp[r.pos];
                        }
                    }
                }
            }
        }
        acc.into_iter()
            .map(|((lo, hi), (imp, nx, ny, ja, jb))| {
                let ap = (vals0[ja] - vals0[jb]) * nx + (vals0[ja + 1] - vals0[jb + 1]) * ny;
                Contact { a: lo, b: hi, impulse: imp, relative_speed: if ap > 0.0 { ap } else { 0.0 } }
            })
            .collect()
    }

    /// The whole mutable state as bytes, in the format of Python's `SimWorld.snapshot` (`_floats` + `_extras`).
    pub fn snapshot_into(&self, out: &mut Vec<u8>) {
        let n = self.n;
        if !self.read_valid.get() {
            self.look();
        }
        out.clear();
        out.reserve(self.snapshot_len());
        for v in self.get.floats(6 * self.nb) {
            out.extend_from_slice(&v.to_ne_bytes());
        }
        for v in [self.t, self.ball_z, self.ball_vz, self.slide_ref] {
            out.extend_from_slice(&v.to_ne_bytes());
        }
        for k in 0..n {
            out.extend_from_slice(&self.cooldown[k].to_ne_bytes());
        }
        out.push(self.airborne as u8);
        for k in 0..n {
            out.push(self.held[k] as u8);
        }
    }

    pub fn snapshot(&self) -> Vec<u8> {
        let mut v = Vec::new();
        self.snapshot_into(&mut v);
        v
    }

    /// Return exactly to a saved state (bytes of `snapshot`, of this world or one built alike).
    pub fn restore(&mut self, snap: &[u8]) -> Result<(), String> {
        if snap.len() != self.snapshot_len() {
            return Err("snapshot of a different world (other bodies): restore it into a world built alike".into());
        }
        let ns = 6 * self.nb;
        let f = |i: usize| f64::from_ne_bytes(snap[8 * i..8 * i + 8].try_into().unwrap());
        {
            let dst = self.set.floats_mut(ns);
            for (i, d) in dst.iter_mut().enumerate() {
                *d = f(i);
            }
        }
        self.set.set_float_num(0);
        let d = self.set.data_ptr();
        unsafe { (self.cp.space_each_body)(self.h.space, self.cp.body_set_batched, d) };
        let n = self.n;
        self.t = f(ns);
        self.ball_z = f(ns + 1);
        self.ball_vz = f(ns + 2);
        self.slide_ref = f(ns + 3);
        for k in 0..n {
            self.cooldown[k] = f(ns + 4 + k);
        }
        let b = 8 * (ns + 4 + n);
        let airborne = snap[b] != 0;
        if airborne != self.airborne {
            self.ball_filter(airborne);
        }
        self.airborne = airborne;
        for k in 0..n {
            self.held[k] = snap[b + 1 + k] != 0;
        }
        self.read_valid.set(false);
        Ok(())
    }

    /// Whether robot `k` has the ball by the break-beam test of `state()` (physics.py `_make_state`), given the
    /// bodies `vals` and the reach box (None: the ball flies above the robots).
    fn has_ball_in_state(&self, k: usize, vals: &[f64], bx: f64, by: f64, bounds: Option<(f64, f64, f64, f64)>)
                         -> bool {
        let Some((xlo, xhi, ylo, yhi)) = bounds else { return false };
        let j = 6 + 6 * k;
        let (a, x, y) = (vals[j], vals[j + 1], vals[j + 2]);
        if xlo < x && x < xhi && ylo < y && y < yhi {
            let c = &self.cfg.consts[k];
            let dx = bx - x;
            let dy = by - y;
            if dx * dx + dy * dy < c.reach2 {
                let (ca, sa) = (a.cos(), a.sin());
                let lx = ca * dx + sa * dy;
                let ly = ca * dy - sa * dx;
                return c.box_x0 <= lx && lx <= c.box_x1 && -c.box_y <= ly && ly <= c.box_y;
            }
        }
        false
    }

    fn state_bounds(&self, bx: f64, by: f64) -> Option<(f64, f64, f64, f64)> {
        if self.airborne && self.ball_z > self.cfg.ball.radius {
            None
        } else {
            let r = self.cfg.reach_box;
            Some((bx - r, bx + r, by - r, by + r))
        }
    }

    /// The current state as `state()` gives it, into `pic` (robots in body order: sorted by team, then id;
    /// angles wrapped to [-pi, pi], `has_ball` from the break-beam box).
    pub fn picture(&self, pic: &mut Picture) {
        if !self.read_valid.get() {
            self.look();
        }
        let vals = self.get.floats(6 * self.nb);
        let (bx, by) = (vals[1], vals[2]);
        pic.t = self.t;
        pic.ball = Ball { x: bx, y: by, vx: vals[3], vy: vals[4], z: self.ball_z };
        let bounds = self.state_bounds(bx, by);
        pic.robots.clear();
        for k in 0..self.n {
            let j = 6 + 6 * k;
            let has = self.has_ball_in_state(k, vals, bx, by, bounds);
            let (team, id) = self.cfg.teams[k];
            pic.robots.push(Robot {
                team,
                id,
                x: vals[j + 1],
                y: vals[j + 2],
                theta: wrap_if_needed(vals[j]),
                vx: vals[j + 3],
                vy: vals[j + 4],
                w: vals[j + 5],
                has_ball: has,
            });
        }
    }
}

/// The angle as `state()` reports it: unchanged inside [-pi, pi], else `atan2(sin a, cos a)`.
pub fn wrap_if_needed(a: f64) -> f64 {
    let pi = std::f64::consts::PI;
    if -pi <= a && a <= pi {
        a
    } else {
        a.sin().atan2(a.cos())
    }
}

/// Force and torque toward the desired velocity (the servo of physics.py `_commands` and `_servo`).
#[allow(clippy::too_many_arguments)]
#[inline]
fn servo_force(tx: f64, ty: f64, cw: f64, vx: f64, vy: f64, w: f64, amax_h: f64, dmax_h: f64, q: f64, alim: f64,
               nalim: f64, inertia: f64, horizon: f64, damped: bool, mld: f64, iad: f64) -> (f64, f64, f64) {
    let mut dvx = tx - vx;
    let mut dvy = ty - vy;
    let (mut fx, mut fy);
    if dvx != 0.0 || dvy != 0.0 {
        let lim = if dvx * vx + dvy * vy < BRAKING { dmax_h } else { amax_h };
        let dv2 = dvx * dvx + dvy * dvy;
        if dv2 > lim * lim {
            let s = lim / dv2.sqrt();
            dvx *= s;
            dvy *= s;
        }
        fx = q * dvx;
        fy = q * dvy;
    } else {
        fx = 0.0;
        fy = 0.0;
    }
    let mut dw = cw - w;
    let mut tq;
    if dw != 0.0 {
        if dw > alim {
            dw = alim;
        } else if dw < nalim {
            dw = nalim;
        }
        tq = inertia * dw / horizon;
    } else {
        tq = 0.0;
    }
    if damped {
        fx -= mld * vx;
        fy -= mld * vy;
        tq -= iad * w;
    }
    (fx, fy, tq)
}

/// Impulse and normal of a body pair touching through several arbiters, whatever order Chipmunk reports them
/// in (physics.py `_canonical_pair`).
fn canonical_pair(pos: usize, flip: bool, more: &[(usize, bool)], ja_lo: bool, imps: &[f64], flts: &[f64],
                  mut imp: f64) -> (f64, f64, f64) {
    let mut best: Option<(f64, f64)> = None;
    let (mut nx, mut ny) = (0.0, 0.0);
    for &(p, f) in std::iter::once(&(pos, flip)).chain(more.iter()) {
        let mut mx = flts[4 * p + 2];
        let mut my = flts[4 * p + 3];
        if f {
            mx = -mx;
            my = -my;
        }
        let c = if ja_lo { (mx, my) } else { (-mx, -my) };
        let less = match best {
            None => true,
            // Python's tuple <: the first pair of elements that differ (==) decides by <
            Some(b) => if c.0 != b.0 { c.0 < b.0 } else { c.1 < b.1 },
        };
        if less {
            best = Some(c);
            nx = mx;
            ny = my;
        }
    }
    let mut v: Vec<f64> = std::iter::once(imps[pos]).chain(more.iter().map(|&(p, _)| imps[p])).collect();
    v.sort_by(|a, b| a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal));
    for x in v {
        imp += x;
    }
    (imp, nx, ny)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn canonical_pair_takes_least_normal_and_sums_sorted() {
        // two arbiters of one pair: normals (1, 0) and (0, 1) seen from the lower body; impulses 3 and 1
        let flts = [0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0];
        let imps = [3.0, 1.0];
        let (imp, nx, ny) = canonical_pair(0, false, &[(1, false)], true, &imps, &flts, 0.5);
        assert_eq!((imp, nx, ny), (0.5 + 1.0 + 3.0, 0.0, 1.0));
        // seen from the other body the least is the negated (1, 0): (-1, 0) < (0, -1)
        let (_, nx, ny) = canonical_pair(0, false, &[(1, false)], false, &imps, &flts, 0.0);
        assert_eq!((nx, ny), (1.0, 0.0));
    }

    #[test]
    fn canonical_pair_compares_like_python_tuples() {
        // (-0.0, 1.0) and (0.0, 0.5): the first elements are equal for ==, so the second decides
        let flts = [0.0, 0.0, -0.0, 1.0, 0.0, 0.0, 0.0, 0.5];
        let (_, nx, ny) = canonical_pair(0, false, &[(1, false)], true, &[1.0, 1.0], &flts, 0.0);
        assert_eq!((nx.to_bits(), ny), (0.0f64.to_bits(), 0.5));
        // a flipped arbiter's normal is negated before comparing
        let (_, nx, ny) = canonical_pair(0, false, &[(1, true)], true, &[1.0, 1.0], &flts, 0.0);
        assert_eq!((nx, ny), (-0.0, -0.5));
    }

    #[test]
    fn robot_consts_need_all_28_slots() {
        assert!(RobotConsts::from_slice(&[0.0; 27]).unwrap_err().contains("expected 28 values"));
        let mut v = [0.0; ROBOT_CONSTS];
        v[10] = 1.0;
        v[27] = 0.9;
        let c = RobotConsts::from_slice(&v).unwrap();
        assert!(c.damped && c.kick_gain == 0.9);
    }

    #[test]
    fn servo_caps_and_brakes() {
        // at rest, asked for 10 m/s: capped at amax_h; moving +x asked to stop: braking cap dmax_h
        let (fx, fy, _) = servo_force(10.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 2.0, 3.0, 1.0, -1.0, 1.0, 1.0, false, 0.0,
                                      0.0);
        assert_eq!((fx, fy), (3.0, 0.0));
        let (fx, _, _) = servo_force(0.0, 0.0, 0.0, 5.0, 0.0, 0.0, 1.0, 2.0, 3.0, 1.0, -1.0, 1.0, 1.0, false, 0.0,
                                     0.0);
        assert_eq!(fx, -6.0);
        // damping subtracts m * ldamp * v and I * adamp * w after the cap
        let (fx, _, tq) = servo_force(5.0, 0.0, 0.0, 5.0, 0.0, 2.0, 1.0, 2.0, 3.0, 1.0, -1.0, 1.0, 1.0, true, 0.5,
                                      0.25);
        assert_eq!((fx, tq), (-2.5, -1.0 - 0.5));
    }

    #[test]
    fn wrap_keeps_inside_and_wraps_outside() {
        assert_eq!(wrap_if_needed(1.0), 1.0);
        assert_eq!(wrap_if_needed(std::f64::consts::PI), std::f64::consts::PI);
        let w = wrap_if_needed(3.0 * std::f64::consts::PI / 2.0);
        assert!((w + std::f64::consts::PI / 2.0).abs() < 1e-12);
    }
}
