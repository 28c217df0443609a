"""BA: conventional Bayesian optimisation with LCB (section VI.B.2, eq. 30).

    l_n(s) = mu_n(s) - beta sqrt(log n / n) sigma_n(s)        (eq. 30: eq. 21 with delta = 1)

Same GP, hyperparameters and random s_1 as the proposed method. It stops when the acquisition
picks a setting that was already investigated (the paper's rule); that repeat is not run, so
N_inv = the number of distinct settings tried. Not given by the paper, our choice: the reported
optimum is the investigated setting with the lowest observed J (best_rule="min_observed");
alternatives "posterior_min" (lowest GP mean among investigated settings) and "repeat" (the
setting it picked again).
"""

from __future__ import annotations

import numpy as np

from ..proposed import GPOptimizer
from ..stopping import picked_repeat

BEST_RULES = ('min_observed', 'posterior_min', 'repeat')


class BAOptimizer(GPOptimizer):
    method = 'ba'
    DEFAULTS = {**GPOptimizer.GP_DEFAULTS, 'best_rule': 'min_observed'}

    def _setup(self):
        super()._setup()
        if self.options['best_rule'] not in BEST_RULES:
            raise ValueError(
                f'best_rule must be one of {BEST_RULES}, got {self.options["best_rule"]!r}'
            )
        self._repeat = -1

    def _propose(self):
        if self.n_told == 0:
            return self._initial()
        i, decision = self._choose(1)
        decision['delta'] = True
        if picked_repeat(self._counts, i):
            self._repeat = i
            self.stop_reason = 'BA picked an already investigated setting'
            return None, decision
        return i, decision

    def _best_index(self):
        seen = self._counts > 0
        rule = self.options['best_rule']
        if rule == 'repeat' and self._repeat >= 0:
            return self._repeat
        if rule == 'posterior_min':
            mean, _ = self.posterior()
            return int(np.argmin(np.where(seen, mean, np.inf)))
        return int(np.nanargmin(np.where(seen, self.means(), np.nan)))

    def _extra_state(self):
        return {'repeat': self._repeat}

    def _load_extra(self, extra):
        self._repeat = int(extra.get('repeat', -1))
