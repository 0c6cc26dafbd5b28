"""`tactic match --plan N`: each team planned by BK-BGT with a budget of N expansions per frame on the virtual
clock: the same seed gives the same match bit for bit, the plans drive the robots, and bad budgets are refused."""

from __future__ import annotations

import subprocess
import sys

import pytest

from runtime.match.match import Match, MatchConfig, MatchError, load_team


def _match(plan: int, teams: tuple[str, ...] = ("blue", "yellow"), seed: int = 5) -> dict:
    blue = load_team("blue", ["tactics"], None, 3)
    yellow = load_team("yellow", ["tactics"], None, 3)
    mt = Match(MatchConfig(half_seconds=4.0, half_time_seconds=0.5, seed=seed, plan=plan,
                           plan_teams=teams), blue, yellow)  # type: ignore[arg-type]
    return mt.run().report()


@pytest.fixture(scope="module")
def planned() -> dict:
    return _match(1)


def test_the_same_seed_gives_the_same_planned_match_bit_for_bit(planned):
    again = _match(1)
    assert again == planned  # the whole report: digest, planner counts, fouls, restarts
    assert planned["completed"] and planned["planner"]["expansions"] == 1


def test_the_plans_drive_the_robots_and_change_the_match(planned):
    for team in ("blue", "yellow"):
        s = planned["planner"][team]
        assert s["cycles"] == planned["frames"]  # one search cycle of the budget a frame
        assert s["followed"] > 0.9 * planned["frames"]  # the robots follow the plans' steps ...
        assert s["reactive"] > 0  # ... and fall back to the tactics where no plan matches (new game states)
    reactive = _match(0)
    assert reactive["planner"] == {"expansions": 0} and reactive["digest"] != planned["digest"]


def test_only_the_named_team_plans():
    r = _match(1, ("yellow",))
    assert r["planner"]["teams"] == ["yellow"] and "blue" not in r["planner"]


def test_a_bad_budget_is_refused_with_what_to_give():
    blue = load_team("blue", ["tactics"], None, 3)
    yellow = load_team("yellow", ["tactics"], None, 3)
    with pytest.raises(MatchError, match="whole number >= 0"):
        Match(MatchConfig(plan=-1), blue, yellow)
    r = subprocess.run([sys.executable, "-m", "tactic_dsl.cli", "match", "--plan", "-3", "--half", "1s"],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "--plan" not in r.stdout and "whole number >= 0" in r.stderr


def test_a_planned_team_sent_a_robot_off_plays_on_with_a_new_planner_for_its_robots():
    blue = load_team("blue", ["tactics"], None, 3)
    yellow = load_team("yellow", ["tactics"], None, 3)
    mt = Match(MatchConfig(half_seconds=5.0, half_time_seconds=0.5, seed=4, plan=1, plan_teams=("blue",)),
               blue, yellow)
    mt.gc.cfg.max_robots = mt.autoref.cfg.max_robots = 3
    first = None
    while mt.step():
        if first is None and mt.gc.command in ("NORMAL_START", "FORCE_START"):
            mt.gc._yellow_card("blue", mt.world.state().t, "test")
            first = mt.planners["blue"]
    r = mt.finish().report()
    assert first is not None and mt.planners["blue"] is not first  # a new planner for the robots it has
    assert [s["change"] for s in r["substitutions"]][:2] == ["leaving", "off"]
    assert r["planner"]["blue"]["cycles"] == r["frames"]  # the replaced planner's frames are counted too
    assert r["completed"]
