"""How much faster than real time a match runs: simulated seconds per CPU second of `tactic match`'s loop.

    python benchmarks/match_speed.py [--division A|B] [--half SECONDS] [--seeds N] [--plan EXPANSIONS]

Prints one line per seed (simulated s, CPU s, ratio) and the mean ratio. CPU time, not wall time: the figure
does not depend on what else runs on the machine (wall time does; `tactic match` reports both).
"""

from __future__ import annotations

import argparse
import time

from runtime.match.match import Match, MatchConfig, load_team
from runtime.world.types import Team


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--division", choices=["A", "B"], default="B")
    ap.add_argument("--half", type=float, default=30.0, help="seconds per half (default 30)")
    ap.add_argument("--seeds", type=int, default=2)
    ap.add_argument("--plan", type=int, default=0, help="BK-BGT expansions per team per frame (default 0: none)")
    ap.add_argument("--plan-team", choices=["both", "blue", "yellow"], default="both")
    a = ap.parse_args()
    teams: tuple[Team, ...] = ("blue", "yellow") if a.plan_team == "both" else (a.plan_team,)
    n = 11 if a.division == "A" else 6
    ratios = []
    for seed in range(a.seeds):
        mt = Match(MatchConfig(division=a.division, half_seconds=a.half, half_time_seconds=1.0, seed=seed,
                               plan=a.plan, plan_teams=teams),
                   load_team("blue", ["tactics"], None, n), load_team("yellow", ["tactics"], None, n))
        c0 = time.process_time()
        res = mt.run()
        cpu = time.process_time() - c0
        ratios.append(res.simulated_seconds / cpu)
        print(f"seed {seed}: {res.simulated_seconds:.1f} s simulated in {cpu:.2f} s CPU: x{ratios[-1]:.1f} "
              f"({res.frames} frames, {1000 * cpu / res.frames:.2f} ms CPU per frame)")
    planned = f", --plan {a.plan} ({a.plan_team})" if a.plan else ""
    print(f"division {a.division} {n} v {n}{planned}: x{sum(ratios) / len(ratios):.1f} real time per CPU second (mean)")


if __name__ == "__main__":
    main()
