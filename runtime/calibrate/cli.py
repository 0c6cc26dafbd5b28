"""`tactic calibrate`: drive a simulator or robot through the test motions, fit the built-in world, write a spec."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any


def register_commands(sub: Any) -> None:
    p = sub.add_parser(
        "calibrate", help="fit the built-in world to a simulator or robot from vision, write a spec file",
        description="Drive one robot (and the ball, placed by grSim replacement packets) through scripted test "
        "motions inside a safe box, fit ball, robot, kicker, dribbler and delay values from raw vision, print each "
        "fit (value, residual, samples), write a spec file (docs/calibration.md) and a plot per fit. Any simulator "
        "error, vision silence or the robot leaving the box stops the robot and ends the run (exit 1). "
        "Exit 2 on usage errors.")
    p.add_argument("--vision", metavar="URL", help="vision, e.g. udp://224.5.23.2:10020 (grSim)")
    p.add_argument("--radio", metavar="URL", help="commands and placement, e.g. grsim://127.0.0.1:20011")
    p.add_argument("--sim", metavar="SPEC", help="instead of --vision/--radio: calibrate the built-in world set up "
                   "from this spec file (a loopback check of the tool itself)")
    p.add_argument("--robot", type=int, default=0, help="shirt number of the robot under test (default 0)")
    p.add_argument("--team", choices=["blue", "yellow"], default="blue", help="its team colour (default blue)")
    p.add_argument("-o", "--output", required=True, metavar="FILE", help="spec file to write")
    p.add_argument("--base", metavar="FILE", help="spec file the values not measured come from (default: defaults)")
    p.add_argument("--box", default="-3.5,-2.2,3.5,2.2", metavar="X0,Y0,X1,Y1",
                   help="safe box for the robot's centre, field metres (default -3.5,-2.2,3.5,2.2: Division B)")
    p.add_argument("--only", metavar="PARTS", help="comma list of robot,turn,ball,kick,dribbler (default: all)")
    p.add_argument("--plots", metavar="DIR", help="folder for the plots (default: FILE's name + '-plots')")
    p.add_argument("--no-plots", action="store_true", help="write no plots")
    p.add_argument("--keep-others", action="store_true", help="leave the other robots where they are (default "
                   "when the rig can place: move them far outside the field, switched off)")
    p.add_argument("--place", choices=["auto", "grsim", "sslsim", "prompt"], default="auto",
                   help="how the robot and the ball are placed: grsim (replacement packets on the grsim:// port), "
                   "sslsim (SSL simulation SimulatorControl teleports on the control port, 10300 or ?control=PORT; "
                   "grSim speaks it too), prompt (a real field: the robot drives to its start poses, you are asked "
                   "to put the ball down, the ball shots are kicks). auto: grsim for grsim://, sslsim for "
                   "sslsim://, else prompt")
    p.add_argument("--format", choices=["text", "json"], default="text", help="report format on stdout")
    p.set_defaults(func=cmd_calibrate)


def cmd_calibrate(args: argparse.Namespace) -> int:
    from tactic_dsl.cli import UsageError, UserFileError, write_atomic

    from ..world.spec import SpecFileError, dump_spec_text, load_spec_file
    from ..world.types import RobotId
    from .rig import RigFault
    from .session import Calibration, SafeBox

    try:
        import scipy  # noqa: F401
    except ImportError:
        raise UsageError("`tactic calibrate` needs the calibrate extra: pip install 'tactic-dsl[calibrate]'") \
            from None
    try:
        box = SafeBox.parse(args.box)
    except ValueError as e:
        raise UsageError(str(e)) from None
    only = None
    if args.only:
        only = {s.strip() for s in args.only.split(",") if s.strip()}
        bad = only - {"robot", "turn", "ball", "kick", "dribbler"}
        if bad:
            raise UsageError(f"--only: unknown part(s) {', '.join(sorted(bad))} (robot, turn, ball, kick, dribbler)")
    if args.sim and (args.vision or args.radio):
        raise UsageError("--sim excludes --vision and --radio")
    if not args.sim and not (args.vision and args.radio):
        raise UsageError("give --vision URL and --radio URL (or --sim SPEC for the built-in world)")
    out = Path(args.output)
    if not out.parent.exists():
        raise UsageError(f"output folder `{out.parent}` does not exist")
    try:
        base = load_spec_file(args.base) if args.base else None
        truth = load_spec_file(args.sim) if args.sim else None
    except SpecFileError as e:
        raise UserFileError(str(e)) from None
    robot = RobotId(args.team, args.robot)
    rig, closers = _open_rig(args, robot, truth)
    text_out = args.format == "text"
    log = (lambda s: print(s, flush=True)) if text_out else (lambda s: None)
    try:
        cal = Calibration(rig, box, base, log=log, only=only)
        try:
            res = cal.run()
        except RigFault as e:
            print(f"tactic: error: {e}", file=sys.stderr)
            return 1
    finally:
        for c in closers:
            try:
                c()
            except OSError:
                pass
    source = f"--sim {args.sim}" if args.sim else f"{args.radio}, vision {args.vision}"
    header = f"written by tactic calibrate ({source}, {robot} robot under test)"
    write_atomic(out, dump_spec_text(res.spec, res.notes(), header))
    plots: list[str] = []
    if not args.no_plots:
        try:
            from .plots import write_plots
        except ImportError:  # pragma: no cover - matplotlib comes with the calibrate extra
            print("tactic: note: matplotlib is not installed: no plots (pip install 'tactic-dsl[calibrate]')",
                  file=sys.stderr)
        else:
            folder = Path(args.plots) if args.plots else out.with_name(out.stem + "-plots")
            plots = [str(p) for p in write_plots(res.fits, folder)]
    if text_out:
        for s in res.skipped:
            print(f"skipped: {s}")
        print(f"wrote {out}" + (f" and {len(plots)} plots in {Path(plots[0]).parent}" if plots else ""))
    else:
        print(json.dumps({"spec": str(out), "plots": plots, "skipped": res.skipped,
                          "fits": [{"name": f.name, "key": f.key, "value": f.value, "unit": f.unit,
                                    "residual": f.residual, "residual_unit": f.residual_unit, "samples": f.samples,
                                    "note": f.note} for f in res.fits]}, indent=2))
    return 0 if not res.skipped else 1


def _open_rig(args: argparse.Namespace, robot: Any, truth: Any) -> tuple[Any, list[Any]]:
    from tactic_dsl.cli import UsageError

    from ..radio.sslsim import SSLSIM_CONTROL_PORT
    from .rig import GrSimPlacer, PromptRig, RigFault, SimRig, SslSimPlacer, UdpRig

    if truth is not None:
        from ..world.delay import make_world
        from ..world.field import Field
        from ..world.types import BallState

        world = make_world(Field(), {robot: (0.0, 0.0, 0.0)}, BallState(1.0, 1.0), robot_spec=truth.robot,
                           ball_spec=truth.ball)
        return SimRig(world, robot), []
    from ..radio import RadioUrlError, UdpUrlError, open_transport
    from ..radio.udp import parse_udp_url
    from ..radio.url import parse_radio_url
    from ..radio.vision import GRSIM_VISION_PORT, VISION_DEFAULT_GROUP, VisionReceiver

    try:
        u = parse_radio_url(args.radio)
        transport = open_transport(args.radio, robot.team)
        receiver = VisionReceiver(parse_udp_url(args.vision, VISION_DEFAULT_GROUP, GRSIM_VISION_PORT))
    except (RadioUrlError, UdpUrlError, ValueError) as e:
        raise UsageError(str(e)) from None
    except OSError as e:
        raise UsageError(f"cannot open: {e}") from None
    place = args.place
    if place == "auto":
        place = u.kind if u.kind in ("grsim", "sslsim") else "prompt"
    host = u.host or "127.0.0.1"
    placer: GrSimPlacer | SslSimPlacer | None = None
    if place == "grsim":
        if u.kind != "grsim":
            transport.close()
            receiver.close()
            raise UsageError(f"--place grsim needs a grsim:// radio URL, not {args.radio!r} (try --place sslsim)")
        placer = GrSimPlacer((host, u.port or 20011))
    elif place == "sslsim":
        placer = SslSimPlacer((host, int(u.options.get("control", SSLSIM_CONTROL_PORT))))
    elif not sys.stdin.isatty():
        transport.close()
        receiver.close()
        raise UsageError("--place prompt asks you to put the ball down: run it in a terminal (or use a simulator "
                         "with --place grsim / sslsim)")
    rig: Any = UdpRig(transport, receiver, robot, placer=placer)
    closers = [rig.close, receiver.close, transport.close]
    if placer is None:
        def ask(text: str) -> None:
            try:
                input(f"tactic calibrate: {text} ")
            except EOFError:
                raise RigFault("no answer to the placement prompt (end of input)") from None

        rig = PromptRig(rig, ask)
    elif not args.keep_others:
        rig.park_others()
    return rig, closers
