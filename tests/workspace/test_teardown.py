"""softbo_common.teardown: a process whose node will not be destroyed still ends, with its
own exit code and a line saying why; a healthy teardown is left alone."""

import sys

import pytest

from softbo_common.teardown import end_process

PROBE = """
import sys, threading
import rclpy
from rclpy.node import Node
from softbo_common.teardown import end_process

class Probe(Node):
    def destroy_node(self):
        if {hang}:
            threading.Event().wait()    # what a middleware that never lets go looks like
        super().destroy_node()

rclpy.init()
node = Probe('teardown_probe')
print('before teardown')     # buffered: must still reach the pipe
code = end_process(node, 5, name='probe', timeout_s={timeout_s})
print('after teardown, code', code)
sys.exit(code)
"""


def _run(spawn, tmp_path, hang, timeout_s):
    script = tmp_path / 'probe.py'
    script.write_text(PROBE.format(hang=hang, timeout_s=timeout_s))
    return spawn([sys.executable, str(script)], name='probe')


@pytest.mark.slow
def test_a_node_that_will_not_be_destroyed_still_ends_the_process_with_its_code(tmp_path, spawn):
    probe = _run(spawn, tmp_path, hang=True, timeout_s=1.0)
    assert probe.wait(30) == 5, probe.output()
    out = probe.output()
    assert 'before teardown' in out
    assert (
        'probe: the ROS 2 teardown did not finish within 1 s (a middleware hang); '
        'exiting with code 5 anyway'
    ) in out
    assert 'after teardown' not in out


@pytest.mark.slow
def test_a_healthy_teardown_returns_the_code_and_says_nothing(tmp_path, spawn):
    probe = _run(spawn, tmp_path, hang=False, timeout_s=2.0)
    assert probe.wait(30) == 5, probe.output()
    out = probe.output()
    assert 'after teardown, code 5' in out and 'did not finish' not in out


@pytest.mark.parametrize('timeout_s', [0.0, -1.0])
def test_a_timeout_that_is_not_positive_is_refused(timeout_s):
    with pytest.raises(ValueError, match='timeout_s must be > 0'):
        end_process(None, 0, timeout_s=timeout_s)
