"""`tactic run --sim --publish-vision URL`: the built-in world sent as SSL-Vision would send it.

Each loop frame the world is one ``SSL_WrapperPacket`` detection frame (camera 0, SSL-Vision coordinates in
millimetres, capture time the world's clock) and every ``GEOMETRY_EVERY`` frames a geometry packet, sent to a
UDP address (a multicast group such as SSL-Vision's udp://224.5.23.2:10006, or a unicast one). What listens
there sees a simulator: the league's ssl-log-recorder records it, another ``tactic run --vision`` plays
against it. Publishing is optional output: send errors are counted, never raised.
"""

from __future__ import annotations

import socket
from typing import Any

from runtime.world.types import RobotId, WorldState

from .udp import UdpAddress, parse_udp_url
from .vision import VISION_DEFAULT_GROUP, VISION_DEFAULT_PORT, encode_detection, encode_geometry

GEOMETRY_EVERY = 60  # frames between geometry packets (SSL-Vision: about once a second)


def encode_world(ws: WorldState, frame: int, field: Any, t0: float = 0.0) -> list[bytes]:
    """The packets SSL-Vision would send of ``ws`` in frame ``frame`` (geometry first, every GEOMETRY_EVERY)."""
    out = [encode_geometry(field)] if frame % GEOMETRY_EVERY == 0 and field is not None else []
    robots = [(rid, r.x, r.y, r.theta) for rid, r in sorted(ws.robots.items(), key=_key)]
    out.append(encode_detection(t0 + ws.t, frame_number=frame, robots=robots, balls=[(ws.ball.x, ws.ball.y)]))
    return out


def _key(item: tuple[RobotId, Any]) -> tuple[str, int]:
    return item[0].team, item[0].id


class VisionPublisher:
    """Sends vision datagrams to a UDP address (multicast: TTL 1, looped back to this host)."""

    def __init__(self, url: str) -> None:
        self.address: UdpAddress = parse_udp_url(url, VISION_DEFAULT_GROUP, VISION_DEFAULT_PORT)
        if not 0 < self.address.port < 65536:
            raise ValueError(f"bad vision URL {url!r}: the port must be 1-65535")
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM, socket.IPPROTO_UDP)
        if self.address.is_multicast:
            self._sock.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_TTL, 1)
            self._sock.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_LOOP, 1)
            if self.address.interface:
                self._sock.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_IF,
                                      socket.inet_aton(self.address.interface))
        self._sock.setblocking(False)
        self.sent = 0
        self.errors = 0
        self.last_error: str | None = None

    def send(self, data: bytes) -> None:
        try:
            self._sock.sendto(data, (self.address.host, self.address.port))
            self.sent += 1
        except OSError as e:
            self.errors += 1
            self.last_error = str(e)

    def close(self) -> None:
        self._sock.close()


class PublishingSimSource:
    """A built-in world source whose every world also goes out as vision packets (see the module)."""

    def __init__(self, inner: Any, publisher: VisionPublisher, field: Any) -> None:
        self.inner = inner
        self.publisher = publisher
        self.field = field
        self.n = 0

    def poll(self, now: float) -> WorldState | None:
        ws: WorldState | None = self.inner.poll(now)
        if ws is not None:
            for pkt in encode_world(ws, self.n, self.field, t0=1000.0):
                self.publisher.send(pkt)
            self.n += 1
        return ws

    def status(self) -> str:
        inner = getattr(self.inner, "status", None)
        text = str(inner()) if callable(inner) else ""
        err = f", {self.publisher.errors} send errors ({self.publisher.last_error})" if self.publisher.errors else ""
        return (text + "; " if text else "") + f"published {self.publisher.sent} vision packets{err}"

    def close(self) -> None:
        self.publisher.close()
        close = getattr(self.inner, "close", None)
        if close is not None:
            close()

    def __getattr__(self, name: str) -> Any:
        return getattr(self.inner, name)
