"""QoS profiles as rosbag2 (metadata version 9, Jazzy) records them, without rclpy.

Every channel of a rosbag2 MCAP file carries `offered_qos_profiles`: a YAML list of the
profiles the topic's publishers offered, with policies as strings (`keep_last`, `reliable`,
`transient_local`, ...) and unset durations as rmw's "infinite" (sec 9223372036, nsec
854775807), which is how Fast DDS reports them. `ros2 bag play` offers the recorded profile
again when it republishes the topic, so a latched topic stays latched on replay.

The profiles recorded here are the graph's contract (softbo_common.interfaces): the publishers
are softbo's own nodes and use exactly those.
"""

from dataclasses import asdict, dataclass

from softbo_common import interfaces as contract

INFINITE = {'sec': 9223372036, 'nsec': 854775807}

HISTORY = ('keep_last', 'keep_all', 'system_default', 'unknown')
RELIABILITY = ('reliable', 'best_effort', 'system_default', 'best_available', 'unknown')
DURABILITY = ('volatile', 'transient_local', 'system_default', 'best_available', 'unknown')
LIVELINESS = ('automatic', 'manual_by_topic', 'system_default', 'best_available', 'unknown')


@dataclass(frozen=True)
class Qos:
    """One offered QoS profile, in rosbag2's field order."""

    history: str = 'keep_last'
    depth: int = 10
    reliability: str = 'reliable'
    durability: str = 'volatile'
    deadline: tuple = (INFINITE['sec'], INFINITE['nsec'])
    lifespan: tuple = (INFINITE['sec'], INFINITE['nsec'])
    liveliness: str = 'automatic'
    liveliness_lease_duration: tuple = (INFINITE['sec'], INFINITE['nsec'])
    avoid_ros_namespace_conventions: bool = False

    def __post_init__(self):
        for name, allowed in (
            ('history', HISTORY),
            ('reliability', RELIABILITY),
            ('durability', DURABILITY),
            ('liveliness', LIVELINESS),
        ):
            if getattr(self, name) not in allowed:
                raise ValueError(f'QoS {name} {getattr(self, name)!r} is not one of {allowed}')

    def to_dict(self) -> dict:
        d = asdict(self)
        for key in ('deadline', 'lifespan', 'liveliness_lease_duration'):
            d[key] = {'sec': int(d[key][0]), 'nsec': int(d[key][1])}
        return d

    @classmethod
    def from_dict(cls, d: dict) -> 'Qos':
        """From a rosbag2 profile (version 9 strings, or the integers of versions <= 8)."""

        def policy(key, names):
            value = d.get(key, cls.__dataclass_fields__[key].default)
            if isinstance(value, int) and not isinstance(value, bool):
                # rmw enum order: system_default, then the named policies.
                by_int = {
                    'history': ['system_default', 'keep_last', 'keep_all'],
                    'reliability': ['system_default', 'reliable', 'best_effort'],
                    'durability': ['system_default', 'transient_local', 'volatile'],
                    'liveliness': ['system_default', 'automatic', 'automatic', 'manual_by_topic'],
                }[key]
                return by_int[value] if 0 <= value < len(by_int) else 'unknown'
            return value if value in names else 'unknown'

        def duration(key):
            t = d.get(key) or INFINITE
            return (int(t.get('sec', 0)), int(t.get('nsec', 0)))

        return cls(
            history=policy('history', HISTORY),
            depth=int(d.get('depth', 0)),
            reliability=policy('reliability', RELIABILITY),
            durability=policy('durability', DURABILITY),
            deadline=duration('deadline'),
            lifespan=duration('lifespan'),
            liveliness=policy('liveliness', LIVELINESS),
            liveliness_lease_duration=duration('liveliness_lease_duration'),
            avoid_ros_namespace_conventions=bool(d.get('avoid_ros_namespace_conventions', False)),
        )


def channel_metadata_string(profiles) -> str:
    """The `offered_qos_profiles` string of an MCAP channel (a YAML list, as rosbag2 reads it)."""
    from .metadata import dump

    return dump([p.to_dict() for p in profiles]).rstrip('\n')


def from_spec(spec) -> Qos:
    """rosbag2's form of a softbo_common.interfaces.QosSpec (the graph's contract)."""
    return Qos(
        history='keep_last',
        depth=spec.depth,
        reliability=spec.reliability,
        durability=spec.durability,
    )


# The contract, from softbo_common.interfaces (never restated here).
MOTION_EVENT = from_spec(contract.MOTION_EVENT_QOS)
ENERGY = from_spec(contract.ENERGY_QOS)
SETTLED = from_spec(contract.SETTLED_QOS)
TRIALS = from_spec(contract.TRIALS_QOS)
LATEST_TRIAL = from_spec(contract.LATEST_TRIAL_QOS)
IMAGE = {name: from_spec(spec) for name, spec in contract.IMAGE_QOS.items()}
IMAGE_SENSOR_DATA = IMAGE['sensor_data']
IMAGE_RELIABLE = IMAGE['reliable']
