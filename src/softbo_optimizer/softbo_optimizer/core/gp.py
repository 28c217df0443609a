"""The Gaussian-process model of the cycle time over the grid S (paper eq. 17-19).

    mu_n(s)      = k_n(s) (K_n + I sigma_w^2)^-1 J_n                      (17)
    sigma_n^2(s) = k(s, s) - k_n(s) (K_n + I sigma_w^2)^-1 k_n(s)^T        (18)
    k(s_i, s_j)  = exp(-||s_i - s_j|| / (2 gamma^2))                        (19)

Decisions on the paper's errata and silences (docs/optimizer.md), each with the alternative as
an option:
- kernel_form="paper" (default): eq. 19 literally, the distance ||d|| (not squared): an
  exponential (Matern-1/2) kernel of length 2 gamma^2. kernel_form="squared" uses ||d||^2,
  the usual squared-exponential kernel.
- The distance is taken in the domain's scaled coordinates (Domain.scaled(), default: each
  axis to [0, 1]); the paper does not say how it scaled them.
- prior_mean="zero" (default): eq. 17 literally has no mean term, so far from the data
  mu_n falls towards 0 s. prior_mean="data_mean" subtracts the mean of J_n first and adds it
  back (the usual normalisation); documented in docs/optimizer.md with its effect.

Because every observation lies on a grid point, repeated trials of one setting are merged
exactly: c observations with mean y and noise sigma_w^2 are the same evidence as one
observation y with noise sigma_w^2 / c. The linear system is then (unique settings)^2, at most
|S|, and the kernel over S is computed once.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import cho_factor, cho_solve, solve_triangular

KERNEL_FORMS = ('paper', 'squared')
PRIOR_MEANS = ('zero', 'data_mean')


def kernel(xa: np.ndarray, xb: np.ndarray, gamma: float, kernel_form: str = 'paper') -> np.ndarray:
    """k(x_i, x_j) of eq. 19 between the rows of xa (n, d) and xb (m, d)."""
    if kernel_form not in KERNEL_FORMS:
        raise ValueError(f'kernel_form must be one of {KERNEL_FORMS}, got {kernel_form!r}')
    d2 = np.sum((xa[:, None, :] - xb[None, :, :]) ** 2, axis=-1)
    r = np.sqrt(d2) if kernel_form == 'paper' else d2
    return np.exp(-r / (2.0 * gamma**2))


class GridGP:
    """GP posterior over every point of a fixed grid, from per-point counts and sums of J."""

    def __init__(
        self,
        x_scaled: np.ndarray,
        gamma: float = 0.7,
        noise_var: float = 0.1,
        kernel_form: str = 'paper',
        prior_mean: str = 'zero',
    ):
        if not (np.isfinite(gamma) and gamma > 0):
            raise ValueError(f'gamma must be > 0, got {gamma}')
        if not (np.isfinite(noise_var) and noise_var > 0):
            raise ValueError(f'noise_var (sigma_w^2) must be > 0, got {noise_var}')
        if prior_mean not in PRIOR_MEANS:
            raise ValueError(f'prior_mean must be one of {PRIOR_MEANS}, got {prior_mean!r}')
        self.x = np.asarray(x_scaled, dtype=float)
        self.gamma, self.noise_var = float(gamma), float(noise_var)
        self.kernel_form, self.prior_mean = kernel_form, prior_mean
        self.K = kernel(self.x, self.x, self.gamma, kernel_form)  # (N, N), k(s, s) = 1

    def posterior(self, counts: np.ndarray, sums: np.ndarray):
        """Posterior mean and standard deviation (s) at every grid point.

        counts[i] = |J(s_i)|, sums[i] = sum of J over J(s_i). With no data: the prior.
        """
        n_points = self.x.shape[0]
        obs = np.flatnonzero(counts > 0)
        if obs.size == 0:
            return np.zeros(n_points), np.ones(n_points)
        c = counts[obs].astype(float)
        ybar = sums[obs] / c
        offset = float(np.sum(sums[obs]) / np.sum(c)) if self.prior_mean == 'data_mean' else 0.0
        a = self.K[np.ix_(obs, obs)].copy()
        a[np.diag_indices_from(a)] += self.noise_var / c
        chol = cho_factor(a, lower=True, check_finite=False)
        alpha = cho_solve(chol, ybar - offset, check_finite=False)
        ks = self.K[obs]  # (m, N): k_n(s)^T for every s
        mean = offset + alpha @ ks
        v = solve_triangular(chol[0], ks, lower=True, check_finite=False)
        var = 1.0 - np.einsum('ij,ij->j', v, v)
        return mean, np.sqrt(np.clip(var, 0.0, None))


def dense_posterior(
    x_obs: np.ndarray,
    y: np.ndarray,
    x_query: np.ndarray,
    gamma: float,
    noise_var: float,
    kernel_form: str = 'paper',
):
    """Eq. 17-18 computed literally with one row per observation (reference for tests)."""
    kn = kernel(x_query, x_obs, gamma, kernel_form)
    big = kernel(x_obs, x_obs, gamma, kernel_form) + noise_var * np.eye(len(y))
    inv = np.linalg.inv(big)
    mean = kn @ inv @ y
    var = 1.0 - np.einsum('ij,jk,ik->i', kn, inv, kn)
    return mean, var
