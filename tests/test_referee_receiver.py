"""The referee receiver: a restarted game controller (new source, counter from 0) does not lock the team out;
a HALT from anyone is obeyed at once; a new source or counter reset is followed once it proves itself."""

from __future__ import annotations

import socket

from runtime.radio.referee import RefereeReceiver, encode_referee


def offline(prove: int = 3) -> RefereeReceiver:
    """A receiver fed by hand (its socket never receives)."""
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    rx = RefereeReceiver(sock=s, prove=prove)
    rx.close()
    return rx


def pkt(command: str, counter: int, ts: int, source: str | None = "gc-a") -> bytes:
    return encode_referee(command, command_counter=counter, packet_timestamp=ts, source=source)


def test_restart_with_halt_takes_effect_at_once_then_the_new_source_is_followed() -> None:
    """The issue's case: NORMAL_START (counter 57, source A), then HALT (counter 0, source B)."""
    rx = offline()
    assert rx.feed(pkt("NORMAL_START", 57, 1_000, "A")).command == "NORMAL_START"
    assert rx.feed(pkt("HALT", 0, 2_000, "B")).command == "HALT"  # at once
    assert rx.halts_at_once == 1 and rx.switches == 0
    # the old controller's repeats do not lift the foreign HALT
    assert rx.feed(pkt("NORMAL_START", 57, 2_100, "A")) is None and rx.state.command == "HALT"
    assert rx.feed(pkt("HALT", 0, 2_200, "B")).command == "HALT"
    st = rx.feed(pkt("HALT", 0, 2_300, "B"))  # third packet with advancing timestamps: B is followed
    assert st is not None and rx.switches == 1 and rx.state.source == "B"
    assert rx.feed(pkt("STOP", 1, 2_400, "B")).command == "STOP"  # B's next command: at once
    assert rx.feed(pkt("FORCE_START", 58, 2_500, "A")) is None and rx.state.command == "STOP"  # A: foreign now


def test_a_new_source_other_than_halt_waits_until_proven() -> None:
    rx = offline()
    rx.feed(pkt("HALT", 12, 1_000, "A"))
    assert rx.feed(pkt("FORCE_START", 0, 2_000, "B")) is None
    assert rx.feed(pkt("FORCE_START", 0, 2_000, "B")) is None  # timestamp did not advance: no progress
    assert rx.feed(pkt("FORCE_START", 0, 2_100, "B")) is None
    assert rx.state.command == "HALT" and rx.other_source == 3
    assert rx.feed(pkt("FORCE_START", 0, 2_200, "B")).command == "FORCE_START"
    assert rx.switches == 1


def test_the_followed_source_commanding_again_cancels_a_candidate() -> None:
    rx = offline()
    rx.feed(pkt("STOP", 5, 1_000, "A"))
    rx.feed(pkt("FORCE_START", 0, 1_100, "B"))
    rx.feed(pkt("FORCE_START", 0, 1_200, "B"))
    assert rx.feed(pkt("NORMAL_START", 6, 1_250, "A")).command == "NORMAL_START"
    assert rx.feed(pkt("FORCE_START", 0, 1_300, "B")) is None  # B starts proving again from 1
    assert rx.state.command == "NORMAL_START"


def test_counter_reset_without_source_id_is_followed_once_proven() -> None:
    rx = offline()
    rx.feed(pkt("FORCE_START", 40, 1_000, None))
    assert rx.feed(pkt("STOP", 0, 5_000, None)) is None and rx.out_of_order == 1
    assert rx.feed(pkt("STOP", 0, 5_100, None)) is None
    assert rx.feed(pkt("STOP", 1, 5_200, None)).command == "STOP" and rx.switches == 1
    assert rx.feed(pkt("HALT", 0, 6_000, None)).command == "HALT"  # a reset HALT: at once, always


def test_a_single_stale_packet_changes_nothing() -> None:
    rx = offline()
    rx.feed(pkt("STOP", 8, 1_000))
    assert rx.feed(pkt("FORCE_START", 7, 900)) is None
    assert rx.feed(pkt("STOP", 8, 1_100)) is not None  # the repeat in force again
    assert rx.state.command == "STOP" and rx.out_of_order == 1
    assert "1 out of order" in rx.status() and rx.heard == 3


def test_halt_from_a_second_controller_while_the_first_goes_on() -> None:
    """Two controllers on the address: one HALT is enough; the first one's new command lifts it."""
    rx = offline()
    rx.feed(pkt("FORCE_START", 3, 1_000, "A"))
    assert rx.feed(pkt("HALT", 0, 1_050, "B")).command == "HALT"
    assert rx.feed(pkt("FORCE_START", 3, 1_100, "A")) is None  # a repeat: still halted
    assert rx.feed(pkt("STOP", 4, 1_200, "A")).command == "STOP"  # a new command of the followed one


def test_the_scripted_sender_speaks_the_wire_format() -> None:
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).parent))
    from referee_sender import RefereeSender, parse_script

    steps = parse_script("0 STOP A 1; 2 BALL_PLACEMENT_BLUE A 2 1.5,-0.5; 3 -")
    assert steps[1].target == (1.5, -0.5) and steps[2].command is None
    sender = RefereeSender(("127.0.0.1", 9), steps)
    rx = offline()
    st = rx.feed(sender.packet(steps[1], 100.0))
    assert st.command == "BALL_PLACEMENT_BLUE" and st.designated_position == (1.5, -0.5) and st.source == "A"
    import pytest

    with pytest.raises(ValueError, match="bad script step"):
        parse_script("1 STOP")
