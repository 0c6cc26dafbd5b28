"""Picture of a plan: the field, the search tree faint, the plan bold (robot and ball paths), as SVG."""

from __future__ import annotations

from ..sim_picture import BALL_COLOUR, TEAM_COLOURS, Canvas, esc, polyline, robot_body
from ..world.field import Field
from .plan import Plan
from .planners import Result


def plan_svg(plan: Plan, field: Field, result: Result | None = None, max_tree_edges: int = 20000) -> str:
    """SVG text: tree edges (ball and our robots) faint, the plan's paths bold, start and end poses."""
    c = Canvas(field)
    c.field()
    if result is not None:
        tree = result.tree
        segs = []
        for j in range(1, min(len(tree), max_tree_edges)):
            a, b = tree.ws[tree.parent[j]], tree.ws[j]
            pairs = [((a.ball.x, a.ball.y), (b.ball.x, b.ball.y))]
            for rid in tree.problem.ours:
                ra, rb = a.robots.get(rid), b.robots.get(rid)
                if ra and rb:
                    pairs.append(((ra.x, ra.y), (rb.x, rb.y)))
            for (x0, y0), (x1, y1) in pairs:
                (p, q), (r, s) = c.px(x0, y0), c.px(x1, y1)
                segs.append(f"M{p:.1f},{q:.1f}L{r:.1f},{s:.1f}")
        c.add(f'<path d="{" ".join(segs)}" fill="none" stroke="white" stroke-width="1" stroke-opacity="0.3"/>')
    for name, start in plan.start_robots.items():
        team = "blue" if name.startswith("blue") else "yellow"
        colour = TEAM_COLOURS[team]
        pts = [(start.x, start.y)] + [(s.robots[name].x, s.robots[name].y) for s in plan.steps if name in s.robots]
        c.add(polyline([c.px(x, y) for x, y in pts], colour, 3.5, 0.95))
        c.add(robot_body(c, start.x, start.y, start.theta, 0.09, colour, name, hollow=True))
        end = plan.steps[-1].robots.get(name, start) if plan.steps else start
        c.add(robot_body(c, end.x, end.y, end.theta, 0.09, colour, name.replace("blue", "b").replace("yellow", "y")))
    ball = [plan.start_ball] + [s.ball for s in plan.steps]
    c.add(polyline([c.px(x, y) for x, y in ball], BALL_COLOUR, 3, 0.95))
    bx, by = c.px(*ball[-1])
    c.add(f'<circle cx="{bx:.1f}" cy="{by:.1f}" r="4" fill="{BALL_COLOUR}" stroke="black" stroke-width="1"/>')
    lines = [f"{plan.scene}: goal `{plan.goal}` - {'solved' if plan.solved else 'NOT solved (best node)'} by "
             f"{plan.planner}, seed {plan.seed}",
             f"plan {plan.duration:.2f} s, {plan.stats.nodes} nodes, {plan.stats.iterations} iterations, "
             f"{plan.stats.elapsed:.2f} s of search; faint: the tree (ball and our robots), bold: the plan"]
    body = [f'<text x="6" y="{c.h + 18 + 17 * k:.0f}" fill="black">{esc(t)}</text>' for k, t in enumerate(lines)]
    return c.svg(17 * len(lines) + 10, body, ' style="background:white"')
