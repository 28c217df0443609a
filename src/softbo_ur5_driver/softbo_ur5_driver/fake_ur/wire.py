"""The bytes a UR controller sends on its secondary client interface (port 30002), as the fake writes them.

Written from Universal Robots' client interface documentation ("Client Interfaces", the
primary/secondary message tables), independently of the driver's decoder (urscript/robot_state.py), so
the two check each other. Every message: int32 length (counting the 5-byte header), uint8
type, payload; big-endian. ROBOT_STATE (type 16) is a list of sub-packages with the same kind
of header. The fake sends ROBOT_MODE_DATA (0), JOINT_DATA (1, six joints of 41 bytes),
CARTESIAN_INFO (4); on connect a ROBOT_MESSAGE (20) of sub-type VERSION (3).
"""
from __future__ import annotations

import struct
from dataclasses import dataclass
from typing import Sequence

MESSAGE_ROBOT_STATE = 16
MESSAGE_ROBOT_MESSAGE = 20
PACKAGE_ROBOT_MODE = 0
PACKAGE_JOINT_DATA = 1
PACKAGE_CARTESIAN = 4
ROBOT_MESSAGE_VERSION = 3
MODE_RUNNING = 7


def _framed(kind: int, payload: bytes) -> bytes:
    return struct.pack(">i", len(payload) + 5) + struct.pack(">B", kind) + payload


@dataclass
class ModeFields:
    """ROBOT_MODE_DATA, field by field, in the documented order."""

    timestamp_us: int = 0
    real_robot_connected: bool = True
    real_robot_enabled: bool = True
    power_on: bool = True
    emergency_stopped: bool = False
    protective_stopped: bool = False
    program_running: bool = False
    program_paused: bool = False
    robot_mode: int = MODE_RUNNING
    control_mode: int = 0
    target_speed_fraction: float = 1.0
    speed_scaling: float = 1.0
    target_speed_fraction_limit: float = 1.0


def robot_mode_package(m: ModeFields) -> bytes:
    payload = struct.pack(">Q", m.timestamp_us)
    for flag in (m.real_robot_connected, m.real_robot_enabled, m.power_on, m.emergency_stopped,
                 m.protective_stopped, m.program_running, m.program_paused):
        payload += struct.pack(">?", flag)
    payload += struct.pack(">B", m.robot_mode) + struct.pack(">B", m.control_mode)
    payload += struct.pack(">d", m.target_speed_fraction) + struct.pack(">d", m.speed_scaling)
    payload += struct.pack(">d", m.target_speed_fraction_limit)
    payload += b"\x00"              # the reserved byte of software 3.x/5.x
    return _framed(PACKAGE_ROBOT_MODE, payload)


def joint_data_package() -> bytes:
    # Per joint: q_actual, q_target, qd_actual (doubles), I_actual, V_actual, T_motor, T_micro
    # (floats), jointMode (uint8) = 41 bytes. The driver skips it; it is here so the driver
    # has to skip by length as it must on a real controller.
    joint = struct.pack(">dddffffB", 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 253)
    return _framed(PACKAGE_JOINT_DATA, joint * 6)


def cartesian_package(pose_m_rad: Sequence[float], tcp_offset: Sequence[float] = (0.0,) * 6) -> bytes:
    # X, Y, Z (m), Rx, Ry, Rz (rad) of the tool, then the TCP offset (software >= 3.1).
    return _framed(PACKAGE_CARTESIAN, struct.pack(">12d", *pose_m_rad, *tcp_offset))


def robot_state_message(mode: ModeFields, pose_m_rad: Sequence[float]) -> bytes:
    body = robot_mode_package(mode) + joint_data_package() + cartesian_package(pose_m_rad)
    return _framed(MESSAGE_ROBOT_STATE, body)


def version_message(major: int = 3, minor: int = 15) -> bytes:
    name = b"URControl"
    payload = (struct.pack(">Q", 0) + struct.pack(">b", -1) + struct.pack(">B", ROBOT_MESSAGE_VERSION)
               + struct.pack(">B", len(name)) + name + struct.pack(">BB", major, minor)
               + struct.pack(">i", 0) + struct.pack(">i", 0) + b"01-01-2024, 00:00:00")
    return _framed(MESSAGE_ROBOT_MESSAGE, payload)
