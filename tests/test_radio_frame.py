"""Binary radio frame: golden bytes, CRC, round trips, stream resync, transport to a file."""

from __future__ import annotations

import binascii
import io

import pytest

from runtime.radio import (
    BinaryRadioTransport,
    FrameDecoder,
    FrameError,
    RobotCommand,
    crc16_ccitt,
    decode_frame,
    encode_frame,
)
from runtime.radio.frame import FRAME_SIZE, decode_stream

CMD_A = RobotCommand(id=3, forward=1.5, left=-0.25, angular=2.0, kick_speed=4.0, dribbler=True)
GOLDEN_A = bytes.fromhex("a5 07 03 dc 05 06 ff d0 07 05 50 ff fa f0")
CMD_B = RobotCommand(id=11, forward=-3.0, left=0.0, angular=-20.0, kick_speed=3.5, chip=True)
GOLDEN_B = bytes.fromhex("a5 ff 8b 48 f4 00 00 e0 b1 03 46 00 77 9e")


def test_crc16_check_value():
    assert crc16_ccitt(b"123456789") == 0x29B1
    for data in (b"", b"\x00", GOLDEN_A[:12], bytes(range(256))):
        assert crc16_ccitt(data) == binascii.crc_hqx(data, 0xFFFF)  # independent implementation


def test_golden_bytes():
    assert encode_frame(CMD_A, "blue", 7) == GOLDEN_A
    assert encode_frame(CMD_B, "yellow", 255) == GOLDEN_B
    # layout spot checks (docs/radio.md): magic, seq, address, little-endian int16 mm/s, flags, kick, CRC
    assert GOLDEN_A[0] == 0xA5 and GOLDEN_A[1] == 7 and GOLDEN_A[2] == 3
    assert int.from_bytes(GOLDEN_A[3:5], "little", signed=True) == 1500
    assert int.from_bytes(GOLDEN_A[5:7], "little", signed=True) == -250
    assert int.from_bytes(GOLDEN_A[7:9], "little", signed=True) == 2000
    assert GOLDEN_A[9] == 0b101 and GOLDEN_A[10] == 80
    assert int.from_bytes(GOLDEN_A[12:14], "little") == crc16_ccitt(GOLDEN_A[:12])
    assert GOLDEN_B[2] == 0x80 | 11 and GOLDEN_B[9] == 0b011


def test_decode_golden():
    fa = decode_frame(GOLDEN_A)
    assert (fa.seq, fa.team, fa.command, fa.dribbler_power) == (7, "blue", CMD_A, 255)
    fb = decode_frame(GOLDEN_B)
    assert (fb.seq, fb.team) == (255, "yellow")
    assert fb.command == CMD_B


def test_roundtrip_quantization_and_saturation():
    c = RobotCommand(id=31, forward=0.0004, left=-0.0016, angular=40.0, kick_speed=0.01)
    back = decode_frame(encode_frame(c, "blue", 0)).command
    assert back.forward == 0.0 and back.left == -0.002
    assert back.angular == 32.767  # saturated int16
    assert back.kick_speed == 0.0 and not back.chip  # below one kick step: no kick
    stop = decode_frame(encode_frame(RobotCommand(id=0), "blue", 1)).command
    assert stop.is_stop


def test_decode_rejects_bad_frames():
    with pytest.raises(FrameError, match="14 bytes"):
        decode_frame(GOLDEN_A[:-1])
    bad = bytearray(GOLDEN_A)
    bad[4] ^= 0x01
    with pytest.raises(FrameError, match="CRC"):
        decode_frame(bytes(bad))
    nomagic = bytearray(GOLDEN_A)
    nomagic[0] = 0x5A
    nomagic[12:14] = crc16_ccitt(bytes(nomagic[:12])).to_bytes(2, "little")
    with pytest.raises(FrameError, match="magic"):
        decode_frame(bytes(nomagic))
    with pytest.raises(FrameError):
        encode_frame(RobotCommand(id=32), "blue", 0)


def test_stream_decoder_resyncs():
    dec = FrameDecoder()
    corrupt = bytearray(GOLDEN_B)
    corrupt[6] ^= 0xFF
    data = b"\x00\x13" + GOLDEN_A + bytes(corrupt) + GOLDEN_B
    frames = []
    for i in range(0, len(data), 5):  # arbitrary chunking
        frames += dec.feed(data[i : i + 5])
    assert [f.command for f in frames] == [CMD_A, CMD_B]
    assert dec.errors >= 1 and dec.skipped >= 2
    assert decode_stream(GOLDEN_A + GOLDEN_A)[1].seq == 7


def test_binary_transport_to_file(tmp_path):
    path = tmp_path / "radio.bin"
    t = BinaryRadioTransport(str(path))
    t.send([CMD_A, RobotCommand(id=1)], "blue")
    t.send([RobotCommand(id=1)], "blue")
    t.close()
    t.send([CMD_A], "blue")  # closed: ignored
    data = path.read_bytes()
    assert len(data) == 3 * FRAME_SIZE
    frames = decode_stream(data)
    assert [(f.seq, f.command.id) for f in frames] == [(0, 3), (0, 1), (1, 1)]
    assert t.stats.frames == 2 and t.stats.commands == 3 and t.stats.bytes == 42


def test_binary_transport_counts_bad_ids():
    buf = io.BytesIO()
    t = BinaryRadioTransport("mem", stream=buf)
    t.send([RobotCommand(id=40), RobotCommand(id=2)], "yellow")
    assert t.stats.send_errors == 1 and len(buf.getvalue()) == FRAME_SIZE
    assert decode_frame(buf.getvalue()).team == "yellow"
