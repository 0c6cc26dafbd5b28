"""Transfer benchmark (issue 16): the same scene planned in the built-in world and run in a simulator, before and
after calibration - success and time to the goal, measured from the first command sent.

    python benchmarks/transfer_bench.py                       # loopback fake (CI): lockstep, seeds 0..4
    python benchmarks/transfer_bench.py --vision udp://224.5.23.2:10020 --radio grsim://127.0.0.1:20011 \\
        --spec field.spec                                      # grSim, with a spec from `tactic calibrate`

The loopback fake is the built-in world set up with grSim-like values (``FAKE`` below: the issue's table), driven in
lockstep; "before" plans with the default spec, "after" with the spec `tactic calibrate` fits on the fake itself.
Rows: the built-in world alone (the planner's own world executes), then the simulator. With ``--checks`` (grSim)
it also prints the issue's two figures: where a 5 m/s ball is 1 s later, and the stopping distance from 2 m/s,
in the simulator and as the built-in world predicts them with the spec.
"""

from __future__ import annotations

import argparse
import math
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from runtime.world.spec import BallSpec, RobotSpec, WorldSpec, dump_spec_text  # noqa: E402

SCENE = str(ROOT / "tactics" / "test_attacker.scene")
NAME = "attacker_alone"
GOAL = "ball_in(opponent_goal)"
FAKE = WorldSpec(
    robot=RobotSpec(max_decel=4.2, command_delay=0.073, dribbler_hold_distance=0.111, possession_depth=0.02,
                    dribbler_max_accel=40.0),
    ball=BallSpec(sliding_decel=11.8, switch_ratio=0.7, rolling_decel=0.7))


def lockstep_run(exec_spec: WorldSpec | None, plan_spec: str | None, seed: int, seconds: float = 6.0,
                 predict: bool = True) -> tuple[bool, float | None]:
    """The scene in lockstep: the planner (with ``plan_spec``) drives a built-in world set up with ``exec_spec``.
    Returns (goal reached, time from the first command sent)."""
    from runtime.calibrate.latency import LatencyCompensator
    from runtime.planner import Budget, Problem
    from runtime.planner.cli import load_scene
    from runtime.planner.closed_loop import LivePlanner, scene_problem_factory
    from runtime.planner.planners import BGTPlanner
    from runtime.radio.cli import _NullTransport, _SceneSimSource
    from runtime.radio.loop import run_loop
    from runtime.scene import OURS, build_scene
    from runtime.world.field import Field
    from tactic_dsl.compiler import compile_condition

    scene, lib = load_scene(SCENE, NAME)
    if plan_spec is not None:
        scene = scene.model_copy(update={"spec_file": plan_spec})
    goal = compile_condition(GOAL, where="--goal")
    start = build_scene(scene, lib)
    exec_run = build_scene(scene, lib, world_spec=exec_spec) if exec_spec is not None else build_scene(scene, lib)
    exec_problem = Problem.from_scene(exec_run, goal, GOAL)
    planner = LivePlanner(scene_problem_factory(scene, lib, goal, GOAL), BGTPlanner(), Budget(iterations=200),
                          seed=seed, field=Field.division(scene.division), threaded=False,
                          scene_ids=start.world.robot_ids)
    ctl: Any = planner
    if start.world_spec is not None and start.world_spec.total_delay > 0 and predict:
        ctl = LatencyCompensator(planner, start.world_spec, Field.division(scene.division))
    source = _SceneSimSource(exec_problem, "blue", OURS, seed)
    clock = [0.0]

    def sleep(d: float) -> None:
        clock[0] += max(0.0, d)

    try:
        run_loop(source, ctl, _NullTransport(), duration=seconds, clock=lambda: clock[0], sleep=sleep,
                 timer=time.perf_counter, install_signal_handlers=False, status=False, budget=math.inf,
                 until=lambda ws: source.reached, robot_ids=[r.id for r in exec_problem.ours])
    finally:
        planner.close()
    return source.reached, source.reached_at


def calibrate_fake(path: Path) -> WorldSpec:
    from runtime.calibrate.rig import SimRig
    from runtime.calibrate.session import Calibration, SafeBox
    from runtime.world.delay import make_world
    from runtime.world.field import Field
    from runtime.world.types import BallState, RobotId

    rid = RobotId("blue", 0)
    world = make_world(Field(), {rid: (0.0, 0.0, 0.0)}, BallState(1.0, 1.0), robot_spec=FAKE.robot,
                       ball_spec=FAKE.ball)
    res = Calibration(SimRig(world, noise=0.001, rng=np.random.default_rng(0)), SafeBox(-3.5, -2.2, 3.5, 2.2)).run()
    path.write_text(dump_spec_text(res.spec, res.notes(), "calibrated on the transfer benchmark's loopback fake"))
    return res.spec


def _row(label: str, runs: list[tuple[bool, float | None]]) -> str:
    ok = [t for r, t in runs if r and t is not None]
    med = f"{float(np.median(ok)):.2f} s" if ok else "-"
    return f"  {label:<58} success {len(ok)}/{len(runs)}   median time to goal {med}"


def fake(seeds: int) -> None:
    with tempfile.TemporaryDirectory() as d:
        spec_path = Path(d) / "fake.spec"
        t0 = time.perf_counter()
        calibrate_fake(spec_path)
        print(f"calibrated the loopback fake in {time.perf_counter() - t0:.1f} s -> {spec_path.name}")
        rows = [
            ("built-in world alone (default spec)", None, None),
            ("fake simulator, planned with defaults (before)", FAKE, None),
            ("fake simulator, planned with the calibrated spec (after)", FAKE, str(spec_path)),
        ]
        print(f"{NAME} ({SCENE}), goal {GOAL}, lockstep, {seeds} seeds:")
        for label, ex, plan in rows:
            runs = [lockstep_run(ex, plan, s) for s in range(seeds)]
            print(_row(label, runs), flush=True)


class CommandProxy:
    """A UDP relay between `tactic run` and grSim's command port that notes when packets pass (monotonic clock,
    the same in both processes): the first packet (the loop's first frame: stops while it waits for the world)
    and the first command that moves a robot or kicks. `tactic run` reports the goal in loop time; the time
    from the first command is that minus (first command - first packet)."""

    def __init__(self, target: tuple[str, int]) -> None:
        import socket
        import threading

        self.target = target
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(0.2)
        self.out = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.port = self.sock.getsockname()[1]
        self.first_packet: float | None = None
        self.first_command: float | None = None
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def reset(self) -> None:
        self.first_packet = self.first_command = None

    def _run(self) -> None:
        from runtime.radio.proto import grSim_Packet_pb2

        while not self._stop.is_set():
            try:
                data, _ = self.sock.recvfrom(65536)
            except OSError:
                continue
            now = time.monotonic()
            self.out.sendto(data, self.target)
            pkt = grSim_Packet_pb2.grSim_Packet()
            try:
                pkt.ParseFromString(data)
            except Exception:  # not ours to judge: relayed as it came
                continue
            if not pkt.HasField("commands"):
                continue  # a replacement (--place) is not a command
            if self.first_packet is None:
                self.first_packet = now
            if self.first_command is None and any(
                    c.veltangent or c.velnormal or c.velangular or c.kickspeedx or c.kickspeedz
                    for c in pkt.commands.robot_commands):
                self.first_command = now

    def close(self) -> None:
        self._stop.set()
        self._thread.join(1.0)
        self.sock.close()
        self.out.close()


def real(args: argparse.Namespace) -> None:
    """`tactic run` against the simulator (real time), with and without the spec. Built-in rows: the scene's own
    clock (it starts with the first command). Simulator rows: `tactic run`'s goal time (loop time) minus the
    time from the loop's first packet to its first moving command, through :class:`CommandProxy`."""
    from runtime.radio.url import parse_radio_url

    u = parse_radio_url(args.radio)
    if u.kind != "grsim":
        raise SystemExit("the real-simulator benchmark relays grsim:// commands (give --radio grsim://HOST:PORT)")
    proxy = CommandProxy((u.host or "127.0.0.1", u.port or 20011))
    radio = f"grsim://127.0.0.1:{proxy.port}"
    base = [sys.executable, "-m", "tactic_dsl", "run", SCENE, "--scene", NAME, "--goal", GOAL,
            "--seconds", str(args.seconds)]
    print(f"{NAME}: {args.repeats} runs each, {args.seconds:g} s at most; time to the goal from the first command")
    variants = [("built-in world alone (default spec)", ["--sim", "--lockstep"], False),
                ("built-in world alone (calibrated spec)", ["--sim", "--lockstep", "--spec", args.spec], False),
                ("simulator, planned with defaults (before)", ["--vision", args.vision, "--radio", radio,
                                                                "--place"], True),
                ("simulator, planned with the spec (after)", ["--vision", args.vision, "--radio", radio,
                                                               "--place", "--spec", args.spec], True)]
    try:
        for label, extra, relayed in variants:
            runs: list[tuple[bool, float | None]] = []
            for _ in range(args.repeats):
                proxy.reset()
                out = subprocess.run(base + extra, capture_output=True, text=True, cwd=ROOT,
                                     env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"}).stdout
                last = out.strip().splitlines()[-1] if out.strip() else ""
                t = None
                if "goal reached at " in last:
                    t = float(last.split("goal reached at ")[1].split(" s")[0])
                    if relayed:
                        if proxy.first_packet is None or proxy.first_command is None:
                            t = None  # no command passed the relay: not a run that counts
                        else:
                            t -= proxy.first_command - proxy.first_packet
                if args.verbose:
                    print(f"    {label}: {last}", flush=True)
                runs.append((t is not None, t))
            print(_row(label, runs), flush=True)
    finally:
        proxy.close()


def checks(args: argparse.Namespace) -> None:
    """The issue's two figures against the simulator, and as the built-in world predicts them with the spec."""
    from runtime.calibrate.rig import UdpRig
    from runtime.radio import open_transport
    from runtime.radio.commands import RobotCommand
    from runtime.radio.udp import parse_udp_url
    from runtime.radio.url import parse_radio_url
    from runtime.radio.vision import GRSIM_VISION_PORT, VISION_DEFAULT_GROUP, VisionReceiver
    from runtime.world.delay import make_world
    from runtime.world.field import Field
    from runtime.world.spec import load_spec_file
    from runtime.world.types import BallState, RobotAction, RobotId

    rid = RobotId("blue", 0)
    u = parse_radio_url(args.radio)
    rig = UdpRig(open_transport(args.radio, "blue"),
                 VisionReceiver(parse_udp_url(args.vision, VISION_DEFAULT_GROUP, GRSIM_VISION_PORT)), rid,
                 replacement=(u.host or "127.0.0.1", u.port or 20011))
    rig.park_others()
    specs = {"default": WorldSpec(), "calibrated": load_spec_file(args.spec)}

    def frames(n: int, cmd: RobotCommand) -> list[Any]:
        out = []
        for _ in range(n):
            out += rig.frame(cmd)
        return out

    # a 5 m/s ball, 1 s later
    rig.place((0.0, 2.0, 0.0), (-3.0, -0.5, 5.0, 0.0))
    dets = frames(90, RobotCommand(0))
    # on the simulator's own clock (a loaded machine slows grSim below real time), from the instant the
    # placement took effect: the first frame seen near the start, less the time the ball took to get there
    rows = sorted({d.t_capture: d.ball[0] + 3.0 for d in dets if d.ball is not None}.items())
    first = next(k for k, (_, x) in enumerate(rows) if abs(x) < 0.3)
    t_start = rows[first][0] - rows[first][1] / 5.0
    seen = [(t - t_start, x) for t, x in rows[first:]]
    sim_x = float(np.interp(1.0, [t for t, _ in seen], [x for _, x in seen]))  # at 1 s, between frames
    print(f"5 m/s ball 1 s later (simulator clock): simulator {sim_x:.3f} m from its start")
    for name, sp in specs.items():
        w = make_world(Field(), {rid: (0.0, 2.0, 0.0)}, BallState(-3.0, -0.5, 5.0, 0.0), robot_spec=sp.robot,
                       ball_spec=sp.ball)
        for _ in range(60):
            w.step({}, 1 / 60)
        x = w.ball_state().x + 3.0
        print(f"  built-in world ({name} spec): {x:.3f} m (off by {x - sim_x:+.3f} m)")
    # stopping distance from 2 m/s
    rig.place((-3.0, 0.0, 0.0), (3.0, 2.0, 0.0, 0.0))
    frames(30, RobotCommand(0))
    dets = frames(90, RobotCommand(0, forward=2.0))
    x_stop = [d.robot[0] for d in dets if d.robot is not None][-1]
    dets = frames(90, RobotCommand(0))
    x_end = [d.robot[0] for d in dets if d.robot is not None][-1]
    sim_d = x_end - x_stop
    print(f"stopping distance from 2 m/s (from the stop command): simulator {sim_d:.3f} m")
    for name, sp in specs.items():
        w = make_world(Field(), {rid: (-3.0, 0.0, 0.0)}, BallState(3.0, 2.0), robot_spec=sp.robot, ball_spec=sp.ball)
        for _ in range(90):
            w.step({rid: RobotAction(2.0)}, 1 / 60)
        xs = w.robot_state(rid).x
        for _ in range(90):
            w.step({rid: RobotAction()}, 1 / 60)
        d = w.robot_state(rid).x - xs
        print(f"  built-in world ({name} spec): {d:.3f} m (off by {d - sim_d:+.3f} m)")
    rig.close()


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--vision", help="simulator vision URL (default: the loopback fake)")
    ap.add_argument("--radio", help="simulator radio URL (grsim://...)")
    ap.add_argument("--spec", help="spec file from `tactic calibrate` on that simulator")
    ap.add_argument("--seeds", type=int, default=5, help="seeds for the loopback fake (default 5)")
    ap.add_argument("--repeats", type=int, default=3, help="runs per variant on a real simulator (default 3)")
    ap.add_argument("--seconds", type=float, default=8.0, help="time limit of a run (default 8 s)")
    ap.add_argument("--checks", action="store_true", help="also the 5 m/s ball and stopping-distance figures")
    ap.add_argument("--verbose", action="store_true", help="print each run's last line")
    args = ap.parse_args()
    if args.vision or args.radio:
        if not (args.vision and args.radio and args.spec):
            ap.error("a real simulator needs --vision, --radio and --spec")
        if args.checks:
            checks(args)
        real(args)
    else:
        fake(args.seeds)
    return 0


if __name__ == "__main__":
    sys.exit(main())
