//! The SSL field and its named regions natively (runtime/world/field.py): `Field` (the dimensions) and `Region`
//! (Rect, Circle, Segment with `contains`, `anchor`, `sample`), the same float operations in the same order as
//! the Python classes, so membership tests and anchors are bit-identical.

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::pymath::hypot;
use crate::rng::Pcg64;

/// The region names of `Field.regions`, in its order (`REGION_NAMES` in runtime/world/field.py).
pub const REGION_NAMES: [&str; 10] = [
    "field",
    "own_half",
    "opponent_half",
    "own_goal",
    "opponent_goal",
    "own_goal_mouth",
    "opponent_goal_mouth",
    "own_defense_area",
    "opponent_defense_area",
    "center_circle",
];

/// Python's `max(a, b)` of floats: `b` only when `b > a` (so a NaN first argument stays, a NaN second is dropped).
#[inline]
pub fn py_max(a: f64, b: f64) -> f64 {
    if b > a {
        b
    } else {
        a
    }
}

/// Python's `min(a, b)` of floats: `b` only when `b < a`.
#[inline]
pub fn py_min(a: f64, b: f64) -> f64 {
    if b < a {
        b
    } else {
        a
    }
}

/// numpy's `Generator.uniform(low, high)`: `low + (high - low) * random()`.
#[inline]
pub fn uniform(rng: &mut Pcg64, low: f64, high: f64) -> f64 {
    let scale = high - low;
    low + scale * rng.next_f64()
}

/// A named place on the field (runtime/world/field.py's Rect, Circle and Segment).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Region {
    /// Axis-aligned rectangle; `anchor` is the point that stands for it in distances (its centre if None).
    Rect { x0: f64, y0: f64, x1: f64, y1: f64, anchor: Option<(f64, f64)> },
    Circle { cx: f64, cy: f64, r: f64 },
    /// A line segment (a goal mouth).
    Segment { x0: f64, y0: f64, x1: f64, y1: f64 },
}

impl Region {
    /// Whether (x, y) lies in the region grown by `margin` (`Region.contains`).
    pub fn contains(&self, x: f64, y: f64, margin: f64) -> bool {
        match *self {
            Region::Rect { x0, y0, x1, y1, .. } => {
                x0 - margin <= x && x <= x1 + margin && y0 - margin <= y && y <= y1 + margin
            }
            Region::Circle { cx, cy, r } => hypot(x - cx, y - cy) <= r + margin,
            Region::Segment { x0, y0, x1, y1 } => {
                let (dx, dy) = (x1 - x0, y1 - y0);
                let n2 = dx * dx + dy * dy;
                let u = if n2 == 0.0 { 0.0 } else { py_max(0.0, py_min(1.0, ((x - x0) * dx + (y - y0) * dy) / n2)) };
                hypot(x - (x0 + u * dx), y - (y0 + u * dy)) <= py_max(margin, 1e-9)
            }
        }
    }

    /// The point that stands for the region (`Region.anchor`).
    pub fn anchor(&self) -> (f64, f64) {
        match *self {
            Region::Rect { anchor: Some(a), .. } => a,
            Region::Rect { x0, y0, x1, y1, anchor: None } | Region::Segment { x0, y0, x1, y1 } => {
                ((x0 + x1) / 2.0, (y0 + y1) / 2.0)
            }
            Region::Circle { cx, cy, .. } => (cx, cy),
        }
    }

    /// A uniform draw in the region (`Region.sample(rng)`), consuming the same numbers from the stream.
    pub fn sample(&self, rng: &mut Pcg64) -> (f64, f64) {
        match *self {
            Region::Rect { x0, y0, x1, y1, .. } => {
                let x = uniform(rng, x0, x1);
                (x, uniform(rng, y0, y1))
            }
            Region::Circle { cx, cy, r } => {
                let rad = r * uniform(rng, 0.0, 1.0).sqrt();
                let a = uniform(rng, -std::f64::consts::PI, std::f64::consts::PI);
                (cx + rad * a.cos(), cy + rad * a.sin())
            }
            Region::Segment { x0, y0, x1, y1 } => {
                let u = uniform(rng, 0.0, 1.0);
                (x0 + u * (x1 - x0), y0 + u * (y1 - y0))
            }
        }
    }

    /// A region from a Python `Rect`, `Circle` or `Segment` (by class name; anything else is refused).
    pub fn from_py(obj: &Bound<'_, PyAny>) -> PyResult<Region> {
        let cls = obj.get_type().name()?.to_string();
        let f = |k: &str| -> PyResult<f64> { obj.getattr(k)?.extract::<f64>() };
        match cls.as_str() {
            "Rect" => {
                let a = obj.getattr("anchor_point")?;
                let anchor = if a.is_none() { None } else { Some(a.extract::<(f64, f64)>()?) };
                Ok(Region::Rect { x0: f("x0")?, y0: f("y0")?, x1: f("x1")?, y1: f("y1")?, anchor })
            }
            "Circle" => Ok(Region::Circle { cx: f("cx")?, cy: f("cy")?, r: f("r")? }),
            "Segment" => Ok(Region::Segment { x0: f("x0")?, y0: f("y0")?, x1: f("x1")?, y1: f("y1")? }),
            _ => Err(PyValueError::new_err(format!(
                "region of type {cls} has no native form: only runtime.world.field Rect, Circle and Segment do"
            ))),
        }
    }
}

/// The field's dimensions (runtime/world/field.py `Field`, metres) and its named regions.
#[derive(Clone, Debug, PartialEq)]
pub struct Field {
    pub length: f64,
    pub width: f64,
    pub goal_width: f64,
    pub goal_depth: f64,
    pub goal_wall: f64,
    pub defense_depth: f64,
    pub defense_width: f64,
    pub margin_touch: f64,
    pub margin_goal: f64,
    pub center_radius: f64,
    /// `Field.regions` in the order of `REGION_NAMES`.
    pub regions: [Region; 10],
}

impl Field {
    /// A field of these dimensions with its regions computed as `Field.regions` computes them.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        length: f64,
        width: f64,
        goal_width: f64,
        goal_depth: f64,
        goal_wall: f64,
        defense_depth: f64,
        defense_width: f64,
        margin_touch: f64,
        margin_goal: f64,
        center_radius: f64,
    ) -> Field {
        let (hl, hw, gw, gd) = (length / 2.0, width / 2.0, goal_width / 2.0, goal_depth);
        let (dd, dw) = (defense_depth, defense_width / 2.0);
        let rect = |x0: f64, y0: f64, x1: f64, y1: f64| Region::Rect { x0, y0, x1, y1, anchor: None };
        let regions = [
            rect(-hl, -hw, hl, hw),
            rect(-hl, -hw, 0.0, hw),
            rect(0.0, -hw, hl, hw),
            Region::Rect { x0: -hl - gd, y0: -gw, x1: -hl, y1: gw, anchor: Some((-hl, 0.0)) },
            Region::Rect { x0: hl, y0: -gw, x1: hl + gd, y1: gw, anchor: Some((hl, 0.0)) },
            Region::Segment { x0: -hl, y0: -gw, x1: -hl, y1: gw },
            Region::Segment { x0: hl, y0: -gw, x1: hl, y1: gw },
            Region::Rect { x0: -hl, y0: -dw, x1: -hl + dd, y1: dw, anchor: Some((-hl, 0.0)) },
            Region::Rect { x0: hl - dd, y0: -dw, x1: hl, y1: dw, anchor: Some((hl, 0.0)) },
            Region::Circle { cx: 0.0, cy: 0.0, r: center_radius },
        ];
        Field {
            length,
            width,
            goal_width,
            goal_depth,
            goal_wall,
            defense_depth,
            defense_width,
            margin_touch,
            margin_goal,
            center_radius,
            regions,
        }
    }

    /// Division B (`Field()`), the default field.
    pub fn division_b() -> Field {
        Field::new(9.0, 6.0, 1.0, 0.18, 0.02, 1.0, 2.0, 0.3, 0.3, 0.5)
    }

    /// Division A (`Field.division("A")`).
    pub fn division_a() -> Field {
        Field::new(12.0, 9.0, 1.8, 0.18, 0.02, 1.8, 3.6, 0.3, 0.6, 0.5)
    }

    pub fn half_length(&self) -> f64 {
        self.length / 2.0
    }

    pub fn half_width(&self) -> f64 {
        self.width / 2.0
    }

    /// x of the end walls (behind the goals).
    pub fn wall_x(&self) -> f64 {
        self.half_length() + self.margin_goal
    }

    /// y of the side walls.
    pub fn wall_y(&self) -> f64 {
        self.half_width() + self.margin_touch
    }

    /// The index of a region name in `REGION_NAMES`.
    pub fn region_index(name: &str) -> Option<usize> {
        REGION_NAMES.iter().position(|n| *n == name)
    }

    /// The region of that name, if the field has one.
    pub fn region(&self, name: &str) -> Option<&Region> {
        Field::region_index(name).map(|i| &self.regions[i])
    }

    /// The field of a Python `runtime.world.field.Field`: its dimensions, and its regions as `field.regions` gives
    /// them (the Python objects' own numbers).
    pub fn from_py(obj: &Bound<'_, PyAny>) -> PyResult<Field> {
        let f = |k: &str| -> PyResult<f64> { obj.getattr(k)?.extract::<f64>() };
        let mut field = Field::new(
            f("length")?,
            f("width")?,
            f("goal_width")?,
            f("goal_depth")?,
            f("goal_wall")?,
            f("defense_depth")?,
            f("defense_width")?,
            f("margin_touch")?,
            f("margin_goal")?,
            f("center_radius")?,
        );
        let regions = obj.getattr("regions")?;
        for (i, name) in REGION_NAMES.iter().enumerate() {
            field.regions[i] = Region::from_py(&regions.get_item(*name)?)?;
        }
        Ok(field)
    }
}

/// The native field as Python sees it (for tests): region membership, anchors and draws by region name.
#[pyclass(name = "NativeField", module = "runtime._native", frozen)]
pub struct PyField {
    pub field: Field,
}

impl PyField {
    fn get(&self, name: &str) -> PyResult<&Region> {
        self.field.region(name).ok_or_else(|| {
            PyValueError::new_err(format!("unknown region {name:?}: the field has {}", REGION_NAMES.join(", ")))
        })
    }
}

#[pymethods]
impl PyField {
    /// `NativeField(field)` from a Python `runtime.world.field.Field`.
    #[new]
    fn py_new(field: &Bound<'_, PyAny>) -> PyResult<Self> {
        Ok(PyField { field: Field::from_py(field)? })
    }

    /// `NativeField.computed(field)`: the regions computed natively from the dimensions (not read from Python).
    #[staticmethod]
    fn computed(field: &Bound<'_, PyAny>) -> PyResult<Self> {
        let f = Field::from_py(field)?;
        let g = Field::new(
            f.length,
            f.width,
            f.goal_width,
            f.goal_depth,
            f.goal_wall,
            f.defense_depth,
            f.defense_width,
            f.margin_touch,
            f.margin_goal,
            f.center_radius,
        );
        Ok(PyField { field: g })
    }

    #[pyo3(signature = (name, x, y, margin = 0.0))]
    fn contains(&self, name: &str, x: f64, y: f64, margin: f64) -> PyResult<bool> {
        Ok(self.get(name)?.contains(x, y, margin))
    }

    fn anchor(&self, name: &str) -> PyResult<(f64, f64)> {
        Ok(self.get(name)?.anchor())
    }

    /// `n` draws of `region.sample` from a PCG64 state (numpy's `state`, `inc`); -> (points, state after).
    fn sample(&self, name: &str, state: u128, inc: u128, n: usize) -> PyResult<(Vec<(f64, f64)>, u128)> {
        let r = self.get(name)?;
        let mut g = Pcg64::new(state, inc);
        let v = (0..n).map(|_| r.sample(&mut g)).collect();
        Ok((v, g.state))
    }

    #[getter]
    fn wall_x(&self) -> f64 {
        self.field.wall_x()
    }

    #[getter]
    fn wall_y(&self) -> f64 {
        self.field.wall_y()
    }

    /// The regions as plain tuples: (name, kind, numbers), to compare with the Python objects.
    fn regions(&self) -> Vec<(String, String, Vec<f64>)> {
        REGION_NAMES
            .iter()
            .zip(self.field.regions.iter())
            .map(|(n, r)| {
                let (kind, v) = match *r {
                    Region::Rect { x0, y0, x1, y1, anchor } => {
                        let (ax, ay) = anchor.unwrap_or((f64::NAN, f64::NAN));
                        ("Rect", vec![x0, y0, x1, y1, ax, ay])
                    }
                    Region::Circle { cx, cy, r } => ("Circle", vec![cx, cy, r]),
                    Region::Segment { x0, y0, x1, y1 } => ("Segment", vec![x0, y0, x1, y1]),
                };
                (n.to_string(), kind.to_string(), v)
            })
            .collect()
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyField>()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regions_of_division_b() {
        let f = Field::division_b();
        assert!(f.region("field").unwrap().contains(4.5, -3.0, 0.0));
        assert!(!f.region("field").unwrap().contains(4.51, 0.0, 0.0));
        assert!(f.region("field").unwrap().contains(4.51, 0.0, 0.02));
        assert_eq!(f.region("own_goal").unwrap().anchor(), (-4.5, 0.0));
        assert_eq!(f.region("own_half").unwrap().anchor(), (-2.25, 0.0));
        assert!(f.region("center_circle").unwrap().contains(0.3, 0.4, 0.0));
        assert!(!f.region("center_circle").unwrap().contains(0.3, 0.41, 0.0));
        // a segment holds only its own points (within 1e-9), or those within the margin
        let mouth = f.region("opponent_goal_mouth").unwrap();
        assert!(mouth.contains(4.5, 0.2, 0.0));
        assert!(!mouth.contains(4.49, 0.2, 0.0));
        assert!(mouth.contains(4.49, 0.2, 0.011));
        assert_eq!(f.wall_x(), 4.8);
        assert_eq!(Field::division_a().region("opponent_defense_area").unwrap().anchor(), (6.0, 0.0));
    }

    #[test]
    fn python_min_max_keep_nan_as_python_does() {
        assert!(py_max(f64::NAN, 1.0).is_nan());
        assert_eq!(py_max(1.0, f64::NAN), 1.0);
        assert_eq!(py_min(1.0, f64::NAN), 1.0);
        assert_eq!(py_max(-0.0, 0.0).to_bits(), (-0.0f64).to_bits());
    }
}
