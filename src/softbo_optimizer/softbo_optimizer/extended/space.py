"""The optimize node's two motion spaces: which optimiser a campaign runs, its options, how it
is rebuilt from a bag, and its result (plain Python).

- `grid` (default): the paper's (v, a) grid, searched by `method` (core/methods.py); exactly the
  campaign softbo always ran.
- `extended`: probe, screen, search and replicate over (v, a) x input shapers
  (extended/search.py, through campaign_search.py); `method` searches its (v, a) stage, and
  `options.*` are its own numbers (probe_trials, screen_trials, budget, min_repeats).
"""

from __future__ import annotations

import json
import math
from typing import List, Tuple

from softbo_common.motion_file import motion_label

from ..campaign.result import campaign_result, cycles_per_day
from ..core.methods import default_options, load_optimizer, make_optimizer
from .campaign_search import OPTIONS, SPACE, ExtendedCampaignOptimizer

GRID = 'grid'
SPACES = (GRID, SPACE)


def space_options(space: str, method: str) -> dict:
    """The options.* a campaign of this space and method takes, with their defaults."""
    return dict(OPTIONS) if space == SPACE else default_options(method)


def make_campaign_optimizer(space: str, method: str, domain, seed, options: dict):
    """A fresh optimiser for the campaign; ValueError says what is wrong."""
    if space == SPACE:
        make_optimizer(method, domain, seed=seed)  # the search stage's method must exist
        return ExtendedCampaignOptimizer(domain, seed, method, **options)
    if space != GRID:
        raise ValueError(f'unknown space {space!r}; allowed: {", ".join(SPACES)}')
    return make_optimizer(method, domain, seed=seed, **options)


def load_campaign_optimizer(state: dict):
    """Rebuild from a recorded state (either space); the next ask() is the original's."""
    if isinstance(state, dict) and state.get('space') == SPACE:
        return ExtendedCampaignOptimizer.from_state(state)
    return load_optimizer(state)


def space_of_state(state: dict) -> str:
    return SPACE if isinstance(state, dict) and state.get('space') == SPACE else GRID


def result_of(optimizer, method: str, stop_reason: str, trials: int) -> Tuple[dict, List[str]]:
    """(result.json's fields, the summary lines printed at the end) of either space."""
    if not isinstance(optimizer, ExtendedCampaignOptimizer):
        result = campaign_result(optimizer, method, stop_reason, trials=trials)
        return result.to_dict(), result.summary_lines()
    r = optimizer.result()
    mean = r['best_mean_t_cy_s']
    data = {
        **r,
        'stop_reason': stop_reason,
        'trials': int(trials),
        'successful_trials': optimizer.n_told,
        'cycles_per_day_at_optimum': cycles_per_day(mean) if mean else None,
    }
    lines = [
        f'campaign finished: {stop_reason}',
        f'  trials used: {trials} ({optimizer.n_told} with a cycle time)',
    ]
    if r['motion'] is not None and mean is not None and math.isfinite(mean):
        lines += [
            f'  chosen motion: {motion_label_of(r["motion"])} at v = '
            f'{r["best_velocity_mm_s"]:g} mm/s, a = {r["best_acceleration_mm_s2"]:g} mm/s^2',
            f'  mean t_cy = {mean:.3f} s over {r["best_count"]} trials of it',
            f'  cycles per day with it (eq. 32): {data["cycles_per_day_at_optimum"]:,.0f}',
        ]
    else:
        lines.append('  chosen motion: none (no trial gave a cycle time)')
    sw = r['swing_estimate']
    lines.append(
        '  swing estimate (camera, probe): '
        + (f'{sw["frequency_hz"]:.3f} Hz, zeta {sw["damping_ratio"]:.4f}' if sw else 'none')
    )
    screen = r['screen_mean_t_cy_s']
    if screen:
        lines.append(
            '  screen (mean t_cy): ' + ', '.join(f'{k} {v:.2f} s' for k, v in screen.items())
        )
    return data, lines


def motion_label_of(motion: dict) -> str:
    return motion_label(json.dumps(motion))
