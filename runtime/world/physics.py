"""The SSL world over pymunk 7.4: the design's transition e(x, a, dt) -> (x', L), with exact snapshots.

Bodies (DESIGN section 3): static walls and goals; the ball (passive, two-phase rolling model); robots of both
teams (dynamic, driven by :class:`RobotAction` through a force/torque velocity servo under the spec limits,
never by assigning velocities).

Models, in short (numbers in :mod:`runtime.world.spec`):

* Servo ("firmware"): per robot, the force and torque that would reach the desired velocity by the end of the
  step, capped at ``mass * max_accel`` (``max_decel`` when braking: the change opposes the velocity by more
  than rounding - a robot at rest is at rest whatever the sign of its 1e-19 m/s) and ``inertia *
  max_angular_accel``,
  held over the substeps (``servo_every_substep=True`` recomputes it at every substep, turning robot-frame
  commands with the robot inside the step). The desired speeds are clamped to ``max_speed`` and
  ``max_angular_speed``. A robot pushed by another one resists with the same capped force.
* Ball: sliding deceleration, then rolling deceleration once its speed is ``switch_ratio`` of the speed it
  started sliding at (a kick, a landing, a release, or any push that speeds it up), applied as a force that
  never reverses it. A chip flies ballistically (``z`` in :class:`BallState`), passes over robots, bounces.
* Possession (``has_ball``): the ball's centre is in a box in front of the flat face (a break-beam), whatever
  the dribbler does.
* Dribbler: on, with the ball in that box, it captures the ball and servoes it to the dribbler point moving
  with the robot, with at most ``dribbler_max_accel``; a turn or acceleration needing more lets it slip, and
  it is lost once outside the box plus ``dribbler_release_margin``. The reaction on the robot is neglected.
* Kicker: fires once when ``kick_speed > 0`` and the ball is in the box (at any substep of the step, like a
  break-beam trigger), if recharged; the ball leaves along the heading at the clamped speed (ground frame,
  the robot's own velocity not added); a chip at ``chip_angle`` with the 3D speed ``kick_speed``.

Exactness (DESIGN section 5). Chipmunk keeps state a position/velocity snapshot does not capture: contact
caches with warm-start impulses, the pending position-correction velocity (``v_bias``) of touching bodies, and
the broad-phase tree and shape ids, whose order decides the contact solver's order. This world keeps the
state *between* calls to :meth:`SimWorld.step` a pure function of what :meth:`SimWorld.snapshot` saves:

* at the end of every step the pending correction of the bodies that touched in the last substep is folded
  into their positions (``v_bias`` is then zero everywhere);
* at the start of every step the dynamic shapes are removed and re-added with the shape-id counter reset
  (a *canonical reset*: empty contact caches, broad-phase tree rebuilt from the current bodies, same ids).

So stepping from a restored snapshot is bit-identical to stepping from the original, whatever the world did in
between. Warm starting and contact persistence still work across the substeps of one step.

Tunnelling: the field walls are thick segments placed outside the field; each step is split into
``substeps`` (at least), and into more when the ball is fast, so the ball never travels more than
``max_ball_travel`` per substep (less than the ball radius plus half a goal wall).

Hot path (the planner): restore + step + snapshot. It talks to Chipmunk through pymunk's cffi library
(``pymunk._chipmunk_cffi``) and its batch iterators with preallocated buffers; pymunk is pinned at 7.4.0.
"""

from __future__ import annotations

import math
import os
import struct
from collections.abc import Iterable, Mapping, Sequence
from itertools import repeat
from operator import add
from types import MappingProxyType
from typing import Any

import pymunk
import pymunk.batch
from pymunk._chipmunk_cffi import ffi, lib

from ..game.state import RUNNING, GameSituation
from .field import Field
from .spec import BallSpec, RobotSpec
from .types import STOP_ACTION, BallState, Contact, RobotAction, RobotId, RobotState, WorldState, world_state

__all__ = ["SimWorld", "Snapshot", "CAT_BALL", "CAT_ROBOT", "CAT_WALL", "CAT_GOAL"]

CAT_BALL = 0x1
CAT_ROBOT = 0x2
CAT_WALL = 0x4
CAT_GOAL = 0x8
_ALL = 0xFFFFFFFF

_F_STATE = lib.ANGLE | lib.POSITION | lib.VELOCITY | lib.ANGULAR_VELOCITY  # 6 floats: a, x, y, vx, vy, w
_F_FORCE = lib.FORCE | lib.TORQUE  # 3 floats: fx, fy, t
_F_ARB_INT = lib.BODY_A_ID | lib.BODY_B_ID  # 2 ints
_F_ARB = _F_ARB_INT | lib.TOTAL_IMPULSE | lib.NORMAL  # + 4 floats: jx, jy, nx, ny

_ZERO = (0.0, 0.0)
_GET = ffi.addressof(lib, "pmSpaceBodyGetIteratorFuncBatched")
_SET = ffi.addressof(lib, "pmSpaceBodySetIteratorFuncBatched")
_ARB = ffi.addressof(lib, "pmSpaceArbiterIteratorFuncBatched")

# the Chipmunk functions of the hot path as module globals (a global read is cheaper than ``lib``'s getattr)
_each_body = lib.cpSpaceEachBody
_space_step = lib.cpSpaceStep
_each_arbiter = lib.cpSpaceEachCachedArbiter
_get_velocity = lib.cpBodyGetVelocity
_set_velocity = lib.cpBodySetVelocity
_remove_shape = lib.cpSpaceRemoveShape
_add_shape = lib.cpSpaceAddShape
_set_id_counter = lib.cpSpaceSetShapeIDCounter
_join = b"".join

Snapshot = Any
"""Opaque saved state (``SimWorld``: one ``bytes``, see :meth:`SimWorld.snapshot`)."""

RobotInit = RobotState | tuple[float, float, float] | tuple[float, float, float, float, float, float]


# Viscous damping (1/s) of a ball inside a goal moving back toward the field: the rebound off the back wall
# dies within the 0.18 m deep goal (up to about 7 m/s), so the ball stays in (the issue saw one roll 6 m back out).
_NET_DAMPING = 40.0


_BRAKING = -1e-9
"""The servo brakes (``max_decel``) where dv . v is below this (m^2/s^2), else accelerates (``max_accel``). At
exactly 0 a robot at rest took either limit by the sign of a rounding residue (vx = -6.5e-19 m/s after a
stop): the same command a radio round trip rounds differently (field -> robot -> field frame) gave 4 m/s^2
in one world and 5 m/s^2 in the other, and the closed loop's prediction drifted into a missed shot."""


def _canonical_pair(pos: int, flip: bool, more: Sequence[tuple[int, bool]], ja_lo: bool, imps: Sequence[float],
                    flts: Sequence[float], imp: float = 0.0) -> tuple[float, float, float]:
    """Impulse and normal (from the row's first body to its second) of a body pair touching through several
    arbiters, whatever order Chipmunk reports them in (its contact cache iterates in an order that follows
    memory addresses, so it differs between processes): the normal of the arbiter whose normal, seen from the
    body of lower index, is the least; the impulses added to ``imp`` from the smallest."""
    best: tuple[float, float] | None = None
    nx = ny = 0.0
    for p, f in ((pos, flip), *more):
        mx = flts[4 * p + 2]
        my = flts[4 * p + 3]
        if f:
            mx = -mx
            my = -my
        c = (mx, my) if ja_lo else (-mx, -my)
        if best is None or c < best:
            best = c
            nx = mx
            ny = my
    for v in sorted([imps[pos], *(imps[p] for p, _ in more)]):
        imp += v
    return imp, nx, ny


def _float_array(n: int) -> Any:
    # pmFloatArrayPush grows when num reaches max-1: keep headroom so the storage never moves.
    return ffi.gc(lib.pmFloatArrayNew(n + 8), lib.pmFloatArrayFree)


def _int_array(n: int) -> Any:
    return ffi.gc(lib.pmIntArrayNew(n + 8), lib.pmIntArrayFree)


def _count(array: Any) -> Any:
    """A batch array's ``num`` (its fill count, the batch iterators' cursor) as a writable int view: cheaper to
    read and reset than the cdata field (the struct itself never moves, even when its storage grows)."""
    return memoryview(ffi.buffer(array, ffi.sizeof(ffi.typeof(array).item))).cast("i")


def _wrap_angle(a: float) -> float:
    return math.atan2(math.sin(a), math.cos(a))


class SimWorld:
    """A Division A/B SSL field with a ball and robots, simulated by pymunk. Implements ``PhysicsWorld``.

    ``robots`` maps each robot (or is a list of ``(robot, init)`` pairs) to its initial pose ``(x, y, theta)``,
    ``(x, y, theta, vx, vy, w)`` or a :class:`RobotState`. ``ball`` is a :class:`BallState`, an ``(x, y)``,
    ``(x, y, vx, vy)`` or ``(x, y, vx, vy, z)`` tuple, or None (at rest on the centre spot). ``robot_spec``
    applies to every robot unless ``robot_specs`` overrides it per robot. Each :meth:`step` is split into at
    least ``substeps`` physics steps (more when the ball is fast: ``max_ball_travel`` per substep).

    ``core`` (``python``, ``native``, ``auto``; None: ``$TACTIC_CORE``, see :mod:`runtime.core`) picks who steps
    it: this class's Python code, or the native core over the same pymunk space, bit-identical (same snapshots,
    contacts and states).

    Both teams are the same kind of body; which robots the planner controls is the caller's business.
    Main methods: :meth:`step`, :meth:`state`, :meth:`snapshot`, :meth:`restore` (the ``PhysicsWorld``
    protocol); :meth:`set_robot`, :meth:`set_ball`, :meth:`set_state` (teleports with velocities);
    :meth:`has_ball`, :meth:`holds_ball`, :meth:`kicker_ready`, :meth:`robot_state`, :meth:`ball_state`.
    """

    core = "python"
    """Which core steps this world: ``python`` (this class's code, the reference) or ``native``
    (runtime._native's NativeWorld over the same pymunk space, bit-identical)."""

    def __new__(cls, *args: Any, core: str | None = None, **kwargs: Any) -> SimWorld:
        return object.__new__(_core_class(cls, core))

    def _attach_core(self) -> None:
        """Hook of the native core (the Python core keeps its state in this object)."""

    def __init__(
        self,
        field: Field,
        robots: Mapping[RobotId, RobotInit] | Iterable[tuple[RobotId, RobotInit]],
        ball: BallState | tuple[float, ...] | None = None,
        *,
        robot_spec: RobotSpec | None = None,
        robot_specs: Mapping[RobotId, RobotSpec] | None = None,
        ball_spec: BallSpec | None = None,
        substeps: int = 4,
        max_ball_travel: float = 0.02,
        wall_thickness: float = 1.0,
        iterations: int = 10,
        servo_every_substep: bool = False,
        t: float = 0.0,
        core: str | None = None,
    ) -> None:
        if not (isinstance(substeps, int) and substeps >= 1):
            raise ValueError(f"substeps must be an integer >= 1, got {substeps!r}")
        if not (math.isfinite(max_ball_travel) and max_ball_travel > 0):
            raise ValueError(f"max_ball_travel must be a positive number of metres, got {max_ball_travel!r}")
        if not (math.isfinite(wall_thickness) and wall_thickness > 0):
            raise ValueError(f"wall_thickness must be a positive number of metres, got {wall_thickness!r}")
        self.field = field
        self._net = (field.half_length, field.goal_width / 2)  # goal mouths: the damped net behind them
        self.substeps = substeps
        self.servo_every_substep = bool(servo_every_substep)
        self.max_ball_travel = float(max_ball_travel)
        self.ball_spec = ball_spec or BallSpec()
        self._ball_radius = self.ball_spec.radius
        robot_map: dict[RobotId, RobotInit] = dict(robots.items() if isinstance(robots, Mapping) else robots)
        base = robot_spec or RobotSpec()
        overrides = dict(robot_specs or {})
        ids = tuple(sorted(robot_map))
        unknown = set(overrides) - set(ids)
        if unknown:
            names = sorted(map(str, unknown))
            raise ValueError(f"robot_specs names robots that are not in the world: {names}")
        self._ids: tuple[RobotId, ...] = ids
        self._index = {rid: k for k, rid in enumerate(ids)}
        self.robot_specs: dict[RobotId, RobotSpec] = {rid: overrides.get(rid, base) for rid in ids}
        self.game: GameSituation = RUNNING  # the referee's game state the world's states carry (set_game)
        n = len(ids)
        self._n = n

        space = pymunk.Space()
        space.collision_slop = 0.0005
        space.collision_persistence = 1  # cache = exactly the pairs touching in the last substep
        space.iterations = iterations
        space.gravity = (0.0, 0.0)
        space.damping = 1.0
        self._space = space
        self._sp = space._space

        # --- dynamic bodies, in a fixed order: ball, then robots sorted by id -----------------------------
        bs = self.ball_spec
        self._ball_body = pymunk.Body(bs.mass, bs.moment)
        self._ball_shape = pymunk.Circle(self._ball_body, bs.radius)
        self._ball_shape.elasticity = bs.restitution
        self._ball_shape.friction = bs.friction
        self._ground_filter = pymunk.ShapeFilter(categories=CAT_BALL, mask=_ALL)
        self._air_filter = pymunk.ShapeFilter(categories=CAT_BALL, mask=CAT_WALL | CAT_GOAL)
        self._ball_shape.filter = self._ground_filter
        space.add(self._ball_body)
        self._ball_m_inv = 1.0 / lib.cpBodyGetMass(self._ball_body._body)  # Chipmunk's m_inv (cpBodySetMass)

        self._robot_bodies: list[pymunk.Body] = []
        self._robot_shapes: list[pymunk.Poly] = []
        robot_filter = pymunk.ShapeFilter(categories=CAT_ROBOT, mask=_ALL)
        consts = []
        for rid in ids:
            sp = self.robot_specs[rid]
            verts = self.robot_outline(sp)
            inertia = sp.inertia if sp.inertia is not None else pymunk.moment_for_poly(sp.mass, verts)
            body = pymunk.Body(sp.mass, inertia)
            shape = pymunk.Poly(body, verts, radius=0.0)
            shape.elasticity = sp.restitution
            shape.friction = sp.friction
            shape.filter = robot_filter
            space.add(body)
            self._robot_bodies.append(body)
            self._robot_shapes.append(shape)
            consts.append(_RobotConsts(sp, inertia, bs))
        self._consts = consts
        self._consts_of = dict(zip(ids, consts, strict=True))
        # half side of the box around the ball outside which no robot passes the break-beam test (state())
        self._reach_box = max((c.reach for c in consts), default=0.0) + 1e-3
        # per robot: the command limits of a step (speed, turn rate, kick and chip speed, kick gain)
        self._servo_cache: dict[float, tuple[tuple[float, ...], ...]] = {}
        self._step_cache: dict[float, tuple[tuple[Any, ...], ...]] = {}
        self._pairs: dict[bytes, tuple[Any, ...]] = {}  # see _pair_layout

        # --- static bodies: walls and goals (added after the dynamic ones) --------------------------------
        self._wall_body = pymunk.Body(body_type=pymunk.Body.STATIC)
        self._goal_body = pymunk.Body(body_type=pymunk.Body.STATIC)
        space.add(self._wall_body, self._goal_body)
        static_shapes = self._build_walls(wall_thickness) + self._build_goals()
        space.add(*static_shapes)
        self._static_shapes = static_shapes

        # --- shapes of the dynamic bodies, re-added at every canonical reset ------------------------------
        self._dyn_shapes = [self._ball_shape, *self._robot_shapes]
        self._dyn_shape_ptrs = [s._shape for s in self._dyn_shapes]
        space.add(*self._dyn_shapes)
        self._id_base = len(static_shapes)  # shape ids: statics 0..k-1, dynamics k.. after every reset

        # body index order == Chipmunk's body iteration order: dynamic (ball, robots), then static.
        self._bodies: list[pymunk.Body] = [
            self._ball_body, *self._robot_bodies, self._wall_body, self._goal_body]
        self._body_ptrs = [b._body for b in self._bodies]
        self._dyn_body_ptrs = self._body_ptrs[: n + 1]
        self._nbodies = len(self._bodies)
        self._names = ["ball", *(str(r) for r in ids), "wall", "goal"]
        self._index_of_body_id = {b.id: k for k, b in enumerate(self._bodies)}
        self._check_iteration_order()
        self._attach_core()  # the native core takes over the step and the mutable state from here

        # --- preallocated batch buffers ---------------------------------------------------------------------
        nb = self._nbodies
        self._nstate = 6 * nb
        self._nstate_bytes = 8 * self._nstate
        self._get_arr = _float_array(self._nstate)
        self._get_int = _int_array(4)
        self._get_data = ffi.new("pmBatchedData *")
        self._get_data.fields = _F_STATE
        self._get_data.floatArray = self._get_arr
        self._get_data.intArray = self._get_int
        # the read buffer seen as doubles (the storage never moves): a read converts only what is looked at
        self._get_buf = ffi.buffer(self._get_arr.arr, 8 * self._nstate)
        self._get_bytes = memoryview(self._get_buf)  # the read buffer's bytes (a snapshot's first part)
        self._get_view: Any = memoryview(self._get_buf).cast("d")
        self._get_num = _count(self._get_arr)
        self._set_arr = _float_array(self._nstate)
        self._set_data = ffi.new("pmBatchedData *")
        self._set_data.fields = _F_STATE
        self._set_data.floatArray = self._set_arr
        self._set_data.intArray = self._get_int
        self._set_num = _count(self._set_arr)
        self._set_ptr = self._set_arr.arr  # its storage never moves (the set iterator only reads it)
        self._force_arr = _float_array(3 * nb)
        self._force_arr.arr[0 : 3 * nb] = [0.0] * (3 * nb)
        self._force_data = ffi.new("pmBatchedData *")
        self._force_data.fields = _F_FORCE
        self._force_data.floatArray = self._force_arr
        self._force_data.intArray = self._get_int
        self._forces = self._force_arr.arr  # written in place: fx, fy, torque per body (statics stay 0)
        self._force_num = _count(self._force_arr)
        self._arb_f = _float_array(64)
        self._arb_i = _int_array(32)
        self._arb_data = ffi.new("pmBatchedData *")
        self._arb_data.fields = _F_ARB
        self._arb_data.floatArray = self._arb_f
        self._arb_data.intArray = self._arb_i
        self._arb_f_num = _count(self._arb_f)
        self._arb_i_num = _count(self._arb_i)
        self._vel_arr = _float_array(3 * nb)  # velocities saved while folding position corrections
        self._vel_get = ffi.new("pmBatchedData *")
        self._vel_get.fields = lib.VELOCITY | lib.ANGULAR_VELOCITY
        self._vel_get.floatArray = self._vel_arr
        self._vel_get.intArray = self._get_int
        self._zero_arr = _float_array(3 * nb)
        self._zero_arr.arr[0 : 3 * nb] = [0.0] * (3 * nb)
        self._floats = struct.Struct(f"={self._nstate}d")
        self._extras = struct.Struct(f"={4 + n}d{1 + n}?")  # t, z, vz, slide, cooldowns; airborne, holds
        self._snap_bytes = self._nstate_bytes + self._extras.size
        self._vel_zero = ffi.new("pmBatchedData *")
        self._vel_zero.fields = lib.VELOCITY | lib.ANGULAR_VELOCITY
        self._vel_zero.floatArray = self._zero_arr
        self._vel_zero.intArray = self._get_int

        # --- our own mutable state (saved in snapshots) -----------------------------------------------------
        self._t = float(t)
        self._ball_z = 0.0
        self._ball_vz = 0.0
        self._airborne = False
        self._slide_ref = 0.0  # speed at which the ball last started sliding
        self._fired = False  # a kicker fired in the step being run (once per step)
        self._held = [False] * n  # dribbler holds the ball
        self._cooldown = [0.0] * n  # kicker recharge time left
        self._last_contacts: list[Contact] = []
        self._state_cache: WorldState | None = None  # state() while the world is unchanged (None: changed)
        self._state_vals: list[float] = []  # the bodies as state() read them (valid with _state_cache)
        self._cmds: list[tuple[bool, float, float, float, float, bool, bool]] = [
            (False, 0.0, 0.0, 0.0, 0.0, False, False)] * n

        for rid, init in robot_map.items():
            self.set_robot(rid, init)
        self.set_ball(ball if ball is not None else BallState(0.0, 0.0))

    # ------------------------------------------------------------------------------------------------------
    # geometry
    @staticmethod
    def robot_outline(spec: RobotSpec) -> list[tuple[float, float]]:
        """Polygon of the robot body in its own frame (+x forward): the circle cut by the flat front face."""
        r, c2d, n = spec.radius, spec.center_to_dribbler, spec.polygon_arc_vertices
        phi0 = math.acos(c2d / r)
        span = 2 * math.pi - 2 * phi0
        return [(r * math.cos(phi0 + span * i / n), r * math.sin(phi0 + span * i / n)) for i in range(n + 1)]

    def _build_walls(self, thick: float) -> list[pymunk.Shape]:
        """Four thick segments whose inner surfaces are the field walls (centre lines ``thick`` outside)."""
        wx, wy = self.field.wall_x, self.field.wall_y
        ex, ey = wx + thick, wy + thick
        segs = [((-ex, ey), (ex, ey)), ((-ex, -ey), (ex, -ey)),
                ((ex, -ey), (ex, ey)), ((-ex, -ey), (-ex, ey))]
        shapes: list[pymunk.Shape] = []
        for a, b in segs:
            s = pymunk.Segment(self._wall_body, a, b, thick)
            s.elasticity = 1.0
            s.friction = 1.0
            s.filter = pymunk.ShapeFilter(categories=CAT_WALL, mask=_ALL)
            shapes.append(s)
        return shapes

    def goal_boxes(self) -> list[tuple[float, float, float, float]]:
        """The goal walls as (x0, y0, x1, y1) boxes: for each goal two side walls (their ends are the posts)
        and the back wall, ``goal_wall`` thick, around a mouth ``goal_width`` wide and ``goal_depth`` deep."""
        f = self.field
        hl, gw, gd, t = f.half_length, f.goal_width / 2, f.goal_depth, f.goal_wall
        boxes = []
        for sgn in (1.0, -1.0):
            x_in, x_back, x_out = sgn * hl, sgn * (hl + gd), sgn * (hl + gd + t)
            lo, hi = min(x_in, x_out), max(x_in, x_out)
            boxes.append((lo, gw, hi, gw + t))
            boxes.append((lo, -gw - t, hi, -gw))
            blo, bhi = min(x_back, x_out), max(x_back, x_out)
            boxes.append((blo, -gw - t, bhi, gw + t))
        return boxes

    def _build_goals(self) -> list[pymunk.Shape]:
        shapes: list[pymunk.Shape] = []
        for x0, y0, x1, y1 in self.goal_boxes():
            p = pymunk.Poly(self._goal_body, [(x0, y0), (x1, y0), (x1, y1), (x0, y1)], radius=0.0)
            p.elasticity = 1.0
            p.friction = 1.0
            p.filter = pymunk.ShapeFilter(categories=CAT_GOAL, mask=_ALL)
            shapes.append(p)
        return shapes

    def _check_iteration_order(self) -> None:
        data = pymunk.batch.Buffer()
        pymunk.batch.get_space_bodies(self._space, pymunk.batch.BodyFields.BODY_ID, data)
        order = list(memoryview(data.int_buf()).cast("P"))
        if order != [b.id for b in self._bodies]:  # pragma: no cover - guards a pymunk behaviour change
            raise RuntimeError("pymunk body iteration order changed: SimWorld's batch layout is invalid")

    # ------------------------------------------------------------------------------------------------------
    # PhysicsWorld
    @property
    def time(self) -> float:
        return self._t

    @property
    def robot_ids(self) -> tuple[RobotId, ...]:
        return self._ids

    @property
    def space(self) -> pymunk.Space:
        """The underlying pymunk space (read-only use: queries, drawing). Do not add or remove bodies."""
        return self._space

    @property
    def last_contacts(self) -> list[Contact]:
        """The collision list returned by the last :meth:`step`."""
        return self._last_contacts

    def _read(self) -> list[float]:
        """Every body's (angle, x, y, vx, vy, w), in body order, as a list (a copy)."""
        self._get_num[0] = 0
        _each_body(self._sp, _GET, self._get_data)
        return self._get_view.tolist()  # type: ignore[no-any-return]

    def _look(self) -> Sequence[float]:
        """Read the bodies into the read buffer and return its live view (valid until the next read)."""
        self._get_num[0] = 0
        _each_body(self._sp, _GET, self._get_data)
        return self._get_view  # type: ignore[no-any-return]

    def _canonical_reset(self) -> None:
        sp = self._sp
        ptrs = self._dyn_shape_ptrs
        k = len(ptrs)
        list(map(_remove_shape, repeat(sp, k), ptrs))
        _set_id_counter(sp, self._id_base)
        list(map(_add_shape, repeat(sp, k), ptrs))

    def bare_step(self, dt: float) -> None:
        """The floor of a step, for benchmarks: the canonical reset, the force buffer as it stands and
        ``substeps`` Chipmunk steps; no servo, ball model, dribbler, kicker, contacts or time."""
        self._canonical_reset()
        sp, fnum, fdata = self._sp, self._force_num, self._force_data
        h = dt / self.substeps
        for _ in range(self.substeps):
            fnum[0] = 0
            _each_body(sp, _SET, fdata)
            _space_step(sp, h)
        self._state_cache = None

    def step(
        self, actions: Mapping[RobotId, RobotAction] | Sequence[RobotAction | None], dt: float
    ) -> list[Contact]:
        """Advance by ``dt`` seconds under ``actions`` (robots without one get a stop command).

        ``actions`` maps robot ids to actions, or is a sequence in :attr:`robot_ids` order (faster).
        Returns L: one :class:`Contact` per pair of bodies that touched during the step, sorted by body, with
        the summed impulse magnitude (N s) over the substeps and the approach speed (m/s: the relative
        velocity of the two bodies' centres along the contact normal at the start of the step, 0 if they
        were separating).

        The step's parts, in order: the robots' commands and servo forces (:meth:`_commands`), how many
        substeps (:meth:`_substep_count`), the robots whose dribbler or kicker may reach the ball
        (:meth:`_near_ball`), the canonical reset, the substeps (:meth:`_substeps`: dribbler and kicker, the
        ball's own force, Chipmunk, the contacts touching), the last substep's position corrections folded in
        (:meth:`_fold_corrections`), the kickers' recharge, and the contacts summed per pair of bodies
        (:meth:`_contacts`).
        """
        if not (dt > 0 and math.isfinite(dt)):
            raise ValueError(f"dt must be a positive finite number of seconds, got {dt!r}")
        # the bodies at the start of the step: as state() read them when its picture is current
        vals0 = self._state_vals if self._state_cache is not None else self._read()
        active, max_kick = self._commands(actions, dt, vals0)
        nsub, h = self._substep_count(vals0, max_kick, dt)
        cand = self._near_ball(active, vals0, max_kick, dt)
        self._canonical_reset()
        runs, touched, run_imp, run_flts = self._substeps(vals0, cand, nsub, h)
        conf = self._fold_corrections(touched, run_imp, run_flts, runs, h)
        cooldown = self._cooldown
        if self._n and max(cooldown) > 0.0:
            for k in range(self._n):
                if cooldown[k] > 0.0:
                    cooldown[k] = max(0.0, cooldown[k] - dt)
        self._t += dt
        contacts = self._contacts(runs, conf, vals0)
        self._last_contacts = contacts
        self._state_cache = None
        return contacts

    def _commands(self, actions: Mapping[RobotId, RobotAction] | Sequence[RobotAction | None], dt: float,
                  vals0: Sequence[float]) -> tuple[list[int], float]:
        """Parse and clamp every robot's command, then the firmware servo toward it over the step (the same float
        operations as :meth:`_servo`), its force and torque held over the substeps and written to the force buffer
        in one slice. With ``servo_every_substep`` the substeps' ``_servo`` calls overwrite them from the parsed
        commands (kept for every robot then; else only where the dribbler or kicker may act). Returns the robots
        whose dribbler or kicker may act (their commands in ``_cmds``) and the fastest kick."""
        n = self._n
        cooldown = self._cooldown
        held = self._held
        acts: Iterable[RobotAction | None]
        if type(actions) is dict or isinstance(actions, Mapping):
            acts = map(actions.get, self._ids)
        else:
            acts = list(actions)
            if len(acts) != n:
                raise ValueError(f"expected {n} actions in robot_ids order, got {len(acts)}")
        cmds = self._cmds
        max_kick = 0.0
        per_sub = self.servo_every_substep
        active = []
        sqrt = math.sqrt
        isfinite = math.isfinite
        cos, sin = math.cos, math.sin
        horizon = dt
        per = self._step_cache.get(horizon)
        if per is None:
            per = self._step_consts(horizon)
        out: list[float] = []
        push = out.extend
        k = 0
        # (acts and per hold the n robots; the slices of the read buffer the statics too)
        for a, (vmax, vmax2, wmax, nwmax, max_kick_k, max_chip_k, kick_gain, amax_h, dmax_h, q, alim, nalim, inertia,
                damped, mld, iad), cd, hk, ang, vx, vy, w in zip(acts, per, cooldown, held, vals0[6::6], vals0[9::6],
                                                        vals0[10::6], vals0[11::6], strict=False):
            if a is None:
                a = STOP_ACTION
            tx, ty, cw, frame, ks, chip, drib = a
            if not isfinite(tx + ty + cw + ks):
                raise ValueError(f"non-finite action for {self._ids[k]}: {a!r}")
            sp2 = tx * tx + ty * ty
            if sp2 > vmax2:
                sc = vmax / sqrt(sp2)
                tx *= sc
                ty *= sc
            if cw > wmax:
                cw = wmax
            elif cw < nwmax:
                cw = nwmax
            kick = 0.0
            if ks > 0.0 and cd <= 0.0:
                kick = max_chip_k if chip else max_kick_k
                if ks < kick:
                    kick = ks
                kick *= kick_gain  # calibrated: the ball speed the kicker really gives
                if kick > max_kick:
                    max_kick = kick
            rf = frame == "robot"
            if not rf and frame != "field":
                raise ValueError(f"action frame must be 'robot' or 'field', got {frame!r} for {self._ids[k]}")
            if drib or kick or hk:
                active.append(k)
                cmds[k] = (rf, tx, ty, cw, kick, chip, drib)
            elif per_sub:
                cmds[k] = (rf, tx, ty, cw, kick, chip, drib)
            # the servo
            if rf and (tx or ty):
                ca = cos(ang)
                sa = sin(ang)
                tx, ty = ca * tx - sa * ty, sa * tx + ca * ty
            dvx = tx - vx
            dvy = ty - vy
            if dvx or dvy:
                lim = dmax_h if dvx * vx + dvy * vy < _BRAKING else amax_h
                dv2 = dvx * dvx + dvy * dvy
                if dv2 > lim * lim:
                    s = lim / sqrt(dv2)
                    dvx *= s
                    dvy *= s
                fx = q * dvx
                fy = q * dvy
            else:
                fx = fy = 0.0
            dw = cw - w
            if dw:
                if dw > alim:
                    dw = alim
                elif dw < nalim:
                    dw = nalim
                tq = inertia * dw / horizon
            else:
                tq = 0.0
            if damped:
                fx -= mld * vx
                fy -= mld * vy
                tq -= iad * w
            push((fx, fy, tq))
            k += 1
        self._forces[3: 3 + 3 * k] = out
        return active, max_kick

    def _substep_count(self, vals0: Sequence[float], max_kick: float, dt: float) -> tuple[int, float]:
        """The number of substeps and their length: ``substeps``, or more so that the ball (at its speed or the
        fastest kick's) travels at most ``max_ball_travel`` per substep."""
        bvx, bvy = vals0[3], vals0[4]
        fast = max(math.sqrt(bvx * bvx + bvy * bvy), max_kick)
        nsub = self.substeps
        if fast * dt > nsub * self.max_ball_travel:
            nsub = math.ceil(fast * dt / self.max_ball_travel)
        return nsub, dt / nsub

    def _near_ball(self, active: list[int], vals0: Sequence[float], max_kick: float, dt: float) -> list[int]:
        """The robots whose dribbler or kicker may act on the ball during this step (of those that want to)."""
        cand: list[int] = []
        if active:
            consts = self._consts
            held = self._held
            bx, by, bvx, bvy = vals0[1], vals0[2], vals0[3], vals0[4]
            bspd = abs(bvx) + abs(bvy) + max_kick
            for k in active:
                j = 6 + 6 * k
                dx = bx - vals0[j + 1]
                dy = by - vals0[j + 2]
                reach = consts[k].reach + (abs(vals0[j + 3]) + abs(vals0[j + 4]) + bspd) * dt + 0.01
                if held[k] or dx * dx + dy * dy < reach * reach:
                    cand.append(k)
        return cand

    def _substeps(self, vals0: Sequence[float], cand: list[int], nsub: int, h: float
                  ) -> tuple[list[tuple[bytes, list[float], list[float]]], bytes, list[float], list[float]]:
        """Run the ``nsub`` substeps of length ``h``: in each, the dribblers and kickers of ``cand``
        (:meth:`_ball_contact`), the free ball's rolling and sliding (:meth:`_ball_drag`), damping and the goal
        net, the forces into Chipmunk and its step, the ball's flight, and the pairs of bodies touching. Returns
        the runs of substeps touching the same pairs (body ids, impulses summed over the run, the arbiter data of
        its first substep), the last substep's pairs (b"" if none) and that open run's impulses and data."""
        vals: Sequence[float] = vals0
        bx, by, bvx, bvy = vals[1], vals[2], vals[3], vals[4]
        net_x, net_y = self._net
        per_sub = self.servo_every_substep
        sp = self._sp
        fnum = self._force_num
        forces = self._forces
        fdata = self._force_data
        ball_ptr = self._body_ptrs[0]
        bm = self.ball_spec.mass
        arb_i, arb_f, arb_data = self._arb_i, self._arb_f, self._arb_data
        arb_i_num, arb_f_num = self._arb_i_num, self._arb_f_num
        runs: list[tuple[bytes, list[float], list[float]]] = []  # runs of substeps touching the same pairs
        touched = b""  # body ids (a, b, a, b...) of the pairs touching in the last substep, as bytes
        run_imp: list[float] = []  # their impulses summed over the run of substeps with the same pairs
        run_flts: list[float] = []  # arbiter data of the run's first substep (for the normals)
        hypot = math.hypot
        buffer = ffi.buffer
        m_inv = self._ball_m_inv
        ball_damping = self.ball_spec.damping
        na = 0  # arbiters of the last substep
        ball_fx = ball_fy = 0.0  # the force on the ball in the last substep
        self._fired = False

        for sub in range(nsub):
            if sub:
                if per_sub or cand:
                    vals = self._look()  # the live buffer (vals0 keeps the start of the step)
                    bx, by, bvx, bvy = vals[1], vals[2], vals[3], vals[4]
                elif bvx or bvy or self._airborne:
                    if na:
                        v = _get_velocity(ball_ptr)
                        bvx = v.x
                        bvy = v.y
                    else:  # nothing touched in the last substep: Chipmunk only integrated the ball's force
                        # (cpBodyUpdateVelocity: v * damping + (gravity + f * m_inv) * h, damping 1, no gravity)
                        bvx = bvx + (0.0 + ball_fx * m_inv) * h
                        bvy = bvy + (0.0 + ball_fy * m_inv) * h
            if per_sub:
                self._servo(vals, h)
            if cand:
                bvx, bvy, ball_fx, ball_fy, ball_held, kicked = self._ball_contact(cand, vals, bx, by, bvx, bvy, h,
                                                                                   nsub - sub)
            else:
                ball_fx = ball_fy = 0.0
                ball_held = kicked = False
            # ball: held -> dribbler force; airborne -> ballistic; else sliding/rolling deceleration
            if not (ball_held or self._airborne or kicked):
                if bvx or bvy:
                    ball_fx, ball_fy, bvx, bvy = self._ball_drag(bvx, bvy, h, ball_fx, ball_fy)
                else:
                    self._slide_ref = 0.0
            if ball_damping:
                ball_fx -= bm * ball_damping * bvx
                ball_fy -= bm * ball_damping * bvy
            if (bx > net_x and bvx < 0 or bx < -net_x and bvx > 0) and -net_y < by < net_y:
                # inside a goal and coming back out: the net takes the rebound (no bounce back into play)
                ball_fx -= bm * _NET_DAMPING * bvx
                ball_fy -= bm * _NET_DAMPING * bvy
            forces[0] = ball_fx
            forces[1] = ball_fy
            fnum[0] = 0
            _each_body(sp, _SET, fdata)
            _space_step(sp, h)

            if self._airborne:
                self._fly(h)

            # contacts of this substep (the cache holds exactly the pairs touching in it)
            arb_i_num[0] = 0
            arb_f_num[0] = 0
            _each_arbiter(sp, _ARB, arb_data)
            na = arb_i_num[0] >> 1
            if na:
                ids = buffer(arb_i.arr, 16 * na)[:]
                flts = ffi.unpack(arb_f.arr, 4 * na)
                if ids == touched:  # the same pairs as in the last substep: add impulses in place
                    run_imp = list(map(add, run_imp, map(hypot, flts[0::4], flts[1::4])))
                else:
                    if touched:
                        runs.append((touched, run_imp, run_flts))
                    touched = ids
                    run_flts = flts
                    run_imp = list(map(hypot, flts[0::4], flts[1::4]))
            elif touched:
                runs.append((touched, run_imp, run_flts))
                touched = b""
        return runs, touched, run_imp, run_flts

    def _ball_contact(self, cand: list[int], vals: Sequence[float], bx: float, by: float, bvx: float, bvy: float,
                      h: float, left: int) -> tuple[float, float, float, float, bool, bool]:
        """One substep of the dribblers and kickers of the robots ``cand`` near the ball (``left`` substeps
        to go, this one included): a kicker fires once per step (along the heading; a chip also goes up), a
        dribbler takes or loses the ball, a held ball is servoed to the dribbler point. Returns the ball's
        velocity, the dribblers' force on it, whether it is held and whether a kick fired in this substep."""
        consts = self._consts
        cmds = self._cmds
        held = self._held
        cooldown = self._cooldown
        bm = self.ball_spec.mass
        sqrt = math.sqrt
        ball_fx = 0.0
        ball_fy = 0.0
        ball_held = False
        kicked = False
        airborne = self._airborne
        for k in cand:
            rf, cx, cy, cw, kick, chip, drib = cmds[k]
            c = consts[k]
            j = 6 + 6 * k
            px, py = vals[j + 1], vals[j + 2]
            dx = bx - px
            dy = by - py
            if dx * dx + dy * dy >= c.reach2:
                if held[k]:
                    held[k] = False
                    self._slide_ref = math.hypot(bvx, bvy)
                continue
            ang = vals[j]
            ca = math.cos(ang)
            sa = math.sin(ang)
            lx = ca * dx + sa * dy
            ly = -sa * dx + ca * dy
            inbox = (not airborne) and c.box_x0 <= lx <= c.box_x1 and -c.box_y <= ly <= c.box_y
            if kick and not self._fired and inbox:
                # the kicker fires: the ball leaves along the heading (a chip also goes up)
                self._fired = kicked = True
                cmds[k] = (rf, cx, cy, cw, 0.0, chip, drib)
                held[k] = False
                cooldown[k] = c.recharge + h * left
                if chip:
                    hs = kick * c.chip_cos
                    self._ball_vz = kick * c.chip_sin
                    self._ball_z = 0.0
                    self._airborne = airborne = True
                    self._ball_shape.filter = self._air_filter
                else:
                    hs = kick
                bvx = ca * hs
                bvy = sa * hs
                _set_velocity(self._body_ptrs[0], (bvx, bvy))
                self._slide_ref = hs
                continue
            if held[k]:
                inside = c.box_x0 <= lx <= c.rel_x1 and -c.rel_y <= ly <= c.rel_y
                if not drib or airborne or not inside:
                    held[k] = False
                    self._slide_ref = math.hypot(bvx, bvy)
            elif drib and inbox:
                held[k] = True
            if held[k]:
                # servo the ball to the dribbler point, moving with the robot; capped -> it slips away
                vx, vy, w = vals[j + 3], vals[j + 4], vals[j + 5]
                ox = ca * c.hold_x
                oy = sa * c.hold_x
                ax = (vx - w * oy - bvx) / h + c.hold_kp * (px + ox - bx)
                ay = (vy + w * ox - bvy) / h + c.hold_kp * (py + oy - by)
                a2 = ax * ax + ay * ay
                if a2 > c.hold_amax2:
                    s = c.hold_amax / sqrt(a2)
                    ax *= s
                    ay *= s
                ball_fx += bm * ax
                ball_fy += bm * ay
                ball_held = True
        return bvx, bvy, ball_fx, ball_fy, ball_held, kicked

    def _ball_drag(self, bvx: float, bvy: float, h: float, ball_fx: float, ball_fy: float
                   ) -> tuple[float, float, float, float]:
        """The free rolling ball's deceleration over one substep (sliding until its speed falls to
        ``switch_ratio`` of the fastest since the last push, then rolling; a ball stopping within the substep
        is brought to rest exactly). Returns the force on the ball and its velocity (zeroed when it stops)."""
        bs = self.ball_spec
        spd = math.sqrt(bvx * bvx + bvy * bvy)
        if spd > self._slide_ref:
            self._slide_ref = spd
        thr = bs.switch_ratio * self._slide_ref
        if spd > thr:
            dec = sliding_decel = bs.sliding_decel
            if dec * h > spd - thr:  # reaches the rolling speed inside this substep: slide, then roll
                dec = (spd - thr + bs.rolling_decel * (h - (spd - thr) / sliding_decel)) / h
        else:
            dec = bs.rolling_decel
        bm = bs.mass
        if spd <= dec * h:
            if spd < 1e-9:
                _set_velocity(self._body_ptrs[0], (0.0, 0.0))
                bvx = bvy = 0.0
                self._slide_ref = 0.0
            else:
                ball_fx = -bm * bvx / h
                ball_fy = -bm * bvy / h
        else:
            q = bm * dec / spd
            ball_fx = -q * bvx
            ball_fy = -q * bvy
        return ball_fx, ball_fy, bvx, bvy

    def _fold_corrections(self, touched: bytes, run_imp: list[float], run_flts: list[float],
                          runs: list[tuple[bytes, list[float], list[float]]], h: float) -> tuple[Any, ...] | None:
        """Close the open run of touching pairs and fold the pending position correction of the bodies that
        touched in the last substep into their positions, so that nothing but positions and velocities carries
        over to the next step (with zero velocity, Chipmunk's position update moves a body by exactly its
        pending correction). Returns the layout of the last substep's pairs (None when nothing touched)."""
        if not touched:
            return None
        runs.append((touched, run_imp, run_flts))
        conf = self._pairs.get(touched)
        if conf is None:
            conf = self._pair_layout(touched)
        fold = conf[1]
        if len(fold) == 1:
            p = fold[0]
            v = lib.cpBodyGetVelocity(p)
            w = lib.cpBodyGetAngularVelocity(p)
            lib.cpBodySetVelocity(p, _ZERO)
            lib.cpBodySetAngularVelocity(p, 0.0)
            lib.cpBodyUpdatePosition(p, h)
            lib.cpBodySetVelocity(p, v)
            lib.cpBodySetAngularVelocity(p, w)
        elif fold:  # batched: save all velocities, zero them, update the folded bodies, put them back
            sp = self._sp
            va = self._vel_arr
            va.num = 0
            lib.cpSpaceEachBody(sp, _GET, self._vel_get)
            za = self._zero_arr
            za.num = 0
            lib.cpSpaceEachBody(sp, _SET, self._vel_zero)
            for p in fold:
                lib.cpBodyUpdatePosition(p, h)
            va.num = 0
            lib.cpSpaceEachBody(sp, _SET, self._vel_get)
        return conf

    def _contacts(self, runs: list[tuple[bytes, list[float], list[float]]], conf: tuple[Any, ...] | None,
                  vals0: Sequence[float]) -> list[Contact]:
        """The step's contacts, one per pair of bodies, sorted by body: impulses summed over the substeps, the
        normal of the pair's first run, the approach speed from the bodies at the start of the step."""
        if len(runs) == 1 and conf is not None:  # one run of touching pairs, up to the last substep
            run_imp, run_flts = runs[0][1], runs[0][2]
            contacts = []
            new = tuple.__new__
            for pos, more, flip, ja, jb, name_a, name_b in conf[0]:
                if more:
                    imp, nx, ny = _canonical_pair(pos, flip, more, ja < jb, run_imp, run_flts)
                else:
                    imp = run_imp[pos]
                    q = 4 * pos
                    nx = run_flts[q + 2]
                    ny = run_flts[q + 3]
                    if flip:
                        nx = -nx
                        ny = -ny
                # approach speed: relative velocity of the centres along the normal (a -> b), before the step
                ap = (vals0[ja] - vals0[jb]) * nx + (vals0[ja + 1] - vals0[jb + 1]) * ny
                contacts.append(new(Contact, (name_a, name_b, imp, ap if ap > 0.0 else 0.0)))
            return contacts
        if not runs:
            return []
        # several runs: per body pair, the normal of its first run, impulses added in arbiter order
        pairs = self._pairs
        acc: dict[tuple[int, int], list[Any]] = {}
        for ids, imps, flts in runs:
            lay = pairs.get(ids)
            if lay is None:
                lay = self._pair_layout(ids)
            for key, (pos, more, flip, ja, jb, name_a, name_b) in zip(lay[2], lay[0], strict=True):
                rec = acc.get(key)
                if rec is None:
                    if more:
                        imp, nx, ny = _canonical_pair(pos, flip, more, ja < jb, imps, flts)
                    else:
                        imp = imps[pos]
                        q = 4 * pos
                        nx = flts[q + 2]
                        ny = flts[q + 3]
                        if flip:
                            nx = -nx
                            ny = -ny
                    acc[key] = [imp, nx, ny, ja, jb, name_a, name_b]
                elif more:
                    rec[0] = _canonical_pair(pos, flip, more, ja < jb, imps, flts, rec[0])[0]
                else:
                    rec[0] += imps[pos]
        contacts = []
        new = tuple.__new__
        for _, (imp, nx, ny, ja, jb, name_a, name_b) in sorted(acc.items()):
            ap = (vals0[ja] - vals0[jb]) * nx + (vals0[ja + 1] - vals0[jb + 1]) * ny
            contacts.append(new(Contact, (name_a, name_b, imp, ap if ap > 0.0 else 0.0)))
        return contacts

    def _servo(self, vals: Sequence[float], horizon: float) -> None:
        """Robot firmware: per robot, force and torque that reach the desired velocity in ``horizon`` seconds,
        capped by the acceleration / deceleration limits. Writes into the force buffer. The one servo of the
        step (once per step, or at every substep with ``servo_every_substep``)."""
        forces = self._forces
        per = self._servo_cache.get(horizon)
        if per is None:
            per = self._servo_consts(horizon)
        cos, sin, sqrt = math.cos, math.sin, math.sqrt
        j = 9
        i3 = 3
        for cmd, (amax_h, dmax_h, q, alim, inertia, damped, mld, iad) in zip(self._cmds, per, strict=True):
            rf, tx, ty, cw = cmd[0], cmd[1], cmd[2], cmd[3]
            vx = vals[j]
            vy = vals[j + 1]
            w = vals[j + 2]
            if rf and (tx or ty):
                ang = vals[j - 3]
                ca = cos(ang)
                sa = sin(ang)
                tx, ty = ca * tx - sa * ty, sa * tx + ca * ty
            dvx = tx - vx
            dvy = ty - vy
            if dvx or dvy:
                lim = dmax_h if dvx * vx + dvy * vy < _BRAKING else amax_h
                dv2 = dvx * dvx + dvy * dvy
                if dv2 > lim * lim:
                    s = lim / sqrt(dv2)
                    dvx *= s
                    dvy *= s
                fx = q * dvx
                fy = q * dvy
            else:
                fx = fy = 0.0
            dw = cw - w
            if dw:
                if dw > alim:
                    dw = alim
                elif dw < -alim:
                    dw = -alim
                tq = inertia * dw / horizon
            else:
                tq = 0.0
            if damped:
                fx -= mld * vx
                fy -= mld * vy
                tq -= iad * w
            forces[i3] = fx
            forces[i3 + 1] = fy
            forces[i3 + 2] = tq
            j += 6
            i3 += 3

    def _servo_consts(self, horizon: float) -> tuple[tuple[float, ...], ...]:
        """Per robot, the servo's numbers for a horizon (the same products and quotients ``_servo`` would
        form: acceleration and deceleration caps ``* horizon``, ``mass / horizon``, ...), kept for reuse."""
        per = tuple((c.amax * horizon, c.dmax * horizon, c.mass / horizon, c.alpha * horizon, c.inertia, c.damped,
                     c.mass * c.ldamp, c.inertia * c.adamp) for c in self._consts)
        if len(self._servo_cache) >= 16:  # a step's horizon is dt / substeps: a handful of values
            self._servo_cache.clear()
        self._servo_cache[horizon] = per
        return per

    def _pair_layout(self, ids: bytes) -> tuple[Any, ...]:
        """For the touching pairs of a substep (arbiters' body ids, as bytes): the contact list's layout when
        one run of substeps touched them (per body pair, sorted by body: the arbiter of its first normal, the
        others whose impulses add to it, whether that normal points from the second body to the first, the
        bodies' velocity offsets in the read buffer and names), the dynamic bodies whose position correction
        is folded (in order of first touch), and the body pairs (by body index) of the rows; kept for reuse."""
        ints = memoryview(ids).cast("P").tolist()
        id_index = self._index_of_body_id
        groups: dict[tuple[int, int], list[Any]] = {}
        fold = []
        done = set()
        for pos, (ida, idb) in enumerate(zip(ints[0::2], ints[1::2], strict=True)):
            key = (ida, idb) if ida < idb else (idb, ida)
            g = groups.get(key)
            if g is None:
                groups[key] = [pos, [], ida > idb]
            else:
                g[1].append((pos, ida > idb))
            for bid in (ida, idb):
                i = id_index[bid]
                if i <= self._n and i not in done:
                    done.add(i)
                    fold.append(self._dyn_body_ptrs[i])
        rows = []
        for (ida, idb), (pos, more, flip) in groups.items():
            ia, ib = id_index[ida], id_index[idb]
            lo, hi = (ia, ib) if ia < ib else (ib, ia)
            rows.append(((lo, hi), (pos, tuple(more), flip, 6 * ia + 3, 6 * ib + 3, self._names[lo], self._names[hi])))
        rows.sort()
        conf = (tuple(r for _, r in rows), fold, tuple(k for k, _ in rows))
        if len(self._pairs) >= 4096:
            self._pairs.clear()
        self._pairs[ids] = conf
        return conf

    def _step_consts(self, horizon: float) -> tuple[tuple[Any, ...], ...]:
        """Per robot, the command limits of a step (speed, turn rate and its negative, kick and chip speed, kick
        gain) and the servo's numbers for ``horizon`` (:meth:`_servo_consts`, the turn's acceleration cap followed
        by its negative), as one tuple, kept for reuse."""
        per = tuple((c.vmax, c.vmax2, c.wmax, -c.wmax, c.max_kick, c.max_chip, c.kick_gain, *sv[:4], -sv[3], *sv[4:])
                    for c, sv in zip(self._consts, self._servo_consts(horizon), strict=True))
        if len(self._step_cache) >= 16:
            self._step_cache.clear()
        self._step_cache[horizon] = per
        return per

    def _fly(self, h: float) -> None:
        bs = self.ball_spec
        g = bs.gravity
        z = self._ball_z + self._ball_vz * h - 0.5 * g * h * h
        vz = self._ball_vz - g * h
        if z <= 0.0 and vz < 0.0:
            vz = -vz * bs.bounce_restitution
            z = 0.0
            if vz < bs.min_bounce_speed:
                self._land()
                return
        self._ball_z = z
        self._ball_vz = vz

    def _land(self) -> None:
        self._ball_z = 0.0
        self._ball_vz = 0.0
        self._airborne = False
        self._ball_shape.filter = self._ground_filter
        v = self._ball_body.velocity
        self._slide_ref = math.hypot(v.x, v.y)

    # ------------------------------------------------------------------------------------------------------
    # snapshots
    def snapshot(self) -> Snapshot:
        """Save the whole mutable state (bodies, ball flight and rolling phase, dribbler/kicker, time) as one
        immutable ``bytes``: the bodies' floats as Chipmunk holds them, then the time, the ball's flight and
        rolling phase, the kickers' recharge times, the flight flag and the dribblers' holds."""
        if self._state_cache is None:  # else the read buffer holds the bodies as they are (state() read them)
            self._get_num[0] = 0
            _each_body(self._sp, _GET, self._get_data)
        return _join((self._get_bytes, self._extras.pack(
            self._t, self._ball_z, self._ball_vz, self._slide_ref, *self._cooldown, self._airborne, *self._held)))

    def restore(self, snap: Snapshot) -> None:
        """Return exactly to a saved state of this world (or of a world built with the same arguments)."""
        if type(snap) is not bytes or len(snap) != self._snap_bytes:
            raise ValueError("snapshot of a different world (other bodies): restore it into a world built alike")
        nb = self._nstate_bytes
        ffi.memmove(self._set_ptr, snap, nb)
        self._set_num[0] = 0
        _each_body(self._sp, _SET, self._set_data)
        x = self._extras.unpack_from(snap, nb)
        n = self._n
        self._t, self._ball_z, self._ball_vz, self._slide_ref = x[0], x[1], x[2], x[3]
        airborne = x[4 + n]
        if airborne != self._airborne:
            self._ball_shape.filter = self._air_filter if airborne else self._ground_filter
        self._airborne = airborne
        self._cooldown[:] = x[4: 4 + n]
        self._held[:] = x[5 + n:]
        self._state_cache = None

    def state_of(self, snap: Snapshot) -> WorldState:
        """The state a snapshot holds (what :meth:`state` gives after ``restore(snap)``), without touching the
        world."""
        if type(snap) is not bytes or len(snap) != self._snap_bytes:
            raise ValueError("snapshot of a different world (other bodies)")
        nb = self._nstate_bytes
        vals = self._floats.unpack_from(snap, 0)
        x = self._extras.unpack_from(snap, nb)
        return self._make_state(vals, x[0], x[1], x[4 + self._n])

    def holds(self, ws: WorldState) -> bool:
        """Whether the world is still in the state ``ws`` was read from (no step, restore or teleport since)."""
        return self._state_cache is ws

    # ------------------------------------------------------------------------------------------------------
    # observation
    def _has_ball(self, k: int, vals: list[float]) -> bool:
        if self._airborne and self._ball_z > self.ball_spec.radius:
            return False
        c = self._consts[k]
        j = 6 + 6 * k
        ang, px, py = vals[j], vals[j + 1], vals[j + 2]
        dx, dy = vals[1] - px, vals[2] - py
        if dx * dx + dy * dy >= c.reach2:
            return False
        ca, sa = math.cos(ang), math.sin(ang)
        lx = ca * dx + sa * dy
        ly = -sa * dx + ca * dy
        return c.box_x0 <= lx <= c.box_x1 and -c.box_y <= ly <= c.box_y

    def has_ball(self, rid: RobotId) -> bool:
        """Break-beam possession: the ball's centre is in the small box in front of the robot's flat face."""
        return self._has_ball(self._index[rid], self._read())

    def holds_ball(self, rid: RobotId) -> bool:
        """Whether the robot's dribbler currently holds the ball (it is on and has captured it)."""
        return self._held[self._index[rid]]

    def kicker_ready(self, rid: RobotId) -> bool:
        return self._cooldown[self._index[rid]] <= 0.0

    def state(self) -> WorldState:
        """The current state (angles wrapped to [-pi, pi], ``has_ball`` from the break-beam box).

        The value is cached until the world changes: treat it as read-only.
        """
        cached = self._state_cache
        if cached is not None:
            return cached
        vals = self._state_vals = self._read()
        st = self._state_cache = self._make_state(vals, self._t, self._ball_z, self._airborne)
        return st

    def _make_state(self, vals: Sequence[float], t: float, z: float, airborne: bool) -> WorldState:
        bx, by = vals[1], vals[2]
        new = tuple.__new__
        ball = new(BallState, (bx, by, vals[3], vals[4], z))
        if airborne and z > self._ball_radius:  # above the robots: no robot has it (NaN bounds compare false)
            xlo = xhi = ylo = yhi = math.nan
        else:  # a box around the ball holding every robot whose break-beam test could pass (a margin past reach)
            r = self._reach_box
            xlo, xhi, ylo, yhi = bx - r, bx + r, by - r, by + r
        robots = {}
        cos, sin, pi = math.cos, math.sin, math.pi
        npi = -pi
        consts = self._consts_of
        for rid, a, x, y, vx, vy, w in zip(self._ids, vals[6::6], vals[7::6], vals[8::6], vals[9::6], vals[10::6],
                                           vals[11::6], strict=False):  # statics last
            has = False
            if xlo < x < xhi and ylo < y < yhi:
                c = consts[rid]
                dx = bx - x
                dy = by - y
                if dx * dx + dy * dy < c.reach2:
                    ca, sa = cos(a), sin(a)
                    lx = ca * dx + sa * dy
                    ly = ca * dy - sa * dx
                    has = c.box_x0 <= lx <= c.box_x1 and -c.box_y <= ly <= c.box_y
            if not npi <= a <= pi:
                a = _wrap_angle(a)
            robots[rid] = new(RobotState, (x, y, a, vx, vy, w, has))
        return world_state(t, ball, MappingProxyType(robots), self.game)

    def robot_state(self, rid: RobotId) -> RobotState:
        k = self._index[rid]
        vals = self._read()
        j = 6 + 6 * k
        return RobotState(vals[j + 1], vals[j + 2], _wrap_angle(vals[j]),
                          vals[j + 3], vals[j + 4], vals[j + 5], self._has_ball(k, vals))

    def ball_state(self) -> BallState:
        vals = self._read()
        return BallState(vals[1], vals[2], vals[3], vals[4], self._ball_z)

    # ------------------------------------------------------------------------------------------------------
    # setting state (teleports: scenes, tests, resynchronising with vision)
    def set_robot(self, rid: RobotId, init: RobotInit) -> None:
        """Teleport a robot to a pose, optionally with velocities; clears its dribbler hold."""
        k = self._index.get(rid)
        if k is None:
            raise KeyError(f"no robot {rid} in this world")
        vals: tuple[float, ...]
        if isinstance(init, RobotState):
            vals = (init.x, init.y, init.theta, init.vx, init.vy, init.w)
        else:
            vals = tuple(float(v) for v in init) + (0.0,) * (6 - len(init))
            if len(init) not in (3, 6):
                raise ValueError(f"robot {rid}: give (x, y, theta) or (x, y, theta, vx, vy, w), got {init!r}")
        if not all(math.isfinite(v) for v in vals):
            raise ValueError(f"robot {rid}: non-finite state {vals!r}")
        b = self._robot_bodies[k]
        b.angle = vals[2]
        b.position = (vals[0], vals[1])
        b.velocity = (vals[3], vals[4])
        b.angular_velocity = vals[5]
        self._held[k] = False
        self._cooldown[k] = 0.0
        self._state_cache = None

    def set_ball(self, ball: BallState | tuple[float, ...], vz: float = 0.0) -> None:
        """Teleport the ball (``z`` > 0 or ``vz`` > 0 puts it in flight); it starts a fresh sliding phase."""
        if isinstance(ball, BallState):
            x, y, vx, vy, z = ball.x, ball.y, ball.vx, ball.vy, ball.z
        else:
            if len(ball) not in (2, 4, 5):
                raise ValueError(f"ball: give (x, y), (x, y, vx, vy) or (x, y, vx, vy, z), got {ball!r}")
            x, y, vx, vy, z = (tuple(float(v) for v in ball) + (0.0, 0.0, 0.0))[:5]
        if not all(math.isfinite(v) for v in (x, y, vx, vy, z, vz)) or z < 0:
            raise ValueError(f"ball: non-finite or negative-height state {(x, y, vx, vy, z, vz)!r}")
        b = self._ball_body
        b.position = (x, y)
        b.velocity = (vx, vy)
        b.angular_velocity = 0.0
        self._ball_z = z
        self._ball_vz = vz
        airborne = z > 0.0 or vz > 0.0
        self._airborne = airborne
        self._ball_shape.filter = self._air_filter if airborne else self._ground_filter
        self._slide_ref = math.hypot(vx, vy)
        self._held[:] = [False] * self._n
        self._state_cache = None

    def set_state(self, state: WorldState) -> None:
        """Teleport every body named in ``state`` (robots not named keep their state) and set the time."""
        for rid, rs in state.robots.items():
            self.set_robot(rid, rs)
        self.set_ball(state.ball)
        self._t = state.t
        self.game = state.game
        self._state_cache = None

    def set_game(self, game: GameSituation) -> None:
        """The game situation the world's states carry from now on (a scene's scripted referee, the live
        referee's state for the planner's predictions); the physics does not look at it."""
        if game is not self.game:
            self.game = game
            self._state_cache = None

    def observe(self, state: WorldState) -> None:
        """:meth:`set_state`, keeping from the world's current state what an observation does not show: the
        dribbler holds of robots ``state`` still shows with the ball, the kickers' recharge times, the ball's
        sliding phase and, while it is still in the air, its vertical speed (a closed loop restarting its search
        from an observation near its prediction: a fresh hold or recharge there would be a different world)."""
        held, cooldown = list(self._held), list(self._cooldown)
        slide, vz, air = self._slide_ref, self._ball_vz, self._airborne
        self.set_state(state)
        for rid, rs in state.robots.items():
            k = self._index[rid]
            self._cooldown[k] = cooldown[k]
            self._held[k] = held[k] and rs.has_ball
        self._slide_ref = slide
        if air and self._airborne:
            self._ball_vz = vz

    @classmethod
    def from_state(cls, field: Field, state: WorldState, **kwargs: Any) -> SimWorld:
        """A world holding exactly the robots of ``state``, at its time."""
        return cls(field, dict(state.robots), state.ball, t=state.t, **kwargs)

    def body_names(self) -> list[str]:
        """Names used in :class:`Contact`: ``ball``, robots (``blue0``...), ``wall``, ``goal``."""
        return list(self._names)


class _RobotConsts:
    """Per-robot numbers the step loop needs, precomputed from the spec."""

    __slots__ = (
        "mass", "inertia", "amax", "dmax", "alpha", "vmax", "vmax2", "wmax", "ldamp", "adamp", "damped",
        "max_kick", "max_chip", "chip_cos", "chip_sin", "recharge", "box_x0", "box_x1", "box_y", "rel_x1",
        "rel_y", "reach", "reach2", "hold_x", "hold_kp", "hold_amax", "hold_amax2", "kick_gain",
    )

    def __init__(self, sp: RobotSpec, inertia: float, bs: BallSpec) -> None:
        self.mass = sp.mass
        self.inertia = inertia
        self.amax = sp.max_accel
        self.dmax = sp.max_decel
        self.alpha = sp.max_angular_accel
        self.vmax = sp.max_speed
        self.vmax2 = sp.max_speed**2
        self.wmax = sp.max_angular_speed
        self.ldamp = sp.linear_damping
        self.adamp = sp.angular_damping
        self.damped = bool(sp.linear_damping or sp.angular_damping)
        self.max_kick = sp.max_kick_speed
        self.max_chip = sp.max_chip_speed
        self.chip_cos = math.cos(sp.chip_angle)
        self.chip_sin = math.sin(sp.chip_angle)
        self.recharge = sp.kick_recharge_time
        touch = sp.center_to_dribbler + bs.radius
        # possession box (ball centre, robot frame): from the face to just beyond touching it
        self.box_x0 = sp.center_to_dribbler
        self.box_x1 = touch + sp.possession_depth
        self.box_y = sp.dribbler_width / 2
        self.rel_x1 = self.box_x1 + sp.dribbler_release_margin
        self.rel_y = self.box_y + sp.dribbler_release_margin
        reach = math.hypot(self.rel_x1, self.rel_y) + 1e-6
        self.reach = reach
        self.reach2 = reach * reach
        self.hold_x = touch - 0.0005 if sp.dribbler_hold_distance is None else sp.dribbler_hold_distance
        if not self.box_x0 < self.hold_x <= self.box_x1:
            raise ValueError(f"dribbler_hold_distance {self.hold_x} is outside the possession box "
                             f"({self.box_x0} to {self.box_x1:.4f} m from the centre): raise possession_depth")
        self.kick_gain = sp.kick_gain
        self.hold_kp = 1000.0
        self.hold_amax = sp.dribbler_max_accel
        self.hold_amax2 = sp.dribbler_max_accel**2


_CHIPMUNK_FUNCTIONS = (
    "cpSpaceStep", "cpSpaceEachBody", "cpSpaceEachCachedArbiter", "cpBodyGetVelocity", "cpBodySetVelocity",
    "cpBodyGetAngularVelocity", "cpBodySetAngularVelocity", "cpBodyUpdatePosition", "cpBodyGetAngle",
    "cpBodyGetPosition", "cpBodySetForce", "cpBodySetTorque", "cpSpaceRemoveShape",
    "cpSpaceAddShape", "cpSpaceSetShapeIDCounter", "cpShapeSetFilter", "pmFloatArrayNew", "pmFloatArrayFree",
    "pmIntArrayNew", "pmIntArrayFree", "pmSpaceBodyGetIteratorFuncBatched", "pmSpaceBodySetIteratorFuncBatched",
    "pmSpaceArbiterIteratorFuncBatched",
)
_BATCH_FLAGS = ("ANGLE", "POSITION", "VELOCITY", "ANGULAR_VELOCITY", "FORCE", "TORQUE", "BODY_A_ID", "BODY_B_ID",
                "TOTAL_IMPULSE", "NORMAL")


def _address(cdata: Any) -> int:
    return int(ffi.cast("uintptr_t", cdata))


def _chipmunk_addresses() -> dict[str, int]:
    """The addresses of the Chipmunk / pymunk functions the native world calls (pymunk's own cffi library)."""
    return {name: _address(ffi.addressof(lib, name)) for name in _CHIPMUNK_FUNCTIONS}


def _pick_core(core: str | None) -> str:
    """``python`` or ``native`` for a world: :func:`runtime.core.resolve`, and Python when the built extension
    predates the native world (``auto``) or an error saying to rebuild it (``native`` asked for)."""
    from ..core import CoreError, native_module, resolve

    kind = resolve(core)
    if kind == "native" and not hasattr(native_module(), "NativeWorld"):
        asked = core if core is not None else os.environ.get("TACTIC_CORE", "auto")
        if asked == "native":
            raise CoreError("the native core is out of date (no NativeWorld): rebuild it with `pip install -e .` "
                            "(or scripts/build-native in a work tree), or use --core python")
        kind = "python"
    return kind


# the Python core's internals: a subclass overriding one of them keeps the Python core (the native step would
# bypass it); one overriding only the public methods (DelayedWorld: step, snapshot...) runs on either core
_PYTHON_INTERNALS = frozenset({
    "_commands", "_substep_count", "_near_ball", "_substeps", "_ball_contact", "_ball_drag", "_fold_corrections",
    "_contacts", "_servo", "_servo_consts", "_step_consts", "_pair_layout", "_fly", "_land", "_canonical_reset",
    "_make_state", "_read", "_look"})
_native_classes: dict[type, type] = {}


def _core_class(cls: type, core: str | None) -> type:
    """The class a ``SimWorld`` (or subclass) constructor makes for ``core``: the class itself on the Python core,
    its native variant (the class with :class:`_NativeSimWorld` under it) on the native one."""
    native = issubclass(cls, _NativeSimWorld)
    if native:  # already a native variant: its Python class
        cls = cls.__mro__[1] if cls is not _NativeSimWorld else SimWorld
    if _pick_core(core) != "native":
        return cls
    if cls is SimWorld:
        return _NativeSimWorld
    made = _native_classes.get(cls)
    if made is None:
        own = {name for k in cls.__mro__[: cls.__mro__.index(SimWorld)] for name in vars(k)}
        if own & _PYTHON_INTERNALS:
            made = cls
        else:
            made = type(f"_Native{cls.__name__}", (cls, _NativeSimWorld),
                        {"core": "native", "__module__": cls.__module__})
        _native_classes[cls] = made
    return made


class _NativeSeq:
    """A list-like view of one of the native world's per-robot arrays (dribbler holds, kicker recharge times), so
    the Python methods that index or slice-assign them work unchanged on the native core."""

    __slots__ = ("_get", "_set", "_n")

    def __init__(self, get: Any, set_: Any, n: int) -> None:
        self._get, self._set, self._n = get, set_, n

    def __len__(self) -> int:
        return self._n

    def __iter__(self) -> Any:
        return map(self._get, range(self._n))

    def __getitem__(self, k: Any) -> Any:
        if isinstance(k, slice):
            return [self._get(i) for i in range(self._n)[k]]
        return self._get(range(self._n)[k])

    def __setitem__(self, k: Any, v: Any) -> None:
        if isinstance(k, slice):
            idx = range(self._n)[k]
            vals = list(v)
            if len(vals) != len(idx):
                raise ValueError(f"per-robot array of {self._n}: cannot assign {len(vals)} values to {len(idx)}")
            for i, x in zip(idx, vals, strict=True):
                self._set(i, x)
        else:
            self._set(range(self._n)[k], v)

    def __repr__(self) -> str:
        return repr(list(self))


class _NativeSimWorld(SimWorld):
    """:class:`SimWorld` on the native core: ``runtime._native.NativeWorld`` steps, snapshots, restores and reads
    the same pymunk space and owns the mutable state (time, ball flight and rolling phase, holds, recharge
    times); the Python methods around it (teleports, queries) reach that state through the properties below."""

    core = "native"
    _nw: Any

    def _attach_core(self) -> None:
        from ..core import native_module

        bs = self.ball_spec
        config = {
            "functions": _chipmunk_addresses(),
            "flags": {name: int(getattr(lib, name)) for name in _BATCH_FLAGS},
            "space": _address(self._sp),
            "bodies": [_address(p) for p in self._body_ptrs],
            "dyn_shapes": [_address(p) for p in self._dyn_shape_ptrs],
            "body_ids": [b.id for b in self._bodies],
            "id_base": self._id_base,
            "consts": [[float(getattr(c, k)) for k in _RobotConsts.__slots__] for c in self._consts],
            "ball": [bs.mass, bs.radius, bs.damping, bs.switch_ratio, bs.sliding_decel, bs.rolling_decel, bs.gravity,
                     bs.bounce_restitution, bs.min_bounce_speed, self._ball_m_inv],
            "net": self._net,
            "substeps": self.substeps,
            "max_ball_travel": self.max_ball_travel,
            "servo_every_substep": self.servo_every_substep,
            "reach_box": self._reach_box,
            "ground_filter": tuple(self._ground_filter),
            "air_filter": tuple(self._air_filter),
            "teams": [(0 if rid.team == "blue" else 1, rid.id) for rid in self._ids],
            "ids": list(self._ids),
            "names": list(self._names),
            "types": (RobotState, BallState, Contact),
            "keep": (self._space, self._bodies, self._dyn_shapes, self._static_shapes),
        }
        nw = self._nw = native_module().NativeWorld(config)  # type: ignore[union-attr]
        self._ws: WorldState | None = None
        self._held_view = _NativeSeq(nw.get_held, nw.set_held, self._n)
        self._cooldown_view = _NativeSeq(nw.get_cooldown, nw.set_cooldown, self._n)
        self._forces_view = _NativeSeq(nw.get_force, nw.set_force, 3 * len(self._bodies))

    # the mutable state, held natively
    @property  # type: ignore[override]
    def _t(self) -> float:
        return self._nw.t  # type: ignore[no-any-return]

    @_t.setter
    def _t(self, v: float) -> None:
        self._nw.t = v

    @property  # type: ignore[override]
    def _ball_z(self) -> float:
        return self._nw.ball_z  # type: ignore[no-any-return]

    @_ball_z.setter
    def _ball_z(self, v: float) -> None:
        self._nw.ball_z = v

    @property  # type: ignore[override]
    def _ball_vz(self) -> float:
        return self._nw.ball_vz  # type: ignore[no-any-return]

    @_ball_vz.setter
    def _ball_vz(self, v: float) -> None:
        self._nw.ball_vz = v

    @property  # type: ignore[override]
    def _airborne(self) -> bool:
        return self._nw.airborne  # type: ignore[no-any-return]

    @_airborne.setter
    def _airborne(self, v: bool) -> None:
        self._nw.airborne = v

    @property  # type: ignore[override]
    def _slide_ref(self) -> float:
        return self._nw.slide_ref  # type: ignore[no-any-return]

    @_slide_ref.setter
    def _slide_ref(self, v: float) -> None:
        self._nw.slide_ref = v

    @property  # type: ignore[override]
    def _held(self) -> Any:
        return self._held_view

    @_held.setter
    def _held(self, v: Any) -> None:
        self._held_view[:] = v

    @property  # type: ignore[override]
    def _cooldown(self) -> Any:
        return self._cooldown_view

    @_cooldown.setter
    def _cooldown(self, v: Any) -> None:
        self._cooldown_view[:] = v

    @property
    def _forces(self) -> Any:
        """The native force buffer (fx, fy, torque per body): what ``bare_step`` applies (benchmarks set it)."""
        return self._forces_view

    @_forces.setter
    def _forces(self, v: Any) -> None:
        pass  # the Python core's buffer, assigned while building: the native core keeps its own

    @property  # type: ignore[override]
    def _state_cache(self) -> WorldState | None:
        return self._ws

    @_state_cache.setter
    def _state_cache(self, v: WorldState | None) -> None:
        self._ws = v
        if v is None:  # a teleport (set_robot, set_ball...): the native read buffer is stale
            self._nw.invalidate()

    # the hot path, natively
    def _read(self) -> list[float]:
        return self._nw.read()  # type: ignore[no-any-return]

    def _look(self) -> Sequence[float]:
        return self._nw.read()  # type: ignore[no-any-return]

    def bare_step(self, dt: float) -> None:
        self._nw.bare_step(dt)
        self._ws = None

    def step(
        self, actions: Mapping[RobotId, RobotAction] | Sequence[RobotAction | None], dt: float
    ) -> list[Contact]:
        if not (dt > 0 and math.isfinite(dt)):
            raise ValueError(f"dt must be a positive finite number of seconds, got {dt!r}")
        if type(actions) is not dict and type(actions) is not list and isinstance(actions, Mapping):
            actions = [actions.get(rid) for rid in self._ids]
        self._ws = None
        contacts: list[Contact] = self._nw.step(actions, dt)
        self._last_contacts = contacts
        return contacts

    def snapshot(self) -> Snapshot:
        return self._nw.snapshot()

    def restore(self, snap: Snapshot) -> None:
        self._nw.restore(snap)
        self._ws = None

    def state(self) -> WorldState:
        ws = self._ws
        if ws is not None:
            return ws
        ball, robots = self._nw.state_parts()
        ws = self._ws = world_state(self._nw.t, ball, MappingProxyType(robots), self.game)
        return ws

    def holds(self, ws: WorldState) -> bool:
        return self._ws is ws
