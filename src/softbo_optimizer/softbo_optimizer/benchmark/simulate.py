"""Run methods on a landscape: the simulated experiments of section VI.B.

Every experiment gets its own optimiser seed and its own sampling generator, both derived from
(seed, method, experiment) through numpy's SeedSequence, so a method's results do not depend on
which other methods run or in which order, and the same seed gives the same numbers.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, List, Optional

import numpy as np

from ..core.methods import METHODS, make_optimizer
from ..core.optimizer import Optimizer
from .landscape import Landscape


@dataclass
class Experiment:
    """What one run of one method gave."""

    method: str
    index: int
    n_inv: int  # successful trials it needed (N_inv)
    best_index: int  # grid index of its reported optimum s_opt
    reported_s: float  # its reported optimal cycle time t_cy(s_opt) (s)
    true_mean_s: float  # the landscape's true mean at s_opt (s)
    counts: np.ndarray = field(repr=False)  # |J(s)| per setting at the end
    stop_reason: str = ''


def experiment_seeds(seed: int, method: str, index: int):
    """(optimiser seed, sampling generator) for one experiment."""
    ss = np.random.SeedSequence(
        [int(seed), METHODS.index(method) if method in METHODS else 99, int(index)]
    )
    opt_ss, sample_ss = ss.spawn(2)
    return int(opt_ss.generate_state(1)[0]), np.random.default_rng(sample_ss)


def run_one(
    opt: Optimizer, landscape: Landscape, rng: np.random.Generator, max_trials: int = 100000
) -> Optimizer:
    """Drive an optimiser with simulated trials (eq. 29) until it is done."""
    mean, std, domain = landscape.mean_s, landscape.std_s, landscape.domain
    for _ in range(max_trials):
        if opt.done:
            break
        s = opt.ask()
        i = domain.index_of(s)
        opt.tell(s, max(0.0, mean[i] + std[i] * rng.standard_normal()))
    return opt


def run_method(
    method: str,
    landscape: Landscape,
    experiments: int,
    seed: int = 0,
    options: Optional[dict] = None,
    progress: Optional[Callable[[str, int, int], None]] = None,
) -> List[Experiment]:
    out = []
    domain = landscape.domain
    for k in range(experiments):
        opt_seed, rng = experiment_seeds(seed, method, k)
        opt = run_one(make_optimizer(method, domain, opt_seed, **(options or {})), landscape, rng)
        best = opt.best()
        i = domain.index_of(best.setting)
        out.append(
            Experiment(
                method,
                k,
                opt.n_told,
                i,
                float(best.mean_s),
                float(landscape.mean_s[i]),
                opt.counts(),
                opt.stop_reason or '',
            )
        )
        if progress:
            progress(method, k + 1, experiments)
    return out
