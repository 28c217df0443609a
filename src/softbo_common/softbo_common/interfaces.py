"""The graph's contract in one place: names, QoS, field lists.

Every node, the bag writer and reader, and the tests import these instead of restating them.
Names are relative, so a namespace (`__ns:=/cell2`) moves a whole graph. QoS profiles are plain
data (rosbag2 records them in this form too); `to_rclpy()` turns one into an rclpy QoSProfile,
importing rclpy only then, so that plain-Python modules can read this file without ROS.
Field lists come from the generated message classes, never retyped (and the status codes,
as enums, in softbo_common.status).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

# --- names (relative) ------------------------------------------------------------------
RUN_TRIAL_SERVICE = 'softbo/run_trial'
ARM_CAMERA_SERVICE = 'softbo/arm_camera'
MOTION_EVENT_TOPIC = 'softbo/motion_event'
ENERGY_TOPIC = 'softbo/energy'
SETTLED_TOPIC = 'softbo/settled'
TRIALS_TOPIC = 'softbo/trials'
LATEST_TRIAL_TOPIC = 'softbo/latest_trial'
IMAGE_TOPIC = 'camera/image_raw'

# Node names of the graph (the driver trusts Settled only from CAMERA_NODE by default).
DRIVER_NODE = 'driver'
CAMERA_NODE = 'camera'
OPTIMIZE_NODE = 'optimize'

# Fixed SROS2 enclave names, one per node (docs/security.md).
ENCLAVES = {
    DRIVER_NODE: '/softbo/driver',
    CAMERA_NODE: '/softbo/camera',
    OPTIMIZE_NODE: '/softbo/optimize',
}


# --- QoS as data ------------------------------------------------------------------------
@dataclass(frozen=True)
class QosSpec:
    """A QoS profile as plain data: history keep_last of `depth`, reliability, durability."""

    depth: int
    reliability: str = 'reliable'  # 'reliable' | 'best_effort'
    durability: str = 'volatile'  # 'volatile' | 'transient_local'

    def to_rclpy(self):
        from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

        return QoSProfile(
            history=HistoryPolicy.KEEP_LAST,
            depth=self.depth,
            reliability={
                'reliable': ReliabilityPolicy.RELIABLE,
                'best_effort': ReliabilityPolicy.BEST_EFFORT,
            }[self.reliability],
            durability={
                'volatile': DurabilityPolicy.VOLATILE,
                'transient_local': DurabilityPolicy.TRANSIENT_LOCAL,
            }[self.durability],
        )

    def live_only(self) -> 'QosSpec':
        """The same profile for a subscriber that acts on what is published from now on and
        must never be handed a durable publisher's history (the camera, the frame gate)."""
        return replace(self, durability='volatile')


# Motion events and energy are published transient-local so that the bag (the optimiser's
# recorder, a durable subscriber) gets a trial's first messages even when the publisher matched
# its subscription only after they were sent: matching is discovered separately on each side,
# and a reader that has matched says nothing about the writer (docs/interfaces.md). Subscribers
# that act on them listen with live_only().
MOTION_EVENT_QOS = QosSpec(depth=100, durability='transient_local')
ENERGY_QOS = QosSpec(depth=100, durability='transient_local')
SETTLED_QOS = QosSpec(depth=10, durability='transient_local')
TRIALS_QOS = QosSpec(depth=1000, durability='transient_local')
LATEST_TRIAL_QOS = QosSpec(depth=1, durability='transient_local')
IMAGE_QOS = {
    'sensor_data': QosSpec(depth=5, reliability='best_effort'),
    'reliable': QosSpec(depth=100),
}


# --- field lists, from the generated classes (the codes are in softbo_common.status) ----
def message_fields(cls) -> tuple:
    """The field names of a generated message class, in declaration order."""
    return tuple(cls.get_fields_and_field_types().keys())


_PYTHON_TYPE = {'double': float, 'float': float, 'boolean': bool, 'string': str}
_INTEGERS = ('int8', 'uint8', 'int16', 'uint16', 'int32', 'uint32', 'int64', 'uint64')


def message_field_types(cls) -> dict:
    """{field: the Python type of its value} for a message's scalar fields, in declaration
    order; a nested message (builtin_interfaces/Time) maps to None."""
    return {
        name: _PYTHON_TYPE.get(t, int if t in _INTEGERS else None)
        for name, t in cls.get_fields_and_field_types().items()
    }
