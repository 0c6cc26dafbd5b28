"""``--radio`` URLs: parse them and open the matching transport."""

from __future__ import annotations

from dataclasses import dataclass, field
from urllib.parse import parse_qs, urlsplit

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
    if scheme == "grsim":
        opts = _opts(url, parts.query, ("status",))
        if parts.path not in ("", "/"):
            raise RadioUrlError(url, "grsim:// takes HOST:PORT only")
        return RadioUrl(kind="grsim", host=parts.hostname or GRSIM_DEFAULT_HOST,
                        port=port if port is not None else GRSIM_DEFAULT_PORT, options=opts)
    if scheme in ("sslsim", "sslsim-blue", "sslsim-yellow"):
        opts = _opts(url, parts.query, ("control",))
        if parts.path not in ("", "/"):
            raise RadioUrlError(url, f"{scheme}:// takes HOST[:PORT] only")
        if "control" in opts and not opts["control"].isdigit():
            raise RadioUrlError(url, f"control must be a port number, got {opts['control']!r}")
        team: Team | None = None
        if scheme == "sslsim-blue":
            team = "blue"
        elif scheme == "sslsim-yellow":
            team = "yellow"
        if port is None and team is not None:
            port = SSLSIM_TEAM_PORTS[team]
        return RadioUrl(kind="sslsim", host=parts.hostname or SSLSIM_DEFAULT_HOST, port=port, team=team,
                        options=opts)
    if scheme in ("serial", "file", "jsonl"):
        path_q, _, query = rest.partition("?")
        # serial:///dev/ttyUSB0 -> /dev/ttyUSB0; file://out.bin -> out.bin; file:///tmp/x -> /tmp/x
        path = path_q
        if not path:
            raise RadioUrlError(url, f"{scheme}:// needs a path")
        opts = _opts(url, query, ("baud",) if scheme == "serial" else ())
        if scheme == "serial":
            if "baud" in opts:
                try:
                    if int(opts["baud"]) <= 0:
                        raise ValueError
                except ValueError:
                    raise RadioUrlError(url, f"baud must be a positive integer, got {opts['baud']!r}") \
                        from None
            return RadioUrl(kind="serial", path=path, options=opts)
        return RadioUrl(kind=scheme, path=path, options=opts)
    raise RadioUrlError(url, f"unknown scheme {scheme!r}")


def open_transport(url: str, team: Team) -> Transport:
    """Open the transport a ``--radio`` URL names, for our ``team`` ("blue" or "yellow").

    Raises :class:`RadioUrlError` for a bad URL (or a team that contradicts ``sslsim-blue/yellow``) and
    OSError if the socket, device or file cannot be opened.
    """
    if team not in ("blue", "yellow"):
        raise ValueError(f"team must be 'blue' or 'yellow', got {team!r}")
    u = parse_radio_url(url)
    if u.kind == "grsim":
        status = u.options.get("status")
        status_port: int | None = None
        if status is not None:
            if status in ("", "auto"):
                status_port = GRSIM_STATUS_PORTS[team]
            else:
                try:
                    status_port = int(status)
                except ValueError:
                    raise RadioUrlError(url, f"status must be 'auto' or a port, got {status!r}") from None
        assert u.host is not None and u.port is not None
        return GrSimTransport(u.host, u.port, status_port=status_port)
    if u.kind == "sslsim":
        if u.team is not None and u.team != team:
            raise RadioUrlError(url, f"the URL addresses the {u.team} team's control port but we play {team}")
        assert u.host is not None
        return SslSimTransport(u.host, u.port)
    if u.kind in ("serial", "file"):
        assert u.path is not None
        baud = int(u.options["baud"]) if "baud" in u.options else None
        return BinaryRadioTransport(u.path, baud=baud)
    if u.kind == "jsonl":
        assert u.path is not None
        return JsonlTransport(u.path)
    return MockTransport()
