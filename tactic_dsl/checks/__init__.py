"""Check passes over the syntax tree, each a plain function; together they produce the compiled model.

Order (see ``compiler.compile_loaded``): collect names -> check and lower skills, tactics, plays,
scenes -> graph checks on the lowered tactics. Every pass appends to the same Diagnostics and goes on.

One module per construct: ``use`` (namespaces across files), ``skill``, ``tactic``, ``play``, ``playbook``,
``scene``, ``spec`` (robot specs and the geometry); ``machine`` holds what tactics and plays share (clauses, memory),
``common`` what every construct shares (parameters, distributions, arguments, ranges, constants).
"""

from __future__ import annotations

from .common import MAGNITUDES, in_range
from .play import check_play
from .playbook import check_playbook
from .scene import check_scene, check_scene_robots
from .skill import check_skill_defs
from .spec import Geometry
from .tactic import check_tactic
from .use import Symbols, collect_names

__all__ = ["MAGNITUDES", "Geometry", "Symbols", "check_play", "check_playbook", "check_scene", "check_scene_robots",
           "check_skill_defs", "check_tactic", "collect_names", "in_range"]
