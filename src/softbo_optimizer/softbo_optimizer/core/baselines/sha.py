"""SHA: S. Lin's heuristic algorithm, random search with partial randomisation (section VI.B.4).

The paper: "In each step, several search conditions are evaluated, and then some of the variables
in the search condition that provide the best criteria values in the previous evaluation are
changed to random values." Its only number is N_inv = 42 with CV 0, i.e. a fixed budget.
Our reading, with every constant an option:
  step 1 evaluates `per_step` = 7 settings drawn uniformly from S (the random start);
  each later step builds `per_step` candidates from the incumbent (the setting with the best J so
  far) by re-drawing each of its two variables with probability 1/2 (at least one is re-drawn)
  uniformly from that axis's grid values; after `steps` = 6 steps (6 x 7 = 42 trials) it stops
  and reports the incumbent and its J.
"""

from __future__ import annotations

from .population import PopulationOptimizer


class SHAOptimizer(PopulationOptimizer):
    method = 'sha'
    DEFAULTS = {'steps': 6, 'per_step': 7}

    def _init_method(self):
        if int(self.options['steps']) < 1 or int(self.options['per_step']) < 1:
            raise ValueError('steps and per_step must be >= 1')

    def _first_batch(self):
        return list(self.rng.integers(self.domain.size, size=int(self.options['per_step'])))

    def _next_batch(self, fitness):
        if self._iteration >= int(self.options['steps']):
            return None
        nv, na = self.domain.shape
        inc = self._best[0] if self._best[0] >= 0 else int(self.rng.integers(self.domain.size))
        iv0, ia0 = divmod(inc, na)
        batch = []
        for _ in range(int(self.options['per_step'])):
            flip = self.rng.uniform(size=2) < 0.5
            if not flip.any():
                flip[self.rng.integers(2)] = True
            iv = int(self.rng.integers(nv)) if flip[0] else iv0
            ia = int(self.rng.integers(na)) if flip[1] else ia0
            batch.append(iv * na + ia)
        return batch
