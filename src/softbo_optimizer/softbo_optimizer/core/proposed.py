"""The paper's method: Bayesian optimisation with re-investigation (section V, Fig. 7).

Fig. 7, as implemented:
  s_1 is drawn uniformly from S with the seeded generator (section VI.B: "randomly set").
  loop: investigate J_n = t_cy(s_n), add it to J(s_n)                       (tell)
        if |J(s_n)| = m_th: stop                                            (eq. 25)
        else: mu_n, sigma_n over all of S (eq. 17-19), tau_th ~ U(0, tau), delta = [n < tau_th],
              l_n = mu_n - delta beta sqrt(log n / n) sigma_n, s_{n+1} = argmin l_n   (ask)
  s_opt = argmax |J(s)| (eq. 26 read as argmax), t_cy(s_opt) = mean of J(s_opt) (eq. 27).
Defaults are Fig. 7's: beta = 30, tau = 100, gamma = 0.7, sigma_w^2 = 0.1, m_th = 10; the listed
tau_th = 80 is the alternative tau_mode="fixed" (see acquisition.py). Ties in the argmin are broken
by the seeded generator. Errata decisions on scaling and kernel form: gp.py and domain.py.
"""

from __future__ import annotations

import math

import numpy as np

from .acquisition import TAU_MODES, argmin_random_ties, draw_delta, lcb, theta
from .gp import GridGP
from .optimizer import Optimizer
from .stopping import reached_m_th


class GPOptimizer(Optimizer):
    """Shared by the proposed method and BA: a GridGP over the domain."""

    #: scaling=None: the domain's own scaling (Domain.scaling, default "unit"); or one of
    #: domain.SCALINGS to override it for the GP only.
    GP_DEFAULTS = {
        'beta': 30.0,
        'gamma': 0.7,
        'noise_var': 0.1,
        'kernel_form': 'paper',
        'prior_mean': 'zero',
        'scaling': None,
    }

    def _setup(self):
        o = self.options
        if not (math.isfinite(float(o['beta'])) and float(o['beta']) >= 0):
            raise ValueError(f'beta must be finite and >= 0, got {o["beta"]!r}')
        dom = self.domain if o['scaling'] is None else self.domain.with_scaling(o['scaling'])
        self.gp = GridGP(
            dom.scaled(),
            gamma=float(o['gamma']),
            noise_var=float(o['noise_var']),
            kernel_form=o['kernel_form'],
            prior_mean=o['prior_mean'],
        )

    def posterior(self):
        """(mean_s, std_s) of the GP over every setting, given every trial told so far."""
        return self.gp.posterior(self._counts, self._sums)

    def _initial(self):
        """s_1: uniform over the allowed settings, from the seeded generator."""
        choices = np.flatnonzero(self._allowed)
        return int(choices[self.rng.integers(choices.size)]), {}

    def _choose(self, delta):
        n = self.n_told
        mean, std = self.posterior()
        th = theta(n, float(self.options['beta']), delta)
        values = lcb(mean, std, th)
        i = argmin_random_ties(values, self.rng, self._allowed)
        return i, {
            'acquisition_value': float(values[i]),
            'theta': th,
            'posterior_mean_s': float(mean[i]),
            'posterior_std_s': float(std[i]),
        }


class ProposedOptimizer(GPOptimizer):
    method = 'proposed'
    DEFAULTS = {
        **GPOptimizer.GP_DEFAULTS,
        'tau': 100.0,
        'tau_mode': 'random',
        'tau_th_fixed': 80.0,
        'm_th': 10,
    }

    def _setup(self):
        super()._setup()
        o = self.options
        if int(o['m_th']) < 1:
            raise ValueError(f'm_th must be >= 1, got {o["m_th"]}')
        if not (math.isfinite(float(o['tau'])) and float(o['tau']) > 0):
            raise ValueError(f'tau must be finite and > 0, got {o["tau"]!r}')
        if o['tau_mode'] not in TAU_MODES:
            raise ValueError(f'tau_mode must be one of {TAU_MODES}, got {o["tau_mode"]!r}')

    def _method_done(self):
        if reached_m_th(self._counts, int(self.options['m_th'])):  # eq. 25
            self.stop_reason = (
                self.stop_reason or f'|J(s)| reached m_th = {int(self.options["m_th"])}'
            )
            return True
        return False

    def _propose(self):
        if self.n_told == 0:
            return self._initial()
        o = self.options
        delta, tau_th = draw_delta(
            self.n_told, self.rng, float(o['tau']), o['tau_mode'], float(o['tau_th_fixed'])
        )
        i, decision = self._choose(delta)
        decision.update(delta=bool(delta), tau_th=tau_th)
        return i, decision
