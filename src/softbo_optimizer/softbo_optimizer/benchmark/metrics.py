"""Performance indicators of Table 3, and what a user needs beside them.

- N_inv: trials a method needed in an experiment; reported as the mean over experiments and its
  coefficient of variation CV = S.D./mean (population S.D., ddof = 0; the paper does not say).
- R_nearGS10 (eq. 31): fraction of experiments whose reported optimal cycle time t_cy(s_opt)
  lies within 3 sigma_GS10 of mu_GS10 (strictly, rho_i < 3 sigma_GS10), where mu_GS10 and
  sigma_GS10 are the mean and sample S.D. (ddof = 1) of GS10's reported optima measured on the
  same landscape in the same run (the paper: 8.17 s and 0.42 s on its landscape).
- R_clust: fraction of experiments whose s_opt is one of the method's four most frequent optima.
  Ties for fourth place are broken by grid order (documented; it only matters when counts tie).
- true_mean_s: mean over experiments of the landscape's true mean cycle time at s_opt, and
  regret_s = true_mean_s - the landscape's optimum: what a user actually gets.
- regret_p90_s: the 90th percentile over experiments of that true regret (a bad day), and
  p_true_best: the fraction of experiments whose s_opt is the landscape's true best setting.
"""

from __future__ import annotations

from typing import Dict, List, Sequence

import numpy as np

from .simulate import Experiment


def n_inv_stats(exps: Sequence[Experiment]):
    n = np.array([e.n_inv for e in exps], dtype=float)
    mean = float(n.mean())
    return mean, float(n.std() / mean) if mean > 0 else float('nan')


def gs10_reference(gs10: Sequence[Experiment]):
    """(mu_GS10, sigma_GS10) from GS10's experiments."""
    r = np.array([e.reported_s for e in gs10])
    return float(r.mean()), float(r.std(ddof=1)) if r.size > 1 else 0.0


def r_near(exps: Sequence[Experiment], mu_gs10: float, sigma_gs10: float) -> float:
    rho = np.abs(np.array([e.reported_s for e in exps]) - mu_gs10)
    return float(np.mean(rho < 3.0 * sigma_gs10))


def top_settings(exps: Sequence[Experiment], n_settings: int, k: int = 4) -> np.ndarray:
    freq = np.bincount([e.best_index for e in exps], minlength=n_settings)
    order = np.lexsort((np.arange(n_settings), -freq))  # most frequent first, then grid order
    return order[:k][freq[order[:k]] > 0]


def r_clust(exps: Sequence[Experiment], n_settings: int, k: int = 4) -> float:
    top = set(top_settings(exps, n_settings, k).tolist())
    return float(np.mean([e.best_index in top for e in exps]))


def table_rows(
    results: Dict[str, List[Experiment]],
    n_settings: int,
    true_optimum_s: float,
    mu_gs10: float,
    sigma_gs10: float,
) -> List[dict]:
    rows = []
    for method, exps in results.items():
        n_mean, n_cv = n_inv_stats(exps)
        true_mean = float(np.mean([e.true_mean_s for e in exps]))
        regrets = np.array([e.true_mean_s for e in exps]) - true_optimum_s
        reported = np.array([e.reported_s for e in exps])
        rows.append(
            {
                'method': method,
                'n_inv_mean': n_mean,
                'n_inv_cv': n_cv,
                'r_near_gs10': r_near(exps, mu_gs10, sigma_gs10),
                'r_clust': r_clust(exps, n_settings),
                'true_mean_s': true_mean,
                'regret_s': true_mean - true_optimum_s,
                'reported_mean_s': float(reported.mean()),
                'reported_std_s': float(reported.std(ddof=1)) if reported.size > 1 else 0.0,
                'experiments': len(exps),
                'regret_p90_s': float(np.quantile(regrets, 0.9)),
                'p_true_best': float(np.mean(regrets <= 1e-12)),
            }
        )
    return rows
