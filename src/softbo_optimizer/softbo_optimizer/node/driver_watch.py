"""Notice a driver that restarted during a trial, from the ROS graph.

A driver that died takes its RunTrial answer with it. The optimiser would otherwise wait out
trial_timeout_s; instead it compares the publishers of softbo/motion_event (the driver's) by
node name and endpoint GID: the same node name back with a new GID is a restarted driver.
"""
from __future__ import annotations

from typing import Dict, Optional, Set

from softbo_common.interfaces import MOTION_EVENT_TOPIC


class DriverWatch:
    def __init__(self, node):
        self._node = node

    def snapshot(self) -> Dict[str, Set[bytes]]:
        """{node name: endpoint gids} of the publishers of softbo/motion_event."""
        out: Dict[str, Set[bytes]] = {}
        try:
            infos = self._node.get_publishers_info_by_topic(
                self._node.resolve_topic_name(MOTION_EVENT_TOPIC))
        except Exception:  # the graph is advisory here; never fail a trial because of it
            return out
        for info in infos:
            name = info.node_namespace.rstrip('/') + '/' + info.node_name
            out.setdefault(name, set()).add(bytes(info.endpoint_gid))
        return out


def restarted(before: Dict[str, Set[bytes]], now: Dict[str, Set[bytes]]) -> Optional[str]:
    """Name of a node that published before and does so now under a new identity, or None."""
    for name, gids in now.items():
        if name in before and gids - before[name]:
            return name
    return None
