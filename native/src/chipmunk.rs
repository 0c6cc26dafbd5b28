//! Chipmunk (pymunk 7.4's build of it) called natively: typed `extern "C"` pointers to the functions of pymunk's
//! cffi library, whose addresses Python hands over as integers (`runtime/world/physics.py`,
//! `_chipmunk_addresses`). No Chipmunk code is linked here: the space, bodies and shapes are pymunk's, so
//! both cores step the very same C code and memory layout.

use std::collections::HashMap;
use std::ffi::c_void;

/// `cpVect`: passed and returned by value (two doubles).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Vect {
    pub x: f64,
    pub y: f64,
}

/// `cpShapeFilter` (group, categories, mask), passed by value.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShapeFilter {
    pub group: usize,
    pub categories: u32,
    pub mask: u32,
}

/// pymunk's `pmFloatArray`: `num` is the fill count (a push cursor for the get iterators, a pop cursor for set).
#[repr(C)]
pub struct FloatArray {
    pub num: i32,
    pub max: i32,
    pub arr: *mut f64,
}

/// pymunk's `pmIntArray` (body ids are `uintptr_t` user-data values).
#[repr(C)]
pub struct IntArray {
    pub num: i32,
    pub max: i32,
    pub arr: *mut usize,
}

/// pymunk's `pmBatchedData`: the arrays and the fields a batched iterator reads or writes.
#[repr(C)]
pub struct BatchedData {
    pub int_array: *mut IntArray,
    pub float_array: *mut FloatArray,
    pub fields: i32,
}

/// A `cpSpaceEachBody` / `cpSpaceEachCachedArbiter` callback (body or arbiter, data).
pub type IterFn = unsafe extern "C" fn(*mut c_void, *mut c_void);

/// The Chipmunk and pymunk functions the native world calls, and pymunk's batch field flags.
#[derive(Clone, Copy)]
pub struct Chipmunk {
    pub space_step: unsafe extern "C" fn(*mut c_void, f64),
    pub space_each_body: unsafe extern "C" fn(*mut c_void, IterFn, *mut c_void),
    pub space_each_cached_arbiter: unsafe extern "C" fn(*mut c_void, IterFn, *mut c_void),
    pub body_get_velocity: unsafe extern "C" fn(*mut c_void) -> Vect,
    pub body_set_velocity: unsafe extern "C" fn(*mut c_void, Vect),
    pub body_get_angular_velocity: unsafe extern "C" fn(*mut c_void) -> f64,
    pub body_set_angular_velocity: unsafe extern "C" fn(*mut c_void, f64),
    pub body_update_position: unsafe extern "C" fn(*mut c_void, f64),
    pub body_get_angle: unsafe extern "C" fn(*mut c_void) -> f64,
    pub body_get_position: unsafe extern "C" fn(*mut c_void) -> Vect,
    pub body_set_force: unsafe extern "C" fn(*mut c_void, Vect),
    pub body_set_torque: unsafe extern "C" fn(*mut c_void, f64),
    pub space_remove_shape: unsafe extern "C" fn(*mut c_void, *mut c_void),
    pub space_add_shape: unsafe extern "C" fn(*mut c_void, *mut c_void) -> *mut c_void,
    pub space_set_shape_id_counter: unsafe extern "C" fn(*mut c_void, usize),
    pub shape_set_filter: unsafe extern "C" fn(*mut c_void, ShapeFilter),
    pub float_array_new: unsafe extern "C" fn(i32) -> *mut FloatArray,
    pub float_array_free: unsafe extern "C" fn(*mut FloatArray),
    pub int_array_new: unsafe extern "C" fn(i32) -> *mut IntArray,
    pub int_array_free: unsafe extern "C" fn(*mut IntArray),
    pub body_get_batched: IterFn,
    pub body_set_batched: IterFn,
    pub arbiter_batched: IterFn,
    /// pymunk's field flags: ANGLE | POSITION | VELOCITY | ANGULAR_VELOCITY (a, x, y, vx, vy, w per body)
    pub f_state: i32,
    /// FORCE | TORQUE
    pub f_force: i32,
    /// VELOCITY | ANGULAR_VELOCITY
    pub f_velocity: i32,
    /// BODY_A_ID | BODY_B_ID | TOTAL_IMPULSE | NORMAL
    pub f_arbiter: i32,
}

/// The function names `Chipmunk::from_addresses` needs (Python passes `{name: address}` for these).
pub const FUNCTIONS: [&str; 23] = [
    "cpSpaceStep",
    "cpSpaceEachBody",
    "cpSpaceEachCachedArbiter",
    "cpBodyGetVelocity",
    "cpBodySetVelocity",
    "cpBodyGetAngularVelocity",
    "cpBodySetAngularVelocity",
    "cpBodyUpdatePosition",
    "cpBodyGetAngle",
    "cpBodyGetPosition",
    "cpBodySetForce",
    "cpBodySetTorque",
    "cpSpaceRemoveShape",
    "cpSpaceAddShape",
    "cpSpaceSetShapeIDCounter",
    "cpShapeSetFilter",
    "pmFloatArrayNew",
    "pmFloatArrayFree",
    "pmIntArrayNew",
    "pmIntArrayFree",
    "pmSpaceBodyGetIteratorFuncBatched",
    "pmSpaceBodySetIteratorFuncBatched",
    "pmSpaceArbiterIteratorFuncBatched",
];

impl Chipmunk {
    /// The table from `{name: address}` (every name of `FUNCTIONS`) and the flags `{ANGLE, POSITION, VELOCITY,
    /// ANGULAR_VELOCITY, FORCE, TORQUE, BODY_A_ID, BODY_B_ID, TOTAL_IMPULSE, NORMAL}`.
    ///
    /// # Safety
    /// Each address must be the named function of pymunk 7.4's `_chipmunk` library (its C signature as typed
    /// here), and the library must stay loaded while the table is used.
    pub unsafe fn from_addresses(
        addr: &HashMap<String, usize>,
        flags: &HashMap<String, i32>,
    ) -> Result<Chipmunk, String> {
        for name in FUNCTIONS {
            match addr.get(name) {
                Some(&a) if a != 0 => {}
                _ => return Err(format!("Chipmunk function {name} missing (pymunk 7.4's cffi library has it)")),
            }
        }
        let need = [
            "ANGLE", "POSITION", "VELOCITY", "ANGULAR_VELOCITY", "FORCE", "TORQUE", "BODY_A_ID", "BODY_B_ID",
            "TOTAL_IMPULSE", "NORMAL",
        ];
        for name in need {
            if !flags.contains_key(name) {
                return Err(format!("pymunk batch flag {name} missing"));
            }
        }
        let f = |n: &str| flags[n];
        macro_rules! fp {
            ($name:expr) => {
                std::mem::transmute::<usize, _>(addr[$name])
            };
        }
        Ok(Chipmunk {
            space_step: fp!("cpSpaceStep"),
            space_each_body: fp!("cpSpaceEachBody"),
            space_each_cached_arbiter: fp!("cpSpaceEachCachedArbiter"),
            body_get_velocity: fp!("cpBodyGetVelocity"),
            body_set_velocity: fp!("cpBodySetVelocity"),
            body_get_angular_velocity: fp!("cpBodyGetAngularVelocity"),
            body_set_angular_velocity: fp!("cpBodySetAngularVelocity"),
            body_update_position: fp!("cpBodyUpdatePosition"),
            body_get_angle: fp!("cpBodyGetAngle"),
            body_get_position: fp!("cpBodyGetPosition"),
            body_set_force: fp!("cpBodySetForce"),
            body_set_torque: fp!("cpBodySetTorque"),
            space_remove_shape: fp!("cpSpaceRemoveShape"),
            space_add_shape: fp!("cpSpaceAddShape"),
            space_set_shape_id_counter: fp!("cpSpaceSetShapeIDCounter"),
            shape_set_filter: fp!("cpShapeSetFilter"),
            float_array_new: fp!("pmFloatArrayNew"),
            float_array_free: fp!("pmFloatArrayFree"),
            int_array_new: fp!("pmIntArrayNew"),
            int_array_free: fp!("pmIntArrayFree"),
            body_get_batched: fp!("pmSpaceBodyGetIteratorFuncBatched"),
            body_set_batched: fp!("pmSpaceBodySetIteratorFuncBatched"),
            arbiter_batched: fp!("pmSpaceArbiterIteratorFuncBatched"),
            f_state: f("ANGLE") | f("POSITION") | f("VELOCITY") | f("ANGULAR_VELOCITY"),
            f_force: f("FORCE") | f("TORQUE"),
            f_velocity: f("VELOCITY") | f("ANGULAR_VELOCITY"),
            f_arbiter: f("BODY_A_ID") | f("BODY_B_ID") | f("TOTAL_IMPULSE") | f("NORMAL"),
        })
    }
}

/// A pymunk float array with its batched-iterator descriptor, freed on drop. Its storage may move when an
/// iterator grows it (`pmFloatArrayPush`), so read `arr` after every call.
pub struct Batch {
    cp: Chipmunk,
    pub floats: *mut FloatArray,
    pub ints: *mut IntArray,
    pub data: Box<BatchedData>,
}

impl Batch {
    /// Arrays for `nf` floats and `ni` ints (with the headroom Python's `_float_array` keeps: the storage of an
    /// array sized for its use never moves).
    pub fn new(cp: Chipmunk, nf: usize, ni: usize, fields: i32) -> Batch {
        // SAFETY: pymunk's allocators (calloc); freed in Drop with pymunk's own free functions.
        unsafe {
            let floats = (cp.float_array_new)(nf as i32 + 8);
            let ints = (cp.int_array_new)(ni as i32 + 8);
            let data = Box::new(BatchedData { int_array: ints, float_array: floats, fields });
            Batch { cp, floats, ints, data }
        }
    }

    /// The descriptor for a batched iterator (which only reads it; the arrays it fills are C memory).
    pub fn data_ptr(&self) -> *mut c_void {
        &*self.data as *const BatchedData as *mut c_void
    }

    pub fn set_float_num(&self, v: i32) {
        unsafe { (*self.floats).num = v }
    }

    pub fn set_int_num(&self, v: i32) {
        unsafe { (*self.ints).num = v }
    }

    pub fn float_num(&self) -> usize {
        unsafe { (*self.floats).num as usize }
    }

    pub fn int_num(&self) -> usize {
        unsafe { (*self.ints).num as usize }
    }

    /// The first `n` floats (valid until the next iterator call).
    pub fn floats(&self, n: usize) -> &[f64] {
        unsafe { std::slice::from_raw_parts((*self.floats).arr, n) }
    }

    pub fn floats_mut(&mut self, n: usize) -> &mut [f64] {
        unsafe { std::slice::from_raw_parts_mut((*self.floats).arr, n) }
    }

    pub fn ints(&self, n: usize) -> &[usize] {
        unsafe { std::slice::from_raw_parts((*self.ints).arr, n) }
    }
}

impl Drop for Batch {
    fn drop(&mut self) {
        unsafe {
            (self.cp.float_array_free)(self.floats);
            (self.cp.int_array_free)(self.ints);
        }
    }
}
