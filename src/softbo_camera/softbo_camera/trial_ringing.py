"""Each armed trial's E_t series, kept until its Settled, and the ringing estimated from it.

The camera node publishes the estimate in Settled (ringing_frequency_hz, ringing_damping_ratio):
ringing.py's frequency and damping of the dominant swing mode from the E_t samples of the trial
(the frames from the arrival to the settling one), with E_th as the floor of the damping fit.
Only a settled trial gets one, and only when ringing.py calls it trustworthy (`ok`); otherwise
both numbers are NaN. Plain Python, no rclpy.
"""

from __future__ import annotations

import math
from typing import Dict, List, Tuple

from .ringing import estimate_ringing
from .settle_result import SETTLED, EnergySample, SettleResult

MAX_TRIALS_KEPT = 4  # a trial that never ends (aborted without a Settled) is dropped after these


class TrialRinging:
    """E_t samples by trial id; `estimate(result)` -> (frequency Hz, damping ratio) or NaNs."""

    def __init__(self):
        self._samples: Dict[int, List[Tuple[float, float]]] = {}

    def add(self, sample: EnergySample) -> None:
        series = self._samples.get(sample.trial_id)
        if series is None:
            while len(self._samples) >= MAX_TRIALS_KEPT:
                self._samples.pop(next(iter(self._samples)))
            series = self._samples[sample.trial_id] = []
        series.append((float(sample.stamp_s), float(sample.energy)))

    def estimate(self, result: SettleResult) -> Tuple[float, float]:
        """The trial's estimate (and its samples forgotten); NaNs unless settled and ok."""
        series = self._samples.pop(result.trial_id, [])
        if result.outcome != SETTLED or not series:
            return math.nan, math.nan
        arrival = result.arrival_s if math.isfinite(result.arrival_s) else None
        est = estimate_ringing(
            [s for s, _ in series], [e for _, e in series], arrival, floor=result.threshold
        )
        if not est.ok:
            return math.nan, math.nan
        return float(est.frequency_hz), float(est.damping_ratio)
