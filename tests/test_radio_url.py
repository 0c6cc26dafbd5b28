"""--radio URL parsing and open_transport."""

from __future__ import annotations

import pytest

from runtime.radio import (
    BinaryRadioTransport,
    GrSimTransport,
    JsonlTransport,
    RadioUrlError,
    RobotCommand,
    SslSimTransport,
    open_transport,
    parse_radio_url,
    parse_udp_url,
)
from runtime.radio.transport import read_jsonl


@pytest.mark.parametrize(
    ("url", "kind", "host", "port", "path", "team"),
    [
        ("grsim://127.0.0.1:20011", "grsim", "127.0.0.1", 20011, None, None),
        ("grsim://", "grsim", "127.0.0.1", 20011, None, None),
        ("grsim://10.0.0.5", "grsim", "10.0.0.5", 20011, None, None),
        ("sslsim://localhost:10301", "sslsim", "localhost", 10301, None, None),
        ("sslsim://10.0.0.2", "sslsim", "10.0.0.2", None, None, None),
        ("sslsim-blue://127.0.0.1", "sslsim", "127.0.0.1", 10301, None, "blue"),
        ("sslsim-yellow://127.0.0.1", "sslsim", "127.0.0.1", 10302, None, "yellow"),
        ("serial:///dev/ttyUSB0", "serial", None, None, "/dev/ttyUSB0", None),
        ("file:///tmp/x.bin", "file", None, None, "/tmp/x.bin", None),
        ("file://out.bin", "file", None, None, "out.bin", None),
        ("jsonl://run.jsonl", "jsonl", None, None, "run.jsonl", None),
        ("jsonl:-", "jsonl", None, None, "-", None),
        ("jsonl://-", "jsonl", None, None, "-", None),
    ],
)
def test_parse_accepted_forms(url, kind, host, port, path, team):
    u = parse_radio_url(url)
    assert (u.kind, u.host, u.port, u.path, u.team) == (kind, host, port, path, team)


def test_serial_baud_option():
    assert parse_radio_url("serial:///dev/ttyACM0?baud=115200").options == {"baud": "115200"}


@pytest.mark.parametrize(
    "url",
    [
        "",
        "udp://1.2.3.4:5",
        "grsim://host:notaport",
        "grsim://h:1/path",
        "serial://",
        "127.0.0.1:20011",
        "serial:///dev/x?baud=fast",
        "grsim://h:1?bogus=1",
        "sslsim://h:99999",
    ],
)
def test_bad_urls_have_clear_errors(url):
    with pytest.raises(RadioUrlError) as ei:
        parse_radio_url(url)
    assert isinstance(ei.value, ValueError)
    text = str(ei.value)
    assert "Accepted forms" in text and "grsim://" in text and "jsonl:-" in text


def test_open_transport_kinds(tmp_path):
    t = open_transport("grsim://127.0.0.1:20011", "blue")
    assert isinstance(t, GrSimTransport)
    t.close()
    t = open_transport("sslsim://127.0.0.1", "yellow")
    assert isinstance(t, SslSimTransport)
    t.close()
    t = open_transport(f"file://{tmp_path}/f.bin", "blue")
    assert isinstance(t, BinaryRadioTransport)
    t.close()
    j = open_transport(f"jsonl://{tmp_path}/r.jsonl", "blue")
    assert isinstance(j, JsonlTransport)
    j.send([RobotCommand(id=1, forward=0.5)], "blue")
    j.close()
    assert read_jsonl(f"{tmp_path}/r.jsonl") == [("blue", [RobotCommand(id=1, forward=0.5)])]
    with pytest.raises(RadioUrlError, match="yellow"):
        open_transport("sslsim-yellow://127.0.0.1", "blue")
    with pytest.raises(ValueError):
        open_transport("grsim://", "green")  # type: ignore[arg-type]


def test_jsonl_stdout(capsys):
    t = open_transport("jsonl:-", "yellow")
    t.send([RobotCommand(id=2, chip=True, kick_speed=1.0)], "yellow")
    out = capsys.readouterr().out
    assert '"team":"yellow"' in out and '"chip":true' in out


def test_parse_udp_url():
    a = parse_udp_url("udp://224.5.23.2:10020", "224.5.23.2", 10006)
    assert (a.host, a.port, a.is_multicast) == ("224.5.23.2", 10020, True)
    b = parse_udp_url("udp://", "224.5.23.1", 10003)
    assert (b.host, b.port) == ("224.5.23.1", 10003)
    c = parse_udp_url("127.0.0.1:5000?iface=127.0.0.1", "x", 1)
    assert (c.host, c.port, c.interface, c.is_multicast) == ("127.0.0.1", 5000, "127.0.0.1", False)
    with pytest.raises(ValueError, match="udp://"):
        parse_udp_url("tcp://1.2.3.4:5", "x", 1)
