"""Shared machinery of the population methods (PSO, SHA, SSA): batches of settings.

Each iteration the method proposes a batch of grid settings (one per particle/sparrow/candidate);
ask() returns them one by one and tell() fills in their J. When the batch is complete the method
updates itself and proposes the next batch, or stops. A failed trial gives its member the worst
possible fitness (+inf) and the batch moves on. The reported optimum is the best single J the
method has seen (what these algorithms report: the global best fitness) and its setting.
"""

from __future__ import annotations

from typing import List, Optional

import numpy as np

from ..optimizer import Optimizer, _inf_if_none


class PopulationOptimizer(Optimizer):
    def _setup(self):
        self._batch: List[int] = []
        self._fitness: List[float] = []
        self._iteration = 0
        self._best = (-1, float('inf'))
        self._init_method()

    # subclasses
    def _init_method(self):
        pass

    def _first_batch(self) -> List[int]:
        raise NotImplementedError

    def _next_batch(self, fitness: np.ndarray) -> Optional[List[int]]:
        """Update from the finished batch's fitness; the next batch or None to stop."""
        raise NotImplementedError

    def _method_extra(self) -> dict:
        return {}

    def _method_load(self, extra: dict):
        pass

    # machinery
    def _propose(self):
        if not self._batch:
            self._batch = [int(i) for i in self._first_batch()]
            self._fitness = []
        k = len(self._fitness)
        i = self._batch[k]
        while not self._allowed[i]:  # an excluded setting cannot be tried: worst fitness
            self._record(float('inf'))
            if self.stop_reason is not None:
                return None, {}
            k = len(self._fitness)
            i = self._batch[k]
        return i, {}

    def _record(self, value: float):
        self._fitness.append(value)
        if len(self._fitness) == len(self._batch):
            self._iteration += 1
            nxt = self._next_batch(np.asarray(self._fitness))
            self._fitness = []
            if nxt is None:
                self.stop_reason = self.stop_reason or f'{self.method} converged'
                self._batch = []
            else:
                self._batch = [int(i) for i in nxt]

    def _after_tell(self, index, value):
        if self._batch and index == self._batch[len(self._fitness)]:
            if value < self._best[1]:
                self._best = (index, value)
            self._record(value)
        elif value < self._best[1]:
            self._best = (index, value)

    def _after_fail(self, index):
        if self._batch and index == self._batch[len(self._fitness)]:
            self._record(float('inf'))

    def _best_index(self):
        return self._best[0]

    def _reported_value(self, index):
        return float(self._best[1])

    def _extra_state(self):
        return {
            'batch': self._batch,
            'fitness': self._fitness,
            'iteration': self._iteration,
            'best': [self._best[0], self._best[1]],
            'method': self._method_extra(),
        }

    def _load_extra(self, extra):
        self._batch = [int(i) for i in extra['batch']]
        self._fitness = [_inf_if_none(f) for f in extra['fitness']]
        self._iteration = int(extra['iteration'])
        self._best = (int(extra['best'][0]), _inf_if_none(extra['best'][1]))
        self._method_load(extra['method'])


def converged(positions: np.ndarray, radius: float) -> bool:
    """Every member closer than `radius` to the centroid (unit coordinates)."""
    c = positions.mean(axis=0)
    return bool(np.all(np.linalg.norm(positions - c, axis=1) < radius))
