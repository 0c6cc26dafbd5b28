//! The native propagator (issue 25): one planner expansion entirely in Rust - restore the parent's snapshot
//! into n1's `World`, n4's `act_native` over its picture with the node's native tactic states, step, the
//! problem's validity (runtime/planner/problem.py `Validity.allows`, open play), the heuristic score
//! (runtime/planner/heuristic.py `robustness`) and the goal condition (n2's lowered program) - so that n5's
//! search loop runs a whole solve without Python per expansion. The draws of the loop and of the tactics come
//! from one native PCG64 stream, read from the numpy Generator before the solve and written back after it.
//! runtime/planner/native_tree.py decides when it applies (`native_propagator`) and falls back otherwise.

use std::cell::RefCell;
use std::collections::HashMap;
use std::rc::Rc;

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyList, PyTuple};

use super::search::{self, Budget, Draw, Propagator, Step};
use super::store::STOCHASTIC;
use super::TreeCore;

/// The Python tree's `RECENT` (runtime/planner/tree.py): records of the newest nodes it keeps.
const RECENT: usize = 1024;
use crate::controller::{AgentState, NativeController, NativeStates, Rules};
use crate::expr::py::{to_py_err, PyProgram};
use crate::expr::{Env, Outcome as ExprOutcome, RobotRef, Value};
use crate::game::{GameSituation, GameState};
use crate::picture::{Action, Picture};
use crate::pymath::hypot;
use crate::tactic::automaton::SwitchRec;
use crate::tactic::draw::GenState;
use crate::tactic::py::{action_to_py, gen_from_py, gen_to_py, to_pyerr};
use crate::tactic::value::Rng;
use crate::world::py::NativeWorld;
use crate::world::{Body, World};

/// One node of the heuristic's tree (heuristic.py `robustness`), children before parents.
#[derive(Clone, Debug)]
enum Score {
    /// `and`: Python's min over the parts
    Min(Vec<usize>),
    /// `or`: Python's max
    Max(Vec<usize>),
    /// `not`
    Neg(usize),
    /// a comparison's margin: value(a) - value(b) (roots of the lowered program)
    Sub(u32, u32),
    /// `ball_in(region)`: region root
    BallIn(u32),
    /// `inside(what, region)`: region root, what root
    Inside(u32, u32),
    /// `has_ball(who)`: who root
    HasBall(u32),
    /// any other condition: 0 when it holds, else -1
    Truth(u32),
}

/// A planning problem natively: the controller, the validity rules, the goal and its heuristic.
#[pyclass(module = "runtime._native", frozen)]
pub struct NativeProblem {
    controller: Py<NativeController>,
    program: Py<PyProgram>,
    /// our robots (team 0 blue / 1 yellow, id), in the problem's order
    ours: Vec<(u8, i64)>,
    opp_team: u8,
    keeper: Option<i64>,
    max_speed: Option<f64>,
    walls: bool,
    da: bool,
    oda: bool,
    wx: f64,
    wy: f64,
    own: (f64, f64, f64, f64),
    opp: (f64, f64, f64, f64),
    goal: u32,
    score: Vec<Score>,
    me: RobotRef,
    dt: f64,
    /// the field (the game's rules outside open play: rules.py `violations`, n3's zones)
    field: crate::field::Field,
}

fn team_of(name: &str) -> PyResult<u8> {
    match name {
        "blue" => Ok(0),
        "yellow" => Ok(1),
        _ => Err(PyValueError::new_err(format!("team {name:?}: blue or yellow"))),
    }
}

#[pymethods]
impl NativeProblem {
    /// `ours`/`me`: (team, id); `boxes`: the own and opponent defense areas (x0, y0, x1, y1); `score`: the
    /// heuristic's nodes (kind, a, b, parts), children first, the last one the root.
    #[new]
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (controller, program, ours, keeper, max_speed, walls, da, oda, wall, own, opp, goal, score,
                        me, dt, field))]
    fn new(controller: Py<NativeController>, program: Py<PyProgram>, ours: Vec<(String, i64)>, keeper: Option<i64>,
           max_speed: Option<f64>, walls: bool, da: bool, oda: bool, wall: (f64, f64), own: (f64, f64, f64, f64),
           opp: (f64, f64, f64, f64), goal: u32, score: Vec<(String, u32, u32, Vec<usize>)>, me: (String, i64),
           dt: f64, field: &Bound<'_, PyAny>) -> PyResult<Self> {
        let ours = ours.iter().map(|(t, i)| Ok((team_of(t)?, *i))).collect::<PyResult<Vec<_>>>()?;
        let opp_team = if ours.first().is_some_and(|r| r.0 == 0) { 1 } else { 0 };
        let mut nodes = Vec::with_capacity(score.len());
        for (k, (kind, a, b, parts)) in score.into_iter().enumerate() {
            if parts.iter().any(|&p| p >= k) || (kind == "neg" && a as usize >= k) {
                return Err(PyValueError::new_err(format!("heuristic node {k} refers to a later node")));
            }
            nodes.push(match kind.as_str() {
                "min" => Score::Min(parts),
                "max" => Score::Max(parts),
                "neg" => Score::Neg(a as usize),
                "sub" => Score::Sub(a, b),
                "ball_in" => Score::BallIn(a),
                "inside" => Score::Inside(a, b),
                "has_ball" => Score::HasBall(a),
                "truth" => Score::Truth(a),
                _ => return Err(PyValueError::new_err(format!("unknown heuristic node {kind:?}"))),
            });
        }
        if nodes.is_empty() {
            return Err(PyValueError::new_err("a heuristic of no nodes"));
        }
        Ok(NativeProblem {
            controller, program, ours, opp_team, keeper, max_speed, walls, da, oda, wx: wall.0, wy: wall.1, own, opp,
            goal, score: nodes, me: RobotRef { team: team_of(&me.0)?, id: me.1 }, dt,
            field: crate::field::Field::from_py(field)?,
        })
    }
}

fn body_name(b: Body) -> String {
    match b {
        Body::Robot(t, id) => format!("{}{}", if t == 0 { "blue" } else { "yellow" }, id),
        Body::Ball => "ball".into(),
        _ => String::new(),
    }
}

fn robot_name(team: u8, id: i64) -> String {
    format!("{}{}", if team == 0 { "blue" } else { "yellow" }, id)
}

#[inline]
fn in_box(b: &(f64, f64, f64, f64), x: f64, y: f64) -> bool {
    b.0 <= x && x <= b.2 && b.1 <= y && y <= b.3
}

impl NativeProblem {
    /// `Validity._exempting`: our robots the defense-area rule applies to.
    fn exempting(&self, game: &GameSituation) -> Vec<(u8, i64)> {
        match game.our_goalkeeper {
            Some(k) if self.keeper != Some(k) => self.ours.iter().copied().filter(|r| r.1 != k).collect(),
            _ => self.ours.iter().copied().filter(|r| Some(r.1) != self.keeper).collect(),
        }
    }

    /// `Validity.game_violations`: rules.py `violations(game, ws, field, team, keeper, grace=0)` as sorted
    /// (rule, body) pairs ("team" for the robot count); none in open play.
    fn game_violations(&self, game: &GameSituation, pic: &Picture) -> Vec<(&'static str, String)> {
        let mut out = Vec::new();
        let st = game.state;
        if st == GameState::Running || self.ours.is_empty() {
            return out;
        }
        let team = self.ours[0].0;
        let keeper = game.our_goalkeeper.or(self.keeper);
        let mut settled = pic.t - game.since >= 0.0;
        if st.prepare() {
            settled = false;
        } else if st.set_piece() {
            settled = true;
        }
        let n = pic.robots.iter().filter(|r| r.team == team).count() as i64;
        let most = game.max_allowed_bots.unwrap_or(6 - game.our_red_cards);
        if n > most {
            out.push(("robot_count", "team".to_string()));
        }
        if !settled {
            out.sort();
            return out;
        }
        let kicker = if st.kicker() || st == GameState::BallPlacementUs {
            crate::rules::kicker_of(game, pic, team, keeper)
        } else {
            None
        };
        for (k, r) in pic.robots.iter().enumerate() {
            if r.team != team {
                continue;
            }
            let speed = hypot(r.vx, r.vy);
            if st == GameState::Halt && speed > 0.1 {
                out.push(("halt", robot_name(r.team, r.id as i64)));
            }
            if st == GameState::Stop && speed > crate::rules::STOP_SPEED + 0.05 {
                out.push(("stop_speed", robot_name(r.team, r.id as i64)));
            }
            let zs = crate::rules::zones(game, pic, &self.field, k, keeper, kicker, crate::rules::ROBOT_RADIUS);
            for z in zs.as_slice() {
                let name = z.rule.name();
                if name == "ball_touched" {
                    continue;
                }
                let (clear, _, _) = z.clearance(r.x, r.y, crate::rules::ROBOT_RADIUS);
                let tol = if name == "ball_distance" || name == "placement_corridor" { 0.05 } else { 0.01 };
                if clear < -tol {
                    out.push((name, robot_name(r.team, r.id as i64)));
                }
            }
        }
        out.sort();
        out.dedup();
        out
    }

    /// `Validity.check`: the first rule broken, as (rule, body).
    fn check(&self, world: &World, game: &GameSituation, pic: &Picture, contacts: &[(usize, usize, f64)],
             exempt: &[(u8, i64)]) -> Option<(&'static str, String)> {
        if let Some(lim) = self.max_speed {
            let ours = |b: Body| matches!(b, Body::Robot(t, id) if self.ours.contains(&(t, id as i64)));
            let opp = |b: Body| matches!(b, Body::Robot(t, _) if t == self.opp_team);
            for &(a, b, v) in contacts {
                let (ba, bb) = (world.body(a), world.body(b));
                if v > lim && ((ours(ba) && opp(bb)) || (ours(bb) && opp(ba))) {
                    return Some(("collision", body_name(if ours(ba) { ba } else { bb })));
                }
            }
        }
        if self.walls {
            if pic.ball.x.abs() > self.wx || pic.ball.y.abs() > self.wy {
                return Some(("walls", "ball".into()));
            }
            for r in &pic.robots {
                if r.x.abs() > self.wx || r.y.abs() > self.wy {
                    return Some(("walls", robot_name(r.team, r.id as i64)));
                }
            }
        }
        if game.state != GameState::Running {
            if let Some(v) = self.game_violations(game, pic).into_iter().next() {
                return Some(v);
            }
        }
        if self.da || self.oda {
            for &(t, id) in exempt {
                let Some(k) = find(pic, t, id) else { continue };
                let (x, y) = (pic.robots[k].x, pic.robots[k].y);
                if self.da && in_box(&self.own, x, y) {
                    return Some(("defense_area", robot_name(t, id)));
                }
                if self.oda && in_box(&self.opp, x, y) {
                    return Some(("opponent_defense_area", robot_name(t, id)));
                }
            }
        }
        None
    }

    /// `Validity.violations` in open play: every state rule broken, sorted.
    fn violations(&self, game: &GameSituation, pic: &Picture, exempt: &[(u8, i64)]) -> Vec<(&'static str, String)> {
        let mut out = self.game_violations(game, pic);
        if self.walls {
            if pic.ball.x.abs() > self.wx || pic.ball.y.abs() > self.wy {
                out.push(("walls", "ball".to_string()));
            }
            for r in &pic.robots {
                if r.x.abs() > self.wx || r.y.abs() > self.wy {
                    out.push(("walls", robot_name(r.team, r.id as i64)));
                }
            }
        }
        for &(t, id) in exempt {
            let Some(k) = find(pic, t, id) else { continue };
            let (x, y) = (pic.robots[k].x, pic.robots[k].y);
            if self.da && in_box(&self.own, x, y) {
                out.push(("defense_area", robot_name(t, id)));
            }
            if self.oda && in_box(&self.opp, x, y) {
                out.push(("opponent_defense_area", robot_name(t, id)));
            }
        }
        out.sort();
        out.dedup();
        out
    }

    /// `Validity.allows`: None when the child may enter the tree below the parent.
    #[allow(clippy::too_many_arguments)]
    fn allows(&self, world: &World, game: &GameSituation, parent: &Picture, pic: &Picture,
              contacts: &[(usize, usize, f64)], exempt: &[(u8, i64)]) -> Option<(&'static str, String)> {
        let bad = self.check(world, game, pic, contacts, exempt)?;
        if bad.0 == "collision" {
            return Some(bad);
        }
        let inherited = self.violations(game, parent, exempt);
        if inherited.is_empty() {
            return Some(bad);
        }
        self.violations(game, pic, exempt).into_iter().find(|v| !inherited.contains(v))
    }

    fn env<'a>(&self, pic: &'a Picture, game: &'a GameSituation) -> Env<'a> {
        Env { picture: pic, game, me: self.me, entered_at: 0.0, busy: true, memory: &[], outcome: ExprOutcome::Running }
    }

    /// heuristic.py's robustness of the state.
    fn score(&self, prog: &crate::expr::Program, env: &Env) -> PyResult<f64> {
        let mut v = vec![0.0f64; self.score.len()];
        let num = |root: u32| -> PyResult<f64> {
            match prog.eval(root, env).map_err(|e| to_py_err(&e))? {
                Value::Num(x) => Ok(x),
                Value::Bool(b) => Ok(b as i64 as f64),
                other => Err(PyValueError::new_err(format!("the goal's heuristic compares a non-number ({other:?})"))),
            }
        };
        for (k, n) in self.score.iter().enumerate() {
            v[k] = match n {
                Score::Min(parts) => {
                    let mut m = v[parts[0]];
                    for &p in &parts[1..] {
                        if v[p] < m {
                            m = v[p];
                        }
                    }
                    m
                }
                Score::Max(parts) => {
                    let mut m = v[parts[0]];
                    for &p in &parts[1..] {
                        if v[p] > m {
                            m = v[p];
                        }
                    }
                    m
                }
                Score::Neg(a) => -v[*a],
                Score::Sub(a, b) => num(*a)? - num(*b)?,
                Score::BallIn(r) | Score::Inside(r, _) => {
                    let Value::Region(ri) = prog.eval(*r, env).map_err(|e| to_py_err(&e))? else {
                        return Err(PyValueError::new_err("the goal's region is not a region"));
                    };
                    let p = match n {
                        Score::Inside(_, w) => {
                            let wv = prog.eval(*w, env).map_err(|e| to_py_err(&e))?;
                            prog.to_point(&wv, env).map_err(|e| to_py_err(&e))?
                        }
                        _ => (env.picture.ball.x, env.picture.ball.y),
                    };
                    let reg = prog.region(ri).map_err(|e| to_py_err(&e))?;
                    if reg.contains(p.0, p.1, 0.0) {
                        0.0
                    } else {
                        let a = reg.anchor();
                        -hypot(p.0 - a.0, p.1 - a.1)
                    }
                }
                Score::HasBall(w) => match prog.eval(*w, env).map_err(|e| to_py_err(&e))? {
                    Value::Robot(r) => match r.find(env.picture) {
                        None => -100.0,
                        Some(i) => {
                            let rb = &env.picture.robots[i];
                            if rb.has_ball {
                                0.0
                            } else {
                                let b = &env.picture.ball;
                                -hypot(b.x - rb.x, b.y - rb.y)
                            }
                        }
                    },
                    _ => -100.0,
                },
                Score::Truth(a) => {
                    if prog.truth(*a, env).map_err(|e| to_py_err(&e))? {
                        0.0
                    } else {
                        -1.0
                    }
                }
            };
        }
        Ok(v[v.len() - 1])
    }
}

fn find(pic: &Picture, team: u8, id: i64) -> Option<usize> {
    pic.robots.iter().position(|r| r.team == team && r.id as i64 == id)
}

/// The search's generator, shared by the loop's draws and the tactics'.
struct SharedDraw(Rc<RefCell<GenState>>);

impl Draw for SharedDraw {
    #[inline]
    fn random(&mut self) -> PyResult<f64> {
        Ok(self.0.borrow_mut().random())
    }
}

/// What a native solve leaves for the Python tree's records.
#[derive(Default)]
struct Records {
    /// tactic states natively, every node this solve reached (and the ones handed in)
    states: HashMap<i32, Vec<AgentState>>,
    /// nodes whose states the Python tree keeps (`Tree._ctrl`)
    kept: Vec<i32>,
    dropped: std::collections::HashSet<i32>,
    /// every robot's actions on edges that drew (or all with keep_all)
    acts: Vec<(i32, Vec<(usize, Action)>)>,
    /// the newest nodes (up to RECENT of them are handed back: the Python tree's `_recent`) with our actions
    recent: Vec<(i32, Vec<(usize, Action)>)>,
    switches: Vec<(i32, Vec<(usize, SwitchRec)>)>,
    refused: Vec<((&'static str, String), i64)>,
    expansions: i64,
    rejected: i64,
}

/// The interpreter's thread switch interval (`sys.getswitchinterval()`, 5 ms by default; `tactic run` sets 1 ms).
fn switch_interval(py: Python<'_>) -> PyResult<std::time::Duration> {
    let s: f64 = py.import("sys")?.getattr("getswitchinterval")?.call0()?.extract()?;
    Ok(std::time::Duration::from_secs_f64(if s.is_finite() && s > 0.0 { s.min(1.0) } else { 0.005 }))
}

/// What the parts called back into Python need: the world's situation object, the numpy Generator they draw
/// from (the native stream handed over around such a draw), the world's robot ids in its picture's order.
struct Callbacks<'py> {
    game: Bound<'py, PyAny>,
    gen: Bound<'py, PyAny>,
    ids: Rc<Vec<PyObject>>,
}

struct NativeProp<'a, 'py> {
    py: Python<'py>,
    p: &'a NativeProblem,
    ctrl: &'a NativeController,
    prog: &'a crate::expr::Program,
    world: PyRefMut<'py, NativeWorld>,
    game: GameSituation,
    mirrored: GameSituation,
    ruled: bool,
    exempt: Vec<(u8, i64)>,
    gen: Rc<RefCell<GenState>>,
    keep_all: bool,
    /// the tree's horizon (`Tree._t_end`) and whether to keep BK-RRT's features (ball, our robots) per node
    t_end: f64,
    features: bool,
    /// the tree's size before the solve
    n0: i32,
    /// the parts of the tactics called back into Python (plugins); None: no call backs
    callbacks: Option<Callbacks<'py>>,
    /// `tree.tactic_states(j)` for nodes this solve did not make (natively: NativeStates)
    fetch: Bound<'py, PyAny>,
    same: Bound<'py, PyAny>,
    rec: Records,
    in_world: Option<i32>,
    parent: Picture,
    child: Picture,
    snap: Vec<u8>,
    acts: Vec<Action>,
    out: Vec<AgentState>,
    sws: Vec<(usize, SwitchRec)>,
    /// when the GIL was last let go, and how often it is (the interpreter's switch interval, on the wall clock)
    yielded: std::time::Instant,
    yield_every: std::time::Duration,
    contacts: Vec<(usize, usize, f64)>,
}

impl NativeProp<'_, '_> {
    fn refuse(&mut self, bad: (&'static str, String)) {
        self.rec.rejected += 1;
        match self.rec.refused.iter_mut().find(|(k, _)| *k == bad) {
            Some((_, n)) => *n += 1,
            None => self.rec.refused.push((bad, 1)),
        }
    }

    fn states_of(&mut self, i: i32) -> PyResult<()> {
        if self.rec.states.contains_key(&i) {
            return Ok(());
        }
        let ns = self.fetch.call1((i,))?;
        let ns = ns.downcast::<NativeStates>()?.borrow();
        self.rec.states.insert(i, ns.states.clone());
        self.in_world = None; // a replay may have moved the world
        Ok(())
    }
}

impl Propagator for NativeProp<'_, '_> {
    fn expand(&mut self, core: &Bound<'_, TreeCore>, i: i32) -> PyResult<Step> {
        self.rec.expansions += 1;
        if self.yielded.elapsed() >= self.yield_every {
            // let other Python threads run (the live loop's radio, a watchdog) once per switch interval of wall
            // time, as the interpreter would between Python expansions: a waiting thread takes the GIL here. Only
            // here: the rest of the solve, the parts called back into Python included, runs with the GIL held.
            // (Every 32 expansions, as before, was 1.4 ms of CPU on 11 v 11 but several ms of wall time on a
            // loaded machine: at load 8 a 1 ms heartbeat thread beat every 4.2-4.5 ms beside a native search,
            // 1.4-2.1 ms beside a Python one)
            self.py.allow_threads(|| ());
            self.yielded = std::time::Instant::now();
        }
        self.states_of(i)?;
        if self.in_world != Some(i) {
            core.borrow().s.snap_into(i as usize, &mut self.snap);
            self.world.world.restore(&self.snap).map_err(PyValueError::new_err)?;
            self.world.world.picture(&mut self.parent);
        } else {
            std::mem::swap(&mut self.parent, &mut self.child);
        }
        self.in_world = None;
        let before = *self.gen.borrow();
        let mut rng = Rng::native(before);
        // the parts called back into Python see the world as `SimWorld.state()` gives it (the parent's), and
        // draw from the numpy Generator the native stream is written into first (and read back after)
        let frame = match &self.callbacks {
            Some(Callbacks { game, gen, ids }) => {
                rng.src = Some(gen.clone());
                Some(Rc::new(self.ctrl.frame_of(self.py, self.world.world.t, &self.parent, ids, game)))
            }
            None => None,
        };
        let rules = Rules { game: &self.game, mirrored: &self.mirrored, ruled: self.ruled };
        let states = &self.rec.states[&i];
        self.sws.clear();
        let r = self.ctrl.act_native(&self.parent, &rules, states, &mut rng, frame.as_ref(), &mut self.acts,
                                     &mut self.out, &mut self.sws);
        let after = match (rng.state.take(), &rng.src) {
            (Some(g), _) => g,
            (None, Some(src)) => gen_from_py(src)?, // the last draw was numpy's
            (None, None) => return Err(PyValueError::new_err("the native generator was lost")),
        };
        *self.gen.borrow_mut() = after;
        let busy = r.map_err(|e| to_pyerr(self.py, e))?;
        let drew = after != before;
        {
            let cs = self.world.world.step(&self.acts, self.p.dt).map_err(|e| PyValueError::new_err(format!("{e:?}")))?;
            self.contacts.clear();
            self.contacts.extend(cs.iter().map(|c| (c.a, c.b, c.relative_speed)));
        }
        self.world.world.picture(&mut self.child);
        if let Some(bad) = self.p.allows(&self.world.world, &self.game, &self.parent, &self.child, &self.contacts, &self.exempt) {
            self.refuse(bad);
            let mut t = core.borrow_mut();
            if t.s.children[i as usize] == 0 && !t.s.has(i as usize, STOCHASTIC) && t.s.first_expansion(i, drew) {
                self.rec.dropped.insert(i);
            }
            return Ok(Step { node: None, goal: false, busy: false });
        }
        let env = self.p.env(&self.child, &self.game);
        let score = self.p.score(self.prog, &env)?;
        let goal = self.prog.truth(self.p.goal, &env).map_err(|e| to_py_err(&e))?;
        self.world.world.snapshot_into(&mut self.snap);
        let past = self.child.t >= self.t_end;
        let a = core.borrow_mut().s.add(i, &self.snap, busy, drew, past, score);
        let j = a.node;
        if self.features {
            let mut t = core.borrow_mut();
            let dim = t.s.dim;
            let mut row = vec![self.child.ball.x, self.child.ball.y];
            for &(tm, id) in &self.p.ours {
                match find(&self.child, tm, id) {
                    Some(k) => row.extend([self.child.robots[k].x, self.child.robots[k].y]),
                    None => row.extend([0.0, 0.0]),
                }
            }
            t.s.feat[j as usize * dim..(j as usize + 1) * dim].copy_from_slice(&row[..dim]);
        }
        if a.drop_parent_ctrl {
            self.rec.dropped.insert(i);
        }
        if a.keep_ctrl {
            self.rec.kept.push(j);
        }
        let mine: Vec<(usize, Action)> = self.parent.robots.iter().enumerate()
            .filter(|(_, r)| self.p.ours.contains(&(r.team, r.id as i64)))
            .map(|(k, _)| (k, self.acts[k])).collect();
        if drew || self.keep_all {
            self.rec.acts.push((j, mine.clone()));
        }
        self.rec.recent.push((j, mine));
        if self.rec.recent.len() > 2 * RECENT {
            self.rec.recent.drain(..RECENT);
        }
        if !self.sws.is_empty() {
            self.rec.switches.push((j, std::mem::take(&mut self.sws)));
        }
        // exactly as many slots as agents (a taken Vec regrown by pushes would hold 16 for 12: a third more)
        let n = self.out.len();
        self.rec.states.insert(j, std::mem::replace(&mut self.out, Vec::with_capacity(n)));
        // the states of a node this solve made that is never expanded again, once it is past the newest RECENT
        // (whose records are handed back), and no decision's child (never compared as a duplicate): freed, as
        // the Python tree keeps none for it
        let k = j - RECENT as i32;
        if k >= self.n0 && self.rec.dropped.contains(&k) {
            let t = core.borrow();
            let pk = t.s.parent[k as usize];
            if pk >= 0 && !t.s.has(pk as usize, STOCHASTIC) {
                self.rec.states.remove(&k);
            }
        }
        self.in_world = Some(j);
        Ok(Step { node: Some(j), goal, busy })
    }

    fn same_tactics(&mut self, _core: &Bound<'_, TreeCore>, a: i32, b: i32) -> PyResult<bool> {
        // Python's tuple equality (identity first, then ==) on the states as Python has them
        let conv = |k: i32| -> PyResult<PyObject> {
            match self.rec.states.get(&k) {
                Some(s) => Ok(Py::new(self.py, NativeStates { states: s.clone() })?.into_any()),
                None => Ok(self.py.None()),
            }
        };
        self.same.call1((a, b, conv(a)?, conv(b)?))?.is_truthy()
    }
}

/// Our robots' actions on one edge natively, (picture index, action) each (~50 bytes a robot instead of ~250
/// of Python objects): the Python tree makes them `RobotAction`s when it reads them.
#[pyclass(module = "runtime._native", frozen)]
pub struct ActionRow {
    acts: Box<[(u32, Action)]>,
}

impl ActionRow {
    fn of(acts: &[(usize, Action)]) -> Self {
        ActionRow { acts: acts.iter().map(|(k, a)| (*k as u32, *a)).collect() }
    }
}

#[pymethods]
impl ActionRow {
    /// [(picture index, RobotAction)], in the picture's order.
    fn items<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let out = PyList::empty(py);
        for (k, a) in self.acts.iter() {
            out.append((*k, action_to_py(py, a)?))?;
        }
        Ok(out)
    }

    fn __len__(&self) -> usize {
        self.acts.len()
    }

    /// Bytes held (the object and its actions), for `sys.getsizeof`.
    fn __sizeof__(&self) -> usize {
        std::mem::size_of::<Self>() + 16 + self.acts.len() * std::mem::size_of::<(u32, Action)>()
    }
}

/// The state switches on one edge natively, (agent index, switch) each (their names shared with the tactic):
/// the Python tree makes them `Switch`es when it reads them.
#[pyclass(module = "runtime._native", frozen)]
pub struct SwitchRow {
    ctrl: Py<NativeController>,
    items: Box<[(u32, SwitchRec)]>,
}

#[pymethods]
impl SwitchRow {
    /// The switches as Python's `Switch`es, in order.
    fn out<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let c = self.ctrl.get();
        let out = self.items.iter().map(|(k, sw)| c.switch_py(py, *k as usize, sw)).collect::<PyResult<Vec<_>>>()?;
        PyTuple::new(py, out)
    }

    fn __len__(&self) -> usize {
        self.items.len()
    }

    /// Bytes held (the object and its switches; the shared names not counted), for `sys.getsizeof`.
    fn __sizeof__(&self) -> usize {
        std::mem::size_of::<Self>() + 16 + self.items.len() * std::mem::size_of::<(u32, SwitchRec)>()
    }
}

/// A whole solve natively (see search.rs `search`) with the native propagator. `planner` as `solve_tree`'s;
/// `fetch(j) -> NativeStates` gives a node's tactic states when this solve did not make the node; `same(a, b,
/// sa, sb)` compares two nodes' tactic states as Python does. -> (the loop's outcome as `solve_tree`'s, records:
/// (kept [(node, NativeStates)], dropped [node made before this solve], actions [(node, ActionRow)], switches
/// [(node, SwitchRow)], refused [((rule, body), count)], expansions, rejected, recent [(node, NativeStates,
/// ActionRow)]), the error that stopped the search or None (then the outcome is None)).
#[pyfunction]
#[allow(clippy::too_many_arguments, clippy::type_complexity)]
#[pyo3(signature = (core, planner, problem, world, game, running, rng, fetch, same, keep_all, t_end, features,
                    iterations, nodes, timed, root, score_from, root_goal, progress))]
pub fn solve_propagate<'py>(
    py: Python<'py>,
    core: Bound<'py, TreeCore>,
    planner: Bound<'py, PyAny>,
    problem: Bound<'py, NativeProblem>,
    world: Bound<'py, NativeWorld>,
    game: Bound<'py, PyAny>,
    running: Bound<'py, PyAny>,
    rng: Bound<'py, PyAny>,
    fetch: Bound<'py, PyAny>,
    same: Bound<'py, PyAny>,
    keep_all: bool,
    t_end: f64,
    features: bool,
    iterations: i64,
    nodes: Option<i64>,
    timed: Option<Bound<'py, PyAny>>,
    root: i32,
    score_from: i32,
    root_goal: bool,
    progress: Option<Bound<'py, PyAny>>,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>, Bound<'py, PyAny>)> {
    let kind = super::kind_of(&core, &planner)?;
    let p = problem.get();
    let ctrl_obj = p.controller.bind(py).clone();
    let ctrl = ctrl_obj.get();
    let prog_obj = p.program.bind(py).clone();
    let prog = &prog_obj.get().program;
    let g = GameSituation::from_py(&game)?;
    let mg = GameSituation::from_py(&game.call_method0("mirrored")?)?;
    let ruled = !game.is(&running);
    let exempt = p.exempting(&g);
    let gen = Rc::new(RefCell::new(gen_from_py(&rng)?));
    let callbacks = if ctrl.callback_part().is_some() {
        let (_, robots) = world.borrow_mut().state_parts(py)?;
        let ids: Vec<PyObject> = robots.keys().iter().map(|k| k.unbind()).collect();
        Some(Callbacks { game: game.clone(), gen: rng.clone(), ids: Rc::new(ids) })
    } else {
        None
    };
    let mut prop = NativeProp {
        py, p, ctrl, prog, world: world.borrow_mut(), game: g, mirrored: mg, ruled, exempt, gen: gen.clone(),
        keep_all, t_end, features, n0: core.borrow().s.len() as i32, callbacks, fetch, same, rec: Records::default(), in_world: None, parent: Picture::default(),
        child: Picture::default(), snap: Vec::new(), acts: Vec::new(), out: Vec::new(), sws: Vec::new(),
        contacts: Vec::new(), yielded: std::time::Instant::now(), yield_every: switch_interval(py)?,
    };
    let mut draw = SharedDraw(gen.clone());
    let budget = Budget { iterations, nodes, timed };
    let n = core.borrow().s.len() as i32;
    if root < 0 || root >= n {
        return Err(PyValueError::new_err(format!("root {root} not in a tree of {n} nodes")));
    }
    let r = search::search(&core, &kind, &mut prop, &mut draw, &budget, root, score_from.max(0), root_goal,
                           progress.as_ref());
    let state = *gen.borrow();
    gen_to_py(&rng, &state)?;
    let NativeProp { rec, world: w, n0, .. } = prop;
    drop(w);
    let Records { mut states, kept: kept_nodes, dropped, acts: rec_acts, recent: rec_recent, switches: rec_sws,
                  refused: rec_refused, expansions, rejected } = rec;
    // the states handed back are moved, not copied, into one object per node (a node both kept and among the
    // newest shares it): no second copy of each, and no heap of freed copies left behind by the solve
    let from = rec_recent.len().saturating_sub(RECENT);
    let mut handed: HashMap<i32, Py<NativeStates>> = HashMap::new();
    let kept = PyList::empty(py);
    for j in &kept_nodes {
        if dropped.contains(j) {
            continue;
        }
        if let Some(s) = states.remove(j) {
            let ns = Py::new(py, NativeStates { states: s })?;
            kept.append((*j, ns.clone_ref(py)))?;
            handed.insert(*j, ns);
        }
    }
    let recent = PyList::empty(py);
    for (j, a) in &rec_recent[from..] {
        let ns = match handed.get(j) {
            Some(ns) => ns.clone_ref(py),
            None => Py::new(py, NativeStates { states: states.remove(j).unwrap_or_default() })?,
        };
        recent.append((*j, ns, Py::new(py, ActionRow::of(a))?))?;
    }
    drop(states);
    // the Python tree holds no states of a node this solve made but the kept ones handed back above: only
    // older nodes' may need dropping (a list of every dropped node, ~95 % of them, was 1.5 MB of Python ints
    // for 50,000 nodes, left scattered among the records made with it)
    let dropped: Vec<i32> = dropped.into_iter().filter(|&i| i < n0).collect();
    let acts = PyList::empty(py);
    for (j, a) in &rec_acts {
        acts.append((*j, Py::new(py, ActionRow::of(a))?))?;
    }
    let sws = PyList::empty(py);
    let ctrl_ref: Py<NativeController> = ctrl_obj.clone().unbind();
    for (j, s) in rec_sws {
        let items = s.into_iter().map(|(k, sw)| (k as u32, sw)).collect();
        sws.append((j, Py::new(py, SwitchRow { ctrl: ctrl_ref.clone_ref(py), items })?))?;
    }
    let refused = PyList::empty(py);
    for ((rule, body), c) in &rec_refused {
        refused.append(((*rule, body.as_str()), *c))?;
    }
    let records = PyTuple::new(py, [
        kept.into_any().unbind(),
        PyList::new(py, dropped)?.into_any().unbind(),
        acts.into_any().unbind(),
        sws.into_any().unbind(),
        refused.into_any().unbind(),
        expansions.into_pyobject(py)?.into_any().unbind(),
        rejected.into_pyobject(py)?.into_any().unbind(),
        recent.into_any().unbind(),
    ])?;
    // an error (a tactic's, the goal's) comes out after the records of the nodes made before it are handed back
    let o = match r {
        Ok(o) => o,
        Err(e) => return Ok((py.None().into_bound(py), records, e.into_value(py).into_any().into_bound(py))),
    };
    let outcome = PyTuple::new(py, [
        o.goal_node.into_pyobject(py)?.into_any().unbind(),
        pyo3::types::PyBool::new(py, o.stuck).to_owned().into_any().unbind(),
        o.iterations.into_pyobject(py)?.into_any().unbind(),
        o.best.into_pyobject(py)?.into_any().unbind(),
        o.best_score.into_pyobject(py)?.into_any().unbind(),
        o.widen.into_pyobject(py)?.into_any().unbind(),
        o.deepen.into_pyobject(py)?.into_any().unbind(),
        o.duplicates.into_pyobject(py)?.into_any().unbind(),
    ])?;
    Ok((outcome.into_any(), records, py.None().into_bound(py)))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<NativeProblem>()?;
    m.add_class::<ActionRow>()?;
    m.add_class::<SwitchRow>()?;
    m.add_function(wrap_pyfunction!(solve_propagate, m)?)?;
    Ok(())
}
