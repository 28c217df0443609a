"""A tiny ROS 2 peer for the cross-process DDS tests: `dds_peer.py ROLE`.

ROLE is one of: publish (VibrationEnergy on softbo/energy until killed), listen (prints the
first VibrationEnergy it receives as JSON, then exits), serve (a RunTrial service that
answers t_cy = t_op + t_vib with made-up but checkable numbers), call (calls it once and
prints the response as JSON).
"""

import json
import sys
import time

import rclpy
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy

from softbo_msgs.msg import VibrationEnergy
from softbo_msgs.srv import RunTrial
from softbo_optimizer.node.trial_client import ANSWER_ROUTE_S

QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)


def main(role: str) -> int:
    rclpy.init()
    node = Node(f'dds_peer_{role}')
    result = {}
    try:
        if role == 'publish':
            pub = node.create_publisher(VibrationEnergy, 'softbo/energy', QOS)
            count = [0]

            def tick():
                msg = VibrationEnergy(trial_id=7, energy=123.5, frame_index=count[0])
                msg.header.stamp.sec = 10
                msg.header.frame_id = 'camera'
                pub.publish(msg)
                count[0] += 1

            node.create_timer(0.05, tick)
            print('publishing', flush=True)
            rclpy.spin(node)
        elif role == 'listen':

            def on_msg(msg):
                result.update(
                    trial_id=msg.trial_id,
                    energy=msg.energy,
                    frame_id=msg.header.frame_id,
                    stamp_sec=msg.header.stamp.sec,
                )

            node.create_subscription(VibrationEnergy, 'softbo/energy', on_msg, QOS)
            print('listening', flush=True)
            while rclpy.ok() and not result:
                rclpy.spin_once(node, timeout_sec=0.1)
            print(json.dumps(result), flush=True)
        elif role == 'serve':

            def handle(req, resp):
                resp.success = True
                resp.t_op_s = req.velocity_mm_s / 1000.0
                resp.t_vib_s = req.acceleration_mm_s2 / 1000.0
                resp.t_cy_s = resp.t_op_s + resp.t_vib_s
                resp.message = f'trial {req.trial_id}'
                return resp

            node.create_service(RunTrial, 'softbo/run_trial', handle)
            print('serving', flush=True)
            rclpy.spin(node)
        elif role == 'call':
            client = node.create_client(RunTrial, 'softbo/run_trial')
            if not client.wait_for_service(timeout_sec=20.0):
                print(json.dumps({'error': 'no service'}), flush=True)
                return 1
            time.sleep(ANSWER_ROUTE_S)  # why: softbo_optimizer/node/trial_client.py
            future = client.call_async(
                RunTrial.Request(trial_id=3, velocity_mm_s=900.0, acceleration_mm_s2=2300.0)
            )
            rclpy.spin_until_future_complete(node, future, timeout_sec=20.0)
            r = future.result()
            print(
                json.dumps({'success': r.success, 't_cy_s': r.t_cy_s, 'message': r.message}),
                flush=True,
            )
        else:
            print(f'unknown role {role!r}', file=sys.stderr)
            return 2
    except KeyboardInterrupt:
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv[1]))
