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
SD = 0.1, ST = 0.8, T = max_iterations = 100; stop when every sparrow is closer than radius = 0.05
to the centroid (as PSO) or after T iterations.
"""
from __future__ import annotations

import numpy as np

from .population import PopulationOptimizer, converged


class SSAOptimizer(PopulationOptimizer):
    method = "ssa"
    DEFAULTS = {"n_sparrows": 10, "producers": 0.2, "aware": 0.1, "safety_threshold": 0.8,
                "radius": 0.05, "max_iterations": 100}

    def _init_method(self):
        n = int(self.options["n_sparrows"])
        if n < 2:
            raise ValueError("n_sparrows must be >= 2")
        self._x = self.rng.uniform(0.0, 1.0, size=(n, 2))

    def _first_batch(self):
        return [self.domain.snap(p) for p in self._x]

    def _next_batch(self, fitness):
        o, rng = self.options, self.rng
        n, d = self._x.shape
        T = int(o["max_iterations"])
        f = np.where(np.isfinite(fitness), fitness, np.finfo(float).max)
        order = np.argsort(f, kind="stable")
        x, f = self._x[order].copy(), f[order]
        new = x.copy()
        n_prod = max(1, int(round(float(o["producers"]) * n)))
        r2 = rng.uniform()
        for r in range(n_prod):
            if r2 < float(o["safety_threshold"]):
                alpha = 1.0 - rng.uniform()          # (0, 1]
                new[r] = x[r] * np.exp(-(r + 1) / (alpha * T))
            else:
                new[r] = x[r] + rng.normal()
        x_p = new[0]
        worst = x[-1]
        for r in range(n_prod, n):
            if r + 1 > n / 2:
                new[r] = rng.normal() * np.exp((worst - x[r]) / (r + 1) ** 2)
            else:
                a = rng.choice([-1.0, 1.0], size=d)
                new[r] = x_p + np.dot(np.abs(x[r] - x_p), a) / d
        n_aware = max(1, int(round(float(o["aware"]) * n)))
        for r in rng.choice(n, size=n_aware, replace=False):
            if f[r] > f[0]:
                new[r] = x[0] + rng.normal() * np.abs(x[r] - x[0])
            else:
                k = rng.uniform(-1.0, 1.0)
                new[r] = x[r] + k * np.abs(x[r] - worst) / ((f[r] - f[-1]) + 1e-9)
        self._x = np.clip(new, 0.0, 1.0)
        if converged(self._x, float(o["radius"])):
            return None
        if self._iteration >= T:
            self.stop_reason = f"ssa: max_iterations ({T}) reached"
            return None
        return [self.domain.snap(p) for p in self._x]

    def _method_extra(self):
        return {"x": self._x.tolist()}

    def _method_load(self, e):
        self._x = np.array(e["x"])
