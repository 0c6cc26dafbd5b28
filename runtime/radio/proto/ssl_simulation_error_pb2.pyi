from google.protobuf.internal import enum_type_wrapper as _enum_type_wrapper
from google.protobuf import descriptor as _descriptor
from google.protobuf import message as _message
from typing import ClassVar as _ClassVar, Optional as _Optional, Union as _Union

DESCRIPTOR: _descriptor.FileDescriptor

class SimulatorCapability(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    SIMULATOR_CAPABILITY_UNKNOWN: _ClassVar[SimulatorCapability]
    SIMULATOR_CAPABILITY_MOVE_WHEEL_VELOCITY: _ClassVar[SimulatorCapability]
    SIMULATOR_CAPABILITY_MOVE_LOCAL_VELOCITY: _ClassVar[SimulatorCapability]
    SIMULATOR_CAPABILITY_MOVE_GLOBAL_VELOCITY: _ClassVar[SimulatorCapability]
SIMULATOR_CAPABILITY_UNKNOWN: SimulatorCapability
SIMULATOR_CAPABILITY_MOVE_WHEEL_VELOCITY: SimulatorCapability
SIMULATOR_CAPABILITY_MOVE_LOCAL_VELOCITY: SimulatorCapability
SIMULATOR_CAPABILITY_MOVE_GLOBAL_VELOCITY: SimulatorCapability

class SimulatorError(_message.Message):
    __slots__ = ("code", "unsupported_capability", "message")
    CODE_FIELD_NUMBER: _ClassVar[int]
    UNSUPPORTED_CAPABILITY_FIELD_NUMBER: _ClassVar[int]
    MESSAGE_FIELD_NUMBER: _ClassVar[int]
    code: str
    unsupported_capability: SimulatorCapability
    message: str
    def __init__(self, code: _Optional[str] = ..., unsupported_capability: _Optional[_Union[SimulatorCapability, str]] = ..., message: _Optional[str] = ...) -> None: ...
