"""GS1 and GS10: grid search (section VI.B.1).

GS1 tries every setting once, GS10 ten times, and reports the setting with the lowest mean J.
Deterministic (no random start, as the paper says). Our choices, as options:
  order="sweeps" (default): GS10 sweeps the whole grid 10 times (grid order, velocity-major),
      so slow drift of the robot is spread over all settings; order="blocks" runs the 10 trials
      of one setting back to back.
A failed trial is retried (it does not count) until the setting is excluded after
max_failures_per_setting failures; excluded settings are skipped and cannot be the optimum.
"""

from __future__ import annotations

import numpy as np

from ..optimizer import Optimizer


class GridSearchOptimizer(Optimizer):
    method = 'gs'
    DEFAULTS = {'repeats': 1, 'order': 'sweeps'}

    def _setup(self):
        r = int(self.options['repeats'])
        if r < 1:
            raise ValueError('repeats must be >= 1')
        n = self.domain.size
        if self.options['order'] == 'sweeps':
            idx, lvl = np.tile(np.arange(n), r), np.repeat(np.arange(r), n)
        elif self.options['order'] == 'blocks':
            idx, lvl = np.repeat(np.arange(n), r), np.tile(np.arange(r), n)
        else:
            raise ValueError(f"order must be 'sweeps' or 'blocks', got {self.options['order']!r}")
        # The plan: entry k asks for the (lvl+1)-th trial of setting idx. An entry is skipped when
        # that trial already exists (told out of order) or the setting is excluded.
        self._plan = list(zip(idx.tolist(), lvl.tolist(), strict=False))
        self._cursor = 0

    def _advance(self):
        plan, counts, allowed = self._plan, self._counts, self._allowed
        while self._cursor < len(plan):
            i, level = plan[self._cursor]
            if allowed[i] and counts[i] <= level:
                return i
            self._cursor += 1
        return None

    def _method_done(self):
        if self._advance() is None:
            self.stop_reason = self.stop_reason or 'every setting investigated'
            return True
        return False

    def _propose(self):
        i = self._advance()
        if i is None:
            self.stop_reason = self.stop_reason or 'every setting investigated'
        return i, {}

    def _best_index(self):
        means = self.means()
        means[~self._allowed & (self._counts < int(self.options['repeats']))] = np.nan
        if np.all(np.isnan(means)):
            means = self.means()
        return int(np.nanargmin(means))

    def _extra_state(self):
        return {'cursor': self._cursor}

    def _load_extra(self, extra):
        self._cursor = int(extra.get('cursor', 0))


class GS1Optimizer(GridSearchOptimizer):
    method = 'gs1'
    DEFAULTS = {'repeats': 1, 'order': 'sweeps'}


class GS10Optimizer(GridSearchOptimizer):
    method = 'gs10'
    DEFAULTS = {'repeats': 10, 'order': 'sweeps'}
