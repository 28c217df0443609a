"""A stand-in for the camera node (test peer): answers every ARRIVED with energy and Settled.

    camera_standin.py [--delay-s D]

Subscribes softbo/motion_event. For every ARRIVED(trial_id) it publishes, after D s of wall
time, three VibrationEnergy frames (30 fps stamps from the arrival on) and one Settled with
t_vib_s = 0.5 + 1.0 / t_op_measured (a faster motion rings longer), stamped arrival + t_vib,
with the contract's QoS (softbo_common.interfaces) and result RESULT_SETTLED. t_op_measured is ARRIVED.stamp - STARTED.stamp of that trial.
Runs under the node name `camera` (the only publisher of Settled the driver trusts) and
serves softbo/arm_camera like the camera node: it accepts, with the newest frame stamp = this
PC's clock now (the urscript backend's clock).
Prints "camera ready", then one JSON line per Settled it sent.
"""

import argparse
import json
import threading
import time

import rclpy
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.node import Node

from softbo_common import interfaces as contract
from softbo_msgs.msg import MotionEvent, Settled, VibrationEnergy
from softbo_msgs.srv import ArmCamera


def _stamp(msg_stamp, ns):
    msg_stamp.sec, msg_stamp.nanosec = divmod(int(ns), 1_000_000_000)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--delay-s', type=float, default=0.1)
    ap.add_argument(
        '--wait-for-driver',
        action='store_true',
        help='print "camera matched" once the driver publishes motion events',
    )
    args = ap.parse_args()
    rclpy.init()
    node = Node(contract.CAMERA_NODE)

    def on_arm(request, response):
        # Like the camera node: armed only once the driver's motion events reach it, so that
        # its ARRIVED can never be missed (the driver asks again when refused).
        response.accepted = node.count_publishers(contract.MOTION_EVENT_TOPIC) > 0
        response.message = '' if response.accepted else 'not subscribed to motion events yet'
        response.frame_rate_hz = 30.0
        _stamp(response.last_frame_stamp, time.time_ns())
        return response

    node.create_service(
        ArmCamera, contract.ARM_CAMERA_SERVICE, on_arm, callback_group=ReentrantCallbackGroup()
    )
    settled = node.create_publisher(
        Settled, contract.SETTLED_TOPIC, contract.SETTLED_QOS.to_rclpy()
    )
    energy = node.create_publisher(
        VibrationEnergy, contract.ENERGY_TOPIC, contract.ENERGY_QOS.to_rclpy()
    )
    started = {}
    frame = [0]

    def answer(trial_id, arrival_ns):
        time.sleep(args.delay_s)
        t_op = (arrival_ns - started.get(trial_id, arrival_ns)) / 1e9
        t_vib = 0.5 + 1.0 / max(t_op, 0.1)
        for i in range(3):
            e = VibrationEnergy(
                trial_id=trial_id,
                energy=50.0 / (i + 1),
                frame_index=frame[0],
                time_since_arrival_s=i / 30.0,
            )
            _stamp(e.header.stamp, arrival_ns + int(i * 1e9 / 30))
            e.header.frame_id = 'camera'
            energy.publish(e)
            frame[0] += 1
        msg = Settled(
            trial_id=trial_id,
            result=Settled.RESULT_SETTLED,
            t_vib_s=t_vib,
            energy=1.0,
            energy_threshold=2.0,
            timed_out=False,
            frames_used=3,
            max_frame_gap_s=1 / 30.0,
        )
        _stamp(msg.stamp, arrival_ns + int(round(t_vib * 1e9)))
        settled.publish(msg)
        print(
            json.dumps({'trial_id': trial_id, 't_op_measured_s': t_op, 't_vib_s': t_vib}),
            flush=True,
        )

    def on_event(msg):
        ns = msg.stamp.sec * 1_000_000_000 + msg.stamp.nanosec
        if msg.phase == MotionEvent.PHASE_STARTED:
            started[msg.trial_id] = ns
        elif msg.phase == MotionEvent.PHASE_ARRIVED:
            threading.Thread(target=answer, args=(msg.trial_id, ns), daemon=True).start()

    node.create_subscription(
        MotionEvent, contract.MOTION_EVENT_TOPIC, on_event, contract.MOTION_EVENT_QOS.to_rclpy()
    )
    print('camera ready', flush=True)
    if args.wait_for_driver:
        # Tests that want to know when the driver is in the graph wait for this line.
        while node.count_publishers(contract.MOTION_EVENT_TOPIC) == 0:
            rclpy.spin_once(node, timeout_sec=0.05)
        print('camera matched', flush=True)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
