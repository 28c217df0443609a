#!/usr/bin/env python3
"""How well the urscript backend measures t_op: computed vs measured against the fake controller.

Runs the U-path (default geometry, or --short) for a spread of eq. 28 settings through the
real urscript backend and a fake controller on 127.0.0.1, and prints, per setting and in
total, t_op computed (exact profile), t_op measured (arrival minus start stamps) and the
difference. The fake plays programs out with the same profile, so the difference is the
latency and jitter of the link and of the threads (on a real robot add the controller's own
deviation from the ideal profile). Usage: . scripts/env.sh && python scripts/ur5_fake_timing.py
"""
import argparse
import logging
import socket
import statistics
import sys
import time

from softbo_ur5_driver.fake_controller import FakeController
from softbo_ur5_driver.geometry import UPath
from softbo_ur5_driver.urscript_backend import URScriptBackend
from softbo_ur5_driver.validation import Limits, home_trajectory, validate_request


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--short", action="store_true", help="d1 = 20 mm, d2 = 50 mm (quick)")
    ap.add_argument("--settings", type=int, default=6, help="how many (v, a) settings, spread over eq. 28")
    args = ap.parse_args()
    path = UPath(d1_mm=20.0, d2_mm=50.0) if args.short else UPath()
    fake = FakeController(secondary_port=0, control_port=0, tcp_mm=path.p_s_mm, log=lambda m: None).start()
    params = {"robot_host": "127.0.0.1", "secondary_port": fake.secondary_port, "pc_host": "127.0.0.1",
              "callback_bind_host": "127.0.0.1", "callback_port": _free_port(),
              "tool_rotvec_rad": list(path.rotvec_rad), "path": path}
    backend = URScriptBackend(params, None, logging.getLogger("timing"))
    try:
        deadline = time.monotonic() + 10
        while not backend.status().ready:
            if time.monotonic() > deadline:
                print(f"backend not ready: {backend.status().reason}", file=sys.stderr)
                return 1
            time.sleep(0.05)
        limits = Limits()
        home = home_trajectory(path, 900.0, 3700.0, limits)
        grid = [(v, a) for v in (100.0, 500.0, 900.0) for a in (1500.0, 3700.0)][: args.settings]
        errors = []
        print(f"{'v mm/s':>7} {'a mm/s^2':>9} {'t_op s':>9} {'measured s':>11} {'diff ms':>8}")
        for i, (v, a) in enumerate(grid, 1):
            traj = validate_request(i, v, a, path, limits)
            st = backend.run_motion(traj, i, None, None, traj.t_op_s + 5.0)
            measured = st.arrived_s - st.started_s
            errors.append(measured - traj.t_op_s)
            print(f"{v:7.0f} {a:9.0f} {traj.t_op_s:9.4f} {measured:11.4f} {1e3 * errors[-1]:8.2f}")
            backend.go_home(home, home.t_op_s + 5.0)
        print(f"measured - computed: mean {1e3 * statistics.mean(errors):.2f} ms, "
              f"max |.| {1e3 * max(abs(e) for e in errors):.2f} ms over {len(errors)} settings")
    finally:
        backend.close()
        fake.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
