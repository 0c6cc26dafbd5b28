"""`tactic match`: a whole refereed match of two teams in the built-in world, and its report.

    tactic match                                             # lineup of tactics/ vs itself, division B, 6 v 6
    tactic match --division A --robots 11 --half 5min --seed 3 --format json -o report.json
    tactic match --blue tactics --yellow my_team/ --record match.log.gz --animation match.html

Each team is a set of tactic files (``--blue``/``--yellow``, default ``tactics``) and optionally a play of them
(``--blue-play``); without a play the team is the lineup of runtime.match.match.TeamSetup. The auto-referee
(runtime.match.autoref) and the built-in game controller (runtime.match.controller) referee the match. Exit codes:
0 the match was played, 1 errors in the teams' files, 2 wrong usage, 130 interrupted (the report so far).
"""

from __future__ import annotations

import argparse
import json
import re
import sys
import time
from pathlib import Path
from typing import Any

HALF_RE = re.compile(r"^\s*(\d+(?:\.\d+)?)\s*(min|m|s|sec)?\s*$")


def parse_duration(text: str) -> float:
    """``5min``, ``300s``, ``90`` (seconds) -> seconds; ValueError with what is accepted."""
    mt = HALF_RE.match(text)
    if mt is None or float(mt.group(1)) <= 0:
        raise ValueError(f"`{text}` is not a duration: write e.g. 5min, 300s or 90 (seconds, > 0)")
    v = float(mt.group(1))
    return v * 60.0 if mt.group(2) in ("min", "m") else v


def register_commands(sub: Any) -> None:
    p = sub.add_parser(
        "match", help="play a refereed match of two teams in the built-in world; report score, fouls, restarts",
        description="Play a whole match in the built-in world: two teams of tactics, refereed by the project's "
        "auto-referee and built-in game controller (halves, kickoffs, free kicks, ball placement), on a virtual "
        "clock (the same --seed gives the same match, faster than real time). Prints the end-of-match report. "
        "Exit 0 when played, 1 on errors in the teams' files, 2 on usage errors, 130 when interrupted (with the "
        "report so far).")
    p.add_argument("--blue", action="append", metavar="PATH", help="the blue team's tactic files or folders "
                   "(repeatable; default: tactics)")
    p.add_argument("--yellow", action="append", metavar="PATH", help="the yellow team's (default: tactics)")
    p.add_argument("--blue-play", metavar="NAME", help="a play of the blue team's files on its robots")
    p.add_argument("--yellow-play", metavar="NAME", help="a play of the yellow team's files on its robots")
    p.add_argument("--blue-playbook", metavar="NAME", help="a playbook of the blue team's files (default: the "
                   "playbook `standard` when its files have one and no --blue-play is given)")
    p.add_argument("--yellow-playbook", metavar="NAME", help="a playbook of the yellow team's files")
    p.add_argument("--division", choices=["A", "B"], default=None,
                   help="field and rules (default: B; with --vision: A when vision's field is 10 m long or more)")
    p.add_argument("--robots", type=int, default=None, metavar="N",
                   help="robots per team (default: 6 in division B, 11 in A)")
    p.add_argument("--half", default="5min", metavar="DURATION", help="length of a half (default: 5min)")
    p.add_argument("--halves", type=int, choices=[1, 2], default=2,
                   help="with --vision: 1 ends the match at half time (default: 2 halves)")
    p.add_argument("--half-time", default="5s", metavar="DURATION", help="the break between halves (default: 5s)")
    p.add_argument("--seed", type=int, default=0, help="random seed (default: 0)")
    p.add_argument("--plan", type=int, default=0, metavar="EXPANSIONS",
                   help="plan each team with BK-BGT: this many expansions per team per frame, on the virtual clock "
                   "(deterministic: the same --seed, the same match); 0: the tactics without search (default: 0)")
    p.add_argument("--plan-team", choices=["both", "blue", "yellow"], default="both",
                   help="which team plans with --plan (the other plays its tactics without search; default: both)")
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--sim", action="store_true", default=True,
                      help="the built-in world on a virtual clock, as fast as it goes (default)")
    mode.add_argument("--realtime", action="store_true", help="the built-in world paced to the wall clock")
    p.add_argument("--gc", default=None, metavar="builtin|auto|HOST:PORT",
                   help="the game controller: `builtin` (the project's; the default in the built-in world), `auto` "
                   "(the league's ssl-game-controller started on loopback with its clock on the CI connection; it "
                   "must be installed; the default with --vision), or HOST:PORT: the auto-referee port of a league "
                   "controller already running (with --vision; its messages are read from --referee)")
    p.add_argument("--vision", metavar="URL", help="play in a real simulator: its vision, e.g. "
                   "udp://224.5.23.2:10020 (grSim); both teams and the auto-referee read it (docs/match.md, "
                   "\"Against a simulator\")")
    p.add_argument("--radio", metavar="URL", help="with --vision: the simulator's command port, e.g. "
                   "grsim://127.0.0.1:20011 or sslsim://127.0.0.1 (each team sends as its colour)")
    p.add_argument("--referee", metavar="URL", help="with --vision: where the game controller's Referee messages "
                   "go (--gc auto, builtin) or come from (--gc HOST:PORT); default udp://224.5.23.1:10003")
    p.add_argument("--vision-timeout", type=float, default=0.07, metavar="S",
                   help="with --vision: a team's robots stop when its vision is S s old (default 0.07, as tactic run; "
                   "a simulator slower than real time sends frames farther apart)")
    p.add_argument("--wait-vision", type=float, default=5.0, metavar="S",
                   help="with --vision: exit 3 when no vision with the field's geometry came within S s (default 5)")
    p.add_argument("--record", metavar="FILE", help="write vision and referee messages as an SSL log (.log, "
                   ".log.gz): replay with `tactic run --vision log://FILE`")
    p.add_argument("--animation", metavar="FILE", help="write an animation of the match (.html)")
    p.add_argument("--summary", metavar="FILE", help="write the match summary picture (.svg): per team over time "
                   "its goals with the score, shots and possession, the halves marked")
    p.add_argument("--format", choices=["text", "json"], default="text", help="the report as text or JSON")
    p.add_argument("-o", "--output", metavar="FILE", help="write the report here (JSON with --format json)")
    p.add_argument("-q", "--quiet", action="store_true", help="no live status line")
    p.set_defaults(func=cmd_match)


def _default_library() -> Path | None:
    """``tactics`` in the current folder, else the project's own library beside the package (a source install)."""
    here = Path("tactics")
    if here.is_dir():
        return here
    beside = Path(__file__).resolve().parents[2] / "tactics"
    return beside if beside.is_dir() else None


def _fail(msg: str, code: int = 2) -> int:
    print(f"tactic match: error: {msg}", file=sys.stderr)
    return code


def cmd_match(args: argparse.Namespace) -> int:
    if args.vision is not None or args.radio is not None or args.referee is not None:
        return cmd_match_real(args)
    if args.gc not in (None, "builtin", "auto"):
        return _fail(f"--gc {args.gc}: a game controller already running referees a real simulator: give --vision "
                     "and --radio too (in the built-in world: --gc builtin or --gc auto)")
    from tactic_dsl.cli import write_atomic
    from tactic_dsl.compiler import CompileError

    from .match import Match, MatchConfig, MatchError, load_team

    args.division = args.division or "B"
    if args.halves != 2:
        return _fail("--halves 1 is for matches in a real simulator (--vision); the built-in world plays two halves")

    try:
        half = parse_duration(args.half)
        half_time = parse_duration(args.half_time) if args.half_time not in ("0", "0s") else 0.0
    except ValueError as e:
        return _fail(str(e))
    for opt, suffixes in (("record", (".log", ".log.gz", ".gz")), ("animation", (".html", ".htm")),
                          ("summary", (".svg",))):
        v = getattr(args, opt)
        if v is not None and not v.endswith(suffixes):
            return _fail(f"--{opt} `{v}`: the file must end in {' or '.join(suffixes)}")
    robots = args.robots if args.robots is not None else (11 if args.division == "A" else 6)
    default = _default_library()
    if (not args.blue or not args.yellow) and default is None:
        return _fail("no tactics/ folder here (nor beside the installed package): give the teams' files with "
                     "--blue PATH and --yellow PATH")
    try:
        blue = load_team("blue", args.blue or [str(default)], args.blue_play, robots, playbook=args.blue_playbook)
        yellow = load_team("yellow", args.yellow or [str(default)], args.yellow_play, robots,
                           playbook=args.yellow_playbook)
        mt = Match(MatchConfig(division=args.division, half_seconds=half, half_time_seconds=half_time,
                               seed=args.seed, referee="league" if args.gc == "auto" else "builtin",
                               plan=args.plan, plan_teams=("blue", "yellow") if args.plan_team == "both"
                               else (args.plan_team,)), blue, yellow)
    except CompileError as e:
        print(str(e), file=sys.stderr)
        return 1
    except MatchError as e:
        return _fail(str(e), 1 if "files" in str(e) else 2)
    recorder = _Recorder(args.record, mt) if args.record else None
    summary = None
    if args.summary:
        from .summary import SummaryRecorder

        summary = SummaryRecorder()
    mt.keep_frames = bool(args.animation)
    live = not args.quiet and sys.stderr.isatty()
    start = time.perf_counter()
    cpu0 = time.process_time()

    def progress(m: Any) -> None:
        if live:
            print("\r" + m.status_line(), end="", file=sys.stderr, flush=True)

    interrupted = False
    try:
        while mt.step():
            if recorder is not None:
                recorder.frame()
            if summary is not None:
                summary.frame(mt)
            if args.realtime:
                ahead = mt.world.state().t - (time.perf_counter() - start)
                if ahead > 0:
                    time.sleep(ahead)
                elif ahead < -mt.cfg.dt:
                    mt.late_frames += 1  # behind the wall clock by more than a frame
            if mt.frames % 30 == 0:
                progress(mt)
    except KeyboardInterrupt:
        interrupted = True
    if summary is not None:
        summary.frame(mt)  # the last frame (the loop ends on it): POST_GAME, or where Ctrl-C stopped the match
    res = mt.finish()
    res.interrupted = interrupted
    if live:
        print(file=sys.stderr)
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu0
    report = res.report()
    report["wall_seconds"] = round(wall, 2)
    report["cpu_seconds"] = round(cpu, 2)
    report["speed"] = round(res.simulated_seconds / wall, 2) if wall > 0 else None
    if recorder is not None:
        recorder.close()
    if args.animation:
        from runtime.pictures.animation import animation_html

        from .picture import match_doc

        write_atomic(Path(args.animation), animation_html(match_doc(mt)))
    if summary is not None:
        from .summary import summary_svg

        write_atomic(Path(args.summary), summary_svg(mt, summary))
    text = json.dumps(report, indent=2) if args.format == "json" else render_report(report)
    if args.output:
        write_atomic(Path(args.output), text + "\n")
    else:
        print(text)
    return 130 if interrupted else 0


def cmd_match_real(args: argparse.Namespace) -> int:
    """`tactic match --vision URL --radio URL`: both teams in a real simulator, refereed by a game controller
    (runtime/match/real.py). Exit 3 when the simulator or the game controller cannot be reached."""
    from runtime.radio.cli import _open_radio
    from runtime.radio.udp import UdpUrlError
    from runtime.radio.url import RadioUrlError
    from tactic_dsl.cli import write_atomic
    from tactic_dsl.compiler import CompileError

    from .match import MatchError, load_team
    from .rcon import RconError
    from .real import RealConfig, RealMatch, RealMatchError, SslLogRecorder, parse_host_port

    if args.vision is None or args.radio is None:
        return _fail("a match in a real simulator needs both --vision URL (e.g. udp://224.5.23.2:10020) and "
                     "--radio URL (e.g. grsim://127.0.0.1:20011)")
    if args.realtime:
        return _fail("--realtime paces the built-in world; a real simulator keeps its own time: leave it out")
    for opt in ("animation", "summary"):
        if getattr(args, opt):
            return _fail(f"--{opt} draws the built-in world's match; against a simulator use --record FILE.log.gz "
                         "(and `tactic run --vision log://FILE` to replay it)")
    if args.record is not None and not args.record.endswith((".log", ".log.gz", ".gz")):
        return _fail(f"--record `{args.record}`: the file must end in .log or .log.gz")
    gc = args.gc or "auto"
    try:
        if gc not in ("auto", "builtin"):
            parse_host_port(gc, 10007)
        half = parse_duration(args.half)
        half_time = parse_duration(args.half_time) if args.half_time not in ("0", "0s") else 0.0
        if not (args.wait_vision > 0 and args.vision_timeout > 0):
            raise ValueError("--wait-vision and --vision-timeout take a positive number of seconds")
    except ValueError as e:
        return _fail(str(e))
    limit = 11 if args.division == "A" else 6
    robots = args.robots if args.robots is not None else 11  # at most the division's, once vision shows the field
    default = _default_library()
    if (not args.blue or not args.yellow) and default is None:
        return _fail("no tactics/ folder here (nor beside the installed package): give the teams' files with "
                     "--blue PATH and --yellow PATH")
    division = args.division
    if division is not None:
        robots = min(robots, limit)
    try:
        blue = load_team("blue", args.blue or [str(default)], args.blue_play, robots, playbook=args.blue_playbook)
        yellow = load_team("yellow", args.yellow or [str(default)], args.yellow_play, robots,
                           playbook=args.yellow_playbook)
    except CompileError as e:
        print(str(e), file=sys.stderr)
        return 1
    except MatchError as e:
        return _fail(str(e), 1)
    cfg = RealConfig(vision=args.vision, radio=args.radio, gc=gc, referee=args.referee, division=division,
                     half_seconds=half, half_time_seconds=half_time, seed=args.seed, wait_vision=args.wait_vision,
                     halves=args.halves, vision_timeout=args.vision_timeout)
    rm = RealMatch(cfg, blue, yellow)
    try:
        rm.open(_open_radio)
    except KeyboardInterrupt:
        rm.close()
        return _fail("interrupted before the match began", 130)
    except (RadioUrlError, UdpUrlError, ValueError) as e:
        rm.close()
        return _fail(str(e))
    except (RealMatchError, RconError, OSError) as e:
        rm.close()
        return _fail(str(e), 3)
    except MatchError as e:
        rm.close()
        return _fail(str(e), 1)
    recorder = None
    if args.record:
        recorder = SslLogRecorder(args.record)
        rm.recorder = recorder
        assert rm.fanout is not None
        rm.fanout.tap(recorder.vision)
    tty = sys.stderr.isatty()
    live = not args.quiet
    every = 0.5 if tty else 5.0  # on a terminal rewritten in place, else one line every 5 s (a log)
    start, cpu0 = time.perf_counter(), time.process_time()
    interrupted = False
    failure: str | None = None
    last_status = 0.0
    signals = _EndOnSignals()
    try:
        while rm.step():
            now = time.perf_counter()
            if live and now - last_status >= every:
                print(("\r" if tty else "") + rm.status_line(), end="" if tty else "\n", file=sys.stderr,
                      flush=True)
                last_status = now
    except KeyboardInterrupt:
        interrupted = True
    except (RealMatchError, RconError) as e:
        failure = str(e)
    finally:
        signals.restore()
    if live and tty:
        print(file=sys.stderr)
    res = rm.finish(interrupted)
    if recorder is not None:
        recorder.close()
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu0
    report = rm.report(res)
    report["wall_seconds"] = round(wall, 2)
    report["cpu_seconds"] = round(cpu, 2)
    report["speed"] = round(res.simulated_seconds / wall, 2) if wall > 0 else None
    report["failure"] = failure
    text = json.dumps(report, indent=2) if args.format == "json" else render_report(report)
    if args.output:
        write_atomic(Path(args.output), text + "\n")
    else:
        print(text)
    if failure is not None:
        print(f"tactic match: the match stopped: {failure}", file=sys.stderr)
        return 3
    return (143 if signals.terminated else 130) if interrupted else 0


class _EndOnSignals:
    """Ctrl-C (SIGINT, even when a shell started us with it ignored) and SIGTERM end the match with its report
    so far: both raise KeyboardInterrupt in the main thread; ``terminated``: SIGTERM came. :meth:`restore` puts
    the old handlers back (tests run the command in-process)."""

    def __init__(self) -> None:
        import signal
        import threading

        self.terminated = False
        self._old: tuple[Any, Any] | None = None
        if threading.current_thread() is threading.main_thread():
            self._old = (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM))
            signal.signal(signal.SIGINT, signal.default_int_handler)
            signal.signal(signal.SIGTERM, self._term)

    def _term(self, signum: int, frame: Any) -> None:
        self.terminated = True
        raise KeyboardInterrupt

    def restore(self) -> None:
        import signal

        if self._old is not None:
            signal.signal(signal.SIGINT, self._old[0])
            signal.signal(signal.SIGTERM, self._old[1])
            self._old = None


def render_report(r: dict[str, Any]) -> str:
    """The report as text: score, goals, fouls, restarts, placements, guard, time per state."""
    lines = [f"match {r['teams']['blue']} (blue) vs {r['teams']['yellow']} (yellow), division {r['division']}, "
             f"seed {r['seed']}" + ("  [interrupted]" if r["interrupted"] else "")]
    lines.append(f"score      blue {r['score']['blue']} - {r['score']['yellow']} yellow"
                 + ("" if r["completed"] else f"   (stopped in {r['stage']})"))
    for g in r["goals"]:
        lines.append(f"  goal     {g['team']} at {g['t']:.1f} s" + (f" (kick by {g['kicking_team']} {g['bot']})"
                                                                  if g.get("bot") is not None else ""))
    for team in ("blue", "yellow"):
        f = r["fouls"][team]
        body = ", ".join(f"{k.lower()} {n}" for k, n in f.items()) or "none"
        lines.append(f"fouls      {team:<6} {body}")
    if r.get("cards"):
        offs = sum(1 for x in r.get("substitutions", []) if x["change"] == "off")
        lines.append("cards      " + ", ".join(f"{team} {r['yellow_cards'][team]} yellow {r['red_cards'][team]} red"
                                              for team in ("blue", "yellow")) + f"; {offs} robots sent off")
    rt = r["restarts_taken"]
    kinds: dict[str, list[int]] = {}
    for x in r["restarts"]:
        k = x["command"].rsplit("_", 1)[0] if x["team"] else x["command"]
        c = kinds.setdefault(k.lower(), [0, 0])
        c[0] += 1 if x["taken"] else 0
        c[1] += 1
    lines.append(f"restarts   {rt['taken']} of {rt['of']} taken in time   "
                 + ", ".join(f"{k} {a}/{b}" for k, (a, b) in sorted(kinds.items())))
    tp = r["team_placements"]
    by_ref = sum(1 for p in r["placements"] if p["team"] is None)
    lines.append(f"placements {tp['ok']} of {tp['of']} by the teams succeeded; {by_ref} by the referee")
    for team in ("blue", "yellow"):
        g = r["guard_corrections"][team]
        late = g["after_grace"]
        rules = ", ".join(f"{k} {n} ({late[k]} after)" for k, n in g["by_rule"].items()) or "none"
        lines.append(f"guard      {team:<6} corrections {rules}, {sum(late.values())} after the "
                     f"{g['grace_seconds']:g} s grace; frames: halt {g['halt']}, stop {g['stop_frames']}")
        for st, d in g["after_grace_by_state"].items():
            lines.append(f"  after grace in {st}: " + ", ".join(f"{k} {n}" for k, n in d.items()))
    lines.append("states     " + ", ".join(f"{k} {v:.0f} s" for k, v in r["state_seconds"].items() if v >= 0.5))
    pl = r.get("planner") or {}
    if pl.get("expansions"):
        for team in ("blue", "yellow"):
            s = pl.get(team)
            if s is not None:
                lines.append(f"planner    {team:<6} {pl['expansions']} expansions a frame: followed a plan "
                             f"{s['followed']} frames, tactics {s['reactive']}; {s['trees']} trees "
                             f"({s['trees_reaching_goal']} reached the goal)")
    speed = f", x{r['speed']:.1f} real time" if r.get("speed") else ""
    lines.append(f"frames     {r['frames']} ({r['simulated_seconds']:.0f} s simulated, {r['late_frames']} late"
                 f"{speed}), digest {r['digest']}")
    if "ball_events" in r:  # a real simulator: what our auto-referee saw, the teams' loops
        sim = r["simulator"]
        outs = [e for e in r["ball_events"] if e["kind"] != "POSSIBLE_GOAL"]
        goals = [e for e in r["ball_events"] if e["kind"] == "POSSIBLE_GOAL"]
        lines.append(f"simulator  vision {sim['vision']}, radio {sim['radio']}, game controller {sim['gc']}, "
                     f"field {sim['field'][0]:g} x {sim['field'][1]:g} m")
        lines.append(f"ball       {len(goals)} possible goals, {len(outs)} ball-outs reported by our auto-referee"
                     + (f"; {len(r['events_rejected'])} events rejected" if r.get("events_rejected") else ""))
        for team, lp in r["team_loops"].items():
            wd = ", ".join(f"{k} {n}" for k, n in sorted(lp["watchdog"].items())) or "none"
            lines.append(f"loop       {team:<6} {lp['frames']} frames, {lp['late_frames']} late, watchdog stops "
                         f"{wd}; tactics {lp['plan_time_mean_ms']:.1f} ms mean, {lp['plan_time_max_ms']:.0f} ms max")
    return "\n".join(lines)


class _Recorder:
    """Vision (every frame) and referee (10 Hz and on every change) of the match as an SSL log."""

    def __init__(self, path: str, mt: Any) -> None:
        from runtime.radio.ssllog import SslLogWriter

        self.mt = mt
        self.w = SslLogWriter(path)
        self.n = 0
        self._last = -1
        from runtime.radio.ssllog import MESSAGE_SSL_VISION_2014, LogRecord
        from runtime.radio.vision import encode_geometry

        self.w.write(LogRecord(self._ns(), MESSAGE_SSL_VISION_2014, encode_geometry(mt.fld)))

    def _ns(self) -> int:
        from .controller import EPOCH_US

        return (EPOCH_US + int(round(self.mt.world.state().t * 1e6))) * 1000

    def frame(self) -> None:
        from runtime.radio.ssllog import MESSAGE_SSL_REFBOX_2013, MESSAGE_SSL_VISION_2014, LogRecord
        from runtime.radio.vision import encode_detection

        ws = self.mt.world.state()
        ns = self._ns()
        self.w.write(LogRecord(ns, MESSAGE_SSL_VISION_2014, encode_detection(
            ws.t, frame_number=self.n, robots=[(rid, r.x, r.y, r.theta) for rid, r in sorted(ws.robots.items())],
            balls=[(ws.ball.x, ws.ball.y)])))
        ref = self.mt.ref_bytes
        if ref and (self.n % 6 == 0 or self.mt.gc.counter != self._last):
            self.w.write(LogRecord(ns, MESSAGE_SSL_REFBOX_2013, ref))
            self._last = self.mt.gc.counter
        self.n += 1

    def close(self) -> None:
        self.w.close()
