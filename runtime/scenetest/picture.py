"""A small SVG picture of a rollout: the field, the ball's and every robot's path, and the world at a marked
time (the moment an expectation failed). Written next to scene-test reports."""

from __future__ import annotations

import html
import math
from collections.abc import Sequence
from pathlib import Path

from ..world.field import Field
from ..world.types import WorldState

_SCALE = 100.0  # pixels per metre
_TEAM_COLOURS = {"blue": "#1f5fd6", "yellow": "#d6b01f"}


def rollout_svg(fld: Field, frames: Sequence[WorldState], mark: float | None = None, title: str = "",
                notes: Sequence[str] = (), robot_radius: float = 0.09, ball_radius: float = 0.0215) -> str:
    """The picture as SVG text. ``mark``: world time to draw the bodies at (default: the last frame)."""
    wx, wy = fld.wall_x, fld.wall_y
    w, h = 2 * wx * _SCALE, 2 * wy * _SCALE
    text_h = 18 * (2 + len(notes)) + 8
    out: list[str] = [
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{w:.0f}" height="{h + text_h:.0f}" '
        f'viewBox="0 0 {w:.0f} {h + text_h:.0f}" font-family="monospace" font-size="13">',
        f'<rect x="0" y="0" width="{w:.0f}" height="{h:.0f}" fill="#2e7d32"/>',
    ]

    def px(x: float, y: float) -> tuple[float, float]:
        return ((x + wx) * _SCALE, (wy - y) * _SCALE)

    def line(x0: float, y0: float, x1: float, y1: float, colour: str = "white", width: float = 2) -> None:
        (a, b), (c, d) = px(x0, y0), px(x1, y1)
        out.append(f'<line x1="{a:.1f}" y1="{b:.1f}" x2="{c:.1f}" y2="{d:.1f}" stroke="{colour}" '
                   f'stroke-width="{width}"/>')

    def rect(x0: float, y0: float, x1: float, y1: float, colour: str = "white", fill: str = "none") -> None:
        (a, b), (c, d) = px(min(x0, x1), max(y0, y1)), px(max(x0, x1), min(y0, y1))
        out.append(f'<rect x="{a:.1f}" y="{b:.1f}" width="{c - a:.1f}" height="{d - b:.1f}" fill="{fill}" '
                   f'stroke="{colour}" stroke-width="2"/>')

    hl, hw = fld.half_length, fld.half_width
    rect(-hl, -hw, hl, hw)
    line(0, -hw, 0, hw)
    cx, cy = px(0, 0)
    out.append(f'<circle cx="{cx:.1f}" cy="{cy:.1f}" r="{fld.center_radius * _SCALE:.1f}" fill="none" '
               'stroke="white" stroke-width="2"/>')
    dw = fld.defense_width / 2
    rect(-hl, -dw, -hl + fld.defense_depth, dw)
    rect(hl - fld.defense_depth, -dw, hl, dw)
    gw = fld.goal_width / 2
    rect(-hl - fld.goal_depth, -gw, -hl, gw, colour="#dddddd", fill="#1b4d1e")
    rect(hl, -gw, hl + fld.goal_depth, gw, colour="#dddddd", fill="#1b4d1e")
    own = px(-hl + 0.1, hw - 0.1)
    out.append(f'<text x="{own[0]:.0f}" y="{own[1] + 10:.0f}" fill="white">own goal (blue defends)</text>')

    if frames:
        at = frames[-1]
        if mark is not None:
            at = min(frames, key=lambda f: abs(f.t - mark))
        ids = sorted({k for f in frames for k in f.robots})
        cut = frames.index(at) + 1
        before, after = frames[:cut], frames[cut - 1:]  # solid up to the marked time, dashed afterwards
        for rid in ids:
            colour = _TEAM_COLOURS.get(rid.team, "#888888")
            for part, dash in ((before, None), (after, "6,5")):
                pts = [px(f.robots[rid].x, f.robots[rid].y) for f in part if rid in f.robots]
                out.append(_polyline(pts, colour, 2, 0.75 if dash is None else 0.45, dash))
            first = next((f.robots[rid] for f in frames if rid in f.robots), None)
            if first is not None:
                sx, sy = px(first.x, first.y)
                out.append(f'<circle cx="{sx:.1f}" cy="{sy:.1f}" r="{robot_radius * _SCALE:.1f}" fill="none" '
                           f'stroke="{colour}" stroke-dasharray="3,3"/>')
        out.append(_polyline([px(f.ball.x, f.ball.y) for f in before], "#ff7f00", 2, 0.9))
        out.append(_polyline([px(f.ball.x, f.ball.y) for f in after], "#ff7f00", 2, 0.5, "6,5"))
        for rid, r in sorted(at.robots.items()):
            colour = _TEAM_COLOURS.get(rid.team, "#888888")
            x, y = px(r.x, r.y)
            hx, hy = px(r.x + robot_radius * math.cos(r.theta), r.y + robot_radius * math.sin(r.theta))
            out.append(f'<circle cx="{x:.1f}" cy="{y:.1f}" r="{robot_radius * _SCALE:.1f}" fill="{colour}" '
                       f'stroke="{"#ff4040" if r.has_ball else "black"}" stroke-width="2"/>')
            out.append(f'<line x1="{x:.1f}" y1="{y:.1f}" x2="{hx:.1f}" y2="{hy:.1f}" stroke="white" '
                       'stroke-width="2"/>')
            out.append(f'<text x="{x:.1f}" y="{y + 4:.1f}" fill="black" text-anchor="middle">{rid.id}</text>')
        bx, by = px(at.ball.x, at.ball.y)
        out.append(f'<circle cx="{bx:.1f}" cy="{by:.1f}" r="{max(4.0, ball_radius * _SCALE):.1f}" '
                   'fill="#ff7f00" stroke="black" stroke-width="1"/>')
        s0 = px(frames[0].ball.x, frames[0].ball.y)
        out.append(f'<circle cx="{s0[0]:.1f}" cy="{s0[1]:.1f}" r="3" fill="none" stroke="#ff7f00"/>')
        head = (f"bodies at t = {at.t:.2f} s; paths over {frames[0].t:.2f}..{frames[-1].t:.2f} s, dashed after "
                f"{at.t:.2f} s; dotted circles: start")
    else:
        head = "(no frames)"
    y = h + 18
    for t in (title, head, *notes):
        out.append(f'<text x="6" y="{y:.0f}" fill="black">{html.escape(t)}</text>')
        y += 18
    out.append("</svg>")
    return "\n".join(out) + "\n"


def _polyline(pts: list[tuple[float, float]], colour: str, width: float, opacity: float,
              dash: str | None = None) -> str:
    if len(pts) < 2:
        return ""
    if len(pts) > 600:  # keep files small: thin long paths
        step = math.ceil(len(pts) / 600)
        pts = pts[::step] + [pts[-1]]
    coords = " ".join(f"{x:.1f},{y:.1f}" for x, y in pts)
    extra = f' stroke-dasharray="{dash}"' if dash else ""
    return (f'<polyline points="{coords}" fill="none" stroke="{colour}" stroke-width="{width}" '
            f'stroke-opacity="{opacity}"{extra}/>')


def write_rollout_svg(path: str | Path, fld: Field, frames: Sequence[WorldState], mark: float | None = None,
                      title: str = "", notes: Sequence[str] = ()) -> Path:
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text(rollout_svg(fld, frames, mark, title, notes), encoding="utf-8")
    return p
