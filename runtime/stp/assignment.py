"""Role assignment: which robot takes which role of a play, in polynomial time.

The cost of giving role i to robot j is the distance from the robot to the role's anchor (``cost[i][j]``). The
assignment is the one of least total cost (rounded to 1e-9 m, so that sums which differ only by rounding count
as equal); among those, the earlier roles get the nearer robots: the tuple of the roles' distances, in role order,
is the least, and on a tie of that too the robots come in the order given. That is what trying every permutation
gave (39.9 million for 11 robots); here the Hungarian method (scipy's ``linear_sum_assignment``, O(n^3)) finds the
least total, roles with the same anchor share out their robots nearest first, and only where another robot could
give an earlier role a smaller distance at the same total is a smaller problem solved again to tell
(``benchmarks/assignment_bench.py``: 11 robots to 11 roles in a fraction of a millisecond).

Hysteresis (``keep``): when the assignment is rerun (a robot left or came back), a role's previous robot is
charged ``stickiness`` metres less, so that roles do not change hands for a small gain.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from tactic_dsl import model as m
from tactic_dsl.registry import Registry

from ..game.state import KEEPER_ROLES
from ..world.types import RobotId, WorldState
from .closures import EvaluationError

_ROUND = 9  # decimals of the total that count (as the permutation search rounded)

_LSA: list[Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]] = []


def linear_sum_assignment(cost: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """scipy's ``linear_sum_assignment`` (the Hungarian method in C). ``import scipy.optimize`` takes ~0.6 s
    (linalg, the array API layer), more than a whole `tactic sim` of a small scene: its compiled module alone
    (``scipy/optimize/_lsap``, ~1 ms) is loaded from scipy's folder when the package is not imported yet;
    ``scipy.optimize`` itself when that cannot be done."""
    if not _LSA:
        _LSA.append(_load_lsa())
    return _LSA[0](cost)


def _load_lsa() -> Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]:
    import sys

    if "scipy.optimize" not in sys.modules:
        try:
            import importlib.machinery
            import importlib.util
            import os

            spec = importlib.util.find_spec("scipy")
            folder = os.path.join(os.path.dirname(spec.origin or ""), "optimize") if spec else ""
            name = "scipy.optimize._lsap"
            found = sys.modules.get(name)
            if found is None:
                files = [f for f in os.listdir(folder) if f.startswith("_lsap.")
                         and f.endswith(tuple(importlib.machinery.EXTENSION_SUFFIXES))]
                loader = importlib.machinery.ExtensionFileLoader(name, os.path.join(folder, files[0]))
                lspec = importlib.util.spec_from_file_location(name, loader.path, loader=loader)
                assert lspec is not None
                found = importlib.util.module_from_spec(lspec)
                loader.exec_module(found)
                sys.modules[name] = found
            lsa = found.linear_sum_assignment
            if callable(lsa):
                return lsa  # type: ignore[no-any-return]
        except (ImportError, OSError, IndexError, AttributeError, AssertionError):
            pass
    from scipy.optimize import linear_sum_assignment as lsa_package

    return lsa_package  # type: ignore[no-any-return]


def assign(cost: np.ndarray | Sequence[Sequence[float]], keep: dict[int, int] | None = None,
           stickiness: float = 0.0) -> list[int]:
    """For each role (row of ``cost``) the index of its robot (column): the least total cost, ties as described
    in the module's docstring. Needs at least as many robots as roles. ``keep``: role -> its previous robot,
    charged ``stickiness`` less (hysteresis when the assignment is rerun)."""
    c = np.array(cost, dtype=float)
    if c.ndim != 2:
        c = c.reshape(0, 0) if c.size == 0 else c.reshape(1, -1)
    n_roles, n_robots = c.shape
    if n_roles == 0:
        return []
    if n_robots < n_roles:
        raise ValueError(f"{n_roles} roles but only {n_robots} robots")
    if keep and stickiness > 0:
        c = c.copy()
        for role, robot in keep.items():
            if 0 <= role < n_roles and 0 <= robot < n_robots:
                c[role, robot] -= stickiness
    rows, cols = linear_sum_assignment(c)
    robot_of = [0] * n_roles
    for r, col in zip(rows.tolist(), cols.tolist(), strict=True):
        robot_of[r] = col
    _share_groups(c, robot_of)
    return _refine(c, robot_of)


def _share_groups(c: np.ndarray, robot_of: list[int]) -> None:
    """Roles with the same costs (the same anchor) share their robots nearest first, in role order (any order
    of them has the same total: the earlier role gets the nearer robot, on equal distance the earlier robot)."""
    groups: dict[bytes, list[int]] = {}
    for i in range(c.shape[0]):
        groups.setdefault(c[i].tobytes(), []).append(i)
    for roles in groups.values():
        if len(roles) > 1:
            row = c[roles[0]]
            robots = sorted((robot_of[i] for i in roles), key=lambda j: (float(row[j]), j))
            for i, j in zip(roles, robots, strict=True):
                robot_of[i] = j


def _refine(c: np.ndarray, robot_of: list[int]) -> list[int]:
    """The least tuple of distances (in role order) among the assignments of the least total, and of those the
    first in robot order: role by role, the smallest distance that still allows the least total with the roles
    before it fixed (a smaller problem solved again to tell), branching only where robots are exactly as far.
    Scalars are read from a list copy of ``c`` (the same floats; a numpy element read costs ten times more)."""
    n_roles, n_robots = c.shape
    cl: list[list[float]] = c.tolist()
    best = round(sum(cl[i][robot_of[i]] for i in range(n_roles)), _ROUND)

    def complete(prefix: list[int]) -> list[int] | None:
        """``prefix`` completed by the least-cost assignment of the remaining roles, if that keeps the least
        total (rounded), else None."""
        i = len(prefix)
        if i == n_roles:
            full = prefix
        else:
            taken = set(prefix)
            cols = [k for k in range(n_robots) if k not in taken]
            r, cc = linear_sum_assignment(c[i:][:, cols])
            rest = [0] * (n_roles - i)
            for a, b in zip(r.tolist(), cc.tolist(), strict=True):
                rest[a] = cols[b]
            full = prefix + rest
        total = round(sum(cl[k][full[k]] for k in range(n_roles)), _ROUND)
        return full if total <= best else None

    def key(a: list[int]) -> tuple[tuple[float, ...], tuple[int, ...]]:
        return tuple(cl[k][a[k]] for k in range(n_roles)), tuple(a)

    def search(i: int, current: list[int]) -> list[int]:
        if i == n_roles:
            return current
        prefix = current[:i]
        mine = current[i]
        row = cl[i]
        d_mine = row[mine]
        taken = set(prefix)
        free = [j for j in range(n_robots) if j not in taken]
        cands = sorted((j for j in free if row[j] <= d_mine), key=lambda j: (row[j], j))
        fixed = sum(cl[k][prefix[k]] for k in range(i))
        floor = 0.0
        if i + 1 < n_roles and len(cands) > 1:  # each later role's cheapest free robot: a lower bound of the rest
            floor = sum(min(cl[k][j] for j in free) for k in range(i + 1, n_roles))
        found: list[list[int]] = []
        dstar: float | None = None
        for j in cands:
            d = row[j]
            if dstar is not None and d > dstar:
                break
            if j == mine:
                full: list[int] | None = current
            elif fixed + d + floor > best + 1e-7:
                continue  # clearly more than the least total, whatever the later roles get
            else:
                full = complete(prefix + [j])
            if full is not None:
                dstar = d
                found.append(full)
        if len(found) == 1:
            return search(i + 1, found[0])
        return min((search(i + 1, f) for f in found), key=key)

    return search(0, list(robot_of))


def brute_force(cost: np.ndarray | Sequence[Sequence[float]]) -> list[int]:
    """The permutation search the assignment replaced (for tests): the least (rounded total, distances), the
    first in ``itertools.permutations`` order on a tie."""
    import itertools

    c = np.array(cost, dtype=float)
    n_roles, n_robots = c.shape
    best: tuple[tuple[float, tuple[float, ...]], tuple[int, ...]] | None = None
    for perm in itertools.permutations(range(n_robots), n_roles):
        dists = tuple(float(c[i, j]) for i, j in enumerate(perm))
        key = (round(sum(dists), _ROUND), dists)
        if best is None or key < best[0]:
            best = (key, perm)
    return list(best[1]) if best is not None else []


# ---- a play's roles on robots ----------------------------------------------------------------


def role_anchor(role: m.Role, play_params: dict[str, Any], world: WorldState, registry: Registry
                ) -> tuple[float, float]:
    """Where a role's robot should come from: the first constant point among the role's arguments (a
    receiver's spot), else the ball."""
    fixed = constant_anchor(role, play_params, registry)
    return fixed if fixed is not None else (world.ball.x, world.ball.y)


def constant_anchor(role: m.Role, play_params: dict[str, Any], registry: Registry) -> tuple[float, float] | None:
    """The first constant point among the role's arguments, or None (its anchor is then the ball): the same for
    every frame, so a playbook works it out once per play."""
    from .closures import bind, is_constant

    for expr in role.args.values():
        if resolve_roles(expr, {}) is not expr:  # names another role's robot: not a place of its own
            continue
        if is_constant(expr, play_params, registry):
            v = bind(expr, play_params, registry)(None)  # type: ignore[arg-type]
            if type(v) is tuple:
                return v  # type: ignore[no-any-return]
    return None


def choose_roles(play: m.Play, params: dict[str, Any], robots: list[RobotId], world: WorldState,
                 registry: Registry, *, keep: dict[str, RobotId] | None = None, stickiness: float = 0.0,
                 partial: bool = False, anchors: dict[str, tuple[float, float] | None] | None = None
                 ) -> dict[str, RobotId]:
    """Role name -> robot: pinned roles by shirt number first; the other roles by cost (``assign``: the least
    total distance from the robots to their roles' anchors, a role's first constant point argument, else the
    ball; on a tie the earlier roles get the nearer robots). ``keep``: the previous robots of the roles (charged
    ``stickiness`` metres less). ``partial``: with fewer robots than roles, the later roles stay empty (a
    playbook's play after a robot left) instead of an error; a pinned role whose robot is missing stays empty
    too. A role named `goalkeeper` or `keeper` goes to the referee's goalkeeper (``world.game.our_goalkeeper``)
    when it names one, whatever robot the role is pinned on. ``anchors``: each role's ``constant_anchor`` worked
    out before (None: the ball)."""
    free = sorted(r for r in robots if r in world.robots)
    chosen: dict[str, RobotId] = {}
    keeper = world.game.our_goalkeeper  # the referee's (or --goalkeeper): its robot takes the keeper role
    if keeper is not None and all(r.id != keeper for r in free):
        keeper = None  # not on the field: the play's own pins
    keeper_role = next((r.name for r in play.roles if r.name in KEEPER_ROLES), None) if keeper is not None else None
    pins = {r.name: (keeper if r.name == keeper_role else r.robot) for r in play.roles}
    for role in sorted(play.roles, key=lambda r: r.name != keeper_role):  # the keeper's first
        pin = pins[role.name]
        if pin is not None:
            rid = next((r for r in free if r.id == pin), None)
            if rid is None:
                if partial:
                    continue
                raise EvaluationError(f"play `{play.name}`: role `{role.name}` needs robot {pin}, which is "
                                      "not on the field")
            chosen[role.name] = rid
            free.remove(rid)
    open_roles = [r for r in play.roles if pins[r.name] is None]
    if len(open_roles) > len(free):
        if not partial:
            raise EvaluationError(f"play `{play.name}`: no robot left for role `{open_roles[len(free)].name}`")
        open_roles = open_roles[:len(free)]
    if open_roles:
        ball = (world.ball.x, world.ball.y)
        points = [role_anchor(r, params, world, registry) if anchors is None or r.name not in anchors
                  else (anchors[r.name] or ball) for r in open_roles]
        cost = [[math.hypot(world.robots[rid].x - ax, world.robots[rid].y - ay) for rid in free]
                for (ax, ay) in points]
        previous = None
        if keep:
            index = {rid: k for k, rid in enumerate(free)}
            previous = {i: index[keep[r.name]] for i, r in enumerate(open_roles)
                        if r.name in keep and keep[r.name] in index}
        for role, k in zip(open_roles, assign(cost, previous, stickiness), strict=True):
            chosen[role.name] = free[k]
    return chosen


def resolve_roles(e: m.Expr, chosen: dict[str, RobotId]) -> m.Expr:
    """``e`` with every `role(NAME)` replaced by `robot(N)`, N the shirt number of the robot role NAME got.
    ``e`` itself when it names no role (so ``resolve_roles(e, {}) is not e`` tells that it names one)."""
    if isinstance(e, m.RoleRef):
        if e.name not in chosen:
            return m.RoleRef(name=e.name)  # a new object: tells the caller a role is named
        return m.Call(func="robot", args={"id": m.Num(value=float(chosen[e.name].id))})
    if isinstance(e, m.PointExpr):
        x, y = resolve_roles(e.x, chosen), resolve_roles(e.y, chosen)
        return e if x is e.x and y is e.y else m.PointExpr(x=x, y=y)
    if isinstance(e, m.Call):
        if not e.args:
            return e
        args = {k: resolve_roles(v, chosen) for k, v in e.args.items()}
        return e if all(args[k] is v for k, v in e.args.items()) else m.Call(func=e.func, args=args)
    if isinstance(e, m.Unary):
        operand = resolve_roles(e.operand, chosen)
        return e if operand is e.operand else m.Unary(op=e.op, operand=operand)
    if isinstance(e, m.Binary | m.Compare):
        left, right = resolve_roles(e.left, chosen), resolve_roles(e.right, chosen)
        if left is e.left and right is e.right:
            return e
        return type(e)(op=e.op, left=left, right=right)  # type: ignore[arg-type]
    if isinstance(e, m.Logic):
        ops = [resolve_roles(o, chosen) for o in e.operands]
        return e if all(a is b for a, b in zip(ops, e.operands, strict=True)) else m.Logic(op=e.op, operands=ops)
    return e
