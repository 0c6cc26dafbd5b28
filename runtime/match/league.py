"""The league's ssl-game-controller as the match's referee, in the built-in world (``tactic match --gc auto``).

The league's controller decides every command; it runs on loopback with its clock on the CI connection, and
each frame gets the match's time and the world as a tracker frame (``CiInput``) and answers with its
``Referee`` message, which the teams' trackers read. Our auto-referee's events go over the controller's
auto-referee connection, as TIGERs' or ER-Force's would. This class plays the parts a human plays at a real
match: STOP to start, the next stage when a half's time is up (the league's controller leaves that to a human),
and putting the ball on a placement position that no robot of ours can reach yet (after 2 s of placement).
Its bookkeeping (restarts, placements, fouls, time per state) is the built-in controller's, from the commands
the league's controller sends.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from runtime.radio.proto import ssl_gc_api_pb2, ssl_gc_change_pb2, ssl_gc_referee_message_pb2
from runtime.radio.referee import RefereeState, decode_referee
from runtime.world.types import WorldState

from .controller import EPOCH_US, BuiltinController, ControllerConfig, _team_of
from .events import FOULS, GameEvent
from .gcproc import GameControllerProcess
from .rcon import AutoRefClient, CiClient, command_change, tracker_packet

_NEXT_STAGE = {"NORMAL_FIRST_HALF": "NORMAL_HALF_TIME", "NORMAL_HALF_TIME": "NORMAL_SECOND_HALF_PRE",
               "NORMAL_SECOND_HALF": "POST_GAME"}


def write_gc_config(workdir: str, division: str, half_seconds: float) -> None:
    """The controller's config file before it starts: the division, goals approved without a human, the half."""
    cfg = Path(workdir) / "config"
    cfg.mkdir(parents=True, exist_ok=True)
    (cfg / "ssl-game-controller.yaml").write_text(
        "game:\n"
        f"  default-division: DIV_{division}\n"
        "  auto-approve-goals: true\n"
        "  normal:\n"
        f"    half-duration: {int(round(half_seconds))}s\n")


def stage_change(stage: str) -> Any:
    change = ssl_gc_change_pb2.Change()
    change.change_stage_change.new_stage = ssl_gc_referee_message_pb2.Referee.Stage.Value(stage)
    return ssl_gc_api_pb2.Input(change=change)


class LeagueController(BuiltinController):
    """See the module docstring. ``proc``: a started :class:`GameControllerProcess` (``ci=True``)."""

    def __init__(self, config: ControllerConfig, proc: GameControllerProcess, place_ball: Any = None) -> None:
        super().__init__(config, place_ball)
        self.proc = proc
        self.ci = CiClient(port=proc.ports["ci"])
        self._n = 0
        self._bytes = self.ci.tick(EPOCH_US * 1000)
        self.autoref_client = AutoRefClient(port=proc.ports["autoref"], identifier="tactic-dsl")
        self.autoref_client.register()
        self.rejected: list[str] = self.autoref_client.rejected
        self._pending: list[Any] = [command_change("STOP")]
        self._placed_at: int | None = None
        self.ref: RefereeState = decode_referee(self._bytes)
        self._stage_started = 0.0
        self.history: list[tuple[float, str, str | None]] = []  # (time, command, next command) as the controller sent

    def referee(self, t: float) -> bytes:
        return self._bytes

    def step(self, ws: WorldState, events: Iterable[GameEvent] = ()) -> None:
        t = ws.t
        dt = self._clock_to(t)
        if self.finished:
            return
        self._note_events(events)
        if self.stage in ("NORMAL_FIRST_HALF", "NORMAL_SECOND_HALF") and self.command != "HALT":
            self.stage_elapsed += dt
        inputs, self._pending = self._pending, []
        if self.stage in ("NORMAL_FIRST_HALF", "NORMAL_SECOND_HALF") and self.stage_elapsed >= self.cfg.half_seconds:
            inputs += [command_change("HALT"), stage_change(_NEXT_STAGE[self.stage])]
            self.stage_elapsed = 0.0
        elif self.stage == "NORMAL_HALF_TIME" and t - self._stage_started >= self.cfg.half_time_seconds:
            inputs += [stage_change("NORMAL_SECOND_HALF_PRE"), command_change("STOP")]
            self._stage_started = t
            if self.place_ball is not None:  # the referee puts the ball on the centre spot for the kickoff
                self.place_ball(0.0, 0.0)
        self._n += 1
        self._bytes = self.ci.tick((EPOCH_US + int(round(t * 1e6))) * 1000, api_inputs=inputs,
                                   tracker=tracker_packet(ws, self._n))
        ref = decode_referee(self._bytes)
        self._follow(ref, ws, t)
        self._watch_restart(ws, t)

    def _note_events(self, events: Iterable[GameEvent]) -> None:
        """Count the events' fouls and send each to the controller's auto-referee connection."""
        for ev in events:
            self.events.append(ev)
            if ev.kind in FOULS:
                for team in (("blue", "yellow") if ev.kind == "BOT_CRASH_DRAWN" else
                             ((ev.team,) if ev.team is not None else ())):
                    d = self.fouls[team]
                    d[ev.kind] = d.get(ev.kind, 0) + 1
            self.autoref_client.send(ev)

    def _follow(self, ref: RefereeState, ws: WorldState, t: float) -> None:
        old = self.ref
        self.ref = ref
        if ref.stage != self.stage:
            self.stage = ref.stage
            self._stage_started = t
            if ref.stage == "POST_GAME":
                self.finished = True
        if ref.blue_team_on_positive_half is not None:
            self.blue_on_positive_half = ref.blue_team_on_positive_half
        for team, info in (("blue", ref.blue), ("yellow", ref.yellow)):
            if info is not None:
                if info.score > self.score[team]:  # type: ignore[index]
                    self.goals.append({"team": team, "t": round(t, 3), "bot": None, "kicking_team": None})
                self.score[team] = info.score  # type: ignore[index]
                self.yellow_cards[team] = info.yellow_cards  # type: ignore[index]
                self.red_cards[team] = info.red_cards  # type: ignore[index]
        self.next_command = ref.next_command
        self.designated = ref.designated_position
        if (ref.command, ref.command_counter) == (old.command, old.command_counter) and self.counter:
            self._referee_placement(ws, t)
            return
        # a new command
        prev = self.command
        self._close_restart(t, in_play=self._ball_in_play)
        if self._placement is not None:
            p = self._placement
            p.ok = not ref.command.startswith("BALL_PLACEMENT") and ref.command != "HALT"
            p.seconds = t - p.t
            self._placement = None
        self.command, self.counter, self.command_t = ref.command, ref.command_counter, t
        self.history.append((t, ref.command, ref.next_command))
        self._ball_in_play = ref.command == "FORCE_START"
        self._placed_at = None
        if ref.command.startswith("BALL_PLACEMENT") and ref.designated_position is not None:
            from .controller import Placement

            self._placement = Placement(_team_of(ref.command), t, ref.designated_position)
            self.placements.append(self._placement)
        elif ref.command == "NORMAL_START" and prev.startswith("PREPARE_"):
            self._open_restart("NORMAL_START", ws, t, team=_team_of(prev), kind=prev.removeprefix("PREPARE_"))
        elif ref.command.startswith("DIRECT_FREE") or ref.command == "FORCE_START":
            self._open_restart(ref.command, ws, t)

    def _referee_placement(self, ws: WorldState, t: float) -> None:
        """Our teams have no placement tactic: after 2 s of BALL_PLACEMENT (or of the STOP before a penalty, which
        the league's controller leaves to the human referee) the ball is put on the position (the league's
        controller then sees it there in the tracker frames and goes on)."""
        pos = self.designated
        penalty = self.command == "STOP" and (self.next_command or "").startswith("PREPARE_PENALTY")
        if not (self.command.startswith("BALL_PLACEMENT") or penalty) or pos is None or self._placed_at is not None:
            return
        if t - self.command_t >= self.cfg.referee_placement_time and self.place_ball is not None:
            b = ws.ball
            if math.hypot(b.x - pos[0], b.y - pos[1]) > 0.05:
                self.place_ball(pos[0], pos[1])
            self._placed_at = self.counter

    def close(self) -> None:
        self.autoref_client.close()
        self.ci.close()
