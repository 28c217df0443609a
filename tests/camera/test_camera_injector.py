"""Issue 21 item 1 over real DDS: a node `/injector` publishes three copies of the pre-arrival
frame on camera/image_raw, stamped +1/+2/+3 ms after ARRIVED. The simulated lab's driver
(mujoco backend) and the camera node each run in their own process; the test calls RunTrial
like the optimiser. Before, the camera settled on the copies (t_vib 0.318 s in the issue) and
the driver answered OK; now the trial is an invalid measurement naming the injector, and a
trial without it measures as before."""

import json
import os
import time

import pytest
from ament_index_python.packages import get_package_prefix

from softbo_msgs.srv import RunTrial
from softbo_ur5_driver.sim.camera_defaults import scaled_threshold

HERE = os.path.dirname(os.path.abspath(__file__))
INJECTOR = os.path.join(HERE, 'injector.py')
WIDTH, HEIGHT = 160, 90
DRIVER = os.path.join(get_package_prefix('softbo_ur5_driver'), 'lib', 'softbo_ur5_driver', 'driver')
CAMERA = os.path.join(get_package_prefix('softbo_camera'), 'lib', 'softbo_camera', 'camera')
V, A = 900.0, 2700.0
pytestmark = pytest.mark.slow


def ros_args(params):
    args = ['--ros-args']
    for k, v in params.items():
        args += ['-p', f'{k}:={v}']
    return args


class Caller:
    """The optimiser's side in the test process: RunTrial calls, and a view of the graph."""

    def __init__(self, context):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor

        self.node = rclpy.create_node('camera_injector_test_caller', context=context)
        self.client = self.node.create_client(RunTrial, 'softbo/run_trial')
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)

    def spin_until(self, predicate, timeout_s):
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline and not predicate():
            self.executor.spin_once(timeout_sec=0.05)
        return predicate()

    def call(self, trial_id, v, a, timeout_s=90.0):
        future = self.client.call_async(
            RunTrial.Request(trial_id=trial_id, velocity_mm_s=v, acceleration_mm_s2=a)
        )
        assert self.spin_until(future.done, timeout_s), f'no answer to trial {trial_id}'
        return future.result()

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()


@pytest.fixture
def caller(ros_context):
    c = Caller(ros_context)
    yield c
    c.close()


def start_lab(spawn):
    # The shipped sim_campaign.yaml's camera and driver settings, at the CI resolution.
    camera = spawn(
        [CAMERA]
        + ros_args(
            {
                'image_qos': 'reliable',
                'energy_threshold': repr(scaled_threshold(WIDTH, HEIGHT)),
                'debounce_frames': 2,
                'settle_timeout_s': 25.0,
                'frame_watchdog_s': 10.0,
            }
        ),
        name='camera',
    )
    driver = spawn(
        [DRIVER]
        + ros_args(
            {
                'backend': 'mujoco',
                'image_qos': 'reliable',
                'home_velocity_mm_s': 500.0,
                'home_acceleration_mm_s2': 2000.0,
                'home_settle_s': 0.5,
                'settle_wait_timeout_s': 60.0,
                'mujoco.camera_width_px': WIDTH,
                'mujoco.camera_height_px': HEIGHT,
                'mujoco.real_time_factor': 0.0,
                'mujoco.seed': 3,
            }
        ),
        name='driver',
    )
    assert camera.wait_for_output('camera ready', 30), camera.output()
    assert driver.wait_for_output('driver ready', 60), driver.output()
    return camera, driver


@pytest.mark.parametrize('join', ['late', 'early'])
def test_an_injector_replaying_the_pre_arrival_frame_makes_no_ok_trial(
    spawn, caller, python_exe, join
):
    camera, driver = start_lab(spawn)
    assert caller.client.wait_for_service(timeout_sec=30.0)
    injector = spawn([python_exe, INJECTOR, '--join', join], name='injector')
    assert injector.wait_for_output('injector ready', 60), injector.output()
    r = caller.call(1, V, A)
    logs = driver.output()[-3000:] + camera.output()[-3000:] + injector.output()
    assert not r.success, (r.t_vib_s, logs)
    if join == 'late':
        # it joined at the ARRIVED: the motion ran, the measurement is refused with the reason
        assert injector.wait_for_output('"injected"', 10), injector.output()
        assert r.status == RunTrial.Response.STATUS_INVALID_MEASUREMENT, (r.status, r.message, logs)
    else:
        # it was in the graph before the trial: the camera refuses to be armed, nothing moves
        assert r.status == RunTrial.Response.STATUS_NOT_READY and not r.moved, (r.status, r.message)
    # Whichever check fires first says why: the graph (the injector named), or its frames (their
    # stamps go back, come faster than 30 fps, or replay an earlier frame); the camera names it.
    assert ('/injector publish' in r.message and 'on /camera/image_raw' in r.message) or any(
        why in r.message for why in ('a second image source', 'repeats an earlier frame')
    ), r.message
    assert camera.wait_for_output(
        '/injector publishes on /camera/image_raw (only /driver may)', 10
    ), camera.output()[-3000:]
    injected = [
        json.loads(ln) for ln in injector.output().splitlines() if ln.startswith('{"injected"')
    ]
    assert len(injected) <= 1
    # once the injector is gone, the same lab measures the trial
    injector.signal_group(2)
    assert injector.wait(15) is not None
    assert caller.spin_until(lambda: caller.node.count_publishers('camera/image_raw') == 1, 15.0)
    r = caller.call(2, V, A)
    assert r.success, (r.message, driver.output()[-3000:], camera.output()[-3000:])
    assert 1.0 < r.t_vib_s < 10.0
    for proc in (camera, driver):
        assert 'Traceback' not in proc.output(), proc.output()[-3000:]
