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
    method = "gs"
    DEFAULTS = {"repeats": 1, "order": "sweeps"}

    def _setup(self):
        if int(self.options["repeats"]) < 1:
            raise ValueError("repeats must be >= 1")
        if self.options["order"] not in ("sweeps", "blocks"):
            raise ValueError(f"order must be 'sweeps' or 'blocks', got {self.options['order']!r}")

    def _todo(self):
        return np.flatnonzero(self.allowed & (self._counts < int(self.options["repeats"])))

    def _method_done(self):
        if self._todo().size == 0:
            self.stop_reason = self.stop_reason or "every setting investigated"
            return True
        return False

    def _propose(self):
        todo = self._todo()
        if self.options["order"] == "sweeps":
            todo = todo[self._counts[todo] == self._counts[todo].min()]
        return int(todo[0]), {}

    def _best_index(self):
        return int(np.nanargmin(self.means()))


class GS1Optimizer(GridSearchOptimizer):
    method = "gs1"
    DEFAULTS = {"repeats": 1, "order": "sweeps"}


class GS10Optimizer(GridSearchOptimizer):
    method = "gs10"
    DEFAULTS = {"repeats": 10, "order": "sweeps"}
