"""The drawing surface every picture of the field shares: an SVG canvas in metres (field frame, +y up; 100
pixels per metre, +x to the right), the colours, badges that stay inside the picture and read on the field
(contrast >= 4.5:1), and the field dimensions as trajectory documents carry them (:func:`field_doc`).

SVG is written by hand as text. The rest of the room (runtime.pictures) builds on this module and nothing here
imports back.
"""

from __future__ import annotations

import html
import math
from typing import Any

from ..world.field import Field

SCALE = 100.0
TEAM_COLOURS = {"blue": "#1f5fd6", "yellow": "#e0b000"}
# each robot its own colour, its team's first (the SSL teams' blue and yellow, then colours of the same family
# that read on the field and differ from each other, the ball's orange and the event rings): robot_colours()
ROBOT_COLOURS = {"blue": ("#1f5fd6", "#00bcd4", "#9c27b0", "#f06292", "#90caf9", "#3d2b99"),
                 "yellow": ("#e0b000", "#f5f5f5", "#8d6e63", "#c0ca33", "#9e9e9e", "#ffcc80")}
BALL_COLOUR = "#ff7f00"
FIELD_COLOUR = "#2e7d32"
LABEL_FG, LABEL_BG = "#ffffff", "#0d1b0e"
MAX_PATH_POINTS = 1500
PANEL = 400  # px of the event list beside the field
EVENT_COLOURS = {"switch": "#ffffff", "kick": "#ff7f00", "pass": "#00e5ff", "save": "#ff4081", "goal": "#ffd600",
                 "contact": "#ff1744"}
EVENT_NAMES = {"switch": "state switch", "kick": "kick", "pass": "pass received", "save": "save / interception",
               "goal": "goal", "contact": "contact over 1.5 m/s"}
STATE_COLOURS = ("#3949ab", "#00796b", "#6d4c41", "#5e35b1", "#c62828", "#ad1457", "#37474f", "#1565c0",
                 "#4e342e", "#2e7d32")
CHAR_W = 0.62  # monospace advance per font-size unit (for keeping labels inside the picture)


def esc(s: object) -> str:
    return html.escape(str(s), quote=True)


class Canvas:
    """An SVG drawing of the field in metres (field frame, +y up); shared by sim and plan pictures."""

    def __init__(self, fld: dict[str, Any] | Field) -> None:
        if isinstance(fld, Field):
            fld = field_doc(fld)
        self.f = fld
        self.wx = fld["length"] / 2 + fld["margin_goal"]
        self.wy = fld["width"] / 2 + fld["margin_touch"]
        self.w = 2 * self.wx * SCALE
        self.h = 2 * self.wy * SCALE
        self.out: list[str] = []
        self.boxes: list[tuple[float, float, float, float]] = []  # what a marker must not cover: x0, y0, x1, y1

    def px(self, x: float, y: float) -> tuple[float, float]:
        return ((x + self.wx) * SCALE, (self.wy - y) * SCALE)

    def add(self, s: str) -> None:
        self.out.append(s)

    def line(self, x0: float, y0: float, x1: float, y1: float, colour: str = "white", width: float = 2.0) -> None:
        (a, b), (c, d) = self.px(x0, y0), self.px(x1, y1)
        self.add(f'<line x1="{a:.1f}" y1="{b:.1f}" x2="{c:.1f}" y2="{d:.1f}" stroke="{colour}" '
                 f'stroke-width="{width:g}"/>')

    def rect(self, x0: float, y0: float, x1: float, y1: float, stroke: str = "white", fill: str = "none",
             width: float = 2.0) -> None:
        (a, b), (c, d) = self.px(min(x0, x1), max(y0, y1)), self.px(max(x0, x1), min(y0, y1))
        self.add(f'<rect x="{a:.1f}" y="{b:.1f}" width="{c - a:.1f}" height="{d - b:.1f}" fill="{fill}" '
                 f'stroke="{stroke}" stroke-width="{width:g}"/>')

    def field(self) -> None:
        f = self.f
        hl, hw = f["length"] / 2, f["width"] / 2
        self.add(f'<rect x="0" y="0" width="{self.w:.0f}" height="{self.h:.0f}" fill="{FIELD_COLOUR}"/>')
        self.rect(-self.wx, -self.wy, self.wx, self.wy, stroke="#555555", width=6)  # walls
        self.rect(-hl, -hw, hl, hw)
        self.line(0, -hw, 0, hw)
        cx, cy = self.px(0, 0)
        self.add(f'<circle cx="{cx:.1f}" cy="{cy:.1f}" r="{f["center_radius"] * SCALE:.1f}" fill="none" '
                 'stroke="white" stroke-width="2"/>')
        self.add(f'<circle cx="{cx:.1f}" cy="{cy:.1f}" r="3" fill="white"/>')
        dd, dw = f["defense_depth"], f["defense_width"] / 2
        self.rect(-hl, -dw, -hl + dd, dw)
        self.rect(hl - dd, -dw, hl, dw)
        gw, gd = f["goal_width"] / 2, f["goal_depth"]
        for sgn, team in ((-1.0, "blue"), (1.0, "yellow")):
            x_in, x_back = sgn * hl, sgn * (hl + gd)
            self.rect(x_in, -gw, x_back, gw, stroke="none", fill="#1b4d1e")
            colour = TEAM_COLOURS[team]
            self.line(x_in, gw, x_back, gw, colour, 4)
            self.line(x_in, -gw, x_back, -gw, colour, 4)
            self.line(x_back, -gw, x_back, gw, colour, 4)
        tx, ty = self.px(-hl + 0.05, -hw - 0.1)
        self.label(tx, ty + 6, "our goal (-x); we attack +x", 11, "start")

    def label(self, x: float, y: float, text: str, size: float = 11, anchor: str = "middle",
              fg: str = LABEL_FG, bg: str = LABEL_BG, out: list[str] | None = None, cls: str = "label") -> None:
        """Light text on a dark badge, moved as needed to stay inside the field picture (``y``: baseline)."""
        w = text_width(text, size)
        x0 = x - w / 2 if anchor == "middle" else (x - w if anchor == "end" else x)
        x0 = min(max(x0, 3.0), self.w - 3.0 - w)
        y = min(max(y, size + 3.0), self.h - 4.0)
        self.boxes.append((x0 - 2, y - size, x0 + w + 2, y + 4))
        (out if out is not None else self.out).append(
            f'<g class="{cls}"><rect x="{x0 - 2:.1f}" y="{y - size:.1f}" width="{w + 4:.1f}" height="{size + 4:.1f}" '
            f'rx="3" fill="{bg}" fill-opacity="0.8"/><text x="{x0:.1f}" y="{y:.1f}" fill="{fg}" '
            f'font-size="{size:g}" text-anchor="start">{esc(text)}</text></g>')

    def svg(self, extra_h: float, body: list[str] | None = None, attrs: str = "", extra_w: float = 0.0) -> str:
        h = self.h + extra_h
        w = self.w + extra_w
        head = (f'<svg xmlns="http://www.w3.org/2000/svg" width="{w:.0f}" height="{h:.0f}" '
                f'viewBox="0 0 {w:.0f} {h:.0f}" font-family="monospace" font-size="13"{attrs}>')
        return "\n".join([head, *self.out, *(body or []), "</svg>"]) + "\n"


def robot_colours(robots: list[dict[str, Any]]) -> dict[str, str]:
    """{robot name: colour}: each team's robots by shirt number take its palette in order (past six, again)."""
    out: dict[str, str] = {}
    by_team: dict[str, list[dict[str, Any]]] = {}
    for r in robots:
        by_team.setdefault(str(r.get("team", "")), []).append(r)
    for team, rs in by_team.items():
        palette = ROBOT_COLOURS.get(team, ("#888888",))
        for i, r in enumerate(sorted(rs, key=lambda r: (r.get("id", 0), r["name"]))):
            out[r["name"]] = palette[i % len(palette)]
    return out


def role_of(robot: dict[str, Any]) -> str:
    """The short name of what drives a robot in a picture's label: its play role or tactic (``role`` of the
    trajectory document's robot; else read from its ``behaviour`` text), "" when nothing does."""
    if robot.get("role"):
        return str(robot["role"])
    b = str(robot.get("behaviour") or "")
    if ", role " in b:
        return b.split(", role ", 1)[1].split(" (", 1)[0]
    for head in ("tactic ", "playbook "):
        if b.startswith(head):
            return b[len(head):].split(" (", 1)[0]
    return ""


def short_name(name: str) -> str:
    """`blue0` -> `b0`, `yellow3` -> `y3` (inside a robot's disc)."""
    return name.replace("blue", "b").replace("yellow", "y")


def field_doc(f: Field, ball_radius: float = 0.0215) -> dict[str, Any]:
    """The field dimensions as the trajectory JSON writes them (and the canvas reads them)."""
    return {"length": f.length, "width": f.width, "goal_width": f.goal_width, "goal_depth": f.goal_depth,
            "defense_depth": f.defense_depth, "defense_width": f.defense_width, "center_radius": f.center_radius,
            "margin_touch": f.margin_touch, "margin_goal": f.margin_goal, "ball_radius": ball_radius}


def thin(points: list[tuple[float, float]]) -> list[tuple[float, float]]:
    if len(points) > MAX_PATH_POINTS:
        step = math.ceil(len(points) / MAX_PATH_POINTS)
        points = points[::step] + [points[-1]]
    return points


def polyline(pts: list[tuple[float, float]], colour: str, width: float, opacity: float, dash: str = "") -> str:
    coords = " ".join(f"{x:.1f},{y:.1f}" for x, y in thin(pts))
    d = f' stroke-dasharray="{dash}"' if dash else ""
    return (f'<polyline points="{coords}" fill="none" stroke="{colour}" stroke-width="{width:g}" '
            f'stroke-opacity="{opacity:g}" stroke-linejoin="round"{d}/>')


def text_width(text: str, size: float) -> float:
    return CHAR_W * size * len(text)


def luminance(colour: str) -> float:
    """WCAG relative luminance of ``#rrggbb``."""
    c = colour.lstrip("#")
    if len(c) == 3:
        c = "".join(ch * 2 for ch in c)
    out = []
    for i in (0, 2, 4):
        v = int(c[i:i + 2], 16) / 255
        out.append(v / 12.92 if v <= 0.04045 else ((v + 0.055) / 1.055) ** 2.4)
    return 0.2126 * out[0] + 0.7152 * out[1] + 0.0722 * out[2]


def contrast(a: str, b: str) -> float:
    """WCAG contrast ratio of two colours (1 .. 21)."""
    la, lb = sorted((luminance(a), luminance(b)), reverse=True)
    return (la + 0.05) / (lb + 0.05)


def ink_on(colour: str) -> str:
    """Black or white, whichever reads better on ``colour``."""
    return "#000000" if contrast("#000000", colour) >= contrast("#ffffff", colour) else "#ffffff"


def wrap(text: str, chars: int) -> list[str]:
    """Words of ``text`` in lines of at most ``chars`` characters (a longer word is cut)."""
    lines: list[str] = []
    cur = ""
    for word in text.split():
        while len(word) > chars:
            if cur:
                lines.append(cur)
                cur = ""
            lines.append(word[:chars])
            word = word[chars:]
        if not cur:
            cur = word
        elif len(cur) + 1 + len(word) <= chars:
            cur += " " + word
        else:
            lines.append(cur)
            cur = word
    if cur:
        lines.append(cur)
    return lines or [""]


def _dark(colour: str) -> str:
    """An event colour as a bullet on white (the bright ones darkened until they read on white)."""
    return {"#ffffff": "#555555", "#ffd600": "#8d6e00", "#00e5ff": "#00838f", "#ff7f00": "#b35900"}.get(colour, colour)
