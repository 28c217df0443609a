"""Message definitions and type hashes of ROS 2 types, found the way rosbag2 finds them.

rosbag2's MCAP storage stores every schema as the type's `.msg` text followed by the text of
each type it uses, each introduced by a line of 80 '=' and a `MSG: pkg/Type` line (the
dependency name as the field declares it), depth first, each type once, dependencies of one
file in sorted order. Readers (`ros2 bag play`, Foxglove, mcap-ros2-support) rebuild the
types from that text, so it has to be complete.

The type hash (`RIHS01_...`) is the one rosidl computed at build time and installed beside
the `.msg` file as `<Type>.json`; it is the hash the middleware announces for the type and
the one rosbag2 records as `topic_type_hash`.

Plain Python: only the ament index, no rclpy.
"""

import json
import os
import re
from functools import lru_cache

from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

DELIMITER = '=' * 80 + '\n'

PRIMITIVE_TYPES = frozenset(
    {
        'bool',
        'byte',
        'char',
        'float32',
        'float64',
        'int8',
        'uint8',
        'int16',
        'uint16',
        'int32',
        'uint32',
        'int64',
        'uint64',
        'string',
        'wstring',
    }
)

_TYPE_NAME = re.compile(r'^([a-zA-Z][a-zA-Z0-9_]*)/(?:(msg|srv)/)?([a-zA-Z][a-zA-Z0-9_]*)$')
# The first word of every non-comment line is a field type (or a constant's type).
_FIELD_TYPE = re.compile(r'(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+')
# Bounded strings ("string<=10 name") are primitives too.
_BOUNDED = re.compile(r'^(w?string)<=\d+$')


class DefinitionNotFound(LookupError):
    """A message type whose .msg file is not installed."""


def split_type_name(type_name: str):
    """'pkg/msg/Type' or 'pkg/Type' -> ('pkg', 'msg', 'Type')."""
    match = _TYPE_NAME.match(type_name)
    if not match:
        raise DefinitionNotFound(
            f"message type {type_name!r} is not of the form 'package/msg/Type'"
        )
    return match.group(1), match.group(2) or 'msg', match.group(3)


def _share_file(type_name: str, extension: str) -> str:
    package, namespace, name = split_type_name(type_name)
    try:
        share = get_package_share_directory(package)
    except PackageNotFoundError as error:
        raise DefinitionNotFound(
            f'package {package!r} of message type {type_name!r} is not installed'
        ) from error
    path = os.path.join(share, namespace, name + extension)
    if not os.path.isfile(path):
        raise DefinitionNotFound(f'no {extension} file for {type_name!r} at {path}')
    return path


@lru_cache(maxsize=None)
def msg_text(type_name: str) -> str:
    """The installed .msg file of a type, byte for byte."""
    with open(_share_file(type_name, '.msg'), encoding='utf-8') as f:
        return f.read()


def dependencies(text: str, package: str):
    """Names of the non-primitive types a .msg text uses, sorted, as rosbag2 parses them."""
    found = set()
    for match in _FIELD_TYPE.finditer(text):
        field_type = match.group(1)
        if field_type in PRIMITIVE_TYPES or _BOUNDED.match(field_type):
            continue
        found.add(field_type if '/' in field_type else f'{package}/{field_type}')
    return sorted(found)


@lru_cache(maxsize=None)
def full_definition(type_name: str) -> str:
    """The concatenated ros2msg definition rosbag2 stores as the MCAP schema of `type_name`."""
    seen = set()

    def append(name: str, depth: int) -> str:
        if depth <= 0:
            raise DefinitionNotFound(f'dependencies of {type_name!r} nest too deeply')
        text = msg_text(name)
        package = split_type_name(name)[0]
        result = text
        for dep in dependencies(text, package):
            if dep not in seen:
                seen.add(dep)
                result += '\n' + DELIMITER + 'MSG: ' + dep + '\n' + append(dep, depth - 1)
        return result

    return append(type_name, 50)


@lru_cache(maxsize=None)
def type_hash(type_name: str) -> str:
    """The RIHS01 type hash rosidl generated for `type_name` ('' when none is installed)."""
    package, namespace, name = split_type_name(type_name)
    canonical = f'{package}/{namespace}/{name}'
    try:
        path = _share_file(canonical, '.json')
    except DefinitionNotFound:
        return ''
    with open(path, encoding='utf-8') as f:
        description = json.load(f)
    for entry in description.get('type_hashes', []):
        if entry.get('type_name') == canonical:
            return entry.get('hash_string', '')
    return ''
