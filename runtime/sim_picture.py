"""Pictures of a `tactic sim` run, drawn from its trajectory document (runtime.simulate.trajectory):

* ``trajectory_svg``: the field (lines, goals, defense areas, walls), every robot's path in its team colour,
  the ball's path, start markers (hollow) and end poses (filled, with the heading), and a dot where each
  tactic switched state (hover it for when, from, to and why);
* ``trajectory_html``: the same field with the run animated (play/pause, time slider, speed) and the
  timeline of switches beside it. Self-contained: no network, no libraries.

SVG is written by hand as text; 100 pixels per metre, +x to the right, +y up.
"""

from __future__ import annotations

import html
import json
import math
from typing import Any

from .world.field import Field

SCALE = 100.0
TEAM_COLOURS = {"blue": "#1f5fd6", "yellow": "#e0b000"}
BALL_COLOUR = "#ff7f00"
MAX_PATH_POINTS = 1500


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
        self.add(f'<rect x="0" y="0" width="{self.w:.0f}" height="{self.h:.0f}" fill="#2e7d32"/>')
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
        self.add(f'<text x="{tx:.0f}" y="{ty + 10:.0f}" fill="white" font-size="12">our goal (blue defends, '
                 'attacks +x)</text>')

    def svg(self, extra_h: float, body: list[str] | None = None, attrs: str = "") -> str:
        h = self.h + extra_h
        head = (f'<svg xmlns="http://www.w3.org/2000/svg" width="{self.w:.0f}" height="{h:.0f}" '
                f'viewBox="0 0 {self.w:.0f} {h:.0f}" font-family="monospace" font-size="13"{attrs}>')
        return "\n".join([head, *self.out, *(body or []), "</svg>"]) + "\n"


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


def robot_body(c: Canvas, x: float, y: float, theta: float, radius: float, colour: str, label: str,
                has_ball: bool = False, hollow: bool = False) -> str:
    X, Y = c.px(x, y)
    hx, hy = c.px(x + radius * math.cos(theta), y + radius * math.sin(theta))
    r = radius * SCALE
    if hollow:
        return (f'<g opacity="0.8"><circle cx="{X:.1f}" cy="{Y:.1f}" r="{r:.1f}" fill="none" stroke="{colour}" '
                f'stroke-width="2" stroke-dasharray="4 3"/>'
                f'<line x1="{X:.1f}" y1="{Y:.1f}" x2="{hx:.1f}" y2="{hy:.1f}" stroke="{colour}" stroke-width="2"/>'
                f'<text x="{X:.1f}" y="{Y - r - 3:.1f}" fill="{colour}" text-anchor="middle" '
                f'font-size="11">{esc(label)}</text></g>')
    return (f'<g><circle cx="{X:.1f}" cy="{Y:.1f}" r="{r:.1f}" fill="{colour}" '
            f'stroke="{"#ff3030" if has_ball else "black"}" stroke-width="2"/>'
            f'<line x1="{X:.1f}" y1="{Y:.1f}" x2="{hx:.1f}" y2="{hy:.1f}" stroke="white" stroke-width="3"/>'
            f'<text x="{X:.1f}" y="{Y + 4:.1f}" fill="black" text-anchor="middle" font-size="11">'
            f'{esc(label)}</text></g>')


def _title_lines(doc: dict[str, Any]) -> list[str]:
    sc = doc["scene"]
    lines = [f"scene {sc['name']} ({sc['file']}:{sc['line']})  seed {doc['seed']}  "
             f"{doc['duration']:.2f} s of {doc['seconds']:g} s"]
    for r in doc["robots"]:
        lines.append(f"{r['name']}: {r['behaviour']}")
    g = doc.get("goal")
    if g:
        at = g.get("reached_at")
        lines.append(f"goal {g['text']}: " + (f"reached at {at:.2f} s" if at is not None else "not reached"))
    lines.append("dashed: start poses; filled: end poses; dots: state switches (hover); orange: the ball")
    return lines


def trajectory_svg(doc: dict[str, Any]) -> str:
    """The field with the paths of the robots and the ball, as SVG text."""
    c = Canvas(doc["field"])
    c.field()
    frames = doc["frames"]
    robots = doc["robots"]
    radius = {r["name"]: r["radius"] for r in robots}
    team = {r["name"]: r["team"] for r in robots}
    names = [r["name"] for r in robots]
    if frames:
        for name in names:
            pts = [c.px(fr["robots"][name][0], fr["robots"][name][1]) for fr in frames if name in fr["robots"]]
            c.add(polyline(pts, TEAM_COLOURS.get(team[name], "#888888"), 2.5, 0.85))
        c.add(polyline([c.px(fr["ball"][0], fr["ball"][1]) for fr in frames], BALL_COLOUR, 2, 0.95))
        first, last = frames[0], frames[-1]
        for name in names:
            if name in first["robots"]:
                x, y, th = first["robots"][name][:3]
                c.add(robot_body(c, x, y, th, radius[name], TEAM_COLOURS.get(team[name], "#888"), name, hollow=True))
        # switch markers at the robot's position at that time
        times = [fr["t"] for fr in frames]
        for s in doc["switches"]:
            k = _frame_at(times, s["t"])
            pos = frames[k]["robots"].get(s["robot"])
            if pos is None:
                continue
            X, Y = c.px(pos[0], pos[1])
            tip = (f"t={s['t']:.2f} s {s['robot']} {s['tactic']}: {s['from']} -> {s['to']} "
                   f"(when {s['why']}, p={s['probability']:.2f})")
            c.add(f'<circle cx="{X:.1f}" cy="{Y:.1f}" r="4" fill="white" stroke="black" stroke-width="1">'
                  f'<title>{esc(tip)}</title></circle>')
        for name in names:
            if name in last["robots"]:
                x, y, th, *_rest = last["robots"][name]
                short = name.replace("blue", "b").replace("yellow", "y")
                c.add(robot_body(c, x, y, th, radius[name], TEAM_COLOURS.get(team[name], "#888"), short,
                                  has_ball=bool(last["robots"][name][6])))
        bx0, by0 = c.px(first["ball"][0], first["ball"][1])
        c.add(f'<circle cx="{bx0:.1f}" cy="{by0:.1f}" r="5" fill="none" stroke="{BALL_COLOUR}" stroke-width="2"/>')
        bx, by = c.px(last["ball"][0], last["ball"][1])
        c.add(f'<circle cx="{bx:.1f}" cy="{by:.1f}" r="{max(4.0, doc["field"]["ball_radius"] * SCALE):.1f}" '
              f'fill="{BALL_COLOUR}" stroke="black" stroke-width="1"/>')
    lines = _title_lines(doc)
    body = []
    y = c.h + 18
    for t in lines:
        body.append(f'<text x="6" y="{y:.0f}" fill="black">{esc(t)}</text>')
        y += 17
    return c.svg(17 * len(lines) + 10, body, ' style="background:white"')


def _frame_at(times: list[float], t: float) -> int:
    lo, hi = 0, len(times) - 1
    while lo < hi:
        mid = (lo + hi) // 2
        if times[mid] < t - 1e-9:
            lo = mid + 1
        else:
            hi = mid
    return lo


def trajectory_html(doc: dict[str, Any]) -> str:
    """A self-contained HTML page animating the run over the field picture."""
    c = Canvas(doc["field"])
    c.field()
    frames = doc["frames"]
    robots = doc["robots"]
    # compact animation data: per frame t, ball (x, y, z), robots (x, y, theta, has_ball), states
    data = {
        "wx": c.wx, "wy": c.wy, "scale": SCALE, "ballR": doc["field"]["ball_radius"],
        "robots": [{"name": r["name"], "team": r["team"], "radius": r["radius"],
                    "colour": TEAM_COLOURS.get(r["team"], "#888888")} for r in robots],
        "t": [round(fr["t"], 4) for fr in frames],
        "ball": [[round(v, 4) for v in (fr["ball"][0], fr["ball"][1], fr["ball"][4])] for fr in frames],
        "pose": [{k: [round(v[0], 4), round(v[1], 4), round(v[2], 4), int(bool(v[6]))]
                  for k, v in fr["robots"].items()} for fr in frames],
        "states": [fr.get("states", {}) for fr in frames],
        "switches": doc["switches"],
    }
    for r in robots:
        name = r["name"]
        pts = [c.px(fr["robots"][name][0], fr["robots"][name][1]) for fr in frames if name in fr["robots"]]
        c.add(polyline(pts, TEAM_COLOURS.get(r["team"], "#888888"), 2, 0.35))
    if frames:
        c.add(polyline([c.px(fr["ball"][0], fr["ball"][1]) for fr in frames], BALL_COLOUR, 1.5, 0.4, "4 3"))
    c.add('<g id="bodies"></g>')
    svg = c.svg(0, None, ' id="field"')
    title = " - ".join(_title_lines(doc)[:1])
    return _HTML.replace("%TITLE%", esc(title)).replace("%SVG%", svg).replace(
        "%INFO%", "<br>".join(esc(t) for t in _title_lines(doc))).replace(
        "%DATA%", json.dumps(data, separators=(",", ":")).replace("</", "<\\/"))


_HTML = """<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>%TITLE%</title>
<style>
body { font-family: monospace; margin: 12px; background: #f4f4f4; }
#wrap { display: flex; gap: 16px; align-items: flex-start; flex-wrap: wrap; }
#field { max-width: 100%; height: auto; border: 1px solid #999; background: #2e7d32; }
#side { min-width: 360px; max-width: 520px; }
#timeline { max-height: 420px; overflow-y: auto; font-size: 12px; border: 1px solid #ccc; background: white; }
#timeline div { padding: 1px 4px; cursor: pointer; }
#timeline div.past { color: #777; }
#timeline div.now { background: #ffe9a8; }
#controls { margin: 8px 0; display: flex; gap: 8px; align-items: center; }
#slider { flex: 1; }
</style></head><body>
<div id="wrap">
<div>%SVG%
<div id="controls"><button id="play">pause</button>
<input id="slider" type="range" min="0" value="0" step="1">
<span id="clock">0.00 s</span>
<select id="speed"><option value="0.25">0.25x</option><option value="0.5">0.5x</option>
<option value="1" selected>1x</option><option value="2">2x</option><option value="4">4x</option></select>
</div></div>
<div id="side"><div>%INFO%</div><h4>state switches</h4><div id="timeline"></div></div>
</div>
<script>
const D = %DATA%;
const NS = "http://www.w3.org/2000/svg";
const g = document.getElementById("bodies");
const px = (x, y) => [(x + D.wx) * D.scale, (D.wy - y) * D.scale];
const bodies = {};
for (const r of D.robots) {
  const grp = document.createElementNS(NS, "g");
  const c = document.createElementNS(NS, "circle");
  c.setAttribute("r", r.radius * D.scale); c.setAttribute("fill", r.colour);
  c.setAttribute("stroke", "black"); c.setAttribute("stroke-width", 2);
  const l = document.createElementNS(NS, "line");
  l.setAttribute("stroke", "white"); l.setAttribute("stroke-width", 3);
  const t = document.createElementNS(NS, "text");
  t.setAttribute("fill", "white"); t.setAttribute("font-size", 12); t.setAttribute("text-anchor", "middle");
  grp.append(c, l, t); g.append(grp); bodies[r.name] = {grp, c, l, t, r};
}
const ball = document.createElementNS(NS, "circle");
ball.setAttribute("fill", "#ff7f00"); ball.setAttribute("stroke", "black"); g.append(ball);
const tl = document.getElementById("timeline");
const rows = D.switches.map((s, i) => {
  const d = document.createElement("div");
  const p = s.probability < 1 ? ", p=" + s.probability.toFixed(2) : "";
  d.textContent = `${s.t.toFixed(2)} ${s.robot} ${s.from} -> ${s.to}  (${s.why}${p})`;
  d.onclick = () => { seek(frameAt(s.t)); };
  tl.append(d); return d;
});
const slider = document.getElementById("slider"), clock = document.getElementById("clock");
slider.max = Math.max(0, D.t.length - 1);
let k = 0, playing = true, last = null, acc = 0;
function frameAt(t) {
  let lo = 0, hi = D.t.length - 1;
  while (lo < hi) { const m = (lo + hi) >> 1; if (D.t[m] < t - 1e-9) lo = m + 1; else hi = m; }
  return lo;
}
function draw() {
  if (!D.t.length) return;
  const t = D.t[k];
  for (const [name, b] of Object.entries(bodies)) {
    const p = D.pose[k][name];
    if (!p) { b.grp.setAttribute("visibility", "hidden"); continue; }
    b.grp.setAttribute("visibility", "visible");
    const [x, y] = px(p[0], p[1]);
    const [hx, hy] = px(p[0] + b.r.radius * Math.cos(p[2]), p[1] + b.r.radius * Math.sin(p[2]));
    b.c.setAttribute("cx", x); b.c.setAttribute("cy", y);
    b.c.setAttribute("stroke", p[3] ? "#ff3030" : "black");
    b.l.setAttribute("x1", x); b.l.setAttribute("y1", y); b.l.setAttribute("x2", hx); b.l.setAttribute("y2", hy);
    const st = (D.states[k] || {})[name];
    b.t.setAttribute("x", x); b.t.setAttribute("y", y - b.r.radius * D.scale - 4);
    b.t.textContent = name + (st ? ": " + st : "");
  }
  const bp = D.ball[k]; const [bx, by] = px(bp[0], bp[1]);
  ball.setAttribute("cx", bx); ball.setAttribute("cy", by);
  ball.setAttribute("r", Math.max(4, D.ballR * D.scale) * (1 + 2 * bp[2]));
  slider.value = k; clock.textContent = t.toFixed(2) + " s";
  D.switches.forEach((s, i) => {
    rows[i].className = s.t < t - 1e-9 ? "past" : (Math.abs(s.t - t) < 0.05 ? "now" : "");
  });
}
function seek(i) { k = Math.max(0, Math.min(D.t.length - 1, i)); draw(); }
function tick(now) {
  if (last !== null && playing && D.t.length > 1) {
    acc += (now - last) / 1000 * parseFloat(document.getElementById("speed").value);
    const dt = D.t[1] - D.t[0];
    while (acc >= dt) {
      acc -= dt; k += 1;
      if (k >= D.t.length) { k = D.t.length - 1; playing = false; play.textContent = "play"; }
    }
    draw();
  }
  last = now; requestAnimationFrame(tick);
}
const play = document.getElementById("play");
play.onclick = () => {
  if (!playing && k >= D.t.length - 1) k = 0;
  playing = !playing; play.textContent = playing ? "pause" : "play";
};
slider.oninput = () => { seek(parseInt(slider.value)); };
draw(); requestAnimationFrame(tick);
</script></body></html>
"""
