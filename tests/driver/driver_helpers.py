"""Helpers of the driver tests: paths, free ports, the fake controller's control link."""
import json
import os
import socket

HERE = os.path.dirname(os.path.abspath(__file__))
SETTLED_PEER = os.path.join(HERE, "settled_peer.py")
# Short, fast geometry where timing does not matter (t_op at 900 mm/s, 3700 mm/s^2: 0.53 s).
P_S_MM = (250.0, -400.0, 150.0)
D1_MM, D2_MM = 20.0, 50.0


def executable(name):
    """An installed console script of softbo_ur5_driver (what `ros2 run` would start)."""
    from ament_index_python.packages import get_package_prefix
    return os.path.join(get_package_prefix("softbo_ur5_driver"), "lib", "softbo_ur5_driver", name)


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Fake:
    def __init__(self, proc, ports):
        self.proc = proc
        self.secondary_port = ports["secondary_port"]
        self.control_port = ports["control_port"]

    def cmd(self, line):
        from softbo_ur5_driver.fake_controller import control
        answer = control(self.control_port, line)
        assert answer["ok"], answer
        return answer

    def programs(self):
        return self.cmd("programs")["programs"]
