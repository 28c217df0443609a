"""End to end: the driver node with the mujoco backend and the camera node, each in its own
process, over real DDS; the test calls RunTrial like the optimiser would."""

import os
import time

import pytest
from ament_index_python.packages import get_package_prefix

from softbo_ur5_driver.geometry import Trajectory, UPath
from softbo_ur5_driver.sim.camera_defaults import scaled_threshold

WIDTH, HEIGHT = 160, 90
DRIVER = os.path.join(get_package_prefix('softbo_ur5_driver'), 'lib', 'softbo_ur5_driver', 'driver')
CAMERA = os.path.join(get_package_prefix('softbo_camera'), 'lib', 'softbo_camera', 'camera')

pytestmark = pytest.mark.slow  # separate processes over DDS


def ros_args(params):
    args = ['--ros-args']
    for k, v in params.items():
        args += ['-p', f'{k}:={v}']
    return args


class Caller:
    def __init__(self, context):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

        from softbo_msgs.msg import MotionEvent, Settled
        from softbo_msgs.srv import RunTrial

        self.RunTrial = RunTrial
        self.node = rclpy.create_node('sim_test_caller', context=context)
        self.client = self.node.create_client(RunTrial, 'softbo/run_trial')
        self.events, self.settled = [], []
        self.node.create_subscription(
            MotionEvent,
            'softbo/motion_event',
            self.events.append,
            QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE),
        )
        self.node.create_subscription(
            Settled,
            'softbo/settled',
            self.settled.append,
            QoSProfile(
                depth=10,
                reliability=ReliabilityPolicy.RELIABLE,
                durability=DurabilityPolicy.TRANSIENT_LOCAL,
            ),
        )
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)

    def spin_until(self, predicate, timeout_s):
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline and not predicate():
            self.executor.spin_once(timeout_sec=0.05)
        return predicate()

    def call(self, trial_id, v, a, timeout_s=90.0):
        future = self.client.call_async(
            self.RunTrial.Request(trial_id=trial_id, velocity_mm_s=v, acceleration_mm_s2=a)
        )
        assert self.spin_until(future.done, timeout_s), f'no answer to trial {trial_id}'
        return future.result()

    def event(self, trial_id, phase):
        found = [e for e in self.events if e.trial_id == trial_id and e.phase == phase]
        assert len(found) == 1, (trial_id, phase, self.events)
        return found[0].stamp.sec + found[0].stamp.nanosec * 1e-9

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()


@pytest.fixture
def caller(ros_context):
    c = Caller(ros_context)
    yield c
    c.close()


def test_run_trial_end_to_end_with_the_camera_node(spawn, caller):
    from softbo_msgs.msg import MotionEvent

    camera = spawn(
        [CAMERA]
        + ros_args(
            {
                'image_qos': 'reliable',
                'energy_threshold': repr(scaled_threshold(WIDTH, HEIGHT)),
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
                'require_camera_arm': 'true',
            }
        ),
        name='driver',
    )
    assert camera.wait_for_output('camera ready', 30), camera.output()
    assert driver.wait_for_output('driver ready', 60), driver.output()
    assert caller.client.wait_for_service(timeout_sec=30.0)
    # No wait for discovery: the driver arms the camera (softbo/arm_camera) before it moves.

    expected_t_op = Trajectory.u_path(UPath(), 900.0, 2700.0).t_op_s
    results = []
    for trial_id in (1, 2):
        r = caller.call(trial_id, 900.0, 2700.0)
        assert r.success, (r.message, driver.output()[-3000:], camera.output()[-3000:])
        assert r.t_op_s == pytest.approx(expected_t_op, abs=1e-9)
        assert r.t_op_measured_s == pytest.approx(expected_t_op, abs=1e-6)  # simulated-time stamps
        assert 1.0 < r.t_vib_s < 10.0
        assert r.t_cy_s == pytest.approx(r.t_op_s + r.t_vib_s)
        assert caller.spin_until(
            lambda trial_id=trial_id: any(s.trial_id == trial_id for s in caller.settled), 5.0
        )
        settled = next(s for s in caller.settled if s.trial_id == trial_id)
        assert settled.t_vib_s == pytest.approx(r.t_vib_s) and not settled.timed_out
        assert caller.spin_until(
            lambda trial_id=trial_id: sum(e.trial_id == trial_id for e in caller.events) >= 3, 5.0
        )
        started = caller.event(trial_id, MotionEvent.PHASE_STARTED)
        arrived = caller.event(trial_id, MotionEvent.PHASE_ARRIVED)
        home = caller.event(trial_id, MotionEvent.PHASE_HOME)
        assert arrived - started == pytest.approx(expected_t_op, abs=1e-6)
        settle_stamp = settled.stamp.sec + settled.stamp.nanosec * 1e-9
        assert settle_stamp == pytest.approx(arrived + r.t_vib_s, abs=1e-6)
        assert home > settle_stamp  # back at P_S after the settle, in the same (simulated) clock
        results.append(r.t_vib_s)
    # each trial has its own draw of the hand: the same setting rings for a different time
    assert results[0] != results[1]
    assert 'Traceback' not in driver.output() and 'Traceback' not in camera.output()
    # the camera kept up with the as-fast-as-possible simulation: no frame went missing
    assert 'frame(s) lost' not in camera.output(), camera.output()[-2000:]


def test_sigint_during_a_simulated_trial_answers_aborted_and_exits_cleanly(spawn, caller):
    import signal

    from softbo_msgs.msg import MotionEvent
    from softbo_msgs.srv import RunTrial

    camera = spawn(
        [CAMERA]
        + ros_args(
            {
                'image_qos': 'reliable',
                'energy_threshold': repr(scaled_threshold(WIDTH, HEIGHT)),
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
                'settle_wait_timeout_s': 60.0,
                'mujoco.camera_width_px': WIDTH,
                'mujoco.camera_height_px': HEIGHT,
                'mujoco.real_time_factor': 1.0,
            }
        ),
        name='driver',
    )  # a 2 s motion in real time
    assert camera.wait_for_output('camera ready', 30), camera.output()
    assert driver.wait_for_output('driver ready', 60), driver.output()
    assert caller.client.wait_for_service(timeout_sec=30.0)
    future = caller.client.call_async(
        caller.RunTrial.Request(trial_id=7, velocity_mm_s=900.0, acceleration_mm_s2=2700.0)
    )
    assert caller.spin_until(
        lambda: any(
            e.trial_id == 7 and e.phase == MotionEvent.PHASE_STARTED for e in caller.events
        ),
        60.0,
    ), driver.output()[-2000:]
    driver.signal_group(signal.SIGINT)  # during the motion
    assert caller.spin_until(future.done, 10.0), driver.output()[-2000:]
    r = future.result()
    assert (
        r.status == RunTrial.Response.STATUS_ABORTED
        and r.message == 'aborted: shutdown'
        and r.moved
    )
    assert caller.spin_until(
        lambda: any(
            e.trial_id == 7 and e.phase == MotionEvent.PHASE_ABORTED for e in caller.events
        ),
        3.0,
    )
    assert not any(e.trial_id == 7 and e.phase == MotionEvent.PHASE_ARRIVED for e in caller.events)
    assert driver.wait(15) == 0
    assert 'Traceback' not in driver.output() and 'ERROR' not in driver.output(), driver.output()[
        -3000:
    ]


def test_run_trial_with_a_shaped_motion_runs_it_and_rejects_a_bad_one(spawn, caller):
    """RunTrial.motion (a motion file's JSON) reaches the mujoco backend; '' stays the plain move."""
    from softbo_msgs.srv import RunTrial
    from softbo_ur5_driver.motion import MotionSpec, dumps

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
    assert caller.client.wait_for_service(timeout_sec=30.0)
    motion = MotionSpec.with_shapers(900, 3700, ('zvd', 2.85, 0.011), ('zvd', 15.2, 0.07))

    def call(trial_id, text, v=900.0, a=3700.0):
        future = caller.client.call_async(
            RunTrial.Request(trial_id=trial_id, velocity_mm_s=v, acceleration_mm_s2=a, motion=text)
        )
        assert caller.spin_until(future.done, 90.0), f'no answer to trial {trial_id}'
        return future.result()

    r = call(1, dumps(motion))
    assert r.success, (r.message, driver.output()[-3000:])
    want = Trajectory.u_path(UPath(), 900.0, 3700.0).t_op_s + 1 / 2.85 + 1 / 15.2
    assert r.t_op_s == pytest.approx(want, abs=1e-9)
    assert r.t_op_measured_s == pytest.approx(want, abs=1e-6)
    assert r.t_vib_s < 2.0  # the plain (900, 3700) rings about 10 s here
    bad = call(2, dumps(motion).replace('"zvd"', '"zvx"', 1))
    assert bad.status == RunTrial.Response.STATUS_REJECTED and not bad.moved
    assert "unknown shaper type 'zvx'" in bad.message
    other = call(3, dumps(motion), v=800.0)
    assert (
        other.status == RunTrial.Response.STATUS_REJECTED
        and 'differ from the request' in other.message
    )
    assert 'Traceback' not in driver.output()
