"""Vision: wrapper packets -> tracked WorldState; geometry; perspective flip; bad packets survived."""

from __future__ import annotations

import math
import socket
import time

import pytest

from runtime.radio import VisionReceiver, VisionSource, VisionTracker, field_from_geometry
from runtime.radio.proto import ssl_vision_wrapper_pb2
from runtime.radio.udp import UdpAddress
from runtime.radio.vision import encode_detection, encode_geometry, hold_reach
from runtime.world.field import Field
from runtime.world.types import RobotId


def detection(t: float, cam: int = 0, frame: int = 0, blue=(), yellow=(), balls=()) -> bytes:
    """blue/yellow: (id, x_mm, y_mm, orientation); balls: (x_mm, y_mm[, confidence])."""
    p = ssl_vision_wrapper_pb2.SSL_WrapperPacket()
    d = p.detection
    d.frame_number, d.t_capture, d.t_sent, d.camera_id = frame, t, t, cam
    for rid, x, y, o in blue:
        d.robots_blue.add(confidence=1.0, robot_id=rid, x=x, y=y, orientation=o, pixel_x=0, pixel_y=0)
    for rid, x, y, o in yellow:
        d.robots_yellow.add(confidence=1.0, robot_id=rid, x=x, y=y, orientation=o, pixel_x=0, pixel_y=0)
    for b in balls:
        d.balls.add(confidence=b[2] if len(b) > 2 else 0.9, x=b[0], y=b[1], pixel_x=0, pixel_y=0)
    return p.SerializeToString()


def geometry(length=12000, width=9000, goal=1800, depth=180, boundary=300, pen_d=1800, pen_w=3600) -> bytes:
    p = ssl_vision_wrapper_pb2.SSL_WrapperPacket()
    f = p.geometry.field
    f.field_length, f.field_width, f.goal_width, f.goal_depth, f.boundary_width = (
        length,
        width,
        goal,
        depth,
        boundary,
    )
    f.penalty_area_depth, f.penalty_area_width, f.center_circle_radius = pen_d, pen_w, 500
    return p.SerializeToString()


def test_mm_to_m_and_both_teams():
    tr = VisionTracker("blue")
    assert tr.world_state() is None
    assert tr.feed(
        detection(10.0, blue=[(3, 1000, -500, 0.5)], yellow=[(1, -2000, 250, 3.0)], balls=[(100, 200)])
    )
    w = tr.world_state()
    assert w is not None and w.t == 0.0
    b3 = w.robots[RobotId("blue", 3)]
    assert (b3.x, b3.y, b3.theta) == pytest.approx((1.0, -0.5, 0.5))
    assert w.robots[RobotId("yellow", 1)].x == pytest.approx(-2.0)
    assert (w.ball.x, w.ball.y) == pytest.approx((0.1, 0.2))


def test_velocity_estimate_converges():
    tr = VisionTracker("blue")
    vx, w = 1.5, 2.0  # m/s, rad/s
    for k in range(120):
        t = k / 60
        tr.feed(
            detection(
                100.0 + t,
                frame=k,
                blue=[(0, 1000 * vx * t, 0, w * t - math.pi * 0)],
                balls=[(-1000 + 1000 * 0.8 * t, 500)],
            )
        )
    ws = tr.world_state()
    r = ws.robots[RobotId("blue", 0)]
    assert r.vx == pytest.approx(vx, abs=0.05) and r.vy == pytest.approx(0.0, abs=0.05)
    assert r.w == pytest.approx(w, abs=0.1)
    assert ws.ball.vx == pytest.approx(0.8, abs=0.05)
    assert ws.t == pytest.approx(119 / 60)


def test_cameras_are_merged():
    tr = VisionTracker("yellow")
    tr.feed(detection(5.0, cam=0, blue=[(1, -3000, 0, 0.0)], balls=[(-100, 0)]))
    tr.feed(detection(5.0, cam=1, yellow=[(2, 3000, 0, 0.0)]))
    # an overlap: both cameras see yellow 2 at the same instant, slightly apart -> averaged
    tr.feed(detection(5.016, cam=0, yellow=[(2, 3010, 0, 0.0)]))
    tr.feed(detection(5.016, cam=1, yellow=[(2, 3030, 0, 0.0)]))
    w = tr.world_state()
    assert set(w.robots) == {RobotId("blue", 1), RobotId("yellow", 2)}
    assert 3.0 < w.robots[RobotId("yellow", 2)].x < 3.03


def test_overlapping_cameras_that_disagree_give_no_velocity_to_a_still_object():
    """The ER-Force simulator (default realism: object_position_offset 0.02 m, camera_overlap 1 m) shows an
    object in the overlap of its two cameras 2 cm toward each camera, both at the same capture instant.
    The frame's measurements are averaged first and filtered once: a ball and a robot standing still there
    stay still. (The first camera's frame used to go through the filter alone and the second was only
    averaged into the position: a still ball at x = 1 m read -1.3 m/s, and the attacker, "moving" at
    -1.7 m/s, never reached it in 25 s.)"""
    tr = VisionTracker("blue")
    for k in range(240):
        t = 100.0 + k / 65
        for cam, off in ((0, -20.0), (1, 20.0)):
            tr.feed(detection(t, cam=cam, frame=k, blue=[(0, 200.0 + off, 500.0, 0.0)], balls=[(1000.0 + off, 500.0)]))
    ws = tr.world_state()
    r = ws.robots[RobotId("blue", 0)]
    assert math.hypot(ws.ball.vx, ws.ball.vy) < 0.01 and math.hypot(r.vx, r.vy) < 0.01
    assert (ws.ball.x, r.x) == pytest.approx((1.0, 0.2), abs=1e-6)


def test_overlap_average_is_filtered_like_one_camera():
    """A moving object seen by two cameras at each instant (one 2 cm left of the truth, one 2 cm right) is
    tracked exactly as one camera that saw the truth would track it."""
    two, one = VisionTracker("blue"), VisionTracker("blue")
    for k in range(90):
        t = 5.0 + k / 60
        x = 1000.0 * (-1.0 + 1.2 * t - 6.0)
        one.feed(detection(t, frame=k, blue=[(3, x, 0.0, 0.1 * k)], balls=[(x, 300.0)]))
        for cam, off in ((1, 20.0), (0, -20.0)):
            two.feed(detection(t, cam=cam, frame=k, blue=[(3, x + off, 0.0, 0.1 * k)], balls=[(x + off, 300.0)]))
    a, b = one.world_state(), two.world_state()
    ra, rb = a.robots[RobotId("blue", 3)], b.robots[RobotId("blue", 3)]
    assert (rb.x, rb.vx, rb.theta, rb.w) == pytest.approx((ra.x, ra.vx, ra.theta, ra.w), abs=1e-9)
    assert (b.ball.x, b.ball.vx) == pytest.approx((a.ball.x, a.ball.vx), abs=1e-9)
    assert rb.vx == pytest.approx(1.2, abs=0.02)


def test_cameras_offsets_are_learned_so_a_missing_detection_moves_nothing():
    """The ER-Force simulator's two cameras see everything 2 cm toward themselves and miss 5 % of the ball's and
    2 % of the robots' detections. Seen by one camera only, a still ball jumped 2 cm and read up to 0.4 m/s
    (p95 0.26 m/s over 20 s); with each camera's offset learned from the frames both saw, it stays still, and
    the world between the two cameras' packets of one instant is right too."""
    import numpy as np

    rng = np.random.default_rng(3)
    tr = VisionTracker("blue")
    speeds, mid = [], []
    for k in range(1300):
        t = 100.0 + k / 65
        for cam, off in ((0, -20.0), (1, 20.0)):
            blue = [] if rng.random() < 0.02 else [(0, 200.0 + off + rng.normal(0, 1.3), 500.0, 0.0)]
            balls = [] if rng.random() < 0.05 else [(1000.0 + off + rng.normal(0, 1.4), 500.0 + rng.normal(0, 1.4))]
            tr.feed(detection(t, cam=cam, frame=k, blue=blue, balls=balls))
            if k > 130 and cam == 0:
                mid.append(tr.world_state().ball.x)
        if k > 130:  # after 2 s
            b = tr.world_state().ball
            speeds.append(math.hypot(b.vx, b.vy))
    assert float(np.percentile(speeds, 95)) < 0.06 and max(speeds) < 0.12
    assert max(abs(x - 1.0) for x in mid) < 0.006
    r = tr.world_state().robots[RobotId("blue", 0)]
    assert abs(r.x - 0.2) < 0.004 and math.hypot(r.vx, r.vy) < 0.1


def test_geometry_packets_set_the_field():
    tr = VisionTracker("blue")
    assert tr.field == Field()
    assert tr.feed(geometry())
    assert tr.field.length == 12.0 and tr.field.goal_width == 1.8 and tr.field.defense_width == 3.6
    assert tr.geometry_received and tr.stats.geometry == 1
    assert not tr.feed(geometry(length=0))  # unusable dimensions: counted, field kept
    assert tr.stats.bad_geometry == 1 and tr.field.length == 12.0
    p = ssl_vision_wrapper_pb2.SSL_WrapperPacket()
    p.ParseFromString(geometry(length=9000, width=6000, goal=1000, pen_d=1000, pen_w=2000))
    assert field_from_geometry(p.geometry.field) == Field.division("B")
    for f in (Field.division("A"), Field.division("B")):
        tr.feed(encode_geometry(f))
        assert tr.field == f


def simulator_geometry(half_length: float, half_width: float, depth: float, width: float, shift: float = 0.0,
                       center_circle: float | None = 500.0) -> bytes:
    """Geometry as grSim and the ER-Force simulator send it: no penalty_area_* fields, the defense area as field
    lines (grSim draws the PenaltyStretch line half a line width inside: ``shift``), the centre circle as an
    arc and no center_circle_radius."""
    p = ssl_vision_wrapper_pb2.SSL_WrapperPacket()
    f = p.geometry.field
    f.field_length, f.field_width = round(2 * half_length), round(2 * half_width)
    f.goal_width, f.goal_depth, f.boundary_width = 1800, 180, 250
    hl, dw = half_length, width / 2
    lines = [("TopTouchLine", -hl, half_width, hl, half_width), ("LeftGoalLine", -hl, -half_width, -hl, half_width),
             ("LeftPenaltyStretch", -hl + depth - shift, -dw, -hl + depth - shift, dw),
             ("RightPenaltyStretch", hl - depth + shift, -dw, hl - depth + shift, dw),
             ("LeftFieldLeftPenaltyStretch", -hl, dw, -hl + depth, dw),
             ("LeftFieldRightPenaltyStretch", -hl, -dw, -hl + depth, -dw),
             ("RightFieldRightPenaltyStretch", hl, dw, hl - depth, dw),
             ("RightFieldLeftPenaltyStretch", hl, -dw, hl - depth, -dw)]
    for name, x1, y1, x2, y2 in lines:
        line = f.field_lines.add(name=name, thickness=10)
        line.p1.x, line.p1.y, line.p2.x, line.p2.y = x1, y1, x2, y2
    if center_circle is not None:
        arc = f.field_arcs.add(name="CenterCircle", radius=center_circle, a1=0.0, a2=6.283, thickness=10)
        arc.center.x, arc.center.y = 0.0, 0.0
    return p.SerializeToString()


def test_defense_area_from_the_field_lines_of_simulator_geometry():
    """grSim and the ER-Force simulator send no penalty_area_* fields: the defense area is in the field lines.
    ER-Force's default (12.04 x 9.02 m) used to get Division B's 1 x 2 m defense area (the goalkeeper's
    ``ball_in(own_defense_area)`` on 2 of the real 6.5 m^2)."""
    tr = VisionTracker("blue")
    tr.feed(simulator_geometry(6020.0, 4510.0, 1800.0, 3600.0, center_circle=600.0))  # ER-Force, -g 2020
    assert (tr.field.length, tr.field.width) == pytest.approx((12.04, 9.02))
    assert (tr.field.defense_depth, tr.field.defense_width, tr.field.center_radius) == pytest.approx((1.8, 3.6, 0.6))
    tr.feed(simulator_geometry(4500.0, 3000.0, 1000.0, 2000.0, shift=5.0))  # grSim, Division B
    assert (tr.field.defense_depth, tr.field.defense_width) == pytest.approx((1.0, 2.0))
    tr.feed(_bare_geometry(12000, 9000))  # nothing about the defense area: the division the size says
    assert (tr.field.defense_depth, tr.field.defense_width) == (1.8, 3.6)
    tr.feed(_bare_geometry(9000, 6000))
    assert (tr.field.defense_depth, tr.field.defense_width) == (1.0, 2.0)


def _bare_geometry(length: int, width: int) -> bytes:
    p = ssl_vision_wrapper_pb2.SSL_WrapperPacket()
    f = p.geometry.field
    f.field_length, f.field_width, f.goal_width, f.goal_depth, f.boundary_width = length, width, 1000, 180, 300
    return p.SerializeToString()


def test_encode_detection_helper():
    tr = VisionTracker("yellow")
    tr.feed(encode_detection(3.0, robots=[(RobotId("yellow", 2), 1.0, -1.0, 0.5)], balls=[(0.25, 0.5)]))
    w = tr.world_state()
    assert (w.robots[RobotId("yellow", 2)].x, w.ball.y) == pytest.approx((1.0, 0.5))


def test_flip_when_attacking_negative_x():
    pkt = detection(1.0, blue=[(0, 1000, 500, 0.25)], balls=[(-300, 100)])
    plain, flipped = VisionTracker("blue"), VisionTracker("blue", attack_positive_x=False)
    plain.feed(pkt)
    flipped.feed(pkt)
    a, b = plain.world_state(), flipped.world_state()
    ra, rb = a.robots[RobotId("blue", 0)], b.robots[RobotId("blue", 0)]
    assert (rb.x, rb.y) == pytest.approx((-ra.x, -ra.y))
    assert math.cos(rb.theta - ra.theta) == pytest.approx(-1.0)
    assert (b.ball.x, b.ball.y) == pytest.approx((0.3, -0.1))


def test_attack_direction_from_referee():
    tr = VisionTracker("blue", attack_positive_x=None)
    tr.feed(detection(1.0, blue=[(0, 1000, 0, 0.0)]))
    assert tr.world_state().robots[RobotId("blue", 0)].x == pytest.approx(1.0)
    tr.set_sides(blue_team_on_positive_half=True)  # our goal on +x: we attack -x -> flip
    assert tr.world_state().robots[RobotId("blue", 0)].x == pytest.approx(-1.0)
    fixed = VisionTracker("blue", attack_positive_x=True)
    fixed.set_sides(True)
    assert fixed.attack_positive_x


def test_malformed_and_truncated_packets_are_counted_and_survived():
    tr = VisionTracker("blue")
    good = detection(1.0, blue=[(0, 0, 0, 0.0)], balls=[(0, 0)])
    assert tr.feed(good)
    bad = [b"\xff\xff\xff", good[:-3], good[:5], b"\x0a\x02\x08", bytes(range(200))]
    for b in bad:
        assert not tr.feed(b)
    assert tr.stats.malformed == len(bad)
    assert not tr.feed(b"")  # decodes to an empty packet
    assert tr.stats.empty == 1
    # NaN positions and low-confidence detections are rejected one by one
    tr.feed(
        detection(1.1, blue=[(1, math.nan, 0, 0.0), (2, 100, 100, 0.0)], balls=[(math.inf, 0), (5, 5, 0.01)])
    )
    w = tr.world_state()
    assert RobotId("blue", 1) not in w.robots and RobotId("blue", 2) in w.robots
    assert all(math.isfinite(v) for v in (w.ball.x, w.ball.y, w.ball.vx, w.ball.vy))
    assert tr.stats.rejected == 3
    assert tr.stats.packets == len(bad) + 3


def test_stale_frames_and_lost_objects():
    tr = VisionTracker("blue", lost_after=0.5)
    tr.feed(detection(2.0, blue=[(0, 0, 0, 0.0), (1, 500, 0, 0.0)], balls=[(0, 0)]))
    assert not tr.feed(detection(1.99, blue=[(0, 9000, 0, 0.0)]))  # older than that camera's last frame
    assert tr.stats.stale == 1
    tr.feed(detection(3.0, blue=[(0, 10, 0, 0.0)]))  # robot 1 and the ball unseen for 1 s
    w = tr.world_state()
    assert set(w.robots) == {RobotId("blue", 0)}
    assert (w.ball.vx, w.ball.vy) == (0.0, 0.0)
    tr.feed(detection(0.5, blue=[(4, 0, 0, 0.0)]))  # sender restarted: start over
    assert set(tr.world_state().robots) == {RobotId("blue", 4)}


def test_ball_false_positive_rejected_by_gate():
    tr = VisionTracker("blue")
    for k in range(10):
        tr.feed(detection(k / 60, frame=k, balls=[(1000, 0)]))
    tr.feed(detection(10 / 60, frame=10, balls=[(-4000, 2000, 0.99), (1001, 0, 0.5)]))
    assert tr.world_state().ball.x == pytest.approx(1.0, abs=0.01)


def test_has_ball_estimate():
    tr = VisionTracker("blue")
    tr.feed(detection(1.0, blue=[(0, 0, 0, 0.0), (1, 2000, 0, math.pi)], balls=[(100, 0)]))
    w = tr.world_state()
    assert w.robots[RobotId("blue", 0)].has_ball and not w.robots[RobotId("blue", 1)].has_ball
    # no farther than a real kicker reaches (grSim fires at about 0.109 m): the issue saw 0.1415 m accepted
    tr.feed(detection(1.1, blue=[(0, 0, 0, 0.0)], balls=[(115, 0)]))
    assert not tr.world_state().robots[RobotId("blue", 0)].has_ball
    assert hold_reach() <= 0.109


def test_future_dated_frame_is_an_outlier_not_the_new_clock():
    """One frame 0.9 s ahead used to make the next 0.9 s of real frames stale (400 ms of stops)."""
    tr = VisionTracker("blue")
    used = []
    for k in range(60):
        t = 100.0 + k / 60
        cap = t + 0.9 if k == 20 else t
        used.append(tr.feed(detection(cap, frame=k, blue=[(0, 10 * k, 0, 0.0)]), arrival=t))
    assert used.count(False) == 1 and not used[20]
    assert tr.stats.clock_outliers == 1 and tr.stats.stale == 0
    assert tr.world_state().robots[RobotId("blue", 0)].x == pytest.approx(0.59, abs=0.01)
    # a real jump (the sender's clock changed) is learned after a few frames that agree
    for k in range(60, 70):
        t = 100.0 + k / 60
        tr.feed(detection(t + 50.0, frame=k, blue=[(0, 10 * k, 0, 0.0)]), arrival=t)
    assert tr.stats.clock_resyncs == 1
    assert tr.world_state().robots[RobotId("blue", 0)].x == pytest.approx(0.69, abs=0.01)


def test_slow_sender_clock_and_late_frames_are_used():
    """grSim on a loaded machine steps 0.75 s of simulation per wall second and the loop reads its socket
    late at times: the symmetric check dropped 316 of 1584 such packets (137 frames of vision-silent
    stops). Late frames are data; a frame dated ahead is still an outlier."""
    tr = VisionTracker("blue")
    used = []
    arrival = 50.0
    for k in range(600):
        cap = 10.0 + 0.75 * k / 60  # the sender's clock: 0.75 of ours
        arrival = 50.0 + k / 60
        if 300 <= k < 330:  # the loop did not read for half a second: these wait and arrive together
            arrival = 50.0 + 330 / 60
        used.append(tr.feed(detection(cap, frame=k, blue=[(0, k, 0, 0.0)]), arrival=arrival))
    assert all(used) and tr.stats.clock_outliers == 0
    assert tr.world_state().robots[RobotId("blue", 0)].x == pytest.approx(0.599, abs=0.002)
    # dated 0.9 s ahead of that clock: dropped, the frames after it are used
    cap = 10.0 + 0.75 * 600 / 60
    assert not tr.feed(detection(cap + 0.9, frame=600, blue=[(0, 5000, 0, 0.0)]), arrival=arrival + 1 / 60)
    assert tr.feed(detection(cap + 0.0125, frame=601, blue=[(0, 601, 0, 0.0)]), arrival=arrival + 2 / 60)
    assert tr.stats.clock_outliers == 1 and tr.stats.stale == 0
    assert tr.world_state().robots[RobotId("blue", 0)].x == pytest.approx(0.601, abs=0.002)


def test_receiver_and_source_over_loopback():
    rx = VisionReceiver(UdpAddress("127.0.0.1", 0))
    src = VisionSource(VisionTracker("blue"), rx)
    assert src.poll(0.0) is None and src.last_update() is None
    tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    tx.sendto(b"garbage", ("127.0.0.1", rx.local_port))
    tx.sendto(detection(7.0, blue=[(5, 1234, 0, 0.0)]), ("127.0.0.1", rx.local_port))
    tx.close()
    world = None
    for _ in range(400):
        world = src.poll(1.0)
        if world is not None:
            break
        time.sleep(0.005)
    assert world is not None and world.robots[RobotId("blue", 5)].x == pytest.approx(1.234)
    assert src.last_update() == 1.0
    for _ in range(400):
        if src.tracker.stats.malformed:
            break
        src.poll(2.0)
        time.sleep(0.005)
    assert src.tracker.stats.malformed == 1
    src.close()
    assert rx.poll() == []


def test_multicast_receiver_joins_group():
    try:
        rx = VisionReceiver("udp://224.5.23.2:0?iface=127.0.0.1")
    except OSError as e:  # no multicast route in this sandbox
        pytest.skip(f"multicast unavailable: {e}")
    port = rx.local_port
    tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    tx.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_LOOP, 1)
    try:
        tx.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_IF, socket.inet_aton("127.0.0.1"))
        tx.sendto(b"x", ("224.5.23.2", port))
    except OSError as e:
        rx.close()
        pytest.skip(f"multicast send unavailable: {e}")
    got = []
    for _ in range(100):
        got = rx.poll()
        if got:
            break
        time.sleep(0.005)
    tx.close()
    rx.close()
    if not got:
        pytest.skip("multicast loopback not delivered in this environment")
    assert got == [b"x"]
