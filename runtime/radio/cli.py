"""`tactic run`: vision -> world -> BK-BGT replanning -> robot commands at 60 Hz through a radio transport.

``--sim`` (the default without ``--vision``) runs the same loop against the built-in world built from the
scene, with the opponents driven by the scene's own behaviours.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..world.types import RobotAction, RobotId, Team, WorldState

_OTHER: dict[str, Team] = {"blue": "yellow", "yellow": "blue"}


EXIT_CODES_HELP = """exit codes:
  0    the goal (or every tactic's success state) was reached; the run ends there unless --keep-running
       (also: --seconds ran out for a scene without a goal, or --keep-running ran to its end)
  1    --seconds ran out without reaching the goal; or errors in the files
  2    usage errors
  3    no vision: no packet within --wait-vision seconds, or vision stopped for --vision-lost seconds
       during the run (the simulator or SSL-Vision died)
  4    the controller (planner) kept failing
  5    --place: vision did not confirm the placement in time
  6    --record-required: a --record file could not be written (full disk...)
  130  interrupted (Ctrl-C, SIGINT)
  143  terminated (SIGTERM)
Every ending says why in its last line."""


def register_commands(sub: Any) -> None:
    p = sub.add_parser("run", help="run a scene's tactics on robots (vision -> BK-BGT replanning -> radio)",
                       description="Closed-loop control: read the world (SSL-Vision/grSim, or the built-in "
                       "world with --sim), search BK-BGT beside the loop, send commands at 60 Hz. "
                       "Robots the scene lacks are obstacles; the field comes from vision geometry.",
                       epilog=EXIT_CODES_HELP, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("file", help="a .tactic or .scene file with the scene (and what it uses)")
    p.add_argument("--scene", help="scene name in FILE, or a path to a .scene file (default: the only scene)")
    p.add_argument("--team", choices=["blue", "yellow"], default="blue", help="our team colour (default blue)")
    p.add_argument("--side", choices=["auto", "positive", "negative"], default="auto",
                   help="which way we attack in SSL-Vision coordinates: positive = toward +x; auto (default) "
                   "follows the referee's blue_team_on_positive_half, else positive (as the scene is written)")
    p.add_argument("--vision", metavar="URL", help="vision source, e.g. udp://224.5.23.2:10020 (grSim), or "
                   "log://FILE to replay an SSL log's vision and referee (docs/recording.md)")
    p.add_argument("--speed", metavar="X", help="with --vision log://: replay at X times real time (default 1) or "
                   "`max` (a virtual clock: as fast as the loop runs, each search cycle with its whole --iterations)")
    p.add_argument("--record", metavar="FILE", action="append", default=[],
                   help="record what the run received and sent: FILE.log[.gz] an SSL log, FILE.mcap an MCAP file "
                   "with the plan, tactic states and commands too (repeatable; docs/recording.md)")
    p.add_argument("--animation", metavar="FILE", help="write an animation of the run (.html)")
    p.add_argument("--radio", metavar="URL", help="where commands go: grsim://HOST:PORT, sslsim://HOST:PORT, "
                   "jsonl:-, file://PATH, serial://DEV (default: jsonl:- with --vision, none with --sim)")
    p.add_argument("--sim", action="store_true", help="run against the built-in world (default without --vision)")
    p.add_argument("--publish-vision", metavar="URL", help="with --sim: send the built-in world as SSL-Vision "
                   "packets to URL (e.g. udp://224.5.23.2:10006), so that vision clients and log recorders see it")
    p.add_argument("--place", action="store_true",
                   help="with --vision and a grsim:// or sslsim:// radio: put the scene's start into the "
                   "simulator first (other robots off the field) and wait until vision shows it")
    p.add_argument("--place-timeout", type=_positive("--place-timeout"), default=4.0, metavar="S",
                   help="--place: exit 5 when vision has not shown the placement after S seconds (default 4)")
    p.add_argument("--referee", metavar="URL", help="game-controller referee, e.g. udp://224.5.23.1:10003")
    p.add_argument("--format", choices=["text", "json"], default="text",
                   help="the end report: text lines, or one JSON object on stdout (the loop's report with the game "
                   "states, commits and the referee guard's corrections by rule; the planner's counters)")
    p.add_argument("--goalkeeper", type=int, default=None, metavar="N",
                   help="our goalkeeper's shirt number (the keeper role and the defense-area exemption), whatever "
                   "the referee's TeamInfo says (default: the referee's, else the scene's `goalkeeper N`)")
    p.add_argument("--seconds", type=_positive("--seconds"), default=None,
                   help="run length (default: the scene's duration with --sim, until the goal or Ctrl-C "
                   "with --vision)")
    p.add_argument("--keep-running", action="store_true",
                   help="do not end the run when the goal is reached (run to --seconds or Ctrl-C)")
    p.add_argument("--wait-vision", type=_positive("--wait-vision"), default=5.0, metavar="S",
                   help="exit 3 when no vision frame arrived within S seconds (default 5)")
    p.add_argument("--vision-timeout", type=_positive("--vision-timeout"), default=0.07, metavar="S",
                   help="stop every robot when vision is silent for S seconds (default 0.07: stopped "
                   "within 100 ms)")
    p.add_argument("--vision-lost", type=_positive("--vision-lost", inf=True), default=1.0, metavar="S",
                   help="end the run (exit 3) when vision that had come is silent for S seconds: the simulator "
                   "or SSL-Vision died (default 1; `inf`: only stop the robots and wait)")
    p.add_argument("--record-required", action="store_true",
                   help="end the run (exit 6) when a --record file cannot be written; by default recording "
                   "stops with one line and the run goes on")
    p.add_argument("--iterations", type=int, default=200,
                   help="BK-BGT expansions per search cycle (a cycle takes at most one frame of time; default 200)")
    p.add_argument("--search", choices=("continuous", "per-frame"), default="continuous",
                   help="threaded search: `continuous` (default) runs cycle after cycle on the newest frame while no "
                   "goal node is known; `per-frame` runs one cycle per frame and leaves the CPU to others between "
                   "frames (a simulator on the same cores)")
    p.add_argument("--seed", type=int, default=None, help="random seed (default: the scene's seed)")
    p.add_argument("--goal", help="goal condition (default: the scene's goal)")
    p.add_argument("--lockstep", action="store_true",
                   help="with --sim: the simulated world waits for the planner (simulated time, no real-time "
                   "frame budget; each search cycle uses its whole --iterations budget)")
    p.add_argument("--status", action="store_true", help="always print the status line (default: on a terminal)")
    p.add_argument("--spec", metavar="FILE", help="spec file (docs/calibration.md, e.g. from `tactic calibrate`) for "
                   "the planner's world and --sim's world, instead of the scene's own `spec \"FILE\"`")
    p.add_argument("--no-predict", action="store_true", help="plan from the observed world, not from it predicted "
                   "forward by the spec's vision + command delay")
    p.set_defaults(func=cmd_run)


def _positive(option: str, inf: bool = False) -> Any:
    """An argparse type: a positive finite number of seconds (``inf`` too if allowed), naming ``option``."""

    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            v = math.nan
        if not (v > 0 and (math.isfinite(v) or (inf and v == math.inf))):
            raise argparse.ArgumentTypeError(f"{option} takes a positive number of seconds"
                                              f"{' or inf' if inf else ''}, not `{text}`")
        return v

    parse.__name__ = option
    return parse


class _SceneSimSource:
    """The built-in world as a vision source, seen with our robots in ``team``'s colour.

    Our robots execute the commands the loop sends (``actuate``); the opponents run the scene's own
    behaviours (the exec scene's controller).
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
        problem.prepare(self.world.state(), self.ctrl)  # its tactics compiled now, not in the loop's first frame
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
    return WorldState(ws.t, ws.ball, {RobotId(_OTHER[r.team], r.id): s for r, s in ws.robots.items()}, ws.game)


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


# the planner's work per frame in the loop's thread (following the plan, the reactive tactics; its search runs
# in its own thread): a frame whose step took longer than one period sends stops instead of what it computed
# (it was 0.25 s), and a frame that starts more than four periods after the previous one stops the robots
LOOP_WORK_BOUND = 1 / 60

_EXIT = {"goal": 0, "duration": 1, "max-frames": 1, "stopped": 1, "no-vision": 3, "vision-lost": 3,
         "controller-error": 4,
         "interrupted": 130, "terminated": 143}


@dataclass
class _Run:
    """One `tactic run`: the checked options and what the steps of :func:`cmd_run` open and build."""

    args: argparse.Namespace
    sim: bool
    replay: str | None
    speed: float | None
    lockstep: bool
    team: Team
    attack: bool | None
    transport: Any = None
    source: Any = None
    referee: Any = None
    player: Any = None
    planner: Any = None
    controller: Any = None
    recorder: Any = None
    capture: Any = None
    scene: Any = None
    start: Any = None
    plan_problem: Any = None
    has_goal: bool = False
    timing: dict[str, Any] = field(default_factory=dict)


def cmd_run(args: argparse.Namespace) -> int:
    """`tactic run`: check the options, open the radio and vision, build the planner, run the loop, report."""
    from tactic_dsl.cli import UserFileError

    from ..planner.live import live_interpreter
    from ..stp.closures import EvaluationError
    from . import run_loop

    run = _check_options(args)
    _open_io(run)  # URLs first: a bad URL is a usage error before any compiling
    try:
        _build_planner(run)
        if args.place:
            code = _place(args, run.source, run.transport, run.start.world.state(), run.team, run.attack)
            if code:
                return code
        run.timing = _timing(run)
        _hook_recording(run)
        try:
            with live_interpreter():
                report = run_loop(run.source, run.controller, run.transport, **_loop_options(run))
        except EvaluationError as e:
            raise UserFileError(f"scene `{run.scene.name}`: {e}") from None
    finally:
        if run.planner is not None:
            run.planner.close()
        _close(run.transport, run.source, run.referee)
        if run.recorder is not None:
            run.recorder.close()
    _write_animation(run, report)
    _print_summaries(run, report)
    code, why = _ending(run, report)
    if report.last_error and code not in (0,):
        _say(f"  last error: {report.last_error}", sys.stderr)
    if args.format == "json":
        _say(json.dumps(_json_report(run, report, code, why), sort_keys=True), sys.stdout)
    else:
        _say(f"{run.scene.name}: {why} (exit {code})", sys.stdout)
    _exit_quickly()
    return code


def _exit_quickly() -> None:
    """In the `tactic` process itself (not when called in-process, e.g. by tests): the run is over and said, so
    the interpreter's final garbage collection of the planner's objects is skipped (gc.freeze): it took 1 s of
    the 2 s a run may take to end after its simulator died."""
    import gc

    argv0 = Path(sys.argv[0]) if sys.argv and sys.argv[0] else Path()
    if argv0.name == "tactic" or (argv0.name == "__main__.py" and argv0.parent.name == "tactic_dsl"):
        gc.freeze()


def _say(text: str, stream: Any) -> None:
    """Print a line; a closed pipe (``tactic run ... | head``) must not change the exit code or end the run:
    the stream's descriptor then points at /dev/null (so neither this nor the interpreter's last flush fails)."""
    try:
        print(text, file=stream, flush=True)
    except (OSError, ValueError):
        try:
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, stream.fileno())
            os.close(devnull)
        except (OSError, ValueError, AttributeError):
            pass


def _check_options(args: argparse.Namespace) -> _Run:
    """Usage errors (exit 2) before anything is opened: ranges, combinations, the log path and --speed."""
    from tactic_dsl.cli import UsageError

    from ..core import CoreError, resolve
    from .recording import check_record_paths, log_path, parse_speed
    from .url import parse_radio_url

    try:  # $TACTIC_CORE (or --core) naming a core this install cannot run: say so, before anything is built
        resolve(None)
    except CoreError as e:
        raise UsageError(str(e)) from None
    if args.iterations < 1:
        raise UsageError("--iterations must be at least 1")
    if args.goalkeeper is not None and not 0 <= args.goalkeeper <= 15:
        raise UsageError(f"--goalkeeper {args.goalkeeper}: a shirt number is 0 to 15")
    if args.seconds is not None and args.seconds <= 0:
        raise UsageError("--seconds must be positive")
    if args.wait_vision <= 0 or args.vision_timeout <= 0:
        raise UsageError("--wait-vision and --vision-timeout must be positive")
    if args.sim and args.vision:
        raise UsageError("--sim and --vision exclude each other")
    sim = args.vision is None
    if args.lockstep and not sim:
        raise UsageError("--lockstep needs the built-in world (--sim)")
    if getattr(args, "publish_vision", None) and not sim:
        raise UsageError("--publish-vision sends the built-in world: it goes with --sim, not --vision")
    try:
        replay = log_path(args.vision) if args.vision else None
        speed = parse_speed(args.speed)
        check_record_paths(args.record)
    except ValueError as e:
        raise UsageError(str(e)) from None
    if args.speed is not None and replay is None:
        raise UsageError("--speed goes with --vision log://FILE")
    if replay is not None and args.referee:
        raise UsageError("--vision log:// replays the log's referee messages too: leave out --referee")
    if args.animation and not args.animation.lower().endswith((".html", ".htm")):
        raise UsageError(f"--animation writes .html files, not `{args.animation}`")
    lockstep = args.lockstep or (replay is not None and speed is None)
    if args.place and (sim or args.radio is None or parse_radio_url(args.radio).kind not in ("grsim", "sslsim")):
        raise UsageError("--place needs --vision and a simulator radio (--radio grsim://... or sslsim://...)")
    attack: bool | None = {"auto": None, "positive": True, "negative": False}[args.side]
    return _Run(args, sim=sim, replay=replay, speed=speed, lockstep=lockstep, team=args.team, attack=attack)


def _open_io(run: _Run) -> None:
    """Open the radio, the vision source (or the log replay) and the referee; a bad URL is a usage error."""
    from tactic_dsl.cli import UsageError, UserFileError

    from . import open_referee, open_vision_source
    from .recording import open_log_replay
    from .ssllog import SslLogError
    from .udp import UdpUrlError
    from .url import RadioUrlError

    args = run.args
    try:
        if args.radio is not None or not run.sim:
            run.transport = _open_radio(args.radio or "jsonl:-", run.team)
        if run.replay is not None:
            run.player = open_log_replay(args.vision, run.team, run.speed, run.attack)
            run.source, run.referee = run.player.source(), run.player.referee()
        elif args.vision:
            run.source = open_vision_source(args.vision, run.team, attack_positive_x=run.attack)
        if args.referee:
            run.referee = open_referee(args.referee)
        elif args.vision and run.replay is None:
            print("warning: --vision without --referee: no game controller is heard, so the referee's HALT and "
                  "STOP are not obeyed (add --referee udp://224.5.23.1:10003 at a match)", file=sys.stderr)
    except SslLogError as e:
        _close(run.transport, run.source, run.referee)
        raise UserFileError(str(e)) from None
    except (RadioUrlError, UdpUrlError, ValueError) as e:
        _close(run.transport, run.source, run.referee)
        raise UsageError(str(e)) from None
    except OSError as e:
        _close(run.transport, run.source, run.referee)
        raise UsageError(f"cannot open: {e}") from None


def _build_planner(run: _Run) -> None:
    """Load the scene (and --spec, --goal), build the live planner (with latency compensation) and, with
    --sim, the built-in world as the source."""
    from tactic_dsl.cli import UsageError, UserFileError
    from tactic_dsl.compiler import compile_condition

    from ..planner import Budget, Problem
    from ..planner.cli import goal_option, load_scene
    from ..planner.live import LivePlanner
    from ..planner.live_problem import scene_problem_factory
    from ..planner.planners import BGTPlanner
    from ..scene import OURS, SceneError, build_scene
    from ..stp.closures import EvaluationError
    from ..world.field import Field
    from ..world.spec import RobotSpec
    from .vision import hold_reach

    args = run.args
    scene, lib = load_scene(args.file, args.scene)
    if args.spec:  # issue 16: a calibrated spec replaces the scene's own
        from ..world.spec import SpecFileError, load_spec_file

        try:
            load_spec_file(args.spec)
        except SpecFileError as e:
            raise UserFileError(str(e)) from None
        scene = scene.model_copy(update={"spec_file": os.path.abspath(args.spec)})
    run.scene = scene
    goal, goal_text = goal_option(args.goal)
    run.has_goal = goal is not None or scene.goal is not None
    if not run.has_goal:  # nothing to reach: plan to keep executing the tactics
        goal, goal_text = compile_condition("false", where="--goal"), "none"
    seed = scene.seed if args.seed is None else args.seed
    try:
        start = build_scene(scene, lib)
        plan_problem = Problem.from_scene(start, goal, goal_text)
        exec_problem = Problem.from_scene(build_scene(scene, lib), goal, goal_text) if run.sim else None
        spec = RobotSpec.build(**scene.spec) if scene.spec else RobotSpec()
    except (SceneError, EvaluationError, ValueError) as e:
        raise UserFileError(str(e)) from None
    run.start, run.plan_problem = start, plan_problem
    field_source = None
    if run.source is not None:
        tracker = run.source.tracker
        tracker.hold_forward = hold_reach(spec)
        field_source = lambda: tracker.field if tracker.geometry_received else None  # noqa: E731
    budget = Budget(iterations=args.iterations, seconds=None if run.lockstep else 1 / 60)
    run.planner = LivePlanner(scene_problem_factory(scene, lib, goal, goal_text or "goal"), BGTPlanner(), budget,
                              seed=seed, team=run.team, field=Field.division(scene.division),
                              field_source=field_source, threaded=not run.lockstep,
                              scene_ids=start.world.robot_ids,
                              notify=lambda m: _say(f"note: {m}", sys.stderr),
                              continuous=getattr(args, "search", "continuous") == "continuous")
    run.controller = run.planner
    ws_spec = start.world_spec
    if ws_spec is not None and ws_spec.total_delay > 0 and not args.no_predict:  # issue 16: latency
        from ..calibrate.latency import LatencyCompensator

        run.controller = LatencyCompensator(run.planner, ws_spec, Field.division(scene.division), dt=plan_problem.dt)
    if run.sim:
        run.source = _SceneSimSource(exec_problem, run.team, OURS, seed, dt=plan_problem.dt)
        if run.transport is None:
            run.transport = _NullTransport()
        if getattr(args, "publish_vision", None):
            from .publish import PublishingSimSource, VisionPublisher
            from .udp import UdpUrlError

            try:
                publisher = VisionPublisher(args.publish_vision)
            except (UdpUrlError, ValueError) as e:
                raise UsageError(f"--publish-vision: {e}") from None
            run.source = PublishingSimSource(run.source, publisher, start.world.field)


def _timing(run: _Run) -> dict[str, Any]:
    """The loop's clock: the log's virtual clock (--speed max), a virtual one (--lockstep), else real time."""
    if run.player is not None and run.lockstep:  # --speed max: the log's virtual clock
        return {"clock": run.player.clock, "sleep": run.player.sleep, "timer": time.perf_counter}
    if run.args.lockstep:  # a virtual clock: sleeping advances it, planning takes no simulated time
        virtual = [0.0]

        def _sleep(d: float) -> None:
            virtual[0] += max(0.0, d)

        return {"clock": lambda: virtual[0], "sleep": _sleep, "timer": time.perf_counter}
    return {}


def _hook_recording(run: _Run) -> None:
    """--record / --animation: the recorder wraps source, referee and transport; its records carry the
    loop's clock (the log's times when a replay is recorded again, simulated time in lockstep)."""
    run.recorder, run.capture = _recording(run.args, run.scene, run.start, run.source, run.referee, run.transport,
                                           run.sim, run.planner)
    recorder = run.recorder
    if recorder is None:
        return
    from .recording import wrap

    run.source, run.referee, run.transport = wrap(recorder, run.source, run.referee, run.transport, sim=run.sim,
                                                  field=run.start.world.field)
    player = run.player
    if player is not None:  # a replay recorded again: its messages, stamped with the log's times
        player.recorder = recorder
        recorder.clock = lambda: player._last_ts
    elif "clock" in run.timing:  # lockstep: records carry the simulated time
        base, virtual_clock = time.time_ns(), run.timing["clock"]
        recorder.clock = lambda: base + int(virtual_clock() * 1e9)


def _loop_options(run: _Run) -> dict[str, Any]:
    """run_loop's keyword arguments for this run."""
    args, sim, player = run.args, run.sim, run.player
    seconds = args.seconds if args.seconds is not None else (run.scene.duration if sim else None)
    until = None
    if run.has_goal:
        source = run.source
        until = (lambda ws: source.reached) if sim else run.planner.reached
    return dict(team=run.team, referee=run.referee, duration=seconds, goalkeeper=args.goalkeeper,
                robot_ids=[r.id for r in run.plan_problem.ours], status=True if args.status else None,
                install_signal_handlers=True, until=until, vision_timeout=args.vision_timeout,
                first_world_timeout=None if sim or player is not None else args.wait_vision,
                max_consecutive_errors=30, budget=math.inf if run.lockstep else LOOP_WORK_BOUND,
                stop_at_goal=not args.keep_running, on_frame=run.capture, stop_event=_stop_event(run),
                vision_lost_after=None if sim or player is not None or args.vision_lost == math.inf
                else args.vision_lost,
                pace=run.source if not sim and player is None else None,
                # a replay follows the log's referee as recorded: a log without referee messages (a --sim
                # recording, the league recorder's vision log) is no silent referee to be treated as STOP
                referee_silence=None if player is not None else 1.0, **run.timing)


class _AnyEvent:
    """Set when any of its events is (the loop's ``stop_event``: the log ended, a required recording failed)."""

    def __init__(self, *events: Any) -> None:
        self.events = [e for e in events if e is not None]

    def is_set(self) -> bool:
        return any(e.is_set() for e in self.events)


def _stop_event(run: _Run) -> Any:
    finished = run.player.finished if run.player is not None else None
    failed = run.recorder.failed if run.recorder is not None and run.args.record_required else None
    return _AnyEvent(finished, failed) if finished is not None or failed is not None else None


def _write_animation(run: _Run, report: Any) -> None:
    if run.capture is not None and run.args.animation:
        from tactic_dsl.cli import write_atomic

        from ..pictures.animation import animation_html

        write_atomic(Path(run.args.animation), animation_html(run.capture.doc(report)))


def _json_report(run: _Run, report: Any, code: int, why: str) -> dict[str, Any]:
    """`--format json`: the ending, the loop's report and the planner's counters."""
    pl = run.planner
    planner = {k: getattr(pl, k) for k in ("replans", "solved_replans", "rebuilds", "followed", "reactive_frames",
                                           "idle_frames", "committed", "guarded", "discarded", "misses",
                                           "expansions", "cycles", "idle_cycles", "search_time", "drove_at",
                                           "propagators")
               if hasattr(pl, k)}
    planner["planning_time"] = pl.planning_time
    return {"scene": run.scene.name, "exit": code, "why": why, "report": report.to_dict(), "planner": planner}


def _print_summaries(run: _Run, report: Any) -> None:
    """The loop's and the planner's end summaries (stderr)."""
    name, planner = run.scene.name, run.planner
    _say(f"{name}: {report.summary()}", sys.stderr)
    ep, ev, eh = planner.prediction_error
    resynced = f", {planner.resyncs} resynced" if planner.resyncs else ""
    _say(f"{name}: {report.frames} frames, {planner.replans} trees ({planner.solved_replans} reached the "
         f"goal{resynced}), {planner.rebuilds} planner worlds, planning {planner.planning_time:.2f} s, followed plan "
         f"{planner.followed} frames (prediction off by at most {ep * 100:.1f} cm, {ev:.2f} m/s, "
         f"{math.degrees(eh):.1f} deg), reactive {planner.reactive_frames} {planner.misses}, "
         f"idle {planner.idle_frames}, "
         f"watchdog stop frames {report.stop_frames}", sys.stderr)
    rec = run.recorder
    if rec is not None and rec.dropped:
        _say(f"{name}: --record dropped {rec.dropped} records the writer could not keep up with", sys.stderr)


def _ending(run: _Run, report: Any) -> tuple[int, str]:
    """The exit code (EXIT_CODES_HELP) and the last line's reason for the run's ending."""
    args, sim, player, source, has_goal = run.args, run.sim, run.player, run.source, run.has_goal
    reached = report.goal_at is not None or (sim and has_goal and source.reached)
    code = _EXIT.get(report.reason, 1)
    if report.reason in ("duration", "max-frames", "stopped"):
        code = 0 if (reached or not has_goal) else 1
    t_goal = source.reached_at if sim else report.goal_at
    if args.record_required and run.recorder is not None and run.recorder.failed.is_set() \
            and report.reason not in ("interrupted", "terminated"):
        return 6, f"recording failed (--record-required): {run.recorder.errors[0]}; robots stopped"
    if report.reason == "goal":
        why = f"goal reached at {t_goal:.2f} s"
    elif report.reason == "no-vision":
        why = _no_vision_text(args.vision, source)
    elif report.reason == "vision-lost":
        why = (f"vision stopped: nothing usable on {args.vision} for {args.vision_lost:g} s after "
               f"{report.vision_lost_at - args.vision_lost:.1f} s of the run (did the simulator or SSL-Vision "
               "die?); robots stopped")
    elif report.reason == "controller-error":
        why = f"the planner kept failing: {report.last_error}"
    elif report.reason == "interrupted":
        why = "interrupted (SIGINT), robots stopped"
    elif report.reason == "terminated":
        why = "terminated (SIGTERM), robots stopped"
    elif report.reason == "stopped" and player is not None and player.error is not None:
        code = 1
        why = f"the replay stopped at damage in the log after {report.frames / 60:.1f} s: {player.error}"
    elif report.reason == "stopped" and player is not None:
        why = f"the log ended after {report.frames / 60:.1f} s of loop time" + (
            "; goal reached" if reached else "; goal not reached" if has_goal else "")
        if player.gaps:
            why += (f"; {player.gaps} gap(s) in the log longer than {player.max_gap_ns / 1e9:g} s shortened "
                    f"({player.gap_skipped:.1f} s of log time skipped)")
    elif not has_goal:
        why = f"ran {report.frames / 60:.1f} s (no goal to reach)"
    elif reached:
        why = "ran to the end; goal reached" + (f" at {t_goal:.2f} s" if t_goal is not None else "")
    else:
        why = f"ran {args.seconds or run.scene.duration or 0:g} s without reaching the goal"
    return code, why


def _recording(args: argparse.Namespace, scene: Any, start: Any, source: Any, referee: Any, transport: Any,
               sim: bool, planner: Any) -> tuple[Any, Any]:
    """The --record recorder (None without --record) and the frame hook (recorder and --animation capture)."""
    from .capture import RunCapture
    from .recording import open_recorder

    recorder = None
    tracker = getattr(source, "tracker", None)
    geometry = (lambda: tracker.field if tracker.geometry_received else None) if tracker is not None else None
    if args.record:
        meta = {"scene": scene.name, "file": scene.file, "team": args.team, "vision": args.vision or "sim",
                "goal": scene.goal_text or "", "planner": planner, "field": start.world.field,
                "field_source": geometry}
        try:
            recorder = open_recorder(args.record, meta, notify=lambda line: _say(line, sys.stderr))
            recorder.required = bool(getattr(args, "record_required", False))
        except (OSError, ImportError) as e:
            from tactic_dsl.cli import UsageError

            extra = " (MCAP needs the `record` extra: pip install -e '.[record]')" if isinstance(e, ImportError) else ""
            raise UsageError(f"--record: cannot write: {e}{extra}") from None
    if recorder is None and not args.animation:
        return None, None
    capture = RunCapture(scene, start, planner, recorder=recorder, keep=bool(args.animation), field_source=geometry)
    return recorder, capture


def _open_radio(url: str, team: Team) -> Any:
    """The --radio transport; a grsim:// URL without ``status`` also reads grSim's robot status (its
    infrared break-beam feeds has_ball) when the team's status port (30011 / 30012) can be bound."""
    from . import open_transport
    from .url import RadioUrlError, parse_radio_url

    u = parse_radio_url(url)
    if u.kind == "grsim" and "status" not in u.options:
        try:
            return open_transport(url + ("&" if "?" in url else "?") + "status=auto", team)
        except (OSError, RadioUrlError):  # a URL error is said again below, with the user's URL
            pass
    return open_transport(url, team)


def _no_vision_text(url: str, source: Any) -> str:
    stats = source.tracker.stats
    if stats.packets == 0:
        return f"no vision packets on {url}: is the simulator running and publishing there?"
    return (f"no usable vision frame on {url} ({stats.text()}): is it SSL-Vision wrapper packets with detection "
            "frames?")


def _place(args: argparse.Namespace, source: Any, transport: Any, start: WorldState, team: Team,
           attack: bool | None, clock: Any = None) -> int:
    """--place: send the placement until vision confirms it; 0, or the exit code after a message."""
    from .place import placement_error, placement_from_scene, placement_sender, unflip
    from .url import parse_radio_url, resolve_host

    clock = clock or time.monotonic
    timeout = args.place_timeout
    u = parse_radio_url(args.radio)
    assert u.host is not None
    control = int(u.options["control"]) if "control" in u.options else None
    send = placement_sender(u.kind, resolve_host(args.radio, u.host), u.port if u.kind == "grsim" else control)
    tracker = source.tracker
    try:
        t0 = clock()
        ws = None
        while ws is None:
            ws = source.poll(clock())
            if ws is None:
                if clock() - t0 > args.wait_vision:
                    print(f"{_no_vision_text(args.vision, source)} (exit 3)")
                    return 3
                time.sleep(0.01)
        attack_now = tracker.attack_positive_x
        seen = set(unflip(ws, attack_now).robots)
        placement = placement_from_scene(start, team=team, attack_positive_x=attack_now, seen=seen)
        t0 = clock()
        err: str | None = "nothing yet"
        last_send = -1.0
        answered: list[str] = []  # the simulator's distinct error answers, in order
        while err is not None:
            now = clock()
            if now - last_send >= 0.1:
                send(placement)
                transport.send([], team)
                last_send = now
            time.sleep(0.01)
            for a in send.answers():  # type: ignore[attr-defined]
                if a not in answered:
                    answered.append(a)
                    print(f"--place: the simulator answered {a}", file=sys.stderr)
            ws = source.poll(clock())
            err = placement_error(placement, unflip(ws, attack_now) if ws is not None else None)
            if err is not None and clock() - t0 > timeout:
                why = f"; the simulator answered {' | '.join(answered)}" if answered else ""
                print(f"--place: vision did not confirm the placement within {timeout:g} s: {err}{why} (exit 5)")
                return 5
        print(f"placed the scene's start in {clock() - t0:.2f} s", file=sys.stderr)
        return 0
    finally:
        send.close()  # type: ignore[attr-defined]


def _close(*things: Any) -> None:
    for t in things:
        close = getattr(t, "close", None)
        if close is not None:
            try:
                close()
            except OSError:
                pass
