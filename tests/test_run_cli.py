"""`tactic run`: --sim against the built-in world, commands to loopback grSim / SSL-simulation listeners."""

from __future__ import annotations

import socket
import threading
from pathlib import Path

import pytest

from tactic_dsl.cli import main

pytest.importorskip("runtime.world.physics")

SCENE = str(Path(__file__).resolve().parent.parent / "examples" / "goalkeeper.scene")
GOAL = ["--goal", "distance(self, (-4 m, 0 m)) < 0.2 m"]


class Listener:
    """A loopback UDP socket on an ephemeral port collecting datagrams in a thread."""

    def __init__(self) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(0.1)
        self.port = self.sock.getsockname()[1]
        self.packets: list[bytes] = []
        self._stop = threading.Event()
        self._t = threading.Thread(target=self._run, daemon=True)
        self._t.start()

    def _run(self) -> None:
        while not self._stop.is_set():
            try:
                data, _ = self.sock.recvfrom(65536)
            except TimeoutError:
                continue
            except OSError:
                return
            self.packets.append(data)

    def close(self) -> None:
        """Stop the thread, then take what is still queued: a lockstep run on the native core can send all its
        datagrams within the thread's first wake-up, and those left in the socket were lost (5 of 24 seen)."""
        self._stop.set()
        self._t.join(2)
        self.sock.setblocking(False)
        while True:
            try:
                self.packets.append(self.sock.recvfrom(65536)[0])
            except OSError:  # BlockingIOError: nothing left
                break
        self.sock.close()


def test_run_sim_drives_the_built_in_world(capsys):
    assert main(["run", SCENE, "--sim", "--seconds", "0.5", *GOAL]) == 1  # 0.5 s is too short to get there
    out = capsys.readouterr()
    assert "frames" in out.err and "trees" in out.err
    assert out.out.splitlines()[-1].endswith("ran 0.5 s without reaching the goal (exit 1)")
    assert "Traceback" not in out.err


def test_run_lockstep_sim_replans_the_attacker_to_a_goal(capsys):
    """In lockstep the built-in world waits for the planner: closed-loop BK-BGT scores against the keeper."""
    attacker = str(Path(__file__).parent.parent / "examples" / "attacker.scene")
    assert main(["run", attacker, "--sim", "--lockstep", "--iterations", "1000", "--seconds", "10"]) == 0
    out = capsys.readouterr()
    assert "goal reached at" in out.out.splitlines()[-1] and out.out.endswith("(exit 0)\n")
    assert "reached the goal" in out.err


def test_lockstep_needs_the_built_in_world(capsys):
    assert main(["run", SCENE, "--vision", "udp://224.5.23.2:10020", "--lockstep"]) == 2


def test_run_sim_without_goal_uses_scene_defaults(capsys):
    assert main(["run", SCENE, "--seconds", "0.3", "--team", "yellow"]) == 1
    assert "without reaching the goal (exit 1)" in capsys.readouterr().out


def test_run_grsim_radio_sends_decodable_packets(capsys):
    from runtime.radio.proto import grSim_Packet_pb2

    lis = Listener()
    try:
        assert main(["run", SCENE, "--sim", "--lockstep", "--iterations", "20", "--seconds", "0.4", "--radio",
                     f"grsim://127.0.0.1:{lis.port}", *GOAL]) == 1  # simulated time: 24 frames whatever the load
    finally:
        lis.close()
    assert len(lis.packets) > 5
    pkt = grSim_Packet_pb2.grSim_Packet()
    pkt.ParseFromString(lis.packets[-1])
    assert pkt.HasField("commands") and not pkt.commands.isteamyellow
    assert [rc.id for rc in pkt.commands.robot_commands] == [0]


def test_run_sslsim_radio_sends_decodable_packets(capsys):
    from runtime.radio.proto import ssl_simulation_robot_control_pb2

    lis = Listener()
    try:
        assert main(["run", SCENE, "--sim", "--lockstep", "--iterations", "20", "--seconds", "0.4", "--team",
                     "yellow", "--radio", f"sslsim://127.0.0.1:{lis.port}", *GOAL]) == 1
    finally:
        lis.close()
    assert len(lis.packets) > 5
    for data in lis.packets:
        msg = ssl_simulation_robot_control_pb2.RobotControl()
        msg.ParseFromString(data)
        assert [c.id for c in msg.robot_commands] == [0]
        assert msg.robot_commands[0].move_command.WhichOneof("command") == "local_velocity"


@pytest.mark.parametrize("url", ["bogus://x", "grsim://127.0.0.1:notaport", "sslsim-yellow://127.0.0.1:1"])
def test_run_bad_radio_url_exits_2(url, capsys):
    assert main(["run", SCENE, "--seconds", "0.2", "--radio", url]) == 2
    err = capsys.readouterr().err
    assert "error" in err and "Traceback" not in err


def test_run_errors_in_files_exit_1(tmp_path, capsys):
    bad = tmp_path / "bad.tactic"
    bad.write_text("tactic t() { start nowhere }\nscene s { robot 0 at (0 m, 0 m) runs t() }\n")
    assert main(["run", str(bad), "--seconds", "0.2"]) == 1


def test_run_closes_the_loop_over_vision_packets(capsys):
    """Vision (SSL-Vision wrapper packets on a loopback port) -> world -> BK-BGT replanning -> grSim commands:
    the attacker, seeing the ball ahead, is driven toward it."""
    import time

    from runtime.radio.proto import grSim_Packet_pb2
    from runtime.radio.vision import encode_detection, encode_geometry
    from runtime.world.field import Field
    from runtime.world.types import RobotId

    attacker = str(Path(__file__).resolve().parent.parent / "examples" / "attacker.scene")
    probe = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    probe.bind(("127.0.0.1", 0))
    vision_port = probe.getsockname()[1]
    probe.close()
    radio = Listener()
    stop = threading.Event()

    def camera() -> None:  # a fake SSL-Vision: the scene's start, still, at 60 Hz
        out = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        robots = [(RobotId("blue", 0), -0.5, -0.5, 0.0), (RobotId("blue", 1), 2.5, -1.5, 1.57),
                  (RobotId("yellow", 0), 4.3, 0.0, 3.14), (RobotId("yellow", 1), 2.5, 2.0, 0.0)]
        frame = 0
        while not stop.is_set():
            if frame % 30 == 0:
                out.sendto(encode_geometry(Field.division("B")), ("127.0.0.1", vision_port))
            out.sendto(encode_detection(time.time(), frame_number=frame, robots=robots, balls=[(1.0, 0.5)]),
                       ("127.0.0.1", vision_port))
            frame += 1
            time.sleep(1 / 60)
        out.close()

    cam = threading.Thread(target=camera, daemon=True)
    cam.start()
    try:
        code = main(["run", attacker, "--vision", f"udp://127.0.0.1:{vision_port}",
                     "--radio", f"grsim://127.0.0.1:{radio.port}", "--seconds", "1.0"])
    finally:
        stop.set()
        cam.join(2)
        radio.close()
    assert code == 1  # 1 s: not at the goal yet
    moving = []
    for data in radio.packets:
        pkt = grSim_Packet_pb2.grSim_Packet()
        pkt.ParseFromString(data)
        for c in pkt.commands.robot_commands:
            if c.id == 0 and not pkt.commands.isteamyellow:
                moving.append(abs(c.veltangent) + abs(c.velnormal))
    assert len(moving) > 20  # commands flowed at the loop's rate
    assert max(moving) > 0.3  # and the planner drove the attacker (not only watchdog stops)
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert "warning: --vision without --referee" in err  # live vision, no game controller: said once


def test_run_obeys_a_referee_halt(capsys):
    """A game-controller HALT on the referee port: every command `tactic run` sends is a full stop."""
    import json
    import time

    from runtime.radio.referee import encode_referee

    attacker = str(Path(__file__).resolve().parent.parent / "examples" / "attacker.scene")
    probe = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    probe.bind(("127.0.0.1", 0))
    ref_port = probe.getsockname()[1]
    probe.close()
    stop = threading.Event()

    def game_controller() -> None:
        out = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        while not stop.is_set():
            out.sendto(encode_referee("HALT"), ("127.0.0.1", ref_port))
            time.sleep(0.02)
        out.close()

    gc_thread = threading.Thread(target=game_controller, daemon=True)
    gc_thread.start()
    time.sleep(0.1)
    try:
        code = main(["run", attacker, "--sim", "--seconds", "1.0", "--referee", f"udp://127.0.0.1:{ref_port}",
                     "--radio", "jsonl:-"])
    finally:
        stop.set()
        gc_thread.join(2)
    assert code == 1
    lines = [json.loads(line) for line in capsys.readouterr().out.splitlines() if line.startswith("{")]
    assert len(lines) > 8  # (a loaded machine runs fewer frames in the second)
    later = [c for frame in lines[5:] for c in frame["commands"]]  # after the first HALT packet arrived
    assert later and all(c["forward"] == 0 and c["left"] == 0 and c["angular"] == 0 and c["kick_speed"] == 0
                         and not c["dribbler"] for c in later)
