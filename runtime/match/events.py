"""Game events: what an auto-referee reports and a game controller decides from.

A :class:`GameEvent` is the project's plain value for one event; its ``kind`` is the name of the league's
``GameEvent.Type`` (``BALL_LEFT_FIELD_TOUCH_LINE``, ``POSSIBLE_GOAL``, ...), so :func:`to_proto` /
:func:`from_proto` translate it to and from ``ssl_gc_game_event.proto`` without a table of our own names.
Positions are metres in SSL-Vision coordinates (the game controller's frame), ``team`` is the team the event
is *by* (the one that committed the foul, touched the ball last, or scored).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from runtime.radio.proto import ssl_gc_common_pb2, ssl_gc_game_event_pb2
from runtime.world.types import Team

_PB = ssl_gc_game_event_pb2.GameEvent
_TYPES = _PB.DESCRIPTOR.enum_types_by_name["Type"]
KINDS: frozenset[str] = frozenset(v.name for v in _TYPES.values)

# the oneof field of each kind we send or read (the proto names most fields after the type in lower case)
_FIELD: dict[str, str] = {
    "BALL_LEFT_FIELD_TOUCH_LINE": "ball_left_field_touch_line",
    "BALL_LEFT_FIELD_GOAL_LINE": "ball_left_field_goal_line",
    "AIMLESS_KICK": "aimless_kick",
    "POSSIBLE_GOAL": "possible_goal",
    "GOAL": "goal",
    "INVALID_GOAL": "invalid_goal",
    "NO_PROGRESS_IN_GAME": "no_progress_in_game",
    "BOT_TOO_FAST_IN_STOP": "bot_too_fast_in_stop",
    "DEFENDER_TOO_CLOSE_TO_KICK_POINT": "defender_too_close_to_kick_point",
    "DEFENDER_IN_DEFENSE_AREA": "defender_in_defense_area",
    "ATTACKER_TOUCHED_BALL_IN_DEFENSE_AREA": "attacker_touched_ball_in_defense_area",
    "ATTACKER_TOO_CLOSE_TO_DEFENSE_AREA": "attacker_too_close_to_defense_area",
    "ATTACKER_DOUBLE_TOUCHED_BALL": "attacker_double_touched_ball",
    "BOT_CRASH_UNIQUE": "bot_crash_unique",
    "BOT_CRASH_DRAWN": "bot_crash_drawn",
    "TOO_MANY_ROBOTS": "too_many_robots",
    "PLACEMENT_SUCCEEDED": "placement_succeeded",
    "PLACEMENT_FAILED": "placement_failed",
    "BOT_INTERFERED_PLACEMENT": "bot_interfered_placement",
    "PENALTY_KICK_FAILED": "penalty_kick_failed",
    "BOT_KICKED_BALL_TOO_FAST": "bot_kicked_ball_too_fast",
    "MULTIPLE_FOULS": "multiple_fouls",
    "MULTIPLE_CARDS": "multiple_cards",
}
# fields of the messages that hold the event's robot and its place (the rest go through ``details``)
_BOT_FIELD = {"BOT_CRASH_UNIQUE": "violator", "POSSIBLE_GOAL": "kicking_bot", "GOAL": "kicking_bot",
              "INVALID_GOAL": "kicking_bot"}
_NO_TEAM = frozenset({"NO_PROGRESS_IN_GAME", "BOT_CRASH_DRAWN"})

# Fouls the game goes on after (counted, no stop), as the game controller handles them.
NON_STOPPING = frozenset({"BOT_CRASH_UNIQUE", "BOT_CRASH_DRAWN", "ATTACKER_TOUCHED_BALL_IN_DEFENSE_AREA",
                          "BOT_KICKED_BALL_TOO_FAST", "BOT_TOO_FAST_IN_STOP", "DEFENDER_TOO_CLOSE_TO_KICK_POINT",
                          "BOT_INTERFERED_PLACEMENT"})
# Events that are fouls (the report counts them per team and kind)
FOULS = NON_STOPPING | frozenset({"DEFENDER_IN_DEFENSE_AREA", "ATTACKER_DOUBLE_TOUCHED_BALL",
                                  "ATTACKER_TOO_CLOSE_TO_DEFENSE_AREA", "TOO_MANY_ROBOTS"})
# Fouls that count toward a team's cards, as the league's controller counts them (its ``incrementsFoulCounter``):
# every third is MULTIPLE_FOULS, a yellow card. A defender's touch in its defense area (a penalty), a double touch
# (a free kick) and too many robots are punished otherwise; BOT_CRASH_DRAWN counts for both teams.
FOUL_COUNTER = frozenset({"ATTACKER_TOUCHED_BALL_IN_DEFENSE_AREA", "BOT_KICKED_BALL_TOO_FAST",
                          "ATTACKER_TOO_CLOSE_TO_DEFENSE_AREA", "BOT_INTERFERED_PLACEMENT", "BOT_CRASH_DRAWN",
                          "BOT_CRASH_UNIQUE", "BOT_TOO_FAST_IN_STOP", "DEFENDER_TOO_CLOSE_TO_KICK_POINT",
                          "AIMLESS_KICK", "KEEPER_HELD_BALL", "BOT_DRIBBLED_BALL_TOO_FAR", "BOT_PUSHED_BOT",
                          "BOT_HELD_BALL_DELIBERATELY", "BOT_TIPPED_OVER", "BOUNDARY_CROSSING"})
STOP_RULES = frozenset({"BOT_TOO_FAST_IN_STOP", "DEFENDER_TOO_CLOSE_TO_KICK_POINT"})

_TEAM_PB = {"yellow": ssl_gc_common_pb2.YELLOW, "blue": ssl_gc_common_pb2.BLUE}
_PB_TEAM: dict[int, Team] = {ssl_gc_common_pb2.YELLOW: "yellow", ssl_gc_common_pb2.BLUE: "blue"}


def other(team: Team) -> Team:
    return "yellow" if team == "blue" else "blue"


@dataclass(frozen=True)
class GameEvent:
    """One game event. ``t``: world seconds it was seen; ``details``: the message's other fields (speed, ...)."""

    kind: str
    t: float
    team: Team | None = None
    bot: int | None = None
    location: tuple[float, float] | None = None
    details: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"unknown game event kind {self.kind!r}")

    @property
    def is_foul(self) -> bool:
        return self.kind in FOULS

    def describe(self) -> str:
        who = f" by {self.team}" + (f" {self.bot}" if self.bot is not None else "") if self.team else ""
        at = f" at ({self.location[0]:.2f}, {self.location[1]:.2f})" if self.location else ""
        return f"{self.kind.lower()}{who}{at}"

    def as_dict(self) -> dict[str, Any]:
        return {"kind": self.kind, "t": round(self.t, 4), "team": self.team, "bot": self.bot,
                "location": [round(v, 4) for v in self.location] if self.location else None,
                "details": {k: (round(v, 4) if isinstance(v, float) else v) for k, v in self.details.items()}}


def to_proto(ev: GameEvent, origin: str | None = None) -> Any:
    """The ``GameEvent`` protobuf message of ``ev`` (``created_timestamp`` from ``ev.t``, microseconds)."""
    name = _FIELD.get(ev.kind)
    if name is None:
        raise ValueError(f"game event {ev.kind} cannot be sent (no message for it here)")
    msg = _PB(type=_PB.Type.Value(ev.kind))
    msg.created_timestamp = max(0, int(round(ev.t * 1e6)))
    if origin is not None:
        msg.origin.append(origin)
    sub = getattr(msg, name)
    sub.SetInParent()
    fields = sub.DESCRIPTOR.fields_by_name
    if ev.kind == "BOT_CRASH_DRAWN":
        for k in ("bot_yellow", "bot_blue"):
            if k in ev.details:
                setattr(sub, k, int(ev.details[k]))
    elif ev.kind not in _NO_TEAM:
        if ev.team is None:
            raise ValueError(f"game event {ev.kind} needs the team it is by")
        sub.by_team = _TEAM_PB[ev.team]
    bot_field = _BOT_FIELD.get(ev.kind, "by_bot")
    if ev.bot is not None and bot_field in fields:
        setattr(sub, bot_field, ev.bot)
    if ev.location is not None and "location" in fields:
        sub.location.x, sub.location.y = float(ev.location[0]), float(ev.location[1])
    for k, v in ev.details.items():
        if k not in fields or k in ("bot_yellow", "bot_blue"):
            continue
        f = fields[k]
        if f.message_type is not None:  # a Vector2
            getattr(sub, k).x, getattr(sub, k).y = float(v[0]), float(v[1])
        elif f.enum_type is not None:
            setattr(sub, k, _TEAM_PB[v])
        else:
            setattr(sub, k, v)
    return msg


def from_proto(msg: Any, t: float | None = None) -> GameEvent:
    """The :class:`GameEvent` of a ``GameEvent`` protobuf message (the game controller's own events too)."""
    kind = _TYPES.values_by_number[msg.type].name if msg.HasField("type") else "UNKNOWN_GAME_EVENT_TYPE"
    which = msg.WhichOneof("event")
    when = t if t is not None else msg.created_timestamp / 1e6
    if which is None:
        return GameEvent(kind, when)
    sub = getattr(msg, which)
    team: Team | None = None
    bot = None
    loc = None
    details: dict[str, Any] = {}
    for f, v in sub.ListFields():
        if f.name == "by_team":
            team = _PB_TEAM.get(v)
        elif f.name == _BOT_FIELD.get(kind, "by_bot"):
            bot = int(v)
        elif f.name == "location":
            loc = (float(v.x), float(v.y))
        elif f.message_type is not None and f.message_type.name == "Vector2":
            details[f.name] = (float(v.x), float(v.y))
        elif f.enum_type is not None and f.enum_type.name == "Team":
            details[f.name] = _PB_TEAM.get(v)
        elif f.message_type is None and not f.is_repeated:
            details[f.name] = v
    return GameEvent(kind, when, team, bot, loc, details)
