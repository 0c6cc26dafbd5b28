"""The syntax tree: what the file says, with a source span on every node (no meaning checked yet)."""

from __future__ import annotations

from dataclasses import field

from .diagnostics import Span
from .lean_dataclass import record
from .units import Dim

# ---- expressions -----------------------------------------------------------------


@record
class Expr:
    span: Span


@record
class Quantity(Expr):
    value: float  # SI
    dim: Dim
    text: str


@record
class Number(Expr):
    value: float


@record
class BoolLit(Expr):
    value: bool


@record
class DoneLit(Expr):
    pass


@record
class Name(Expr):
    id: str


@record
class CallArg:
    name: str | None
    value: Expr
    span: Span


@record
class Call(Expr):
    func: str
    func_span: Span
    args: list[CallArg]


@record
class PointLit(Expr):
    x: Expr
    y: Expr


@record
class Unary(Expr):
    op: str  # "-" or "not"
    operand: Expr


@record
class Binary(Expr):
    op: str  # + - * /
    left: Expr
    right: Expr


@record
class Compare(Expr):
    op: str
    left: Expr
    right: Expr


@record
class Logic(Expr):
    op: str  # "and" / "or"
    operands: list[Expr]


# ---- declarations ----------------------------------------------------------------


@record
class Dist:
    name: str
    name_span: Span
    args: list[Expr]
    span: Span


@record
class Arg:
    name: str
    name_span: Span
    value: Expr | Dist
    sampled: bool
    span: Span


@record
class Use:
    path: str
    span: Span


@record
class SkillDef:
    name: str
    name_span: Span
    primitive: str
    primitive_span: Span
    args: list[Arg]
    span: Span


@record
class ParamDecl:
    name: str
    name_span: Span
    type_name: str
    type_span: Span
    default: Expr | None
    span: Span


@record
class BranchNode:
    probability: Expr | None  # None: the single target of a clause (probability 1)
    target: str
    target_span: Span
    span: Span


@record
class ClauseNode:
    kind: str  # when / after / otherwise / tries (`after N tries`)
    condition: Expr | None
    branches: list[BranchNode]
    span: Span


@record
class LetDecl:
    """`let NAME = EXPR` / `let NAME ~ DIST`: a value of the tactic's memory, set when the tactic starts (at
    tactic level) or when a state is entered (in the state's block)."""

    name: str
    name_span: Span
    value: Expr | Dist
    sampled: bool
    span: Span


@record
class ConditionDecl:
    """`condition NAME = EXPR`: a named condition of a tactic, usable in its states' clauses and arguments."""

    name: str
    name_span: Span
    expr: Expr
    span: Span


@record
class TimeoutDecl:
    """`timeout DURATION -> STATE`: the tactic ends in STATE once it has run that long."""

    after: Expr
    target: str
    target_span: Span
    span: Span


@record
class StateDecl:
    name: str
    name_span: Span
    skill: str
    skill_span: Span
    args: list[Arg]
    clauses: list[ClauseNode]
    span: Span
    lets: list[LetDecl] = field(default_factory=list)  # on entry, in the order written
    stay: Span | None = None  # `stay`: the state is meant to run for good


@record
class TerminalDecl:
    kind: str  # success / failure
    name: str
    name_span: Span
    span: Span
    clauses: list[ClauseNode] = field(default_factory=list)  # an error of the user's: warned (W103)
    extra: list[Span] = field(default_factory=list)  # `let` / `stay` written on it: warned too (W103)


@record
class StartDecl:
    name: str
    span: Span


@record
class TacticDecl:
    name: str
    name_span: Span
    params: list[ParamDecl]
    starts: list[StartDecl]
    states: list[StateDecl]
    terminals: list[TerminalDecl]
    span: Span
    lets: list[LetDecl] = field(default_factory=list)  # when the tactic starts, in the order written
    conditions: list[ConditionDecl] = field(default_factory=list)
    timeouts: list[TimeoutDecl] = field(default_factory=list)


@record
class RoleDecl:
    name: str
    name_span: Span
    tactic: str
    tactic_span: Span
    args: list[Arg]
    robot: int | None
    span: Span


@record
class RoleAssign:
    """`ROLE = tactic(args)` in a play's state: the role switches to that tactic when the state is entered."""

    role: str
    role_span: Span
    tactic: str
    tactic_span: Span
    args: list[Arg]
    span: Span


@record
class PlayStateDecl:
    name: str
    name_span: Span
    assigns: list[RoleAssign]
    clauses: list[ClauseNode]
    span: Span
    stay: Span | None = None  # `stay`: the play is meant to stay in this state for good


@record
class PlayDecl:
    name: str
    name_span: Span
    params: list[ParamDecl]
    roles: list[RoleDecl]
    span: Span
    starts: list[StartDecl] = field(default_factory=list)
    states: list[PlayStateDecl] = field(default_factory=list)


@record
class PlaybookEntryDecl:
    """`when GUARD -> PLAY(ARGS) [priority P] [hold T]` (``condition`` None: `otherwise`)."""

    condition: Expr | None
    play: str
    play_span: Span
    args: list[Arg]
    priority: Expr | None
    hold: Expr | None
    span: Span
    repeated: list[tuple[str, Span]] = field(default_factory=list)  # `priority` / `hold` given twice


@record
class PlaybookDecl:
    """`playbook NAME { entries }`: which play runs in which game state."""

    name: str
    name_span: Span
    entries: list[PlaybookEntryDecl]
    span: Span


# ---- scenes ------------------------------------------------------------------------


@record
class RunsNode:
    tactic: str
    tactic_span: Span
    args: list[Arg]
    span: Span


@record
class PathNode:
    points: list[Expr]
    speed: Expr | None
    loop: bool
    span: Span


@record
class DrivesNode:
    velocity: Expr
    span: Span


@record
class RobotPlace:
    opponent: bool
    id: int
    position: Expr
    facing: Expr | None
    moving: Expr | None
    behaviour: RunsNode | PathNode | DrivesNode | None
    span: Span


@record
class RefereeNode:
    """`referee COMMAND [us|them] [(x, y)] at T`: a scripted referee command of a scene."""

    command: str
    command_span: Span
    team: str | None
    team_span: Span | None
    target: Expr | None  # the ball placement target (a point)
    time: Expr
    span: Span


@record
class ExpectNode:
    kind: str  # eventually / always / never / at / plan / rules / placed
    condition: Expr
    time: Expr | None  # within / at
    iterations: int | None
    comparison: str | None
    probability: float | None
    seeds: int | None
    span: Span
    probability_span: Span | None = None
    seeds_span: Span | None = None
    tolerance: Expr | None = None  # `placed within TOLERANCE within T`


@record
class SceneDecl:
    name: str
    name_span: Span
    division: tuple[str, Span] | None = None
    ball: tuple[Expr, Expr | None, Span] | None = None
    robots: list[RobotPlace] = field(default_factory=list)
    play: RunsNode | None = None
    playbook: tuple[str, Span] | None = None  # `playbook NAME`
    seed: tuple[int, Span] | None = None
    goalkeeper: tuple[int, Span] | None = None  # `goalkeeper N`: our goalkeeper's shirt number
    duration: Expr | None = None
    goal: Expr | None = None
    spec: list[Arg] = field(default_factory=list)
    spec_file: tuple[str, Span] | None = None  # `spec "field.spec"`
    expects: list[ExpectNode] = field(default_factory=list)
    referee: list[RefereeNode] = field(default_factory=list)
    span: Span | None = None
    repeated: list[tuple[str, Span]] = field(default_factory=list)  # items given twice


@record
class Module:
    file: str
    uses: list[Use] = field(default_factory=list)
    skills: list[SkillDef] = field(default_factory=list)
    tactics: list[TacticDecl] = field(default_factory=list)
    plays: list[PlayDecl] = field(default_factory=list)
    scenes: list[SceneDecl] = field(default_factory=list)
    playbooks: list[PlaybookDecl] = field(default_factory=list)
