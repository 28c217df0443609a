"""SSA: the sparrow search algorithm (section VI.B.5, refs. [38], [39]; Xue and Shen 2020).

Sparrows move in [0, 1]^2 grid-index coordinates (as PSO) and are evaluated at the nearest grid
setting. Per iteration t, with the population sorted by fitness (noisy J, lower is better):
  producers (best PD fraction): if R2 < ST: x <- x exp(-rank / (alpha T)), alpha ~ U(0, 1]
                                 else      x <- x + Q, Q ~ N(0, 1)
  scroungers: rank > n/2:  x <- Q exp((x_worst - x) / rank^2)
              otherwise:   x <- x_P + (|x - x_P| . A / d) on every axis, A in {-1, 1}^d
  aware of danger (SD fraction, random): f > f_best:  x <- x_best + b |x - x_best|, b ~ N(0, 1)
                                         f = f_best:  x <- x + K |x - x_worst| / (f - f_worst + eps)
then clip to [0, 1]. The producer move x exp(...) shrinks positions towards the origin, i.e. the
grid corner (v_min, a_min): the corner bias the paper saw in Fig. 10(e).
The paper gives no SSA constants or stopping rule. Our defaults: n_sparrows = 10, PD = 0.2,
SD = 0.1, ST = 0.8, T = max_iterations = 100; stop when every sparrow is closer than radius = 0.1
to the centroid (as PSO) or after T iterations.
"""

from __future__ import annotations

import numpy as np

from .population import PopulationOptimizer, converged


class SSAOptimizer(PopulationOptimizer):
    method = 'ssa'
    DEFAULTS = {
        'n_sparrows': 10,
        'producers': 0.2,
        'aware': 0.1,
        'safety_threshold': 0.8,
        'radius': 0.1,
        'max_iterations': 100,
    }

    def _init_method(self):
        o = self.options
        n = int(o['n_sparrows'])
        if n < 2:
            raise ValueError('n_sparrows must be >= 2')
        self._x = self.rng.uniform(0.0, 1.0, size=(n, 2))
        # Roles by rank are fixed for a population size: compute them once.
        self._rank = np.arange(1, n + 1, dtype=float)[:, None]
        self._n_prod = max(1, int(round(float(o['producers']) * n)))
        scr = np.arange(self._n_prod, n)
        self._hungry = scr[scr + 1 > n / 2]
        self._fed = scr[scr + 1 <= n / 2]
        self._n_aware = max(1, int(round(float(o['aware']) * n)))

    def _first_batch(self):
        return self.domain.snap_many(self._x)

    def _next_batch(self, fitness):
        o, rng = self.options, self.rng
        n, d = self._x.shape
        T = int(o['max_iterations'])
        npr, hungry, fed, rank = self._n_prod, self._hungry, self._fed, self._rank
        f = np.where(np.isfinite(fitness), fitness, np.finfo(float).max)
        order = np.argsort(f, kind='stable')
        x, f = self._x[order], f[order]
        u = rng.random(1 + npr + n)  # one draw of each kind per iteration
        z = rng.standard_normal(npr + 2 * n)
        new = x.copy()
        if u[0] < float(o['safety_threshold']):  # no predator: producers search widely
            alpha = 1.0 - u[1 : 1 + npr, None]  # (0, 1]
            new[:npr] = x[:npr] * np.exp(-rank[:npr] / (alpha * T))
        else:  # alarm: random walk
            new[:npr] = x[:npr] + z[:npr, None]
        x_p, worst = new[0], x[-1]
        new[hungry] = z[npr : npr + hungry.size, None] * np.exp(
            (worst - x[hungry]) / rank[hungry] ** 2
        )
        sign = 2.0 * rng.integers(0, 2, size=(fed.size, d)) - 1.0
        new[fed] = x_p + (np.sum(np.abs(x[fed] - x_p) * sign, axis=1) / d)[:, None]
        aware = rng.permutation(n)[: self._n_aware]
        edge = f[aware] > f[0]
        zz = z[npr + n : npr + n + aware.size, None]
        kk = 2.0 * u[1 + npr : 1 + npr + aware.size, None] - 1.0  # K ~ U(-1, 1)
        new[aware] = np.where(
            edge[:, None],
            x[0] + zz * np.abs(x[aware] - x[0]),
            x[aware] + kk * np.abs(x[aware] - worst) / ((f[aware] - f[-1])[:, None] + 1e-9),
        )
        self._x = np.clip(new, 0.0, 1.0)
        if converged(self._x, float(o['radius'])):
            return None
        if self._iteration >= T:
            self.stop_reason = f'ssa: max_iterations ({T}) reached'
            return None
        return self.domain.snap_many(self._x)

    def _method_extra(self):
        return {'x': self._x.tolist()}

    def _method_load(self, e):
        self._x = np.array(e['x'])
