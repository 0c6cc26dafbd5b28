"""`scene NAME { ... }`: placements, the ball, the play or tactics run, goal and expectations, robots named."""

from __future__ import annotations

import math
from pathlib import Path

from .. import model as m
from .. import syntax as ast
from ..diagnostics import Diagnostics, Span, did_you_mean
from ..exprs import Scope, check_expr, expect_type, fold
from ..registry import Registry
from ..types import BOOL, POINT, TYPE_NAMES
from .common import ANGLE, DURATION, LENGTH, SPEED, ast_children, check_tactic_args, constant, source_text
from .spec import Geometry, check_spec_fields, check_spec_file
from .use import Symbols, library_key, lookup, report_unknown


def check_scene(file: str, source: str, s: ast.SceneDecl, sym: Symbols, registry: Registry,
                diags: Diagnostics, root: Path | None = None, geometry: Geometry | None = None) -> m.Scene | None:
    n = len(diags.errors)
    for kind, span in s.repeated:
        diags.error("E040", f"`{kind}` is given twice in scene `{s.name}`", span, "keep one")
    fields: dict[str, object] = {"name": s.name, "file": file, "line": s.span.line if s.span else 0}
    if s.division is not None:
        div, dspan = s.division
        if div not in ("A", "B"):
            diags.error("E041", f"unknown division `{div}`", dspan, "write `division A` or `division B`")
        else:
            fields["division"] = div
    if s.ball is not None:
        pos, vel, _ = s.ball
        p = constant(pos, POINT, "the ball's position", registry, diags)
        if p is not None:
            fields["ball"] = p
        if vel is not None:
            v = _velocity_pair(vel, registry, diags)
            if v is not None:
                fields["ball_velocity"] = v
    placements = []
    spans: dict[tuple[bool, int], Span] = {}
    seen: set[tuple[bool, int]] = set()
    for r in s.robots:
        key = (r.opponent, r.id)
        if key in seen:
            diags.error("E040", f"{'opponent' if r.opponent else 'robot'} {r.id} is placed twice", r.span,
                        "keep one placement; give the other robot another number")
            continue
        seen.add(key)
        pl = _placement(file, r, sym, registry, diags)
        if pl is not None:
            placements.append(pl)
            spans[(pl.opponent, pl.id)] = r.position.span
    fields["robots"] = placements
    if s.play is not None:
        ourrobots = [r for r in s.robots if not r.opponent]
        if any(r.behaviour is not None for r in ourrobots):
            diags.error("E045", "a scene either runs a play or gives our robots tactics, not both",
                        s.play.span)
        play = lookup(sym.plays, s.play.tactic, file, sym)  # type: ignore[arg-type]
        if play is None:
            report_unknown("play", sym.plays, s.play.tactic, s.play.tactic_span, file, sym, diags,  # type: ignore[arg-type]
                           "declare it with `play NAME { ... }`")
        else:
            assert isinstance(play, ast.PlayDecl)
            ptypes = {p.name: TYPE_NAMES[p.type_name] for p in play.params if p.type_name in TYPE_NAMES}
            args: dict[str, m.Expr] = {}
            for a in s.play.args:
                if a.name not in ptypes:
                    diags.error("E012", f"play `{play.name}` has no parameter `{a.name}`", a.name_span,
                                did_you_mean(a.name, ptypes))
                    continue
                if a.sampled or not isinstance(a.value, ast.Expr):
                    diags.error("E015", "a play's arguments are values, not distributions", a.span)
                    continue
                t = check_expr(a.value, Scope(registry, where="in a scene"), diags)
                if t is not None and expect_type(ptypes[a.name], t[0], a.value.span, f"`{a.name}`", diags):
                    args[a.name] = t[1]
            fields["play"] = m.Runs(tactic=library_key(sym.plays, s.play.tactic, file, sym), args=args)  # type: ignore[arg-type]
            pins = [r.robot for r in play.roles if r.robot is not None]
            ours = {r.id for r in ourrobots}
            unplaced = [pin for pin in pins if pin not in ours]
            for pin in unplaced:
                diags.error("E046", f"play `{play.name}` puts a role on robot {pin}, which the scene "
                            "does not place", s.play.span, f"add `robot {pin} at (x, y)`")
            if len(play.roles) > len(ours) and not unplaced:
                diags.error("E046", f"play `{play.name}` has {len(play.roles)} roles but the scene places "
                            f"{len(ours)} of our robots", s.play.span)
    if s.playbook is not None:
        _scene_playbook(file, s, sym, fields, diags)
    if s.seed is not None:
        fields["seed"] = s.seed[0]
    if s.goalkeeper is not None:
        keeper, kspan = s.goalkeeper
        if keeper not in {r.id for r in s.robots if not r.opponent}:
            diags.error("E051", f"the goalkeeper is robot {keeper}, which the scene does not place", kspan,
                        f"add `robot {keeper} at (x, y)`, or name one of the scene's robots")
        else:
            fields["goalkeeper"] = keeper
    if s.duration is not None:
        d = constant(s.duration, DURATION, "the duration", registry, diags)
        if isinstance(d, float):
            if d <= 0:
                diags.error("E017", "the duration must be positive", s.duration.span)
            fields["duration"] = d
    cond_scope = Scope(registry, where="in a scene condition")
    if s.goal is not None:
        t = check_expr(s.goal, cond_scope, diags)
        if t is not None and expect_type(BOOL, t[0], s.goal.span, "the goal", diags):
            fields["goal"] = t[1]
            fields["goal_text"] = source_text(s.goal, source)
    fields["spec"] = check_spec_fields(s.spec, registry, diags)
    radii: tuple[float | None, float | None] = (None, None)
    if s.spec_file is not None:
        fields["spec_file"], radii = check_spec_file(file, *s.spec_file, diags, root, geometry)
    _check_room(fields, placements, spans, s, diags, geometry, radii)
    scene_length = fields.get("duration", m.Scene.model_fields["duration"].default)
    length = scene_length if isinstance(scene_length, float) else None
    fields["referee"] = referee = check_referee(s.referee, registry, diags, length)
    expects = []
    for e in s.expects:
        if e.kind in ("rules", "placed"):
            ex = _rule_expectation(e, referee, registry, diags, length)
        else:
            ex = _expectation(e, cond_scope, registry, source, diags, length)
        if ex is not None:
            expects.append(ex)
    fields["expects"] = expects
    if not any(not r.opponent for r in s.robots):
        diags.error("E047", f"scene `{s.name}` places none of our robots", s.name_span,
                    "add `robot 0 at (x, y) runs TACTIC()`")
    if len(diags.errors) > n:
        return None
    return m.Scene(**fields)  # type: ignore[arg-type]


def _check_room(fields: dict[str, object], placements: list[m.Placement], spans: dict[tuple[bool, int], Span],
                s: ast.SceneDecl, diags: Diagnostics, geometry: Geometry | None = None,
                file_radii: tuple[float | None, float | None] = (None, None)) -> None:
    """The start must be physically possible: everything inside the field walls, no two bodies overlapping.
    The bodies have the sizes the run gives them (runtime.scene.build_scene): every robot the spec file's
    radius (else the world's default), ours the scene's `spec radius` on top; the ball the spec file's."""
    geo = geometry or Geometry.default()
    division = str(fields.get("division", "B"))
    wx, wy = geo.walls[division]
    spec = fields.get("spec")
    given = spec.get("radius") if isinstance(spec, dict) else None
    base = file_radii[0] if file_radii[0] is not None else geo.robot_radius
    ours = float(given) if isinstance(given, float) else base
    BALL_RADIUS = file_radii[1] if file_radii[1] is not None else geo.ball_radius  # noqa: N806

    def radius(p: m.Placement) -> float:
        return base if p.opponent else ours

    name = {False: "robot", True: "opponent"}
    for p in placements:
        ROBOT_RADIUS = radius(p)  # noqa: N806
        if abs(p.x) > wx - ROBOT_RADIUS or abs(p.y) > wy - ROBOT_RADIUS:
            diags.error("E043", f"{name[p.opponent]} {p.id} at ({p.x:g} m, {p.y:g} m) is outside the field walls",
                        spans[(p.opponent, p.id)],
                        f"the walls are at x = +-{wx:g} m and y = +-{wy:g} m (division {division})")
    for k, a in enumerate(placements):
        for b in placements[k + 1:]:
            apart = radius(a) + radius(b)
            if math.hypot(a.x - b.x, a.y - b.y) < apart:
                diags.error("E044", f"{name[b.opponent]} {b.id} overlaps {name[a.opponent]} {a.id} at the start",
                            spans[(b.opponent, b.id)], f"these robots need their centres {apart:g} m apart (their "
                            "radii added)")
    ball = fields.get("ball", (0.0, 0.0))
    assert isinstance(ball, tuple)
    bx, by = ball
    if abs(bx) > wx - BALL_RADIUS or abs(by) > wy - BALL_RADIUS:
        diags.error("E043", f"the ball at ({bx:g} m, {by:g} m) is outside the field walls",
                    s.ball[0].span if s.ball else s.name_span, f"the walls are at x = +-{wx:g} m and y = +-{wy:g} m")
    for p in placements:
        ROBOT_RADIUS = radius(p)  # noqa: N806
        if math.hypot(p.x - bx, p.y - by) < ROBOT_RADIUS + BALL_RADIUS:
            where = "" if s.ball is not None else (f", which starts at its default place ({bx:g} m, {by:g} m): "
                                                    f"scene `{s.name}` has no `ball at`")
            diags.error("E044", f"{name[p.opponent]} {p.id} overlaps the ball at the start{where}",
                        spans[(p.opponent, p.id)], f"put the robot at least {ROBOT_RADIUS + BALL_RADIUS:g} m "
                        "from the ball's centre" + ("" if s.ball is not None else
                                                    ", or place the ball with `ball at (x, y)`"))


def _velocity_pair(e: ast.Expr, registry: Registry, diags: Diagnostics) -> tuple[float, float] | None:
    if not isinstance(e, ast.PointLit):
        diags.error("E015", "a velocity is written `(vx, vy)` with speeds, like `(1 m/s, 0 m/s)`", e.span)
        return None
    vx = constant(e.x, SPEED, "a velocity component", registry, diags)
    vy = constant(e.y, SPEED, "a velocity component", registry, diags)
    if isinstance(vx, float) and isinstance(vy, float):
        return (vx, vy)
    return None


def _placement(file: str, r: ast.RobotPlace, sym: Symbols, registry: Registry, diags: Diagnostics
               ) -> m.Placement | None:
    pos = constant(r.position, POINT, "a robot's position", registry, diags)
    theta = constant(r.facing, ANGLE, "a heading", registry, diags) if r.facing is not None else 0.0
    vel = _velocity_pair(r.moving, registry, diags) if r.moving is not None else (0.0, 0.0)
    beh: m.Runs | m.PathBehaviour | m.Drives | None = None
    ok = isinstance(pos, tuple) and isinstance(theta, float) and vel is not None
    if isinstance(r.behaviour, ast.RunsNode):
        args = check_tactic_args(file, r.behaviour.tactic, r.behaviour.tactic_span, r.behaviour.args,
                                 Scope(registry, where="in a scene"), sym, registry, diags)
        if args is None:
            ok = False
        else:
            beh = m.Runs(tactic=library_key(sym.tactics, r.behaviour.tactic, file, sym), args=args)  # type: ignore[arg-type]
    elif isinstance(r.behaviour, ast.PathNode):
        pts = [constant(p, POINT, "a path point", registry, diags) for p in r.behaviour.points]
        speed = (constant(r.behaviour.speed, SPEED, "the path speed", registry, diags)
                 if r.behaviour.speed else 1.0)
        if all(isinstance(p, tuple) for p in pts) and isinstance(speed, float):
            beh = m.PathBehaviour(points=pts, speed=speed, loop=r.behaviour.loop)  # type: ignore[arg-type]
        else:
            ok = False
    elif isinstance(r.behaviour, ast.DrivesNode):
        v = _velocity_pair(r.behaviour.velocity, registry, diags)
        if v is None:
            ok = False
        else:
            beh = m.Drives(vx=v[0], vy=v[1])
    if not ok:
        return None
    assert isinstance(pos, tuple) and isinstance(theta, float) and vel is not None
    return m.Placement(opponent=r.opponent, id=r.id, x=pos[0], y=pos[1], theta=theta, vx=vel[0], vy=vel[1],
                       behaviour=beh)


def _scene_playbook(file: str, s: ast.SceneDecl, sym: Symbols, fields: dict[str, object], diags: Diagnostics
                    ) -> None:
    """`playbook NAME`: our robots' plays chosen every frame by the game state (instead of `play` or `runs`)."""
    assert s.playbook is not None
    name, span = s.playbook
    if s.play is not None:
        diags.error("E045", "a scene runs either a play or a playbook, not both", span, "keep one of them")
    if any(r.behaviour is not None for r in s.robots if not r.opponent):
        diags.error("E045", "a scene either runs a playbook or gives our robots tactics, not both", span,
                    "remove the `runs` of our robots (the playbook's plays give them their tactics)")
    book = lookup(sym.playbooks, name, file, sym)  # type: ignore[arg-type]
    if book is None:
        report_unknown("playbook", sym.playbooks, name, span, file, sym, diags,  # type: ignore[arg-type]
                       "declare it with `playbook NAME { when CONDITION -> PLAY() ... }`")
        return
    assert isinstance(book, ast.PlaybookDecl)
    fields["playbook"] = library_key(sym.playbooks, name, file, sym)  # type: ignore[arg-type]
    ours = {r.id for r in s.robots if not r.opponent}
    book_file = sym.playbooks[fields["playbook"]][0]  # type: ignore[index]
    for e in book.entries:  # a play may have more roles than robots here (the last stay empty), but not pins
        play = lookup(sym.plays, e.play, book_file, sym)  # type: ignore[arg-type]
        if not isinstance(play, ast.PlayDecl):
            continue  # reported at the playbook
        for r in play.roles:
            if r.robot is not None and r.robot not in ours:
                diags.error("E046", f"play `{play.name}` (line {e.span.line} of playbook `{book.name}`) puts role "
                            f"`{r.name}` on robot {r.robot}, which the scene does not place", span,
                            f"add `robot {r.robot} at (x, y)`")
        if play.states and len(play.roles) > len(ours):
            diags.error("E046", f"play `{play.name}` (line {e.span.line} of playbook `{book.name}`) has states and "
                        f"{len(play.roles)} roles, but the scene places {len(ours)} of our robots", span,
                        "a play with states needs a robot for every role")


def check_referee(lines: list[ast.RefereeNode], registry: Registry, diags: Diagnostics, duration: float | None
                  ) -> list[m.RefereeEvent]:
    """`referee COMMAND [us|them] [(x, y)] at T` lines: a known command, a team exactly where the command names
    one, a constant target for ball placement only, a time within the scene; in time order (one command a
    time)."""
    out: list[m.RefereeEvent] = []
    at: dict[float, int] = {}
    for r in lines:
        ok = True
        command = r.command
        if command not in m.REFEREE_COMMANDS:
            base = command.lower().removesuffix("_us").removesuffix("_them").removesuffix("_blue")\
                .removesuffix("_yellow")
            hint = (f"write `referee {base} us` or `referee {base} them`" if base in m.TEAM_COMMANDS else
                    did_you_mean(command, m.REFEREE_COMMANDS) or "commands: " + ", ".join(m.REFEREE_COMMANDS))
            diags.error("E071", f"unknown referee command `{command}`", r.command_span, hint)
            continue
        if command in m.TEAM_COMMANDS and r.team is None:
            diags.error("E071", f"`referee {command}` needs the team it is for", r.command_span,
                        f"write `referee {command} us ...` (our team) or `referee {command} them ...`")
            ok = False
        if command not in m.TEAM_COMMANDS and r.team is not None:
            diags.error("E071", f"`referee {command}` is for both teams: it names no team", r.team_span or r.span,
                        f"write `referee {command} at T`")
            ok = False
        target: tuple[float, float] | None = None
        if command == "ball_placement":
            if r.target is None:
                diags.error("E071", "`referee ball_placement` needs the target the ball is to be placed at",
                            r.span, "write `referee ball_placement us (1 m, 0.5 m) at T`")
                ok = False
            else:
                v = constant(r.target, POINT, "the placement target", registry, diags)
                if isinstance(v, tuple):
                    target = v
                else:
                    ok = False
        elif r.target is not None:
            diags.error("E071", f"`referee {command}` takes no target (only ball_placement does)", r.target.span,
                        "remove the point")
            ok = False
        t = constant(r.time, DURATION, "the time of a referee command", registry, diags)
        if not isinstance(t, float):
            continue
        if t < 0:
            diags.error("E017", "the time of a referee command must not be negative", r.time.span)
            continue
        if duration is not None and t > duration + 1e-9:
            diags.error("E071", f"the referee command at {t:g} s comes after the scene's end ({duration:g} s)",
                        r.time.span, f"give it at most {duration:g} s, or lengthen the scene with `duration {t:g} s`")
            continue
        if t in at:
            diags.error("E071", f"two referee commands at {t:g} s (the other on line {at[t]})", r.time.span,
                        "the referee gives one command at a time: give them different times")
            continue
        at[t] = r.span.line
        if ok:
            out.append(m.RefereeEvent(command=command, team=r.team, target=target, time=t,  # type: ignore[arg-type]
                                      line=r.span.line))
    return sorted(out, key=lambda e: e.time)


def _rule_expectation(e: ast.ExpectNode, referee: list[m.RefereeEvent], registry: Registry, diags: Diagnostics,
                      duration: float | None) -> m.Expectation | None:
    """`expect no rule violations` and `expect placed within TOL within T` (with an optional `with probability`)."""
    if e.probability is not None and not (0.0 <= e.probability <= 1.0):
        diags.error("E020", f"probability {e.probability:g} is outside [0, 1]", e.probability_span or e.span,
                    "write a number between 0 and 1")
        return None
    if e.seeds is not None and e.seeds < 1:
        diags.error("E017", "at least one seed is needed", e.seeds_span or e.span)
        return None
    common = dict(comparison=e.comparison, probability=e.probability, seeds=e.seeds, line=e.span.line)
    if e.kind == "rules":
        return m.Expectation(kind="rules", condition=m.BoolConst(value=True), text="no rule violations",
                             **common)  # type: ignore[arg-type]
    assert e.tolerance is not None and e.time is not None
    tol = constant(e.tolerance, LENGTH, "the placement tolerance", registry, diags)
    window = constant(e.time, DURATION, "the time", registry, diags)
    if not isinstance(tol, float) or not isinstance(window, float):
        return None
    if tol <= 0 or window <= 0:
        diags.error("E017", "the placement tolerance and time must be positive",
                    (e.tolerance if tol <= 0 else e.time).span)
        return None
    placements = [r for r in referee if r.command == "ball_placement"]
    if not placements:
        diags.error("E072", "`expect placed` in a scene without a `referee ball_placement` line", e.span,
                    "add `referee ball_placement us (x, y) at T` (the placement this expectation judges)")
        return None
    last = placements[-1].time
    if duration is not None and last + window > duration + 1e-9:
        diags.error("E049", f"the expectation's window ends at {last + window:g} s (the ball placement at {last:g} s "
                    f"plus {window:g} s), after the scene ({duration:g} s)", e.time.span,
                    f"lengthen the scene with `duration {last + window:g} s`")
        return None
    condition = m.Compare(op="<=", left=m.Call(func="distance", args={
        "a": m.Call(func="ball"), "b": m.Call(func="placement_target")}), right=m.Num(value=tol, dim=(1, 0, 0)))
    return m.Expectation(kind="placed", condition=condition, text=f"placed within {tol:g} m", time=window,
                         tolerance=tol, **common)  # type: ignore[arg-type]


def _expectation(e: ast.ExpectNode, scope: Scope, registry: Registry, source: str,
                 diags: Diagnostics, duration: float | None) -> m.Expectation | None:
    t = check_expr(e.condition, scope, diags)
    if t is None or not expect_type(BOOL, t[0], e.condition.span, "an expectation", diags):
        return None
    time = None
    if e.time is not None:
        v = constant(e.time, DURATION, "the time", registry, diags)
        if not isinstance(v, float):
            return None
        time = v
    if e.probability is not None and not (0.0 <= e.probability <= 1.0):
        diags.error("E020", f"probability {e.probability:g} is outside [0, 1]", e.probability_span or e.span,
                    "write a number between 0 and 1")
        return None
    if e.seeds is not None and e.seeds < 1:
        diags.error("E017", "at least one seed is needed", e.seeds_span or e.span)
        return None
    if time is not None and duration is not None and time > duration + 1e-9:
        word = "window" if e.kind == "eventually" else "time"
        diags.error("E049", f"the expectation's {word} ({time:g} s) is longer than the scene ({duration:g} s)",
                    e.time.span if e.time is not None else e.span,
                    f"make it at most {duration:g} s, or lengthen the scene with `duration {time:g} s`")
        return None
    return m.Expectation(kind=e.kind, condition=t[1], text=source_text(e.condition, source),  # type: ignore[arg-type]
                         time=time, iterations=e.iterations, comparison=e.comparison,  # type: ignore[arg-type]
                         probability=e.probability, seeds=e.seeds, line=e.span.line)


_TEAM_FUNCS = {"robot": False, "opponent": True}  # function -> names the other team (from our side)


def _model_children(e: m.Expr) -> list[m.Expr]:
    if isinstance(e, m.PointExpr):
        return [e.x, e.y]
    if isinstance(e, m.Call):
        return list(e.args.values())
    if isinstance(e, m.Unary):
        return [e.operand]
    if isinstance(e, m.Binary | m.Compare):
        return [e.left, e.right]
    if isinstance(e, m.Logic):
        return list(e.operands)
    return []


def _named_robots(exprs: list[m.Expr], params: dict[str, float | bool | tuple[float, float]]
                  ) -> list[tuple[bool, int]]:
    """(other team?, shirt number) of every `robot(N)` / `opponent(N)` whose N is a constant (given the
    parameters' values), iteratively."""
    out, stack = [], list(exprs)
    while stack:
        e = stack.pop()
        if isinstance(e, m.Call) and e.func in _TEAM_FUNCS and "id" in e.args:
            v = fold(e.args["id"], params)
            if isinstance(v, float) and not isinstance(v, bool) and v.is_integer():
                out.append((_TEAM_FUNCS[e.func], int(v)))
        stack.extend(_model_children(e))
    return out


def _tactic_exprs(t: m.Tactic) -> list[tuple[str, int, m.Expr]]:
    """(state, line, expression) of every argument, condition and probability of a tactic."""
    out: list[tuple[str, int, m.Expr]] = []
    for let in t.lets:
        out.extend((t.start, let.line, x) for x in _let_exprs(let))
    for st in t.states:
        for let in st.lets:
            out.extend((st.name, let.line, x) for x in _let_exprs(let))
        if st.call is not None:
            for a in st.call.args.values():
                if isinstance(a, m.Value):
                    out.append((st.name, st.line, a.expr))
                elif isinstance(a, m.Sample):
                    out.extend((st.name, st.line, x) for x in a.args)
        for c in st.clauses:
            out.append((st.name, c.line, c.condition))
            out.extend((st.name, c.line, b.probability) for b in c.branches)
    return out


def _let_exprs(let: m.Let) -> list[m.Expr]:
    return [let.value.expr] if isinstance(let.value, m.Value) else list(let.value.args)


def _bound(params: list[m.ParamSpec], args: dict[str, m.Expr],
           outer: dict[str, float | bool | tuple[float, float]] | None = None
           ) -> dict[str, float | bool | tuple[float, float]]:
    vals: dict[str, float | bool | tuple[float, float]] = {}
    for p in params:
        e: m.Expr | None = args.get(p.name, p.default)
        v = fold(e, outer) if e is not None else None
        if v is not None:
            vals[p.name] = v
    return vals


def check_scene_robots(scene: m.Scene, decl: ast.SceneDecl, tactics: dict[str, m.Tactic],
                       plays: dict[str, m.Play], diags: Diagnostics) -> None:
    """E051: a tactic run in the scene, or an expectation or goal of it, names a robot or opponent by shirt
    number that the scene does not place (it would silently fall back at run time)."""
    placed = {(p.opponent, p.id) for p in scene.robots}
    word = {False: "robot", True: "opponent"}
    runs: list[tuple[bool, str, dict[str, m.Expr], dict[str, float | bool | tuple[float, float]] | None, Span]] = []
    spans = {(r.opponent, r.id): r.behaviour.span for r in decl.robots if isinstance(r.behaviour, ast.RunsNode)}
    for p in scene.robots:
        if isinstance(p.behaviour, m.Runs) and (p.opponent, p.id) in spans:
            runs.append((p.opponent, p.behaviour.tactic, p.behaviour.args, None, spans[(p.opponent, p.id)]))
    if scene.play is not None and decl.play is not None and scene.play.tactic in plays:
        play = plays[scene.play.tactic]
        play_values = _bound(play.params, scene.play.args)
        runs.extend((False, r.tactic, r.args, play_values, decl.play.span) for r in play.roles)
    reported: set[tuple[str, bool, int]] = set()
    work = [(side, tactics.get(name), args, outer, span) for side, name, args, outer, span in runs]
    while work:
        side, t, args, outer, span = work.pop()
        if t is None:
            continue
        name = t.name
        values = _bound(t.params, args, outer)
        for st in t.states:  # the sub-tactics it runs, with the arguments they are given here
            if st.sub is not None and st.sub.tactic in t.children:
                work.append((side, t.children[st.sub.tactic], st.sub.args, values, span))
        for state, line, e in _tactic_exprs(t):
            for other, n in _named_robots([e], values):
                team = side != other  # True: the opponents of the scene (from our side)
                if (team, n) in placed or (name, team, n) in reported:
                    continue
                reported.add((name, team, n))
                diags.error("E051", f"tactic `{name}` names {word[other]}({n}) (state `{state}`, {t.file}:{line}), "
                            f"which scene `{scene.name}` does not place as {word[team]} {n}", span,
                            f"place it with `{word[team]} {n} at (x, y)`, or give the tactic another robot")
    conds: list[ast.Expr] = [e.condition for e in decl.expects] + ([decl.goal] if decl.goal is not None else [])
    stack = list(conds)
    while stack:
        node = stack.pop()
        if isinstance(node, ast.Call) and node.func in _TEAM_FUNCS and len(node.args) == 1 and \
                isinstance(node.args[0].value, ast.Number) and float(node.args[0].value.value).is_integer():
            team, n = _TEAM_FUNCS[node.func], int(node.args[0].value.value)
            if (team, n) not in placed:
                diags.error("E051", f"`{node.func}({n})`: scene `{scene.name}` does not place {word[team]} {n}",
                            node.span, f"place it with `{word[team]} {n} at (x, y)`")
        stack.extend(ast_children(node))
