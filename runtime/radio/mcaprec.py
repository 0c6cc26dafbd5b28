"""MCAP recordings of `tactic run` (``--record run.mcap``; the ``record`` extra: the ``mcap`` library).

Topics (docs/recording.md): ``/vision`` (``SSL_WrapperPacket``) and ``/referee`` (``Referee``) as received, with
their protobuf schemas (a FileDescriptorSet each); JSON with a JSON schema: ``/commands`` (what was sent, robot
frame), ``/world`` (the observed world the loop used), ``/tactic_states`` (our tactics' active states),
``/plan`` (the plan the loop follows, when it changed, at most 4 a second: goal, whether it reaches it, its ball
and robot paths) and ``/field`` (a ``foxglove.SceneUpdate`` of the field, robots and ball in metres, so
Foxglove's 3D panel shows the game in frame ``field``). Log times are the records' times (ns).
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any

from google.protobuf import descriptor_pb2
from google.protobuf.descriptor import FileDescriptor
from mcap.well_known import MessageEncoding, SchemaEncoding
from mcap.writer import CompressionType, Writer

from .proto import ssl_gc_referee_message_pb2, ssl_vision_wrapper_pb2
from .ssllog import MESSAGE_SSL_REFBOX_2013, VISION_TYPES, LogRecord

PLAN_EVERY_NS = 250_000_000  # a new plan is published at most 4 times a second
TOPICS = ("/vision", "/referee", "/commands", "/world", "/tactic_states", "/plan", "/field")


def file_descriptor_set(fd: FileDescriptor) -> bytes:
    """A FileDescriptorSet with ``fd`` and everything it imports (dependencies first)."""
    out = descriptor_pb2.FileDescriptorSet()
    seen: set[str] = set()

    def add(f: FileDescriptor) -> None:
        if f.name in seen:
            return
        seen.add(f.name)
        for dep in f.dependencies:
            add(dep)
        proto = descriptor_pb2.FileDescriptorProto()
        f.CopyToProto(proto)
        out.file.append(proto)

    add(fd)
    return out.SerializeToString()


def _json_schema(title: str, props: dict[str, Any]) -> bytes:
    return json.dumps({"title": title, "type": "object", "properties": props}).encode()


_NUM = {"type": "number"}
_SCHEMAS: dict[str, tuple[str, dict[str, Any]]] = {
    "/commands": ("tactic.SentCommands", {"team": {"type": "string"}, "commands": {"type": "array", "items": {
        "type": "object", "properties": {"id": {"type": "integer"}, "forward": _NUM, "left": _NUM, "angular": _NUM,
                                         "kick_speed": _NUM, "chip": {"type": "boolean"},
                                         "dribbler": {"type": "boolean"}}}}}),
    "/world": ("tactic.World", {"t": _NUM, "ball": {"type": "object"}, "robots": {"type": "array"},
                                "watchdog": {"type": ["string", "null"]}}),
    "/tactic_states": ("tactic.TacticStates", {"states": {"type": "object",
                                                          "additionalProperties": {"type": "string"}}}),
    "/plan": ("tactic.Plan", {"goal": {"type": "string"}, "solved": {"type": "boolean"}, "duration": _NUM,
                              "ball": {"type": "array"}, "robots": {"type": "object"}}),
    "/field": ("foxglove.SceneUpdate", {"deletions": {"type": "array"}, "entities": {"type": "array"}}),
}


def _colour(r: float, g: float, b: float, a: float = 1.0) -> dict[str, float]:
    return {"r": r, "g": g, "b": b, "a": a}


_TEAM = {"blue": _colour(0.12, 0.37, 0.84), "yellow": _colour(0.88, 0.69, 0.0)}


def _pose(x: float, y: float, z: float = 0.0, yaw: float = 0.0) -> dict[str, Any]:
    return {"position": {"x": x, "y": y, "z": z},
            "orientation": {"x": 0.0, "y": 0.0, "z": math.sin(yaw / 2), "w": math.cos(yaw / 2)}}


def _line(points: list[tuple[float, float]], colour: dict[str, float], thickness: float = 0.01) -> dict[str, Any]:
    return {"type": 0, "pose": _pose(0, 0), "thickness": thickness, "scale_invariant": False,
            "points": [{"x": x, "y": y, "z": 0.0} for x, y in points], "color": colour, "colors": [], "indices": []}


def scene_update(ns: int, world: Any, field: Any, states: dict[str, str]) -> dict[str, Any]:
    """A ``foxglove.SceneUpdate``: field lines, goals, each robot (a cylinder with its name and state) and the
    ball (a sphere), in metres in frame ``field``."""
    hl, hw = field.length / 2, field.width / 2
    white = _colour(1, 1, 1)
    lines = [_line([(-hl, -hw), (hl, -hw), (hl, hw), (-hl, hw), (-hl, -hw)], white),
             _line([(0, -hw), (0, hw)], white)]
    gw, gd = field.goal_width / 2, field.goal_depth
    for s in (-1.0, 1.0):
        lines.append(_line([(s * hl, -gw), (s * (hl + gd), -gw), (s * (hl + gd), gw), (s * hl, gw)],
                           _TEAM["blue" if s < 0 else "yellow"], 0.02))
    cylinders, texts = [], []
    for rid, r in sorted(world.robots.items(), key=lambda kv: (kv[0].team, kv[0].id)):
        name = f"{rid.team}{rid.id}"
        cylinders.append({"pose": _pose(r.x, r.y, 0.075, r.theta), "size": {"x": 0.18, "y": 0.18, "z": 0.15},
                          "bottom_scale": 1.0, "top_scale": 1.0, "color": _TEAM.get(rid.team, white)})
        label = name + (f": {states[name]}" if name in states else "")
        texts.append({"pose": _pose(r.x, r.y + 0.15, 0.2), "billboard": True, "font_size": 14.0,
                      "scale_invariant": True, "color": white, "text": label})
    b = world.ball
    sec, nsec = divmod(ns, 1_000_000_000)
    entity = {"timestamp": {"sec": sec, "nsec": nsec}, "frame_id": "field", "id": "game",
              "lifetime": {"sec": 0, "nsec": 0}, "frame_locked": False, "metadata": [], "arrows": [], "cubes": [],
              "spheres": [{"pose": _pose(b.x, b.y, max(b.z, 0.0215)), "size": {"x": 0.043, "y": 0.043, "z": 0.043},
                           "color": _colour(1.0, 0.5, 0.0)}],
              "cylinders": cylinders, "lines": lines, "triangles": [], "texts": texts, "models": []}
    return {"deletions": [], "entities": [entity]}


class McapSink:
    """Writes one run as MCAP; a sink of :class:`runtime.radio.ssllog.Recorder` (``write`` and ``frame``).
    The file appears at :meth:`close` (written under a temporary name, then renamed)."""

    def __init__(self, path: str | os.PathLike[str], meta: dict[str, Any]) -> None:
        self.path = Path(path)
        self._tmp = self.path.with_name(f".{self.path.name}.{os.getpid()}.part")
        self._f: IO[bytes] = open(self._tmp, "wb")  # noqa: SIM115 - closed in close()
        self.w = Writer(self._f, compression=CompressionType.ZSTD)
        self.w.start(profile="", library="tactic-dsl")
        self.planner = meta.get("planner")
        self.goal = str(meta.get("goal", ""))
        self.field = meta.get("field")
        self.field_source: Callable[[], Any] | None = meta.get("field_source")
        self.ch: dict[str, int] = {}
        for topic, msg in (("/vision", ssl_vision_wrapper_pb2.SSL_WrapperPacket),
                           ("/referee", ssl_gc_referee_message_pb2.Referee)):
            sid = self.w.register_schema(name=msg.DESCRIPTOR.full_name, encoding=SchemaEncoding.Protobuf,
                                         data=file_descriptor_set(msg.DESCRIPTOR.file))
            self.ch[topic] = self.w.register_channel(topic=topic, message_encoding=MessageEncoding.Protobuf,
                                                     schema_id=sid)
        for topic, (name, props) in _SCHEMAS.items():
            sid = self.w.register_schema(name=name, encoding=SchemaEncoding.JSONSchema, data=_json_schema(name, props))
            self.ch[topic] = self.w.register_channel(topic=topic, message_encoding=MessageEncoding.JSON,
                                                     schema_id=sid)
        self.w.add_metadata("run", {k: str(v) for k, v in meta.items() if isinstance(v, str | int | float)})
        self.counts: dict[str, int] = dict.fromkeys(TOPICS, 0)
        self._plan_id: int | None = None
        self._plan_ns = -PLAN_EVERY_NS
        self.closed = False

    def _add(self, topic: str, ns: int, data: bytes) -> None:
        self.w.add_message(channel_id=self.ch[topic], log_time=ns, publish_time=ns, data=data,
                           sequence=self.counts[topic])
        self.counts[topic] += 1

    def _json(self, topic: str, ns: int, obj: Any) -> None:
        self._add(topic, ns, json.dumps(obj, separators=(",", ":")).encode())

    def write(self, rec: LogRecord) -> None:
        if self.closed:
            return
        if rec.type in VISION_TYPES:
            self._add("/vision", rec.timestamp_ns, rec.data)
        elif rec.type == MESSAGE_SSL_REFBOX_2013:
            self._add("/referee", rec.timestamp_ns, rec.data)
        else:
            sent = rec.sent
            if sent is not None:
                self._json("/commands", rec.timestamp_ns, {"team": sent[0], "commands": [c.to_dict() for c in sent[1]]})

    def snapshot(self, record: Any, states: Callable[[], dict[str, str]]) -> Any:
        """What one loop frame adds, read in the loop's thread: the world used, our tactic states, the plan
        followed (when it changed) and the field; written later by :meth:`write_frame`."""
        if self.closed or record.world is None:
            return None
        plan = self.planner.current_plan() if self.planner is not None else None
        fld = (self.field_source() if self.field_source else None) or self.field
        return record.world, record.watchdog, states(), plan, fld

    def write_frame(self, ns: int, snap: Any) -> None:
        if self.closed:
            return
        ws, watchdog, st, plan, fld = snap
        self._json("/world", ns, {
            "t": ws.t, "watchdog": watchdog,
            "ball": {"x": ws.ball.x, "y": ws.ball.y, "z": ws.ball.z, "vx": ws.ball.vx, "vy": ws.ball.vy},
            "robots": [{"name": f"{rid.team}{rid.id}", "x": r.x, "y": r.y, "theta": r.theta, "vx": r.vx, "vy": r.vy,
                        "has_ball": r.has_ball} for rid, r in sorted(ws.robots.items(),
                                                                     key=lambda kv: (kv[0].team, kv[0].id))]})
        self._json("/tactic_states", ns, {"states": st})
        if plan is not None and id(plan) != self._plan_id and getattr(plan, "steps", None) \
                and ns - self._plan_ns >= PLAN_EVERY_NS:
            self._plan_id, self._plan_ns = id(plan), ns
            self._json("/plan", ns, self._plan_json(plan))
        if fld is not None:
            self._json("/field", ns, scene_update(ns, ws, fld, st))

    def frame(self, ns: int, record: Any, states: Callable[[], dict[str, str]]) -> None:
        """One loop frame at once (:meth:`snapshot` then :meth:`write_frame`)."""
        snap = self.snapshot(record, states)
        if snap is not None:
            self.write_frame(ns, snap)

    def _plan_json(self, plan: Any) -> dict[str, Any]:
        """The live planner's plan (runtime.planner.live.Plan: predicted states from the matched node)
        as paths in the loop's colours."""
        planner = self.planner
        assert planner is not None
        steps = plan.steps[::max(1, len(plan.steps) // 120)]
        robots: dict[str, list[list[float]]] = {}
        for st in steps:
            for rid, r in st.expect.robots.items():
                robots.setdefault(f"{planner.loop_robot(rid).team}{rid.id}", []).append([r.x, r.y])
        dt = float(getattr(getattr(self.planner, "budget", None), "dt", 0.0) or 1 / 60)
        return {"goal": self.goal, "solved": bool(plan.solved), "duration": len(plan.steps) * dt,
                "from_frame": int(getattr(plan, "frame0", 0)),
                "ball": [[st.expect.ball.x, st.expect.ball.y] for st in steps], "robots": robots}

    def close(self) -> None:
        if self.closed:
            return
        self.closed = True
        self.w.finish()
        self._f.close()
        os.replace(self._tmp, self.path)

    def abort(self) -> None:
        self.closed = True
        try:
            self._f.close()
        finally:
            self._tmp.unlink(missing_ok=True)
