"""`tactic run`: vision -> world -> BK-BGT replanning -> robot commands at 60 Hz through a radio transport.

``--sim`` (the default without ``--vision``) runs the same loop against the built-in world built from the
scene, with the opponents driven by the scene's own behaviours.
"""

from __future__ import annotations

import argparse
import gc
import sys
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..world.types import RobotAction, RobotId, Team, WorldState

_OTHER: dict[str, Team] = {"blue": "yellow", "yellow": "blue"}


def register_commands(sub: Any) -> None:
    p = sub.add_parser("run", help="run a scene's tactics on robots (vision -> BK-BGT replanning -> radio)",
                       description="Closed-loop control: read the world (SSL-Vision/grSim, or the built-in "
                       "world with --sim), replan with BK-BGT every 3 frames, send commands at 60 Hz. "
                       "Exit 0 when done, 1 on errors in the files, 2 on usage errors.")
    p.add_argument("file", help="a .tactic or .scene file with the scene (and what it uses)")
    p.add_argument("--scene", help="scene name in FILE, or a path to a .scene file (default: the only scene)")
    p.add_argument("--team", choices=["blue", "yellow"], default="blue", help="our team colour (default blue)")
    p.add_argument("--vision", metavar="URL", help="vision source, e.g. udp://224.5.23.2:10020 (grSim)")
    p.add_argument("--radio", metavar="URL", help="where commands go: grsim://HOST:PORT, sslsim://HOST:PORT, "
                   "jsonl:-, file://PATH, serial://DEV (default: jsonl:- with --vision, none with --sim)")
    p.add_argument("--sim", action="store_true", help="run against the built-in world (default without --vision)")
    p.add_argument("--referee", metavar="URL", help="game-controller referee, e.g. udp://224.5.23.1:10003")
    p.add_argument("--seconds", type=float, default=None,
                   help="run length (default: the scene's duration with --sim, until Ctrl-C with --vision)")
    p.add_argument("--iterations", type=int, default=200,
                   help="BK-BGT expansions per frame, at most 60 %% of a frame in real time (default 200)")
    p.add_argument("--seed", type=int, default=None, help="random seed (default: the scene's seed)")
    p.add_argument("--goal", help="goal condition (default: the scene's goal)")
    p.add_argument("--lockstep", action="store_true",
                   help="with --sim: the simulated world waits for the planner (simulated time, no real-time "
                   "frame budget; each replan uses its whole --iterations budget)")
    p.add_argument("--status", action="store_true", help="always print the status line (default: on a terminal)")
    p.set_defaults(func=cmd_run)


class _SceneSimSource:
    """The built-in world as a vision source, seen with our robots in ``team``'s colour.

    Our robots execute the commands the loop sends (``actuate``); the opponents run the scene's own
    behaviours (the exec scene's controller), as in :func:`runtime.planner.closed_loop.run_closed_loop`.
    """

    def __init__(self, problem: Any, team: str, ours_internal: str, seed: int, dt: float = 1 / 60) -> None:
        self.problem = problem
        self.world = problem.world
        self.team = team
        self.ours_internal = ours_internal
        self.dt = dt
        self.rng = np.random.default_rng(seed)
        self.ours = set(problem.ours)
        self.ctrl = problem.controller.initial(self.world.state(), self.rng)
        self._pending: dict[RobotId, RobotAction] = {}
        self._started = False
        self._last: float | None = None
        self.steps = 0
        self.reached = False
        self.reached_at: float | None = None

    def poll(self, now: float) -> WorldState | None:
        if self._started:
            ws = self.world.state()
            acts, self.ctrl, _, _ = self.problem.controller.act(ws, self.ctrl, self.rng)
            actions = {rid: a for rid, a in acts.items() if rid not in self.ours}
            actions.update(self._pending)
            self.world.step(actions, self.dt)
            self.steps += 1
        self._started = True
        self._pending = {}
        self._last = now
        ws = self.world.state()
        if not self.reached and self.problem.reached(ws):
            self.reached, self.reached_at = True, ws.t
        return _swap(ws) if self.team != self.ours_internal else ws

    def last_update(self) -> float | None:
        return self._last

    def actuate(self, commands: Sequence[Any], team: str) -> None:
        internal: Team = _OTHER[_OTHER[self.ours_internal]] if team == self.team else _OTHER[self.ours_internal]
        for c in commands:
            self._pending[RobotId(internal, c.id)] = c.to_action()


def _swap(ws: WorldState) -> WorldState:
    return WorldState(ws.t, ws.ball, {RobotId(_OTHER[r.team], r.id): s for r, s in ws.robots.items()})


class _TeamView:
    """The replanner (whose world has our robots in ``internal``'s colour) seen from ``team``."""

    def __init__(self, replanner: Any, team: str, internal: str) -> None:
        self.replanner, self.swap = replanner, team != internal

    def __call__(self, ws: WorldState) -> dict[RobotId, RobotAction]:
        if not self.swap:
            return self.replanner(ws)  # type: ignore[no-any-return]
        acts = self.replanner(_swap(ws))
        return {RobotId(_OTHER[r.team], r.id): a for r, a in acts.items()}

    def status(self) -> str:
        return self.replanner.status()  # type: ignore[no-any-return]


class _NullTransport:
    """--sim without --radio: the commands go to the built-in world only."""

    name = "none"

    def __init__(self) -> None:
        from .transport import TransportStats

        self.stats = TransportStats()

    def send(self, commands: Sequence[Any], team: str) -> None:
        pass

    def poll_feedback(self) -> Any:
        from .transport import Feedback

        return Feedback()

    def close(self) -> None:
        pass


def cmd_run(args: argparse.Namespace) -> int:
    from tactic_dsl.cli import UsageError, UserFileError
    from tactic_dsl.compiler import compile_condition

    from ..evaluate import EvaluationError
    from ..planner import Budget, Problem
    from ..planner.cli import goal_option, load_scene
    from ..planner.closed_loop import AnytimeReplanner
    from ..planner.planners import BGTPlanner
    from ..scene import OURS, SceneError, build_scene
    from . import open_referee, open_transport, open_vision_source, run_loop
    from .udp import UdpUrlError
    from .url import RadioUrlError

    if args.iterations < 1:
        raise UsageError("--iterations must be at least 1")
    if args.seconds is not None and args.seconds <= 0:
        raise UsageError("--seconds must be positive")
    if args.sim and args.vision:
        raise UsageError("--sim and --vision exclude each other")
    sim = args.vision is None
    team = args.team
    # URLs first: a bad URL is a usage error before any compiling
    transport: Any = None
    source: Any = None
    referee: Any = None
    try:
        if args.radio is not None or not sim:
            transport = open_transport(args.radio or "jsonl:-", team)
        if args.vision:
            source = open_vision_source(args.vision, team)
        if args.referee:
            referee = open_referee(args.referee)
    except (RadioUrlError, UdpUrlError, ValueError) as e:
        _close(transport, source, referee)
        raise UsageError(str(e)) from None
    except OSError as e:
        _close(transport, source, referee)
        raise UsageError(f"cannot open: {e}") from None
    try:
        scene, lib = load_scene(args.file, args.scene)
        goal, goal_text = goal_option(args.goal)
        has_goal = goal is not None or scene.goal is not None
        if not has_goal:  # nothing to reach: plan to keep executing the tactics
            goal, goal_text = compile_condition("false", where="--goal"), "none"
        seed = scene.seed if args.seed is None else args.seed
        try:
            plan_problem = Problem.from_scene(build_scene(scene, lib), goal, goal_text)
            exec_problem = Problem.from_scene(build_scene(scene, lib), goal, goal_text) if sim else None
        except (SceneError, EvaluationError, ValueError) as e:
            raise UserFileError(str(e)) from None
        if args.lockstep and not sim:
            raise UsageError("--lockstep needs the built-in world (--sim)")
        per_frame = Budget(iterations=args.iterations, seconds=None if args.lockstep else 0.6 / 60)
        replanner = AnytimeReplanner(plan_problem, BGTPlanner(), per_frame, seed=seed)
        controller = _TeamView(replanner, team, OURS)
        if sim:
            source = _SceneSimSource(exec_problem, team, OURS, seed, dt=plan_problem.dt)
            if transport is None:
                transport = _NullTransport()
        seconds = args.seconds if args.seconds is not None else (scene.duration if sim else None)
        robot_ids = [r.id for r in plan_problem.ours]
        timing: dict[str, Any] = {}
        if args.lockstep:  # a virtual clock: sleeping advances it, planning takes no simulated time
            virtual = [0.0]

            def _sleep(d: float) -> None:
                virtual[0] += max(0.0, d)

            timing = {"clock": lambda: virtual[0], "sleep": _sleep, "threaded": False}
        # The search tree holds tens of thousands of small objects; full cyclic-GC passes over them would
        # stall frames. It has no reference cycles worth collecting mid-run: collect young objects only.
        gc_thresholds = gc.get_threshold()
        gc.freeze()
        gc.set_threshold(gc_thresholds[0], 1000, 1000)
        try:
            report = run_loop(source, controller, transport, team=team, referee=referee,
                              threaded=timing.pop("threaded", True), duration=seconds, robot_ids=robot_ids,
                              status=True if args.status else None, install_signal_handlers=True, **timing)
        except EvaluationError as e:
            raise UserFileError(f"scene `{scene.name}`: {e}") from None
        finally:
            gc.set_threshold(*gc_thresholds)
            gc.unfreeze()
    finally:
        _close(transport, source, referee)
    print(f"{scene.name}: {report.summary()}", file=sys.stderr)
    line = (f"{scene.name}: {report.frames} frames, {replanner.replans} replans ({replanner.solved_replans} "
            f"solved), planning {replanner.planning_time:.2f} s, watchdog stop frames {report.stop_frames}")
    if sim and has_goal:
        src = source
        line += (f"; goal reached at {src.reached_at:.2f} s" if src.reached else "; goal NOT reached")
    print(line)
    if report.last_error:
        print(f"  last controller error: {report.last_error}", file=sys.stderr)
    return 0


def _close(*things: Any) -> None:
    for t in things:
        close = getattr(t, "close", None)
        if close is not None:
            try:
                close()
            except OSError:
                pass
