"""Planning over tactics: BK-BGT and BK-RRT in the pymunk world.

    from runtime.planner import Problem, Budget, BGTPlanner, extract
    problem = Problem.from_scene(build_scene(scene, library))
    result = BGTPlanner().solve(problem, Budget(iterations=5000), seed=1)
    plan = extract(problem, result)           # versioned JSON: plan.model_dump_json()
"""

from .plan import Plan, extract, load_plan, replay
from .planners import (
           PLANNERS,
           BGTPlanner,
           Planner,
           PlannerBase,
           Result,
           RRTPlanner,
           Stats,
           make_planner,
           register_planner,
)
from .problem import DT, Budget, Problem, Rules, Termination, Validity
from .tree import Tree

__all__ = ["Problem", "Budget", "Rules", "Validity", "Termination", "DT", "Tree", "Planner", "BGTPlanner",
           "RRTPlanner", "PlannerBase", "PLANNERS", "make_planner",
           "register_planner", "Result", "Stats", "Plan", "extract", "load_plan", "replay"]
