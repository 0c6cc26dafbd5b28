//! The Python side of the native skills: Python values to native ones and back (exactly: vars become the skills'
//! own NamedTuples, actions `RobotAction`s), and the test API (`skill_enter`, `skill_tick`, `rules_obey`,
//! `rules_legal_point`, `rules_zones`, `skill_bench`).

use pyo3::exceptions::{PyValueError, PyZeroDivisionError};
use pyo3::prelude::*;
use pyo3::types::{PyString, PyTuple};

use super::{enter, tick, Pi, SkillEnv, SkillError, SkillKind, Spec, Value, Vars, ZERO_DIVISION};
use crate::field::Field;
use crate::game::GameSituation;
use crate::picture::{Action, Ball, Picture, Robot};
use crate::rules;

/// Team colour to the picture's team number (0 blue, 1 yellow).
pub fn team_of(s: &str) -> PyResult<u8> {
    match s {
        "blue" => Ok(0),
        "yellow" => Ok(1),
        _ => Err(PyValueError::new_err(format!(
            "team must be 'blue' or 'yellow', got {s:?}"
        ))),
    }
}

/// A `WorldState` as a picture (robots in its order) and its game situation.
pub fn picture_from_world(world: &Bound<'_, PyAny>) -> PyResult<(Picture, GameSituation)> {
    let t: f64 = world.getattr("t")?.extract()?;
    let b = world.getattr("ball")?;
    let ball = Ball {
        x: b.getattr("x")?.extract()?,
        y: b.getattr("y")?.extract()?,
        vx: b.getattr("vx")?.extract()?,
        vy: b.getattr("vy")?.extract()?,
        z: b.getattr("z")?.extract()?,
    };
    let mut robots = Vec::new();
    for item in world.getattr("robots")?.call_method0("items")?.try_iter()? {
        let (rid, r): (Bound<'_, PyAny>, Bound<'_, PyAny>) = item?.extract()?;
        let (team, id): (String, u8) = rid.extract()?;
        robots.push(Robot {
            team: team_of(&team)?,
            id,
            x: r.getattr("x")?.extract()?,
            y: r.getattr("y")?.extract()?,
            theta: r.getattr("theta")?.extract()?,
            vx: r.getattr("vx")?.extract()?,
            vy: r.getattr("vy")?.extract()?,
            w: r.getattr("w")?.extract()?,
            has_ball: r.getattr("has_ball")?.extract()?,
        });
    }
    let game = GameSituation::from_py(&world.getattr("game")?)?;
    Ok((Picture { t, ball, robots }, game))
}

/// The picture index of robot `me` (a `RobotId`).
pub fn index_of(pic: &Picture, me: &Bound<'_, PyAny>) -> PyResult<usize> {
    let (team, id): (String, u8) = me.extract()?;
    pic.find(team_of(&team)?, id)
        .ok_or_else(|| PyValueError::new_err(format!("robot {team} {id} is not in the world")))
}

impl Spec {
    /// The limits of a `RobotSpec` (None: `RobotSpec()`'s defaults, as the skills take them).
    pub fn from_py(obj: &Bound<'_, PyAny>) -> PyResult<Spec> {
        if obj.is_none() {
            return Ok(Spec::default());
        }
        let f = |k: &str| -> PyResult<f64> { obj.getattr(k)?.extract::<f64>() };
        Ok(Spec {
            radius: f("radius")?,
            center_to_dribbler: f("center_to_dribbler")?,
            max_speed: f("max_speed")?,
            max_decel: f("max_decel")?,
            max_angular_speed: f("max_angular_speed")?,
            max_angular_accel: f("max_angular_accel")?,
            max_kick_speed: f("max_kick_speed")?,
            max_chip_speed: f("max_chip_speed")?,
        })
    }
}

/// A skill argument: None, a `RobotId` (team, number), a point (x, y), or a number.
pub fn value_from_py(obj: &Bound<'_, PyAny>) -> PyResult<Value> {
    if obj.is_none() {
        return Ok(Value::None);
    }
    if let Ok(t) = obj.downcast::<PyTuple>() {
        if t.len() == 2 {
            let first = t.get_item(0)?;
            if first.is_instance_of::<PyString>() {
                let (team, id): (String, u8) = t.extract()?;
                return Ok(Value::Robot(team_of(&team)?, id));
            }
            let (x, y): (f64, f64) = t.extract()?;
            return Ok(Value::Point(x, y));
        }
        return Err(PyValueError::new_err(format!(
            "a skill argument tuple must be a point (x, y), got {t}"
        )));
    }
    match obj.extract::<f64>() {
        Ok(x) => Ok(Value::Num(x)),
        Err(_) => Err(PyValueError::new_err(format!(
            "a skill argument must be a number, a point, a robot or None, got {}",
            obj.repr()?
        ))),
    }
}

fn pi_from(obj: &Bound<'_, PyAny>) -> PyResult<Pi> {
    let (t, ix, iy, ia): (f64, f64, f64, f64) = obj.extract()?;
    Ok(Pi { t, ix, iy, ia })
}

/// A skill's NamedTuple of variables as native `Vars` (read by position, as the tuple it is).
pub fn vars_from_py(kind: SkillKind, v: &Bound<'_, PyAny>) -> PyResult<Vars> {
    use SkillKind::*;
    let item = |i: usize| v.get_item(i);
    Ok(match kind {
        GoTo => {
            let h = item(0)?;
            Vars::GoTo {
                heading: if h.is_none() { None } else { Some(h.extract()?) },
                pi: pi_from(&item(1)?)?,
            }
        }
        GetBall => Vars::GetBall {
            stage: item(0)?.extract()?,
            pi: pi_from(&item(1)?)?,
        },
        Dribble | TurnWithBall | Stop => Vars::No { t: item(0)?.extract()? },
        Kick | Chip | Pass => Vars::Kick {
            fired: item(0)?.extract()?,
            stage: item(1)?.extract()?,
            pi: pi_from(&item(2)?)?,
        },
        Receive => Vars::Receive {
            home: item(0)?.extract()?,
            pi: pi_from(&item(1)?)?,
        },
        Wait => Vars::Hold {
            home: item(0)?.extract()?,
            pi: pi_from(&item(1)?)?,
        },
        Block | Formation => Vars::Pi(pi_from(v)?),
        PlaceBall => Vars::Place {
            stage: item(0)?.extract()?,
            approach: item(1)?.extract()?,
            since: item(2)?.extract()?,
            pi: pi_from(&item(3)?)?,
        },
    })
}

/// Native `Vars` as the skill's own NamedTuple (runtime.stp.skills: GoToVars, GetBallVars, NoVars, KickVars,
/// ReceiveVars, HoldVars, PI, PlaceVars).
pub fn vars_to_py<'py>(py: Python<'py>, v: &Vars) -> PyResult<Bound<'py, PyAny>> {
    let m = py.import("runtime.stp.skills")?;
    let pi = |p: &Pi| -> PyResult<Bound<'py, PyAny>> { m.getattr("PI")?.call1((p.t, p.ix, p.iy, p.ia)) };
    match v {
        Vars::GoTo { heading, pi: p } => m.getattr("GoToVars")?.call1((*heading, pi(p)?)),
        Vars::GetBall { stage, pi: p } => m.getattr("GetBallVars")?.call1((*stage, pi(p)?)),
        Vars::No { t } => m.getattr("NoVars")?.call1((*t,)),
        Vars::Kick { fired, stage, pi: p } => m.getattr("KickVars")?.call1((*fired, *stage, pi(p)?)),
        Vars::Receive { home, pi: p } => m.getattr("ReceiveVars")?.call1((*home, pi(p)?)),
        Vars::Hold { home, pi: p } => m.getattr("HoldVars")?.call1((*home, pi(p)?)),
        Vars::Pi(p) => pi(p),
        Vars::Place {
            stage,
            approach,
            since,
            pi: p,
        } => m.getattr("PlaceVars")?.call1((*stage, *approach, *since, pi(p)?)),
    }
}

/// A native action as `RobotAction`.
pub fn action_to_py<'py>(py: Python<'py>, a: &Action) -> PyResult<Bound<'py, PyAny>> {
    let cls = py.import("runtime.world.types")?.getattr("RobotAction")?;
    let frame = if a.robot_frame { "robot" } else { "field" };
    cls.call1((a.vx, a.vy, a.w, frame, a.kick_speed, a.chip, a.dribbler))
}

/// A `RobotAction` (or any 7-tuple of its fields) as a native action.
pub fn action_from_py(obj: &Bound<'_, PyAny>) -> PyResult<Action> {
    let (vx, vy, w, frame, kick_speed, chip, dribbler): (f64, f64, f64, String, f64, bool, bool) = obj.extract()?;
    Ok(Action {
        vx,
        vy,
        w,
        robot_frame: frame == "robot",
        kick_speed,
        chip,
        dribbler,
    })
}

/// A skill error as the Python exception the Python skill raises.
pub fn py_err(e: SkillError) -> PyErr {
    if e.0 == ZERO_DIVISION {
        PyZeroDivisionError::new_err(e.0)
    } else {
        PyValueError::new_err(e.0)
    }
}

fn kind_of(name: &str) -> PyResult<SkillKind> {
    SkillKind::from_name(name).ok_or_else(|| {
        PyValueError::new_err(format!(
            "{name:?} is not a built-in skill: only built-ins run natively (plugin skills \
                                       run in Python)"
        ))
    })
}

struct Inputs {
    kind: SkillKind,
    pic: Picture,
    game: GameSituation,
    field: Field,
    me: usize,
    spec: Spec,
    args: Vec<Value>,
    opp_goal: (f64, f64),
}

#[allow(clippy::too_many_arguments)]
fn inputs(
    kind: &str,
    world: &Bound<'_, PyAny>,
    field: &Bound<'_, PyAny>,
    me: &Bound<'_, PyAny>,
    spec: &Bound<'_, PyAny>,
    args: &Bound<'_, PyAny>,
    opp_goal: Option<(f64, f64)>,
) -> PyResult<Inputs> {
    let kind = kind_of(kind)?;
    let (pic, game) = picture_from_world(world)?;
    let field = Field::from_py(field)?;
    let me = index_of(&pic, me)?;
    let spec = Spec::from_py(spec)?;
    let args = args
        .try_iter()?
        .map(|a| value_from_py(&a?))
        .collect::<PyResult<Vec<_>>>()?;
    let opp_goal = opp_goal.unwrap_or_else(|| field.regions[4].anchor());
    Ok(Inputs {
        kind,
        pic,
        game,
        field,
        me,
        spec,
        args,
        opp_goal,
    })
}

impl Inputs {
    fn env(&self, entered_at: f64) -> SkillEnv<'_> {
        SkillEnv {
            pic: &self.pic,
            game: &self.game,
            field: &self.field,
            me: self.me,
            spec: &self.spec,
            entered_at,
            opp_goal: self.opp_goal,
        }
    }
}

/// The native `enter` of built-in skill `kind` for robot `me` of `world`; args in signature order.
#[pyfunction]
#[pyo3(signature = (kind, world, field, me, spec, args, entered_at=0.0, opp_goal=None))]
#[allow(clippy::too_many_arguments)]
fn skill_enter<'py>(
    py: Python<'py>,
    kind: &str,
    world: &Bound<'py, PyAny>,
    field: &Bound<'py, PyAny>,
    me: &Bound<'py, PyAny>,
    spec: &Bound<'py, PyAny>,
    args: &Bound<'py, PyAny>,
    entered_at: f64,
    opp_goal: Option<(f64, f64)>,
) -> PyResult<Bound<'py, PyAny>> {
    let inp = inputs(kind, world, field, me, spec, args, opp_goal)?;
    let v = enter(inp.kind, &inp.env(entered_at), &inp.args).map_err(py_err)?;
    vars_to_py(py, &v)
}

/// The native tick (`run(ctx, V, *args)`) of built-in skill `kind`: -> (RobotAction, V', busy).
#[pyfunction]
#[pyo3(signature = (kind, world, field, me, spec, args, vars, entered_at=0.0, opp_goal=None))]
#[allow(clippy::too_many_arguments)]
fn skill_tick<'py>(
    py: Python<'py>,
    kind: &str,
    world: &Bound<'py, PyAny>,
    field: &Bound<'py, PyAny>,
    me: &Bound<'py, PyAny>,
    spec: &Bound<'py, PyAny>,
    args: &Bound<'py, PyAny>,
    vars: &Bound<'py, PyAny>,
    entered_at: f64,
    opp_goal: Option<(f64, f64)>,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>, bool)> {
    let inp = inputs(kind, world, field, me, spec, args, opp_goal)?;
    let v = vars_from_py(inp.kind, vars)?;
    let (a, v, busy) = tick(inp.kind, &inp.env(entered_at), &inp.args, &v).map_err(py_err)?;
    Ok((action_to_py(py, &a)?, vars_to_py(py, &v)?, busy))
}

/// Seconds per native tick of `kind` on these inputs, over `n` ticks (the inputs converted once, the variables fed
/// back as a tactic would): the micro-benchmark of the native side alone.
#[pyfunction]
#[pyo3(signature = (kind, world, field, me, spec, args, vars, n, entered_at=0.0, opp_goal=None, with_obey=false))]
#[allow(clippy::too_many_arguments)]
fn skill_bench(
    kind: &str,
    world: &Bound<'_, PyAny>,
    field: &Bound<'_, PyAny>,
    me: &Bound<'_, PyAny>,
    spec: &Bound<'_, PyAny>,
    args: &Bound<'_, PyAny>,
    vars: &Bound<'_, PyAny>,
    n: usize,
    entered_at: f64,
    opp_goal: Option<(f64, f64)>,
    with_obey: bool,
) -> PyResult<f64> {
    let inp = inputs(kind, world, field, me, spec, args, opp_goal)?;
    let v0 = vars_from_py(inp.kind, vars)?;
    let env = inp.env(entered_at);
    let start = std::time::Instant::now();
    let mut sink = 0.0;
    for _ in 0..n {
        let (mut a, _, _) = tick(inp.kind, &env, &inp.args, std::hint::black_box(&v0)).map_err(py_err)?;
        if with_obey {
            // the controller's rules::obey outside open play, as obey_rules calls it
            a = rules::obey(
                &inp.game,
                &inp.pic,
                &inp.field,
                inp.me,
                a,
                None,
                None,
                inp.spec.radius,
                rules::MARGIN,
            );
        }
        sink += a.vx;
    }
    std::hint::black_box(sink);
    Ok(start.elapsed().as_secs_f64() / n.max(1) as f64)
}

fn kicker_index(pic: &Picture, kicker: Option<&Bound<'_, PyAny>>) -> PyResult<Option<usize>> {
    match kicker {
        Some(k) if !k.is_none() => Ok(Some(index_of(pic, k)?)),
        _ => Ok(None),
    }
}

/// `rules.obey` natively (the world's game situation): -> RobotAction.
#[pyfunction]
#[pyo3(signature = (world, field, me, action, keeper=None, kicker=None, radius=rules::ROBOT_RADIUS, margin=rules::MARGIN))]
#[allow(clippy::too_many_arguments)]
fn rules_obey<'py>(
    py: Python<'py>,
    world: &Bound<'py, PyAny>,
    field: &Bound<'py, PyAny>,
    me: &Bound<'py, PyAny>,
    action: &Bound<'py, PyAny>,
    keeper: Option<i64>,
    kicker: Option<Bound<'py, PyAny>>,
    radius: f64,
    margin: f64,
) -> PyResult<Bound<'py, PyAny>> {
    let (pic, game) = picture_from_world(world)?;
    let field = Field::from_py(field)?;
    let i = index_of(&pic, me)?;
    let k = kicker_index(&pic, kicker.as_ref())?;
    let a = rules::obey(
        &game,
        &pic,
        &field,
        i,
        action_from_py(action)?,
        keeper,
        k,
        radius,
        margin,
    );
    action_to_py(py, &a)
}

/// `rules.legal_point` natively.
#[pyfunction]
#[pyo3(signature = (world, field, me, point, keeper=None, kicker=None, radius=rules::ROBOT_RADIUS, margin=rules::MARGIN))]
#[allow(clippy::too_many_arguments)]
fn rules_legal_point(
    world: &Bound<'_, PyAny>,
    field: &Bound<'_, PyAny>,
    me: &Bound<'_, PyAny>,
    point: (f64, f64),
    keeper: Option<i64>,
    kicker: Option<Bound<'_, PyAny>>,
    radius: f64,
    margin: f64,
) -> PyResult<(f64, f64)> {
    let (pic, game) = picture_from_world(world)?;
    let field = Field::from_py(field)?;
    let i = index_of(&pic, me)?;
    let k = kicker_index(&pic, kicker.as_ref())?;
    Ok(rules::legal_point(
        &game, &pic, &field, i, point, keeper, k, radius, margin,
    ))
}

type ZoneTuple = (&'static str, &'static str, f64, f64, f64, f64, f64, f64, f64);

/// `rules.zones` natively, as tuples of `Zone`'s fields (rule, kind, a, b, c, d, e, vx, vy).
#[pyfunction]
#[pyo3(signature = (world, field, me, keeper=None, kicker=None, radius=rules::ROBOT_RADIUS))]
fn rules_zones(
    world: &Bound<'_, PyAny>,
    field: &Bound<'_, PyAny>,
    me: &Bound<'_, PyAny>,
    keeper: Option<i64>,
    kicker: Option<Bound<'_, PyAny>>,
    radius: f64,
) -> PyResult<Vec<ZoneTuple>> {
    let (pic, game) = picture_from_world(world)?;
    let field = Field::from_py(field)?;
    let i = index_of(&pic, me)?;
    let k = kicker_index(&pic, kicker.as_ref())?;
    let zs = rules::zones(&game, &pic, &field, i, keeper, k, radius);
    Ok(zs
        .as_slice()
        .iter()
        .map(|z| {
            let kind = match z.kind {
                rules::Kind::Disk => "disk",
                rules::Kind::Capsule => "capsule",
                rules::Kind::Box => "box",
                rules::Kind::XMax => "x_max",
                rules::Kind::XMin => "x_min",
            };
            (z.rule.name(), kind, z.a, z.b, z.c, z.d, z.e, z.vx, z.vy)
        })
        .collect())
}

/// The built-in skills' names and parameters in signature order.
#[pyfunction]
fn native_skills() -> Vec<(&'static str, Vec<&'static str>)> {
    super::KINDS.iter().map(|(_, n, p)| (*n, p.to_vec())).collect()
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(skill_enter, m)?)?;
    m.add_function(wrap_pyfunction!(skill_tick, m)?)?;
    m.add_function(wrap_pyfunction!(skill_bench, m)?)?;
    m.add_function(wrap_pyfunction!(rules_obey, m)?)?;
    m.add_function(wrap_pyfunction!(rules_legal_point, m)?)?;
    m.add_function(wrap_pyfunction!(rules_zones, m)?)?;
    m.add_function(wrap_pyfunction!(native_skills, m)?)?;
    Ok(())
}
