"""`tactic run` against a loopback fake simulator that behaves like grSim / the SSL simulation protocol in their
default setup: Division A geometry, 11 robots per team in a formation, 4 cameras, replacement / teleport applied,
robots without commands standing, a kicker that fires only with the ball within 0.109 m of the robot centre.

The fake's physics is the project's own SimWorld on a Division A field (its kicker box reaches 0.1065 m)."""

from __future__ import annotations

import math
import socket
import threading
import time
from pathlib import Path

import pytest

from runtime.radio.commands import RobotCommand
from runtime.radio.grsim import decode_grsim_packet, encode_robots_status
from runtime.radio.proto import (
    grSim_Packet_pb2,
    ssl_simulation_control_pb2,
    ssl_vision_wrapper_pb2,
)
from runtime.radio.sslsim import decode_robot_control, encode_robot_control_response
from runtime.radio.transport import RobotFeedback
from runtime.radio.vision import encode_geometry
from runtime.world.field import Field
from runtime.world.physics import SimWorld
from runtime.world.types import RobotId

pytest.importorskip("runtime.world.physics")

ATTACKER = str(Path(__file__).resolve().parent.parent / "examples" / "attacker.scene")
KICK_REACH = 0.109  # grSim: the kicker fires only while the ball touches it


def erforce_error(code: str, message: str) -> bytes:
    """One ``SimulatorResponse.errors`` entry as the ER-Force simulator encodes it (its ``SimulatorError`` has the
    message string in field 2; the current protocol revision has it in field 3)."""
    c, m = code.encode(), message.encode()
    err = b"\x0a" + bytes([len(c)]) + c + b"\x12" + bytes([len(m)]) + m
    return b"\x0a" + bytes([len(err)]) + err


def formation(team: str) -> dict[RobotId, tuple[float, float, float]]:
    """grSim's default: 11 robots per team on their own half (blue on negative x)."""
    s = -1.0 if team == "blue" else 1.0
    out = {}
    for i in range(11):
        row, col = divmod(i, 4)
        out[RobotId(team, i)] = (s * (1.0 + 1.2 * row), -2.4 + 1.6 * col, 0.0 if team == "blue" else math.pi)
    return out


class FakeSim:
    """Loopback simulator: grSim command port (grSim_Packet commands + replacement), SSL-simulation blue
    control port (RobotControl -> RobotControlResponse with dribbler_ball_contact), simulator control port
    (SimulatorCommand teleports); vision to a unicast port, 4 cameras by quadrant, geometry every 30 frames."""

    def __init__(self, vision_port: int, *, rate: float = 60.0) -> None:
        self.field = Field.division("A")
        robots = formation("blue") | formation("yellow")
        self.world = SimWorld(self.field, robots, (0.0, 0.0))
        self.on = {rid: True for rid in robots}
        self.last_cmd: dict[RobotId, RobotCommand] = {}
        self.vision_port = vision_port
        self.rate = rate
        self.frames = 0
        self.kicks = 0
        self.replacements = 0
        self.commands = 0
        self.lock = threading.Lock()
        self.cmd = self._sock()
        self.team = self._sock()
        self.ctl = self._sock()
        self.out = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._stop = threading.Event()
        self._threads = [threading.Thread(target=f, daemon=True) for f in (self._physics, self._rx_cmd,
                                                                            self._rx_team, self._rx_ctl)]

    @staticmethod
    def _sock() -> socket.socket:
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        s.bind(("127.0.0.1", 0))
        s.settimeout(0.05)
        return s

    def port(self, which: str) -> int:
        return int(getattr(self, which).getsockname()[1])

    def start(self) -> FakeSim:
        for t in self._threads:
            t.start()
        return self

    def close(self) -> None:
        self._stop.set()
        for t in self._threads:
            t.join(2)
        for s in (self.cmd, self.team, self.ctl, self.out):
            s.close()

    # ---- receiving ---------------------------------------------------------------------------------
    def _recv(self, sock: socket.socket):
        while not self._stop.is_set():
            try:
                yield sock.recvfrom(65536)
            except TimeoutError:
                continue
            except OSError:
                return

    def _place(self, rid: RobotId, x: float, y: float, th: float, on: bool) -> None:
        if rid not in self.on:
            return
        self.on[rid] = on
        k = sorted(self.on).index(rid)
        self.world.set_robot(rid, (x, y, th) if on else (100.0 + k, 100.0, 0.0))
        self.last_cmd.pop(rid, None)

    def _rx_cmd(self) -> None:
        for data, _ in self._recv(self.cmd):
            pkt = grSim_Packet_pb2.grSim_Packet()
            pkt.ParseFromString(data)
            with self.lock:
                if pkt.HasField("replacement"):
                    self.replacements += 1
                    for r in pkt.replacement.robots:
                        rid = RobotId("yellow" if r.yellowteam else "blue", r.id)
                        on = r.turnon if r.HasField("turnon") else True
                        self._place(rid, r.x, r.y, math.radians(r.dir), on)
                    if pkt.replacement.HasField("ball"):
                        b = pkt.replacement.ball
                        self.world.set_ball((b.x, b.y, b.vx, b.vy))
                if pkt.HasField("commands"):
                    frame = decode_grsim_packet(data)
                    self._commands(frame.team, frame.commands)

    def _rx_team(self) -> None:
        for data, addr in self._recv(self.team):
            cmds = decode_robot_control(data)
            with self.lock:
                self._commands("blue", cmds)
                fb = [RobotFeedback("blue", c.id, ball_contact=self._touch(RobotId("blue", c.id))) for c in cmds]
            self.team.sendto(encode_robot_control_response(fb), addr)

    def _rx_ctl(self) -> None:
        for data, addr in self._recv(self.ctl):
            msg = ssl_simulation_control_pb2.SimulatorCommand()
            msg.ParseFromString(data)
            answer = b""
            with self.lock:
                self.replacements += 1
                for t in msg.control.teleport_robot:
                    rid = RobotId("yellow" if t.id.team == 1 else "blue", t.id.id)
                    present = t.present if t.HasField("present") else True
                    if present and rid not in self.on:  # as the ER-Force simulator: it has ids 0-10 only
                        answer += erforce_error("CREATE_UNSPEC_ROBOT", f"trying to create robot {t.id.id}, but "
                                                                       "no spec for this robot was found")
                    self._place(rid, t.x, t.y, t.orientation, present)
                if msg.control.HasField("teleport_ball"):
                    b = msg.control.teleport_ball
                    self.world.set_ball((b.x, b.y, b.vx, b.vy))
            if answer:  # the ER-Force simulator answers a SimulatorCommand only with errors
                self.ctl.sendto(answer, addr)

    def _commands(self, team: str, cmds: list[RobotCommand]) -> None:
        self.commands += 1
        for c in cmds:
            rid = RobotId(team, c.id)
            if rid in self.on and self.on[rid]:
                self.last_cmd[rid] = c

    # ---- physics and vision ------------------------------------------------------------------------
    def _touch(self, rid: RobotId) -> bool:
        st = self.world.state()
        r = st.robots[rid]
        dx, dy = st.ball.x - r.x, st.ball.y - r.y
        return math.hypot(dx, dy) <= KICK_REACH and dx * math.cos(r.theta) + dy * math.sin(r.theta) > 0

    def _physics(self) -> None:
        t0 = time.monotonic()
        while not self._stop.is_set():
            with self.lock:
                actions = {}
                for rid, c in self.last_cmd.items():
                    a = c.to_action()
                    if a.kick_speed > 0:
                        if self._touch(rid):
                            self.kicks += 1
                        else:  # grSim: no touch, no kick (the command is lost, not queued)
                            a = RobotCommand(c.id, c.forward, c.left, c.angular, 0.0, c.chip, c.dribbler).to_action()
                    actions[rid] = a
                self.world.step(actions, 1 / self.rate)
                for rid, c in list(self.last_cmd.items()):  # a kick fires once per command packet
                    if c.kick_speed > 0:
                        self.last_cmd[rid] = RobotCommand(c.id, c.forward, c.left, c.angular, 0.0, c.chip, c.dribbler)
                self._publish()
                self.frames += 1
            delay = t0 + self.frames / self.rate - time.monotonic()
            if delay > 0:
                time.sleep(delay)

    def _publish(self) -> None:
        st = self.world.state()
        t = 1000.0 + st.t
        if self.frames % 30 == 0:
            self.out.sendto(encode_geometry(self.field), ("127.0.0.1", self.vision_port))
        for cam, (sx, sy) in enumerate(((1, 1), (-1, 1), (-1, -1), (1, -1))):
            p = ssl_vision_wrapper_pb2.SSL_WrapperPacket()
            d = p.detection
            d.frame_number, d.t_capture, d.t_sent, d.camera_id = self.frames, t, t, cam
            for rid, rs in st.robots.items():
                if not self.on[rid] or (rs.x >= 0) != (sx > 0) or (rs.y >= 0) != (sy > 0):
                    continue
                side = d.robots_blue if rid.team == "blue" else d.robots_yellow
                side.add(confidence=1.0, robot_id=rid.id, x=rs.x * 1000, y=rs.y * 1000, orientation=rs.theta,
                         pixel_x=0, pixel_y=0, height=150)
            b = st.ball
            if (b.x >= 0) == (sx > 0) and (b.y >= 0) == (sy > 0):
                d.balls.add(confidence=1.0, x=b.x * 1000, y=b.y * 1000, z=0, pixel_x=0, pixel_y=0)
            self.out.sendto(p.SerializeToString(), ("127.0.0.1", self.vision_port))


def free_port() -> int:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    port = int(s.getsockname()[1])
    s.close()
    return port


class FakeProcess:
    """The fake simulator in its own process (as a real simulator is: it must not share our interpreter);
    ``result()`` stops it and returns its final counters and world."""

    def __init__(self, vision_port: int, *extra: str) -> None:
        import json
        import subprocess
        import sys

        root = str(Path(__file__).resolve().parent.parent)
        self.vision_port = vision_port
        self.proc = subprocess.Popen([sys.executable, __file__, str(vision_port), *extra], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, text=True, cwd=root,
                                     env={**__import__("os").environ, "PYTHONPATH": root})
        assert self.proc.stdout is not None
        self.ports = json.loads(self.proc.stdout.readline())

    def port(self, which: str) -> int:
        return int(self.ports[which])

    def result(self) -> dict:
        import json

        out, _ = self.proc.communicate("quit\n", timeout=10)
        return json.loads(out.splitlines()[-1])


def serve(vision_port: int, listen: bool = True) -> None:
    """Run a FakeSim until a line arrives on stdin; print its ports first and its counters at the end."""
    import json
    import sys

    sim = FakeSim(vision_port)
    if not listen:
        sim._threads = sim._threads[:1]
    sim.start()
    print(json.dumps({k: sim.port(k) for k in ("cmd", "team", "ctl")}), flush=True)
    sys.stdin.readline()
    sim.close()
    st = sim.world.state()
    print(json.dumps({"kicks": sim.kicks, "replacements": sim.replacements, "on": sum(sim.on.values()),
                      "ball": [st.ball.x, st.ball.y], "half_length": sim.field.half_length}), flush=True)


@pytest.fixture
def fake():
    sim = FakeProcess(free_port())
    yield sim
    if sim.proc.poll() is None:
        sim.proc.kill()
        sim.proc.wait()


def run_cli(args: list[str]) -> int:
    from tactic_dsl.cli import main

    return main(args)


def test_fake_grsim_default_setup_attacker_places_and_scores(fake, capsys):
    """Division A, 22 robots, kicker reach 0.109 m: `--place` puts the scene's start into the simulator
    (the other 18 robots off the field), the planner plans on the 12 x 9 m field vision reports, and the
    attacker scores: exit 0 at the goal. (60 s of run time: real grSim scored in 3.7-11.5 s in 6 of 7 runs and
    once in 46 s, so the test asks that it scores, not how fast.)"""
    code = run_cli(["run", ATTACKER, "--vision", f"udp://127.0.0.1:{fake.vision_port}",
                    "--radio", f"grsim://127.0.0.1:{fake.port('cmd')}", "--place", "--seconds", "60"])
    out = capsys.readouterr()
    assert "Traceback" not in out.err
    assert code == 0, out.out + out.err
    last = out.out.splitlines()[-1]
    assert "goal reached at" in last and last.endswith("(exit 0)")
    assert "vision reports a 12 x 9 m field" in out.err  # said once: the scene is division B
    assert out.err.count("vision reports a") == 1
    res = fake.result()
    assert res["replacements"] >= 1 and res["kicks"] >= 1
    assert res["ball"][0] > res["half_length"]  # in the real (Division A) goal, not at x = 4.5 m
    assert res["on"] == 4  # only the scene's robots are left on the field


def test_fake_sslsim_protocol_attacker_places_and_scores(fake, capsys):
    """The same through the SSL simulation protocol: RobotControl on the team port (its answers carry
    dribbler_ball_contact, which feeds has_ball), SimulatorCommand teleports on the control port."""
    code = run_cli(["run", ATTACKER, "--vision", f"udp://127.0.0.1:{fake.vision_port}",
                    "--radio", f"sslsim://127.0.0.1:{fake.port('team')}?control={fake.port('ctl')}",
                    "--place", "--seconds", "60"])
    out = capsys.readouterr()
    assert code == 0, out.out + out.err
    assert "goal reached at" in out.out.splitlines()[-1]
    assert fake.result()["kicks"] >= 1


def test_without_place_every_robot_of_the_simulator_is_an_obstacle(fake, capsys):
    """No --place: vision shows 22 robots, 18 of which the scene lacks (the issue's KeyError 'no robot blue2
    in this world' stopped the whole team). They are obstacles; commands go to our scene robot only."""
    import json

    code = run_cli(["run", ATTACKER, "--vision", f"udp://127.0.0.1:{fake.vision_port}",
                    "--radio", "jsonl:-", "--seconds", "1.5", "--keep-running"])
    out = capsys.readouterr()
    assert "Traceback" not in out.err and "KeyError" not in out.err
    assert code == 1  # --keep-running to --seconds, the goal not reached in 1.5 s
    frames = [json.loads(line) for line in out.out.splitlines() if line.startswith("{")]
    assert len(frames) >= 10  # about 90 at 60 Hz; a loaded machine gave 29-30 (the count is not the point)
    assert all([c["id"] for c in f["commands"]] == [0] for f in frames)
    assert any(abs(c["forward"]) + abs(c["left"]) > 0.3 for f in frames for c in f["commands"])
    assert "controller errors" not in out.err


def test_no_vision_exits_3_with_the_reason(capsys):
    port = free_port()
    code = run_cli(["run", ATTACKER, "--vision", f"udp://127.0.0.1:{port}", "--radio", "jsonl:-",
                    "--wait-vision", "0.3"])
    out = capsys.readouterr()
    assert code == 3
    assert out.out.splitlines()[-1] == (f"attacker_vs_keeper: no vision packets on udp://127.0.0.1:{port}: is the "
                                        "simulator running and publishing there? (exit 3)")


def test_place_timeout_exits_5_with_what_is_wrong(capsys):
    """A vision source that ignores replacement packets: --place says what vision still shows."""
    vport = free_port()
    sim = FakeProcess(vport, "--deaf")  # physics and vision only: nobody listens to commands
    try:
        code = run_cli(["run", ATTACKER, "--vision", f"udp://127.0.0.1:{vport}",
                        "--radio", f"grsim://127.0.0.1:{sim.port('cmd')}", "--place", "--place-timeout", "0.5"])
    finally:
        sim.result()
    last = capsys.readouterr().out.splitlines()[-1]
    assert code == 5 and "did not confirm the placement" in last and "(exit 5)" in last


def test_place_says_what_the_simulator_answered(fake, capsys, tmp_path):
    """A scene robot the simulator has no robot for (the ER-Force simulator has ids 0-10 per team): --place
    ends with exit 5 and the simulator's own answer, not only "blue12 not seen"."""
    scene = Path(ATTACKER).read_text().replace('"../tactics/', f'"{Path(ATTACKER).parent.parent}/tactics/')
    (tmp_path / "a12.scene").write_text(scene.replace("robot 1 at", "robot 12 at"))
    code = run_cli(["run", str(tmp_path / "a12.scene"), "--vision", f"udp://127.0.0.1:{fake.vision_port}",
                    "--radio", f"sslsim://127.0.0.1:{fake.port('team')}?control={fake.port('ctl')}",
                    "--place", "--place-timeout", "0.5"])
    out = capsys.readouterr()
    last = out.out.splitlines()[-1]
    assert code == 5 and "blue12 not seen" in last and last.endswith("(exit 5)")
    assert "the simulator answered CREATE_UNSPEC_ROBOT: trying to create robot 12" in last
    assert out.err.count("--place: the simulator answered CREATE_UNSPEC_ROBOT") == 1  # said once, not per send


def test_robot_status_feeds_has_ball():
    """grSim's Robots_Status (sent on change) and SSL-simulation ball contact override the vision estimate."""
    from runtime.radio import VisionSource, VisionTracker
    from runtime.radio.grsim import decode_robots_status
    from runtime.radio.transport import Feedback
    from runtime.radio.vision import encode_detection

    src = VisionSource(VisionTracker("blue"))
    src.feed([encode_detection(1.0, robots=[(RobotId("blue", 0), 0.0, 0.0, 0.0)], balls=[(0.115, 0.0)])], 0.0)
    assert not src.poll(0.0).robots[RobotId("blue", 0)].has_ball  # 0.115 m: beyond the kicker
    fb = decode_robots_status(encode_robots_status([RobotFeedback("blue", 0, infrared=True)]), "blue")
    src.on_feedback(Feedback(robots=fb), 0.0)
    assert src.poll(5.0).robots[RobotId("blue", 0)].has_ball  # a state: valid until the next change
    src.on_feedback(Feedback(robots=[RobotFeedback("blue", 0, ball_contact=False)]), 5.0)
    assert not src.poll(5.1).robots[RobotId("blue", 0)].has_ball
    # the status line and the summary say that feedback arrives and what it did
    src.on_feedback(Feedback(robots=[RobotFeedback("yellow", 0, ball_contact=True)]), 5.1)  # not ours
    assert src.status().endswith("; feedback 2 reports, has_ball changed 1")


if __name__ == "__main__":
    import sys

    serve(int(sys.argv[1]), listen="--deaf" not in sys.argv[2:])
