"""Anytime regret: the true regret of each method's recommendation after B trials.

Each method runs with its own stopping rule switched off (only a trial cap), so the table shows
what its recommendation is worth if the lab stops it after B trials: the proposed method with
m_th out of reach (its recommendation is still the most investigated setting), nbo with
epsilon_s = 0, BA and the others as they are (a method that stops on its own before B keeps its
last answer). One run to the largest budget gives every smaller budget, because no method's
decisions depend on the cap.
"""

from __future__ import annotations

from typing import Dict, List, Optional, Sequence

import numpy as np

from ..core.methods import make_optimizer
from .landscape import Landscape
from .simulate import experiment_seeds

BUDGETS = (10, 15, 20, 30, 40, 60)
#: Added to the master seed, so the anytime runs are independent of the Table 3 runs.
SEED_OFFSET = 7919
#: Options that switch a method's own stopping rule off.
NO_STOP = {
    'proposed': {'m_th': 10**9},
    'nbo': {'epsilon_s': 0.0, 'budget_trials': 10**9},
    'botorch_qlognei': {'budget_trials': 10**9},
}


def anytime_regret(
    method: str,
    landscape: Landscape,
    experiments: int,
    seed: int = 0,
    budgets: Sequence[int] = BUDGETS,
    options: Optional[dict] = None,
    progress=None,
) -> np.ndarray:
    """(experiments, len(budgets)) true regret (s) of the recommendation after each budget."""
    budgets = sorted(int(b) for b in budgets)
    mean, std, domain = landscape.mean_s, landscape.std_s, landscape.domain
    best_true = float(mean.min())
    out = np.empty((experiments, len(budgets)))
    for k in range(experiments):
        opt_seed, rng = experiment_seeds(seed + SEED_OFFSET, method, k)
        opts = {**NO_STOP.get(method, {}), **(options or {}), 'max_trials': budgets[-1]}
        opt = make_optimizer(method, domain, opt_seed, **opts)
        col = 0
        while col < len(budgets):
            if opt.done or opt.n_told >= budgets[col]:
                b = opt.best()
                out[k, col] = float(mean[domain.index_of(b.setting)]) - best_true if b else np.nan
                col += 1
                continue
            s = opt.ask()
            i = domain.index_of(s)
            opt.tell(s, max(0.0, mean[i] + std[i] * rng.standard_normal()))
        if progress:
            progress(method, k + 1, experiments)
    return out


def trials_to_match(budgets: Sequence[int], regret_by_budget: np.ndarray, target_s: float):
    """Smallest budget whose mean regret is <= target_s, or None if none is."""
    m = np.nanmean(regret_by_budget, axis=0)
    hits = [b for b, r in zip(budgets, m, strict=False) if r <= target_s]
    return hits[0] if hits else None


def anytime_table(results: Dict[str, np.ndarray], budgets: Sequence[int] = BUDGETS) -> List[dict]:
    return [
        {
            'method': m,
            **{f'regret_at_{b}_s': float(np.nanmean(r[:, j])) for j, b in enumerate(budgets)},
        }
        for m, r in results.items()
    ]
