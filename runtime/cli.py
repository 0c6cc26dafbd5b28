"""`tactic sim`: run a scene forward without planning (the reactive STP baseline), print the timeline of
skill switches, write the trajectory (JSON) and a picture or animation of the field.

    tactic sim examples/attacker.scene                      # the scene's own assignment
    tactic sim attacker --scene examples/attacker.scene     # put tactic `attacker` on our robot 0
    tactic sim pass_and_shoot --scene examples/pass_and_shoot.scene -o run.json --picture run.svg
    tactic sim tactics/attacker.tactic --tactic attacker     # on an empty field with the ball, no scene

WHAT is a file or folder to compile, or the name of a tactic, play or playbook. With a name, that one
replaces the scene's assignment (see runtime.simulate.override: a tactic goes on our robot ``--robot``,
default the lowest-numbered; a play or a playbook on all our robots). With a file, the scene's own assignment runs
when the file holds the scene; otherwise the one tactic or play the file declares is put on the scene.
Exit codes: 0 ran, 1 errors in the user's files (diagnostics printed), 2 wrong usage.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

SIM_SUFFIXES = (".tactic", ".scene")


def register_commands(sub: Any) -> None:
    p = sub.add_parser(
        "sim", help="run a scene forward (no planning): timeline, trajectory, picture",
        description="Run a scene forward without planning: every robot follows its tactic, path or velocity "
        "profile. Prints the skill switches over time (who, when, from, to, why, probability), and writes the "
        "trajectory JSON and a picture. WHAT is a .tactic/.scene file or folder, or the name of a tactic or "
        "play to put on the scene's robots instead of its own assignment. Exit 0 when it ran, 1 on errors in "
        "the files, 2 on usage errors. A playbook's name runs the playbook on the scene's robots (plays chosen "
        "every frame by the game state of the scene's referee lines).")
    p.add_argument("what", metavar="TACTIC_OR_PLAY_OR_FILE",
                   help="a .scene/.tactic file or folder, or the name of a tactic, play or playbook")
    p.add_argument("--scene", help="scene name, or a path to a .scene file (default: the only scene found)")
    p.add_argument("--lib", action="append", default=[], metavar="PATH",
                   help="more .tactic files or folders to look names up in (repeatable)")
    p.add_argument("--tactic", metavar="NAME", dest="tactic_name",
                   help="run this tactic of the files: on an empty field (our robot 0 at (-1 m, 0 m) facing the "
                   "ball on the centre spot) unless --scene names a scene to put it on")
    p.add_argument("--robot", type=int, default=None, metavar="N",
                   help="with a tactic name: the shirt number of our robot that runs it (default: the lowest)")
    p.add_argument("--seconds", type=float, default=None, help="how long to run (default: the scene's duration)")
    p.add_argument("--seed", type=int, default=None, help="random seed (default: the scene's seed)")
    p.add_argument("--stop-at-goal", action="store_true", help="stop as soon as the scene's goal holds")
    p.add_argument("-o", "--output", metavar="FILE", help="write the trajectory JSON here")
    p.add_argument("--picture", metavar="FILE", help="write a picture of the field with the paths (.svg)")
    p.add_argument("--animation", metavar="FILE", help="write an animation of the run (.html)")
    p.add_argument("--no-contacts", action="store_true", help="leave the contact list out of the trajectory")
    p.add_argument("--format", choices=["text", "json"], default="text",
                   help="timeline and summary as text (default) or JSON on stdout")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress indication")
    p.set_defaults(func=cmd_sim)


def _is_path_like(s: str) -> bool:
    return s.endswith(SIM_SUFFIXES) or "/" in s or "\\" in s or s in (".", "..")


def _same_file(a: str, b: str) -> bool:
    return bool(a) and bool(b) and Path(a).resolve() == Path(b).resolve()


def _inside(file: str, root: str) -> bool:
    r = Path(root).resolve()
    f = Path(file).resolve()
    return f == r or (r.is_dir() and r in f.parents)


def _pick_scene(lib: Any, scene_arg: str | None, scene_file: str | None, what_file: str | None) -> Any:
    from tactic_dsl.cli import UsageError
    from tactic_dsl.diagnostics import did_you_mean

    scenes = lib.scenes
    if scene_file is not None:
        own = [s for s in scenes.values() if _same_file(s.file, scene_file)]
        if len(own) != 1:
            names = ", ".join(s.name for s in own)
            raise UsageError(f"`{scene_file}` must hold exactly one scene, it holds {len(own)}"
                             + (f" ({names}): pass the file as WHAT and the name with --scene" if own else ""))
        return own[0]
    if scene_arg is not None:
        if scene_arg not in scenes:
            hint = did_you_mean(scene_arg, scenes) or f"scenes found: {', '.join(sorted(scenes)) or 'none'}"
            raise UsageError(f"no scene `{scene_arg}`; {hint}")
        return scenes[scene_arg]
    cands = list(scenes.values())
    if what_file is not None:
        cands = [s for s in cands if _inside(s.file, what_file)] or cands
    if len(cands) != 1:
        listed = ", ".join(sorted(s.name for s in cands)) or "none"
        raise UsageError(f"pick a scene with --scene NAME or --scene FILE (scenes found: {listed})")
    return cands[0]


def _pick_override(lib: Any, scene: Any, what: str, what_file: str | None) -> str | None:
    """The tactic or play to put on the scene, or None for the scene's own assignment."""
    from tactic_dsl.cli import UsageError
    from tactic_dsl.diagnostics import did_you_mean

    if what_file is None:
        if what in lib.tactics or what in lib.plays or what in lib.playbooks:
            return what
        names = list(lib.tactics) + list(lib.plays) + list(lib.playbooks)
        hint = did_you_mean(what, names) or (f"tactics: {', '.join(sorted(lib.tactics)) or 'none'}; plays: "
                                             f"{', '.join(sorted(lib.plays)) or 'none'}")
        raise UsageError(f"`{what}` is neither a file nor a tactic or play in the files given; {hint} "
                         "(add the file that declares it with --lib PATH)")
    if _inside(scene.file, what_file):
        return None
    declared = sorted([t.name for t in lib.tactics.values() if _inside(t.file, what_file)]
                      + [p.name for p in lib.plays.values() if _inside(p.file, what_file)]
                      + [b.name for b in lib.playbooks.values() if _inside(b.file, what_file)])
    if len(declared) == 1:
        return declared[0]
    if not declared:
        raise UsageError(f"`{what}` declares no tactic or play (and does not hold scene `{scene.name}`)")
    raise UsageError(f"`{what}` declares several tactics and plays ({', '.join(declared)}): name one, e.g. "
                     f"`tactic sim {declared[0]} --scene {scene.file} --lib {what}`")


def cmd_sim(args: argparse.Namespace) -> int:
    from tactic_dsl.cli import EXIT_OK, EXIT_PROBLEMS, ProgressBar, UsageError, print_diagnostics, write_atomic
    from tactic_dsl.compiler import compile_paths

    from .pictures.animation import animation_html
    from .pictures.trajectory import skills_of, trajectory_svg
    from .scene import SceneError, build_scene
    from .simulate import describe_agents, override, simulate, trajectory
    from .stp.closures import EvaluationError

    if args.seconds is not None and not (args.seconds >= 0 and args.seconds < 1e6):
        raise UsageError("--seconds must be a non-negative number of seconds")
    for opt, suffixes in (("picture", (".svg",)), ("animation", (".html", ".htm")), ("output", ())):
        val = getattr(args, opt)
        if val is None:
            continue
        if suffixes and not val.lower().endswith(suffixes):
            raise UsageError(f"--{opt} writes {suffixes[0]} files, not `{val}`")
        parent = Path(val).parent
        if not parent.is_dir():
            raise UsageError(f"output folder `{parent}` does not exist")
    paths: list[str] = []
    what_file = None
    if Path(args.what).exists():
        what_file = args.what
        paths.append(args.what)
    elif _is_path_like(args.what):
        raise UsageError(f"`{args.what}` does not exist")
    scene_file = None
    if args.scene is not None and (Path(args.scene).is_file() or _is_path_like(args.scene)):
        if not Path(args.scene).is_file():
            raise UsageError(f"scene file `{args.scene}` does not exist")
        scene_file = args.scene
        paths.append(args.scene)
    for lp in args.lib:
        if not Path(lp).exists():
            raise UsageError(f"`{lp}` does not exist")
        paths.append(lp)
    if args.tactic_name is not None and what_file is None:
        raise UsageError("--tactic NAME goes with the file that declares the tactic: "
                         f"`tactic sim FILE.tactic --tactic {args.tactic_name}`")
    if not paths:
        raise UsageError("give a scene: a .scene file as WHAT, or --scene FILE")
    res = compile_paths(paths)
    if res.diagnostics.errors:
        return print_diagnostics(res.diagnostics, res.sources, args.format)
    if res.diagnostics.warnings and args.format == "text":
        print_diagnostics(res.diagnostics, res.sources, "text")
    lib = res.library
    if args.tactic_name is not None:
        tactic = lib.tactics.get(args.tactic_name)
        if tactic is None:
            from tactic_dsl.diagnostics import did_you_mean

            raise UsageError(f"no tactic `{args.tactic_name}` in `{args.what}`; " + (
                did_you_mean(args.tactic_name, lib.tactics) or f"tactics: {', '.join(sorted(lib.tactics)) or 'none'}"))
        if args.scene is None:
            scene = empty_field_scene(tactic, args.robot)
            name = None
        else:
            scene = _pick_scene(lib, None if scene_file else args.scene, scene_file, None)
            name = tactic.name
    else:
        scene = _pick_scene(lib, None if scene_file else args.scene, scene_file, what_file)
        name = _pick_override(lib, scene, args.what, what_file)
    if args.robot is not None and (name is None or name not in lib.tactics) and args.tactic_name is None:
        raise UsageError("--robot goes with the name of a tactic to put on that robot")
    try:
        if name is not None:
            scene = override(scene, lib, name, args.robot)
        run = build_scene(scene, lib)
    except SceneError as e:
        print(f"tactic: error: {e}", file=sys.stderr)
        return EXIT_PROBLEMS
    seconds = scene.duration if args.seconds is None else args.seconds
    seed = scene.seed if args.seed is None else args.seed
    progress = ProgressBar("simulating", not args.quiet, unit=" s")
    try:
        sim = simulate(run, seed, seconds, stop_at_goal=args.stop_at_goal, progress=progress)
    except EvaluationError as e:
        progress.close()
        print(f"tactic: error: while running scene `{scene.name}`: {e}", file=sys.stderr)
        return EXIT_PROBLEMS
    progress.close()
    doc = trajectory(sim, include_contacts=not args.no_contacts)
    pic = {**doc, "skills": skills_of(run.controller.tactic_agents())}  # the pictures' timeline names skills
    written = []
    if args.output:
        write_atomic(Path(args.output), json.dumps(doc, indent=None, separators=(",", ":")) + "\n")
        written.append(args.output)
    if args.picture:
        write_atomic(Path(args.picture), trajectory_svg(pic))
        written.append(args.picture)
    if args.animation:
        write_atomic(Path(args.animation), animation_html(pic))
        written.append(args.animation)
    agents = describe_agents(run)
    if args.format == "json":
        summary = {k: doc[k] for k in ("scene", "seed", "dt", "seconds", "duration", "switches", "goal", "finished",
                                       "expectations")}
        summary["robots"] = [{"name": r["name"], "behaviour": r["behaviour"]} for r in doc["robots"]]
        summary["start"] = {str(k): v for k, v in sim.states[0].items()} if sim.states else {}
        last = sim.rollout.frames[-1]
        summary["end"] = {"t": last.t, "ball": [last.ball.x, last.ball.y],
                          "states": {str(k): v for k, v in sim.states[-1].items()} if sim.states else {}}
        summary["written"] = written
        print(json.dumps(summary, indent=2))
        return EXIT_OK
    _print_text(sim, doc, agents, written)
    return EXIT_OK


EMPTY_FIELD_ROBOT = (-1.0, 0.0)  # where `--tactic NAME` without a scene puts our robot (the ball: centre spot)


def empty_field_scene(tactic: Any, robot: int | None = None) -> Any:
    """A scene for `tactic sim FILE --tactic NAME`: division B, no opponents, the ball at rest on the centre
    spot and our robot (shirt number ``robot``, default 0) 1 m behind it facing it, running the tactic with
    its parameters' defaults; 5 s, seed 0. Refused (a usage error) when a parameter has no default."""
    from tactic_dsl import model as m
    from tactic_dsl.cli import UsageError

    missing = [p.name for p in tactic.params if p.default is None]
    if missing:
        raise UsageError(f"tactic `{tactic.name}` needs {', '.join(f'`{n}`' for n in missing)} (no default): give "
                         "it in a scene (`robot 0 at (x, y) runs ...`) and pass --scene FILE")
    x, y = EMPTY_FIELD_ROBOT
    rid = 0 if robot is None else robot
    return m.Scene(name=f"{tactic.name} on an empty field", ball=(0.0, 0.0),
                   robots=[m.Placement(opponent=False, id=rid, x=x, y=y, theta=0.0,
                                       behaviour=m.Runs(tactic=tactic.name))],
                   file=tactic.file, line=tactic.line)


def why_text(clause: str) -> str:
    """A clause's text as a reason: ``when has_ball``, ``after 3 s``, ``otherwise``."""
    if clause == "otherwise" or clause.startswith(("after ", "play ", "robots changed", "the referee's goalkeeper",
                                                   "no entry applies")):
        return clause
    return f"when {clause}"


def _print_text(sim: Any, doc: dict[str, Any], agents: dict[Any, str], written: list[str]) -> None:
    sc = doc["scene"]
    ro = sim.rollout
    out = sys.stdout
    print(f"scene `{sc['name']}` ({sc['file']}:{sc['line']}), seed {doc['seed']}, {doc['seconds']:g} s "
          f"at {1 / doc['dt']:.0f} Hz", file=out)
    for rid, what in sorted(agents.items()):
        print(f"  {str(rid):<8} {what}", file=out)
    print(file=out)
    rows = [("time", "robot", "tactic", "from", "to", "p", "why")]
    start = sim.states[0] if sim.states else {}
    tactic_of = {a.robot: a.tactic.tactic.name for a in sim.run.controller.tactic_agents()}
    t0 = ro.frames[0].t
    for rid, st in sorted(start.items()):
        rows.append((f"{t0:.3f}", str(rid), tactic_of.get(rid, ""), "-", st, "", "start"))
    for s in ro.switches:
        rows.append((f"{s.t:.3f}", str(s.robot), s.tactic, s.source, s.target, f"{s.probability:.2f}",
                     why_text(s.why)))
    widths = [max(len(r[i]) for r in rows) for i in range(6)]
    for r in rows:
        cells = [r[0].rjust(widths[0])] + [r[i].ljust(widths[i]) for i in range(1, 6)]
        print("  " + "  ".join(cells) + "  " + r[6], file=out)
    print(file=out)
    last = ro.frames[-1]
    end = f"end at {last.t:.2f} s: ball at ({last.ball.x:.2f}, {last.ball.y:.2f})"
    if ro.stopped_at is not None:
        end += " (stopped: goal reached)"
    print(end, file=out)
    for rid, st in sorted((sim.states[-1] if sim.states else {}).items()):
        fin = sim.finished.get(rid)
        extra = f" ({fin[1]} at {fin[2]:.2f} s)" if fin else ""
        print(f"  {str(rid):<8} in state {st}{extra}", file=out)
    g = doc.get("goal")
    if g:
        at = g["reached_at"]
        print(f"goal `{g['text']}`: " + (f"reached at {at:.2f} s" if at is not None else "not reached"), file=out)
    if sim.expectations:
        print("expectations on this run (scene tests judge them over seeds):", file=out)
        for e in sim.expectations:
            print(f"  {'held  ' if e['held'] else 'FAILED'} line {e['line']}: {e['expectation']}: {e['reason']}",
                  file=out)
    for w in written:
        print(f"wrote {w}", file=out)
