"""Encode/decode round trips for every generated protobuf message and for the radio encoders."""

from __future__ import annotations

import math

import pytest

from runtime.radio import (
    RobotCommand,
    RobotFeedback,
    SimulatorFault,
    decode_grsim_packet,
    decode_referee,
    decode_robot_control,
    decode_robot_control_response,
    encode_grsim_commands,
    encode_referee,
    encode_robot_control,
    encode_robot_control_response,
)
from runtime.radio.grsim import decode_robots_status, encode_robots_status
from runtime.radio.proto import (
    grSim_Commands_pb2,
    grSim_Packet_pb2,
    grSim_Replacement_pb2,
    grSim_Robotstatus_pb2,
    ssl_gc_common_pb2,
    ssl_gc_referee_message_pb2,
    ssl_simulation_config_pb2,
    ssl_simulation_control_pb2,
    ssl_simulation_error_pb2,
    ssl_simulation_robot_control_pb2,
    ssl_simulation_robot_feedback_legacy_pb2,
    ssl_simulation_robot_feedback_pb2,
    ssl_vision_detection_pb2,
    ssl_vision_geometry_pb2,
    ssl_vision_wrapper_pb2,
)


def roundtrip(msg):
    data = msg.SerializeToString()
    back = type(msg)()
    back.ParseFromString(data)
    assert back == msg
    assert back.IsInitialized()
    return back


def test_grsim_messages_roundtrip():
    pkt = grSim_Packet_pb2.grSim_Packet()
    pkt.commands.timestamp = 12.5
    pkt.commands.isteamyellow = True
    pkt.commands.robot_commands.add(
        id=2,
        kickspeedx=3.0,
        kickspeedz=1.5,
        veltangent=0.5,
        velnormal=-0.25,
        velangular=1.0,
        spinner=True,
        wheelsspeed=False,
    )
    pkt.commands.robot_commands.add(
        id=4,
        kickspeedx=0,
        kickspeedz=0,
        veltangent=0,
        velnormal=0,
        velangular=0,
        spinner=False,
        wheelsspeed=True,
        wheel1=1,
        wheel2=2,
        wheel3=3,
        wheel4=4,
    )
    pkt.replacement.ball.x = 1.0
    pkt.replacement.ball.vy = -2.0
    pkt.replacement.robots.add(x=1, y=2, dir=90, id=3, yellowteam=False, turnon=True)
    back = roundtrip(pkt)
    assert back.commands.robot_commands[1].wheel3 == 3
    roundtrip(grSim_Commands_pb2.grSim_Commands(timestamp=1.0, isteamyellow=False))
    roundtrip(grSim_Replacement_pb2.grSim_Replacement())
    st = grSim_Robotstatus_pb2.Robots_Status()
    st.robots_status.add(robot_id=1, infrared=True, flat_kick=False, chip_kick=True)
    roundtrip(st)


def test_grsim_field_numbers_match_the_wire_format():
    f = grSim_Commands_pb2.grSim_Robot_Command.DESCRIPTOR.fields_by_name
    assert [
        f[n].number
        for n in (
            "id",
            "kickspeedx",
            "kickspeedz",
            "veltangent",
            "velnormal",
            "velangular",
            "spinner",
            "wheelsspeed",
            "wheel1",
            "wheel4",
        )
    ] == [1, 2, 3, 4, 5, 6, 7, 8, 9, 12]


def test_ssl_simulation_messages_roundtrip():
    rc = ssl_simulation_robot_control_pb2.RobotControl()
    a = rc.robot_commands.add(id=1, kick_speed=5.0, kick_angle=0.0, dribbler_speed=1000)
    a.move_command.local_velocity.forward = 1.0
    a.move_command.local_velocity.left = 0.5
    a.move_command.local_velocity.angular = -2.0
    b = rc.robot_commands.add(id=2)
    b.move_command.wheel_velocity.front_right = 1
    b.move_command.wheel_velocity.back_right = 2
    b.move_command.wheel_velocity.back_left = 3
    b.move_command.wheel_velocity.front_left = 4
    c = rc.robot_commands.add(id=3)
    c.move_command.global_velocity.vel_x = 1
    c.move_command.global_velocity.vel_y = 2
    c.move_command.global_velocity.vel_angular = 3
    back = roundtrip(rc)
    assert back.robot_commands[2].move_command.WhichOneof("command") == "global_velocity"

    resp = ssl_simulation_robot_feedback_pb2.RobotControlResponse()
    resp.errors.add(
        code="E1",
        message="boom",
        unsupported_capability=ssl_simulation_error_pb2.SIMULATOR_CAPABILITY_MOVE_WHEEL_VELOCITY,
    )
    resp.feedback.add(id=3, dribbler_ball_contact=True)
    roundtrip(resp)
    old = ssl_simulation_robot_feedback_legacy_pb2.LegacyRobotControlResponse()
    old.feedback.add(dribbler_ball_contact=False).id.CopyFrom(
        ssl_gc_common_pb2.RobotId(id=1, team=ssl_gc_common_pb2.BLUE)
    )
    roundtrip(old)

    cmd = ssl_simulation_control_pb2.SimulatorCommand()
    cmd.control.teleport_ball.x = 1.0
    cmd.control.teleport_ball.by_force = True
    tr = cmd.control.teleport_robot.add(x=0.5, y=-0.5, orientation=1.0, present=True)
    tr.id.id = 4
    tr.id.team = ssl_gc_common_pb2.YELLOW
    cmd.control.simulation_speed = 2.0
    spec = cmd.config.robot_specs.add(radius=0.09, mass=2.5, max_linear_kick_speed=6.5)
    spec.id.id = 4
    spec.limits.vel_absolute_max = 3.0
    spec.wheel_angles.front_right = 1
    spec.wheel_angles.back_right = 2
    spec.wheel_angles.back_left = 3
    spec.wheel_angles.front_left = 4
    cmd.config.vision_port = 10020
    roundtrip(cmd)
    roundtrip(
        ssl_simulation_control_pb2.SimulatorResponse(
            errors=[ssl_simulation_error_pb2.SimulatorError(code="x")]
        )
    )
    roundtrip(ssl_simulation_config_pb2.SimulatorConfig())
    assert ssl_simulation_config_pb2.RobotSpecs().radius == pytest.approx(0.09)


def test_vision_messages_roundtrip():
    w = ssl_vision_wrapper_pb2.SSL_WrapperPacket(source=ssl_vision_wrapper_pb2.SSL_SOURCE_GRSIM)
    d = w.detection
    d.frame_number, d.t_capture, d.t_sent, d.camera_id, d.t_capture_camera = 7, 100.0, 100.01, 2, 3.0
    d.balls.add(confidence=0.9, area=40, x=10, y=-20, z=5, pixel_x=1, pixel_y=2)
    d.robots_blue.add(
        confidence=1, robot_id=3, x=1000, y=500, orientation=1.5, pixel_x=0, pixel_y=0, height=150
    )
    d.robots_yellow.add(confidence=1, robot_id=0, x=-1000, y=0, pixel_x=0, pixel_y=0)
    g = w.geometry
    f = g.field
    f.field_length, f.field_width, f.goal_width, f.goal_depth, f.boundary_width = 12000, 9000, 1800, 180, 300
    f.penalty_area_depth, f.penalty_area_width, f.center_circle_radius = 1800, 3600, 500
    f.boundary_width_goal_line = 600
    line = f.field_lines.add(name="TopTouchLine", thickness=10, type=ssl_vision_geometry_pb2.TopTouchLine)
    line.p1.x, line.p1.y, line.p2.x, line.p2.y = -6000, 4500, 6000, 4500
    arc = f.field_arcs.add(name="CenterCircle", radius=500, a1=0, a2=6.28, thickness=10)
    arc.center.x, arc.center.y = 0, 0
    g.calib.add(
        camera_id=0,
        focal_length=500,
        principal_point_x=300,
        principal_point_y=200,
        distortion=0,
        q0=0,
        q1=0,
        q2=0,
        q3=1,
        tx=0,
        ty=0,
        tz=4000,
    )
    g.models.straight_two_phase.acc_slide = -3
    g.models.straight_two_phase.acc_roll = -0.5
    g.models.straight_two_phase.k_switch = 0.7
    back = roundtrip(w)
    assert back.geometry.field.field_arcs[0].name == "CenterCircle"
    roundtrip(ssl_vision_detection_pb2.SSL_DetectionFrame(frame_number=1, t_capture=0, t_sent=0, camera_id=0))


def test_referee_roundtrip_and_field_numbers():
    data = encode_referee(
        "STOP",
        command_counter=42,
        stage="NORMAL_SECOND_HALF",
        packet_timestamp=1_700_000_000_000_000,
        command_timestamp=5,
        blue_team_on_positive_half=True,
        designated_position=(1.0, -0.5),
    )
    msg = ssl_gc_referee_message_pb2.Referee()
    msg.ParseFromString(data)
    assert msg.IsInitialized()
    roundtrip(msg)
    st = decode_referee(data)
    assert (st.command, st.command_counter, st.stage) == ("STOP", 42, "NORMAL_SECOND_HALF")
    assert st.packet_timestamp == 1_700_000_000_000_000
    assert st.blue_team_on_positive_half is True
    assert st.designated_position == pytest.approx((1.0, -0.5))
    f = ssl_gc_referee_message_pb2.Referee.DESCRIPTOR.fields_by_name
    assert (
        f["packet_timestamp"].number,
        f["stage"].number,
        f["command"].number,
        f["command_counter"].number,
        f["command_timestamp"].number,
        f["yellow"].number,
        f["blue"].number,
    ) == (1, 2, 4, 5, 6, 7, 8)
    cmd = ssl_gc_referee_message_pb2.Referee.Command
    assert (
        cmd.Value("HALT"),
        cmd.Value("STOP"),
        cmd.Value("FORCE_START"),
        cmd.Value("BALL_PLACEMENT_BLUE"),
    ) == (0, 1, 3, 17)


def test_referee_decoder_reads_game_events():
    from runtime.radio.proto import ssl_gc_game_event_pb2, ssl_gc_referee_message_pb2

    msg = ssl_gc_referee_message_pb2.Referee()
    msg.ParseFromString(encode_referee("STOP", command_counter=1))
    ev = ssl_gc_game_event_pb2.GameEvent(type=ssl_gc_game_event_pb2.GameEvent.BALL_LEFT_FIELD_TOUCH_LINE)
    ev.ball_left_field_touch_line.by_team = 1  # YELLOW
    msg.game_events.append(ev)  # field 16, as real game controllers send it
    assert decode_referee(msg.SerializeToString()).command == "STOP"


def test_grsim_encoder_roundtrip_and_chip():
    cmds = [
        RobotCommand(id=0, forward=1.0, left=-0.5, angular=2.0, kick_speed=5.0, dribbler=True),
        RobotCommand(id=5, kick_speed=3.0, chip=True),
    ]
    fr = decode_grsim_packet(encode_grsim_commands(cmds, "yellow", 3.25))
    assert fr.team == "yellow" and fr.timestamp == 3.25
    a, b = fr.commands
    assert (a.id, a.forward, a.left, a.angular, a.kick_speed, a.chip, a.dribbler) == (
        0,
        1.0,
        -0.5,
        2.0,
        5.0,
        False,
        True,
    )
    assert b.chip and b.kick_speed == pytest.approx(3.0, rel=1e-6)
    raw = grSim_Packet_pb2.grSim_Packet()
    raw.ParseFromString(encode_grsim_commands(cmds, "blue", 0.0))
    rc = raw.commands.robot_commands[1]
    assert not raw.commands.isteamyellow
    assert rc.kickspeedz == pytest.approx(3.0 * math.sin(math.radians(45)), rel=1e-6)
    assert not rc.wheelsspeed
    st = decode_robots_status(
        encode_robots_status(
            [RobotFeedback(team=None, id=2, infrared=True, flat_kick=False, chip_kick=True)]
        ),
        "blue",
    )
    assert st == [RobotFeedback(team="blue", id=2, infrared=True, flat_kick=False, chip_kick=True)]


def test_sslsim_encoder_roundtrip():
    cmds = [
        RobotCommand(id=1, forward=0.5, left=0.25, angular=-1.0, kick_speed=4.0, chip=True, dribbler=True),
        RobotCommand(id=2),
    ]
    back = decode_robot_control(encode_robot_control(cmds))
    assert back[0] == RobotCommand(
        id=1, forward=0.5, left=0.25, angular=-1.0, kick_speed=4.0, chip=True, dribbler=True
    )
    assert back[1] == RobotCommand(id=2)
    msg = ssl_simulation_robot_control_pb2.RobotControl()
    msg.ParseFromString(encode_robot_control(cmds, chip_angle_deg=30.0, dribbler_rpm=500.0))
    assert msg.robot_commands[0].kick_angle == pytest.approx(30.0)
    assert msg.robot_commands[0].dribbler_speed == pytest.approx(500.0)
    assert msg.robot_commands[0].move_command.WhichOneof("command") == "local_velocity"


def test_robot_control_response_current_and_legacy():
    data = encode_robot_control_response(
        [RobotFeedback(team=None, id=3, ball_contact=True)], [SimulatorFault("BAD", "no wheels")]
    )
    fb = decode_robot_control_response(data, "blue")
    assert fb.robots == [RobotFeedback(team="blue", id=3, ball_contact=True)]
    assert fb.errors == [SimulatorFault("BAD", "no wheels")]
    old = ssl_simulation_robot_feedback_legacy_pb2.LegacyRobotControlResponse()
    f = old.feedback.add(dribbler_ball_contact=False)
    f.id.id, f.id.team = 4, ssl_gc_common_pb2.YELLOW
    fb2 = decode_robot_control_response(old.SerializeToString(), "blue")
    assert fb2.robots == [RobotFeedback(team="yellow", id=4, ball_contact=False)]
    with pytest.raises(ValueError):
        decode_robot_control_response(b"\x12\x05\x08", "blue")


def erforce_error(code: str, message: str) -> bytes:
    """A ``SimulatorError`` as the ER-Force simulator encodes it: its revision has the message string in field 2
    (the current one: field 2 is the enum ``unsupported_capability``, the message field 3)."""
    c, m = code.encode(), message.encode()
    return b"\x0a" + bytes([len(c)]) + c + b"\x12" + bytes([len(m)]) + m


def test_erforce_simulator_error_messages_are_read():
    """The ER-Force simulator's errors (answers on the team port and on the control port) keep their message:
    with the current definition alone only the code arrived (``CREATE_UNSPEC_ROBOT``, nothing else)."""
    from runtime.radio.place import simulator_response_text

    err = erforce_error("VELOCITY_TYPE", "The received message had a velocity type unsupported by this simulator")
    fb = decode_robot_control_response(b"\x0a" + bytes([len(err)]) + err, "blue")
    assert fb.errors == [SimulatorFault("VELOCITY_TYPE", "The received message had a velocity type unsupported "
                                                          "by this simulator")]
    err = erforce_error("CREATE_UNSPEC_ROBOT", "trying to create robot 12, but no spec for this robot was found")
    assert simulator_response_text(b"\x0a" + bytes([len(err)]) + err) == (
        "CREATE_UNSPEC_ROBOT: trying to create robot 12, but no spec for this robot was found")
    assert simulator_response_text(b"") == "" and simulator_response_text(b"\xff\x01") == ""


@pytest.mark.parametrize("decoder", [decode_grsim_packet, decode_robot_control, decode_referee])
def test_decoders_reject_garbage(decoder):
    with pytest.raises(ValueError):
        decoder(b"\xff\xff\xff\xff")
