"""rosbag2 bag metadata (format version 9, as ROS 2 Jazzy writes it).

The same structure goes twice into a bag: as `metadata.yaml` in the bag directory (under a
`rosbag2_bagfile_information` key; what `ros2 bag info/play` read first), and as the
`serialized_metadata` entry of the MCAP metadata record named `rosbag2` (without that key;
what a bare .mcap file is read with). `custom_data` is rosbag2's free string-to-string map:
softbo keeps its campaign description there (campaign/bag_contents.py reads it back).
The text is PyYAML's `safe_dump` in block style, keys in rosbag2's order; rosbag2 (yaml-cpp)
and `rosbags` read it.
"""

import os
import tempfile
from dataclasses import dataclass, field
from typing import Dict, List

import yaml

VERSION = 9
ROS_DISTRO = 'jazzy'
NO_MESSAGES_START_NS = 9223372036854775807  # what rosbag2 writes before the first message


@dataclass
class TopicStats:
    name: str
    type: str
    offered_qos_profiles: list  # list of Qos
    type_description_hash: str
    message_count: int = 0
    serialization_format: str = 'cdr'


@dataclass
class FileStats:
    path: str  # relative to the bag directory
    message_count: int = 0
    start_ns: int = NO_MESSAGES_START_NS
    end_ns: int = 0

    def add(self, log_time_ns: int):
        self.message_count += 1
        self.start_ns = min(self.start_ns, log_time_ns)
        self.end_ns = max(self.end_ns, log_time_ns)

    @property
    def duration_ns(self) -> int:
        return max(0, self.end_ns - self.start_ns) if self.message_count else 0


@dataclass
class BagInfo:
    files: List[FileStats]
    topics: List[TopicStats]
    custom_data: Dict[str, str] = field(default_factory=dict)
    ros_distro: str = ROS_DISTRO

    def to_dict(self) -> dict:
        with_messages = [f for f in self.files if f.message_count]
        start = min((f.start_ns for f in with_messages), default=NO_MESSAGES_START_NS)
        end = max((f.end_ns for f in with_messages), default=start)
        return {
            'version': VERSION,
            'storage_identifier': 'mcap',
            'duration': {'nanoseconds': max(0, end - start) if with_messages else 0},
            'starting_time': {'nanoseconds_since_epoch': start},
            'message_count': sum(f.message_count for f in self.files),
            'topics_with_message_count': [
                {
                    'topic_metadata': {
                        'name': t.name,
                        'type': t.type,
                        'serialization_format': t.serialization_format,
                        'offered_qos_profiles': [q.to_dict() for q in t.offered_qos_profiles],
                        'type_description_hash': t.type_description_hash,
                    },
                    'message_count': t.message_count,
                }
                for t in self.topics
            ],
            'compression_format': '',
            'compression_mode': '',
            'relative_file_paths': [f.path for f in self.files],
            'files': [
                {
                    'path': f.path,
                    'starting_time': {'nanoseconds_since_epoch': f.start_ns},
                    'duration': {'nanoseconds': f.duration_ns},
                    'message_count': f.message_count,
                }
                for f in self.files
            ],
            'custom_data': dict(self.custom_data) or None,
            'ros_distro': self.ros_distro,
        }

    def serialized(self) -> str:
        """The `serialized_metadata` string of the MCAP `rosbag2` record."""
        return dump(self.to_dict()).rstrip('\n')

    def yaml_file_text(self) -> str:
        return dump({'rosbag2_bagfile_information': self.to_dict()})


def dump(value) -> str:
    """Block-style YAML of plain data, keys in their given order, ending in a newline."""
    return yaml.safe_dump(
        value, default_flow_style=False, sort_keys=False, allow_unicode=False, width=1 << 16
    )


def write_metadata_file(bag_dir: str, info: BagInfo):
    """Replace `metadata.yaml` atomically: a reader sees the old file or the new one, whole."""
    text = info.yaml_file_text()
    fd, tmp = tempfile.mkstemp(prefix='.metadata.', suffix='.yaml.tmp', dir=bag_dir)
    try:
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes it private; a bag is for sharing
        with os.fdopen(fd, 'w', encoding='utf-8') as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, os.path.join(bag_dir, 'metadata.yaml'))
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    fsync_dir(bag_dir)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def fsync_dir(path: str):
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)
