"""The sequencer's numbers: the return to P_S, the waits and the tolerances of one trial (the
driver's parameters of the same names, docs/driver.md); seconds are wall clock unless said.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class SequencerConfig:
    home_velocity_mm_s: float = 100.0
    home_acceleration_mm_s2: float = 500.0
    home_settle_s: float = 3.0
    settle_wait_timeout_s: float = 30.0  # the camera's settle timeout for the trial (frame stamps)
    settle_grace_s: float = 2.0  # the driver waits timeout + grace (wall clock) for Settled
    motion_timeout_margin_s: float = 10.0
    start_tolerance_mm: float = 5.0
    ready_wait_s: float = 3.0
    require_camera_arm: bool = True
    arm_warmup_s: float = 0.2  # frame-rendering backends hold still this long before arming
    arm_retry_s: float = 2.0  # a refused arm is asked again for this long (wall clock)
    max_clock_offset_s: float = 1.0
    t_op_abs_tolerance_s: float = 0.15
    t_op_rel_tolerance: float = 0.05
