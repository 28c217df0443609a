"""Acquisition for the proposed method and BA (paper eq. 21-24, 30).

    l_n(s)   = mu_n(s) - theta(n) sigma_n(s)                               (21)
    s_{n+1}  = argmin_s l_n(s)                                             (22)
    theta(n) = delta beta sqrt(log n / n),  delta = 1 if n < tau_th else 0  (23)
    tau_th ~ U(0, tau)

tau_th: eq. 23 draws tau_th ~ U(0, tau) at every search (default, tau_mode="random");
Fig. 7 also lists "tau_th = 80", which we read as a typo for the fixed alternative:
tau_mode="fixed" uses tau_th = tau_th_fixed (80) every time, so delta = 1 exactly for n < 80.
n is the number of trials so far (the n of mu_n), natural log. theta(1) = 0 since log 1 = 0.
"""

from __future__ import annotations

import math
from typing import Optional, Tuple

import numpy as np

TAU_MODES = ('random', 'fixed')


def theta(n: int, beta: float, delta: int = 1) -> float:
    """theta(n) = delta * beta * sqrt(log n / n) for n >= 1 (eq. 23, eq. 30 with delta = 1)."""
    if n < 1:
        raise ValueError(f'theta(n) needs n >= 1, got {n}')
    return float(delta) * beta * math.sqrt(math.log(n) / n)


def draw_delta(
    n: int,
    rng: np.random.Generator,
    tau: float = 100.0,
    tau_mode: str = 'random',
    tau_th_fixed: float = 80.0,
) -> Tuple[int, float]:
    """delta of eq. 23 and the tau_th it was compared with. Draws from rng only in random mode."""
    if tau_mode == 'random':
        tau_th = float(rng.uniform(0.0, tau))
    elif tau_mode == 'fixed':
        tau_th = float(tau_th_fixed)
    else:
        raise ValueError(f'tau_mode must be one of {TAU_MODES}, got {tau_mode!r}')
    return (1 if n < tau_th else 0), tau_th


def lcb(mean: np.ndarray, std: np.ndarray, theta_value: float) -> np.ndarray:
    """l_n(s) of eq. 21 (eq. 24 when theta = 0)."""
    return mean - theta_value * std


def argmin_random_ties(
    values: np.ndarray,
    rng: np.random.Generator,
    allowed: Optional[np.ndarray] = None,
    rtol: float = 1e-12,
) -> int:
    """Index of the smallest value; exact ties (to round-off) broken by rng, not by grid order.

    allowed: boolean mask of candidates (settings not excluded after repeated failures).
    Draws from rng only when there is more than one tied candidate.
    """
    values = np.asarray(values, dtype=float)
    if allowed is None:
        allowed = np.ones(values.shape, dtype=bool)
    if not np.any(allowed):
        raise ValueError('no allowed setting left to choose from')
    masked = np.where(allowed, values, np.inf)
    best = masked.min()
    tol = rtol * max(1.0, abs(best))
    ties = np.flatnonzero(masked <= best + tol)
    if ties.size == 1:
        return int(ties[0])
    return int(ties[rng.integers(ties.size)])
