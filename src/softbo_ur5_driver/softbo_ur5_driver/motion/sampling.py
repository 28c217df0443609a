"""Vectorised position/velocity/acceleration of a stop-at-corner Trajectory at many times.

The same piecewise formulas as profile.SegmentProfile.distance/speed/acceleration, evaluated
for arrays of times at once (a 960 Hz simulation or a 500 Hz setpoint table needs thousands).
mm, mm/s, mm/s^2, s.
"""

from __future__ import annotations

from typing import Tuple

import numpy as np


def sample_plain(trajectory, t_s) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(positions (n, 3) mm, velocities mm/s, accelerations mm/s^2) of a geometry.Trajectory."""
    t = np.asarray(t_s, dtype=float).reshape(-1)
    pos = np.repeat(trajectory.points_mm[:1], len(t), axis=0).astype(float)
    vel = np.zeros((len(t), 3))
    acc = np.zeros((len(t), 3))
    for seg, t0 in zip(trajectory.segments, trajectory.start_times_s, strict=False):
        p = seg.profile
        v, a, d = p.v_peak, p.accel, p.decel
        t1, t2, T = p.t_accel, p.t_accel + p.t_cruise, p.duration
        tau = t - t0
        dist = np.where(
            tau < t1,
            0.5 * a * tau**2,
            np.where(
                tau < t2, 0.5 * a * t1**2 + v * (tau - t1), p.length - 0.5 * d * (T - tau) ** 2
            ),
        )
        speed = np.where(tau < t1, a * tau, np.where(tau < t2, v, d * (T - tau)))
        accel = np.where(tau < t1, a, np.where(tau < t2, 0.0, -d))
        inside = (tau > 0.0) & (tau < T)
        after = tau >= T
        pos[inside] = seg.start_mm + np.outer(dist[inside], seg.direction)
        vel[inside] = np.outer(speed[inside], seg.direction)
        acc[inside] = np.outer(accel[inside], seg.direction)
        pos[after] = seg.end_mm
    pos[t <= 0.0] = trajectory.points_mm[0]
    still = (t <= 0.0) | (t >= trajectory.t_op_s)
    vel[still] = 0.0
    acc[still] = 0.0
    return pos, vel, acc
