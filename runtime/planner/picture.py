"""Picture of a plan: the field, the search tree faint, the plan drawn as a run (runtime.sim_picture): robot
and ball paths with arrows and 1 s ticks, the plan's events numbered in order (kicks, passes, saves, the goal,
tactic state changes) with their list beside the field, and the per-robot timeline of states and skills."""

from __future__ import annotations

from typing import Any

from ..picture_events import plan_doc
from ..sim_picture import Canvas, trajectory_svg
from ..world.field import Field
from .plan import Plan
from .planners import Result


def plan_document(plan: Plan, field: Field) -> dict[str, Any]:
    """The plan as a trajectory document with its search summary as notes (the picture's and animation's)."""
    doc = plan_doc(plan, field)
    doc["notes"] = [f"goal `{plan.goal}` - {'solved' if plan.solved else 'NOT solved (best node)'} by {plan.planner}; "
                    f"{plan.stats.nodes} nodes, {plan.stats.iterations} iterations, {plan.stats.elapsed:.2f} s of "
                    "search; faint white: the search tree (ball and our robots)"]
    return doc


def plan_svg(plan: Plan, field: Field, result: Result | None = None, max_tree_edges: int = 20000) -> str:
    """SVG text: tree edges (ball and our robots) faint under the plan drawn as a run."""
    tree_svg: list[str] = []
    if result is not None:
        c = Canvas(field)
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
        tree_svg.append(f'<path class="tree" d="{" ".join(segs)}" fill="none" stroke="white" stroke-width="1" '
                        'stroke-opacity="0.25"/>')
    return trajectory_svg(plan_document(plan, field), underlay=tree_svg)
