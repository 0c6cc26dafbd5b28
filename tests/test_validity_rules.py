"""Validity.check, written for speed (chained comparisons, the defense areas as unpacked boxes), names the same
first broken rule as the rules read plainly: over random states, the field's own ``Region.contains`` and ``abs``."""

from __future__ import annotations

import math
from types import MappingProxyType

import numpy as np

from runtime.planner.problem import Rules, Validity
from runtime.world import BallState, Field, RobotId, RobotState, WorldState
from runtime.world.types import Contact


def _plain(v: Validity, ws: WorldState, contacts: list[Contact]) -> tuple[str, str] | None:
    r = v.rules
    if r.max_collision_speed is not None:
        ours = {str(o) for o in v.ours}
        opp = "yellow" if v.ours[0].team == "blue" else "blue"
        for c in contacts:
            if c.relative_speed > r.max_collision_speed and (
                    (c.a in ours and c.b.startswith(opp)) or (c.b in ours and c.a.startswith(opp))):
                return "collision", c.a if c.a in ours else c.b
    f = v.field
    if r.inside_walls:
        if abs(ws.ball.x) > f.wall_x or abs(ws.ball.y) > f.wall_y:
            return "walls", "ball"
        for rid, s in ws.robots.items():
            if abs(s.x) > f.wall_x or abs(s.y) > f.wall_y:
                return "walls", str(rid)
    for rid in v.ours:
        s = ws.robots.get(rid)
        if rid == v.goalkeeper or s is None:
            continue
        if r.defense_area and f.regions["own_defense_area"].contains(s.x, s.y):
            return "defense_area", str(rid)
        if r.opponent_defense_area and f.regions["opponent_defense_area"].contains(s.x, s.y):
            return "opponent_defense_area", str(rid)
    return None


def test_check_names_the_rule_the_plain_reading_names() -> None:
    field = Field.division("B")
    rng = np.random.default_rng(4)
    ids = [RobotId("blue", k) for k in range(6)] + [RobotId("yellow", k) for k in range(6)]
    ours = tuple(ids[:6])
    seen: set[str] = set()
    for rules in (Rules(), Rules(opponent_defense_area=True), Rules(defense_area=False, opponent_defense_area=True),
                  Rules(inside_walls=False, opponent_defense_area=True), Rules(max_collision_speed=None)):
        for keeper in (None, ours[0]):
            v = Validity(field, rules, ours, keeper)
            for _ in range(1500):
                robots = {}
                for rid in ids:
                    if rng.random() < 0.2:  # about a defense area
                        x = float(rng.choice([-1.0, 1.0]) * rng.uniform(field.half_length - 1.4, field.half_length))
                        y = float(rng.uniform(-1.2, 1.2))
                    else:
                        x = float(rng.uniform(-1.03, 1.03) * field.wall_x)
                        y = float(rng.uniform(-1.03, 1.03) * field.wall_y)
                    if rng.random() < 0.003:
                        x = float(rng.choice([math.nan, math.inf]))
                    if rng.random() < 0.3:
                        robots[rid] = RobotState(x, y, 0.0)
                    elif rng.random() < 0.95:
                        robots[rid] = RobotState(x * 0.9, y * 0.9, 0.0)
                bx = float(rng.uniform(-1.01, 1.01) * field.wall_x)
                ws = WorldState(0.0, BallState(bx, 0.0), MappingProxyType(robots))
                contacts = [Contact(str(ids[int(rng.integers(12))]), str(ids[int(rng.integers(12))]), 0.1,
                                    float(rng.uniform(0.0, 3.0))) for _ in range(int(rng.integers(3)))]
                got = v.check(ws, contacts)
                assert got == _plain(v, ws, contacts)
                seen.add(got[0] if got else "valid")
    assert seen == {"valid", "collision", "walls", "defense_area", "opponent_defense_area"}
