"""A small SVG picture of a rollout: the field, the ball's and every robot's path (arrows and 1 s ticks), the
run's kicks, passes, saves and goals as numbered markers listed under the field (runtime.pictures.events), and
the world at a marked time (the moment an expectation failed). Written next to scene-test reports."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from ..world.field import Field
from ..world.types import WorldState
from .canvas import BALL_COLOUR, Canvas, esc, field_doc, polyline, robot_colours, short_name
from .events import find_events
from .trajectory import event_markers, path_marks, robot_body


def rollout_svg(fld: Field, frames: Sequence[WorldState], mark: float | None = None, title: str = "",
                notes: Sequence[str] = (), robot_radius: float = 0.09, ball_radius: float = 0.0215) -> str:
    """The picture as SVG text. ``mark``: world time to draw the bodies at (default: the last frame).
    Paths are solid up to the marked time and dashed afterwards."""
    c = Canvas(fld)
    c.field()
    if frames:
        at = frames[-1] if mark is None else min(frames, key=lambda f: abs(f.t - mark))
        cut = frames.index(at) + 1
        before, after = frames[:cut], frames[cut - 1:]
        ids = sorted({k for f in frames for k in f.robots})
        colours = robot_colours([{"name": str(r), "team": r.team, "id": r.id} for r in ids])
        for rid in ids:
            colour = colours[str(rid)]
            for part, dash in ((before, ""), (after, "6,5")):
                pts = [c.px(f.robots[rid].x, f.robots[rid].y) for f in part if rid in f.robots]
                if len(pts) > 1:
                    c.add(polyline(pts, colour, 2, 0.75 if not dash else 0.45, dash))
            first = next((f.robots[rid] for f in frames if rid in f.robots), None)
            if first is not None:
                c.add(robot_body(c, first.x, first.y, first.theta, robot_radius, colour, str(rid), hollow=True))
        for part, dash in ((before, ""), (after, "6,5")):
            pts = [c.px(f.ball.x, f.ball.y) for f in part]
            if len(pts) > 1:
                c.add(polyline(pts, BALL_COLOUR, 2, 0.9 if not dash else 0.5, dash))
        for rid in sorted({k for f in frames for k in f.robots}):
            samples = [(f.t, f.robots[rid].x, f.robots[rid].y) for f in frames if rid in f.robots]
            path_marks(c, samples, colours[str(rid)])
        path_marks(c, [(f.t, f.ball.x, f.ball.y) for f in frames], BALL_COLOUR, number=True)
        doc = {"field": field_doc(fld, ball_radius), "switches": [],
               "robots": [{"name": str(r), "team": r.team} for r in sorted({k for f in frames for k in f.robots})],
               "frames": [{"t": f.t - frames[0].t, "ball": [f.ball.x, f.ball.y],
                           "robots": {str(k): [r.x, r.y, r.theta, 0, 0, 0, r.has_ball] for k, r in f.robots.items()}}
                          for f in frames]}
        events = find_events(doc)
        event_markers(c, events)
        for rid, r in sorted(at.robots.items()):
            c.add(robot_body(c, r.x, r.y, r.theta, robot_radius, colours.get(str(rid), "#888888"),
                             short_name(str(rid)), has_ball=r.has_ball, team=rid.team))
        bx, by = c.px(at.ball.x, at.ball.y)
        c.add(f'<circle cx="{bx:.1f}" cy="{by:.1f}" r="{max(4.0, ball_radius * 100):.1f}" fill="{BALL_COLOUR}" '
              'stroke="black" stroke-width="1"/>')
        head = (f"bodies at t = {at.t:.2f} s; paths over {frames[0].t:.2f}..{frames[-1].t:.2f} s, dashed after "
                f"{at.t:.2f} s; dashed circles: start; numbered: the run's events")
    else:
        head, events = "(no frames)", []
    lines = [t for t in (title, head, *notes)]
    lines += [f"{e['n']}. {e['t'] + (frames[0].t if frames else 0.0):.2f} s {e['text']}" for e in events]
    body = [f'<text x="6" y="{c.h + 18 + 18 * k:.0f}" fill="black">{esc(t)}</text>' for k, t in enumerate(lines)]
    return c.svg(18 * len(lines) + 8, body, ' style="background:white"')


def write_rollout_svg(path: str | Path, fld: Field, frames: Sequence[WorldState], mark: float | None = None,
                      title: str = "", notes: Sequence[str] = ()) -> Path:
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text(rollout_svg(fld, frames, mark, title, notes), encoding="utf-8")
    return p
