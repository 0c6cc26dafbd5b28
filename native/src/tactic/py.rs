//! The tactic automaton's border with Python: values and tactic states both ways (exactly the tuples Python
//! makes, so trees, digests and the live planner hold either), the generator's state both ways, calls back into
//! Python for what is not native (a closure of runtime/stp/closures.py, a plugin skill, a sampler), and
//! `NativeTactic`, a tactic built from the description runtime/native/tactics.py makes of a `BoundTactic`.

use std::sync::Arc;

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::sync::GILOnceCell;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use pyo3::IntoPyObjectExt;

use super::automaton::{Arg, Body, Clause, Kind, Let, LetValue, Sampler, SkillOp, State, SwitchRec, Tactic, E};
use super::draw::GenState;
use super::value::{Const, Env, Expr, Outcome, PyEnv, PyObj, Rng, TErr, TState, Value, Vars};
use crate::game::GameSituation;
use crate::picture::{Action, Ball, Picture, Robot};

/// Python's classes and names the border uses, imported once.
pub struct Names {
    pub robot_id: PyObject,
    pub tactic_state: PyObject,
    pub robot_action: PyObject,
    pub switch: PyObject,
    pub eval_error: PyObject,
    pub tuple_new: PyObject,
    pub field: Py<PyString>,
    pub robot: Py<PyString>,
    pub blue: Py<PyString>,
    pub yellow: Py<PyString>,
}

static NAMES: GILOnceCell<Names> = GILOnceCell::new();

pub fn names(py: Python<'_>) -> PyResult<&Names> {
    NAMES.get_or_try_init(py, || {
        let types = py.import("runtime.world.types")?;
        let tactics = py.import("runtime.stp.tactics")?;
        let closures = py.import("runtime.stp.closures")?;
        let builtins = py.import("builtins")?;
        Ok(Names {
            robot_id: types.getattr("RobotId")?.unbind(),
            robot_action: types.getattr("RobotAction")?.unbind(),
            tactic_state: tactics.getattr("TacticState")?.unbind(),
            switch: tactics.getattr("Switch")?.unbind(),
            eval_error: closures.getattr("EvaluationError")?.unbind(),
            tuple_new: builtins.getattr("tuple")?.getattr("__new__")?.unbind(),
            field: PyString::intern(py, "field").unbind(),
            robot: PyString::intern(py, "robot").unbind(),
            blue: PyString::intern(py, "blue").unbind(),
            yellow: PyString::intern(py, "yellow").unbind(),
        })
    })
}

/// A tick's error as Python's exception (`EvaluationError` for the automaton's own messages).
pub fn to_pyerr(py: Python<'_>, e: TErr) -> PyErr {
    match e {
        TErr::Py(e) => e,
        TErr::Msg(m) => match names(py) {
            Ok(n) => match n.eval_error.bind(py).call1((m,)) {
                Ok(exc) => PyErr::from_value(exc),
                Err(e) => e,
            },
            Err(e) => e,
        },
    }
}

pub fn team_of(s: &str) -> PyResult<u8> {
    match s {
        "blue" => Ok(0),
        "yellow" => Ok(1),
        _ => Err(PyValueError::new_err(format!("unknown team {s:?}: blue or yellow"))),
    }
}

// ---- values

pub fn value_from_py(o: &Bound<'_, PyAny>) -> PyResult<Value> {
    let py = o.py();
    if o.is_none() {
        return Ok(Value::None);
    }
    if let Ok(b) = o.downcast_exact::<PyBool>() {
        return Ok(Value::Bool(b.is_true()));
    }
    if let Ok(f) = o.downcast_exact::<PyFloat>() {
        return Ok(Value::Num(f.value()));
    }
    if o.is_exact_instance_of::<PyInt>() {
        if let Ok(i) = o.extract::<i64>() {
            return Ok(Value::Int(i));
        }
    }
    if let Ok(t) = o.downcast_exact::<PyTuple>() {
        if t.len() == 2 {
            let (a, b) = (t.get_item(0)?, t.get_item(1)?);
            if let (Ok(x), Ok(y)) = (a.downcast_exact::<PyFloat>(), b.downcast_exact::<PyFloat>()) {
                return Ok(Value::Point(x.value(), y.value()));
            }
        }
    } else if o.get_type().is(names(py)?.robot_id.bind(py)) {
        let team: String = o.get_item(0)?.extract()?;
        let id = o.get_item(1)?;
        if id.is_exact_instance_of::<PyInt>() {
            return Ok(Value::Robot(team_of(&team)?, id.extract()?));
        }
    }
    Ok(Value::Obj(Arc::new(PyObj(o.clone().unbind()))))
}

pub fn value_to_py(py: Python<'_>, v: &Value) -> PyResult<PyObject> {
    Ok(match v {
        Value::None => py.None(),
        Value::Bool(b) => b.into_py_any(py)?,
        Value::Num(x) => x.into_py_any(py)?,
        Value::Int(i) => i.into_py_any(py)?,
        Value::Point(x, y) => (*x, *y).into_py_any(py)?,
        Value::Robot(t, i) => robot_to_py(py, *t, *i)?,
        Value::Region(r) => return Err(PyValueError::new_err(format!("the native region {r:?} has no Python form"))),
        Value::Obj(o) => o.0.clone_ref(py),
    })
}

pub fn robot_to_py(py: Python<'_>, team: u8, id: i64) -> PyResult<PyObject> {
    let n = names(py)?;
    let team = if team == 0 { n.blue.clone_ref(py) } else { n.yellow.clone_ref(py) };
    let args = PyTuple::new(py, [team.into_any(), id.into_py_any(py)?])?;
    Ok(n.tuple_new.bind(py).call1((n.robot_id.bind(py), args))?.unbind())
}

fn values_to_py(py: Python<'_>, vs: &[Value]) -> PyResult<PyObject> {
    let items = vs.iter().map(|v| value_to_py(py, v)).collect::<PyResult<Vec<_>>>()?;
    Ok(PyTuple::new(py, items)?.into_any().unbind())
}

fn values_from_py(o: &Bound<'_, PyAny>) -> PyResult<Vec<Value>> {
    o.downcast::<PyTuple>()?.iter().map(|x| value_from_py(&x)).collect()
}

// ---- actions and pictures

/// A `RobotAction` (a named tuple): made as `tuple.__new__(RobotAction, items)` makes it - the type's own
/// `tp_alloc` for 7 items, then the items - without the temporary tuple and the call through `tuple.__new__`
/// (a solve hands back thousands of these; the call was ~3,600 instructions of each).
pub fn action_to_py(py: Python<'_>, a: &Action) -> PyResult<PyObject> {
    let n = names(py)?;
    let frame = if a.robot_frame { n.robot.clone_ref(py) } else { n.field.clone_ref(py) };
    let items = [a.vx.into_py_any(py)?, a.vy.into_py_any(py)?, a.w.into_py_any(py)?, frame.into_any(),
                 a.kick_speed.into_py_any(py)?, a.chip.into_py_any(py)?, a.dribbler.into_py_any(py)?];
    let tp = n.robot_action.bind(py).as_ptr() as *mut pyo3::ffi::PyTypeObject;
    // SAFETY: RobotAction is a type (a tuple subclass: its tp_alloc makes a GC-tracked tuple of n NULL items,
    // which PyTuple_SetItem fills, each item's reference moved in), under the GIL
    unsafe {
        let slot = pyo3::ffi::PyType_GetSlot(tp, pyo3::ffi::Py_tp_alloc);
        if slot.is_null() || pyo3::ffi::PyType_IsSubtype(tp, std::ptr::addr_of_mut!(pyo3::ffi::PyTuple_Type)) == 0 {
            let t = PyTuple::new(py, items)?;
            return Ok(n.tuple_new.bind(py).call1((n.robot_action.bind(py), t))?.unbind());
        }
        let alloc: pyo3::ffi::allocfunc = std::mem::transmute(slot);
        let obj = alloc(tp, items.len() as pyo3::ffi::Py_ssize_t);
        if obj.is_null() {
            return Err(PyErr::fetch(py));
        }
        let obj = PyObject::from_owned_ptr(py, obj);
        for (i, it) in items.into_iter().enumerate() {
            if pyo3::ffi::PyTuple_SetItem(obj.as_ptr(), i as pyo3::ffi::Py_ssize_t, it.into_ptr()) != 0 {
                return Err(PyErr::fetch(py));
            }
        }
        Ok(obj)
    }
}

pub fn action_from_py(o: &Bound<'_, PyAny>) -> PyResult<Action> {
    let (vx, vy, w, frame, kick_speed, chip, dribbler): (f64, f64, f64, String, f64, bool, bool) = o.extract()?;
    Ok(Action { vx, vy, w, robot_frame: frame == "robot", kick_speed, chip, dribbler })
}

/// A `WorldState` as a native picture (robots in the world's order).
pub fn picture_from_world(world: &Bound<'_, PyAny>) -> PyResult<Picture> {
    let t: f64 = world.getattr("t")?.extract()?;
    let (x, y, vx, vy, z): (f64, f64, f64, f64, f64) = world.getattr("ball")?.extract()?;
    let robots_obj = world.getattr("robots")?;
    let mut robots = Vec::new();
    for item in robots_obj.call_method0("items")?.try_iter()? {
        let (k, r) = item?.extract::<(Bound<'_, PyAny>, Bound<'_, PyAny>)>()?;
        let (team, id): (String, u8) = k.extract()?;
        let (x, y, theta, vx, vy, w, has_ball): (f64, f64, f64, f64, f64, f64, bool) = r.extract()?;
        robots.push(Robot { team: team_of(&team)?, id, x, y, theta, vx, vy, w, has_ball });
    }
    Ok(Picture { t, ball: Ball { x, y, vx, vy, z }, robots })
}

// ---- the generator

/// The generator's state through numpy's `bit_generator.state` dicts (the documented way; slow).
fn gen_from_dict(rng: &Bound<'_, PyAny>) -> PyResult<GenState> {
    let st = rng.getattr("bit_generator")?.getattr("state")?;
    let name: String = st.get_item("bit_generator")?.extract()?;
    if name != "PCG64" {
        return Err(PyValueError::new_err(format!(
            "the native core draws from numpy's PCG64, not {name}: make the generator with numpy.random.default_rng")));
    }
    let inner = st.get_item("state")?;
    Ok(GenState::new(inner.get_item("state")?.extract()?, inner.get_item("inc")?.extract()?,
                     st.get_item("has_uint32")?.extract::<i64>()? != 0, st.get_item("uinteger")?.extract::<u64>()? as u32))
}

fn gen_to_dict(rng: &Bound<'_, PyAny>, g: &GenState) -> PyResult<()> {
    let py = rng.py();
    let inner = PyDict::new(py);
    inner.set_item("state", g.pcg.state)?;
    inner.set_item("inc", g.pcg.inc)?;
    let st = PyDict::new(py);
    st.set_item("bit_generator", "PCG64")?;
    st.set_item("state", inner)?;
    st.set_item("has_uint32", g.has_uint32 as i64)?;
    st.set_item("uinteger", g.uinteger as u64)?;
    rng.getattr("bit_generator")?.setattr("state", st)
}

/// numpy's `pcg64_state` in memory (`bit_generator.ctypes.state_address`): a pointer to the 128-bit state and
/// increment, the buffered flag and half-word. `emulated`: numpy built with its two-u64 128-bit numbers.
#[derive(Clone, Copy)]
struct RawGen {
    addr: usize,
    emulated: bool,
}

impl RawGen {
    fn u128_at(p: *const u8, emulated: bool) -> u128 {
        // SAFETY: `p` points into numpy's live pcg64_random_t (checked against the state dict when first seen)
        let b = unsafe { std::slice::from_raw_parts(p, 16) };
        let (lo, hi) = (u64::from_le_bytes(b[..8].try_into().unwrap()), u64::from_le_bytes(b[8..].try_into().unwrap()));
        if emulated { ((lo as u128) << 64) | hi as u128 } else { ((hi as u128) << 64) | lo as u128 }
    }

    fn read(&self) -> GenState {
        // SAFETY: as above; the layout is numpy's pcg64_state {pcg64_random_t *pcg_state; int has_uint32;
        // uint32_t uinteger}
        unsafe {
            let base = self.addr as *const u8;
            let pcg = *(base as *const *const u8);
            let has = *(base.add(8) as *const i32);
            let uint = *(base.add(12) as *const u32);
            GenState::new(Self::u128_at(pcg, self.emulated), Self::u128_at(pcg.add(16), self.emulated), has != 0, uint)
        }
    }

    fn write(&self, g: &GenState) {
        let put = |p: *mut u8, v: u128| {
            let (hi, lo) = ((v >> 64) as u64, v as u64);
            let (first, second) = if self.emulated { (hi, lo) } else { (lo, hi) };
            // SAFETY: as in read
            unsafe {
                std::ptr::copy_nonoverlapping(first.to_le_bytes().as_ptr(), p, 8);
                std::ptr::copy_nonoverlapping(second.to_le_bytes().as_ptr(), p.add(8), 8);
            }
        };
        // SAFETY: as in read
        unsafe {
            let base = self.addr as *mut u8;
            let pcg = *(base as *const *mut u8);
            put(pcg, g.pcg.state);
            put(pcg.add(16), g.pcg.inc);
            *(base.add(8) as *mut i32) = g.has_uint32 as i32;
            *(base.add(12) as *mut u32) = g.uinteger;
        }
    }
}

/// The last bit generator seen, its raw state (None: read through the dicts) - a run draws from one generator.
static RAW: std::sync::Mutex<Option<(usize, Py<PyAny>, Option<RawGen>)>> = std::sync::Mutex::new(None);

fn raw_of(rng: &Bound<'_, PyAny>) -> PyResult<Option<RawGen>> {
    let bg = rng.getattr("bit_generator")?;
    let key = bg.as_ptr() as usize;
    let Ok(mut cache) = RAW.try_lock() else {
        return Ok(None); // another thread is in here: the dicts, without waiting while holding the GIL
    };
    if let Some((k, obj, raw)) = cache.as_ref() {
        if *k == key && obj.bind(rng.py()).is(&bg) {
            return Ok(*raw);
        }
    }
    // first sight: find numpy's layout by reading the state both ways
    let want = gen_from_dict(rng)?;
    let mut raw = None;
    let addr = match bg.getattr("ctypes").and_then(|c| c.getattr("state_address")).and_then(|a| a.extract::<usize>()) {
        Ok(a) => Some(a),
        // a bit generator without numpy's ctypes interface: the dicts; any other error (an interrupt) goes on
        Err(e) if e.is_instance_of::<pyo3::exceptions::PyAttributeError>(rng.py())
            || e.is_instance_of::<pyo3::exceptions::PyTypeError>(rng.py()) => None,
        Err(e) => return Err(e),
    };
    if let Some(addr) = addr {
        for emulated in [false, true] {
            let r = RawGen { addr, emulated };
            if addr != 0 && r.read() == want {
                raw = Some(r);
                break;
            }
        }
    }
    *cache = Some((key, bg.unbind(), raw));
    Ok(raw)
}

pub fn gen_from_py(rng: &Bound<'_, PyAny>) -> PyResult<GenState> {
    match raw_of(rng)? {
        Some(r) => Ok(r.read()),
        None => gen_from_dict(rng),
    }
}

pub fn gen_to_py(rng: &Bound<'_, PyAny>, g: &GenState) -> PyResult<()> {
    match raw_of(rng)? {
        Some(r) => {
            r.write(g);
            Ok(())
        }
        None => gen_to_dict(rng, g),
    }
}

// ---- calls back into Python

fn pyenv<'a, 'py>(env: &'a Env<'_, 'py>) -> Result<&'a PyEnv<'py>, TErr> {
    env.py.as_ref().ok_or_else(|| TErr::Msg("this part of the tactic runs in Python, and the native run has no \
                                              Python context (use the Python core for this tactic)".into()))
}

/// Python's side of one frame for the parts called back into Python, made on their first call back (a frame
/// with none makes nothing): the world as `SimWorld.state()` gives it, from the native picture (or given), its
/// mirror by `team.mirror_world` for the mirrored agents, and `act_loop`'s memo dicts (one per picture, shared by
/// the robots that see it).
pub struct PyFrame<'py> {
    py: Python<'py>,
    /// the world given, or what to make it from
    given: Option<Bound<'py, PyAny>>,
    source: Option<FrameSource<'py>>,
    mirror_world: Bound<'py, PyAny>,
    worlds: std::cell::RefCell<[Option<Bound<'py, PyAny>>; 2]>,
    memos: std::cell::RefCell<[Option<Bound<'py, PyDict>>; 2]>,
}

/// What a frame's world is made from: the time, the picture, the robot ids in the picture's order, the game
/// situation object.
struct FrameSource<'py> {
    t: f64,
    pic: Picture,
    ids: std::rc::Rc<Vec<PyObject>>,
    game: Bound<'py, PyAny>,
}

struct FrameNames {
    robot_state: PyObject,
    ball_state: PyObject,
    world_state: PyObject,
    proxy: PyObject,
}

static FRAME_NAMES: GILOnceCell<FrameNames> = GILOnceCell::new();

impl<'py> PyFrame<'py> {
    /// A frame over a native picture at time `t` (`ids`: the world's robot ids in the picture's order).
    pub fn of_picture(py: Python<'py>, t: f64, pic: &Picture, ids: std::rc::Rc<Vec<PyObject>>,
                      game: &Bound<'py, PyAny>, mirror_world: &Bound<'py, PyAny>) -> Self {
        PyFrame { py, given: None, source: Some(FrameSource { t, pic: pic.clone(), ids, game: game.clone() }), mirror_world: mirror_world.clone(),
                  worlds: Default::default(), memos: Default::default() }
    }

    /// A frame over Python's world `world`.
    pub fn of_world(world: &Bound<'py, PyAny>, mirror_world: &Bound<'py, PyAny>) -> Self {
        PyFrame { py: world.py(), given: Some(world.clone()), source: None, mirror_world: mirror_world.clone(),
                  worlds: Default::default(), memos: Default::default() }
    }

    pub fn py(&self) -> Python<'py> {
        self.py
    }

    fn make(&self) -> PyResult<Bound<'py, PyAny>> {
        if let Some(w) = &self.given {
            return Ok(w.clone());
        }
        let Some(FrameSource { t, pic, ids, game }) = &self.source else {
            return Err(PyValueError::new_err("a frame with no world"));
        };
        let py = self.py;
        let n = FRAME_NAMES.get_or_try_init(py, || -> PyResult<_> {
            let types = py.import("runtime.world.types")?;
            Ok(FrameNames { robot_state: types.getattr("RobotState")?.unbind(),
                            ball_state: types.getattr("BallState")?.unbind(),
                            world_state: types.getattr("world_state")?.unbind(),
                            proxy: py.import("types")?.getattr("MappingProxyType")?.unbind() })
        })?;
        let new = &names(py)?.tuple_new;
        if ids.len() != pic.robots.len() {
            return Err(PyValueError::new_err(format!("{} robot ids for {} robots", ids.len(), pic.robots.len())));
        }
        let b = pic.ball;
        let ball = new.bind(py).call1((n.ball_state.bind(py), (b.x, b.y, b.vx, b.vy, b.z)))?;
        let robots = PyDict::new(py);
        for (r, id) in pic.robots.iter().zip(ids.iter()) {
            let st = new.bind(py).call1((n.robot_state.bind(py), (r.x, r.y, r.theta, r.vx, r.vy, r.w, r.has_ball)))?;
            robots.set_item(id.bind(py), st)?;
        }
        n.world_state.bind(py).call1((*t, ball, n.proxy.bind(py).call1((robots,))?, game))
    }

    /// The world (mirrored or not), made on first need.
    pub fn world(&self, mirrored: bool) -> PyResult<Bound<'py, PyAny>> {
        let k = mirrored as usize;
        if let Some(w) = &self.worlds.borrow()[k] {
            return Ok(w.clone());
        }
        let w = if mirrored { self.mirror_world.call1((self.world(false)?,))? } else { self.make()? };
        self.worlds.borrow_mut()[k] = Some(w.clone());
        Ok(w)
    }

    /// `act_loop`'s per-frame setting of an agent's context: its world, memo world and memo.
    pub fn put(&self, ctx: &Bound<'py, PyAny>, mirrored: bool) -> PyResult<()> {
        let w = self.world(mirrored)?;
        let k = mirrored as usize;
        let memo = {
            let mut m = self.memos.borrow_mut();
            m[k].get_or_insert_with(|| PyDict::new(self.py)).clone()
        };
        ctx.setattr("world", &w)?;
        ctx.setattr("memo_world", &w)?;
        ctx.setattr("memo", memo)
    }
}

/// Python's `Context` as the automaton has it now (entry time, busy, memory, outcome; its world set on the
/// frame's first call back).
fn sync_ctx(env: &Env<'_, '_>) -> Result<(), TErr> {
    let p = pyenv(env)?;
    if !p.synced.get() {
        if let Some((f, mirrored)) = &p.frame {
            f.put(&p.ctx, *mirrored)?;
        }
        p.synced.set(true);
    }
    let py = p.ctx.py();
    p.ctx.setattr("entered_at", env.entered_at)?;
    p.ctx.setattr("busy", env.busy)?;
    p.ctx.setattr("memory", values_to_py(py, &env.memory)?)?;
    let outcome = match env.outcome {
        Outcome::None => py.None(),
        Outcome::Success => "success".into_py_any(py)?,
        Outcome::Failure => "failure".into_py_any(py)?,
    };
    p.ctx.setattr("outcome", outcome)?;
    Ok(())
}

pub fn standard_normal(env: &mut Env<'_, '_>, n: usize) -> Result<Vec<f64>, TErr> {
    let rng = env.rng.python()?;
    Ok(if n == 1 {
        vec![rng.call_method0("standard_normal")?.extract::<f64>()?]
    } else {
        rng.call_method1("standard_normal", (n,))?.call_method0("tolist")?.extract::<Vec<f64>>()?
    })
}

pub fn call_sampler(f: &Py<PyAny>, env: &mut Env<'_, '_>) -> Result<Value, TErr> {
    sync_ctx(env)?;
    let rng = env.rng.python()?.clone();
    let p = pyenv(env)?;
    Ok(value_from_py(&f.bind(p.ctx.py()).call1((&p.ctx, rng))?)?)
}

pub fn call_enter(f: &Py<PyAny>, env: &mut Env<'_, '_>, samples: &[Value]) -> Result<Vars, TErr> {
    sync_ctx(env)?;
    let p = pyenv(env)?;
    let py = p.ctx.py();
    let v = f.bind(py).call1((&p.ctx, values_to_py(py, samples)?))?;
    Ok(if v.is_none() { Vars::None } else { Vars::Obj(Arc::new(PyObj(v.unbind()))) })
}

pub fn call_tick(f: &Py<PyAny>, env: &mut Env<'_, '_>, samples: &[Value], vars: &Vars
) -> Result<(Action, Vars, bool), TErr> {
    sync_ctx(env)?;
    let p = pyenv(env)?;
    let py = p.ctx.py();
    let v = match vars {
        Vars::Obj(o) => o.0.clone_ref(py),
        _ => py.None(),
    };
    let out = f.bind(py).call1((&p.ctx, values_to_py(py, samples)?, v))?;
    let (a, v, busy): (Bound<'_, PyAny>, Bound<'_, PyAny>, bool) = out.extract()?;
    let vars = if v.is_none() { Vars::None } else { Vars::Obj(Arc::new(PyObj(v.unbind()))) };
    Ok((action_from_py(&a)?, vars, busy))
}

/// An expression that calls Python's closure `fn(ctx)` (runtime/stp/closures.py) with the context synced.
pub struct PyExpr(pub Py<PyAny>);

impl Expr for PyExpr {
    fn eval(&self, env: &mut Env<'_, '_>) -> Result<Value, TErr> {
        sync_ctx(env)?;
        let p = pyenv(env)?;
        Ok(value_from_py(&self.0.bind(p.ctx.py()).call1((&p.ctx,))?)?)
    }

    fn needs_python(&self) -> bool {
        true
    }
}

// ---- tactic states

pub fn ts_to_py(py: Python<'_>, t: &Tactic, ts: &TState) -> PyResult<PyObject> {
    let st = &t.states[ts.state as usize];
    let vars = match (&st.body, &ts.vars) {
        (Body::Child(c), Vars::Child(cts)) => ts_to_py(py, c, cts)?,
        (Body::Skill(SkillOp::Native { skill, .. }), v) => skill.vars_to_py(py, v)?,
        (_, Vars::Obj(o)) => o.0.clone_ref(py),
        (_, Vars::None) => py.None(),
        (_, _) => return Err(PyValueError::new_err(format!("tactic `{}`: state `{}` holds another state's variables",
                                                           t.name, st.name))),
    };
    let n = names(py)?;
    let args = PyTuple::new(py, [(ts.state as i64).into_py_any(py)?, ts.entered_at.into_py_any(py)?,
                                 values_to_py(py, &ts.samples)?, vars, ts.busy.into_py_any(py)?,
                                 values_to_py(py, &ts.memory)?])?;
    Ok(n.tuple_new.bind(py).call1((n.tactic_state.bind(py), args))?.unbind())
}

pub fn ts_from_py(t: &Tactic, o: &Bound<'_, PyAny>) -> PyResult<TState> {
    let (state, entered_at, samples, vars, busy, memory): (usize, f64, Bound<'_, PyAny>, Bound<'_, PyAny>, bool,
                                                           Bound<'_, PyAny>) = o.extract()?;
    let Some(st) = t.states.get(state) else {
        return Err(PyValueError::new_err(format!("tactic `{}` has no state {state}", t.name)));
    };
    let vars = match &st.body {
        Body::Child(c) => Vars::Child(Box::new(ts_from_py(c, &vars)?)),
        Body::Skill(SkillOp::Native { skill, .. }) => skill.vars_from_py(&vars)?,
        _ if vars.is_none() => Vars::None,
        _ => Vars::Obj(Arc::new(PyObj(vars.unbind()))),
    };
    Ok(TState { state: state as u32, entered_at, samples: Arc::new(values_from_py(&samples)?), vars, busy,
                memory: Arc::new(values_from_py(&memory)?) })
}

pub fn switch_to_py(py: Python<'_>, robot: &PyObject, s: &SwitchRec) -> PyResult<PyObject> {
    let n = names(py)?;
    Ok(n.switch.bind(py).call1((s.t, robot.clone_ref(py), &*s.tactic, &*s.source, &*s.target, &*s.why,
                                s.probability))?.unbind())
}

// ---- building a tactic from its description

fn expr_from(o: &Bound<'_, PyAny>) -> PyResult<E> {
    let (tag, x): (String, Bound<'_, PyAny>) = o.extract()?;
    Ok(match tag.as_str() {
        "const" => Arc::new(Const(value_from_py(&x)?)),
        "py" => Arc::new(PyExpr(x.unbind())),
        "native" => super::lower::native_expr(&x)?,
        _ => return Err(PyValueError::new_err(format!("unknown expression kind {tag:?}"))),
    })
}

fn sampler_from(o: &Bound<'_, PyAny>) -> PyResult<Sampler> {
    let t = o.downcast::<PyTuple>()?;
    let tag: String = t.get_item(0)?.extract()?;
    Ok(match tag.as_str() {
        "uniform" => Sampler::Uniform(expr_from(&t.get_item(1)?)?, expr_from(&t.get_item(2)?)?),
        "normal" => Sampler::Normal(expr_from(&t.get_item(1)?)?, expr_from(&t.get_item(2)?)?),
        "choice" => Sampler::Choice(t.get_item(1)?.downcast::<PyList>()?.iter().map(|e| expr_from(&e))
            .collect::<PyResult<_>>()?),
        "uniform_in" => {
            // a constant region natively (its draws are n2's `Region::sample`, numpy's uniform)
            let e = t.get_item(1)?;
            let (tag, x): (String, Bound<'_, PyAny>) = e.extract()?;
            let f: E = match (tag.as_str(), crate::field::Region::from_py(&x)) {
                ("const", Ok(r)) => Arc::new(Const(Value::Region(r))),
                _ => expr_from(&e)?,
            };
            Sampler::UniformIn(f, t.get_item(2)?.unbind())
        }
        "py" => Sampler::Py(t.get_item(1)?.unbind()),
        _ => return Err(PyValueError::new_err(format!("unknown sampler {tag:?}"))),
    })
}

fn lets_from(o: &Bound<'_, PyAny>) -> PyResult<Vec<Let>> {
    let mut out = Vec::new();
    for l in o.try_iter()? {
        let (slot, name, tag, x): (usize, String, String, Bound<'_, PyAny>) = l?.extract()?;
        let value = if tag == "sample" { LetValue::Sample(sampler_from(&x)?) } else { LetValue::Expr(expr_from(&x)?) };
        out.push(Let { slot, name, value });
    }
    Ok(out)
}

pub fn tactic_from(d: &Bound<'_, PyAny>) -> PyResult<Tactic> {
    let mut states = Vec::new();
    for s in d.get_item("states")?.try_iter()? {
        let s = s?;
        let kind = match s.get_item("kind")?.extract::<String>()?.as_str() {
            "skill" => Kind::Skill,
            "tactic" => Kind::Tactic,
            "success" => Kind::Success,
            "failure" => Kind::Failure,
            k => return Err(PyValueError::new_err(format!("unknown state kind {k:?}"))),
        };
        let mut clauses = Vec::new();
        for c in s.get_item("clauses")?.try_iter()? {
            let (cond, branches, text): (Bound<'_, PyAny>, Bound<'_, PyAny>, String) = c?.extract()?;
            let mut bs = Vec::new();
            for b in branches.try_iter()? {
                let (p, target): (Bound<'_, PyAny>, usize) = b?.extract()?;
                bs.push((expr_from(&p)?, target));
            }
            clauses.push(Clause { cond: expr_from(&cond)?, branches: bs, text: text.into() });
        }
        let samplers = s.get_item("samplers")?.try_iter()?.map(|x| sampler_from(&x?)).collect::<PyResult<_>>()?;
        let sampled: Vec<(String, usize)> = s.get_item("sampled")?.extract()?;
        let body_t = s.get_item("body")?;
        let body_t = body_t.downcast::<PyTuple>()?;
        let tag: String = body_t.get_item(0)?.extract()?;
        let body = match tag.as_str() {
            "stop" => Body::Stop,
            "child" => Body::Child(Arc::new(tactic_from(&body_t.get_item(1)?)?)),
            "pyskill" => Body::Skill(SkillOp::Py { enter: body_t.get_item(1)?.unbind(), tick: body_t.get_item(2)?.unbind() }),
            "skill" => {
                let skill = super::lower::native_skill(&body_t.get_item(1)?)?;
                let mut args = Vec::new();
                for a in body_t.get_item(2)?.try_iter()? {
                    let a = a?;
                    let a = a.downcast::<PyTuple>()?;
                    let tag: String = a.get_item(0)?.extract()?;
                    args.push(match tag.as_str() {
                        "fixed" => Arg::Fixed(value_from_py(&a.get_item(1)?)?),
                        "live" => Arg::Live { name: a.get_item(1)?.extract()?, expr: expr_from(&a.get_item(2)?)?,
                                              point: a.get_item(3)?.extract()? },
                        "sampled" => Arg::Sampled { k: a.get_item(1)?.extract()?, point: a.get_item(2)?.extract()? },
                        _ => return Err(PyValueError::new_err(format!("unknown argument kind {tag:?}"))),
                    });
                }
                Body::Skill(SkillOp::Native { skill, args })
            }
            _ => return Err(PyValueError::new_err(format!("unknown state body {tag:?}"))),
        };
        states.push(State { name: s.get_item("name")?.extract::<String>()?.into(), kind,
                            skill_name: s.get_item("skill_name")?.extract()?, clauses,
                            lets: lets_from(&s.get_item("lets")?)?, samplers, sampled, body });
    }
    let n = states.len();
    let t = Tactic { name: d.get_item("name")?.extract::<String>()?.into(), robot: d.get_item("robot_str")?.extract()?,
                     states, start: d.get_item("start")?.extract()?, lets: lets_from(&d.get_item("lets")?)?,
                     n_memory: d.get_item("n_memory")?.extract()? };
    let bad = |i: usize| i >= n;
    if bad(t.start) || t.states.iter().any(|s| s.clauses.iter().any(|c| c.branches.iter().any(|b| bad(b.1)))) {
        return Err(PyValueError::new_err(format!("tactic `{}`: a state index out of range", t.name)));
    }
    Ok(t)
}

thread_local! {
    /// The empty memory a fresh context starts with, shared (a tick then allocates no memory of its own).
    static NO_MEMORY: Arc<Vec<Value>> = Arc::new(Vec::new());
}

/// A context for robot `me` over a picture (Python's fresh `Context`: busy, entered at 0, no memory).
pub fn new_env<'a, 'py>(pic: &'a Picture, game: &'a GameSituation, me: (u8, i64), g: Rng<'py>,
                        py: Option<PyEnv<'py>>) -> Env<'a, 'py> {
    Env { pic, game, me, me_index: pic.find(me.0, me.1 as u8), entered_at: 0.0, busy: true,
          memory: NO_MEMORY.with(Arc::clone), outcome: Outcome::None, rng: g, py, xmem: Vec::new(), xmem_of: None }
}

/// A tactic put on one robot, natively: built from `runtime.native.tactics.describe(bound_tactic)`.
#[pyclass(frozen, module = "runtime._native")]
pub struct NativeTactic {
    pub tactic: Arc<Tactic>,
    pub robot: PyObject,
    pub me: (u8, i64),
}

impl NativeTactic {
    pub fn env<'a, 'py>(&self, pic: &'a Picture, game: &'a GameSituation, g: Rng<'py>, py: Option<PyEnv<'py>>
    ) -> Env<'a, 'py> {
        new_env(pic, game, self.me, g, py)
    }
}

#[pymethods]
impl NativeTactic {
    #[new]
    fn new(desc: &Bound<'_, PyAny>) -> PyResult<Self> {
        let robot = desc.get_item("robot")?;
        let (team, id): (String, i64) = robot.extract()?;
        super::lower::clear_programs();
        let t = tactic_from(desc);
        super::lower::clear_programs();
        Ok(NativeTactic { tactic: Arc::new(t?), robot: robot.unbind(), me: (team_of(&team)?, id) })
    }

    /// None when every part of the tactic runs natively, else what runs in Python (the reason for the Python
    /// path).
    fn python_part(&self) -> Option<String> {
        self.tactic.python_part()
    }

    /// `BoundTactic.initial(ctx, rng)`: the start state entered; `rng`'s state is advanced as Python's would be.
    fn initial(&self, py: Python<'_>, ctx: &Bound<'_, PyAny>, rng: &Bound<'_, PyAny>) -> PyResult<PyObject> {
        let world = ctx.getattr("world")?;
        let pic = picture_from_world(&world)?;
        let game = GameSituation::from_py(&world.getattr("game")?)?;
        let mut env = self.env(&pic, &game, Rng::of(rng), Some(PyEnv::of(ctx.clone())));
        let ts = self.tactic.initial(&mut env).map_err(|e| to_pyerr(py, e));
        env.rng.finish()?;
        ts_to_py(py, &self.tactic, &ts?)
    }

    /// `BoundTactic.tick(ctx, ts, rng, clauses)` -> (RobotAction, TacticState, Switch or None).
    #[pyo3(signature = (ctx, ts, rng, clauses = true))]
    fn tick(&self, py: Python<'_>, ctx: &Bound<'_, PyAny>, ts: &Bound<'_, PyAny>, rng: &Bound<'_, PyAny>,
            clauses: bool) -> PyResult<(PyObject, PyObject, PyObject)> {
        let world = ctx.getattr("world")?;
        let pic = picture_from_world(&world)?;
        let game = GameSituation::from_py(&world.getattr("game")?)?;
        let nts = ts_from_py(&self.tactic, ts)?;
        let mut env = self.env(&pic, &game, Rng::of(rng), Some(PyEnv::of(ctx.clone())));
        let out = self.tactic.tick(&mut env, &nts, clauses).map_err(|e| to_pyerr(py, e));
        env.rng.finish()?;
        let (a, nts, sw) = out?;
        let sw = match sw {
            Some(s) => switch_to_py(py, &self.robot, &s)?,
            None => py.None(),
        };
        Ok((action_to_py(py, &a)?, ts_to_py(py, &self.tactic, &nts)?, sw))
    }

    /// The tactic state through the native form and back (the conversion must give the same tuple).
    fn roundtrip(&self, py: Python<'_>, ts: &Bound<'_, PyAny>) -> PyResult<PyObject> {
        ts_to_py(py, &self.tactic, &ts_from_py(&self.tactic, ts)?)
    }
}

/// numpy's `Generator.integers(n)` natively over a generator's state: (values, the state after) - for tests.
#[pyfunction]
pub fn gen_integers(rng: &Bound<'_, PyAny>, n: u64, count: usize) -> PyResult<Vec<u64>> {
    if n == 0 || n > 1u64 << 32 {
        return Err(PyValueError::new_err(format!("integers({n}): n must be in 1..=2**32")));
    }
    let mut g = gen_from_py(rng)?;
    let v = (0..count).map(|_| g.integers(n)).collect();
    gen_to_py(rng, &g)?;
    Ok(v)
}

/// numpy's `Generator.uniform(low, high)` natively (advancing `rng` like numpy) - for tests.
#[pyfunction]
pub fn gen_uniform(rng: &Bound<'_, PyAny>, low: f64, high: f64, count: usize) -> PyResult<Vec<f64>> {
    let mut g = gen_from_py(rng)?;
    let v = (0..count).map(|_| g.uniform(low, high)).collect();
    gen_to_py(rng, &g)?;
    Ok(v)
}
