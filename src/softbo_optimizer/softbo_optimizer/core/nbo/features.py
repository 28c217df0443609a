"""GP inputs for nbo: velocity, acceleration and the deceleration time v/a, each scaled to [0, 1].

Why v/a: the ringing of a soft hand depends on how the stop is timed, and the stop lasts v/a
seconds. Valleys of low cycle time therefore run along lines of constant v/a, diagonal in
(v, a). A stationary kernel on (v, a) alone must pick one length for both axes and either blurs
such a valley away or over-fits everywhere; with v/a as a third input, automatic relevance
determination (one length per input) can give the valley its own, short length across v/a.
"""

from __future__ import annotations

import numpy as np

from ..domain import Domain

FEATURE_NAMES = ('velocity', 'acceleration', 'decel_time_v_over_a')


def _unit(x: np.ndarray) -> np.ndarray:
    span = float(x.max() - x.min())
    return np.zeros_like(x) if span == 0 else (x - x.min()) / span


def features(domain: Domain, use_v_over_a: bool = True) -> np.ndarray:
    """(N, 2 or 3) inputs of every setting of the grid, velocity-major like Domain.settings.

    v/a enters as log(v/a) so equal ratios of deceleration time are equally far apart.
    """
    s = domain.settings
    cols = [_unit(s[:, 0]), _unit(s[:, 1])]
    if use_v_over_a:
        cols.append(_unit(np.log(s[:, 0] / s[:, 1])))
    return np.column_stack(cols)
