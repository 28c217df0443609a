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
    method = "ssa"
    DEFAULTS = {"n_sparrows": 10, "producers": 0.2, "aware": 0.1, "safety_threshold": 0.8,
                "radius": 0.1, "max_iterations": 100}

    def _init_method(self):
        n = int(self.options["n_sparrows"])
        if n < 2:
            raise ValueError("n_sparrows must be >= 2")
        self._x = self.rng.uniform(0.0, 1.0, size=(n, 2))

    def _first_batch(self):
        return self.domain.snap_many(self._x)

    def _next_batch(self, fitness):
        o, rng = self.options, self.rng
        n, d = self._x.shape
        T = int(o["max_iterations"])
        f = np.where(np.isfinite(fitness), fitness, np.finfo(float).max)
        order = np.argsort(f, kind="stable")
        x, f = self._x[order].copy(), f[order]
        new = x.copy()
        rank = np.arange(1, n + 1, dtype=float)
        n_prod = max(1, int(round(float(o["producers"]) * n)))
        if rng.uniform() < float(o["safety_threshold"]):       # no predator: wide search
            alpha = 1.0 - rng.uniform(size=(n_prod, 1))        # (0, 1]
            new[:n_prod] = x[:n_prod] * np.exp(-rank[:n_prod, None] / (alpha * T))
        else:                                                   # alarm: random walk
            new[:n_prod] = x[:n_prod] + rng.normal(size=(n_prod, 1))
        x_p, worst = new[0], x[-1]
        scr = np.arange(n_prod, n)
        hungry = scr[rank[scr] > n / 2]
        fed = scr[rank[scr] <= n / 2]
        new[hungry] = rng.normal(size=(hungry.size, 1)) * np.exp((worst - x[hungry]) / rank[hungry, None] ** 2)
        a = 2.0 * rng.integers(0, 2, size=(fed.size, d)) - 1.0
        new[fed] = x_p + (np.sum(np.abs(x[fed] - x_p) * a, axis=1) / d)[:, None]
        n_aware = max(1, int(round(float(o["aware"]) * n)))
        aware = rng.permutation(n)[:n_aware]
        edge = aware[f[aware] > f[0]]
        centre = aware[f[aware] <= f[0]]
        new[edge] = x[0] + rng.normal(size=(edge.size, 1)) * np.abs(x[edge] - x[0])
        k = rng.uniform(-1.0, 1.0, size=(centre.size, 1))
        new[centre] = x[centre] + k * np.abs(x[centre] - worst) / ((f[centre] - f[-1])[:, None] + 1e-9)
        self._x = np.clip(new, 0.0, 1.0)
        if converged(self._x, float(o["radius"])):
            return None
        if self._iteration >= T:
            self.stop_reason = f"ssa: max_iterations ({T}) reached"
            return None
        return self.domain.snap_many(self._x)

    def _method_extra(self):
        return {"x": self._x.tolist()}

    def _method_load(self, e):
        self._x = np.array(e["x"])
