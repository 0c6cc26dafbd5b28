"""Radio, vision and referee I/O, and the closed control loop (issue 6).

What ``tactic run`` needs:

- ``open_transport(url, team)``: a :class:`Transport` for a ``--radio`` URL (grsim://, sslsim://,
  sslsim-blue://, sslsim-yellow://, serial://, file://, jsonl://, jsonl:-); bad URLs raise
  :class:`RadioUrlError` (a ValueError) whose text lists the accepted forms.
- ``open_vision_source(url, team, attack_positive_x=...)``: a world source on a ``--vision`` ``udp://``
  URL (SSL-Vision 224.5.23.2:10006, grSim 10020); ``SimWorldSource(world)`` for ``--sim``.
- ``open_referee(url)``: game-controller receiver (224.5.23.1:10003) for the loop's ``referee=``.
- ``run_loop(source, controller, transport, team=...)``: the 60 Hz loop with watchdog and referee
  guard; returns a :class:`LoopReport`.
"""

from .commands import (
    ClampStats,
    CommandLimits,
    RobotCommand,
    build_command,
    build_commands,
    clamp_command,
    field_to_robot,
    robot_to_field,
    stop_all,
    stop_command,
)
from .frame import (
    BinaryRadioTransport,
    FrameDecoder,
    FrameError,
    RadioFrame,
    crc16_ccitt,
    decode_frame,
    encode_frame,
)
from .grsim import GrSimTransport, decode_grsim_packet, encode_grsim_commands
from .loop import FrameRecord, LoopReport, SimWorldSource, StatusLine, WorldSource, run_loop
from .referee import RefereeGuard, RefereeReceiver, RefereeState, decode_referee, encode_referee, open_referee
from .sslsim import (
    SslSimTransport,
    decode_robot_control,
    decode_robot_control_response,
    encode_robot_control,
    encode_robot_control_response,
)
from .transport import (
    Feedback,
    JsonlTransport,
    MockTransport,
    RobotFeedback,
    SimulatorFault,
    Transport,
    TransportStats,
)
from .udp import UdpAddress, UdpUrlError, parse_udp_url
from .url import ACCEPTED_FORMS, RadioUrl, RadioUrlError, open_transport, parse_radio_url
from .vision import (
    VisionReceiver,
    VisionSource,
    VisionStats,
    VisionTracker,
    field_from_geometry,
    open_vision_source,
)

__all__ = [
    "ACCEPTED_FORMS", "BinaryRadioTransport", "ClampStats", "CommandLimits", "Feedback", "FrameDecoder",
    "FrameError", "FrameRecord", "GrSimTransport", "JsonlTransport", "LoopReport", "MockTransport",
    "RadioFrame", "RadioUrl", "RadioUrlError", "RefereeGuard", "RefereeReceiver", "RefereeState",
    "RobotCommand", "RobotFeedback", "SimWorldSource", "SimulatorFault", "SslSimTransport", "StatusLine",
    "Transport", "TransportStats", "UdpAddress", "UdpUrlError", "VisionReceiver", "VisionSource",
    "VisionStats", "VisionTracker", "WorldSource", "build_command", "build_commands", "clamp_command",
    "crc16_ccitt", "decode_frame", "decode_grsim_packet", "decode_referee", "decode_robot_control",
    "decode_robot_control_response", "encode_frame", "encode_grsim_commands", "encode_referee",
    "encode_robot_control", "encode_robot_control_response", "field_from_geometry", "field_to_robot",
    "open_referee", "open_transport", "open_vision_source", "parse_radio_url", "parse_udp_url",
    "robot_to_field", "run_loop", "stop_all", "stop_command",
]
