"""A bounded end for a softbo process: destroy the node, shut rclpy down, and exit with the
code the process decided on, even when the middleware does not let go.

Why: on a loaded machine rmw_fastrtps_cpp now and then never returns from destroying a node
(the optimize node hung in ``Node.destroy_node`` in 1 of 330 starts with 3 other CPU-bound
processes and a test suite running; docs/faults.md). A process stuck there never reports
its exit code to the shell or to ``ros2 launch``, and a lab script waiting for it waits for
ever. Everything that matters (the bag, the result file, the robot's connection) is closed
before this is called, so ending the process is safe.
"""

from __future__ import annotations

import os
import sys
import threading

import rclpy

TEARDOWN_TIMEOUT_S = 10.0  # a healthy teardown takes well under 1 s, even on a loaded machine


def _give_up(name: str, code: int, timeout_s: float) -> None:
    try:
        sys.stdout.flush()
        sys.stderr.write(
            f'{name}: the ROS 2 teardown did not finish within {timeout_s:g} s '
            f'(a middleware hang); exiting with code {code} anyway\n'
        )
        sys.stderr.flush()
    finally:
        os._exit(code)


def end_process(
    node, code: int = 0, *, name: str = 'softbo', timeout_s: float = TEARDOWN_TIMEOUT_S
) -> int:
    """Destroy `node` (None: there is none) and shut rclpy's context down; return `code`.

    If that has not finished after `timeout_s`, say so on stderr and end the process at once
    with `code` (``os._exit``: no atexit handler runs, so call this last, with every file
    closed).
    """
    if timeout_s <= 0:
        raise ValueError(f'timeout_s must be > 0, got {timeout_s!r}')
    watchdog = threading.Timer(timeout_s, _give_up, args=(name, int(code), timeout_s))
    watchdog.daemon = True
    watchdog.start()
    try:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    finally:
        watchdog.cancel()
    return code
