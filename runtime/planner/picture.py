"""Picture of a plan: the field, the search tree faint, the plan bold (robot and ball paths), as SVG."""

from __future__ import annotations

from xml.sax.saxutils import escape

from ..world.field import Field
from .plan import Plan
from .planners import Result

_TEAM = {"blue": "#1f5fd6", "yellow": "#d6a91f"}
BALL = "#ff6a00"


def _field_svg(f: Field, scale: float) -> tuple[list[str], float, float]:
    W, H = 2 * f.wall_x, 2 * f.wall_y
    out = [f'<rect x="{-f.wall_x}" y="{-f.wall_y}" width="{W}" height="{H}" fill="#2b7a3d"/>',
           f'<rect x="{-f.half_length}" y="{-f.half_width}" width="{f.length}" height="{f.width}" fill="none" '
           f'stroke="white" stroke-width="0.01"/>',
           f'<line x1="0" y1="{-f.half_width}" x2="0" y2="{f.half_width}" stroke="white" stroke-width="0.01"/>',
           f'<circle cx="0" cy="0" r="{f.center_radius}" fill="none" stroke="white" stroke-width="0.01"/>']
    for sx in (-1, 1):
        x0 = sx * f.half_length
        dx = -sx * f.defense_depth
        out.append(f'<rect x="{min(x0, x0 + dx)}" y="{-f.defense_width / 2}" width="{f.defense_depth}" '
                   f'height="{f.defense_width}" fill="none" stroke="white" stroke-width="0.01"/>')
        gx = x0 if sx > 0 else x0 - f.goal_depth
        out.append(f'<rect x="{gx}" y="{-f.goal_width / 2}" width="{f.goal_depth}" height="{f.goal_width}" '
                   f'fill="#dddddd" stroke="black" stroke-width="0.02"/>')
    return out, W, H


def _polyline(points: list[tuple[float, float]], color: str, width: float, opacity: float = 1.0,
              dash: str | None = None) -> str:
    pts = " ".join(f"{x:.3f},{y:.3f}" for x, y in points)
    d = f' stroke-dasharray="{dash}"' if dash else ""
    return (f'<polyline points="{pts}" fill="none" stroke="{color}" stroke-width="{width}" '
            f'stroke-opacity="{opacity}" stroke-linejoin="round"{d}/>')


def plan_svg(plan: Plan, field: Field, result: Result | None = None, max_tree_edges: int = 20000) -> str:
    """SVG text: tree edges (ball and our robots) faint, the plan's paths bold, start and end marked."""
    scale = 80.0
    body, W, H = _field_svg(field, scale)
    if result is not None:
        tree = result.tree
        n = min(len(tree), max_tree_edges)
        segs = []
        for j in range(1, n):
            a, b = tree.ws[tree.parent[j]], tree.ws[j]
            segs.append(f"M{a.ball.x:.3f},{a.ball.y:.3f}L{b.ball.x:.3f},{b.ball.y:.3f}")
            for rid in tree.problem.ours:
                ra, rb = a.robots.get(rid), b.robots.get(rid)
                if ra and rb:
                    segs.append(f"M{ra.x:.3f},{ra.y:.3f}L{rb.x:.3f},{rb.y:.3f}")
        body.append(f'<path d="{" ".join(segs)}" fill="none" stroke="white" stroke-width="0.006" '
                    f'stroke-opacity="0.35"/>')
    names = list(plan.start_robots)
    for name in names:
        pts = [(plan.start_robots[name].x, plan.start_robots[name].y)] + [
            (s.robots[name].x, s.robots[name].y) for s in plan.steps if name in s.robots]
        team = "blue" if name.startswith("blue") else "yellow"
        color = _TEAM[team]
        body.append(_polyline(pts, color, 0.03))
        x0, y0 = pts[0]
        x1, y1 = pts[-1]
        body.append(f'<circle cx="{x0}" cy="{y0}" r="0.09" fill="none" stroke="{color}" stroke-width="0.02"/>')
        body.append(f'<circle cx="{x1}" cy="{y1}" r="0.09" fill="{color}" stroke="black" stroke-width="0.01"/>')
        body.append(f'<text x="{x1}" y="{-y1 - 0.12}" font-size="0.14" fill="white" text-anchor="middle" '
                    f'transform="scale(1,-1)">{escape(name)}</text>')
    bpts = [plan.start_ball] + [s.ball for s in plan.steps]
    body.append(_polyline(bpts, BALL, 0.025))
    body.append(f'<circle cx="{bpts[-1][0]}" cy="{bpts[-1][1]}" r="0.0215" fill="{BALL}" stroke="black" '
                f'stroke-width="0.005"/>')
    title = (f"{plan.scene}: goal `{plan.goal}` - {'solved' if plan.solved else 'NOT solved'} by {plan.planner}, "
             f"{plan.duration:.2f} s plan, {plan.stats.nodes} nodes, {plan.stats.iterations} iterations")
    px_w, px_h = W * scale, H * scale + 30
    return (f'<svg xmlns="http://www.w3.org/2000/svg" width="{px_w:.0f}" height="{px_h:.0f}" '
            f'viewBox="0 0 {px_w:.0f} {px_h:.0f}">\n'
            f'<text x="8" y="20" font-family="sans-serif" font-size="14">{escape(title)}</text>\n'
            f'<g transform="translate({px_w / 2:.1f},{30 + H * scale / 2:.1f}) scale({scale},{-scale})">\n'
            + "\n".join(body) + "\n</g>\n</svg>\n")
