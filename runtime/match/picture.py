"""The match as a trajectory document for the animation page (runtime.pictures.animation).

Frames are kept at 10 per second. Each robot's timeline row shows the game state with the score (``stop 1:0``,
``free kick blue``, ...), so commands and goals read along the strip; every foul and goal is an event on the
row of the robot it names, and so is a robot taken off the field for a card (and back); the page's notes list
the final score, the fouls and the cards per team.
"""

from __future__ import annotations

from typing import Any

from runtime.world.types import Team

from .match import Match

KEEP_EVERY = 6  # of the 60 frames a second


def _label(state: str, score: tuple[int, int]) -> str:
    return f"{state.replace('_', ' ')} {score[0]}:{score[1]}"


def match_doc(mt: Match) -> dict[str, Any]:
    fld = mt.fld
    kept = mt.result.frames_kept[::KEEP_EVERY]
    names = sorted({n for fr in kept for n in fr.robots})
    frames = []
    for fr in kept:
        label = _label(fr.command, fr.score)
        frames.append({"t": fr.t, "ball": [fr.ball[0], fr.ball[1], 0.0, 0.0, fr.ball[2]],
                       "robots": {n: [x, y, th, 0.0, 0.0, 0.0, False] for n, (x, y, th) in fr.robots.items()},
                       "states": {n: label for n in fr.robots}})
    switches: list[dict[str, Any]] = []
    for e in mt.gc.events:
        if e.team is None or e.bot is None:
            continue
        switches.append({"t": e.t, "robot": f"{e.team}{e.bot}", "from": "", "to": e.kind.lower(),
                         "why": "goal" if e.kind == "GOAL" else "foul" if e.is_foul else "referee",
                         "probability": 1.0})
    for sub in mt.substitutions:  # a robot taken off for a card (and back): on its own row
        switches.append({"t": sub["t"], "robot": f"{sub['team']}{sub['robot']}", "from": "",
                         "to": {"leaving": "leaves the field", "off": "off the field", "back": "back on the field",
                                "stays": "stays on"}[sub["change"]], "why": "card", "probability": 1.0})
    switches.sort(key=lambda s: s["t"])
    gc = mt.gc
    notes = [f"score blue {gc.score['blue']} - {gc.score['yellow']} yellow"]
    for team in ("blue", "yellow"):
        f = gc.fouls[team]
        notes.append(f"fouls {team}: " + (", ".join(f"{k.lower()} {n}" for k, n in sorted(f.items())) or "none"))
    teams: tuple[Team, Team] = ("blue", "yellow")
    for team in teams:
        if gc.yellow_cards[team] or gc.red_cards[team]:
            notes.append(f"cards {team}: {gc.yellow_cards[team]} yellow, {gc.red_cards[team]} red")
    dur = kept[-1].t - kept[0].t if kept else 0.0
    return {
        "format": "tactic-sim-trajectory", "version": 1, "kind": "match",
        "scene": {"name": f"match {mt.result.teams['blue']} vs {mt.result.teams['yellow']}",
                  "division": mt.cfg.division},
        "seed": mt.cfg.seed, "dt": mt.cfg.dt * KEEP_EVERY, "seconds": dur, "duration": dur,
        "stopped_at_goal": None,
        "field": {"length": fld.length, "width": fld.width, "goal_width": fld.goal_width,
                  "goal_depth": fld.goal_depth, "defense_depth": fld.defense_depth,
                  "defense_width": fld.defense_width, "center_radius": fld.center_radius,
                  "margin_touch": fld.margin_touch, "margin_goal": fld.margin_goal, "ball_radius": 0.0215},
        "teams": {"ours": "blue", "theirs": "yellow"},
        "robots": [{"name": n, "team": "blue" if n.startswith("blue") else "yellow",
                    "id": int(n.removeprefix("blue").removeprefix("yellow")), "ours": n.startswith("blue"),
                    "planned": False, "behaviour": "", "radius": 0.09, "center_to_dribbler": 0.073}
                   for n in names],
        "frames": frames, "switches": switches, "goal": None, "finished": {}, "expectations": [], "contacts": [],
        "notes": notes,
    }
