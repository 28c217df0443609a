"""A campaign's result: s_opt, its mean t_cy, and paper eq. 32 at s_opt and flat out."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import List, Optional

NAN = float('nan')
SECONDS_PER_DAY = 60 * 60 * 24


@dataclass
class CampaignResult:
    method: str
    stop_reason: str
    trials: int  # trials run in the whole campaign (this session and earlier)
    successful_trials: int
    best_velocity_mm_s: float = NAN
    best_acceleration_mm_s2: float = NAN
    best_mean_t_cy_s: float = NAN
    best_count: int = 0
    cycles_per_day_at_optimum: float = NAN
    flat_out_velocity_mm_s: float = NAN
    flat_out_acceleration_mm_s2: float = NAN
    flat_out_mean_t_cy_s: Optional[float] = None  # None: never measured in this campaign
    flat_out_count: int = 0
    cycles_per_day_flat_out: Optional[float] = None

    def to_dict(self) -> dict:
        return {
            k: (None if isinstance(v, float) and math.isnan(v) else v)
            for k, v in asdict(self).items()
        }

    def summary_lines(self) -> List[str]:
        lines = [
            f'campaign finished: {self.stop_reason}',
            f'  trials used: {self.trials} ({self.successful_trials} with a cycle time)',
        ]
        if math.isfinite(self.best_mean_t_cy_s):
            lines.append(
                f'  s_opt: v = {self.best_velocity_mm_s:g} mm/s, '
                f'a = {self.best_acceleration_mm_s2:g} mm/s^2, mean t_cy = '
                f'{self.best_mean_t_cy_s:.3f} s over {self.best_count} trials'
            )
            lines.append(
                f'  cycles per day at s_opt (eq. 32): {self.cycles_per_day_at_optimum:,.0f}'
            )
        else:
            lines.append('  s_opt: none (no trial gave a cycle time)')
        flat = (
            f'v = {self.flat_out_velocity_mm_s:g} mm/s, '
            f'a = {self.flat_out_acceleration_mm_s2:g} mm/s^2'
        )
        if self.cycles_per_day_flat_out is not None:
            lines.append(
                f'  cycles per day flat out ({flat}): {self.cycles_per_day_flat_out:,.0f} '
                f'(mean t_cy {self.flat_out_mean_t_cy_s:.3f} s over '
                f'{self.flat_out_count} trials)'
            )
        else:
            lines.append(
                f'  cycles per day flat out ({flat}): unknown (never measured in this campaign)'
            )
        return lines


def cycles_per_day(mean_t_cy_s: float) -> float:
    """Paper eq. 32: N_cy = 86400 s / mean t_cy."""
    return SECONDS_PER_DAY / mean_t_cy_s if mean_t_cy_s > 0 else NAN


def campaign_result(optimizer, method: str, stop_reason: str, trials: int) -> CampaignResult:
    """s_opt, its mean, and eq. 32 at s_opt and at the flat-out setting (max v, max a)."""
    domain = optimizer.domain
    flat_v = float(max(domain.velocities_mm_s))
    flat_a = float(max(domain.accelerations_mm_s2))
    result = CampaignResult(
        method=method,
        stop_reason=stop_reason,
        trials=int(trials),
        successful_trials=int(optimizer.n_told),
        flat_out_velocity_mm_s=flat_v,
        flat_out_acceleration_mm_s2=flat_a,
    )
    best = optimizer.best()
    if best is not None:
        result.best_velocity_mm_s = float(best.setting[0])
        result.best_acceleration_mm_s2 = float(best.setting[1])
        result.best_mean_t_cy_s = float(best.mean_s)
        result.best_count = int(best.count)
        result.cycles_per_day_at_optimum = cycles_per_day(best.mean_s)
    flat = [
        t for s, t in optimizer.observations() if float(s[0]) == flat_v and float(s[1]) == flat_a
    ]
    if flat:
        result.flat_out_count = len(flat)
        result.flat_out_mean_t_cy_s = sum(flat) / len(flat)
        result.cycles_per_day_flat_out = cycles_per_day(result.flat_out_mean_t_cy_s)
    return result
