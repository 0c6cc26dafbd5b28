//! The native core of tactic-dsl (issue 25): the hot path of one planner expansion in Rust, called from the
//! Python runtime as `runtime._native`. Python stays the reference implementation and the fallback
//! (`--core python|native`, runtime/core.py); every native part must give bit-identical results to it.
//!
//! Modules follow the expansion's pipeline: `picture` (the world as flat data the tactics read), `rng`
//! (numpy's PCG64 stream, so both cores draw the same numbers), and the parts added by later work.

use pyo3::prelude::*;

pub mod chipmunk;
pub mod controller;
pub mod expr;
pub mod field;
pub mod obstacle;
pub mod game;
pub mod picture;
pub mod pymath;
pub mod rng;
pub mod rules;
pub mod tactic;
pub mod world;
pub mod tree;
pub mod skills;

/// The crate's version, so Python can tell an out-of-date build from the source it runs with.
#[pyfunction]
fn version() -> &'static str {
    env!("CARGO_PKG_VERSION")
}

/// ABI tag of the native data layout: bumped whenever a struct shared with Python changes shape.
pub const LAYOUT: u32 = 1;

#[pyfunction]
fn layout() -> u32 {
    LAYOUT
}

/// CRC-32 of the source this extension was built from (build.rs), compared with the checkout by runtime/core.py.
#[pyfunction]
fn source_crc() -> &'static str {
    env!("TACTIC_NATIVE_SOURCE_CRC")
}

/// `math.hypot` and Python's float `%` as the native core computes them (for the bit-identity tests).
#[pyfunction]
fn py_hypot(x: f64, y: f64) -> f64 {
    pymath::hypot(x, y)
}

#[pyfunction]
fn py_mod(a: f64, b: f64) -> f64 {
    pymath::py_mod(a, b)
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(version, m)?)?;
    m.add_function(wrap_pyfunction!(layout, m)?)?;
    m.add_function(wrap_pyfunction!(source_crc, m)?)?;
    m.add_function(wrap_pyfunction!(py_hypot, m)?)?;
    m.add_function(wrap_pyfunction!(py_mod, m)?)?;
    rng::register(m)?;
    game::register(m)?;
    skills::py::register(m)?;
    field::register(m)?;
    expr::register(m)?;
    tactic::register(m)?;
    world::py::register(m)?;
    tree::register(m)?;
    controller::register(m)?;
    Ok(())
}
