//! The tactic automaton natively: Python's `BoundTactic` (runtime/stp/tactics.py) and the state functions
//! runtime/stp/codegen.py compiles from it, step for step and draw for draw. A tick evaluates the active state's
//! clauses in order; the first that holds draws its branch (one `random()` when it has more than one), enters
//! the target (its `let`s, its sampled arguments, the skill's `enter` or the sub-tactic's start) and runs the
//! target's skill without clauses; else the active skill (or sub-tactic) runs. The context's fields are set in
//! the order Python sets them, so a guard sees what it would see in Python.

use std::sync::Arc;

use super::value::{Env, Expr, Outcome, Skill, TErr, TState, Value, Vars};
use crate::picture::Action;

pub type E = Arc<dyn Expr>;

/// A distribution a sampled argument or `let` is drawn from when its state is entered.
pub enum Sampler {
    /// `uniform(a, b)` of numbers or points: one `random()`.
    Uniform(E, E),
    /// `normal(mean, sd)`: numpy's `standard_normal` (one for a number, two for a point), drawn by numpy.
    Normal(E, E),
    /// `choice(a, b, ...)`: `integers(n)`, then the chosen expression alone is evaluated.
    Choice(Vec<E>),
    /// `uniform_in(region)`: the region's `sample` natively when the expression gives a native region, else
    /// Python's sampler (the second field) for a region object.
    UniformIn(E, pyo3::Py<pyo3::PyAny>),
    /// Python's sampler `fn(ctx, rng)` (a region's `uniform_in`, anything not native): the generator's state is
    /// handed to numpy and taken back.
    Py(pyo3::Py<pyo3::PyAny>),
}

pub enum LetValue {
    Expr(E),
    Sample(Sampler),
}

pub struct Let {
    pub slot: usize,
    pub name: String,
    pub value: LetValue,
}

/// A skill argument: one value for the run, an expression evaluated every tick, or a sample drawn on entry.
pub enum Arg {
    Fixed(Value),
    Live { name: String, expr: E, point: bool },
    Sampled { k: usize, point: bool },
}

/// How a skill runs: natively (n3's skills) or by calling Python's skill (a plugin; the argument dict is made
/// in Python: `enter(ctx, samples)`, `tick(ctx, samples, V)`).
pub enum SkillOp {
    Native { skill: Arc<dyn Skill>, args: Vec<Arg> },
    Py { enter: pyo3::Py<pyo3::PyAny>, tick: pyo3::Py<pyo3::PyAny> },
}

pub enum Body {
    /// a terminal or skill-less state: the stop action
    Stop,
    Skill(SkillOp),
    Child(Arc<Tactic>),
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Skill,
    Tactic,
    Success,
    Failure,
}

pub struct Clause {
    pub cond: E,
    pub branches: Vec<(E, usize)>,
    pub text: Arc<str>,
}

pub struct State {
    pub name: Arc<str>,
    pub kind: Kind,
    pub skill_name: String,
    pub clauses: Vec<Clause>,
    pub lets: Vec<Let>,
    pub samplers: Vec<Sampler>,
    /// the sampled skill arguments: (name, sample index), checked finite on entry
    pub sampled: Vec<(String, usize)>,
    pub body: Body,
}

pub struct Tactic {
    pub name: Arc<str>,
    /// the robot it runs on, as messages name it (`blue1`)
    pub robot: String,
    pub states: Vec<State>,
    pub start: usize,
    pub lets: Vec<Let>,
    pub n_memory: usize,
}

/// One state change (Python's `Switch` without the robot, which the caller knows).
#[derive(Clone, Debug)]
pub struct SwitchRec {
    pub t: f64,
    pub tactic: Arc<str>,
    pub source: Arc<str>,
    pub target: Arc<str>,
    pub why: Arc<str>,
    pub probability: f64,
}

pub type Tick = (Action, TState, Option<SwitchRec>);

/// Arguments a skill call takes inline (more go to the heap).
const ARGS: usize = 8;

/// A skill call's argument values, in order: inline up to [`ARGS`], so that a tick makes no heap allocation.
pub struct ArgBuf {
    inline: [Value; ARGS],
    n: usize,
    more: Vec<Value>,
}

impl ArgBuf {
    fn new() -> Self {
        ArgBuf { inline: [const { Value::None }; ARGS], n: 0, more: Vec::new() }
    }

    fn push(&mut self, v: Value) {
        if self.n < ARGS {
            self.inline[self.n] = v;
            self.n += 1;
        } else {
            if self.more.is_empty() {
                self.more.extend(self.inline.iter().cloned());
            }
            self.more.push(v);
        }
    }

    fn as_slice(&self) -> &[Value] {
        if self.more.is_empty() { &self.inline[..self.n] } else { &self.more }
    }
}

impl TState {
    /// This state with new skill variables and busy flag (state, entry time, samples, memory kept; the old
    /// variables are not copied only to be replaced).
    fn with(&self, vars: Vars, busy: bool) -> TState {
        TState { state: self.state, entered_at: self.entered_at, samples: self.samples.clone(), vars, busy,
                 memory: self.memory.clone() }
    }
}

impl Tactic {
    /// `BoundTactic.finished`.
    pub fn finished(&self, ts: &TState) -> Outcome {
        match self.states[ts.state as usize].kind {
            Kind::Success => Outcome::Success,
            Kind::Failure => Outcome::Failure,
            _ => Outcome::None,
        }
    }

    /// Whether every part runs without Python (else: the first part that does not, for the reason).
    pub fn python_part(&self) -> Option<String> {
        let expr_py = |e: &E| e.needs_python();
        let sampler_py = |s: &Sampler| match s {
            Sampler::Uniform(a, b) => expr_py(a) || expr_py(b),
            Sampler::Normal(..) | Sampler::Py(_) => true,
            Sampler::UniformIn(e, _) => expr_py(e),
            Sampler::Choice(v) => v.iter().any(expr_py),
        };
        let let_py = |l: &Let| match &l.value {
            LetValue::Expr(e) => expr_py(e),
            LetValue::Sample(s) => sampler_py(s),
        };
        if let Some(l) = self.lets.iter().find(|l| let_py(l)) {
            return Some(format!("tactic `{}`: `let {}` runs in Python", self.name, l.name));
        }
        for st in &self.states {
            let what = |w: &str| Some(format!("tactic `{}`, state `{}`: {w} runs in Python", self.name, st.name));
            if let Some(c) = st.clauses.iter().find(|c| expr_py(&c.cond) || c.branches.iter().any(|b| expr_py(&b.0))) {
                return what(&format!("the clause `{}`", c.text));
            }
            if let Some(l) = st.lets.iter().find(|l| let_py(l)) {
                return what(&format!("`let {}`", l.name));
            }
            if st.samplers.iter().any(sampler_py) {
                return what("a sampled argument (normal or a region's uniform)");
            }
            match &st.body {
                Body::Stop => {}
                Body::Skill(SkillOp::Py { .. }) => return what(&format!("the skill {}", st.skill_name)),
                Body::Skill(SkillOp::Native { args, .. }) => {
                    if args.iter().any(|a| matches!(a, Arg::Live { expr, .. } if expr.needs_python())) {
                        return what(&format!("an argument of {}", st.skill_name));
                    }
                }
                Body::Child(c) => {
                    if let Some(r) = c.python_part() {
                        return Some(r);
                    }
                }
            }
        }
        None
    }

    /// `BoundTactic.initial`: the tactic's own `let`s, then the start state entered.
    pub fn initial(&self, env: &mut Env<'_, '_>) -> Result<TState, TErr> {
        let mut memory = Arc::new(vec![Value::None; self.n_memory]);
        if !self.lets.is_empty() {
            memory = self.run_lets(&self.lets, memory, env, None)?;
        }
        self.enter(self.start, env, memory)
    }

    fn run_lets(&self, lets: &[Let], mut memory: Arc<Vec<Value>>, env: &mut Env<'_, '_>, k: Option<usize>
    ) -> Result<Arc<Vec<Value>>, TErr> {
        for l in lets {
            env.memory = memory.clone();
            let v = match &l.value {
                LetValue::Expr(e) => e.eval(env)?,
                LetValue::Sample(s) => self.draw_sample(s, env)?,
            };
            if !v.finite() {
                let at = match k {
                    Some(k) => format!("state `{}`", self.states[k].name),
                    None => "its start".into(),
                };
                return Err(TErr::Msg(format!(
                    "tactic `{}` on {}, {at}: the memory value `{}` is not finite ({}); is something divided by zero?",
                    self.name, self.robot, l.name, v.repr())));
            }
            drop(std::mem::replace(&mut env.memory, Arc::new(Vec::new())));
            Arc::make_mut(&mut memory)[l.slot] = v;
        }
        env.memory = memory.clone();
        Ok(memory)
    }

    /// `BoundTactic._enter`.
    pub fn enter(&self, idx: usize, env: &mut Env<'_, '_>, memory: Arc<Vec<Value>>) -> Result<TState, TErr> {
        let st = &self.states[idx];
        let t = env.pic.t;
        env.entered_at = t;
        let memory = if !st.lets.is_empty() {
            self.run_lets(&st.lets, memory, env, Some(idx))?
        } else {
            if !memory.is_empty() {
                env.memory = memory.clone();
            }
            memory
        };
        let mut samples = Vec::with_capacity(st.samplers.len());
        for s in &st.samplers {
            samples.push(self.draw_sample(s, env)?);
        }
        for (name, k) in &st.sampled {
            if !samples[*k].finite() {
                return Err(self.bad_argument(idx, name, &samples[*k]));
            }
        }
        let samples = Arc::new(samples);
        match &st.body {
            Body::Child(c) => {
                let child = c.initial(env)?;
                let busy = c.finished(&child) == Outcome::None;
                Ok(TState { state: idx as u32, entered_at: t, samples, vars: Vars::Child(Box::new(child)), busy, memory })
            }
            Body::Stop => Ok(TState { state: idx as u32, entered_at: t, samples, vars: Vars::None, busy: false, memory }),
            Body::Skill(op) => {
                let vars = match op {
                    SkillOp::Native { skill, args } => {
                        let mut a = ArgBuf::new();
                        self.args(idx, args, &samples, env, false, &mut a)?;
                        skill.enter(env, a.as_slice())?
                    }
                    SkillOp::Py { enter, .. } => super::py::call_enter(enter, env, &samples)?,
                };
                Ok(TState { state: idx as u32, entered_at: t, samples, vars, busy: true, memory })
            }
        }
    }

    /// The skill's arguments: live ones evaluated (and, on a tick, checked finite), samples taken from the state.
    /// Into `out` (on the stack for up to `ARGS` of them: a tick allocates nothing for its arguments).
    fn args(&self, k: usize, args: &[Arg], samples: &[Value], env: &mut Env<'_, '_>, check: bool, out: &mut ArgBuf
    ) -> Result<(), TErr> {
        for a in args {
            out.push(match a {
                Arg::Fixed(v) => v.clone(),
                Arg::Live { name, expr, point } => {
                    let mut v = expr.eval(env)?;
                    if *point {
                        let (x, y) = env.to_point(&v)?;
                        v = Value::Point(x, y);
                    }
                    if check && !v.finite() {
                        return Err(self.bad_argument(k, name, &v));
                    }
                    v
                }
                Arg::Sampled { k: j, point } => {
                    let v = &samples[*j];
                    if *point && !matches!(v, Value::Point(..)) {
                        let (x, y) = env.to_point(v)?;
                        Value::Point(x, y)
                    } else {
                        v.clone()
                    }
                }
            });
        }
        Ok(())
    }

    pub fn bad_argument(&self, k: usize, name: &str, v: &Value) -> TErr {
        let st = &self.states[k];
        TErr::Msg(format!("tactic `{}` on {}, state `{}`: the argument `{name}` of {} is not finite ({}); is \
                           something divided by zero?", self.name, self.robot, st.name, st.skill_name, v.repr()))
    }

    fn bad_action(&self, k: usize, a: &Action) -> TErr {
        let st = &self.states[k];
        let f = super::value::py_float_repr;
        TErr::Msg(format!("tactic `{}` on {}, state `{}`: {} gave a non-finite command (vx {}, vy {}, w {}, kick {})",
                          self.name, self.robot, st.name, st.skill_name, f(a.vx), f(a.vy), f(a.w), f(a.kick_speed)))
    }

    /// One frame (`run_k` of codegen): clauses of the active state (first that holds fires), then the active
    /// skill or sub-tactic. `clauses=false`: the skill alone (the frame the state, or the parent's, was entered).
    pub fn tick(&self, env: &mut Env<'_, '_>, ts: &TState, clauses: bool) -> Result<Tick, TErr> {
        let k = ts.state as usize;
        let st = &self.states[k];
        env.entered_at = ts.entered_at;
        env.busy = ts.busy;
        if self.n_memory > 0 {
            env.memory = ts.memory.clone();
        }
        if let Body::Child(c) = &st.body {
            env.outcome = match &ts.vars {
                Vars::Child(cts) => c.finished(cts),
                _ => Outcome::None,
            };
        }
        if clauses {
            for (ci, c) in st.clauses.iter().enumerate() {
                if c.cond.eval(env)?.truthy()? {
                    return self.switch(env, ts, k, ci);
                }
            }
        }
        match &st.body {
            Body::Child(c) => {
                let Vars::Child(cts) = &ts.vars else {
                    return Err(TErr::Msg(format!("tactic `{}`, state `{}`: no sub-tactic state", self.name, st.name)));
                };
                let (a, child, sw) = c.tick(env, cts, clauses)?;
                let busy = c.finished(&child) == Outcome::None;
                Ok((a, ts.with(Vars::Child(Box::new(child)), busy), sw))
            }
            Body::Stop => Ok((Action::STOP, ts.clone(), None)),
            Body::Skill(op) => {
                let (a, vars, busy) = match op {
                    SkillOp::Native { skill, args } => {
                        let mut values = ArgBuf::new();
                        self.args(k, args, &ts.samples, env, true, &mut values)?;
                        skill.tick(env, values.as_slice(), &ts.vars)?
                    }
                    SkillOp::Py { tick, .. } => super::py::call_tick(tick, env, &ts.samples, &ts.vars)?,
                };
                if (a.vx - a.vx) + (a.vy - a.vy) + (a.w - a.w) + (a.kick_speed - a.kick_speed) != 0.0 {
                    return Err(self.bad_action(k, &a));
                }
                Ok((a, ts.with(vars, busy), None))
            }
        }
    }

    /// `BoundTactic.switch`: clause `ci` of state `k` fired.
    fn switch(&self, env: &mut Env<'_, '_>, ts: &TState, k: usize, ci: usize) -> Result<Tick, TErr> {
        let st = &self.states[k];
        let c = &st.clauses[ci];
        let (target, probability) = self.draw_branch(&c.branches, env)?;
        let sw = SwitchRec {
            t: env.pic.t,
            tactic: self.name.clone(),
            source: st.name.clone(),
            target: self.states[target].name.clone(),
            why: c.text.clone(),
            probability,
        };
        let nts = self.enter(target, env, ts.memory.clone())?;
        if matches!(self.states[target].body, Body::Stop) {
            return Ok((Action::STOP, nts, Some(sw)));
        }
        let (a, nts, _) = self.tick(env, &nts, false)?;
        Ok((a, nts, Some(sw)))
    }

    /// `BoundTactic._draw`.
    fn draw_branch(&self, branches: &[(E, usize)], env: &mut Env<'_, '_>) -> Result<(usize, f64), TErr> {
        if branches.len() == 1 {
            return Ok((branches[0].1, 1.0));
        }
        let u = env.rng.get()?.random();
        let mut acc = 0.0;
        for (f, target) in branches {
            let p = f.eval(env)?.as_f64()?;
            acc += p;
            if u < acc {
                return Ok((*target, p));
            }
        }
        let (f, target) = branches.last().expect("a clause has a branch");
        Ok((*target, f.eval(env)?.as_f64()?))
    }

    /// `closures.bind_sample`'s samplers.
    fn draw_sample(&self, s: &Sampler, env: &mut Env<'_, '_>) -> Result<Value, TErr> {
        match s {
            Sampler::Uniform(fa, fb) => {
                let a = fa.eval(env)?;
                let b = fb.eval(env)?;
                let u = env.rng.get()?.random();
                if a.is_number() && b.is_number() {
                    let (x, y) = (a.as_f64()?, b.as_f64()?);
                    return Ok(Value::Num(x + u * (y - x)));
                }
                let (pa, pb) = (env.to_point(&a)?, env.to_point(&b)?);
                Ok(Value::Point(pa.0 + u * (pb.0 - pa.0), pa.1 + u * (pb.1 - pa.1)))
            }
            Sampler::Normal(fm, fsd) => {
                let mean = fm.eval(env)?;
                let sd0 = fsd.eval(env)?.as_f64()?;
                let sd = if sd0 > 0.0 { sd0 } else { 0.0 };
                if mean.is_number() {
                    let z = super::py::standard_normal(env, 1)?;
                    return Ok(Value::Num(mean.as_f64()? + sd * z[0]));
                }
                let p = env.to_point(&mean)?;
                let z = super::py::standard_normal(env, 2)?;
                Ok(Value::Point(p.0 + sd * z[0], p.1 + sd * z[1]))
            }
            Sampler::Choice(fs) => {
                let i = env.rng.get()?.integers(fs.len() as u64) as usize;
                fs[i].eval(env)
            }
            Sampler::UniformIn(f, fallback) => {
                if f.needs_python() {
                    return super::py::call_sampler(fallback, env);
                }
                match f.eval(env)? {
                    Value::Region(r) => {
                        let (x, y) = r.sample(&mut env.rng.get()?.pcg);
                        Ok(Value::Point(x, y))
                    }
                    other => Err(TErr::Msg(format!("uniform_in of {}, not a region", other.repr()))),
                }
            }
            Sampler::Py(f) => super::py::call_sampler(f, env),
        }
    }
}
