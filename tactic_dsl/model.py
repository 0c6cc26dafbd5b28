"""Compiled automata: checked, unit-converted (SI) records that serialise to JSON and back.

Guards and arguments are expression trees (``Expr``); the runtime evaluates them, nothing is eval'd.

The records are frozen, slotted, keyword-only dataclasses (``lean_dataclass.record``): the compiler builds them
without validating (it made them from checked input), and `tactic check` never imports pydantic. pydantic is
the JSON codec, loaded on first use: each record has the pydantic methods callers use - ``model_validate`` /
``model_validate_json`` (validating, with the same rules as before: unknown fields refused, ``kind`` picks
the member of a union, numbers coerced to the field's type), ``model_dump`` / ``model_dump_json``,
``model_copy(update=...)``, ``model_json_schema``, ``model_fields``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import field
from typing import TYPE_CHECKING, Annotated, Any, Literal

from .lean_dataclass import record

if TYPE_CHECKING:
    from typing import Self

    from pydantic import TypeAdapter

_ADAPTERS: dict[type, TypeAdapter[Any]] = {}


def _adapter(cls: type) -> TypeAdapter[Any]:
    """The pydantic validator and serialiser of ``cls``, built on first use (pydantic reads the dataclass)."""
    adapter = _ADAPTERS.get(cls)
    if adapter is None:
        from pydantic import TypeAdapter

        adapter = _ADAPTERS[cls] = TypeAdapter(cls)
    return adapter


class _Fields:
    """``Record.model_fields``: field name -> ``dataclasses.Field`` (``.default``, ``.type``), in order."""

    def __get__(self, obj: object, cls: type) -> dict[str, dataclasses.Field[Any]]:
        return {f.name: f for f in dataclasses.fields(cls)}


class _M:
    __slots__ = ()
    # read by pydantic when it validates a record (a ``pydantic.ConfigDict``, which is a plain dict)
    __pydantic_config__ = {"extra": "forbid", "frozen": True}
    model_fields = _Fields()

    @classmethod
    def model_validate(cls, obj: Any, **kwargs: Any) -> Self:
        """Validate ``obj`` (a mapping, or a record) into this record type; raises ``pydantic.ValidationError``."""
        return _adapter(cls).validate_python(obj, **kwargs)  # type: ignore[no-any-return]

    @classmethod
    def model_validate_json(cls, data: str | bytes, **kwargs: Any) -> Self:
        return _adapter(cls).validate_json(data, **kwargs)  # type: ignore[no-any-return]

    @classmethod
    def model_json_schema(cls, **kwargs: Any) -> dict[str, Any]:
        return _adapter(cls).json_schema(**kwargs)

    def model_dump(self, **kwargs: Any) -> dict[str, Any]:
        return _adapter(type(self)).dump_python(self, **kwargs)  # type: ignore[no-any-return]

    def model_dump_json(self, *, indent: int | None = None, **kwargs: Any) -> str:
        return _adapter(type(self)).dump_json(self, indent=indent, **kwargs).decode()

    def model_copy(self, *, update: dict[str, Any] | None = None, deep: bool = False) -> Self:
        """A copy with the fields in ``update`` replaced (not validated, as pydantic's ``model_copy``)."""
        if deep:
            import copy

            self = copy.deepcopy(self)
        return dataclasses.replace(self, **(update or {}))  # type: ignore[type-var]


class _ByKind:
    """Marks a union of records as discriminated by their ``kind`` field (pydantic's
    ``Field(discriminator="kind")``), without importing pydantic until it builds a schema."""

    def __get_pydantic_core_schema__(self, source: Any, handler: Any) -> Any:
        from pydantic import Field

        return handler(Annotated[source, Field(discriminator="kind")])


# ---- expression trees ---------------------------------------------------------------


@record(frozen=True, slots=True, kw_only=True)
class Num(_M):
    kind: Literal["num"] = "num"
    value: float
    dim: tuple[int, int, int] = (0, 0, 0)  # exponents of (m, s, rad)


@record(frozen=True, slots=True, kw_only=True)
class BoolConst(_M):
    kind: Literal["bool"] = "bool"
    value: bool


@record(frozen=True, slots=True, kw_only=True)
class PointExpr(_M):
    kind: Literal["point"] = "point"
    x: Expr
    y: Expr


@record(frozen=True, slots=True, kw_only=True)
class ParamRef(_M):
    """A parameter of the enclosing tactic or play, bound when the tactic is put on a robot."""

    kind: Literal["param"] = "param"
    name: str


@record(frozen=True, slots=True, kw_only=True)
class Call(_M):
    """A registered world function (predicate or quantity) with every argument filled in."""

    kind: Literal["call"] = "call"
    func: str
    args: dict[str, Expr] = field(default_factory=dict)


@record(frozen=True, slots=True, kw_only=True)
class Unary(_M):
    kind: Literal["unary"] = "unary"
    op: Literal["-", "not"]
    operand: Expr


@record(frozen=True, slots=True, kw_only=True)
class Binary(_M):
    kind: Literal["binary"] = "binary"
    op: Literal["+", "-", "*", "/"]
    left: Expr
    right: Expr


@record(frozen=True, slots=True, kw_only=True)
class Compare(_M):
    kind: Literal["compare"] = "compare"
    op: Literal["<", "<=", ">", ">=", "==", "!="]
    left: Expr
    right: Expr


@record(frozen=True, slots=True, kw_only=True)
class Logic(_M):
    kind: Literal["logic"] = "logic"
    op: Literal["and", "or"]
    operands: list[Expr]


@record(frozen=True, slots=True, kw_only=True)
class RoleRef(_M):
    """`role(NAME)` in a play: the robot the play's cost-based assignment gives role NAME (runtime/stp/plays.py
    replaces it by that robot once the roles are assigned; it never reaches a tactic unresolved)."""

    kind: Literal["role"] = "role"
    name: str


@record(frozen=True, slots=True, kw_only=True)
class Done(_M):
    """True when the active state's skill reports its objective reached (busy flag false)."""

    kind: Literal["done"] = "done"


@record(frozen=True, slots=True, kw_only=True)
class MemRef(_M):
    """A value of the tactic's memory (`let NAME ...`), read from the tactic state (V): slot ``slot``."""

    kind: Literal["mem"] = "mem"
    name: str
    slot: int


@record(frozen=True, slots=True, kw_only=True)
class Outcome(_M):
    """`succeeded` / `failed`: the sub-tactic the active state runs is in one of its success / failure states."""

    kind: Literal["outcome"] = "outcome"
    outcome: Literal["success", "failure"]


Expr = Annotated[
    Num | BoolConst | PointExpr | ParamRef | Call | Unary | Binary | Compare | Logic | Done | MemRef | Outcome
    | RoleRef,
    _ByKind(),
]

# ---- skills, states, tactics -------------------------------------------------------------


@record(frozen=True, slots=True, kw_only=True)
class Value(_M):
    """An argument given as an expression (constant or over the world, evaluated each tick)."""

    kind: Literal["value"] = "value"
    expr: Expr


@record(frozen=True, slots=True, kw_only=True)
class Sample(_M):
    """An argument drawn from a distribution when the state is entered, then kept (the skill's D)."""

    kind: Literal["sample"] = "sample"
    dist: Literal["uniform", "normal", "choice", "uniform_in"]
    args: list[Expr]


Argument = Annotated[Value | Sample, _ByKind()]


@record(frozen=True, slots=True, kw_only=True)
class SkillCall(_M):
    skill: str  # the primitive skill in the registry
    alias: str | None = None  # the `skill NAME = ...` it came through, if any
    args: dict[str, Argument | None]  # every parameter of the primitive; None = optional, left out


@record(frozen=True, slots=True, kw_only=True)
class Branch(_M):
    probability: Expr
    target: str


@record(frozen=True, slots=True, kw_only=True)
class Clause(_M):
    condition: Expr
    branches: list[Branch]
    text: str  # the condition as written, for timelines and reports
    line: int


@record(frozen=True, slots=True, kw_only=True)
class Let(_M):
    """Set memory slot ``slot`` (named ``name``) to a value computed, or drawn, at that moment: when the tactic
    starts (``Tactic.lets``) or when a state is entered (``State.lets``, before its skill's arguments)."""

    slot: int
    name: str
    value: Argument
    line: int = 0


@record(frozen=True, slots=True, kw_only=True)
class MemorySlot(_M):
    """One value of a tactic's memory: its name and type (compiler-made slots have names with a space: the
    start time of a `timeout`, the entry count of `after N tries`)."""

    name: str
    type: str


@record(frozen=True, slots=True, kw_only=True)
class SubTactic(_M):
    """A state that runs another tactic (its child) instead of a skill; the child's arguments are bound like a
    play's role arguments (the parent's parameters in scope)."""

    tactic: str
    args: dict[str, Expr] = field(default_factory=dict)


@record(frozen=True, slots=True, kw_only=True)
class Timeout(_M):
    """`timeout T -> STATE`: once the tactic has run for T (world time since its start, kept in memory slot
    ``slot``), it goes to STATE (a terminal state) from whatever state it is in."""

    after: Expr
    target: str
    slot: int
    text: str
    line: int = 0


@record(frozen=True, slots=True, kw_only=True)
class State(_M):
    name: str
    kind: Literal["skill", "tactic", "success", "failure"] = "skill"
    call: SkillCall | None = None
    sub: SubTactic | None = None  # kind "tactic": the tactic it runs
    lets: list[Let] = field(default_factory=list)
    clauses: list[Clause] = field(default_factory=list)
    stay: bool = False  # `stay`: meant to run for good (no warning W101)
    line: int = 0

    @property
    def terminal(self) -> bool:
        return self.kind in ("success", "failure")


@record(frozen=True, slots=True, kw_only=True)
class ParamSpec(_M):
    name: str
    type: str
    default: Expr | None = None


@record(frozen=True, slots=True, kw_only=True)
class Tactic(_M):
    name: str
    params: list[ParamSpec] = field(default_factory=list)
    start: str
    states: list[State]
    memory: list[MemorySlot] = field(default_factory=list)
    lets: list[Let] = field(default_factory=list)  # when the tactic starts, before its start state is entered
    timeout: Timeout | None = None
    # the tactics its states run (sub-tactics), each with its own children
    children: dict[str, Tactic] = field(default_factory=dict)
    file: str = ""
    line: int = 0

    def state(self, name: str) -> State:
        for s in self.states:
            if s.name == name:
                return s
        raise KeyError(name)


@record(frozen=True, slots=True, kw_only=True)
class Role(_M):
    name: str
    tactic: str
    args: dict[str, Expr] = field(default_factory=dict)
    robot: int | None = None


@record(frozen=True, slots=True, kw_only=True)
class RoleAssign(_M):
    """In a play's state: role ``role`` switches to ``tactic`` with ``args`` when the state is entered."""

    role: str
    tactic: str
    args: dict[str, Expr] = field(default_factory=dict)


@record(frozen=True, slots=True, kw_only=True)
class PlayState(_M):
    """A state of a play's state machine: the roles it gives new tactics, and its clauses (as a tactic's)."""

    name: str
    assigns: list[RoleAssign] = field(default_factory=list)
    clauses: list[Clause] = field(default_factory=list)
    line: int = 0


@record(frozen=True, slots=True, kw_only=True)
class Play(_M):
    """Roles put on robots by cost (or pinned); with ``states``, a state machine over the roles' tactics
    starting in ``start`` (a role keeps its tactic until a state it enters assigns it another)."""

    name: str
    params: list[ParamSpec] = field(default_factory=list)
    roles: list[Role]
    start: str | None = None
    states: list[PlayState] = field(default_factory=list)
    file: str = ""
    line: int = 0


@record(frozen=True, slots=True, kw_only=True)
class PlaybookEntry(_M):
    """One line of a playbook: while ``condition`` holds (over the game state and the world), play ``play`` with
    ``args`` may run; of the entries that hold, the one of highest ``priority`` runs (ties: the first written).
    ``hold``: once chosen, the entry keeps running at least that long unless an entry of higher priority
    holds (hysteresis). ``otherwise``: the `otherwise` entry (its condition is true)."""

    condition: Expr
    text: str  # the condition as written ("otherwise" for the catch-all)
    play: str
    args: dict[str, Expr] = field(default_factory=dict)
    priority: float = 0.0
    hold: float = 0.0
    otherwise: bool = False
    line: int = 0


@record(frozen=True, slots=True, kw_only=True)
class Playbook(_M):
    """Which play runs in which game state: chosen every frame (runtime/stp/playbook.py)."""

    name: str
    entries: list[PlaybookEntry]
    file: str = ""
    line: int = 0


# ---- scenes -----------------------------------------------------------------------------


@record(frozen=True, slots=True, kw_only=True)
class Runs(_M):
    kind: Literal["runs"] = "runs"
    tactic: str
    args: dict[str, Expr] = field(default_factory=dict)


@record(frozen=True, slots=True, kw_only=True)
class PathBehaviour(_M):
    kind: Literal["path"] = "path"
    points: list[tuple[float, float]]
    speed: float = 1.0
    loop: bool = False


@record(frozen=True, slots=True, kw_only=True)
class Drives(_M):
    kind: Literal["drives"] = "drives"
    vx: float
    vy: float


Behaviour = Annotated[Runs | PathBehaviour | Drives, _ByKind()]


@record(frozen=True, slots=True, kw_only=True)
class Placement(_M):
    opponent: bool
    id: int
    x: float
    y: float
    theta: float = 0.0
    vx: float = 0.0
    vy: float = 0.0
    behaviour: Behaviour | None = None


# The scripted referee's commands (the game controller's ``Referee.command`` names, lower case, without the team
# colour: the team is ``RefereeEvent.team``); those in TEAM_COMMANDS name a team, ball_placement a target too.
REFEREE_COMMANDS = ("halt", "stop", "normal_start", "force_start", "prepare_kickoff", "prepare_penalty",
                    "direct_free", "timeout", "ball_placement")
TEAM_COMMANDS = ("prepare_kickoff", "prepare_penalty", "direct_free", "timeout", "ball_placement")


@record(frozen=True, slots=True, kw_only=True)
class RefereeEvent(_M):
    """`referee COMMAND [us|them] [(x, y)] at T` in a scene: the scripted referee gives COMMAND at world time T.
    ``team``: "us" (our team, blue in scenes) or "them"; ``target``: the ball placement target in metres, in our
    team's frame (+x toward the opponent goal)."""

    command: Literal["halt", "stop", "normal_start", "force_start", "prepare_kickoff", "prepare_penalty",
                     "direct_free", "timeout", "ball_placement"]
    team: Literal["us", "them"] | None = None
    target: tuple[float, float] | None = None
    time: float
    line: int = 0


@record(frozen=True, slots=True, kw_only=True)
class Expectation(_M):
    """An `expect` line. ``rules`` (`expect no rule violations`): no robot of ours breaks a rule of the game state
    (runtime/game/rules.py) in any frame; ``placed`` (`expect placed within TOL within T`): after each
    `referee ball_placement` of the scene, the ball comes to rest within ``tolerance`` of the target within T of
    the command (``condition`` is then `distance(ball, placement_target) <= TOL`)."""

    kind: Literal["eventually", "always", "never", "at", "plan", "rules", "placed"]
    condition: Expr
    text: str
    time: float | None = None  # `within T` / `at T`
    tolerance: float | None = None  # `placed within TOL`
    iterations: int | None = None
    comparison: Literal[">=", ">", "<=", "<", "==", "!="] | None = None
    probability: float | None = None
    seeds: int | None = None
    line: int = 0


@record(frozen=True, slots=True, kw_only=True)
class Scene(_M):
    name: str
    division: Literal["A", "B"] = "B"
    ball: tuple[float, float] = (0.0, 0.0)
    ball_velocity: tuple[float, float] = (0.0, 0.0)
    robots: list[Placement] = field(default_factory=list)
    play: Runs | None = None
    playbook: str | None = None  # `playbook NAME`: our robots' plays chosen every frame by the game state
    referee: list[RefereeEvent] = field(default_factory=list)  # the scripted referee, in time order
    seed: int = 0
    goalkeeper: int | None = None  # `goalkeeper N`: our keeper's shirt number (a live referee's TeamInfo wins)
    duration: float = 5.0
    goal: Expr | None = None
    goal_text: str | None = None
    spec: dict[str, float] = field(default_factory=dict)
    spec_file: str | None = None  # path of a spec file (docs/calibration.md), resolved from the scene's folder
    expects: list[Expectation] = field(default_factory=list)
    file: str = ""
    line: int = 0


@record(frozen=True, slots=True, kw_only=True)
class Library(_M):
    """Everything a compile produced: tactics, plays and scenes by name (imports included)."""

    version: Literal[1] = 1
    tactics: dict[str, Tactic] = field(default_factory=dict)
    plays: dict[str, Play] = field(default_factory=dict)
    scenes: dict[str, Scene] = field(default_factory=dict)
    playbooks: dict[str, Playbook] = field(default_factory=dict)
    files: list[str] = field(default_factory=list)
