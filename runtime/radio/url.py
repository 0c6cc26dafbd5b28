"""``--radio`` URLs: parse them and open the matching transport."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from urllib.parse import SplitResult, parse_qs, urlsplit

from runtime.world.types import Team

from .frame import BinaryRadioTransport
from .grsim import GRSIM_DEFAULT_HOST, GRSIM_DEFAULT_PORT, GRSIM_STATUS_PORTS, GrSimTransport
from .sslsim import SSLSIM_DEFAULT_HOST, SSLSIM_TEAM_PORTS, SslSimTransport
from .transport import JsonlTransport, MockTransport, Transport

ACCEPTED_FORMS = (
    "grsim://HOST:PORT (default grsim://127.0.0.1:20011; ?status=auto|PORT reads grSim robot status), "
    "sslsim://HOST[:PORT][?control=PORT] (SSL simulation protocol; port defaults to 10301 blue / 10302 yellow, "
    "the simulator control port used by --place to 10300), "
    "sslsim-blue://HOST[:PORT], sslsim-yellow://HOST[:PORT], "
    "serial:///dev/ttyUSB0[?baud=115200] (binary radio frames), "
    "file://PATH (binary radio frames to a file), "
    "jsonl://PATH or jsonl:- (JSON lines to a file or stdout), "
    "mock: (in-memory, for tests)"
)


class RadioUrlError(ValueError):
    """A ``--radio`` value that is not one of the accepted forms."""

    def __init__(self, url: str, reason: str) -> None:
        super().__init__(f"bad radio URL {url!r}: {reason}. Accepted forms: {ACCEPTED_FORMS}")
        self.url = url
        self.reason = reason


@dataclass(frozen=True, slots=True)
class RadioUrl:
    """A parsed ``--radio`` value."""

    kind: str  # grsim | sslsim | serial | file | jsonl | mock
    host: str | None = None
    port: int | None = None
    path: str | None = None
    team: Team | None = None  # forced by sslsim-blue:// / sslsim-yellow://
    options: dict[str, str] = field(default_factory=dict)


def _opts(url: str, query: str, allowed: tuple[str, ...]) -> dict[str, str]:
    q = parse_qs(query, keep_blank_values=True)
    out = {}
    for k, v in q.items():
        if k not in allowed:
            raise RadioUrlError(url, f"unknown option {k!r}" + (f" (allowed: {', '.join(allowed)})" if allowed
                                                               else " (this form takes no options)"))
        out[k] = v[-1]
    return out


def _parse_grsim(url: str, scheme: str, parts: SplitResult, port: int | None, rest: str) -> RadioUrl:
    opts = _opts(url, parts.query, ("status",))
    if parts.path not in ("", "/"):
        raise RadioUrlError(url, "grsim:// takes HOST:PORT only")
    status = opts.get("status")
    if status not in (None, "", "auto") and not str(status).isdigit():
        raise RadioUrlError(url, f"status must be 'auto' or a port, got {status!r}")
    return RadioUrl(kind="grsim", host=parts.hostname or GRSIM_DEFAULT_HOST,
                    port=port if port is not None else GRSIM_DEFAULT_PORT, options=opts)


def _parse_sslsim(url: str, scheme: str, parts: SplitResult, port: int | None, rest: str) -> RadioUrl:
    opts = _opts(url, parts.query, ("control",))
    if parts.path not in ("", "/"):
        raise RadioUrlError(url, f"{scheme}:// takes HOST[:PORT] only")
    if "control" in opts and not opts["control"].isdigit():
        raise RadioUrlError(url, f"control must be a port number, got {opts['control']!r}")
    team: Team | None = {"sslsim-blue": "blue", "sslsim-yellow": "yellow"}.get(scheme)  # type: ignore[assignment]
    if port is None and team is not None:
        port = SSLSIM_TEAM_PORTS[team]
    return RadioUrl(kind="sslsim", host=parts.hostname or SSLSIM_DEFAULT_HOST, port=port, team=team, options=opts)


def _parse_path(url: str, scheme: str, parts: SplitResult, port: int | None, rest: str) -> RadioUrl:
    path, _, query = rest.partition("?")
    # serial:///dev/ttyUSB0 -> /dev/ttyUSB0; file://out.bin -> out.bin; file:///tmp/x -> /tmp/x
    if not path:
        raise RadioUrlError(url, f"{scheme}:// needs a path")
    opts = _opts(url, query, ("baud",) if scheme == "serial" else ())
    if "baud" in opts:
        try:
            if int(opts["baud"]) <= 0:
                raise ValueError
        except ValueError:
            raise RadioUrlError(url, f"baud must be a positive integer, got {opts['baud']!r}") from None
    return RadioUrl(kind=scheme, path=path, options=opts)


def resolve_host(url: str, host: str) -> str:
    """The IPv4 address of ``host``, looked up once when the transport opens (not on every frame); a name that
    does not resolve is a :class:`RadioUrlError`."""
    import socket

    try:
        return str(socket.getaddrinfo(host, None, socket.AF_INET, socket.SOCK_DGRAM)[0][4][0])
    except (OSError, UnicodeError) as e:
        raise RadioUrlError(url, f"cannot resolve host {host!r} ({getattr(e, 'strerror', None) or e})") from None


def _open_grsim(url: str, u: RadioUrl, team: Team) -> Transport:
    status = u.options.get("status")
    status_port: int | None = None
    if status is not None:
        status_port = GRSIM_STATUS_PORTS[team] if status in ("", "auto") else int(status)
    assert u.host is not None and u.port is not None
    return GrSimTransport(resolve_host(url, u.host), u.port, status_port=status_port)


def _open_sslsim(url: str, u: RadioUrl, team: Team) -> Transport:
    if u.team is not None and u.team != team:
        raise RadioUrlError(url, f"the URL addresses the {u.team} team's control port but we play {team}")
    assert u.host is not None
    return SslSimTransport(resolve_host(url, u.host), u.port)


def _open_binary(url: str, u: RadioUrl, team: Team) -> Transport:
    assert u.path is not None
    return BinaryRadioTransport(u.path, baud=int(u.options["baud"]) if "baud" in u.options else None)


def _open_jsonl(url: str, u: RadioUrl, team: Team) -> Transport:
    assert u.path is not None
    return JsonlTransport(u.path)


@dataclass(frozen=True, slots=True)
class TransportKind:
    """One registered ``--radio`` scheme: how its URL is parsed and how its transport is opened."""

    kind: str
    parse: Callable[[str, str, SplitResult, int | None, str], RadioUrl]
    open: Callable[[str, RadioUrl, Team], Transport]


# scheme -> kind; a new transport registers here (register_transport), not in an if-chain
TRANSPORTS: dict[str, TransportKind] = {}


def register_transport(schemes: tuple[str, ...], kind: TransportKind) -> None:
    """Make ``scheme://...`` ``--radio`` URLs open ``kind``'s transport."""
    for scheme in schemes:
        TRANSPORTS[scheme] = kind


register_transport(("grsim",), TransportKind("grsim", _parse_grsim, _open_grsim))
register_transport(("sslsim", "sslsim-blue", "sslsim-yellow"), TransportKind("sslsim", _parse_sslsim, _open_sslsim))
register_transport(("serial",), TransportKind("serial", _parse_path, _open_binary))
register_transport(("file",), TransportKind("file", _parse_path, _open_binary))
register_transport(("jsonl",), TransportKind("jsonl", _parse_path, _open_jsonl))
_MOCK = TransportKind("mock", lambda *a: RadioUrl(kind="mock"), lambda url, u, team: MockTransport())


def parse_radio_url(url: str) -> RadioUrl:
    """Parse a ``--radio`` value; raises :class:`RadioUrlError` (a ValueError) with the accepted forms."""
    if not isinstance(url, str) or not url.strip():
        raise RadioUrlError(str(url), "empty")
    text = url.strip()
    if text in ("jsonl:-", "jsonl://-", "jsonl:"):
        return RadioUrl(kind="jsonl", path="-")
    if text in ("mock:", "mock://"):
        return RadioUrl(kind="mock")
    if "://" not in text:
        raise RadioUrlError(url, "missing scheme")
    scheme, _, rest = text.partition("://")
    scheme = scheme.lower()
    try:
        parts = urlsplit(text)
        port = parts.port
    except ValueError as e:
        raise RadioUrlError(url, str(e)) from None
    kind = TRANSPORTS.get(scheme)
    if kind is None:
        raise RadioUrlError(url, f"unknown scheme {scheme!r}")
    return kind.parse(url, scheme, parts, port, rest)


def open_transport(url: str, team: Team) -> Transport:
    """Open the transport a ``--radio`` URL names, for our ``team`` ("blue" or "yellow").

    Raises :class:`RadioUrlError` for a bad URL (or a team that contradicts ``sslsim-blue/yellow``) and
    OSError if the socket, device or file cannot be opened.
    """
    if team not in ("blue", "yellow"):
        raise ValueError(f"team must be 'blue' or 'yellow', got {team!r}")
    u = parse_radio_url(url)
    kinds = {k.kind: k for k in TRANSPORTS.values()} | {"mock": _MOCK}
    return kinds[u.kind].open(url, u, team)
