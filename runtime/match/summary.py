"""The match summary picture (`tactic match --summary match.svg`): per team over the match's time, its goals
(marks with the score after each), its shots and its share of possession, with the halves marked.

A :class:`SummaryRecorder` watches the match frame by frame (it reads, never changes it, so the match and its
digest are the same with or without it). Possession is the team that last touched the ball (the auto-referee's
``last_touch``), as a share of each time bin. A shot is a kick toward the opponent goal: after a robot of the
team touched the ball, the ball leaves every robot at ``SHOT_SPEED`` or more, heading for the opponent goal line
within ``SHOT_WIDEN`` of a post (one shot per touch). The picture is SVG written by hand, as the project's other
pictures (runtime.pictures).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from ..pictures.canvas import TEAM_COLOURS, esc, ink_on

SHOT_SPEED = 1.5  # m/s: slower is a dribble or a push, not a shot
SHOT_WIDEN = 0.5  # m beside each post a kick still counts as toward the goal
TEAMS = ("blue", "yellow")
_HALVES = ("NORMAL_FIRST_HALF", "NORMAL_SECOND_HALF")


@dataclass
class Shot:
    team: str
    t: float
    bot: int
    speed: float


@dataclass
class SummaryRecorder:
    """Goals, shots, possession and the stages of one match, recorded after each of its frames."""

    frames: list[tuple[float, str | None]] = field(default_factory=list)  # (t, possessing team) in a half
    shots: list[Shot] = field(default_factory=list)
    stages: list[tuple[float, str]] = field(default_factory=list)  # (t, stage) at every change of stage
    _toucher: Any = None  # the robot that touched last, while its touch is not yet judged as a shot or not
    _judged: bool = True

    def frame(self, mt: Any) -> None:
        """Record the frame the match just played (call after each ``Match.step``)."""
        ws = mt.world.state()
        gc = mt.gc
        t = ws.t
        if not self.stages or self.stages[-1][1] != gc.stage:
            self.stages.append((t, gc.stage))
        if gc.stage in _HALVES:
            last = mt.autoref.last_touch
            self.frames.append((t, None if last is None else last.team))
        touching = mt.touching
        if touching:
            self._toucher, self._judged = touching[0], False
            return
        if self._judged or self._toucher is None:
            return
        b = ws.ball
        speed = math.hypot(b.vx, b.vy)
        if speed < SHOT_SPEED:
            return
        self._judged = True  # the ball left the robot fast: judged once, shot or not
        team = self._toucher.team
        if gc.stage not in _HALVES:
            return
        # the goal the team attacks: blue defends +x while blue_on_positive_half
        gx = -mt.fld.half_length if (team == "blue") == gc.blue_on_positive_half else mt.fld.half_length
        if b.vx == 0.0 or (gx - b.x) / b.vx <= 0.0:
            return  # moving away from that goal line
        y_at = b.y + b.vy * (gx - b.x) / b.vx
        if abs(y_at) <= mt.fld.goal_width / 2 + SHOT_WIDEN:
            self.shots.append(Shot(team, round(t, 3), self._toucher.id, round(speed, 2)))

    def possession(self, bins: int, t0: float, t1: float) -> list[tuple[float, float, dict[str, float]]]:
        """Per time bin of ``t0``..``t1`` (its start, its end): each team's share of the frames in a half, and
        ``none`` for frames before anyone touched the ball. Bins with no frame in a half are left out."""
        if not self.frames:
            return []
        width = max((t1 - t0) / bins, 1e-9)
        counts: list[dict[str, int]] = [{} for _ in range(bins)]
        for t, team in self.frames:
            k = min(bins - 1, int((t - t0) / width))
            key = team or "none"
            counts[k][key] = counts[k].get(key, 0) + 1
        out = []
        for k, c in enumerate(counts):
            n = sum(c.values())
            if n:
                out.append((t0 + k * width, t0 + (k + 1) * width,
                            {team: c.get(team, 0) / n for team in (*TEAMS, "none")}))
        return out


def summary_svg(mt: Any, rec: SummaryRecorder, bins: int = 30) -> str:
    """The summary picture of a played match: a time axis with the halves, goal marks with the score, shot
    ticks and the possession share per bin, one lane per team."""
    gc = mt.gc
    W, left, right = 960.0, 190.0, 24.0
    plot = W - left - right
    t_end = max([rec.stages[-1][0] if rec.stages else 0.0, mt.world.state().t, 1e-6])
    t_start = rec.stages[0][0] if rec.stages else 0.0

    def X(t: float) -> float:
        return left + plot * (t - t_start) / max(t_end - t_start, 1e-6)

    rows = {"goals": 60.0, "shots": 150.0, "possession": 240.0}
    lane = 30.0
    H = 380.0
    out: list[str] = [
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{W:.0f}" height="{H:.0f}" '
        f'viewBox="0 0 {W:.0f} {H:.0f}" font-family="monospace" font-size="12">',
        f'<rect x="0" y="0" width="{W:.0f}" height="{H:.0f}" fill="#ffffff"/>',
        f'<text x="8" y="22" font-size="15" font-weight="bold">'
        f'{esc(mt.result.teams.get("blue", "blue"))} (blue) {gc.score["blue"]} - {gc.score["yellow"]} '
        f'{esc(mt.result.teams.get("yellow", "yellow"))} (yellow), division {esc(mt.cfg.division)}, '
        f'seed {mt.cfg.seed}</text>',
    ]
    # the halves: shaded breaks, a line and a label at each stage's start
    names = {"NORMAL_FIRST_HALF": "1st half", "NORMAL_HALF_TIME": "half time", "NORMAL_SECOND_HALF": "2nd half",
             "POST_GAME": "end"}
    top, bottom = rows["goals"] - 8, rows["possession"] + 2 * lane + 8
    for i, (t, stage) in enumerate(rec.stages):
        nxt = rec.stages[i + 1][0] if i + 1 < len(rec.stages) else t_end
        if stage not in _HALVES and nxt > t:
            out.append(f'<rect class="break" x="{X(t):.1f}" y="{top:.0f}" width="{X(nxt) - X(t):.1f}" '
                       f'height="{bottom - top:.0f}" fill="#eeeeee"><title>{esc(names.get(stage, stage))}'
                       f'</title></rect>')
        if stage in names:
            out.append(f'<line class="stage" data-stage="{stage}" x1="{X(t):.1f}" y1="{top:.0f}" x2="{X(t):.1f}" '
                       f'y2="{bottom:.0f}" stroke="#555555" stroke-dasharray="4 3"/>')
            if stage in _HALVES:  # the break's and the end's lines are named in the legend (labels would collide)
                out.append(f'<text x="{X(t) + 3:.1f}" y="{top - 4:.0f}" fill="#333333">{names[stage]}</text>')
    for name, y in rows.items():
        out.append(f'<text x="8" y="{y + lane:.0f}" font-weight="bold">{name}</text>')
        for i in range(len(TEAMS)):
            ly = y + i * lane
            out.append(f'<line x1="{left:.0f}" y1="{ly + lane / 2:.1f}" x2="{left + plot:.0f}" '
                       f'y2="{ly + lane / 2:.1f}" stroke="#cccccc"/>')
    # goals: a disc on the scoring team's lane, the score after it beside
    score = {"blue": 0, "yellow": 0}
    for g in gc.goals:
        team = g["team"]
        score[team] += 1
        cy = rows["goals"] + TEAMS.index(team) * lane + lane / 2
        cx = X(g["t"])
        out.append(f'<circle class="goal" data-team="{team}" data-t="{g["t"]:.3f}" cx="{cx:.1f}" cy="{cy:.1f}" '
                   f'r="8" fill="{TEAM_COLOURS[team]}" stroke="#000000"><title>goal {team} at {g["t"]:.1f} s, '
                   f'{score["blue"]}:{score["yellow"]}</title></circle>')
        out.append(f'<text x="{cx + 11:.1f}" y="{cy + 4:.1f}">{score["blue"]}:{score["yellow"]}</text>')
    # shots: a tick each on the team's lane, the count at the lane's start
    for i, team in enumerate(TEAMS):
        y = rows["shots"] + i * lane
        mine = [s for s in rec.shots if s.team == team]
        out.append(f'<text x="{left - 6:.0f}" y="{y + lane / 2 + 4:.1f}" text-anchor="end">{team} {len(mine)}'
                   f'</text>')
        for s in mine:
            out.append(f'<line class="shot" data-team="{team}" x1="{X(s.t):.1f}" y1="{y + 5:.1f}" '
                       f'x2="{X(s.t):.1f}" y2="{y + lane - 5:.1f}" stroke="{TEAM_COLOURS[team]}" stroke-width="3">'
                       f'<title>shot {team}{s.bot} at {s.t:.1f} s, {s.speed:.1f} m/s</title></line>')
    for i, team in enumerate(TEAMS):
        y = rows["goals"] + i * lane
        out.append(f'<text x="{left - 6:.0f}" y="{y + lane / 2 + 4:.1f}" text-anchor="end">{team} '
                   f'{gc.score[team]}</text>')
    # possession: per bin, blue's share from the bottom of the two lanes, yellow's from the top
    y0, h = rows["possession"], 2 * lane
    total = {team: 0.0 for team in TEAMS}
    n = 0
    for a, b, share in rec.possession(bins, t_start, t_end):
        n += 1
        x, w = X(a), max(X(b) - X(a) - 1.0, 0.5)
        hb, hy = share["blue"] * h, share["yellow"] * h
        for team in TEAMS:
            total[team] += share[team]
        out.append(f'<rect class="possession" data-blue="{share["blue"]:.3f}" data-yellow="{share["yellow"]:.3f}" '
                   f'x="{x:.1f}" y="{y0 + h - hb:.1f}" width="{w:.1f}" height="{hb:.1f}" '
                   f'fill="{TEAM_COLOURS["blue"]}"/>')
        out.append(f'<rect x="{x:.1f}" y="{y0:.1f}" width="{w:.1f}" height="{hy:.1f}" '
                   f'fill="{TEAM_COLOURS["yellow"]}"/>')
    for i, team in enumerate(("yellow", "blue")):
        pct = 100.0 * total[team] / n if n else 0.0
        out.append(f'<text x="{left - 6:.0f}" y="{y0 + i * lane + lane / 2 + 4:.1f}" text-anchor="end">'
                   f'{team} {pct:.0f}%</text>')
    # the time axis
    ya = bottom + 14
    out.append(f'<line x1="{left:.0f}" y1="{ya:.0f}" x2="{left + plot:.0f}" y2="{ya:.0f}" stroke="#000000"/>')
    span = t_end - t_start
    step = next((s for s in (1, 2, 5, 10, 15, 30, 60, 120, 300, 600) if span / s <= 12), 1200)
    k = math.ceil(t_start / step)
    while k * step <= t_end + 1e-9:
        t = k * step
        out.append(f'<line x1="{X(t):.1f}" y1="{ya:.0f}" x2="{X(t):.1f}" y2="{ya + 5:.0f}" stroke="#000000"/>')
        label = f"{int(t // 60)}:{int(t % 60):02d}" if step >= 60 or span >= 120 else f"{t:g} s"
        out.append(f'<text x="{X(t):.1f}" y="{ya + 18:.0f}" text-anchor="middle">{label}</text>')
        k += 1
    legend = (f"grey: half time. possession: last touch, per {span / bins:.1f} s bin. shots: kicks >= "
              f"{SHOT_SPEED:g} m/s toward the opponent goal")
    out.append(f'<text x="{left:.0f}" y="{H - 8:.0f}" fill="{ink_on("#ffffff")}" font-size="11">{esc(legend)}'
               f'</text>')
    out.append("</svg>")
    return "\n".join(out) + "\n"
