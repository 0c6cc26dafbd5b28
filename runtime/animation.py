"""One animation page for `tactic sim`, `tactic plan` and `tactic run` (``--animation out.html``).

Every command hands in a trajectory document (runtime.simulate.trajectory's shape: field, robots, frames with
the ball, robot poses and tactic states, state switches); the page is runtime.sim_picture's.
"""

from __future__ import annotations

from typing import Any

from .sim_picture import trajectory_html


def animation_html(doc: dict[str, Any]) -> str:
    """The self-contained animation page of a run, plan or simulation document."""
    return trajectory_html(doc)
