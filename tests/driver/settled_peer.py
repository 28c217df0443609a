"""Stand-in for the camera in the driver tests: `settled_peer.py --t-vib-s 0.7`.

Serves softbo/arm_camera like the camera node (accepts, newest frame stamp = this PC's clock
now, the urscript backend's clock), unless --arm refuse|silent|none. Subscribes softbo/motion_event; for every ARRIVED(trial_id) it publishes one
Settled(trial_id) with t_vib_s and a stamp = arrival stamp + t_vib_s, as the camera would
(after waiting --delay-s of wall-clock time), and, with --also-other, first a Settled for
another trial id that the driver must ignore. Prints every MotionEvent as one JSON line.
"""

import argparse
import json
import threading
import time

import rclpy
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from softbo_msgs.msg import MotionEvent, Settled
from softbo_msgs.srv import ArmCamera

EVENT_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
SETTLED_QOS = QoSProfile(
    depth=10, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('--t-vib-s', type=float, default=0.7)
    ap.add_argument('--delay-s', type=float, default=0.2)
    ap.add_argument('--also-other', action='store_true')
    ap.add_argument('--timed-out', action='store_true', help='answer timed_out=true instead')
    ap.add_argument('--no-settled', action='store_true', help='arm, but never publish Settled')
    ap.add_argument('--arm', choices=('accept', 'refuse', 'silent', 'none'), default='accept')
    ap.add_argument(
        '--clock-offset-s', type=float, default=0.0, help='added to the frame stamp it reports'
    )
    ap.add_argument('--name', default='settled_peer')
    args = ap.parse_args()
    rclpy.init()
    node = Node(args.name)
    pub = node.create_publisher(Settled, 'softbo/settled', SETTLED_QOS)
    # --arm silent holds its answer until shutdown: a callback asleep for good would keep the
    # executor's worker thread, and with it the process, alive past SIGINT and SIGTERM.
    stopping = threading.Event()

    def on_arm(request, response):
        print(
            json.dumps({'arm': request.trial_id, 'settle_timeout_s': request.settle_timeout_s}),
            flush=True,
        )
        if args.arm == 'silent':
            stopping.wait(3600.0)
        response.accepted = args.arm == 'accept'
        response.message = '' if response.accepted else 'no frames in test'
        response.frame_rate_hz = 30.0
        stamp_ns = time.time_ns() + int(args.clock_offset_s * 1e9)
        response.last_frame_stamp.sec, response.last_frame_stamp.nanosec = divmod(
            stamp_ns, 1_000_000_000
        )
        return response

    if args.arm != 'none':
        from rclpy.callback_groups import ReentrantCallbackGroup

        node.create_service(
            ArmCamera, 'softbo/arm_camera', on_arm, callback_group=ReentrantCallbackGroup()
        )

    def publish(trial_id, arrival_ns):
        time.sleep(args.delay_s)
        if args.also_other:
            pub.publish(Settled(trial_id=trial_id + 1000, t_vib_s=99.0))
        stamp_ns = arrival_ns + int(round(args.t_vib_s * 1e9))
        msg = Settled(
            trial_id=trial_id,
            t_vib_s=float('nan') if args.timed_out else args.t_vib_s,
            result=Settled.RESULT_TIMED_OUT if args.timed_out else Settled.RESULT_SETTLED,
            energy=1.0,
            energy_threshold=2.0,
            timed_out=args.timed_out,
            frames_used=21,
            reason='timeout in test' if args.timed_out else '',
        )
        msg.stamp.sec, msg.stamp.nanosec = divmod(stamp_ns, 1_000_000_000)
        pub.publish(msg)

    def on_event(msg):
        stamp = msg.stamp.sec + msg.stamp.nanosec * 1e-9
        print(
            json.dumps(
                {'trial_id': msg.trial_id, 'phase': msg.phase, 'stamp': stamp, 'reason': msg.reason}
            ),
            flush=True,
        )
        if msg.phase == MotionEvent.PHASE_ARRIVED and not args.no_settled:
            arrival_ns = msg.stamp.sec * 1_000_000_000 + msg.stamp.nanosec
            threading.Thread(target=publish, args=(msg.trial_id, arrival_ns), daemon=True).start()

    node.create_subscription(MotionEvent, 'softbo/motion_event', on_event, EVENT_QOS)
    try:
        # Ready once the driver's MotionEvent publisher is known, so no ARRIVED is missed.
        deadline = time.monotonic() + 30.0
        while node.count_publishers('softbo/motion_event') == 0 and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.05)
        for _ in range(10):
            rclpy.spin_once(node, timeout_sec=0.02)
        print('peer ready', flush=True)
        from rclpy.executors import MultiThreadedExecutor

        executor = MultiThreadedExecutor(num_threads=3)
        executor.add_node(node)
        executor.spin()
    except KeyboardInterrupt:
        pass
    finally:
        stopping.set()
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
