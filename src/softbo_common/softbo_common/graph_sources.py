"""Who publishes on a topic, judged from the graph's publisher entries (plain Python, no rclpy).

An entry is (node namespace, node name), as rclpy's TopicEndpointInfo gives them. rmw names a
writer `_NODE_NAMESPACE_UNKNOWN_/_NODE_NAME_UNKNOWN_` when it knows the writer but not (or no
longer) the node that owns it: discovered a moment before its node, or, after the owner's
process was paused past its lease (SIGSTOP, then SIGCONT), for good, because the node-name
cache of the reader was dropped and is not sent again. Such a publisher is not a forger: it
is "unknown yet", and a caller decides by other means (the endpoint's gid, which stays the
same for the life of the writer, or waiting for the graph to name it).
"""
from __future__ import annotations

from typing import Dict, Iterable, List, Tuple

UNKNOWN_NAME = '_NODE_NAME_UNKNOWN_'
UNKNOWN_NAMESPACE = '_NODE_NAMESPACE_UNKNOWN_'
TRUSTED, UNKNOWN_YET, FOREIGN = 'trusted', 'unknown-yet', 'foreign'


def full_name(namespace: str, name: str) -> str:
    """'/ns/name' (and '/name' in the root namespace)."""
    return f"{namespace.rstrip('/')}/{name}"


def classify(entry: Tuple[str, str], trusted_full_name: str) -> str:
    """TRUSTED, UNKNOWN_YET or FOREIGN for one (namespace, name) publisher entry."""
    namespace, name = entry
    if name == UNKNOWN_NAME or namespace == UNKNOWN_NAMESPACE:
        return UNKNOWN_YET
    return TRUSTED if full_name(namespace, name) == trusted_full_name else FOREIGN


def classify_all(entries: Iterable[Tuple[str, str]], trusted_full_name: str
                 ) -> Dict[str, List[str]]:
    """{TRUSTED: [...], UNKNOWN_YET: [...], FOREIGN: [...]}: the entries' full names by kind."""
    out: Dict[str, List[str]] = {TRUSTED: [], UNKNOWN_YET: [], FOREIGN: []}
    for entry in entries:
        out[classify(entry, trusted_full_name)].append(full_name(*entry))
    return out
