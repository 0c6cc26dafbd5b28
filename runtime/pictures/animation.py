"""One animation page for `tactic sim`, `tactic plan` and `tactic run` (``--animation out.html``).

Every command hands in a trajectory document (runtime.simulate.trajectory's shape; runtime.pictures.plan.plan_doc
for a plan, runtime.radio.capture for a run). The page is one self-contained file (no network, no libraries):
the field with the paths drawn up to the current time (trails; a "whole run" toggle, key W, shows every path
with its arrows and 1 s ticks) and the numbered events as they happen, the robots and the ball moving over it
(name and tactic state on a badge kept inside the field; the ball with a white halo; a banner at a goal), the
per-robot timeline strip with a cursor under the field, and beside it a legend of exactly what is drawn, the
controls and the numbered event list (click to jump). Keys: Space play/pause, Left/Right one frame,
Shift+Left/Right one second, Home/End, W the whole run; zoom with the wheel, +/- or the buttons (0: fit) and
pan by dragging; ``page.html#t=4.2`` opens at 4.2 s. Fits a 1400 px wide window.
"""

from __future__ import annotations

import json
from typing import Any

from .canvas import BALL_COLOUR, EVENT_COLOURS, PANEL, TEAM_COLOURS, Canvas, esc, ink_on, robot_colours, role_of
from .events import find_events
from .trajectory import _title_lines, draw_paths, event_markers, legend_lines, timeline_svg


def animation_html(doc: dict[str, Any]) -> str:
    """The self-contained animation page of a run, plan or simulation document."""
    c = Canvas(doc["field"])
    c.field()
    frames = doc["frames"]
    events = find_events(doc)
    colours = robot_colours(doc["robots"])
    if frames:  # the whole run's paths, shown by the "whole run" toggle; by default the page draws trails
        c.add('<g id="whole-paths" visibility="hidden">')
        draw_paths(c, doc, width=2.0, opacity=0.45)
        c.add('</g>')
    c.add('<g id="trails"></g>')
    c.add('<g id="markers">')
    if frames:
        event_markers(c, events)
    c.add('</g>')
    c.add('<g id="bodies"></g>')
    c.add(f'<g id="banner" visibility="hidden"><rect x="{c.w / 2 - 170:.0f}" y="{c.h / 2 - 34:.0f}" width="340" '
          f'height="52" rx="8" fill="#111111" fill-opacity="0.85" stroke="#ffd600" stroke-width="3"/>'
          f'<text id="banner-text" x="{c.w / 2:.0f}" y="{c.h / 2 + 2:.0f}" fill="#ffd600" font-size="28" '
          'font-weight="bold" text-anchor="middle">GOAL</text></g>')
    svg = c.svg(0, None, ' id="field"')
    strip, strip_h = timeline_svg(doc, events, c.w)
    dur = max(doc.get("duration") or 0.0, 0.1)
    strip_svg = (f'<svg xmlns="http://www.w3.org/2000/svg" id="strip" width="{c.w:.0f}" height="{strip_h:.0f}" '
                 f'viewBox="0 0 {c.w:.0f} {strip_h:.0f}" font-family="monospace" font-size="12">'
                 + "".join(strip)
                 + f'<line id="cursor" x1="90" y1="20" x2="90" y2="{strip_h - 20:.0f}" stroke="#d50000" '
                 'stroke-width="2"/></svg>')
    data = {
        "wx": c.wx, "wy": c.wy, "scale": 100.0, "ballR": doc["field"]["ball_radius"], "w": c.w, "h": c.h,
        "robots": [{"name": r["name"], "team": r["team"], "radius": r["radius"], "role": role_of(r),
                    "colour": colours[r["name"]], "ink": ink_on(colours[r["name"]]),
                    "teamColour": TEAM_COLOURS.get(r["team"], "#888888")} for r in doc["robots"]],
        "t": [round(fr["t"], 4) for fr in frames],
        "ball": [[round(fr["ball"][0], 4), round(fr["ball"][1], 4), round(fr["ball"][4] if len(fr["ball"]) > 4
                                                                          else 0.0, 4)] for fr in frames],
        "pose": [{k: [round(v[0], 4), round(v[1], 4), round(v[2], 4), int(bool(len(v) > 6 and v[6]))]
                  for k, v in fr["robots"].items()} for fr in frames],
        "states": [fr.get("states", {}) for fr in frames],
        "game": [fr.get("game", "") for fr in frames] if frames and "game" in frames[0] else [],
        "events": [{k: e[k] for k in ("n", "t", "kind", "text", "robot")} for e in events],
        "colours": EVENT_COLOURS, "dur": dur, "stripLeft": 90.0, "stripRight": c.w - 10,
    }
    legend = "".join(f'<li><span class="sw" style="background:{col}"></span>{esc(text)}</li>'
                     for col, text in legend_lines(doc, events, animated=True))
    info = "<br>".join(esc(t) for t in _title_lines(doc))
    kind = doc.get("kind", "sim")
    title = f"{kind} {doc['scene']['name']}"
    page = _HTML
    for key, val in (("%TITLE%", esc(title)), ("%SVG%", svg), ("%STRIP%", strip_svg), ("%INFO%", info),
                     ("%LEGEND%", legend), ("%PANEL%", str(PANEL)), ("%BALL%", BALL_COLOUR),
                     ("%DATA%", json.dumps(data, separators=(",", ":")).replace("</", "<\\/"))):
        page = page.replace(key, val)
    return page


_HTML = """<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>%TITLE%</title>
<meta name="viewport" content="width=device-width, initial-scale=1">
<style>
body { font-family: monospace; margin: 8px; background: #f4f4f4; color: #000; }
#wrap { display: flex; gap: 12px; align-items: flex-start; flex-wrap: nowrap; }
#main { flex: 1 1 auto; min-width: 0; max-width: calc(100vw - %PANEL%px - 40px); }
#field, #strip { display: block; width: 100%; height: auto; }
#field { border: 1px solid #999; background: #2e7d32; cursor: grab; touch-action: none; }
#field.dragging { cursor: grabbing; }
#events div.future { color: #999; }
#side { flex: 0 0 %PANEL%px; width: %PANEL%px; font-size: 12px; }
#side h4 { margin: 8px 0 4px 0; }
#legend { list-style: none; padding: 0; margin: 0; }
#legend li { margin: 2px 0; }
.sw { display: inline-block; width: 12px; height: 12px; border: 1px solid #000; margin-right: 6px;
      vertical-align: middle; }
#events { max-height: 380px; overflow-y: auto; border: 1px solid #ccc; background: #fff; }
#events div { padding: 1px 4px; cursor: pointer; }
#events div.past { color: #555; }
#events div.now { background: #ffe9a8; }
.num { display: inline-block; min-width: 20px; text-align: center; background: #111; color: #fff;
       border-radius: 9px; border: 2px solid #fff; margin-right: 4px; }
#controls { margin: 6px 0; display: flex; gap: 8px; align-items: center; }
#slider { flex: 1; }
#clock { min-width: 80px; white-space: pre; }
kbd { border: 1px solid #888; border-radius: 3px; padding: 0 3px; background: #fff; }
</style></head><body>
<div id="wrap">
<div id="main">%SVG%
<div id="controls"><button id="play" type="button">pause</button>
<input id="slider" type="range" min="0" value="0" step="1" aria-label="time">
<span id="clock">0.00 s</span>
<select id="speed" aria-label="speed"><option value="0.25">0.25x</option><option value="0.5">0.5x</option>
<option value="1" selected>1x</option><option value="2">2x</option><option value="4">4x</option></select>
<label title="W"><input id="whole" type="checkbox"> whole run</label>
<span class="zoom"><button id="zoom-in" type="button" title="+">+</button><button id="zoom-out" type="button"
title="-">&minus;</button><button id="zoom-reset" type="button" title="0">fit</button></span>
</div>
%STRIP%
</div>
<div id="side"><div>%INFO%</div>
<h4>legend</h4><ul id="legend">%LEGEND%</ul>
<h4>keys</h4><div><kbd>Space</kbd> play/pause, <kbd>&larr;</kbd> <kbd>&rarr;</kbd> one frame,
<kbd>Shift</kbd>+<kbd>&larr;</kbd> <kbd>&rarr;</kbd> one second, <kbd>Home</kbd>/<kbd>End</kbd>;
<kbd>W</kbd> the whole run or trails; zoom: the wheel, <kbd>+</kbd>/<kbd>-</kbd>, <kbd>0</kbd> to fit; drag to pan;
open at a time: <code>page.html#t=4.2</code>; click an event or the timeline to jump.</div>
<h4>events</h4><div id="events"></div></div>
</div>
<script>
"use strict";
const D = %DATA%;
const NS = "http://www.w3.org/2000/svg";
const g = document.getElementById("bodies");
const px = (x, y) => [(x + D.wx) * D.scale, (D.wy - y) * D.scale];
const el = (name, attrs) => {
  const e = document.createElementNS(NS, name);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  return e;
};
const bodies = {};
for (const r of D.robots) {
  const grp = el("g", {"class": "robot"});
  const c = el("circle", {r: r.radius * D.scale, fill: r.colour, stroke: "black", "stroke-width": 2});
  const l = el("line", {stroke: r.ink, "stroke-width": 3});
  const dot = el("circle", {"class": "team-dot", r: r.radius * D.scale * 0.22, fill: r.teamColour,
                            stroke: "black", "stroke-width": 1});
  const bg = el("rect", {fill: "#0d1b0e", "fill-opacity": 0.8, rx: 3, height: 15});
  const t = el("text", {fill: "#ffffff", "font-size": 12});
  grp.append(c, l, dot, bg, t); g.append(grp); bodies[r.name] = {grp, c, l, dot, bg, t, r};
}
// trails: each robot's and the ball's path up to the current frame (the whole run behind the toggle)
const field = document.getElementById("field"), trails = document.getElementById("trails");
const wholePaths = document.getElementById("whole-paths"), wholeBox = document.getElementById("whole");
const markers = Array.from(document.querySelectorAll("#markers g.event"));
const stride = Math.max(1, Math.ceil(D.t.length / 1500));
const trailOf = {};
for (const r of D.robots) {
  const line = el("polyline", {"class": "trail", "data-robot": r.name, fill: "none", stroke: r.colour,
                               "stroke-width": 2.5, "stroke-opacity": 0.9, "stroke-linejoin": "round"});
  trails.append(line);
  trailOf[r.name] = {line, pts: D.pose.map((p) => p[r.name] ? px(p[r.name][0], p[r.name][1]) : null)};
}
const ballUnder = el("polyline", {fill: "none", stroke: "#000000", "stroke-width": 5, "stroke-opacity": 0.5});
const ballLine = el("polyline", {"class": "trail", "data-robot": "ball", fill: "none", stroke: "%BALL%",
                                 "stroke-width": 2.5, "stroke-opacity": 0.95, "stroke-linejoin": "round"});
trails.append(ballUnder, ballLine);
const ballPts = D.ball.map((b) => px(b[0], b[1]));
function upTo(pts, k) {
  const s = [];
  for (let i = 0; i <= k; i += stride) if (pts[i]) s.push(pts[i][0].toFixed(1) + "," + pts[i][1].toFixed(1));
  if (k % stride && pts[k]) s.push(pts[k][0].toFixed(1) + "," + pts[k][1].toFixed(1));
  return s.join(" ");
}
let whole = false;
function setWhole(on) {
  whole = !!on; wholeBox.checked = whole;
  if (wholePaths) wholePaths.setAttribute("visibility", whole ? "visible" : "hidden");
  trails.setAttribute("visibility", whole ? "hidden" : "visible");
  document.body.dataset.whole = whole ? "1" : "0";
  draw();
}
// zoom and pan: the field's viewBox (wheel, + / - / fit, drag)
const full = {x: 0, y: 0, w: D.w, h: D.h};
let view = {...full};
function setView(v) {
  const w = Math.min(full.w, Math.max(full.w / 20, v.w)), h = w * full.h / full.w;
  const x = Math.min(full.w - w, Math.max(0, v.x)), y = Math.min(full.h - h, Math.max(0, v.y));
  view = {x, y, w, h};
  field.setAttribute("viewBox", `${x.toFixed(1)} ${y.toFixed(1)} ${w.toFixed(1)} ${h.toFixed(1)}`);
  document.body.dataset.zoom = (full.w / w).toFixed(3);
}
function zoomAt(f, cx, cy) {  // f > 1 zooms in around the field point (cx, cy)
  setView({x: cx - (cx - view.x) / f, y: cy - (cy - view.y) / f, w: view.w / f, h: view.h / f});
}
function fieldPoint(ev) {
  const r = field.getBoundingClientRect();
  return [view.x + (ev.clientX - r.left) / r.width * view.w, view.y + (ev.clientY - r.top) / r.height * view.h];
}
field.addEventListener("wheel", (ev) => {
  ev.preventDefault();
  const [cx, cy] = fieldPoint(ev);
  zoomAt(Math.pow(1.2, -Math.sign(ev.deltaY)), cx, cy);
}, {passive: false});
let drag = null;
field.addEventListener("pointerdown", (ev) => {
  drag = {x: ev.clientX, y: ev.clientY, v: {...view}}; field.classList.add("dragging");
  if (field.setPointerCapture) field.setPointerCapture(ev.pointerId);
});
field.addEventListener("pointermove", (ev) => {
  if (!drag) return;
  const r = field.getBoundingClientRect();
  setView({x: drag.v.x - (ev.clientX - drag.x) / r.width * view.w,
           y: drag.v.y - (ev.clientY - drag.y) / r.height * view.h, w: view.w, h: view.h});
});
const endDrag = () => { drag = null; field.classList.remove("dragging"); };
field.addEventListener("pointerup", endDrag); field.addEventListener("pointercancel", endDrag);
const centre = () => [view.x + view.w / 2, view.y + view.h / 2];
document.getElementById("zoom-in").onclick = () => zoomAt(1.5, ...centre());
document.getElementById("zoom-out").onclick = () => zoomAt(1 / 1.5, ...centre());
document.getElementById("zoom-reset").onclick = () => setView(full);
wholeBox.onchange = () => setWhole(wholeBox.checked);
const halo = el("circle", {fill: "none", stroke: "#ffffff", "stroke-width": 2.5});
const ball = el("circle", {fill: "%BALL%", stroke: "black", "stroke-width": 1.5});
g.append(halo, ball);
const banner = document.getElementById("banner"), bannerText = document.getElementById("banner-text");
const cursor = document.getElementById("cursor"), strip = document.getElementById("strip");
const list = document.getElementById("events");
const rows = D.events.map((e) => {
  const d = document.createElement("div");
  const n = document.createElement("span");
  n.className = "num"; n.textContent = e.n; n.style.borderColor = D.colours[e.kind];
  d.append(n, document.createTextNode(`${e.t.toFixed(2)} s  ${e.text}`));
  d.onclick = () => { pause(); seek(frameAt(e.t)); };
  list.append(d); return d;
});
const slider = document.getElementById("slider"), clock = document.getElementById("clock");
const play = document.getElementById("play"), speed = document.getElementById("speed");
slider.max = Math.max(0, D.t.length - 1);
let k = 0, playing = true, last = null, acc = 0;
const goals = D.events.filter((e) => e.kind === "goal");
function frameAt(t) {
  let lo = 0, hi = D.t.length - 1;
  while (lo < hi) { const m = (lo + hi) >> 1; if (D.t[m] < t - 1e-9) lo = m + 1; else hi = m; }
  return Math.max(0, lo);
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
    b.c.setAttribute("stroke", p[3] ? "#ff3030" : "black"); b.c.setAttribute("stroke-width", p[3] ? 4 : 2);
    b.l.setAttribute("x1", x); b.l.setAttribute("y1", y); b.l.setAttribute("x2", hx); b.l.setAttribute("y2", hy);
    b.dot.setAttribute("cx", x); b.dot.setAttribute("cy", y - b.r.radius * D.scale * 0.55);
    const st = (D.states[k] || {})[name];
    const text = name + (b.r.role ? " " + b.r.role : "") + (st ? ": " + st : "");
    if (b.t.textContent !== text) b.t.textContent = text;
    const w = b.t.getComputedTextLength ? b.t.getComputedTextLength() : text.length * 7.4;
    const tx = Math.min(Math.max(x - w / 2, 3), D.w - 3 - w);
    const ty = Math.min(Math.max(y - b.r.radius * D.scale - 6, 15), D.h - 4);
    b.t.setAttribute("x", tx); b.t.setAttribute("y", ty);
    b.bg.setAttribute("x", tx - 2); b.bg.setAttribute("y", ty - 12); b.bg.setAttribute("width", w + 4);
  }
  const bp = D.ball[k]; const [bx, by] = px(bp[0], bp[1]);
  const br = Math.max(5, D.ballR * D.scale) * (1 + 2 * bp[2]);
  ball.setAttribute("cx", bx); ball.setAttribute("cy", by); ball.setAttribute("r", br);
  halo.setAttribute("cx", bx); halo.setAttribute("cy", by); halo.setAttribute("r", br + 4);
  const goal = goals.find((e) => t >= e.t - 1e-9 && t - e.t < 2.0);
  banner.setAttribute("visibility", goal ? "visible" : "hidden");
  if (goal) bannerText.textContent = `${goal.n}. GOAL at ${goal.t.toFixed(2)} s`;
  slider.value = k; clock.textContent = t.toFixed(2) + " s" + (D.game.length ? "  " + D.game[k] : "");
  const cx = D.stripLeft + (D.stripRight - D.stripLeft) * Math.min(1, t / D.dur);
  cursor.setAttribute("x1", cx); cursor.setAttribute("x2", cx);
  D.events.forEach((e, i) => {
    rows[i].className = Math.abs(e.t - t) < 0.05 ? "now" : (e.t < t ? "past" : (whole ? "" : "future"));
  });
  for (const m of markers) {  // an event's marker appears when it happens (all of them with the whole run)
    m.setAttribute("visibility", whole || parseFloat(m.dataset.t) <= t + 1e-3 ? "visible" : "hidden");
  }
  if (!whole) {
    for (const tr of Object.values(trailOf)) tr.line.setAttribute("points", upTo(tr.pts, k));
    const b = upTo(ballPts, k); ballUnder.setAttribute("points", b); ballLine.setAttribute("points", b);
  }
  document.body.dataset.t = t.toFixed(4); document.body.dataset.frame = k;
  document.body.dataset.playing = playing ? "1" : "0";
}
function seek(i) { k = Math.max(0, Math.min(D.t.length - 1, i)); acc = 0; draw(); }
function pause() {
  playing = false; play.textContent = "play"; document.body.dataset.playing = "0";
  if (D.t.length) history.replaceState(null, "", "#t=" + D.t[k].toFixed(2));
}
function resume() {
  if (k >= D.t.length - 1) k = 0;
  playing = true; play.textContent = "pause"; document.body.dataset.playing = "1"; last = null;
}
function toggle() { if (playing) pause(); else resume(); }
function tick(now) {
  if (last !== null && playing && D.t.length > 1) {
    acc += (now - last) / 1000 * parseFloat(speed.value);
    while (k < D.t.length - 1 && acc >= D.t[k + 1] - D.t[k]) { acc -= D.t[k + 1] - D.t[k]; k += 1; }
    if (k >= D.t.length - 1) { k = D.t.length - 1; pause(); }
    draw();
  }
  last = now; requestAnimationFrame(tick);
}
function fromHash() {
  const m = /t=([0-9.]+)/.exec(location.hash);
  if (m) { playing = false; play.textContent = "play"; seek(frameAt(parseFloat(m[1]))); return true; }
  return false;
}
play.onclick = toggle;
slider.oninput = () => { pause(); seek(parseInt(slider.value, 10)); };
strip.addEventListener("click", (ev) => {
  const r = strip.getBoundingClientRect();
  const x = (ev.clientX - r.left) * (strip.viewBox.baseVal.width / r.width);
  const t = (x - D.stripLeft) / (D.stripRight - D.stripLeft) * D.dur;
  if (t >= 0) { pause(); seek(frameAt(t)); }
});
document.addEventListener("keydown", (ev) => {
  if (ev.target && (ev.target.tagName === "SELECT" || ev.target.tagName === "INPUT") && ev.code !== "Space") {
    if (ev.target.tagName === "SELECT") return;
  }
  let step = 0;
  if (ev.code === "Space" || ev.key === " ") { ev.preventDefault(); toggle(); return; }
  if ((ev.key === "ArrowRight" || ev.key === "ArrowLeft") && ev.shiftKey && D.t.length) {  // one second of time
    ev.preventDefault(); pause();
    seek(frameAt(D.t[k] + (ev.key === "ArrowRight" ? 1 : -1) - 1e-3)); return;
  }
  if (ev.key === "w" || ev.key === "W") { setWhole(!whole); return; }
  if (ev.key === "+" || ev.key === "=") { zoomAt(1.5, ...centre()); return; }
  if (ev.key === "-") { zoomAt(1 / 1.5, ...centre()); return; }
  if (ev.key === "0") { setView(full); return; }
  if (ev.key === "ArrowRight") step = 1;
  else if (ev.key === "ArrowLeft") step = -1;
  else if (ev.key === "Home") step = -D.t.length;
  else if (ev.key === "End") step = D.t.length;
  else return;
  ev.preventDefault(); pause(); seek(k + step);
});
window.addEventListener("hashchange", fromHash);
window.anim = { get t() { return D.t.length ? D.t[k] : 0; }, get frame() { return k; },
                get playing() { return playing; }, seek: (t) => seek(frameAt(t)), frames: D.t.length,
                get whole() { return whole; }, setWhole, get view() { return {...view}; }, setView, zoomAt };
fromHash();
setView(full); setWhole(false); requestAnimationFrame(tick);
</script></body></html>
"""
