"""Placement for `tactic calibrate`: SSL-simulation SimulatorControl teleports (the ER-Force simulator; grSim
speaks it on 10300 too) and grSim replacement packets, encoded as the simulators read them; simulator errors in
the SimulatorResponse become rig faults."""

from __future__ import annotations

import math
import socket
import time

import pytest

from runtime.calibrate.rig import GrSimPlacer, SslSimPlacer
from runtime.radio.proto import grSim_Packet_pb2, ssl_gc_common_pb2, ssl_simulation_control_pb2
from runtime.world.types import RobotId

B0 = RobotId("blue", 0)


def test_teleport_carries_the_pose_in_radians_and_the_ball_velocity() -> None:
    data = SslSimPlacer.encode(RobotId("yellow", 3), (1.0, -2.0, math.pi / 2), (0.5, 0.25, 4.0, -1.0))
    cmd = ssl_simulation_control_pb2.SimulatorCommand()
    cmd.ParseFromString(data)
    (t,) = cmd.control.teleport_robot
    assert (t.id.id, t.id.team) == (3, ssl_gc_common_pb2.Team.Value("YELLOW"))
    assert (t.x, t.y, t.orientation, t.present) == pytest.approx((1.0, -2.0, math.pi / 2, True))
    b = cmd.control.teleport_ball
    assert (b.x, b.y, b.z, b.vx, b.vy, b.vz) == pytest.approx((0.5, 0.25, 0.0, 4.0, -1.0, 0.0))


def test_parking_takes_the_others_off_the_field() -> None:
    others = [RobotId("blue", 1), RobotId("yellow", 0)]
    cmd = ssl_simulation_control_pb2.SimulatorCommand()
    cmd.ParseFromString(SslSimPlacer.encode(others[0], None, None, tuple(others)))
    assert [(t.id.id, t.present) for t in cmd.control.teleport_robot] == [(1, False), (0, False)]
    assert all(abs(t.x) >= 20 for t in cmd.control.teleport_robot)  # far outside the walls, not at (0, 0)
    assert not cmd.control.HasField("teleport_ball")


def _server() -> socket.socket:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    s.settimeout(2.0)
    return s


def test_simulator_errors_become_faults() -> None:
    srv = _server()
    placer = SslSimPlacer(srv.getsockname())
    try:
        placer.place(B0, (0.0, 0.0, 0.0), (1.0, 0.0, 2.0, 0.0))
        data, addr = srv.recvfrom(65536)
        cmd = ssl_simulation_control_pb2.SimulatorCommand()
        cmd.ParseFromString(data)
        assert cmd.control.teleport_ball.vx == pytest.approx(2.0)
        resp = ssl_simulation_control_pb2.SimulatorResponse()
        srv.sendto(resp.SerializeToString(), addr)  # grSim answers every command, empty when fine
        err = resp.errors.add()
        err.code, err.message = "TELEPORT", "ball outside the field"
        srv.sendto(resp.SerializeToString(), addr)
        faults: list[str] = []
        for _ in range(100):
            faults += placer.faults()
            if faults:
                break
            time.sleep(0.01)
        assert faults == ["TELEPORT: ball outside the field"]
        assert placer.responses == 2
    finally:
        placer.close()
        srv.close()


def test_grsim_replacement_is_in_degrees() -> None:
    srv = _server()
    placer = GrSimPlacer(srv.getsockname())
    try:
        placer.place(B0, (1.0, 2.0, math.pi), (0.1, 0.2, 3.0, 0.0))
        pkt = grSim_Packet_pb2.grSim_Packet()
        pkt.ParseFromString(srv.recvfrom(65536)[0])
        (r,) = pkt.replacement.robots
        assert (r.x, r.y, r.dir, r.id, r.yellowteam, r.turnon) == pytest.approx((1.0, 2.0, 180.0, 0, False, True))
        assert pkt.replacement.ball.vx == pytest.approx(3.0)
    finally:
        placer.close()
        srv.close()
