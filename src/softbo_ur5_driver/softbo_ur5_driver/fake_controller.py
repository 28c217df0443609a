"""The `fake_controller` executable and its control client; the fake itself is softbo_ur5_driver.fake_ur.

Kept under this name because the launch file, `ros2 run softbo_ur5_driver fake_controller`
and `python -m softbo_ur5_driver.fake_controller` start it from here.
"""

import sys

from .fake_ur.cli import main
from .fake_ur.control import control
from .fake_ur.server import FakeController

__all__ = ['FakeController', 'control', 'main']

if __name__ == '__main__':
    sys.exit(main())
