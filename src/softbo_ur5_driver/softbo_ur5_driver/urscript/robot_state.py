"""The UR controller's robot-state stream on its primary/secondary client interface.

Every message is `int32 length, uint8 type, payload`, big-endian, the length counting the
5-byte header. Message type 16 (ROBOT_STATE) is a sequence of sub-packages with the same
kind of header. softbo reads two of them and skips everything else by its length:

- 0, ROBOT_MODE_DATA: uint64 timestamp, bool isRealRobotConnected, bool isRealRobotEnabled,
  bool isRobotPowerOn, bool isEmergencyStopped, bool isProtectiveStopped,
  bool isProgramRunning, bool isProgramPaused, uint8 robotMode, uint8 controlMode,
  double targetSpeedFraction, double speedScaling, double targetSpeedFractionLimit
  (newer software appends reserved bytes: ignored);
- 4, CARTESIAN_INFO: double x, y, z (m), rx, ry, rz (rad) of the tool, then the TCP offset
  (6 doubles).

The layout follows Universal Robots' client interface documentation and their
ur_client_library (primary_interface/robot_state/robot_mode_data.cpp, cartesian_info.cpp).
"""
from __future__ import annotations

import struct
from dataclasses import dataclass, field
from typing import Iterator, List, Optional, Tuple

MSG_ROBOT_STATE = 16
MSG_ROBOT_MESSAGE = 20
SUB_ROBOT_MODE_DATA = 0
SUB_CARTESIAN_INFO = 4

# robotMode values (RobotModeData.robotMode).
ROBOT_MODE_NO_CONTROLLER = 255   # -1 as int8
ROBOT_MODE_DISCONNECTED = 0
ROBOT_MODE_CONFIRM_SAFETY = 1
ROBOT_MODE_BOOTING = 2
ROBOT_MODE_POWER_OFF = 3
ROBOT_MODE_POWER_ON = 4
ROBOT_MODE_IDLE = 5
ROBOT_MODE_BACKDRIVE = 6
ROBOT_MODE_RUNNING = 7
ROBOT_MODE_UPDATING_FIRMWARE = 8
ROBOT_MODE_NAMES = {
    ROBOT_MODE_NO_CONTROLLER: "NO_CONTROLLER", ROBOT_MODE_DISCONNECTED: "DISCONNECTED",
    ROBOT_MODE_CONFIRM_SAFETY: "CONFIRM_SAFETY", ROBOT_MODE_BOOTING: "BOOTING",
    ROBOT_MODE_POWER_OFF: "POWER_OFF", ROBOT_MODE_POWER_ON: "POWER_ON", ROBOT_MODE_IDLE: "IDLE",
    ROBOT_MODE_BACKDRIVE: "BACKDRIVE", ROBOT_MODE_RUNNING: "RUNNING",
    ROBOT_MODE_UPDATING_FIRMWARE: "UPDATING_FIRMWARE",
}

_HEADER = struct.Struct(">iB")
_MODE = struct.Struct(">Q???????BBddd")
_CARTESIAN = struct.Struct(">12d")
MAX_MESSAGE_BYTES = 1 << 20


class ProtocolError(RuntimeError):
    """The byte stream is not a UR client-interface stream."""


@dataclass(frozen=True)
class RobotModeData:
    timestamp: int = 0
    is_real_robot_connected: bool = True
    is_real_robot_enabled: bool = True
    is_robot_power_on: bool = True
    is_emergency_stopped: bool = False
    is_protective_stopped: bool = False
    is_program_running: bool = False
    is_program_paused: bool = False
    robot_mode: int = ROBOT_MODE_RUNNING
    control_mode: int = 0
    target_speed_fraction: float = 1.0
    speed_scaling: float = 1.0
    target_speed_fraction_limit: float = 1.0

    def not_ready_reason(self) -> str:
        """Why no trial may start in this state; empty when one may."""
        if self.is_emergency_stopped:
            return "emergency stop"
        if self.is_protective_stopped:
            return "protective stop"
        if not self.is_robot_power_on:
            return "robot power is off"
        if self.robot_mode != ROBOT_MODE_RUNNING:
            return f"robot mode is {ROBOT_MODE_NAMES.get(self.robot_mode, self.robot_mode)}, not RUNNING"
        if self.is_program_paused:
            return "a program is paused"
        if self.is_program_running:
            return "a program is already running"
        return ""


@dataclass(frozen=True)
class CartesianInfo:
    pose: Tuple[float, ...] = (0.0,) * 6          # x, y, z (m), rx, ry, rz (rad)
    tcp_offset: Tuple[float, ...] = (0.0,) * 6


@dataclass
class RobotState:
    """The latest of each sub-package seen (None until seen)."""

    mode: Optional[RobotModeData] = None
    cartesian: Optional[CartesianInfo] = None


# ---- encoding (tests only; the fake controller has its own, fake_ur/wire.py) --------------

def _sub(kind: int, payload: bytes) -> bytes:
    return _HEADER.pack(len(payload) + 5, kind) + payload


def encode_robot_state(mode: RobotModeData, cartesian: Optional[CartesianInfo] = None,
                       reserved: bytes = b"\x00", extra_subpackages: List[Tuple[int, bytes]] = ()) -> bytes:
    """One ROBOT_STATE message (type 16) with ROBOT_MODE_DATA, CARTESIAN_INFO and extras."""
    body = _sub(SUB_ROBOT_MODE_DATA, _MODE.pack(
        int(mode.timestamp), mode.is_real_robot_connected, mode.is_real_robot_enabled,
        mode.is_robot_power_on, mode.is_emergency_stopped, mode.is_protective_stopped,
        mode.is_program_running, mode.is_program_paused, int(mode.robot_mode) & 0xFF,
        int(mode.control_mode) & 0xFF, mode.target_speed_fraction, mode.speed_scaling,
        mode.target_speed_fraction_limit) + reserved)
    for kind, payload in extra_subpackages:
        body += _sub(kind, payload)
    if cartesian is not None:
        body += _sub(SUB_CARTESIAN_INFO, _CARTESIAN.pack(*cartesian.pose, *cartesian.tcp_offset))
    return _HEADER.pack(len(body) + 5, MSG_ROBOT_STATE) + body


def encode_version_message(timestamp: int = 0, major: int = 5, minor: int = 11) -> bytes:
    """A ROBOT_MESSAGE of sub-type VERSION (3), as a controller sends first on connect."""
    name = b"URControl"
    payload = (struct.pack(">QbB", timestamp, -1, 3) + struct.pack(">B", len(name)) + name
               + struct.pack(">BBii", major, minor, 0, 0) + b"01-01-2024, 00:00:00")
    return _HEADER.pack(len(payload) + 5, MSG_ROBOT_MESSAGE) + payload


# ---- decoding ---------------------------------------------------------------------------

def decode_robot_mode(payload: bytes) -> RobotModeData:
    if len(payload) < _MODE.size:
        raise ProtocolError(f"ROBOT_MODE_DATA too short: {len(payload)} < {_MODE.size} bytes")
    return RobotModeData(*_MODE.unpack_from(payload))


def decode_cartesian(payload: bytes) -> CartesianInfo:
    if len(payload) < 48:
        raise ProtocolError(f"CARTESIAN_INFO too short: {len(payload)} bytes")
    n = 12 if len(payload) >= 96 else 6
    vals = struct.unpack_from(f">{n}d", payload)
    return CartesianInfo(tuple(vals[:6]), tuple(vals[6:12]) if n == 12 else (0.0,) * 6)


def apply_robot_state(state: RobotState, body: bytes) -> RobotState:
    """Update `state` from the body of one ROBOT_STATE message (after its 5-byte header)."""
    offset = 0
    while offset < len(body):
        if len(body) - offset < 5:
            raise ProtocolError("truncated sub-package header")
        length, kind = _HEADER.unpack_from(body, offset)
        if length < 5 or offset + length > len(body):
            raise ProtocolError(f"bad sub-package length {length} at offset {offset}")
        payload = body[offset + 5: offset + length]
        if kind == SUB_ROBOT_MODE_DATA:
            state.mode = decode_robot_mode(payload)
        elif kind == SUB_CARTESIAN_INFO:
            state.cartesian = decode_cartesian(payload)
        offset += length
    return state


@dataclass
class StreamDecoder:
    """Splits a TCP byte stream into (type, body) messages."""

    buffer: bytearray = field(default_factory=bytearray)

    def feed(self, data: bytes) -> Iterator[Tuple[int, bytes]]:
        self.buffer += data
        while len(self.buffer) >= 5:
            length, kind = _HEADER.unpack_from(self.buffer, 0)
            if length < 5 or length > MAX_MESSAGE_BYTES:
                raise ProtocolError(f"bad message length {length}")
            if len(self.buffer) < length:
                return
            body = bytes(self.buffer[5:length])
            del self.buffer[:length]
            yield kind, body

