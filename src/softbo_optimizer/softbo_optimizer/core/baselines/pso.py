"""PSO: particle swarm optimisation (section VI.B.3, ref. [37]), snapped to the grid.

Particles move in [0, 1]^2 (grid-index coordinates: grid point (iv, ia) sits at
(iv/(nv-1), ia/(na-1))); each is evaluated at its nearest grid setting. Standard inertia-weight
PSO: v <- w v + c1 r1 (pbest - x) + c2 r2 (gbest - x), x <- clip(x + v). Personal and global
bests are the noisy J values themselves. The paper's stopping rule: stop when every particle is
closer than `radius` to the swarm's centroid.
Constants the paper does not give (our defaults): n_particles = 10; w = 0.729, c1 = c2 = 1.494
(Clerc-Kennedy constriction values); |v| per axis capped at v_max = 0.2; radius = 0.1 (about
one grid step: 1/8 on the velocity axis, 1/11 on the acceleration axis); at most max_iterations = 300
iterations (3000 trials) as a safety cap. Initial positions uniform in [0,1]^2 and velocities
uniform in [-v_max, v_max], from the seeded generator.
"""

from __future__ import annotations

import numpy as np

from ..optimizer import _inf_if_none
from .population import PopulationOptimizer, converged


class PSOOptimizer(PopulationOptimizer):
    method = 'pso'
    DEFAULTS = {
        'n_particles': 10,
        'w': 0.729,
        'c1': 1.494,
        'c2': 1.494,
        'v_max': 0.2,
        'radius': 0.1,
        'max_iterations': 300,
    }

    def _init_method(self):
        n = int(self.options['n_particles'])
        if n < 1:
            raise ValueError('n_particles must be >= 1')
        vm = float(self.options['v_max'])
        self._x = self.rng.uniform(0.0, 1.0, size=(n, 2))
        self._v = self.rng.uniform(-vm, vm, size=(n, 2))
        self._pbest_x = self._x.copy()
        self._pbest_f = np.full(n, np.inf)

    def _first_batch(self):
        return self.domain.snap_many(self._x)

    def _next_batch(self, fitness):
        o = self.options
        better = fitness < self._pbest_f
        self._pbest_f[better] = fitness[better]
        self._pbest_x[better] = self._x[better]
        g = self._pbest_x[int(np.argmin(self._pbest_f))]
        r1 = self.rng.uniform(size=self._x.shape)
        r2 = self.rng.uniform(size=self._x.shape)
        vm = float(o['v_max'])
        self._v = np.clip(
            float(o['w']) * self._v
            + float(o['c1']) * r1 * (self._pbest_x - self._x)
            + float(o['c2']) * r2 * (g - self._x),
            -vm,
            vm,
        )
        self._x = np.clip(self._x + self._v, 0.0, 1.0)
        if converged(self._x, float(o['radius'])):
            return None
        if self._iteration >= int(o['max_iterations']):
            self.stop_reason = f'pso: max_iterations ({int(o["max_iterations"])}) reached'
            return None
        return self.domain.snap_many(self._x)

    def _method_extra(self):
        return {
            'x': self._x.tolist(),
            'v': self._v.tolist(),
            'pbest_x': self._pbest_x.tolist(),
            'pbest_f': [float(f) for f in self._pbest_f],
        }

    def _method_load(self, e):
        self._x, self._v = np.array(e['x']), np.array(e['v'])
        self._pbest_x = np.array(e['pbest_x'])
        self._pbest_f = np.array([_inf_if_none(f) for f in e['pbest_f']])
