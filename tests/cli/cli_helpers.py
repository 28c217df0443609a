"""Running the graph with the real ROS 2 command line: `ros2 launch`, `ros2 param`, ..."""

import os
import signal
import subprocess
import time

import pytest
from testing_support import Spawned, _live_groups

LAUNCH = ['launch', 'softbo_bringup', 'softbo.launch.py']


def ros2(ros2_cli, *args, timeout_s=60.0, check=True):
    """Run one `ros2 ...` command to its end; returns the CompletedProcess (text)."""
    out = subprocess.run(
        [ros2_cli, *[str(a) for a in args]],
        capture_output=True,
        text=True,
        timeout=timeout_s,
        stdin=subprocess.DEVNULL,
    )
    if check and out.returncode != 0:
        pytest.fail(
            f'ros2 {" ".join(map(str, args))} exited {out.returncode}:\n{out.stdout}\n{out.stderr}'
        )
    return out


def param_get(ros2_cli, node, name, timeout_s=30.0):
    """The value `ros2 param get` prints (its text after 'value is: '), retried until the node
    answers: the node is discovered some time after it logs that it is ready."""
    deadline = time.monotonic() + timeout_s
    last = None
    while time.monotonic() < deadline:
        last = ros2(ros2_cli, 'param', 'get', node, name, timeout_s=30, check=False)
        if last.returncode == 0 and 'value is:' in last.stdout:
            return last.stdout.split('value is:', 1)[1].strip()
        time.sleep(0.3)
    pytest.fail(f'ros2 param get {node} {name} never answered: {last.stdout}{last.stderr}')


def launch(spawn, ros2_cli, *args, name='launch', cwd=None):
    """`ros2 launch softbo_bringup softbo.launch.py ARGS` in its own process group."""
    return spawn([ros2_cli, *LAUNCH, *args], name=name, cwd=cwd)


class TerminalLaunch(Spawned):
    """`ros2 launch` as a user starts it in a terminal: stdin is a tty, so launch is interactive
    and leaves Ctrl-C's SIGINT to the terminal, which sends it to the whole group once. (With
    stdin not a tty launch also forwards SIGINT itself: every node gets it twice.)"""

    def __init__(self, args, log_path):
        import pty

        self._master, slave = pty.openpty()
        self.args = [str(a) for a in args]
        self.log_path = str(log_path)
        self._log = open(self.log_path, 'wb')
        self.proc = subprocess.Popen(
            self.args,
            stdout=self._log,
            stderr=subprocess.STDOUT,
            stdin=slave,
            start_new_session=True,
        )
        _live_groups.add(self.proc.pid)
        os.close(slave)

    def stop(self, timeout_s=10.0, interrupted=False):
        super().stop(timeout_s, interrupted)
        os.close(self._master)


def wait_exit(child, timeout_s):
    """The child's exit code; a child still running fails with its output (StillRunning)."""
    return child.wait(timeout_s)


def group_gone(child, timeout_s=10.0):
    """True once no process of the launch's group is left."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if not child.group_alive():
            return True
        time.sleep(0.1)
    return False


def ctrl_c(child):
    """What a terminal's Ctrl-C does: SIGINT to every process of the foreground group."""
    child.signal_group(signal.SIGINT)


def trial_records(bag_dir):
    from softbo_optimizer.bag.reader import BagReader

    reader = BagReader(bag_dir)
    return [msg for m, msg in reader.decoded() if m.topic.endswith('softbo/trials')], reader


def topics_of(reader):
    return set(reader.topics())


def small_params(path, **extra):
    """The shipped parameter file made a little quicker, in the shipped layout."""
    import yaml

    from softbo_bringup.graph import default_params_file

    with open(default_params_file()) as f:
        doc = yaml.safe_load(f)
    doc['/**/driver']['ros__parameters']['home_settle_s'] = 0.5
    doc['/**/optimize']['ros__parameters'].update({'service_wait_s': 60.0, **extra})
    with open(path, 'w') as f:
        yaml.safe_dump(doc, f)
    return str(path)


def env_without(*names):
    return {k: v for k, v in os.environ.items() if k not in names}
