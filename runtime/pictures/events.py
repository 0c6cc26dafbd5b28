"""What happened in a run, found in its trajectory document: the numbered events the pictures and the animation
page show (state switches, kicks, passes received, saves and interceptions, goals, robot contacts over the
foul speed), and each robot's timeline of tactic states and skills.

Works on the documents of `tactic sim` (runtime.simulate.trajectory), `tactic plan` (runtime.pictures.plan.plan_doc) and
`tactic run` (runtime.radio.capture): frames with ``t``, ``ball`` [x, y, ...] and ``robots`` {name: [x, y,
theta, ...]}, optionally ``states`` {name: state}; ``switches`` and ``contacts`` when known. A kick is found
from the ball itself (its speed jumps by more than ``KICK_JUMP`` next to a robot), so commanded kicks that
missed the ball are not counted, in all three documents alike.
"""

from __future__ import annotations

import math
from typing import Any

FOUL_SPEED = 1.5  # m/s: robot collisions faster than this are fouls (SSL rules, "crashing")
KICK_JUMP = 1.2  # m/s of ball speed gained in one frame that counts as a kick
KICK_REACH = 0.25  # m from the robot centre to the ball for the kick to be that robot's
RECEIVE_REACH = 0.13  # m: a robot this close to the ball (or holding it) has it


def _speed(frames: list[dict[str, Any]], k: int) -> float:
    if k <= 0:
        return 0.0
    a, b = frames[k - 1], frames[k]
    dt = b["t"] - a["t"]
    if dt <= 1e-9:
        return 0.0
    return math.hypot(b["ball"][0] - a["ball"][0], b["ball"][1] - a["ball"][1]) / dt


def _nearest(fr: dict[str, Any]) -> tuple[str | None, float]:
    bx, by = fr["ball"][0], fr["ball"][1]
    best, dist = None, math.inf
    for name, r in fr["robots"].items():
        d = math.hypot(r[0] - bx, r[1] - by)
        if d < dist:
            best, dist = name, d
    return best, dist


def _team(doc: dict[str, Any], name: str) -> str:
    for r in doc.get("robots", []):
        if r["name"] == name:
            return str(r["team"])
    return "blue" if name.startswith("blue") else "yellow"


def find_events(doc: dict[str, Any]) -> list[dict[str, Any]]:
    """The run's events in time order, numbered from 1: ``{n, t, kind, robot, text, x, y}`` (x, y in metres:
    where the marker goes). Kinds: switch, kick, pass, save, goal, contact."""
    frames = doc.get("frames") or []
    out: list[dict[str, Any]] = []
    if not frames:
        return out
    times = [fr["t"] for fr in frames]
    for s in doc.get("switches", []):
        k = frame_at(times, s["t"])
        pos = frames[k]["robots"].get(s["robot"])
        if pos is None:
            continue
        why = f" (when {s['why']})" if s.get("why") else ""
        out.append({"t": s["t"], "kind": "switch", "robot": s["robot"], "x": pos[0], "y": pos[1],
                    "text": f"{s['robot']}: {s['from']} -> {s['to']}{why}"})
    fld = doc["field"]
    hl, gw = fld["length"] / 2, fld["goal_width"] / 2
    last_kick: dict[str, float] = {}
    kicker: tuple[str, float] | None = None  # the last kick's robot and time, until someone has the ball
    holder: str | None = None
    scored = False
    for k in range(1, len(frames)):
        fr = frames[k]
        bx, by = fr["ball"][0], fr["ball"][1]
        v_now, v_before = _speed(frames, k), _speed(frames, k - 1)
        if v_now - v_before > KICK_JUMP:
            name, d = _nearest(frames[k - 1])
            if name is not None and d <= KICK_REACH and fr["t"] - last_kick.get(name, -9.0) > 0.3:
                last_kick[name] = fr["t"]
                px, py = frames[k - 1]["ball"][0], frames[k - 1]["ball"][1]
                out.append({"t": fr["t"], "kind": "kick", "robot": name, "x": px, "y": py,
                            "text": f"{name} kicks ({v_now:.1f} m/s)"})
                kicker, holder = (name, fr["t"]), None
                continue
        name, d = _nearest(fr)
        has = name is not None and (d <= RECEIVE_REACH or bool(len(fr["robots"][name]) > 6 and fr["robots"][name][6]))
        if has and name != holder and kicker is not None and fr["t"] - kicker[1] > 0.15:
            assert name is not None
            same = _team(doc, name) == _team(doc, kicker[0])
            if name != kicker[0]:
                kind, verb = ("pass", f"receives the pass from {kicker[0]}") if same else \
                    ("save", f"stops the ball from {kicker[0]}")
                out.append({"t": fr["t"], "kind": kind, "robot": name, "x": bx, "y": by, "text": f"{name} {verb}"})
            kicker = None
        if has:
            holder = name
        elif name is not None and d > 2 * RECEIVE_REACH:
            holder = None
        if not scored and abs(bx) > hl and abs(by) < gw:
            scored = True
            side = "the opponent goal (+x)" if bx > 0 else "our goal (-x)"
            who = f" - {kicker[0]}'s kick" if kicker is not None else ""
            out.append({"t": fr["t"], "kind": "goal", "robot": kicker[0] if kicker else "", "x": bx, "y": by,
                        "text": f"GOAL: ball in {side}{who}"})
    goal = doc.get("goal") or {}
    if not scored and goal.get("reached_at") is not None:  # the scene's goal held, the ball is not in a goal
        t = float(goal["reached_at"])
        fr = frames[frame_at(times, t)]
        out.append({"t": t, "kind": "goal", "robot": kicker[0] if kicker else "", "x": fr["ball"][0],
                    "y": fr["ball"][1], "text": f"goal `{goal.get('text', '')}` reached"})
    robots = {r["name"] for r in doc.get("robots", [])}
    seen: dict[tuple[str, str], float] = {}
    for c in doc.get("contacts") or []:
        sp = c.get("speed")
        if sp is None or sp < FOUL_SPEED or c["a"] not in robots or c["b"] not in robots:
            continue
        key = (min(c["a"], c["b"]), max(c["a"], c["b"]))
        if c["t"] - seen.get(key, -9.0) < 0.5:
            continue
        seen[key] = c["t"]
        k = frame_at(times, c["t"])
        ra, rb = frames[k]["robots"].get(c["a"]), frames[k]["robots"].get(c["b"])
        if ra is None or rb is None:
            continue
        out.append({"t": c["t"], "kind": "contact", "robot": c["a"], "x": (ra[0] + rb[0]) / 2,
                    "y": (ra[1] + rb[1]) / 2, "text": f"{c['a']} hits {c['b']} at {sp:.1f} m/s (over {FOUL_SPEED:g})"})
    order = {"switch": 0, "kick": 1, "pass": 2, "save": 2, "goal": 3, "contact": 4}
    out.sort(key=lambda e: (e["t"], order[e["kind"]]))
    for i, e in enumerate(out):
        e["n"] = i + 1
    return out


def frame_at(times: list[float], t: float) -> int:
    """Index of the first frame at or after ``t`` (the last one past the end)."""
    lo, hi = 0, len(times) - 1
    while lo < hi:
        mid = (lo + hi) // 2
        if times[mid] < t - 1e-9:
            lo = mid + 1
        else:
            hi = mid
    return lo


def timelines(doc: dict[str, Any]) -> dict[str, list[tuple[float, float, str, str]]]:
    """Per robot with tactic states: ``(t0, t1, state, skill)`` spans over the run."""
    frames = doc.get("frames") or []
    skills = doc.get("skills", {})
    out: dict[str, list[tuple[float, float, str, str]]] = {}
    if not frames:
        return out
    end = frames[-1]["t"]
    cur: dict[str, tuple[float, str]] = {}
    for fr in frames:
        for name, st in (fr.get("states") or {}).items():
            c = cur.get(name)
            if c is None or c[1] != st:
                if c is not None:
                    out.setdefault(name, []).append((c[0], fr["t"], c[1], skills.get(name, {}).get(c[1], "")))
                cur[name] = (fr["t"], st)
    for name, (t0, st) in cur.items():
        out.setdefault(name, []).append((t0, max(end, t0), st, skills.get(name, {}).get(st, "")))
    return out
