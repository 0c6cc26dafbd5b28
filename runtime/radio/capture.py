"""What a `tactic run` looked like, frame by frame: the loop's ``on_frame`` hook for ``--animation`` and MCAP.

Each frame keeps the observed world at the world's own time (the vision frame's or the built-in world's `t`,
not the loop clock; the loop's frame: our robots in our colour, +x toward the opponent goal), the commands
sent, the watchdog reason, and each of our tactics' active state as the planner last committed it.
:meth:`RunCapture.doc` turns that into the trajectory document the pictures and the animation page read
(runtime.simulate.trajectory's shape), with state switches found from the state changes.
"""

from __future__ import annotations

from typing import Any

from runtime.world.types import RobotId, WorldState

from ..pictures.canvas import field_doc


def tactic_states(planner: Any) -> dict[str, str]:
    """Our tactics' active states after the last step the loop sent (robot name in the loop's colours)."""
    return {f"{rid.team}{rid.id}": st for rid, st in planner.tactic_states().items()}


class RunCapture:
    """``on_frame`` for run_loop: forwards each frame to ``recorder.frame`` and keeps it for :meth:`doc`."""

    def __init__(self, scene: Any, start: Any, planner: Any, *, recorder: Any = None, keep: bool = True,
                 field_source: Any = None) -> None:
        self.scene = scene
        self.start = start
        self.planner = planner
        self.recorder = recorder
        self.keep = keep
        self.frames: list[dict[str, Any]] = []
        self.names: dict[str, str] = {}  # robot name -> team
        self._t0: float | None = None
        self.field = start.world.field
        self.field_source = field_source  # () -> Field | None: vision geometry, when it came

    def states(self) -> dict[str, str]:
        try:
            return tactic_states(self.planner)
        except (AttributeError, IndexError, TypeError):
            return {}

    def __call__(self, rec: Any) -> None:
        if self.recorder is not None:
            self.recorder.frame(rec, self.states)
        if not self.keep or rec.world is None:
            return
        ws: WorldState = rec.world
        # the world's own time (the vision frame's, or the built-in world's), not the loop clock: speeds read from
        # the frames (the pictures' kicks) are distance over world time; the loop clock's jitter made a 5 m/s kick
        # read 4.1 m/s on an idle machine and 8-10 m/s on a loaded one
        if self._t0 is None:
            self._t0 = ws.t
        robots = {}
        for rid, r in ws.robots.items():
            name = f"{rid.team}{rid.id}"
            self.names[name] = rid.team
            robots[name] = [r.x, r.y, r.theta, r.vx, r.vy, r.w, r.has_ball]
        self.frames.append({
            "t": ws.t - self._t0,
            "ball": [ws.ball.x, ws.ball.y, ws.ball.vx, ws.ball.vy, ws.ball.z],
            "robots": robots,
            "states": self.states(),
            "commands": {f"{c.id}": [c.forward, c.left, c.angular, c.kick_speed, c.chip, c.dribbler]
                         for c in rec.commands},
            "watchdog": rec.watchdog,
        })

    def doc(self, report: Any = None) -> dict[str, Any]:
        """The run as a trajectory document (kind "run")."""
        sc = self.scene
        specs = getattr(self.start.world, "robot_specs", {})
        robots = []
        for name in sorted(self.names, key=lambda n: (self.names[n], int(n[len(self.names[n]):]))):
            team = self.names[name]
            sp = specs.get(RobotId(team, int(name[len(team):])))  # type: ignore[arg-type]
            robots.append({"name": name, "team": team, "id": int(name[len(team):]), "ours": None,
                           "behaviour": "", "radius": sp.radius if sp else 0.09})
        switches = []
        prev: dict[str, str] = {}
        for fr in self.frames:
            for name, st in fr["states"].items():
                if name in prev and prev[name] != st:
                    switches.append({"t": fr["t"], "robot": name, "tactic": "", "from": prev[name], "to": st,
                                     "why": "", "probability": 1.0})
                prev[name] = st
        duration = self.frames[-1]["t"] if self.frames else 0.0
        goal_at = getattr(report, "goal_at", None)
        skills: dict[str, dict[str, str]] = {}
        agents = self.planner.our_agents()
        if agents:
            from ..pictures.trajectory import skills_of
            from ..simulate import agent_role

            planner = self.planner
            skills = skills_of([a for a, _ in agents], lambda r: f"{planner.loop_robot(r).team}{r.id}")
            roles = {f"{planner.loop_robot(a.robot).team}{a.robot.id}": agent_role(a) for a, _ in agents}
            for r in robots:
                r["role"] = roles.get(str(r["name"]), "")
        return {
            "kind": "run", "skills": skills,
            "scene": {"name": sc.name, "file": sc.file, "line": sc.line, "division": sc.division},
            "seed": sc.seed, "seconds": duration, "duration": duration,
            "field": field_doc((self.field_source() if self.field_source else None) or self.field),
            "robots": robots, "frames": self.frames, "switches": switches,
            "goal": None if sc.goal is None else {"text": sc.goal_text, "reached_at": goal_at},
            "ending": getattr(report, "reason", ""),
        }
