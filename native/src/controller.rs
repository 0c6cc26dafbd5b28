//! `Controller.act` natively (runtime/stp/team.py's `act_loop`): every agent of a controller in one call - the
//! directors (plays, playbooks) first, then per robot in order the tactic's tick (natively, or the Python path
//! for an agent that is not native: a plugin part, a scripted path, a velocity profile), the game's rules outside
//! open play, the mirrored agents' actions turned back into the field frame, b_AND over our robots, the
//! switches. The generator is the run's numpy `Generator`: drawn natively, handed to numpy around each call back
//! into Python, so both cores consume the same stream.

use std::rc::Rc;
use std::sync::Arc;

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};

use crate::game::GameSituation;
use crate::picture::{Action, Ball, Picture, Robot};
use crate::pymath::{hypot, py_mod};
use crate::tactic::automaton::Tactic;
use crate::tactic::py::{action_from_py, action_to_py, new_env, picture_from_world, PyFrame,
                        switch_to_py, to_pyerr, ts_from_py, ts_to_py, NativeTactic};
use crate::tactic::automaton::SwitchRec;
use crate::tactic::value::{PyEnv, Rng, TErr, TState};

/// The world seen from the other side (`team.mirror_world`): rotated by 180 degrees about the centre spot.
pub fn mirror(p: &Picture) -> Picture {
    let pi = std::f64::consts::PI;
    let tau = 2.0 * pi;
    let robots = p.robots.iter().map(|r| Robot {
        x: -r.x, y: -r.y, theta: py_mod(r.theta + pi + pi, tau) - pi, vx: -r.vx, vy: -r.vy, ..*r
    }).collect();
    let b = p.ball;
    Picture { t: p.t, ball: Ball { x: -b.x, y: -b.y, vx: -b.vx, vy: -b.vy, z: b.z }, robots }
}

/// A scripted agent natively: `PathAgent` (waypoints at a speed, optionally looping) or `DrivesAgent` (a constant
/// field-frame velocity), as runtime/stp/team.py runs them, or the live planner's `ObstacleAgent` (crate::obstacle).
pub enum Script {
    Path { points: Vec<(f64, f64)>, speed: f64, looped: bool, tolerance: f64 },
    Drive { vx: f64, vy: f64 },
    Obstacle,
}

impl Script {
    /// A Python state as the native one (None: a velocity profile's 0, an obstacle's `obstacle::NO_STATE`).
    fn state_in(&self, st: &Bound<'_, PyAny>) -> PyResult<i64> {
        if st.is_none() {
            return Ok(if matches!(self, Script::Obstacle) { crate::obstacle::NO_STATE } else { 0 });
        }
        st.extract()
    }
}

const FIELD_STOP: Action =
    Action { vx: 0.0, vy: 0.0, w: 0.0, robot_frame: false, kick_speed: 0.0, chip: false, dribbler: false };

impl Script {
    /// The agent's tick for its robot `r` from state `i` (the waypoint index) -> (action, state, busy).
    pub fn tick(&self, r: &Robot, state: i64) -> Result<(Action, i64, bool), TErr> {
        match self {
            Script::Obstacle => crate::obstacle::tick(r, state),
            Script::Drive { vx, vy } => Ok((Action { vx: *vx, vy: *vy, ..FIELD_STOP }, state, true)),
            Script::Path { points, speed, looped, tolerance } => {
                let n = points.len() as i64;
                if state < 0 {
                    return Err(TErr::Msg(format!("a path's state is a waypoint index, not {state}")));
                }
                let mut i = state;
                while i < n {
                    let (tx, ty) = points[i as usize];
                    if hypot(tx - r.x, ty - r.y) > *tolerance {
                        break;
                    }
                    i += 1;
                    if i == n && *looped {
                        i = 0;
                        break;
                    }
                }
                if i >= n {
                    return Ok((FIELD_STOP, i, false));
                }
                let (tx, ty) = points[i as usize];
                let (dx, dy) = (tx - r.x, ty - r.y);
                let d = hypot(dx, dy);
                let v = crate::field::py_min(*speed, 2.0 * d);
                if d == 0.0 {
                    return Err(TErr::Py(pyo3::exceptions::PyZeroDivisionError::new_err("float division by zero")));
                }
                Ok((Action { vx: v * dx / d, vy: v * dy / d, ..FIELD_STOP }, i, true))
            }
        }
    }
}

/// An agent's state natively: a tactic's, or a scripted agent's waypoint index (a velocity profile's: 0, None in
/// Python).
#[derive(Clone, Debug)]
pub enum AgentState {
    Tactic(TState),
    Script(i64),
}

struct Slot {
    robot: PyObject,
    me: (u8, i64),
    ours: bool,
    mirrored: bool,
    obeys: bool,
    /// the agent's Python context (the controller's own for this slot)
    ctx: PyObject,
    /// the native automaton, and whether parts of it call back into Python
    native: Option<(Arc<Tactic>, bool)>,
    /// a scripted agent natively
    script: Option<Script>,
    /// the Python path: the agent's tick, and whether it returns (action, state, busy, switch)
    tick: PyObject,
    four: bool,
    why: Option<String>,
    /// the field and the robot's radius, for the game's rules natively (n3's rules::obey)
    field: crate::field::Field,
    radius: f64,
    /// the state this slot gave out last, and its native form: a run hands it back the next frame
    last: std::sync::Mutex<Option<(PyObject, TState)>>,
}

fn script_of(o: &Bound<'_, PyAny>) -> PyResult<Option<Script>> {
    if o.is_none() {
        return Ok(None);
    }
    let t = o.downcast::<PyTuple>()?;
    let tag: String = t.get_item(0)?.extract()?;
    Ok(Some(match tag.as_str() {
        "path" => Script::Path { points: t.get_item(1)?.extract()?, speed: t.get_item(2)?.extract()?,
                                 looped: t.get_item(3)?.extract()?, tolerance: t.get_item(4)?.extract()? },
        "drive" => Script::Drive { vx: t.get_item(1)?.extract()?, vy: t.get_item(2)?.extract()? },
        "obstacle" => Script::Obstacle,
        _ => return Err(pyo3::exceptions::PyValueError::new_err(format!("unknown script {tag:?}"))),
    }))
}

/// A controller's agents natively: built by runtime/native/controller.py from a Python `Controller`.
#[pyclass(frozen, module = "runtime._native")]
pub struct NativeController {
    slots: Vec<Slot>,
    directors: Option<PyObject>,
    obey: PyObject,
    mirror_world: PyObject,
    running: PyObject,
    /// the last game situation object seen and its native form (plain, mirrored)
    games: std::sync::Mutex<[Option<(PyObject, GameSituation)>; 2]>,
}

impl NativeController {
    /// The game situation of the picture (or its mirrored one), read once per situation object: a world keeps
    /// its situation object frame after frame.
    fn game_of(&self, g: &Bound<'_, PyAny>, mirrored: bool) -> PyResult<GameSituation> {
        let Ok(mut cache) = self.games.try_lock() else {
            return if mirrored { GameSituation::from_py(&g.call_method0("mirrored")?) } else { GameSituation::from_py(g) };
        };
        let k = mirrored as usize;
        if let Some((o, sit)) = &cache[k] {
            if o.bind(g.py()).is(g) {
                return Ok(sit.clone());
            }
        }
        let sit = if mirrored { GameSituation::from_py(&g.call_method0("mirrored")?)? } else { GameSituation::from_py(g)? };
        cache[k] = Some((g.clone().unbind(), sit.clone()));
        Ok(sit)
    }
}

#[pymethods]
impl NativeController {
    /// `slots`: per agent a dict (robot, ours, mirrored, obeys, ctx, native: NativeTactic or None, tick,
    /// four, why); `directors(world, states, rng, switches) -> states` or None; `obey(ctx, action)`,
    /// `mirror_world(world)`, `running` (the open-play situation).
    #[new]
    #[pyo3(signature = (slots, directors, obey, mirror_world, running, callbacks = false))]
    fn new(slots: &Bound<'_, PyAny>, directors: &Bound<'_, PyAny>, obey: &Bound<'_, PyAny>,
           mirror_world: &Bound<'_, PyAny>, running: &Bound<'_, PyAny>, callbacks: bool) -> PyResult<Self> {
        let mut out = Vec::new();
        for s in slots.try_iter()? {
            let s = s?;
            let robot = s.get_item("robot")?;
            let (team, id): (String, i64) = robot.extract()?;
            let nt = s.get_item("native")?;
            let mut why: Option<String> = s.get_item("why")?.extract()?;
            let native = if nt.is_none() {
                None
            } else {
                let nt = nt.downcast::<NativeTactic>()?.get();
                let part = nt.tactic.python_part();
                match part {
                    Some(p) if !callbacks => {
                        why = Some(p);
                        None
                    }
                    p => Some((nt.tactic.clone(), p.is_some())),
                }
            };
            out.push(Slot {
                robot: robot.unbind(), me: (crate::tactic::py::team_of(&team)?, id), ours: s.get_item("ours")?.extract()?,
                mirrored: s.get_item("mirrored")?.extract()?, obeys: s.get_item("obeys")?.extract()?,
                ctx: s.get_item("ctx")?.unbind(), native, script: script_of(&s.get_item("script")?)?,
                tick: s.get_item("tick")?.unbind(),
                four: s.get_item("four")?.extract()?, why,
                field: crate::field::Field::from_py(&s.get_item("field")?)?, radius: s.get_item("radius")?.extract()?,
                last: std::sync::Mutex::new(None),
            });
        }
        Ok(NativeController {
            slots: out,
            directors: if directors.is_none() { None } else { Some(directors.clone().unbind()) },
            obey: obey.clone().unbind(), mirror_world: mirror_world.clone().unbind(), running: running.clone().unbind(),
            games: std::sync::Mutex::new([None, None]),
        })
    }

    /// Per agent: None when it runs natively, else why it takes the Python path.
    fn python_reasons(&self) -> Vec<Option<String>> {
        self.slots.iter().map(|s| if s.native.is_some() || s.script.is_some() { None } else {
            Some(s.why.clone().unwrap_or_else(|| "not a tactic agent".into()))
        }).collect()
    }

    /// Per agent: the first part of its native tactic called back into Python (a plugin skill, an expression
    /// calling a plugin function, a normal draw), None when nothing is (or the agent is not native).
    fn python_callbacks(&self) -> Vec<Option<String>> {
        self.slots.iter().map(|s| match &s.native {
            Some((t, true)) => Some(t.python_part().unwrap_or_else(|| "a part runs in Python".into())),
            _ => None,
        }).collect()
    }

    /// `Controller.act(world, states, rng)` -> (actions by robot, next states, b_AND, switches).
    fn act(&self, py: Python<'_>, world: &Bound<'_, PyAny>, states: &Bound<'_, PyAny>, rng: &Bound<'_, PyAny>
    ) -> PyResult<(PyObject, PyObject, bool, PyObject)> {
        let switches = PyList::empty(py);
        let mut states = states.clone();
        if let Some(d) = &self.directors {
            states = d.bind(py).call1((world, &states, rng, &switches))?;
        }
        let states = states.downcast::<PyTuple>()?.clone();
        if states.len() != self.slots.len() {
            return Err(pyo3::exceptions::PyValueError::new_err(format!(
                "{} states for {} agents", states.len(), self.slots.len())));
        }
        let pic = picture_from_world(world)?;
        let wgame = world.getattr("game")?;
        let ruled = !wgame.is(self.running.bind(py));
        let game = self.game_of(&wgame, false)?;
        let any_mirrored = self.slots.iter().any(|s| s.mirrored);
        // the mirrored picture natively; Python's mirrored world only for agents with Python parts
        let py_mirrored = self.slots.iter().any(|s| s.mirrored && s.script.is_none()
                                                 && s.native.as_ref().map_or(true, |n| n.1));
        let mworld = if py_mirrored { Some(self.mirror_world.bind(py).call1((world,))?) } else { None };
        let (mpic, mgame) = if any_mirrored {
            (mirror(&pic), self.game_of(&wgame, true)?)
        } else {
            (Picture::default(), GameSituation::default())
        };
        let memo = PyDict::new(py);
        let memo_m = PyDict::new(py);
        let actions = PyDict::new(py);
        let mut new: Vec<PyObject> = Vec::with_capacity(self.slots.len());
        let mut busy_all = true;
        let mut g = Rng::of(rng);
        let result = (|| -> PyResult<()> {
            for (k, s) in self.slots.iter().enumerate() {
                let st = states.get_item(k)?;
                if pic.find(s.me.0, s.me.1 as u8).is_none() || !(0..256).contains(&s.me.1) {
                    new.push(st.unbind());
                    continue;
                }
                let (p, gm) = if s.mirrored { (&mpic, &mgame) } else { (&pic, &game) };
                let ctx = s.ctx.bind(py);
                let python_ctx = s.script.is_none() && s.native.as_ref().map_or(true, |n| n.1);
                if python_ctx {
                    let w = if s.mirrored { mworld.as_ref().expect("mirrored world") } else { world };
                    ctx.setattr("world", w)?;
                    ctx.setattr("memo_world", w)?;
                    ctx.setattr("memo", if s.mirrored { &memo_m } else { &memo })?;
                }
                let scripted = match &s.script {
                    Some(sc) => {
                        let i = sc.state_in(&st)?;
                        let idx = p.find(s.me.0, s.me.1 as u8).expect("the robot is in the picture");
                        let (a, i, busy) = sc.tick(&p.robots[idx], i).map_err(|e| to_pyerr(py, e))?;
                        let s_py = if matches!(sc, Script::Drive { .. }) { py.None() } else { i.into_pyobject(py)?.into_any().unbind() };
                        Some((a, None, s_py, busy, None))
                    }
                    None => None,
                };
                let (mut a, orig, s_py, busy, sw): (Action, Option<PyObject>, PyObject, bool, Option<PyObject>) = if let Some(x) = scripted { x } else { match &s.native {
                    Some((t, callbacks)) => {
                        // (try_lock: another thread inside this slot - never wait for it while holding the GIL)
                        let mut last = s.last.try_lock().ok();
                        let ts = match last.as_deref() {
                            Some(Some((o, ts))) if o.bind(py).is(&st) => ts.clone(),
                            _ => ts_from_py(t, &st)?,
                        };
                        let pyenv = if *callbacks { Some(PyEnv::of(ctx.clone())) } else { None };
                        let mut env = new_env(p, gm, s.me, std::mem::replace(&mut g, Rng { state: None, src: None }), pyenv);
                        let out = t.tick(&mut env, &ts, true);
                        g = env.rng;
                        let (a, nts, sw) = out.map_err(|e| to_pyerr(py, e))?;
                        let sw = match sw {
                            Some(x) => Some(switch_to_py(py, &s.robot, &x)?),
                            None => None,
                        };
                        let out = ts_to_py(py, t, &nts)?;
                        let busy = nts.busy;
                        if let Some(l) = last.as_deref_mut() {
                            *l = Some((out.clone_ref(py), nts));
                        }
                        (a, None, out, busy, sw)
                    }
                    None => {
                        g.python().map_err(|e| to_pyerr(py, e))?; // numpy's generator up to date for Python's tick
                        let out = s.tick.bind(py).call1((ctx, &st, rng))?;
                        let out = out.downcast::<PyTuple>()?;
                        let a_obj = out.get_item(0)?;
                        let a = action_from_py(&a_obj)?;
                        let s_new = out.get_item(1)?;
                        let (busy, sw) = if s.four {
                            (out.get_item(2)?.extract::<bool>()?, out.get_item(3)?)
                        } else {
                            (s_new.get_item(4)?.extract::<bool>()?, out.get_item(2)?)
                        };
                        (a, Some(a_obj.unbind()), s_new.unbind(), busy, if sw.is_none() { None } else { Some(sw.unbind()) })
                    }
                } };
                let mut a_py = match orig {
                    Some(o) => o,
                    None => action_to_py(py, &a)?,
                };
                if ruled && s.obeys {
                    if s.native.is_some() {
                        // `obey_rules(ctx, a)`: rules.obey with no keeper or kicker named, the spec's radius
                        let me = p.find(s.me.0, s.me.1 as u8).expect("the robot is in the picture");
                        let b = crate::rules::obey(gm, p, &s.field, me, a, None, None, s.radius, crate::rules::MARGIN);
                        if b != a {
                            a = b;
                            a_py = action_to_py(py, &a)?;
                        }
                    } else {
                        a_py = self.obey.bind(py).call1((ctx, a_py))?.unbind();
                        a = action_from_py(a_py.bind(py))?;
                    }
                }
                if s.mirrored && !a.robot_frame {
                    a.vx = -a.vx;
                    a.vy = -a.vy;
                    a_py = action_to_py(py, &a)?;
                }
                actions.set_item(s.robot.bind(py), a_py)?;
                new.push(s_py);
                if s.ours && !busy {
                    busy_all = false;
                }
                if let Some(sw) = sw {
                    switches.append(sw)?;
                }
            }
            Ok(())
        })();
        g.finish()?;
        result?;
        Ok((actions.into_any().unbind(), PyTuple::new(py, new)?.into_any().unbind(), busy_all,
            switches.into_any().unbind()))
    }

    /// The tactic states natively (every agent native).
    fn states_in(&self, states: &Bound<'_, PyTuple>) -> PyResult<NativeStates> {
        let mut out = Vec::with_capacity(self.slots.len());
        for (s, st) in self.slots.iter().zip(states.iter()) {
            if let Some(sc) = &s.script {
                out.push(AgentState::Script(sc.state_in(&st)?));
                continue;
            }
            let Some((t, _)) = &s.native else {
                return Err(pyo3::exceptions::PyValueError::new_err("an agent is not native"));
            };
            out.push(AgentState::Tactic(ts_from_py(t, &st)?));
        }
        Ok(NativeStates { states: out })
    }

    /// The tactic states as Python's tuple.
    fn states_out(&self, py: Python<'_>, states: &NativeStates) -> PyResult<PyObject> {
        let mut out = Vec::with_capacity(states.states.len());
        for (s, ts) in self.slots.iter().zip(&states.states) {
            out.push(match (&s.script, &s.native, ts) {
                (Some(Script::Drive { .. }), _, _) => py.None(),
                (Some(Script::Obstacle), _, AgentState::Script(crate::obstacle::NO_STATE)) => py.None(),
                (Some(_), _, AgentState::Script(i)) => i.into_pyobject(py)?.into_any().unbind(),
                (None, Some((t, _)), AgentState::Tactic(ts)) => ts_to_py(py, t, ts)?,
                _ => return Err(pyo3::exceptions::PyValueError::new_err("an agent's state is not its kind's")),
            });
        }
        Ok(PyTuple::new(py, out)?.into_any().unbind())
    }

    /// Why `expand` (and the native propagator) cannot run (None: it can; parts called back into Python are
    /// called back there too).
    fn expand_refusal(&self) -> Option<String> {
        if self.directors.is_some() {
            return Some("a director (play or playbook) chooses the tactics in Python".into());
        }
        self.python_agent()
    }

    /// One planner expansion in one call: restore `snap` into the native world `world`, act over its picture
    /// with `states` under the situation `game` (the world's; `running`: whether it is open play's object),
    /// step by `dt`; the generator `rng` drawn natively (touched only when something draws). -> (next states,
    /// b_AND, switches as Python's Switch list, the world's contacts this step).
    #[pyo3(signature = (world, snap, states, game, dt, rng))]
    fn expand(&self, py: Python<'_>, world: &Bound<'_, crate::world::py::NativeWorld>, snap: &[u8],
              states: &NativeStates, game: &Bound<'_, PyAny>, dt: f64, rng: &Bound<'_, PyAny>
    ) -> PyResult<(NativeStates, bool, PyObject, usize)> {
        if let Some(why) = self.expand_refusal() {
            return Err(pyo3::exceptions::PyValueError::new_err(format!("no native expansion: {why}")));
        }
        let ruled = !game.is(self.running.bind(py));
        let g = self.game_of(game, false)?;
        let mg = if self.slots.iter().any(|s| s.mirrored) { self.game_of(game, true)? } else { GameSituation::default() };
        let rules = Rules { game: &g, mirrored: &mg, ruled };
        let mut w = world.borrow_mut();
        w.world.restore(snap).map_err(pyo3::exceptions::PyValueError::new_err)?;
        let mut pic = Picture::default();
        w.world.picture(&mut pic);
        // the world as Python's `SimWorld.state()` has it, for the parts called back into Python
        let frame = if self.callback_part().is_some() {
            let (ball, robots) = w.state_parts(py)?;
            let pw = python_world(py, w.world.t, &ball, &robots, game)?;
            Some(std::rc::Rc::new(PyFrame::of_world(&pw, self.mirror_world.bind(py))))
        } else {
            None
        };
        let mut lazy = Rng::of(rng);
        let mut acts = Vec::new();
        let mut out = Vec::new();
        let mut sws = Vec::new();
        // the generator is read only if a tick draws (Rng loads it on the first draw)
        let r = self.act_native(&pic, &rules, &states.states, &mut lazy, frame.as_ref(), &mut acts, &mut out,
                                &mut sws);
        let busy = r.map_err(|e| to_pyerr(py, e))?;
        lazy.finish()?;
        let n = w.world.step(&acts, dt).map_err(|e| pyo3::exceptions::PyValueError::new_err(format!("{e:?}")))?.len();
        let switches = PyList::empty(py);
        for (k, sw) in &sws {
            switches.append(switch_to_py(py, &self.slots[*k].robot, sw)?)?;
        }
        Ok((NativeStates { states: out }, busy, switches.into_any().unbind(), n))
    }
}

/// Every agent's tactic state natively, between expansions (no Python object per robot).
#[pyclass(module = "runtime._native")]
pub struct NativeStates {
    pub states: Vec<AgentState>,
}

#[pymethods]
impl NativeStates {
    /// Bytes held (the object, its agents' states and their nested tactics' states; shared samples and
    /// memories not counted), for `sys.getsizeof` (mem's memory accounting, issue 25).
    fn __sizeof__(&self) -> usize {
        use crate::tactic::value::Vars;
        fn nested(ts: &TState) -> usize {
            match &ts.vars {
                Vars::Child(c) => std::mem::size_of::<TState>() + nested(c),
                _ => 0,
            }
        }
        let inner: usize = self.states.iter().map(|s| match s {
            AgentState::Tactic(ts) => nested(ts),
            AgentState::Script(_) => 0,
        }).sum();
        std::mem::size_of::<Self>() + 16 + self.states.capacity() * std::mem::size_of::<AgentState>() + inner
    }
}

/// The situation pair an expansion acts under: (plain, mirrored), and whether the game's rules apply.
pub struct Rules<'a> {
    pub game: &'a GameSituation,
    pub mirrored: &'a GameSituation,
    pub ruled: bool,
}

impl NativeController {
    /// Agent k's state switch as Python's Switch (for the native propagator's records).
    pub fn switch_py(&self, py: Python<'_>, k: usize, sw: &SwitchRec) -> PyResult<PyObject> {
        switch_to_py(py, &self.slots[k].robot, sw)
    }

    /// Why the controller cannot act natively (an agent on the Python path: its whole tick is Python's).
    pub fn python_agent(&self) -> Option<String> {
        self.slots.iter().find_map(|s| match &s.native {
            _ if s.script.is_some() => None,
            Some(_) => None,
            None => Some(s.why.clone().unwrap_or_else(|| "not a tactic agent".into())),
        })
    }

    /// The frame the parts called back into Python see: Python's world made from `pic` at `t` (`ids`: the
    /// world's robot ids in the picture's order) under the situation object `game`, on the first call back.
    pub fn frame_of<'py>(&self, py: Python<'py>, t: f64, pic: &Picture, ids: &Rc<Vec<PyObject>>,
                         game: &Bound<'py, PyAny>) -> PyFrame<'py> {
        PyFrame::of_picture(py, t, pic, ids.clone(), game, self.mirror_world.bind(py))
    }

    /// The first part of a native agent's tactic called back into Python (None: the controller acts without
    /// Python).
    pub fn callback_part(&self) -> Option<String> {
        self.slots.iter().find_map(|s| match &s.native {
            Some((t, true)) if s.script.is_none() => {
                Some(t.python_part().unwrap_or_else(|| "a part runs in Python".into()))
            }
            _ => None,
        })
    }

    /// `act` natively over a picture: the next states into `out`, the actions in the picture's robot order into
    /// `acts` (STOP for a robot no agent drives), the switches (agent index, switch); -> b_AND. Every agent must
    /// be native (`python_agent()` is None); the parts called back into Python see `frame`'s world of `pic`
    /// (required when `callback_part()` is some; made on the first call back) in their agent's context, as
    /// `act_loop` sets it, and draw from `rng`'s Python generator. Directors are not run here (a controller
    /// with directors is refused by `expand_refusal`).
    #[allow(clippy::too_many_arguments)]
    pub fn act_native<'py>(&self, pic: &Picture, rules: &Rules<'_>, states: &[AgentState], rng: &mut Rng<'py>,
                           frame: Option<&Rc<PyFrame<'py>>>, acts: &mut Vec<Action>, out: &mut Vec<AgentState>,
                           switches: &mut Vec<(usize, SwitchRec)>
    ) -> Result<bool, crate::tactic::value::TErr> {
        if states.len() != self.slots.len() {
            return Err(TErr::Msg(format!("{} states for {} agents", states.len(), self.slots.len())));
        }
        acts.clear();
        acts.resize(pic.robots.len(), Action::STOP);
        out.clear();
        let mpic = if self.slots.iter().any(|s| s.mirrored) { Some(mirror(pic)) } else { None };
        let mut busy_all = true;
        for (k, s) in self.slots.iter().enumerate() {
            let ts = &states[k];
            let Some(idx) = pic.find(s.me.0, s.me.1 as u8).filter(|_| (0..256).contains(&s.me.1)) else {
                out.push(ts.clone());
                continue;
            };
            if let (Some(sc), AgentState::Script(i)) = (&s.script, ts) {
                let (a, i, busy) = sc.tick(&pic.robots[idx], *i)?;
                acts[idx] = a;
                if s.ours && !busy {
                    busy_all = false;
                }
                out.push(AgentState::Script(i));
                continue;
            }
            let (Some((t, callbacks)), AgentState::Tactic(ts)) = (&s.native, ts) else {
                return Err(crate::tactic::value::TErr::Msg("an agent is not native".into()));
            };
            let Some(p) = (if s.mirrored { mpic.as_ref() } else { Some(pic) }) else {
                return Err(TErr::Msg("no mirrored picture".into()));
            };
            let gm = if s.mirrored { rules.mirrored } else { rules.game };
            let pyenv = if *callbacks {
                let Some(f) = frame else {
                    return Err(TErr::Msg(format!("{}: called back into Python, and this native run has no Python \
                                                  world (use the Python core)", t.python_part().unwrap_or_default())));
                };
                // the context's world is set on its first call back (Python's world made then, once per frame)
                Some(PyEnv { ctx: s.ctx.bind(f.py()).clone(), frame: Some((f.clone(), s.mirrored)),
                             synced: std::cell::Cell::new(false) })
            } else {
                None
            };
            let mut env = new_env(p, gm, s.me, std::mem::replace(rng, Rng { state: None, src: None }), pyenv);
            let r = t.tick(&mut env, ts, true);
            *rng = env.rng;
            let (mut a, nts, sw) = r?;
            if rules.ruled && s.obeys {
                a = crate::rules::obey(gm, p, &s.field, idx, a, None, None, s.radius, crate::rules::MARGIN);
            }
            if s.mirrored && !a.robot_frame {
                a.vx = -a.vx;
                a.vy = -a.vy;
            }
            acts[idx] = a;
            if s.ours && !nts.busy {
                busy_all = false;
            }
            out.push(AgentState::Tactic(nts));
            if let Some(sw) = sw {
                switches.push((k, sw));
            }
        }
        Ok(busy_all)
    }
}


/// Python's `WorldState` as `SimWorld.state()` makes it: `world_state(t, ball, MappingProxyType(robots), game)`
/// (runtime/world/types.py), from the native world's `state_parts`.
pub fn python_world<'py>(py: Python<'py>, t: f64, ball: &Bound<'py, PyAny>, robots: &Bound<'py, PyDict>,
                         game: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    static MAKE: pyo3::sync::GILOnceCell<(PyObject, PyObject)> = pyo3::sync::GILOnceCell::new();
    let (make, proxy) = MAKE.get_or_try_init(py, || -> PyResult<_> {
        Ok((py.import("runtime.world.types")?.getattr("world_state")?.unbind(),
            py.import("types")?.getattr("MappingProxyType")?.unbind()))
    })?;
    make.bind(py).call1((t, ball, proxy.bind(py).call1((robots,))?, game))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<NativeStates>()?;
    m.add_class::<NativeController>()?;
    Ok(())
}
