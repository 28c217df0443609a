"""nbo's model: a GP on log t_cy over the grid, hyperparameters fitted by MAP.

    y = log t_cy = g(x) + h(x) + e,  g ~ GP(m, s^2 Matern52_ARD(x, x'; l_1..l_d)),
    h(x) ~ N(0, tau^2) independently per setting,  e ~ N(0, sigma_n^2) per trial

- h is what makes it robust to narrow valleys: a setting may differ from what its neighbours
  suggest by an amount of its own (a resonance one grid step wide), learned only by measuring
  that setting. Without h a smooth kernel pulls a sharp minimum up to its neighbours' level
  and the acquisition measures the neighbours instead of the minimum.

- log t_cy: cycle times are positive and spread 3-17 s; their noise grows with the ringing
  time, so on the log scale one noise level (a relative noise) fits most of the grid.
- The prior mean m is a hyperparameter (not 0 s): an untried setting is believed to be about
  as good as the average tried one, not infinitely fast.
- Optional linear trend (theta gets one more entry, the trend variance): slopes in every input
  ~ N(0, trend_var), integrated out, so the kernel gains trend_var (x - 0.5).(x' - 0.5). Why:
  on every landscape here the cycle time has a large smooth part that falls with velocity (a
  shorter move); a constant mean forgets it between trials, a trend carries it to untried edges.
- Optional known part of the prior mean (`offset`, one value per grid point): nbo passes the U
  path's motion time t_op(v, a), which the driver computes exactly, so the GP only has to learn
  the ringing time. Unlike the linear trend it says nothing about how the ringing grows with
  speed, so it does not pull trials toward the fast edge when the optimum is in the middle.
- The noise is learned from the data. Trials of one setting are merged exactly: c trials with
  mean ybar are one observation ybar with noise sigma_n^2/c, plus the within-setting scatter
  SS = sum (y - ybar)^2, which is what pins sigma_n down:
      log p(y) = log N(ybar | m, K + sigma_n^2 diag(1/c)) - R/2 log(2 pi sigma_n^2) - SS/(2 sigma_n^2)
  (R = sum (c - 1), up to a constant).
- MAP: weak log-normal priors on the lengths, s^2 and sigma_n^2 keep the fit sane with few
  trials; L-BFGS-B with the analytic gradient, started from the previous fit and from the
  prior's centre (the better one wins).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional, Sequence

import numpy as np
from scipy.linalg import cho_factor, cho_solve, solve_triangular
from scipy.optimize import minimize

SQRT5 = np.sqrt(5.0)
#: (centre, S.D.) of the log-normal priors: lengths on the [0, 1] inputs, signal and noise
#: variance on the log t_cy scale (noise S.D. 0.1 = 10 % of t_cy; 0.2-1.5 s on 3-17 s is 2-40 %).
PRIOR_LOG_LENGTH = (np.log(0.25), 0.5)
PRIOR_LOG_SIGNAL_VAR = (np.log(0.3 ** 2), 1.5)
PRIOR_LOG_NOISE_VAR = (np.log(0.1 ** 2), 1.5)
#: Per-setting effect variance tau^2 (see the module docstring): small a priori.
PRIOR_SETTING_SD = 0.03
PRIOR_LOG_SETTING_VAR = (np.log(PRIOR_SETTING_SD ** 2), 1.5)
#: Linear-trend variance (option linear_trend): slope S.D. per unit input, relative scale.
PRIOR_LOG_TREND_VAR = (np.log(0.2 ** 2), 1.5)
LOG_LENGTH_BOUNDS = (np.log(0.05), np.log(0.6))
LOG_VAR_BOUNDS = (np.log(1e-6), np.log(10.0))
TRANSFORMS = ("log", "relative")


def linear_kernel(xa: np.ndarray, xb: np.ndarray, trend_var: float) -> np.ndarray:
    """Bayesian linear trend through the middle of the [0, 1] inputs (slopes ~ N(0, trend_var))."""
    return trend_var * (xa - 0.5) @ (xb - 0.5).T


def has_trend(theta: np.ndarray, dim: int) -> bool:
    return len(theta) == dim + 5


def matern52(xa: np.ndarray, xb: np.ndarray, lengths: np.ndarray, signal_var: float) -> np.ndarray:
    d = (xa[:, None, :] - xb[None, :, :]) / lengths
    r = np.sqrt(np.sum(d * d, axis=-1))
    return signal_var * (1.0 + SQRT5 * r + 5.0 / 3.0 * r * r) * np.exp(-SQRT5 * r)


@dataclass
class Data:
    """Trials grouped by setting: index, count c, mean and scatter SS of log t_cy."""

    index: np.ndarray
    count: np.ndarray
    mean: np.ndarray
    ss: np.ndarray
    transform: str = "log"
    scale_s: float = 1.0

    @classmethod
    def from_trials(cls, index: Sequence[int], t_cy_s: Sequence[float],
                    transform: str = "log") -> "Data":
        """transform "log": y = log t_cy; "relative": y = t_cy / median(t_cy) (noise in seconds)."""
        if transform not in TRANSFORMS:
            raise ValueError(f"transform must be one of {TRANSFORMS}, got {transform!r}")
        idx = np.asarray(index, dtype=int)
        t = np.maximum(np.asarray(t_cy_s, dtype=float), 1e-3)            # 0 s cannot be a log
        scale = float(np.median(t)) if t.size else 1.0
        y = np.log(t) if transform == "log" else t / scale
        uniq, inv = np.unique(idx, return_inverse=True)
        c = np.bincount(inv).astype(float)
        mean = np.bincount(inv, weights=y) / c
        ss = np.bincount(inv, weights=(y - mean[inv]) ** 2)
        return cls(uniq, c, mean, ss, transform, scale)


class Hyper:
    """theta = [log l_1..l_d, log s^2, log sigma_n^2, m, log tau^2] as a flat array."""

    @staticmethod
    def default(dim: int, data: Optional[Data] = None, trend: bool = False,
                offset: Optional[np.ndarray] = None) -> np.ndarray:
        m = 0.0
        if data is not None and data.mean.size:
            known = 0.0 if offset is None else offset[data.index]
            m = float(np.average(data.mean - known, weights=data.count))
        return np.array([PRIOR_LOG_LENGTH[0]] * dim + [PRIOR_LOG_SIGNAL_VAR[0],
                                                       PRIOR_LOG_NOISE_VAR[0], m,
                                                       PRIOR_LOG_SETTING_VAR[0]]
                        + ([PRIOR_LOG_TREND_VAR[0]] if trend else []))


def neg_log_posterior(theta: np.ndarray, x: np.ndarray, data: Data,
                      prior_length: float = float(np.exp(PRIOR_LOG_LENGTH[0])),
                      prior_setting_sd: float = PRIOR_SETTING_SD,
                      offset: Optional[np.ndarray] = None):
    """MAP objective and its gradient (both in theta's coordinates).

    offset: a known part of the prior mean at every grid point (latent units), or None.
    """
    length_prior = (float(np.log(prior_length)), PRIOR_LOG_LENGTH[1])
    setting_prior = (float(np.log(prior_setting_sd ** 2)), PRIOR_LOG_SETTING_VAR[1])
    dim = x.shape[1]
    lengths = np.exp(theta[:dim])
    sv, nv, m = np.exp(theta[dim]), np.exp(theta[dim + 1]), theta[dim + 2]
    tv = np.exp(theta[dim + 3])
    xo = x[data.index]
    diff2 = ((xo[:, None, :] - xo[None, :, :]) / lengths) ** 2          # (M, M, d)
    r = np.sqrt(np.sum(diff2, axis=-1))
    e = np.exp(-SQRT5 * r)
    k = sv * (1.0 + SQRT5 * r + 5.0 / 3.0 * r * r) * e
    trend = has_trend(theta, dim)
    k_lin = linear_kernel(xo, xo, float(np.exp(theta[dim + 4]))) if trend else 0.0
    a = k + k_lin + np.diag(tv + nv / data.count)
    try:
        chol = cho_factor(a, lower=True, check_finite=False)
    except np.linalg.LinAlgError:
        return 1e10, np.zeros_like(theta)
    res = data.mean - m - (0.0 if offset is None else offset[data.index])
    alpha = cho_solve(chol, res, check_finite=False)
    r_rep, ss = float(np.sum(data.count - 1.0)), float(np.sum(data.ss))
    nll = (0.5 * res @ alpha + np.sum(np.log(np.diag(chol[0])))
           + 0.5 * r_rep * theta[dim + 1] + 0.5 * ss / nv)
    w = cho_solve(chol, np.eye(len(res)), check_finite=False) - np.outer(alpha, alpha)
    grad = np.empty_like(theta)
    common = sv * 5.0 / 3.0 * (1.0 + SQRT5 * r) * e                       # dk/dlog l_d / diff2_d
    for d in range(dim):
        grad[d] = 0.5 * np.sum(w * common * diff2[:, :, d])
    grad[dim] = 0.5 * np.sum(w * k)
    grad[dim + 1] = 0.5 * np.sum(np.diag(w) * nv / data.count) + 0.5 * r_rep - 0.5 * ss / nv
    grad[dim + 2] = -np.sum(alpha)
    grad[dim + 3] = 0.5 * np.sum(np.diag(w)) * tv
    priors = [(d, length_prior) for d in range(dim)] + [
        (dim, PRIOR_LOG_SIGNAL_VAR), (dim + 1, PRIOR_LOG_NOISE_VAR), (dim + 3, setting_prior)]
    if trend:
        grad[dim + 4] = 0.5 * np.sum(w * k_lin)
        priors.append((dim + 4, PRIOR_LOG_TREND_VAR))
    for j, (mu, sd) in priors:
        nll += 0.5 * ((theta[j] - mu) / sd) ** 2
        grad[j] += (theta[j] - mu) / sd ** 2
    return float(nll), grad


def fit(x: np.ndarray, data: Data, start: Optional[np.ndarray] = None, maxiter: int = 60,
        restart: bool = True, prior_length: float = float(np.exp(PRIOR_LOG_LENGTH[0])),
        prior_setting_sd: float = PRIOR_SETTING_SD, trend: bool = False,
        offset: Optional[np.ndarray] = None) -> np.ndarray:
    """MAP hyperparameters; deterministic (no random restarts).

    start: the previous fit (warm start); restart: also try the prior's centre and keep the
    better optimum (the caller does this every few trials, so a poor local optimum is left).
    """
    dim = x.shape[1]
    bounds = ([LOG_LENGTH_BOUNDS] * dim + [LOG_VAR_BOUNDS, LOG_VAR_BOUNDS, (None, None), LOG_VAR_BOUNDS]
              + ([LOG_VAR_BOUNDS] if trend else []))
    starts = []
    if start is not None and np.all(np.isfinite(start)) and len(start) == len(bounds):
        starts.append(np.asarray(start, dtype=float))
    if restart or not starts:
        s0 = Hyper.default(dim, data, trend, offset)
        s0[:dim] = np.log(prior_length)
        s0[dim + 3] = np.log(prior_setting_sd ** 2)
        starts.append(s0)
    best = None
    for s0 in starts:
        s0 = np.array([np.clip(v, lo if lo is not None else -np.inf, hi if hi is not None else np.inf)
                       for v, (lo, hi) in zip(s0, bounds)])
        r = minimize(neg_log_posterior, s0, args=(x, data, prior_length, prior_setting_sd, offset),
                     jac=True, method="L-BFGS-B", bounds=bounds, options={"maxiter": maxiter})
        if best is None or r.fun < best.fun:
            best = r
    return np.asarray(best.x, dtype=float)


def shrunk_noise_var(data: Data, pooled_var: float, dof: float) -> np.ndarray:
    """Per-setting trial variance, the setting's own scatter shrunk toward the pooled variance.

    (SS + dof * pooled) / (c - 1 + dof): the pooled value counts as `dof` extra repeats, so a
    setting with one or two trials keeps (almost) the pooled noise and one repeated ten times is
    mostly its own. Why: trial noise differs 2-3x across a grid (on the shipped landscapes the
    fastest settings ring least and are the least noisy); one pooled level over-states the noise
    where the best settings are and so makes their repeats worth less than they are.
    """
    return (data.ss + dof * pooled_var) / (data.count - 1.0 + dof)


class Posterior:
    """Posterior of f = log t_cy at every grid point: mean, covariance, and a calibration check."""

    def __init__(self, x: np.ndarray, data: Data, theta: np.ndarray, shrink_dof: float = 0.0,
                 offset: Optional[np.ndarray] = None):
        """shrink_dof > 0: per-setting noise, see shrunk_noise_var; 0: one noise for the grid.

        offset: a known part of the prior mean at every grid point (latent units), or None.
        """
        dim = x.shape[1]
        self.theta = np.asarray(theta, dtype=float)
        self.transform, self.scale_s = data.transform, data.scale_s
        lengths, sv = np.exp(self.theta[:dim]), float(np.exp(self.theta[dim]))
        self.noise_var, self.prior_mean = float(np.exp(self.theta[dim + 1])), float(self.theta[dim + 2])
        self.signal_var, self.setting_var = sv, float(np.exp(self.theta[dim + 3]))
        self.trend_var = float(np.exp(self.theta[dim + 4])) if has_trend(self.theta, dim) else 0.0
        k_all = matern52(x, x[data.index], lengths, sv)                     # (N, M)
        if self.trend_var > 0:
            k_all += linear_kernel(x, x[data.index], self.trend_var)
        k_all[data.index, np.arange(data.index.size)] += self.setting_var
        self.noise_var_at = np.full(x.shape[0], self.noise_var)
        if shrink_dof > 0:
            self.noise_var_at[data.index] = shrunk_noise_var(data, self.noise_var, shrink_dof)
        a = k_all[data.index] + np.diag(self.noise_var_at[data.index] / data.count)
        low = np.linalg.cholesky(a)
        known = np.zeros(x.shape[0]) if offset is None else np.asarray(offset, dtype=float)
        res = data.mean - self.prior_mean - known[data.index]
        alpha = cho_solve((low, True), res, check_finite=False)
        self.mean = self.prior_mean + known + k_all @ alpha
        v = solve_triangular(low, k_all.T, lower=True, check_finite=False)    # (M, N)
        prior_cov = matern52(x, x, lengths, sv) + self.setting_var * np.eye(x.shape[0])
        if self.trend_var > 0:
            prior_cov += linear_kernel(x, x, self.trend_var)
        self.cov = prior_cov - v.T @ v
        self.var = np.clip(np.diag(self.cov), 1e-12, None)
        # Leave-one-out check (closed form): z_i = alpha_i / sqrt([A^-1]_ii). If the model is
        # calibrated, mean z^2 is about 1; a narrow valley the kernel smooths over shows up as
        # mean z^2 >> 1 (the model is surprised by its own data), so later beliefs widen by it.
        ainv_diag = np.diag(cho_solve((low, True), np.eye(len(res)), check_finite=False))
        z2 = alpha ** 2 / ainv_diag
        self.loo_z2 = float(np.mean(z2)) if z2.size >= 5 else 1.0

    def calibration_factor(self, cap: float = 10.0) -> float:
        """Variance inflation >= 1 from the leave-one-out check."""
        return float(np.clip(self.loo_z2, 1.0, cap))

    def to_seconds(self, f: np.ndarray) -> np.ndarray:
        """Latent values (draws of f) as mean cycle times (s)."""
        if self.transform == "log":
            return np.exp(f + 0.5 * self.noise_var)
        return self.scale_s * f

    def expected_t_cy_s(self) -> np.ndarray:
        """Posterior mean of each setting's mean cycle time (s)."""
        if self.transform == "log":
            return np.exp(self.mean + 0.5 * (self.var + self.noise_var))
        return self.scale_s * self.mean

    def std_s(self) -> np.ndarray:
        """Posterior S.D. (s) of each setting's mean cycle time."""
        if self.transform == "log":
            return self.expected_t_cy_s() * np.sqrt(np.expm1(self.var))
        return self.scale_s * np.sqrt(self.var)
