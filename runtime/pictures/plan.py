"""Picture of a plan: the plan as a trajectory document (:func:`plan_doc`: its steps as frames, the tactic
states and skills, the state changes as switches), drawn as a run (runtime.pictures.trajectory) with the search
tree faint under it: robot and ball paths with arrows and 1 s ticks, the plan's events numbered in order (kicks,
passes, saves, the goal, tactic state changes) with their list beside the field, and the per-robot timeline."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from ..world.field import Field
from .canvas import Canvas, field_doc
from .trajectory import trajectory_svg

if TYPE_CHECKING:
    from ..planner.plan import Plan
    from ..planner.planners import Result

def plan_doc(plan: Any, field: Any, radius: float = 0.09, ball_radius: float = 0.0215) -> dict[str, Any]:
    """A plan (runtime.planner.plan.Plan) as a trajectory document: its steps as frames, the tactic state and
    skill of each command, the state changes as switches."""
    names = list(plan.start_robots)
    t0 = plan.start_time
    frames: list[dict[str, Any]] = [{"t": 0.0, "ball": [plan.start_ball[0], plan.start_ball[1], 0.0, 0.0, 0.0],
               "robots": {n: [p.x, p.y, p.theta, 0.0, 0.0, 0.0, False] for n, p in plan.start_robots.items()},
               "states": {}}]
    skills: dict[str, dict[str, str]] = {}
    for s in plan.steps:
        states = {}
        for n, c in s.commands.items():
            if c.state:
                states[n] = c.state
                if c.skill:
                    skills.setdefault(n, {})[c.state] = c.skill
        frames[-1]["states"] = states or frames[-1]["states"]
        frames.append({"t": s.t - t0 + plan.dt, "ball": [s.ball[0], s.ball[1], 0.0, 0.0, 0.0],
                       "robots": {n: [p.x, p.y, p.theta, 0.0, 0.0, 0.0, False] for n, p in s.robots.items()},
                       "states": states})
    switches = []
    prev: dict[str, str] = {}
    for fr in frames:
        for n, st in fr["states"].items():
            if n in prev and prev[n] != st:
                switches.append({"t": fr["t"], "robot": n, "tactic": "", "from": prev[n], "to": st, "why": "",
                                 "probability": 1.0})
            prev[n] = st
    robots = [{"name": n, "team": "blue" if n.startswith("blue") else "yellow",
               "id": int(n.lstrip("abcdefghijklmnopqrstuvwxyz")), "ours": n.startswith("blue"), "behaviour": "",
               "radius": radius} for n in names]
    return {"kind": "plan", "scene": {"name": plan.scene, "file": "", "line": 0}, "seed": plan.seed,
            "seconds": plan.duration, "duration": plan.duration, "field": field_doc(field, ball_radius),
            "robots": robots, "frames": frames, "switches": switches, "skills": skills,
            "goal": {"text": plan.goal, "reached_at": plan.duration if plan.solved else None},
            "planner": plan.planner, "solved": plan.solved}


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
