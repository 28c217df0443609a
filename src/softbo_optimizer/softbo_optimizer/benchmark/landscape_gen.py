"""Generated landscapes: the test set nbo and the paper's method were NOT tuned on.

    mean(v, a) = t_op(v, a) + t_vib(v, a)       t_op: trapezoid/triangle time of the U path
    t_vib      = T_floor + T_sev x^p            ringing grows with the stop's severity x = v a / max
               - sum_k D_k exp(-d_k^2 / 2)      dips where the stop suits the hand (resonances)
    std(v, a)  = noise_sd_s (constant) or noise_sd_s x t_vib / t_vib(optimum), clipped to 0.5-3x

Kinds (each draws its constants from a seeded generator):
  "random_optimum"  one round dip at a random setting (anywhere on the grid, not only the edge)
  "narrow_valley"   a dip along a line of constant deceleration time v/a, 0.5-1.2 grid steps wide
                    across it (the kind of valley mujoco_world has), plus a weaker round dip
  "near_tie"        two dips far apart (>= half the grid) whose depths differ by 0.05-0.2 s
Noise S.D. at the optimum: drawn from 0.2-1.5 s unless given.

generate(kind, seed) -> Landscape; suite(n, seed) -> [(name, Landscape)], cycling the kinds.
"""

from __future__ import annotations

from typing import List, Optional, Tuple

import numpy as np

from ..core.domain import Domain
from ..core.motion_time import path_time_s
from .landscape import Landscape

KINDS = ('random_optimum', 'narrow_valley', 'near_tie')


def generate(
    kind: str, seed: int, domain: Optional[Domain] = None, noise_sd_s: Optional[float] = None
) -> Landscape:
    if kind not in KINDS:
        raise ValueError(f'kind must be one of {KINDS}, got {kind!r}')
    d = domain or Domain.eq28()
    rng = np.random.default_rng([int(seed), KINDS.index(kind)])
    v, a = d.settings[:, 0], d.settings[:, 1]
    u = d.with_scaling('unit').scaled()  # (N, 2) in [0, 1]
    nv, na = d.shape
    step = np.array([1.0 / max(nv - 1, 1), 1.0 / max(na - 1, 1)])
    x = v * a / np.max(v * a)
    t_op = path_time_s(d)
    t_vib = rng.uniform(1.0, 3.0) + rng.uniform(2.0, 8.0) * x ** rng.uniform(1.0, 3.0)

    def round_dip(centre, depth, width_steps):
        dist2 = np.sum(((u - centre) / (width_steps * step)) ** 2, axis=1)
        return depth * np.exp(-0.5 * dist2)

    if kind == 'random_optimum':
        t_vib = t_vib - round_dip(
            u[rng.integers(d.size)], rng.uniform(1.0, 3.0), rng.uniform(0.8, 2.0)
        )
    elif kind == 'narrow_valley':
        ratio = np.log(v / a)
        centre = rng.uniform(np.quantile(ratio, 0.3), np.quantile(ratio, 0.95))
        spacing = np.median(np.diff(np.unique(np.round(ratio, 6))))
        width = rng.uniform(0.5, 1.2) * max(spacing, 0.05) * 3.0
        t_vib = t_vib - rng.uniform(1.5, 3.5) * np.exp(-0.5 * ((ratio - centre) / width) ** 2)
        t_vib = t_vib - round_dip(u[rng.integers(d.size)], rng.uniform(0.3, 1.0), 1.5)
    else:
        i = int(rng.integers(d.size))
        t_vib = np.maximum(
            t_vib - round_dip(u[i], rng.uniform(1.5, 3.0), rng.uniform(0.8, 1.5)), 0.3
        )
        # A second dip far (>= half the grid) from the best setting so far, its bottom 0.05-0.2 s
        # above that best.
        now = t_op + t_vib
        best = int(np.argmin(now))
        far = np.flatnonzero(np.linalg.norm(u - u[best], axis=1) >= 0.5)
        j = int(far[rng.integers(far.size)])
        dj = now[j] - now[best] + rng.uniform(0.05, 0.2)
        if dj > 0:
            t_vib = t_vib - round_dip(u[j], dj, rng.uniform(0.8, 1.5))
    t_vib = np.maximum(t_vib, 0.3)
    mean = t_op + t_vib
    sd0 = float(rng.uniform(0.2, 1.5)) if noise_sd_s is None else float(noise_sd_s)
    if rng.uniform() < 0.5:
        std = np.full(d.size, sd0)
    else:
        std = sd0 * np.clip(t_vib / t_vib[np.argmin(mean)], 0.5, 3.0)  # grows with the ringing
    return Landscape(d, np.round(mean, 4), np.round(std, 4), source=f'generated:{kind}:{seed}')


def suite(n: int, seed: int = 0, domain: Optional[Domain] = None) -> List[Tuple[str, Landscape]]:
    """n generated landscapes cycling through KINDS, seeds seed, seed + 1, ..."""
    out = []
    for k in range(n):
        kind = KINDS[k % len(KINDS)]
        out.append((f'{kind}_{seed + k}', generate(kind, seed + k, domain)))
    return out
