"""Built-in primitive skills: the operator f of a skill (C, D, f), registered with their signatures.

Signatures (parameters, types, units, defaults, docs) live in the decorators: the compiler checks
tactic files against them and docs/skills.md is generated from them.

Each skill class is instantiated once per bound tactic and keeps no per-robot state: ``enter(ctx, args)``
returns the skill's variables V (an immutable NamedTuple), ``tick(ctx, args, V)`` returns
``(action, V', busy)``. The built-ins also have ``run(ctx, V, *arguments)`` with the arguments in signature
order, which the compiled tactics call without building an argument dict (runtime.stp.codegen); ``tick`` is
``run`` with the arguments taken from the dict. A skill may also offer ``specialized_run(spec, fixed)``: its ``run``
for one robot's spec and the arguments that are constant in a state (``fixed``), as (function of (ctx, V, the
other arguments), their names) or None; the compiled tactics call it instead of ``run`` (the same values, tested).
Constants C are the call's arguments plus the robot's spec
(``ctx.spec``: speed, acceleration and turning limits); samples from D are drawn by the tactic runtime when the
state is entered and arrive in ``args`` like any other argument. Motion commands are field-frame
velocities (the world's servo turns them into force and torque, as the robot firmware does).

The controllers (DESIGN section 3, the source document's Algorithm 2):

* position: a speed profile that can still stop at the target, ``v = min(vmax, sqrt(2 a d), kp d)``
  with ``a`` half the robot's braking limit, along the error direction, plus an integral term near
  the target (PI); the integral is clamped (anti-windup) and kept in V.
* orientation: the same shape on the wrapped heading error (``sqrt(2 alpha |e|)``, ``k |e|``) plus an
  integral term.
* with the ball: the robot pivots about its dribbler point (the ball) instead of its centre, and its
  linear and angular accelerations are ramped gently, so the dribbler can hold the ball.

The package holds one module per skill (goto, get_ball, dribble, turn_with_ball, kick: Kick/Chip/Pass,
receive, wait, block, stop, formation, place_ball) over shared helpers: common (gains, geometry, braking, the
with-ball command), pose (the pose controller), ball (ball prediction, the approach to the ball), rules_hooks
(the game's rules) and inline (helpers written into their callers from their one definition). Every name is
re-exported here; importing the package registers the built-ins in the order docs/skills.md lists them.
"""

from tactic_dsl.registry import Param, skill

from ...game import rules
from ...game.state import GameState
from ...world.spec import RobotSpec
from ...world.types import RobotAction, RobotId
from ..context import Context
from .ball import (
    _AROUND,
    _BEHIND,
    _FINAL,
    _LIMITS,
    _clear_of_holders,
    _detour,
    _segment_distance,
    _wall_limits,
    approach_ball,
    predict_ball,
)
from .common import (
    _DEFAULT_SPEC,
    _DEG10,
    _DEG25,
    _PI,
    _SPEED,
    _TAU,
    AIM_TURN_RATE,
    ANG_BRAKE_FRACTION,
    BALL_ACCEL,
    BALL_ANG_ACCEL,
    BALL_RADIUS,
    BRAKE_FRACTION,
    DRIBBLER_RANGE,
    DT,
    FINAL_APPROACH,
    I_ANG_MAX,
    I_ANG_ZONE,
    I_POS_MAX,
    I_POS_ZONE,
    KI_ANG,
    KI_POS,
    KP_ANG,
    KP_BALL_ANG,
    KP_POS,
    RECEIVE_REACH,
    STOPPED_SPEED,
    STOPPED_W,
    TURN_RATE,
    NoVars,
    Point,
    _atan2,
    _clamp_norm,
    _copysign,
    _dt,
    _heading_to,
    _hypot,
    _new,
    _ramp,
    _ramp2,
    _spec,
    _sqrt,
    brake,
    dribbler_point,
    hold_distance,
    is_stopped,
    turn_rate_with_ball,
    with_ball_command,
    wrap,
)
from .inline import _SOURCE_FUNCTIONS, InlineError, inlinable, source_function, specialized, written_out
from .pose import (
    _I_ANG_LIM,
    _I_POS_CAP,
    PI,
    PI0,
    PoseLimits,
    orientation_control,
    pose_control,
    pose_core,
    pose_law,
    pose_limits,
    position_control,
    positioned,
)
from .rules_hooks import _RUNNING, legal_target, obey_rules

# the skills register in this order, the order docs/skills.md and the editors list them
# isort: off
from .goto import GoTo, GoToVars
from .get_ball import _GETBALL_HELD, GetBall, GetBallVars
from .dribble import Dribble
from .turn_with_ball import TurnWithBall, aim_with_ball
from .kick import Chip, Kick, KickVars, Pass, _receiver_point, kick_tick
from .receive import Receive, ReceiveVars
from .wait import HoldVars, Wait
from .block import Block, _block_run, block_point
from .stop import _STOP_FIELD, Stop
from .formation import _KICKOFF_SPOTS, _SPREAD, FORMATION_CLEAR, Formation, formation_spot
from .place_ball import _BACK, _CARRY, _DRIBBLE, _GET, _NO_VARS, _RELEASE, PlaceBall, PlaceVars
# isort: on


__all__ = [
    "Param", "skill", "rules", "GameState", "RobotSpec", "RobotAction", "RobotId", "Context", "Point", "_new",
    "_hypot", "_sqrt", "_atan2", "_copysign", "_SPEED", "_DEFAULT_SPEC", "BALL_RADIUS", "DT", "KP_POS",
    "BRAKE_FRACTION", "KI_POS", "I_POS_MAX", "I_POS_ZONE", "KP_ANG", "ANG_BRAKE_FRACTION", "KI_ANG", "I_ANG_MAX",
    "I_ANG_ZONE", "TURN_RATE", "STOPPED_SPEED", "STOPPED_W", "BALL_ACCEL", "BALL_ANG_ACCEL", "KP_BALL_ANG",
    "AIM_TURN_RATE", "FINAL_APPROACH", "DRIBBLER_RANGE", "RECEIVE_REACH", "_DEG25", "_DEG10", "wrap", "_spec",
    "hold_distance", "_dt", "_ramp", "_ramp2", "_clamp_norm", "_heading_to", "_PI", "_TAU", "brake", "is_stopped",
    "dribbler_point", "with_ball_command", "turn_rate_with_ball", "NoVars", "PI", "PI0", "position_control",
    "orientation_control", "pose_control", "pose_core", "pose_law", "PoseLimits", "pose_limits", "_I_POS_CAP",
    "_I_ANG_LIM", "positioned", "_segment_distance", "predict_ball", "_AROUND", "_BEHIND", "_FINAL",
    "approach_ball", "_clear_of_holders", "_detour", "_LIMITS", "_wall_limits", "_RUNNING", "obey_rules",
    "legal_target", "source_function", "_SOURCE_FUNCTIONS", "InlineError", "inlinable", "specialized",
    "written_out", "GoToVars", "GoTo", "GetBallVars", "_GETBALL_HELD", "GetBall", "Dribble", "TurnWithBall",
    "aim_with_ball", "KickVars", "kick_tick", "Kick", "Chip", "_receiver_point", "Pass", "ReceiveVars", "Receive",
    "HoldVars", "Wait", "Block", "_block_run", "block_point", "Stop", "_STOP_FIELD", "FORMATION_CLEAR",
    "_KICKOFF_SPOTS", "_SPREAD", "formation_spot", "Formation", "_GET", "_CARRY", "_RELEASE", "_BACK", "PlaceVars",
    "PlaceBall", "_DRIBBLE", "_NO_VARS",
]
