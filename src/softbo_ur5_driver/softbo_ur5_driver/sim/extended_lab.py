"""The simulated lab as the extended search's trial runner: one request (softbo_optimizer's
extended.search dict) -> t_cy and the camera's ringing estimate of that trial.

It runs the driver's Sequencer over the in-thread simulated arm (offline_lab.py), exactly as
run_setting does: the k-th trial (k = 0, 1, ...) has the hand Generator([seed, k]), as the
k-th trial of a driver started with that seed. The ringing estimate comes from the E_t the
camera computed for the settle detection (softbo_camera.ringing), with E_th as the floor.
"""

from __future__ import annotations

import math
from typing import Optional, Tuple

from softbo_common.status import RunTrialStatus

from ..motion.spec import MotionSpec
from .camera_defaults import scaled_threshold
from .hand import Variations
from .offline_lab import offline_lab
from .repeat import CAMPAIGN_DEBOUNCE_FRAMES, CAMPAIGN_SETTLE_TIMEOUT_S
from .trial import FrameClock
from .world import World


def request_motion(request: dict) -> MotionSpec:
    v, a = request['velocity_mm_s'], request['acceleration_mm_s2']
    shapers = request.get('shapers') or []
    return MotionSpec.with_shapers(v, a, *shapers) if shapers else MotionSpec.plain(v, a)


class SimLab:
    def __init__(self, seed: int, width_px: int = 160, height_px: int = 90):
        self.world = World(width_px=width_px, height_px=height_px)
        self.clock = FrameClock(self.world)
        self.threshold = scaled_threshold(width_px, height_px)
        self.sequencer, self.camera = offline_lab(
            self.world,
            self.clock,
            seed,
            self.threshold,
            CAMPAIGN_SETTLE_TIMEOUT_S,
            Variations(),
            debounce_frames=CAMPAIGN_DEBOUNCE_FRAMES,
        )
        self.count = 0

    def run(self, request: dict) -> Tuple[Optional[float], dict, object]:
        """(t_cy_s or None, ringing estimate dict, the RunTrialAnswer) of one trial."""
        from softbo_camera.ringing import estimate_ringing

        motion = request_motion(request)
        self.count += 1
        out = self.sequencer.run(
            self.count, motion.velocity_mm_s, motion.acceleration_mm_s2, motion
        )
        ringing = {'ok': False, 'reason': 'no settle'}
        if out.status == RunTrialStatus.OK:
            stamps = [s for s, _ in self.camera.energies]
            energies = [e for _, e in self.camera.energies]
            ringing = estimate_ringing(stamps, energies, None, floor=self.threshold).as_dict()
        t_cy = out.t_cy_s if out.status == RunTrialStatus.OK and math.isfinite(out.t_cy_s) else None
        if out.status == RunTrialStatus.SETTLE_TIMEOUT:
            t_cy = out.t_op_s + CAMPAIGN_SETTLE_TIMEOUT_S  # censored, as the landscape counts it
        return t_cy, ringing, out

    def close(self) -> None:
        self.world.close()
