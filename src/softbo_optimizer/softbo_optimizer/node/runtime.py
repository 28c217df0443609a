"""Signals and the executor of the optimize node.

rclpy's own SIGINT handler would shut the context down at the first Ctrl-C, mid-trial; the
node installs its own: the first SIGINT/SIGTERM asks the campaign to stop after the trial in
progress (recorded), a second abandons that trial (not recorded; resume repeats the decision).
Callbacks (service answers, recorded topics) run on a MultiThreadedExecutor in a thread, the
campaign loop in the main thread.
"""

from __future__ import annotations

import signal
import threading

from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor, ShutdownException


class StopFlags:
    def __init__(self):
        self.stop_requested = threading.Event()
        self.abort_requested = threading.Event()


def install_signal_handlers(flags: StopFlags, reporter):
    def on_signal(signum, _frame):
        name = signal.Signals(signum).name
        if flags.stop_requested.is_set():
            flags.abort_requested.set()
            reporter.abandoning(name)
        else:
            flags.stop_requested.set()
            reporter.stopping(name)

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)


class Spinner:
    """Spin a node's callbacks in a background thread until `shutdown()`."""

    def __init__(self, node, num_threads: int = 3):
        self.executor = MultiThreadedExecutor(num_threads=num_threads)
        self.executor.add_node(node)
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _spin(self):
        try:
            self.executor.spin()
        except (ExternalShutdownException, ShutdownException):
            pass

    def shutdown(self):
        # Stop spinning and wait for the spinner before anything is destroyed: a thread still
        # inside the executor when the process exits aborts it (C++ std::terminate).
        self.executor.shutdown(timeout_sec=2.0)
        self.thread.join(timeout=5.0)
