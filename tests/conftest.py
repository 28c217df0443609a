"""Shared fixtures for softbo's repository-level tests.

Every test session gets its own DDS domain, limited to this machine, so that test runs
started side by side (or a campaign running in the background) never see each other's
topics. Processes started with `spawn` run in their own process group and are killed,
group and all, at teardown: the PyPI ROS wheels re-execute every Python process once at
start-up, so the pid you start is not always the pid that runs.
"""
import os
import signal
import subprocess
import sys
import time

import pytest

os.environ.setdefault("ROS_DOMAIN_ID", str(1 + os.getpid() % 200))
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
os.environ.setdefault("PYTHONUNBUFFERED", "1")

REPO_ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


class Spawned:
    """A child process in its own session, with its output captured to a file."""

    def __init__(self, args, log_path, env=None, cwd=None):
        self.args = [str(a) for a in args]
        self.log_path = str(log_path)
        self._log = open(self.log_path, "wb")
        self.proc = subprocess.Popen(
            self.args, stdout=self._log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
            env=env or os.environ.copy(), cwd=cwd, start_new_session=True)

    @property
    def pid(self):
        return self.proc.pid

    def output(self) -> str:
        self._log.flush()
        with open(self.log_path, "rb") as f:
            return f.read().decode(errors="replace")

    def wait_for_output(self, text, timeout_s=30.0) -> bool:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if text in self.output():
                return True
            if self.proc.poll() is not None:
                return text in self.output()
            time.sleep(0.05)
        return False

    def signal_group(self, sig):
        try:
            os.killpg(self.proc.pid, sig)
        except ProcessLookupError:
            pass

    def wait(self, timeout_s=30.0):
        return self.proc.wait(timeout=timeout_s)

    def stop(self, timeout_s=10.0):
        if self.proc.poll() is None:
            self.signal_group(signal.SIGINT)
            try:
                self.proc.wait(timeout=timeout_s)
            except subprocess.TimeoutExpired:
                pass
        self.signal_group(signal.SIGKILL)
        try:
            self.proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            pass
        self._log.close()


@pytest.fixture
def spawn(tmp_path):
    """spawn(args, name=None, env=None) -> Spawned; everything spawned is killed at teardown."""
    children = []

    def _spawn(args, name=None, env=None, cwd=None):
        name = name or os.path.basename(str(args[0]))
        child = Spawned(args, tmp_path / f"{name}-{len(children)}.log", env=env, cwd=cwd)
        children.append(child)
        return child

    yield _spawn
    for child in reversed(children):
        child.stop()


@pytest.fixture
def python_exe():
    return sys.executable


@pytest.fixture
def ros_context():
    """An initialised rclpy context for in-test nodes, shut down afterwards."""
    import rclpy
    context = rclpy.Context()
    rclpy.init(context=context)
    yield context
    context.try_shutdown()
