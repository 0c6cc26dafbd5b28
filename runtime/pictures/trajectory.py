"""The picture of a run, drawn from its trajectory document (runtime.simulate.trajectory; `tactic plan` and
`tactic run` make the same shape, runtime.pictures.plan.plan_doc and runtime.radio.capture):

the field (lines, goals, defense areas, walls), every robot's path in its team colour and the ball's, with an
arrow every second and a tick at each full second (the ball's ticks numbered), start poses (dashed) and end
poses (filled, with the heading), the run's events as numbered markers (state switches, kicks, passes, saves,
goals, contacts over the foul speed: runtime.pictures.events) with the numbered list beside the field, and under
it a timeline strip per robot (which state and skill, when). The animated page of the same run is
runtime.pictures.animation; the pieces here (paths, markers, legend, timeline) are shared with it.
"""

from __future__ import annotations

import math
from typing import Any

from .canvas import (
    BALL_COLOUR,
    CHAR_W,
    EVENT_COLOURS,
    EVENT_NAMES,
    PANEL,
    SCALE,
    STATE_COLOURS,
    TEAM_COLOURS,
    Canvas,
    _dark,
    esc,
    ink_on,
    polyline,
    robot_colours,
    role_of,
    short_name,
    text_width,
    wrap,
)
from .events import find_events, timelines


def robot_body(c: Canvas, x: float, y: float, theta: float, radius: float, colour: str, label: str,
               has_ball: bool = False, hollow: bool = False, team: str = "") -> str:
    """A robot in its own colour: dashed outline with its name and role on a badge above (start pose), or filled
    with the heading, a dot of its team's colour and a short name inside in black or white, whichever reads
    (end pose; red ring: has the ball)."""
    X, Y = c.px(x, y)
    hx, hy = c.px(x + radius * math.cos(theta), y + radius * math.sin(theta))
    r = radius * SCALE
    c.boxes.append((X - r, Y - r, X + r, Y + r))
    if hollow:
        out: list[str] = []
        c.label(X, Y - r - 5, label, 11, out=out)
        return (f'<g opacity="0.9"><circle cx="{X:.1f}" cy="{Y:.1f}" r="{r:.1f}" fill="none" stroke="{colour}" '
                f'stroke-width="2.5" stroke-dasharray="4 3"/>'
                f'<line x1="{X:.1f}" y1="{Y:.1f}" x2="{hx:.1f}" y2="{hy:.1f}" stroke="{colour}" stroke-width="2"/>'
                + "".join(out) + '</g>')
    return (f'<g><circle cx="{X:.1f}" cy="{Y:.1f}" r="{r:.1f}" fill="{colour}" '
            f'stroke="{"#ff3030" if has_ball else "black"}" stroke-width="2"/>'
            f'<line x1="{X:.1f}" y1="{Y:.1f}" x2="{hx:.1f}" y2="{hy:.1f}" stroke="{ink_on(colour)}" stroke-width="3"/>'
            + (f'<circle class="team-dot" cx="{X:.1f}" cy="{Y - r * 0.55:.1f}" r="{r * 0.22:.1f}" '
               f'fill="{TEAM_COLOURS[team]}" stroke="black" stroke-width="1"/>' if team in TEAM_COLOURS else "")
            + f'<text x="{X:.1f}" y="{Y + 4:.1f}" fill="{ink_on(colour)}" text-anchor="middle" font-size="10">'
            f'{esc(label)}</text></g>')


def path_marks(c: Canvas, samples: list[tuple[float, float, float]], colour: str, number: bool = False) -> None:
    """Along a path of (t, x, y) samples: a tick across it at each full second (numbered if ``number``) and an
    arrowhead at each half second where it moves, pointing the way it goes."""
    if len(samples) < 3:
        return
    ts = [s[0] for s in samples]
    end = ts[-1]
    k = 0.5
    while k < end:
        i = min(max(1, _index(ts, k)), len(samples) - 2)
        (_, x0, y0), (_, x1, y1) = samples[i - 1], samples[i + 1]
        dx, dy = x1 - x0, y1 - y0
        n = math.hypot(dx, dy)
        X, Y = c.px(samples[i][1], samples[i][2])
        ux, uy = (dx / n, -dy / n) if n > 1e-9 else (0.0, 0.0)  # screen frame (y down)
        full = abs(k - round(k)) < 1e-9
        if full:
            if n > 1e-9:
                c.add(f'<line class="tick" x1="{X - 6 * uy:.1f}" y1="{Y + 6 * ux:.1f}" x2="{X + 6 * uy:.1f}" '
                      f'y2="{Y - 6 * ux:.1f}" stroke="{colour}" stroke-width="2.5"/>')
            else:
                c.add(f'<circle class="tick" cx="{X:.1f}" cy="{Y:.1f}" r="2.5" fill="{colour}"/>')
            if number:
                c.label(X + 8 * uy + 4, Y - 8 * ux - 2, f"{int(round(k))}s", 9, "start", cls="tick-label")
        elif n / max(1e-9, ts[i + 1] - ts[i - 1]) > 0.1:  # moving: an arrowhead
            tip = (X + 7 * ux, Y + 7 * uy)
            left = (X - 5 * ux + 5 * uy, Y - 5 * uy - 5 * ux)
            right = (X - 5 * ux - 5 * uy, Y - 5 * uy + 5 * ux)
            c.add(f'<polygon class="arrow" points="{tip[0]:.1f},{tip[1]:.1f} {left[0]:.1f},{left[1]:.1f} '
                  f'{right[0]:.1f},{right[1]:.1f}" fill="{colour}" stroke="black" stroke-width="0.8"/>')
        k += 0.5


def _index(ts: list[float], t: float) -> int:
    lo, hi = 0, len(ts) - 1
    while lo < hi:
        mid = (lo + hi) // 2
        if ts[mid] < t - 1e-9:
            lo = mid + 1
        else:
            hi = mid
    return lo


def _covers(mx: float, my: float, boxes: list[tuple[float, float, float, float]], r: float = 10.0) -> bool:
    return any(x0 - r < mx < x1 + r and y0 - r < my < y1 + r for x0, y0, x1, y1 in boxes)


def event_markers(c: Canvas, events: list[dict[str, Any]]) -> None:
    """Numbered markers (dark disc, white number, a ring in the event's colour); a marker that would cover
    an earlier one, a robot or a label (``c.boxes``: draw them first) moves aside, with a thin line to where
    the event happened."""
    placed: list[tuple[float, float]] = []
    for e in events:
        X, Y = c.px(e["x"], e["y"])
        X, Y = min(max(X, 12.0), c.w - 12), min(max(Y, 12.0), c.h - 12)
        mx, my = X, Y
        step = 0
        while (any(math.hypot(mx - px, my - py) < 19 for px, py in placed) or _covers(mx, my, c.boxes)) \
                and step < 200:
            step += 1
            ang = step * 2.4
            rad = 14 + 3.5 * step
            mx = min(max(X + rad * math.cos(ang), 12.0), c.w - 12)
            my = min(max(Y + rad * math.sin(ang), 12.0), c.h - 12)
        placed.append((mx, my))
        ring = EVENT_COLOURS[e["kind"]]
        tip = f'{e["n"]}. t={e["t"]:.2f} s {e["text"]}'
        lead = (f'<line x1="{X:.1f}" y1="{Y:.1f}" x2="{mx:.1f}" y2="{my:.1f}" stroke="{ring}" stroke-width="1.2"/>'
                f'<circle cx="{X:.1f}" cy="{Y:.1f}" r="2.5" fill="{ring}"/>') if (mx, my) != (X, Y) else ""
        size = 11 if e["n"] < 100 else 9
        c.add(f'<g class="event" data-n="{e["n"]}" data-kind="{e["kind"]}" data-t="{e["t"]:.4f}">{lead}'
              f'<circle cx="{mx:.1f}" cy="{my:.1f}" r="9" fill="#111111" stroke="{ring}" stroke-width="2.5"/>'
              f'<text x="{mx:.1f}" y="{my + 4:.1f}" fill="#ffffff" font-size="{size}" text-anchor="middle" '
              f'font-weight="bold">{e["n"]}</text><title>{esc(tip)}</title></g>')


def event_lines(events: list[dict[str, Any]], width: float, size: float = 12) -> list[list[str]]:
    """The numbered list, each event's whole text in lines fitting ``width`` px (continued lines indented)."""
    chars = max(20, int(width / (CHAR_W * size)))
    out = []
    for e in events:
        head = f'{e["n"]:>2}. {e["t"]:6.2f} s  '
        lines = wrap(e["text"], chars - len(head))
        out.append([head + lines[0], *(" " * len(head) + x for x in lines[1:])])
    return out


def timeline_svg(doc: dict[str, Any], events: list[dict[str, Any]], width: float, x0: float = 0.0,
                 y0: float = 0.0) -> tuple[list[str], float]:
    """The per-robot timeline strip: one row per robot with tactic states (coloured spans named with the
    state and its skill), the events' numbers on their robots' rows, and a seconds axis. (elements, height)"""
    rows = timelines(doc)
    dur = max([doc.get("duration") or 0.0] + [e["t"] for e in events] + [0.1])
    name_w, row_h = 90.0, 22.0
    left, right = x0 + name_w, x0 + width - 10
    sx = (right - left) / dur
    out = [f'<g class="timeline"><rect x="{x0:.0f}" y="{y0:.0f}" width="{width:.0f}" '
           f'height="{row_h * (len(rows) + 1 + bool(_game_spans(doc))) + 26:.0f}" fill="#ffffff"/>']
    out.append(f'<text x="{x0 + 4:.0f}" y="{y0 + 15:.0f}" fill="#000000" font-size="12">timeline: tactic state '
               f'(skill) per robot; numbers: the events</text>')
    y = y0 + 22
    palette: dict[str, str] = {}
    game = _game_spans(doc)
    if game:  # the referee's game state, one span per state, and each referee command as a marker above it
        out.append(f'<text x="{x0 + 4:.0f}" y="{y + 15:.0f}" fill="#000000" font-size="12">game</text>')
        for t0, t1, st in game:
            a, b = left + t0 * sx, left + max(t1, t0) * sx
            out.append(f'<rect class="game-span" x="{a:.1f}" y="{y:.1f}" width="{max(1.0, b - a):.1f}" '
                       f'height="{row_h - 3:.0f}" fill="{GAME_COLOURS.get(st, "#9e9e9e")}"><title>game {t0:.2f}-'
                       f'{t1:.2f} s: {esc(st)}</title></rect>')
            if b - a - 6 >= text_width(st, 10):
                out.append(f'<text x="{a + 3:.1f}" y="{y + 13:.1f}" fill="#ffffff" font-size="10">{esc(st)}</text>')
        for c in doc.get("referee") or []:
            cx = left + float(c["t"]) * sx
            out.append(f'<path class="referee" d="M{cx - 4:.1f},{y - 5:.1f} L{cx + 4:.1f},{y - 5:.1f} L{cx:.1f},'
                       f'{y + 1:.1f} Z" fill="#000000"><title>referee {esc(c["command"])} at {float(c["t"]):.2f} s'
                       '</title></path>')
        y += row_h
    for name in sorted(rows):
        out.append(f'<text x="{x0 + 4:.0f}" y="{y + 15:.0f}" fill="#000000" font-size="12">{esc(name)}</text>')
        for t0, t1, st, skill in rows[name]:
            colour = palette.setdefault(st, STATE_COLOURS[len(palette) % len(STATE_COLOURS)])
            a, b = left + t0 * sx, left + max(t1, t0) * sx
            text = f"{st} ({skill})" if skill else st
            out.append(f'<rect class="span" x="{a:.1f}" y="{y:.1f}" width="{max(1.0, b - a):.1f}" '
                       f'height="{row_h - 3:.0f}" fill="{colour}"><title>{esc(name)} {t0:.2f}-{t1:.2f} s: '
                       f'{esc(text)}</title></rect>')
            room = b - a - 6
            if room >= text_width(st, 10):
                shown = text if text_width(text, 10) <= room else st
                out.append(f'<text x="{a + 3:.1f}" y="{y + 13:.1f}" fill="#ffffff" font-size="10">{esc(shown)}</text>')
        for e in events:
            if e["robot"] == name:
                ex = left + e["t"] * sx
                out.append(f'<g class="tl-event"><circle cx="{ex:.1f}" cy="{y + row_h - 4:.1f}" r="6" fill="#111111" '
                           f'stroke="{EVENT_COLOURS[e["kind"]]}" stroke-width="1.5"/><text x="{ex:.1f}" '
                           f'y="{y + row_h - 1:.1f}" fill="#ffffff" font-size="8" text-anchor="middle">{e["n"]}</text>'
                           '</g>')
        y += row_h
    # axis
    out.append(f'<line x1="{left:.1f}" y1="{y + 2:.1f}" x2="{right:.1f}" y2="{y + 2:.1f}" stroke="#000000"/>')
    step = 1.0 if dur <= 20 else 5.0
    k = 0.0
    while k <= dur + 1e-9:
        xx = left + k * sx
        out.append(f'<line x1="{xx:.1f}" y1="{y + 2:.1f}" x2="{xx:.1f}" y2="{y + 7:.1f}" stroke="#000000"/>'
                   f'<text x="{xx:.1f}" y="{y + 18:.1f}" fill="#000000" font-size="10" text-anchor="middle">'
                   f'{k:g}s</text>')
        k += step
    out.append("</g>")
    return out, (y + 24) - y0


GAME_COLOURS = {"halt": "#b71c1c", "stop": "#e65100", "running": "#2e7d32", "timeout_us": "#616161",
                "timeout_them": "#616161", "break": "#616161", "post_game": "#616161"}  # the rest: by us / them
for _st in ("prepare_kickoff", "kickoff", "prepare_penalty", "penalty", "direct_free", "ball_placement"):
    GAME_COLOURS[f"{_st}_us"], GAME_COLOURS[f"{_st}_them"] = "#1565c0", "#6a1b9a"


def _game_spans(doc: dict[str, Any]) -> list[tuple[float, float, str]]:
    """The frames' game states (a run with a referee) as (t0, t1, state) spans; empty without one."""
    frames = doc.get("frames") or []
    if not frames or "game" not in frames[0]:
        return []
    out: list[tuple[float, float, str]] = []
    t0, cur = frames[0]["t"], frames[0]["game"]
    for fr in frames[1:]:
        if fr.get("game") != cur:
            out.append((t0, fr["t"], cur))
            t0, cur = fr["t"], fr.get("game")
    out.append((t0, frames[-1]["t"], cur))
    return out


def _title_lines(doc: dict[str, Any]) -> list[str]:
    sc = doc["scene"]
    kind = doc.get("kind", "sim")
    where = f" ({sc['file']}:{sc['line']})" if sc.get("file") else ""
    head = {"plan": "plan", "run": "run"}.get(kind, "scene")
    lines = [f"{head} {sc['name']}{where}  seed {doc['seed']}  {doc['duration']:.2f} s of {doc['seconds']:.2f} s"]
    for r in doc["robots"]:
        if r.get("behaviour"):
            lines.append(f"{r['name']}: {r['behaviour']}")
    g = doc.get("goal")
    if g:
        at = g.get("reached_at")
        lines.append(f"goal {g['text']}: " + (f"reached at {at:.2f} s" if at is not None else "not reached"))
    return lines + list(doc.get("notes", []))


def legend_lines(doc: dict[str, Any], events: list[dict[str, Any]], animated: bool = False) -> list[tuple[str, str]]:
    """(colour, text) for what the picture draws, and only that."""
    teams = sorted({r["team"] for r in doc["robots"]})
    colours = robot_colours(doc["robots"])
    out = []
    for team in teams:
        for r in sorted((r for r in doc["robots"] if r["team"] == team), key=lambda r: r.get("id", 0)):
            role = role_of(r)
            out.append((colours[r["name"]], f"{r['name']}{' (' + role + ')' if role else ''} and its path"))
    out.append(("#ffffff", "a dot in a robot: its team's colour (" + ", ".join(
        f"{t} {TEAM_COLOURS[t]}" for t in teams if t in TEAM_COLOURS) + ")"))
    out.append((BALL_COLOUR, "the ball and its path (white halo; ticks numbered in seconds)" if animated
                else "the ball and its path (ticks numbered in seconds)"))
    out.append(("#ffffff", "tick across a path: each full second; arrowhead: the way it moves"))
    if animated:
        out.append(("#ffffff", "paths and events up to the current time (trails); \"whole run\" (W): all of them"))
        out.append(("#ff3030", "red ring around a robot: it has the ball"))
        out.append(("#ffffff", "robot label: name and tactic state"))
        if any(e["kind"] == "goal" for e in events):
            out.append(("#ffd600", "banner: a goal (for 2 s)"))
    else:
        out.append(("#ffffff", "dashed circle: start pose; filled: end pose"))
        out.append(("#ff3030", "red ring on an end pose: it has the ball"))
    for kind in EVENT_COLOURS:
        if any(e["kind"] == kind for e in events):
            out.append((EVENT_COLOURS[kind], f"numbered ring: {EVENT_NAMES[kind]}"))
    return out


def draw_paths(c: Canvas, doc: dict[str, Any], width: float = 2.5, opacity: float = 0.85) -> None:
    frames = doc["frames"]
    colours = robot_colours(doc["robots"])
    for r in doc["robots"]:
        name = r["name"]
        colour = colours[name]
        samples = [(fr["t"], fr["robots"][name][0], fr["robots"][name][1]) for fr in frames if name in fr["robots"]]
        c.add(polyline([c.px(x, y) for _, x, y in samples], colour, width, opacity))
        path_marks(c, samples, colour)
    # the ball last among the paths: on top of the robots' (the opponent's path no longer hides it)
    samples = [(fr["t"], fr["ball"][0], fr["ball"][1]) for fr in frames]
    c.add(polyline([c.px(x, y) for _, x, y in samples], "#000000", width + 2.5, 0.5))
    c.add(polyline([c.px(x, y) for _, x, y in samples], BALL_COLOUR, width, 0.95))
    path_marks(c, samples, BALL_COLOUR, number=True)


def trajectory_svg(doc: dict[str, Any], underlay: list[str] | None = None) -> str:
    """The field with the paths of the robots and the ball, numbered events with their list beside the field,
    and the per-robot timeline strip under it, as SVG text. ``underlay``: SVG drawn right over the field
    (a plan's search tree)."""
    c = Canvas(doc["field"])
    c.field()
    for u in underlay or []:
        c.add(u)
    frames = doc["frames"]
    robots = doc["robots"]
    radius = {r["name"]: r["radius"] for r in robots}
    team = {r["name"]: r["team"] for r in robots}
    names = [r["name"] for r in robots]
    colours = robot_colours(robots)
    roles = {r["name"]: role_of(r) for r in robots}
    events = find_events(doc)
    if frames:
        first, last = frames[0], frames[-1]
        for name in names:
            if name in first["robots"]:
                x, y, th = first["robots"][name][:3]
                label = f"{name} {roles[name]}" if roles[name] else name
                c.add(robot_body(c, x, y, th, radius[name], colours[name], label, hollow=True))
        draw_paths(c, doc)
        for name in names:
            if name in last["robots"]:
                x, y, th, *_rest = last["robots"][name]
                c.add(robot_body(c, x, y, th, radius[name], colours[name], short_name(name),
                                 has_ball=bool(len(last["robots"][name]) > 6 and last["robots"][name][6]),
                                 team=team[name]))
        bx0, by0 = c.px(first["ball"][0], first["ball"][1])
        c.add(f'<circle cx="{bx0:.1f}" cy="{by0:.1f}" r="6" fill="none" stroke="{BALL_COLOUR}" stroke-width="2.5"/>')
        bx, by = c.px(last["ball"][0], last["ball"][1])
        c.add(f'<circle cx="{bx:.1f}" cy="{by:.1f}" r="{max(5.0, doc["field"]["ball_radius"] * SCALE):.1f}" '
              f'fill="{BALL_COLOUR}" stroke="#ffffff" stroke-width="2"/>')
        event_markers(c, events)
    body: list[str] = []
    # beside the field: the legend, then the numbered events
    px0 = c.w + 10
    y = 18.0
    body.append(f'<text x="{px0:.0f}" y="{y:.0f}" fill="#000000" font-weight="bold">legend</text>')
    chars = int((PANEL - 30) / (CHAR_W * 11))
    for colour, text in legend_lines(doc, events):
        y += 17
        body.append(f'<rect x="{px0:.0f}" y="{y - 10:.0f}" width="12" height="12" fill="{colour}" stroke="#000000"/>')
        for i, part in enumerate(wrap(text, chars)):
            y += 14 if i else 0
            body.append(f'<text x="{px0 + 18:.0f}" y="{y:.0f}" fill="#000000" font-size="11">{esc(part)}</text>')
    y += 26
    body.append(f'<text x="{px0:.0f}" y="{y:.0f}" fill="#000000" font-weight="bold">events ({len(events)})</text>')
    for e, lines in zip(events, event_lines(events, PANEL - 30, 11), strict=True):
        for i, line in enumerate(lines):
            y += 15 if i == 0 else 13
            bullet = f'<tspan fill="{_dark(EVENT_COLOURS[e["kind"]])}">&#9679;</tspan> ' if i == 0 else "  "
            cls = "event-row" if i == 0 else "event-row-more"  # the event's first line, its continuation
            body.append(f'<text class="{cls}" x="{px0:.0f}" y="{y:.0f}" fill="#000000" font-size="11" '
                        f'xml:space="preserve">{bullet}{esc(line)}</text>')
    list_h = y + 10
    strip, strip_h = timeline_svg(doc, events, c.w, 0.0, c.h + 6)
    body += strip
    ty = c.h + 6 + strip_h + 16
    chars = int((c.w + PANEL - 12) / (CHAR_W * 13))
    for t in _title_lines(doc):
        for part in wrap(t, chars):
            body.append(f'<text x="6" y="{ty:.0f}" fill="#000000">{esc(part)}</text>')
            ty += 17
    total_h = max(ty, list_h)
    return c.svg(total_h - c.h, body, ' style="background:white"', extra_w=PANEL)


def skills_of(agents: Any, name_of: Any = str) -> dict[str, dict[str, str]]:
    """{robot: {state: skill}} of the tactic agents (for the timeline's "state (skill)")."""
    out: dict[str, dict[str, str]] = {}
    for a in agents:
        bound = getattr(a, "tactic", None)
        for st in getattr(bound, "states", None) or []:
            skill = getattr(st, "skill_name", None)
            if skill:
                out.setdefault(name_of(a.robot), {})[st.name] = skill
    return out
