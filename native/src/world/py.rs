//! `NativeWorld`: the native world as Python's `SimWorld` drives it (runtime/world/physics.py, core "native").
//! Python builds the pymunk space and passes a config dict (pointers, constants, names, the state classes);
//! this class steps, snapshots, restores and reads it, and builds the state's named tuples.

use std::collections::HashMap;
use std::ffi::c_void;

use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList, PyString, PyTuple};

use super::{BallConsts, Config, Handles, RobotConsts, StepError, World};
use crate::chipmunk::{Chipmunk, ShapeFilter};
use crate::picture::Action;

/// The native world of one `SimWorld` (its pymunk objects stay alive through `keep`).
#[pyclass(module = "runtime._native")]
pub struct NativeWorld {
    pub world: World,
    ids: Vec<PyObject>,
    names: Vec<Py<PyString>>,
    robot_state: TupleMaker,
    ball_state: TupleMaker,
    contact: TupleMaker,
    #[allow(dead_code)]
    keep: PyObject,
    acts: Vec<Action>,
    snap: Vec<u8>,
    robot_str: Py<PyString>,
    field_str: Py<PyString>,
}

/// Builds instances of a tuple subclass (the named tuples `RobotState`, `BallState`, `Contact`) the way
/// `tuple.__new__(cls, items)` does (CPython's `tuple_subtype_new`: the type's `tp_alloc`, then the items set),
/// without the argument tuples of a call.
struct TupleMaker {
    cls: PyObject,
    alloc: pyo3::ffi::allocfunc,
}

impl TupleMaker {
    fn new(cls: PyObject, py: Python<'_>) -> PyResult<TupleMaker> {
        let b = cls.bind(py);
        let ty = b.downcast::<pyo3::types::PyType>()?;
        if !ty.is_subclass_of::<PyTuple>()? {
            return Err(PyTypeError::new_err(format!("{} is not a tuple subclass", ty.name()?)));
        }
        // SAFETY: a type object's tp_alloc slot (PyType_GetSlot is in the stable ABI for heap types, and for
        // static ones since 3.10); named tuples are heap types whose tp_alloc is PyType_GenericAlloc.
        let slot = unsafe { pyo3::ffi::PyType_GetSlot(ty.as_type_ptr(), pyo3::ffi::Py_tp_alloc) };
        if slot.is_null() {
            return Err(PyTypeError::new_err("tuple subclass without tp_alloc"));
        }
        let alloc = unsafe { std::mem::transmute::<*mut c_void, pyo3::ffi::allocfunc>(slot) };
        Ok(TupleMaker { cls, alloc })
    }

    /// An instance holding `items` (references stolen).
    fn make<'py>(&self, py: Python<'py>, items: &[*mut pyo3::ffi::PyObject]) -> PyResult<Bound<'py, PyAny>> {
        unsafe {
            if items.iter().any(|p| p.is_null()) {
                for &it in items.iter().filter(|p| !p.is_null()) {
                    pyo3::ffi::Py_DECREF(it);
                }
                return Err(PyErr::fetch(py));
            }
            let ty = self.cls.as_ptr() as *mut pyo3::ffi::PyTypeObject;
            let obj = (self.alloc)(ty, items.len() as pyo3::ffi::Py_ssize_t);
            if obj.is_null() {
                for &it in items {
                    pyo3::ffi::Py_DECREF(it);
                }
                return Err(PyErr::fetch(py));
            }
            for (i, &it) in items.iter().enumerate() {
                // a fresh tuple (refcount 1): PyTuple_SetItem stores the stolen reference
                if pyo3::ffi::PyTuple_SetItem(obj, i as pyo3::ffi::Py_ssize_t, it) != 0 {
                    for &rest in &items[i + 1..] {
                        pyo3::ffi::Py_DECREF(rest);
                    }
                    pyo3::ffi::Py_DECREF(obj);
                    return Err(PyErr::fetch(py));
                }
            }
            Ok(Bound::from_owned_ptr(py, obj))
        }
    }
}

fn float(v: f64) -> *mut pyo3::ffi::PyObject {
    unsafe { pyo3::ffi::PyFloat_FromDouble(v) }
}

fn boolean(v: bool) -> *mut pyo3::ffi::PyObject {
    unsafe { pyo3::ffi::PyBool_FromLong(v as std::os::raw::c_long) }
}

fn get<'py, T: FromPyObject<'py>>(d: &Bound<'py, PyDict>, key: &str) -> PyResult<T> {
    match d.get_item(key)? {
        Some(v) => v.extract(),
        None => Err(PyValueError::new_err(format!("NativeWorld config: missing key {key:?}"))),
    }
}

fn filter(t: (usize, u32, u32)) -> ShapeFilter {
    ShapeFilter { group: t.0, categories: t.1, mask: t.2 }
}

fn step_error(e: StepError, names: &[String]) -> PyErr {
    match e {
        StepError::BadDt(dt) => PyValueError::new_err(format!("dt must be a positive finite number of seconds, got {dt:?}")),
        StepError::Count { expected, got } => {
            PyValueError::new_err(format!("expected {expected} actions in robot_ids order, got {got}"))
        }
        StepError::NonFinite(k) => PyValueError::new_err(format!("non-finite action for {}", names[k])),
    }
}

impl NativeWorld {
    fn name(&self, py: Python<'_>, k: usize) -> String {
        self.names[k + 1].bind(py).to_string()
    }

    /// One action (a `RobotAction` or any 7-tuple; None is the stop command) checked as `_commands` checks it.
    fn parse_action(&self, py: Python<'_>, a: &Bound<'_, PyAny>, k: usize) -> PyResult<Action> {
        if a.is_none() {
            return Ok(Action::STOP);
        }
        let t = match a.downcast::<PyTuple>() {
            Ok(t) => t.clone(),
            Err(_) => PyTuple::new(py, a.try_iter()?.collect::<PyResult<Vec<_>>>()?)?,
        };
        if t.len() != 7 {
            return Err(PyValueError::new_err(format!(
                "action for {} must be a RobotAction (7 fields), got {}",
                self.name(py, k),
                a.repr()?
            )));
        }
        let num = |i: usize| -> PyResult<f64> {
            t.get_borrowed_item(i)?.extract::<f64>().map_err(|_| {
                PyTypeError::new_err(format!(
                    "action for {}: field {i} must be a number, got {}",
                    self.name(py, k),
                    a.repr().map(|r| r.to_string()).unwrap_or_default()
                ))
            })
        };
        let (tx, ty, cw, ks) = (num(0)?, num(1)?, num(2)?, num(4)?);
        if !(tx + ty + cw + ks).is_finite() {
            return Err(PyValueError::new_err(format!("non-finite action for {}: {}", self.name(py, k), a.repr()?)));
        }
        let frame = t.get_borrowed_item(3)?;
        // the literals are interned: identity first, then equality (a frame string built at run time)
        let rf = if frame.is(&self.robot_str) {
            true
        } else if frame.is(&self.field_str) {
            false
        } else if frame.eq(self.robot_str.bind(py))? {
            true
        } else if frame.eq(self.field_str.bind(py))? {
            false
        } else {
            return Err(PyValueError::new_err(format!(
                "action frame must be 'robot' or 'field', got {} for {}",
                frame.repr()?,
                self.name(py, k)
            )));
        };
        Ok(Action {
            vx: tx,
            vy: ty,
            w: cw,
            robot_frame: rf,
            kick_speed: ks,
            chip: t.get_borrowed_item(5)?.is_truthy()?,
            dribbler: t.get_borrowed_item(6)?.is_truthy()?,
        })
    }

    fn parse_actions(&mut self, py: Python<'_>, actions: &Bound<'_, PyAny>) -> PyResult<()> {
        let n = self.world.robots();
        let mut acts = std::mem::take(&mut self.acts);
        acts.clear();
        let r = (|| {
            if let Ok(d) = actions.downcast::<PyDict>() {
                for k in 0..n {
                    let a = match d.get_item(self.ids[k].bind(py))? {
                        Some(a) => self.parse_action(py, &a, k)?,
                        None => Action::STOP,
                    };
                    acts.push(a);
                }
            } else {
                let items: Vec<Bound<'_, PyAny>> = if let Ok(l) = actions.downcast::<PyList>() {
                    l.iter().collect()
                } else if let Ok(t) = actions.downcast::<PyTuple>() {
                    t.iter().collect()
                } else {
                    actions.try_iter()?.collect::<PyResult<Vec<_>>>()?
                };
                if items.len() != n {
                    return Err(PyValueError::new_err(format!(
                        "expected {n} actions in robot_ids order, got {}",
                        items.len()
                    )));
                }
                for (k, a) in items.iter().enumerate() {
                    acts.push(self.parse_action(py, a, k)?);
                }
            }
            Ok(())
        })();
        self.acts = acts;
        r
    }

    fn contacts_list<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let out = PyList::empty(py);
        for c in &self.world.last_contacts {
            let items = [
                self.names[c.a].clone_ref(py).into_ptr(),
                self.names[c.b].clone_ref(py).into_ptr(),
                float(c.impulse),
                float(c.relative_speed),
            ];
            out.append(self.contact.make(py, &items)?)?;
        }
        Ok(out)
    }
}

#[pymethods]
impl NativeWorld {
    /// A native world over the pymunk space described by `config` (built by `SimWorld._native_config`).
    #[new]
    fn new(py: Python<'_>, config: &Bound<'_, PyDict>) -> PyResult<Self> {
        let addr: HashMap<String, usize> = get(config, "functions")?;
        let flags: HashMap<String, i32> = get(config, "flags")?;
        // SAFETY: SimWorld passes the addresses of pymunk's own cffi library (it stays loaded: pymunk is imported).
        let cp = unsafe { Chipmunk::from_addresses(&addr, &flags) }.map_err(PyValueError::new_err)?;
        let consts: Vec<Vec<f64>> = get(config, "consts")?;
        let consts = consts.iter().map(|v| RobotConsts::from_slice(v)).collect::<Result<Vec<_>, _>>()
            .map_err(PyValueError::new_err)?;
        let b: Vec<f64> = get(config, "ball")?;
        if b.len() != 10 {
            return Err(PyValueError::new_err("NativeWorld config: ball needs 10 numbers"));
        }
        let ball = BallConsts {
            mass: b[0],
            radius: b[1],
            damping: b[2],
            switch_ratio: b[3],
            sliding_decel: b[4],
            rolling_decel: b[5],
            gravity: b[6],
            bounce_restitution: b[7],
            min_bounce_speed: b[8],
            m_inv: b[9],
        };
        let cfg = Config {
            consts,
            ball,
            net: get(config, "net")?,
            substeps: get(config, "substeps")?,
            max_ball_travel: get(config, "max_ball_travel")?,
            servo_every_substep: get(config, "servo_every_substep")?,
            reach_box: get(config, "reach_box")?,
            ground_filter: filter(get(config, "ground_filter")?),
            air_filter: filter(get(config, "air_filter")?),
            teams: get(config, "teams")?,
        };
        let ptrs = |v: Vec<usize>| v.into_iter().map(|p| p as *mut c_void).collect::<Vec<_>>();
        let h = Handles {
            space: get::<usize>(config, "space")? as *mut c_void,
            bodies: ptrs(get(config, "bodies")?),
            dyn_shapes: ptrs(get(config, "dyn_shapes")?),
            body_ids: get(config, "body_ids")?,
            id_base: get(config, "id_base")?,
        };
        // SAFETY: the pointers are the live pymunk objects of the SimWorld building us, kept alive by `keep`.
        let world = unsafe { World::new(cp, h, cfg) }.map_err(PyValueError::new_err)?;
        let names: Vec<String> = get(config, "names")?;
        let types: (PyObject, PyObject, PyObject) = get(config, "types")?;
        Ok(NativeWorld {
            world,
            ids: get(config, "ids")?,
            names: names.iter().map(|s| PyString::new(py, s).unbind()).collect(),
            robot_state: TupleMaker::new(types.0, py)?,
            ball_state: TupleMaker::new(types.1, py)?,
            contact: TupleMaker::new(types.2, py)?,
            keep: get(config, "keep")?,
            acts: Vec::new(),
            snap: Vec::new(),
            robot_str: PyString::intern(py, "robot").unbind(),
            field_str: PyString::intern(py, "field").unbind(),
        })
    }

    /// `SimWorld.step` natively: the contacts as a list of `Contact`.
    fn step<'py>(&mut self, py: Python<'py>, actions: &Bound<'py, PyAny>, dt: f64) -> PyResult<Bound<'py, PyList>> {
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(PyValueError::new_err(format!("dt must be a positive finite number of seconds, got {dt:?}")));
        }
        self.parse_actions(py, actions)?;
        let acts = std::mem::take(&mut self.acts);
        let r = self.world.step(&acts, dt).map(|_| ());
        self.acts = acts;
        if let Err(e) = r {
            let names: Vec<String> = (0..self.world.robots()).map(|k| self.name(py, k)).collect();
            return Err(step_error(e, &names));
        }
        self.contacts_list(py)
    }

    /// The last step's contacts again (as `Contact`s).
    fn last_contacts<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        self.contacts_list(py)
    }

    fn bare_step(&mut self, dt: f64) {
        self.world.bare_step(dt)
    }

    /// `substeps` bare `cpSpaceStep` calls (for the benchmark's floor).
    fn chipmunk_steps(&mut self, dt: f64) {
        self.world.chipmunk_steps(dt)
    }

    fn snapshot<'py>(&mut self, py: Python<'py>) -> Bound<'py, PyBytes> {
        let mut buf = std::mem::take(&mut self.snap);
        self.world.snapshot_into(&mut buf);
        let b = PyBytes::new(py, &buf);
        self.snap = buf;
        b
    }

    fn restore(&mut self, snap: &Bound<'_, PyAny>) -> PyResult<()> {
        let ok = snap.is_exact_instance_of::<PyBytes>();
        let b = if ok { Some(snap.downcast::<PyBytes>()?.as_bytes()) } else { None };
        match b {
            Some(b) if b.len() == self.world.snapshot_len() => self.world.restore(b).map_err(PyValueError::new_err),
            _ => Err(PyValueError::new_err(
                "snapshot of a different world (other bodies): restore it into a world built alike",
            )),
        }
    }

    /// Every body's (angle, x, y, vx, vy, w) as a list (`SimWorld._read`).
    fn read(&mut self) -> Vec<f64> {
        self.world.invalidate();
        self.world.bodies().to_vec()
    }

    /// The state's ball and robots: `(BallState, {rid: RobotState})` as `SimWorld._make_state` builds them.
    pub fn state_parts<'py>(&mut self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyDict>)> {
        let mut pic = crate::picture::Picture::default();
        self.world.picture(&mut pic);
        let b = pic.ball;
        let ball = self.ball_state.make(py, &[float(b.x), float(b.y), float(b.vx), float(b.vy), float(b.z)])?;
        let robots = PyDict::new(py);
        for (k, r) in pic.robots.iter().enumerate() {
            let items = [float(r.x), float(r.y), float(r.theta), float(r.vx), float(r.vy), float(r.w), boolean(r.has_ball)];
            robots.set_item(self.ids[k].bind(py), self.robot_state.make(py, &items)?)?;
        }
        Ok((ball, robots))
    }

    /// The bodies changed outside the world (a teleport): the next read goes to Chipmunk.
    fn invalidate(&mut self) {
        self.world.invalidate()
    }

    #[getter]
    fn t(&self) -> f64 {
        self.world.t
    }
    #[setter]
    fn set_t(&mut self, v: f64) {
        self.world.t = v
    }
    #[getter]
    fn ball_z(&self) -> f64 {
        self.world.ball_z
    }
    #[setter]
    fn set_ball_z(&mut self, v: f64) {
        self.world.ball_z = v
    }
    #[getter]
    fn ball_vz(&self) -> f64 {
        self.world.ball_vz
    }
    #[setter]
    fn set_ball_vz(&mut self, v: f64) {
        self.world.ball_vz = v
    }
    #[getter]
    fn airborne(&self) -> bool {
        self.world.airborne
    }
    /// The flight flag alone (the caller sets the ball's shape filter, as `SimWorld.set_ball` does).
    #[setter]
    fn set_airborne(&mut self, v: bool) {
        self.world.airborne = v
    }
    #[getter]
    fn slide_ref(&self) -> f64 {
        self.world.slide_ref
    }
    #[setter]
    fn set_slide_ref(&mut self, v: f64) {
        self.world.slide_ref = v
    }
    fn get_held(&self, k: usize) -> PyResult<bool> {
        self.world.held.get(k).copied().ok_or_else(|| PyValueError::new_err(format!("no robot index {k}")))
    }
    fn set_held(&mut self, k: usize, v: bool) -> PyResult<()> {
        let s = self.world.held.get_mut(k).ok_or_else(|| PyValueError::new_err(format!("no robot index {k}")))?;
        *s = v;
        Ok(())
    }
    /// Entry `k` of the force buffer (fx, fy, torque per body) and its length, for `SimWorld._forces`.
    fn get_force(&mut self, k: usize) -> PyResult<f64> {
        self.world.forces_mut().get(k).copied().ok_or_else(|| PyValueError::new_err(format!("no force entry {k}")))
    }
    fn set_force(&mut self, k: usize, v: f64) -> PyResult<()> {
        let s = self.world.forces_mut().get_mut(k).ok_or_else(|| PyValueError::new_err(format!("no force entry {k}")))?;
        *s = v;
        Ok(())
    }
    fn get_cooldown(&self, k: usize) -> PyResult<f64> {
        self.world.cooldown.get(k).copied().ok_or_else(|| PyValueError::new_err(format!("no robot index {k}")))
    }
    fn set_cooldown(&mut self, k: usize, v: f64) -> PyResult<()> {
        let s = self.world.cooldown.get_mut(k).ok_or_else(|| PyValueError::new_err(format!("no robot index {k}")))?;
        *s = v;
        Ok(())
    }
}

/// Run `f` on the native world of `obj`: a `SimWorld` on the native core (its `_nw`) or a `NativeWorld` (for the
/// native tactics and tree, which take the Python world they are given).
pub fn with_world<R>(obj: &Bound<'_, PyAny>, f: impl FnOnce(&mut World) -> R) -> PyResult<R> {
    let nw = match obj.downcast::<NativeWorld>() {
        Ok(nw) => nw.clone(),
        Err(_) => obj
            .getattr("_nw")
            .map_err(|_| PyTypeError::new_err("not a world on the native core (SimWorld(..., core=\"native\"))"))?
            .downcast_into::<NativeWorld>()?,
    };
    let mut guard = nw.try_borrow_mut()?;
    Ok(f(&mut guard.world))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<NativeWorld>()?;
    Ok(())
}
