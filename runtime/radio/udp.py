"""Small UDP helpers: non-blocking sockets, multicast receivers, ``udp://`` URLs."""

from __future__ import annotations

import ipaddress
import socket
import struct
from dataclasses import dataclass
from urllib.parse import parse_qs, urlsplit

MAX_DATAGRAM = 65536


class UdpUrlError(ValueError):
    """A ``udp://`` address that cannot be used."""


@dataclass(frozen=True, slots=True)
class UdpAddress:
    host: str
    port: int
    interface: str | None = None  # local interface address for multicast membership

    @property
    def is_multicast(self) -> bool:
        try:
            return ipaddress.ip_address(self.host).is_multicast
        except ValueError:
            return False

    def __str__(self) -> str:
        s = f"udp://{self.host}:{self.port}"
        return s + (f"?iface={self.interface}" if self.interface else "")


def parse_udp_url(url: str, default_host: str, default_port: int) -> UdpAddress:
    """Parse ``udp://HOST:PORT[?iface=ADDR]`` (host and port optional; ``HOST:PORT`` alone also accepted)."""
    text = url.strip()
    if "://" not in text:
        text = "udp://" + text
    try:
        parts = urlsplit(text)
        port = parts.port
    except ValueError as e:
        raise UdpUrlError(f"bad UDP address {url!r}: {e}; expected udp://HOST:PORT, e.g. "
                          f"udp://{default_host}:{default_port}") from None
    if parts.scheme != "udp":
        raise UdpUrlError(f"bad UDP address {url!r}: scheme must be udp://, e.g. udp://{default_host}:{default_port}")
    host = parts.hostname or default_host
    q = parse_qs(parts.query)
    ifaces = q.get("iface") or q.get("interface")
    iface = ifaces[-1] if ifaces else None
    return UdpAddress(host=host, port=port if port is not None else default_port, interface=iface)


def sender_socket(bind_host: str = "0.0.0.0", bind_port: int = 0) -> socket.socket:
    """A non-blocking UDP socket (bound, so that replies to it can be read)."""
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind((bind_host, bind_port))
    s.setblocking(False)
    return s


def receiver_socket(addr: UdpAddress) -> socket.socket:
    """A non-blocking socket receiving datagrams sent to ``addr`` (joined to the group if multicast)."""
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM, socket.IPPROTO_UDP)
    try:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        if hasattr(socket, "SO_REUSEPORT"):
            try:
                s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEPORT, 1)
            except OSError:
                pass
        if addr.is_multicast:
            # bind to the port on all addresses: several programs (vision clients) share the group
            s.bind(("", addr.port))
            group = socket.inet_aton(addr.host)
            ifaces = [addr.interface] if addr.interface else ["0.0.0.0", "127.0.0.1"]
            last: OSError | None = None
            for iface in ifaces:
                try:
                    s.setsockopt(socket.IPPROTO_IP, socket.IP_ADD_MEMBERSHIP,
                                 struct.pack("4s4s", group, socket.inet_aton(iface)))
                    last = None
                    break
                except OSError as e:
                    last = e
            if last is not None:
                raise OSError(f"cannot join multicast group {addr.host} on {', '.join(ifaces)}: {last}")
        else:
            s.bind((addr.host, addr.port))
        s.setblocking(False)
    except BaseException:
        s.close()
        raise
    return s


def drain(sock: socket.socket, limit: int = 1000, errors: list[str] | None = None) -> list[bytes]:
    """All datagrams queued on a non-blocking socket (at most ``limit``), without waiting.

    ICMP errors reported on the socket (e.g. "connection refused" when nothing listens where we send)
    are appended to ``errors`` and do not stop the draining.
    """
    out: list[bytes] = []
    for _ in range(limit + 16):
        if len(out) >= limit:
            break
        try:
            data = sock.recv(MAX_DATAGRAM)
        except (BlockingIOError, InterruptedError):
            break
        except OSError as e:  # ConnectionRefusedError and friends: one per ICMP message
            if errors is not None:
                errors.append(str(e))
            continue
        out.append(data)
    return out


class UdpCommandSender:
    """What the grSim and SSL-simulation transports share: a bound non-blocking socket, sending one datagram
    per frame with send errors counted (never raised), and the socket's ICMP errors collected."""

    what = "UDP peer"

    def __init__(self, sock: socket.socket | None) -> None:
        from .transport import TransportStats

        self.stats = TransportStats()
        self._sock: socket.socket | None = sock if sock is not None else sender_socket()
        self._icmp: list[str] = []

    @property
    def local_address(self) -> tuple[str, int]:
        assert self._sock is not None
        addr = self._sock.getsockname()
        return (str(addr[0]), int(addr[1]))

    def _send_datagram(self, data: bytes, host: str, port: int, n_commands: int) -> None:
        assert self._sock is not None
        try:
            self._sock.sendto(data, (host, port))
        except OSError as e:
            self.stats.send_errors += 1
            self.stats.note_error(f"{self.what} send to {host}:{port} failed: {e}")
            return
        self.stats.frames += 1
        self.stats.commands += n_commands
        self.stats.bytes += len(data)

    def _note_icmp(self, where: str) -> None:
        if self._icmp:
            self.stats.send_errors += len(self._icmp)
            self.stats.note_error(f"{self.what} at {where}: {self._icmp[-1]}")
            self._icmp.clear()
