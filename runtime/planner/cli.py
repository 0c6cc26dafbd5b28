"""`tactic plan`: plan a scene's tactics to its goal with BK-BGT or BK-RRT; write the plan and a picture."""

from __future__ import annotations

import argparse
import inspect
import json
import sys
from pathlib import Path
from typing import Any


def register_commands(sub: Any) -> None:
    p = sub.add_parser("plan", help="plan tactics to a goal with BK-BGT / BK-RRT",
                       description="Search over the executions of a scene's tactics (BK-BGT or BK-RRT in the "
                       "simulated world) for a way to reach the goal, then replay the plan open loop (our robots "
                       "get the plan's commands, the opponents their own behaviour with fresh random draws). Exit 0 "
                       "when solved and the replay reaches the goal, 1 when not solved or on errors in the files, 2 "
                       "on usage errors, 3 when solved but the plan's open-loop replay misses the goal (the plan "
                       "relied on the opponents' random choices or on contacts the replay does not repeat; with "
                       "--no-replay the replay is not run and a solved plan exits 0).")
    p.add_argument("file", help="a .tactic or .scene file with the scene (and what it uses)")
    p.add_argument("--scene", help="scene name in FILE, or a path to a .scene file (default: the only scene)")
    p.add_argument("--goal", help="goal condition, e.g. 'ball_in(opponent_goal)' (default: the scene's goal)")
    from .planners import PLANNERS

    p.add_argument("--planner", choices=sorted(PLANNERS), default="bgt", help="search algorithm (default bgt)")
    p.add_argument("--iterations", type=int, default=20000, help="expansion budget (default 20000)")
    p.add_argument("--time", type=float, default=None, metavar="S", help="wall-time budget in seconds")
    p.add_argument("--nodes", type=int, default=None, help="tree-size budget")
    p.add_argument("--seed", type=int, default=None, help="random seed (default: the scene's seed)")
    p.add_argument("--horizon", type=float, default=None, metavar="S",
                   help="longest plan considered, simulated seconds (default: the scene's duration)")
    p.add_argument("--mu", type=float, default=100.0,
                   help="BK-BGT balance constant: widen when decision depth / branching exceeds it (default 100, "
                   "Zickler's value)")
    p.add_argument("--continuation", choices=["busy", "decision"], default="decision",
                   help="forced continuation: on through deterministic frames up to 1 s or until the decision is "
                   "due, so a decision is followed to its outcome (default), or while the tactics are busy (Zickler's)")
    p.add_argument("--decision-frames", type=float, default=50.0, metavar="K",
                   help="BK-BGT progressive widening: a decision is re-sampled about every K frames explored below "
                   "it (default 50); 0: off, Zickler's plain mu rule (docs/planner.md)")
    from .planners import WIDENING_EXPONENT

    p.add_argument("--widening", type=float, default=WIDENING_EXPONENT, metavar="A",
                   help="BK-BGT progressive widening exponent: a decision with n frames explored below it may have "
                   f"1 + (n / K) ** A children (default {WIDENING_EXPONENT:g}; docs/planner.md)")
    p.add_argument("--goalkeeper", type=int, default=None, metavar="ID",
                   help="shirt number of our goalkeeper, exempt from the defense-area rule (default: the scene's, "
                   "the robot running the `goalkeeper` tactic or a play's `goalkeeper` role); -1: none")
    p.add_argument("--no-replay", action="store_true",
                   help="skip the open-loop replay check (a solved plan then exits 0, never 3)")
    p.add_argument("-o", "--output", help="write the plan JSON here")
    p.add_argument("--picture", help="write an SVG picture of the tree and plan here")
    p.add_argument("--animation", metavar="FILE", help="write an animation of the plan (.html)")
    p.add_argument("--format", choices=["text", "json"], default="text", help="summary format")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_plan)


def load_scene(file: str, scene: str | None) -> Any:
    """Compile FILE (and the scene file, if --scene is a path); return (SceneRun-ready scene, library)."""
    from tactic_dsl.cli import UsageError, UserFileError, print_diagnostics
    from tactic_dsl.compiler import compile_paths

    paths = [file]
    name = scene
    if scene is not None and (scene.endswith(".scene") or scene.endswith(".tactic") or "/" in scene):
        if not Path(scene).exists():
            raise UsageError(f"scene file `{scene}` does not exist")
        paths.append(scene)
        name = None
    for p in paths:
        if not Path(p).exists():
            raise UsageError(f"`{p}` does not exist")
    res = compile_paths(paths)
    if res.diagnostics.errors:
        print_diagnostics(res.diagnostics, res.sources, "text")
        raise UserFileError("the files have errors (see above)")
    lib = res.library
    scenes = lib.scenes
    if scene is not None and name is None:
        own = [s for s in scenes.values() if Path(s.file).resolve() == Path(scene).resolve()]
        if len(own) != 1:
            raise UsageError(f"`{scene}` must hold exactly one scene, it holds {len(own)}")
        return own[0], lib
    if name is None:
        if len(scenes) != 1:
            listed = ", ".join(sorted(scenes)) or "none"
            raise UsageError(f"pick a scene with --scene (scenes found: {listed})")
        return next(iter(scenes.values())), lib
    if name not in scenes:
        from tactic_dsl.diagnostics import did_you_mean

        hint = did_you_mean(name, scenes) or f"scenes found: {', '.join(sorted(scenes)) or 'none'}"
        raise UsageError(f"no scene `{name}`; {hint}")
    return scenes[name], lib


def goal_option(text: str | None) -> tuple[Any, str | None]:
    """Compile a `--goal` condition: (expression tree, text), or (None, None) when not given."""
    from tactic_dsl.cli import UsageError
    from tactic_dsl.compiler import compile_condition
    from tactic_dsl.diagnostics import CompileError, render_all

    if not text:
        return None, None
    try:
        return compile_condition(text, where="--goal"), text
    except CompileError as e:
        print(render_all(e.diagnostics.sorted(), e.sources), file=sys.stderr)
        raise UsageError("--goal is not a valid condition") from None


def cmd_plan(args: argparse.Namespace) -> int:
    from tactic_dsl.cli import ProgressBar, UsageError, UserFileError, write_atomic

    from ..pictures.plan import plan_svg
    from ..scene import SceneError, build_scene
    from ..stp.closures import EvaluationError
    from ..world.types import RobotId
    from . import Budget, Problem, extract, make_planner, replay
    from .planners import PLANNERS

    if args.iterations < 1:
        raise UsageError("--iterations must be at least 1")
    if args.time is not None and args.time <= 0:
        raise UsageError("--time must be positive")
    if not args.widening > 0:
        raise UsageError("--widening must be positive")
    if args.horizon is not None and args.horizon <= 0:
        raise UsageError("--horizon must be positive")
    if args.animation and not args.animation.lower().endswith((".html", ".htm")):
        raise UsageError(f"--animation writes .html files, not `{args.animation}`")
    for out in (args.output, args.picture, args.animation):
        if out and not Path(out).resolve().parent.exists():
            raise UsageError(f"output folder of `{out}` does not exist")
    scene, lib = load_scene(args.file, args.scene)
    goal, goal_text = goal_option(args.goal)
    try:
        run = build_scene(scene, lib)
        keeper: Any = "scene"
        if args.goalkeeper is not None:
            keeper = None if args.goalkeeper < 0 else RobotId("blue", args.goalkeeper)
            if keeper is not None and keeper not in run.world.robot_ids:
                raise UsageError(f"--goalkeeper {args.goalkeeper}: scene `{scene.name}` has no robot {keeper}")
        problem = Problem.from_scene(run, goal, goal_text,
                                     horizon=args.horizon if args.horizon is not None else -1.0,
                                     goalkeeper=keeper)
    except (SceneError, EvaluationError, ValueError) as e:
        raise UserFileError(str(e)) from None
    accepts = inspect.signature(PLANNERS[args.planner]).parameters
    frames = args.decision_frames if args.decision_frames > 0 else None
    options: dict[str, Any] = {k: v for k, v in (("mu", args.mu), ("continuation", args.continuation),
                                                 ("decision_frames", frames), ("widening", args.widening))
                                  if k in accepts}
    planner = make_planner(args.planner, **options)
    seed = scene.seed if args.seed is None else args.seed
    budget = Budget(iterations=args.iterations, seconds=args.time, nodes=args.nodes)
    bar = ProgressBar("planning", not args.quiet, unit=" iterations")
    try:
        result = planner.solve(problem, budget, seed, progress=lambda it, nodes: bar(it, args.iterations,
                                                                                 f", {nodes} nodes"))
    except EvaluationError as e:
        raise UserFileError(f"scene `{scene.name}`: {e}") from None
    finally:
        bar.close()
    plan = extract(problem, result)
    replayed = None
    if result.solved and not args.no_replay:
        fresh = build_scene(scene, lib)
        replayed, _ = replay(plan, Problem.from_scene(fresh, goal, goal_text, goalkeeper=keeper), fresh.world, seed)
    if args.output:
        write_atomic(Path(args.output), plan.model_dump_json(indent=1) + "\n")
    if args.picture:
        write_atomic(Path(args.picture), plan_svg(plan, problem.world.field, result))
    if args.animation:
        from ..pictures.animation import animation_html
        from ..pictures.plan import plan_document

        write_atomic(Path(args.animation), animation_html(plan_document(plan, problem.world.field)))
    s = result.stats
    summary = {
        "scene": scene.name, "goal": problem.goal_text, "planner": planner.name, "seed": seed,
        "solved": result.solved, "time": round(s.elapsed, 4), "iterations": s.iterations, "nodes": s.nodes,
        "rejected": s.rejected, "expansions_per_second": round(s.expansions_per_second, 1),
        "plan_seconds": round(plan.duration, 4), "replay_reaches_goal": replayed, "best_score": plan.best_score,
        "stop": result.stop, "rejections": result.rejections,
    }
    if args.format == "json":
        print(json.dumps(summary, indent=2))
    else:
        state = "solved" if result.solved else "NOT solved (best node kept)"
        print(f"{scene.name}: {state} by {planner.name} in {s.elapsed:.2f} s - {s.iterations} iterations, "
              f"{s.nodes} nodes, {s.expansions_per_second:,.0f} expansions/s; plan {plan.duration:.2f} s"
              + ("" if replayed is None else f"; open-loop replay {'reaches' if replayed else 'MISSES'} the goal"))
        if not result.solved:
            print(f"  stopped: {result.stop}")
            print(f"  best node: goal margin {plan.best_score:.3f} (>= 0 means reached)")
        if s.rejected:
            print(f"  rejected states: {', '.join(f'{k} {v}' for k, v in result.rejections.items() if v)}")
    if replayed is False:
        choices = opponent_choices(problem, result)
        why = (f"; the search's path went through {len(choices)} probabilistic transition(s) of the opponents "
               f"(and their sampled arguments), which the replay draws afresh: {'; '.join(choices[:3])}"
               f"{' ...' if len(choices) > 3 else ''}" if choices else
               "; the path went through no probabilistic transition of the opponents, so the replay differs in "
               "their sampled arguments or the world's contacts")
        print(f"{scene.name}: the plan's open-loop replay MISSES the goal (exit 3): solved in the search, but our "
              f"robots' planned commands with the opponents' own behaviour (seed {seed}) do not reach it{why}. "
              "Closed loop (`tactic run`) replans as the world moves; --no-replay skips this check.", file=sys.stderr)
        return 3
    return 0 if result.solved else 1


def opponent_choices(problem: Any, result: Any) -> list[str]:
    """The opponents' probabilistic transitions on the plan's path, in words (what an open-loop replay redraws)."""
    ours = set(problem.ours)
    out = []
    tree = result.tree
    for j in result.path:
        for sw in tree.switches[j]:
            if sw.robot not in ours and sw.probability < 1:
                out.append(f"{sw.robot.team}{sw.robot.id} {sw.tactic} {sw.source} -> {sw.target} "
                           f"(p {sw.probability:.2f}) at {sw.t:.2f} s")
    return out
