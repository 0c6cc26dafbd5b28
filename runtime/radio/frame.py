"""Compact binary radio frame for real robots (byte layout documented in docs/radio.md).

One 14-byte frame per robot per control frame, little-endian::

    off size  field
    0   u8    magic 0xA5
    1   u8    sequence counter (same for all robots of one send, +1 per send, wraps 255 -> 0)
    2   u8    address: bits 0-4 robot id (0-31), bits 5-6 reserved (0), bit 7 team (0 blue, 1 yellow)
    3   i16   forward velocity, mm/s
    5   i16   left velocity, mm/s
    7   i16   angular velocity, mrad/s (counter-clockwise)
    9   u8    flags: bit 0 kick now, bit 1 chip (else straight), bit 2 dribbler on, bits 3-7 reserved (0)
    10  u8    kick speed, 0.05 m/s per step (0-12.75 m/s)
    11  u8    dribbler power, 0-255 (0 = off)
    12  u16   CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF) of bytes 0-11
"""

from __future__ import annotations

import os
import struct
from collections.abc import Sequence
from dataclasses import dataclass
from typing import IO

from runtime.world.types import Team

from .commands import RobotCommand
from .transport import Feedback, TransportStats

MAGIC = 0xA5
FRAME_SIZE = 14
KICK_STEP = 0.05  # m/s per unit of the kick-speed byte
MAX_ROBOT_ID = 31
_BODY = struct.Struct("<BBBhhhBBB")  # bytes 0-11
_CRC = struct.Struct("<H")
FLAG_KICK, FLAG_CHIP, FLAG_DRIBBLER = 0x01, 0x02, 0x04


class FrameError(ValueError):
    """A byte string that is not a valid radio frame."""


def crc16_ccitt(data: bytes, crc: int = 0xFFFF) -> int:
    """CRC-16/CCITT-FALSE: poly 0x1021, init 0xFFFF, no reflection, no final xor ("123456789" -> 0x29B1)."""
    for b in data:
        crc ^= b << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) & 0xFFFF if crc & 0x8000 else (crc << 1) & 0xFFFF
    return crc


def _i16(v: float, scale: float) -> int:
    q = round(v * scale)
    return max(-32767, min(32767, int(q)))


@dataclass(frozen=True, slots=True)
class RadioFrame:
    """A decoded frame: the command plus its addressing and sequence number."""

    seq: int
    team: Team
    command: RobotCommand
    dribbler_power: int = 0


def encode_frame(cmd: RobotCommand, team: Team, seq: int, dribbler_power: int = 255) -> bytes:
    """Encode one robot's command (values quantized: 1 mm/s, 1 mrad/s, 0.05 m/s kick)."""
    if not 0 <= cmd.id <= MAX_ROBOT_ID:
        raise FrameError(f"robot id {cmd.id} does not fit the radio frame (0..{MAX_ROBOT_ID})")
    kick_q = max(0, min(255, int(round(cmd.kick_speed / KICK_STEP)))) if cmd.kick_speed > 0 else 0
    flags = 0
    if kick_q > 0:
        flags |= FLAG_KICK
        if cmd.chip:
            flags |= FLAG_CHIP
    if cmd.dribbler:
        flags |= FLAG_DRIBBLER
    addr = (cmd.id & 0x1F) | (0x80 if team == "yellow" else 0)
    body = _BODY.pack(MAGIC, seq & 0xFF, addr, _i16(cmd.forward, 1000.0), _i16(cmd.left, 1000.0),
                      _i16(cmd.angular, 1000.0), flags, kick_q,
                      max(0, min(255, dribbler_power)) if cmd.dribbler else 0)
    return body + _CRC.pack(crc16_ccitt(body))


def decode_frame(data: bytes) -> RadioFrame:
    """Decode exactly one frame; raises :class:`FrameError` on bad length, magic, CRC or reserved bits."""
    if len(data) != FRAME_SIZE:
        raise FrameError(f"radio frame must be {FRAME_SIZE} bytes, got {len(data)}")
    body = data[:12]
    (crc,) = _CRC.unpack(data[12:])
    if crc != crc16_ccitt(body):
        raise FrameError(f"radio frame CRC mismatch (got 0x{crc:04X}, computed 0x{crc16_ccitt(body):04X})")
    magic, seq, addr, fwd, left, ang, flags, kick_q, drib = _BODY.unpack(body)
    if magic != MAGIC:
        raise FrameError(f"radio frame magic must be 0x{MAGIC:02X}, got 0x{magic:02X}")
    if addr & 0x60 or flags & 0xF8:
        raise FrameError("radio frame has reserved bits set")
    kick = kick_q * KICK_STEP if flags & FLAG_KICK else 0.0
    cmd = RobotCommand(id=addr & 0x1F, forward=fwd / 1000.0, left=left / 1000.0, angular=ang / 1000.0,
                       kick_speed=kick, chip=bool(flags & FLAG_CHIP), dribbler=bool(flags & FLAG_DRIBBLER))
    return RadioFrame(seq=seq, team="yellow" if addr & 0x80 else "blue", command=cmd, dribbler_power=drib)


class FrameDecoder:
    """Stream decoder: feed arbitrary chunks, get whole frames; resynchronizes on the magic byte."""

    def __init__(self) -> None:
        self._buf = bytearray()
        self.errors = 0  # frames rejected (bad CRC / reserved bits)
        self.skipped = 0  # bytes skipped while looking for a frame start

    def feed(self, chunk: bytes) -> list[RadioFrame]:
        self._buf.extend(chunk)
        out: list[RadioFrame] = []
        while True:
            i = self._buf.find(MAGIC)
            if i < 0:
                self.skipped += len(self._buf)
                self._buf.clear()
                return out
            if i:
                self.skipped += i
                del self._buf[:i]
            if len(self._buf) < FRAME_SIZE:
                return out
            try:
                out.append(decode_frame(bytes(self._buf[:FRAME_SIZE])))
                del self._buf[:FRAME_SIZE]
            except FrameError:
                self.errors += 1
                self.skipped += 1
                del self._buf[:1]


def decode_stream(data: bytes) -> list[RadioFrame]:
    """All valid frames in ``data`` (invalid bytes skipped)."""
    return FrameDecoder().feed(data)


_BAUD_NAMES = (9600, 19200, 38400, 57600, 115200, 230400, 460800, 500000, 576000, 921600, 1000000,
               1152000, 1500000, 2000000, 2500000, 3000000, 3500000, 4000000)


def _configure_tty(fd: int, baud: int | None) -> None:
    """Raw 8N1 mode (and the baud rate, if given) for a serial device; no-op elsewhere."""
    try:
        import termios
        import tty
    except ImportError:  # pragma: no cover - not POSIX
        return
    if not os.isatty(fd):
        return
    tty.setraw(fd)
    if baud is not None:
        if baud not in _BAUD_NAMES or not hasattr(termios, f"B{baud}"):
            raise ValueError(f"unsupported baud rate {baud}")
        attrs = termios.tcgetattr(fd)
        speed = getattr(termios, f"B{baud}")
        attrs[4] = attrs[5] = speed
        termios.tcsetattr(fd, termios.TCSANOW, attrs)


class BinaryRadioTransport:
    """Writes binary radio frames to a serial device or a file (opened as a plain binary file).

    All robots of one ``send`` go out in one ``write`` (frames back to back) with a shared sequence
    number. ``baud`` configures a tty (raw 8N1); it is ignored for regular files.
    """

    name = "binary"

    def __init__(self, path: str, *, baud: int | None = None, dribbler_power: int = 255,
                 stream: IO[bytes] | None = None) -> None:
        self.path = path
        self.stats = TransportStats()
        self.dribbler_power = dribbler_power
        self._seq = 0
        self._own = stream is None
        if stream is not None:
            self._out: IO[bytes] | None = stream
        else:
            is_dev = path.startswith("/dev/")
            f = open(path, "r+b" if is_dev else "wb", buffering=0)  # noqa: SIM115 - owned, closed in close()
            try:
                _configure_tty(f.fileno(), baud)
                if is_dev:  # a stalled dongle must not block the 60 Hz loop (no watchdog could fire then)
                    os.set_blocking(f.fileno(), False)
            except BaseException:
                f.close()
                raise
            self._out = f

    @property
    def seq(self) -> int:
        """Sequence number the next send will use."""
        return self._seq

    def send(self, commands: Sequence[RobotCommand], team: Team) -> None:
        if self._out is None:
            return
        data = bytearray()
        for c in commands:
            try:
                data += encode_frame(c, team, self._seq, self.dribbler_power)
            except FrameError as e:
                self.stats.send_errors += 1
                self.stats.note_error(str(e))
        self._seq = (self._seq + 1) & 0xFF
        try:
            n = self._out.write(bytes(data))
            self._out.flush()
        except OSError as e:  # BlockingIOError: the device's buffer is full - the frame is dropped
            self.stats.send_errors += 1
            self.stats.note_error(f"radio write to {self.path} failed: {e}")
            return
        if n is None:  # non-blocking raw file, nothing could be written
            n = 0
        if n < len(data):  # a short write: the robots whose frames were cut off got nothing
            self.stats.send_errors += 1
            self.stats.short_writes += 1
            self.stats.note_error(f"radio write to {self.path}: only {n} of {len(data)} bytes written "
                                  f"({(len(data) - n + FRAME_SIZE - 1) // FRAME_SIZE} robots' frames lost)")
        self.stats.frames += 1
        self.stats.commands += n // FRAME_SIZE
        self.stats.bytes += n

    def poll_feedback(self) -> Feedback:
        return Feedback()

    def close(self) -> None:
        if self._out is not None and self._own:
            self._out.close()
        self._out = None
