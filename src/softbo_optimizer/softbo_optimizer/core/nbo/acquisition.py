"""nbo's choice of the next setting: a space-filling start, then the knowledge gradient.

Knowledge gradient (KG, Frazier et al.): the expected drop of the recommended posterior mean
that one more trial at x buys,
    KG(x) = min_{j in T} mu_j - E_Z[ min_{j in T + {x}} (mu_j + sigma~_j(x) Z) ],
    sigma~_j(x) = Sigma_jx / sqrt(Sigma_xx + sigma_n^2),  Z ~ N(0, 1),
where T is the set of tried settings (the recommendation is always one of them). KG values a
repeat of a promising setting as much as a new one when the noise is what hides the answer,
which is the situation on a soft-hand cell (trial S.D. comparable to the gaps between the best
settings). E_Z is a fixed Gauss-Hermite rule: no random numbers, the same answer every time.
"""

from __future__ import annotations

import numpy as np

from ..acquisition import argmin_random_ties

_Z, _W = np.polynomial.hermite_e.hermegauss(20)
_W = _W / _W.sum()


def knowledge_gradient(
    mean: np.ndarray, cov: np.ndarray, noise_var: float, tried: np.ndarray, candidates: np.ndarray
) -> np.ndarray:
    """KG(x) for every candidate index (same order); mean/cov of f over the whole grid."""
    mean = np.asarray(mean, dtype=float)
    tried = np.asarray(tried, dtype=bool)
    cand = np.asarray(candidates, dtype=int)
    base = float(mean[tried].min()) if tried.any() else float(mean.min())
    denom = np.sqrt(np.clip(np.diag(cov)[cand], 0.0, None) + noise_var)
    t_idx = np.flatnonzero(tried)
    sig_t = cov[np.ix_(cand, t_idx)] / denom[:, None]  # (C, T)
    sig_x = cov[cand, cand] / denom  # (C,)
    # Only the tried settings and x itself can be recommended afterwards: the inner min runs
    # over those |T| + 1 lines, not over the whole grid.
    after = (mean[t_idx][None, None, :] + sig_t[:, None, :] * _Z[None, :, None]).min(axis=2)
    own = mean[cand][:, None] + sig_x[:, None] * _Z[None, :]
    after = np.minimum(after, own) if t_idx.size else own
    return base - after @ _W


def knowledge_gradient_star(mean, cov, noise_var, tried, candidates, repeats=(1, 3, 9)):
    """KG* (Frazier and Powell 2010): max over r of KG of r trials at x, per trial.

    Under heavy noise one trial can rarely change the answer, so plain KG undervalues settings
    that a few trials would settle; the value per trial of r trials does not have that blind spot.
    """
    per_trial = [
        knowledge_gradient(mean, cov, noise_var / r, tried, candidates) / r for r in repeats
    ]
    return np.max(per_trial, axis=0)


def maximin_next(
    x: np.ndarray, tried: np.ndarray, allowed: np.ndarray, rng: np.random.Generator
) -> int:
    """The allowed setting farthest (in GP inputs) from every tried one; ties broken by rng."""
    allowed_idx = np.flatnonzero(allowed)
    if not tried.any():
        return int(allowed_idx[rng.integers(allowed_idx.size)])
    d2 = np.sum((x[:, None, :] - x[None, tried, :]) ** 2, axis=-1).min(axis=1)
    return argmin_random_ties(-d2, rng, allowed)
