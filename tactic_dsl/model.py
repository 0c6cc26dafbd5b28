"""Compiled automata: checked, unit-converted (SI) pydantic models that serialise to JSON and back.

Guards and arguments are expression trees (``Expr``); the runtime evaluates them, nothing is eval'd.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field


class _M(BaseModel):
    # defer_build: a model's validator is built on its first use, not at import (the import took ~0.19 s CPU,
    # most of `tactic check`'s budget, for models a command may never validate).
    model_config = ConfigDict(frozen=True, extra="forbid", defer_build=True)


# ---- expression trees ---------------------------------------------------------------


class Num(_M):
    kind: Literal["num"] = "num"
    value: float
    dim: tuple[int, int, int] = (0, 0, 0)  # exponents of (m, s, rad)


class BoolConst(_M):
    kind: Literal["bool"] = "bool"
    value: bool


class PointExpr(_M):
    kind: Literal["point"] = "point"
    x: Expr
    y: Expr


class ParamRef(_M):
    """A parameter of the enclosing tactic or play, bound when the tactic is put on a robot."""

    kind: Literal["param"] = "param"
    name: str


class Call(_M):
    """A registered world function (predicate or quantity) with every argument filled in."""

    kind: Literal["call"] = "call"
    func: str
    args: dict[str, Expr] = {}


class Unary(_M):
    kind: Literal["unary"] = "unary"
    op: Literal["-", "not"]
    operand: Expr


class Binary(_M):
    kind: Literal["binary"] = "binary"
    op: Literal["+", "-", "*", "/"]
    left: Expr
    right: Expr


class Compare(_M):
    kind: Literal["compare"] = "compare"
    op: Literal["<", "<=", ">", ">=", "==", "!="]
    left: Expr
    right: Expr


class Logic(_M):
    kind: Literal["logic"] = "logic"
    op: Literal["and", "or"]
    operands: list[Expr]


class RoleRef(_M):
    """`role(NAME)` in a play: the robot the play's cost-based assignment gives role NAME (runtime/stp/team.py
    replaces it by that robot once the roles are assigned; it never reaches a tactic unresolved)."""

    kind: Literal["role"] = "role"
    name: str


class Done(_M):
    """True when the active state's skill reports its objective reached (busy flag false)."""

    kind: Literal["done"] = "done"


class MemRef(_M):
    """A value of the tactic's memory (`let NAME ...`), read from the tactic state (V): slot ``slot``."""

    kind: Literal["mem"] = "mem"
    name: str
    slot: int


class Outcome(_M):
    """`succeeded` / `failed`: the sub-tactic the active state runs is in one of its success / failure states."""

    kind: Literal["outcome"] = "outcome"
    outcome: Literal["success", "failure"]


Expr = Annotated[
    Num | BoolConst | PointExpr | ParamRef | Call | Unary | Binary | Compare | Logic | Done | MemRef | Outcome
    | RoleRef,
    Field(discriminator="kind"),
]

# ---- skills, states, tactics -------------------------------------------------------------


class Value(_M):
    """An argument given as an expression (constant or over the world, evaluated each tick)."""

    kind: Literal["value"] = "value"
    expr: Expr


class Sample(_M):
    """An argument drawn from a distribution when the state is entered, then kept (the skill's D)."""

    kind: Literal["sample"] = "sample"
    dist: Literal["uniform", "normal", "choice", "uniform_in"]
    args: list[Expr]


Argument = Annotated[Value | Sample, Field(discriminator="kind")]


class SkillCall(_M):
    skill: str  # the primitive skill in the registry
    alias: str | None = None  # the `skill NAME = ...` it came through, if any
    args: dict[str, Argument | None]  # every parameter of the primitive; None = optional, left out


class Branch(_M):
    probability: Expr
    target: str


class Clause(_M):
    condition: Expr
    branches: list[Branch]
    text: str  # the condition as written, for timelines and reports
    line: int


class Let(_M):
    """Set memory slot ``slot`` (named ``name``) to a value computed, or drawn, at that moment: when the tactic
    starts (``Tactic.lets``) or when a state is entered (``State.lets``, before its skill's arguments)."""

    slot: int
    name: str
    value: Argument
    line: int = 0


class MemorySlot(_M):
    """One value of a tactic's memory: its name and type (compiler-made slots have names with a space: the
    start time of a `timeout`, the entry count of `after N tries`)."""

    name: str
    type: str


class SubTactic(_M):
    """A state that runs another tactic (its child) instead of a skill; the child's arguments are bound like a
    play's role arguments (the parent's parameters in scope)."""

    tactic: str
    args: dict[str, Expr] = {}


class Timeout(_M):
    """`timeout T -> STATE`: once the tactic has run for T (world time since its start, kept in memory slot
    ``slot``), it goes to STATE (a terminal state) from whatever state it is in."""

    after: Expr
    target: str
    slot: int
    text: str
    line: int = 0


class State(_M):
    name: str
    kind: Literal["skill", "tactic", "success", "failure"] = "skill"
    call: SkillCall | None = None
    sub: SubTactic | None = None  # kind "tactic": the tactic it runs
    lets: list[Let] = []
    clauses: list[Clause] = []
    stay: bool = False  # `stay`: meant to run for good (no warning W101)
    line: int = 0

    @property
    def terminal(self) -> bool:
        return self.kind in ("success", "failure")


class ParamSpec(_M):
    name: str
    type: str
    default: Expr | None = None


class Tactic(_M):
    name: str
    params: list[ParamSpec] = []
    start: str
    states: list[State]
    memory: list[MemorySlot] = []
    lets: list[Let] = []  # when the tactic starts, before its start state is entered
    timeout: Timeout | None = None
    children: dict[str, Tactic] = {}  # the tactics its states run (sub-tactics), each with its own children
    file: str = ""
    line: int = 0

    def state(self, name: str) -> State:
        for s in self.states:
            if s.name == name:
                return s
        raise KeyError(name)


class Role(_M):
    name: str
    tactic: str
    args: dict[str, Expr] = {}
    robot: int | None = None


class RoleAssign(_M):
    """In a play's state: role ``role`` switches to ``tactic`` with ``args`` when the state is entered."""

    role: str
    tactic: str
    args: dict[str, Expr] = {}


class PlayState(_M):
    """A state of a play's state machine: the roles it gives new tactics, and its clauses (as a tactic's)."""

    name: str
    assigns: list[RoleAssign] = []
    clauses: list[Clause] = []
    line: int = 0


class Play(_M):
    """Roles put on robots by cost (or pinned); with ``states``, a state machine over the roles' tactics
    starting in ``start`` (a role keeps its tactic until a state it enters assigns it another)."""

    name: str
    params: list[ParamSpec] = []
    roles: list[Role]
    start: str | None = None
    states: list[PlayState] = []
    file: str = ""
    line: int = 0


# ---- scenes -----------------------------------------------------------------------------


class Runs(_M):
    kind: Literal["runs"] = "runs"
    tactic: str
    args: dict[str, Expr] = {}


class PathBehaviour(_M):
    kind: Literal["path"] = "path"
    points: list[tuple[float, float]]
    speed: float = 1.0
    loop: bool = False


class Drives(_M):
    kind: Literal["drives"] = "drives"
    vx: float
    vy: float


Behaviour = Annotated[Runs | PathBehaviour | Drives, Field(discriminator="kind")]


class Placement(_M):
    opponent: bool
    id: int
    x: float
    y: float
    theta: float = 0.0
    vx: float = 0.0
    vy: float = 0.0
    behaviour: Behaviour | None = None


class Expectation(_M):
    kind: Literal["eventually", "always", "never", "at", "plan"]
    condition: Expr
    text: str
    time: float | None = None  # `within T` / `at T`
    iterations: int | None = None
    comparison: Literal[">=", ">", "<=", "<", "==", "!="] | None = None
    probability: float | None = None
    seeds: int | None = None
    line: int = 0


class Scene(_M):
    name: str
    division: Literal["A", "B"] = "B"
    ball: tuple[float, float] = (0.0, 0.0)
    ball_velocity: tuple[float, float] = (0.0, 0.0)
    robots: list[Placement] = []
    play: Runs | None = None
    seed: int = 0
    duration: float = 5.0
    goal: Expr | None = None
    goal_text: str | None = None
    spec: dict[str, float] = {}
    spec_file: str | None = None  # path of a spec file (docs/calibration.md), resolved from the scene's folder
    expects: list[Expectation] = []
    file: str = ""
    line: int = 0


class Library(_M):
    """Everything a compile produced: tactics, plays and scenes by name (imports included)."""

    version: Literal[1] = 1
    tactics: dict[str, Tactic] = {}
    plays: dict[str, Play] = {}
    scenes: dict[str, Scene] = {}
    files: list[str] = []
