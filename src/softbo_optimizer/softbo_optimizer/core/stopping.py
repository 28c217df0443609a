"""Termination rules.

- Proposed (eq. 25, Fig. 7 lines 4-9): stop as soon as some setting has been investigated
  m_th times, |J(s)| = m_th. The optimum is then s_opt = argmax |J(s)| (eq. 26 read as argmax,
  see docs/optimizer.md), ties broken by the lower mean of J(s).
- BA (section VI.B.2): stop when the acquisition picks a setting that was already investigated.
"""

from __future__ import annotations

import numpy as np


def reached_m_th(counts: np.ndarray, m_th: int) -> bool:
    """Eq. 25: some |J(s)| has reached m_th."""
    return bool(np.max(counts) >= m_th) if counts.size else False


def picked_repeat(counts: np.ndarray, index: int) -> bool:
    """BA's rule: the next setting has been investigated before."""
    return bool(counts[index] > 0)


def most_investigated(counts: np.ndarray, sums: np.ndarray) -> int:
    """s_opt = argmax |J(s)|, ties broken by the lower mean (eq. 26-27); -1 with no data."""
    if not np.any(counts > 0):
        return -1
    means = np.where(counts > 0, sums / np.maximum(counts, 1), np.inf)
    top = np.flatnonzero(counts == counts.max())
    return int(top[np.argmin(means[top])])
