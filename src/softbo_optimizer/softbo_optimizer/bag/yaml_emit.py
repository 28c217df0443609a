"""A small YAML emitter that lays data out the way yaml-cpp (and so rosbag2) does.

PyYAML would produce equivalent YAML; this one also matches rosbag2's look (sequences
indented under their key, `~` for null, `[]`/`{}` for empty collections, strings quoted only
when they must be), so a softbo bag's metadata.yaml reads like any other Jazzy bag's.
"""
import json
import re

_PLAIN = re.compile(r'^[A-Za-z_/][A-Za-z0-9_./:+-]*$')
_RESERVED = {'~', 'null', 'true', 'false', 'yes', 'no', 'on', 'off', 'y', 'n'}


def scalar(value) -> str:
    if value is None:
        return '~'
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(value)
    text = str(value)
    if text and _PLAIN.match(text) and text.lower() not in _RESERVED:
        return text
    # JSON strings (ASCII, with \" \\ \n \uXXXX escapes) are valid YAML double-quoted scalars.
    return json.dumps(text, ensure_ascii=True)


def _lines(value, indent: int):
    pad = ' ' * indent
    if isinstance(value, dict):
        for key, item in value.items():
            if isinstance(item, dict) and item:
                yield f'{pad}{key}:'
                yield from _lines(item, indent + 2)
            elif isinstance(item, list) and item:
                yield f'{pad}{key}:'
                yield from _lines(item, indent + 2)
            elif isinstance(item, (dict, list)):
                yield f'{pad}{key}: ' + ('{}' if isinstance(item, dict) else '[]')
            else:
                yield f'{pad}{key}: {scalar(item)}'
    elif isinstance(value, list):
        for item in value:
            if isinstance(item, (dict, list)) and item:
                sub = list(_lines(item, indent + 2))
                yield f'{pad}- ' + sub[0][indent + 2:]
                yield from sub[1:]
            elif isinstance(item, (dict, list)):
                yield f'{pad}- ' + ('{}' if isinstance(item, dict) else '[]')
            else:
                yield f'{pad}- {scalar(item)}'
    else:
        yield pad + scalar(value)


def dump(value) -> str:
    """YAML text of dicts, lists and scalars, ending in a newline."""
    if isinstance(value, (dict, list)) and not value:
        return ('{}' if isinstance(value, dict) else '[]') + '\n'
    return '\n'.join(_lines(value, 0)) + '\n'
