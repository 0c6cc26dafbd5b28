"""Closed-loop execution beside a real-time loop (`tactic run`): the live loop's planner (:class:`LivePlanner`,
runtime.planner.live) and its problem factory (:func:`scene_problem_factory`, runtime.planner.live_problem), both
re-exported here under the names they had when they lived in this module. (The offline ``Replanner`` /
``AnytimeReplanner`` of issue 10's first steps are gone: nothing in the product used them.)"""

from .live import (
    _COLOUR_SWAP,
    LivePlanner,
    Plan,
    PlanStep,
    _Obs,
    _possession_differs,
    _state_error,
    field_differences,
    live_interpreter,
    swap_colours,
)
from .live_problem import LiveProblem, ObstacleAgent, ProblemFactory, scene_problem_factory

__all__ = ["LivePlanner", "LiveProblem", "ObstacleAgent", "Plan", "PlanStep", "ProblemFactory", "_COLOUR_SWAP", "_Obs",
           "_possession_differs", "_state_error", "field_differences", "live_interpreter", "scene_problem_factory",
           "swap_colours"]
