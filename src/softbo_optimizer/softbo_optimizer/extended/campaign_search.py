"""The extended search (search.py) behind the optimiser interface the campaign loop drives.

The optimize node runs `space: extended` through the same loop, bag and resume as the grid:
this adapter gives ExtendedSearch what the loop, the recorder and replay ask of a core
optimiser (ask/tell/tell_failed, done, best, count_at, state_dict, last_decision):

- ask() returns an ExtendedSetting: the (v, a) tuple the loop and the bag know, carrying the
  request's motion JSON (RunTrial.motion; '' = the plain trapezoid) and its stage;
- note_ringing(f, zeta) before each tell gives the search the camera's estimate of that trial
  (the probe tunes the swing shaper to it);
- the state is the configuration and every value told, in order (t_cy or None, and the
  ringing): ExtendedSearch is deterministic given its seed and what it was told, so
  from_state() rebuilds it by telling the same values again. Resume and `replay --offline`
  use that.

Plain Python (no rclpy).
"""

from __future__ import annotations

import math
from typing import List, Optional

import numpy as np

from softbo_common.motion_file import motion_dict, motion_json

from ..core.domain import Domain
from ..core.optimizer import Best, empty_decision
from .search import SEARCH, ExtendedConfig, ExtendedSearch

SPACE = 'extended'
STATE_FORMAT = 1
#: The search's own numbers a campaign may set (options.* with space: extended), and defaults.
OPTIONS = {
    name: getattr(ExtendedConfig, name)
    for name in ('probe_trials', 'screen_trials', 'budget', 'min_repeats')
}


class ExtendedSetting(tuple):
    """(velocity_mm_s, acceleration_mm_s2) of one request, plus its `motion` JSON and `stage`."""

    def __new__(cls, request: dict):
        self = super().__new__(cls, (request['velocity_mm_s'], request['acceleration_mm_s2']))
        self.request = request
        self.stage = request['stage']
        self.motion = motion_json(self[0], self[1], request['shapers'])
        return self


def _finite(x) -> Optional[float]:
    try:
        x = float(x)
    except (TypeError, ValueError):
        return None
    return x if math.isfinite(x) else None


class ExtendedCampaignOptimizer:
    """ExtendedSearch over `domain` (its (v, a) grid), the core `method` for the search stage."""

    method = SPACE

    def __init__(self, domain: Domain, seed: Optional[int], method: str, **options):
        unknown = sorted(set(options) - set(OPTIONS))
        if unknown:
            raise ValueError(f'extended: unknown option(s) {unknown}; allowed {sorted(OPTIONS)}')
        for name, value in options.items():
            if isinstance(value, bool) or not isinstance(value, int):
                raise ValueError(f'extended option {name} must be an integer, got {value!r}')
        self.inner_method = method
        self.seed = 0 if seed is None else int(seed)
        self.options = {**OPTIONS, **options}
        self.config = ExtendedConfig(
            velocities_mm_s=tuple(float(v) for v in domain.velocities_mm_s),
            accelerations_mm_s2=tuple(float(a) for a in domain.accelerations_mm_s2),
            method=method,
            seed=self.seed,
            **self.options,
        )
        self.search = ExtendedSearch(self.config)
        self.domain = domain
        self._told: List[list] = []  # [t_cy_s or None, ringing frequency, damping, reason]
        self._ringing = (None, None)
        self.last_decision = empty_decision()

    # -- the loop's interface ------------------------------------------------------------------
    @property
    def done(self) -> bool:
        return self.search.ask() is None  # asks (and caches) the next request, as grid ones do

    @property
    def stop_reason(self) -> str:
        # the loop says 'optimiser stopped (...)' itself; the search's own wording of an inner
        # stop says it too
        reason = self.search.stop_reason
        wrap = 'optimiser stopped ('
        return reason[len(wrap) : -1] if reason.startswith(wrap) else reason

    def ask(self) -> Optional[ExtendedSetting]:
        request = self.search.ask()
        if request is None:
            return None
        inner = self.search.optimizer
        decision = getattr(inner, 'last_decision', None) if request['stage'] == SEARCH else None
        self.last_decision = dict(decision) if decision else empty_decision()
        return ExtendedSetting(request)

    def note_ringing(self, frequency_hz, damping_ratio) -> None:
        """The camera's estimate of the trial about to be told (NaN: none)."""
        self._ringing = (_finite(frequency_hz), _finite(damping_ratio))

    def _ringing_dict(self) -> dict:
        f, z = self._ringing
        self._ringing = (None, None)
        return {'ok': f is not None and z is not None, 'frequency_hz': f, 'damping_ratio': z}

    def tell(self, setting, t_cy_s: float) -> None:
        ringing = self._ringing_dict()
        self.search.ask()
        self.search.tell(float(t_cy_s), ringing)
        self._told.append([float(t_cy_s), ringing['frequency_hz'], ringing['damping_ratio'], ''])

    def tell_failed(self, setting, reason: str) -> None:
        ringing = self._ringing_dict()
        self.search.ask()
        self.search.tell(None, ringing)
        self._told.append([None, ringing['frequency_hz'], ringing['damping_ratio'], str(reason)])

    @property
    def n_told(self) -> int:
        return sum(1 for t in self._told if t[0] is not None)

    def observations(self) -> list:
        """((v, a), t_cy) of the plain-trapezoid trials with a cycle time (the grid's own
        family: the flat-out figure of campaign/result.py counts these)."""
        return [
            ((t['velocity_mm_s'], t['acceleration_mm_s2']), t['t_cy_s'])
            for t in self.search.trials
            if t['t_cy_s'] is not None and not t['shapers']
        ]

    def count_at(self, setting) -> int:
        """Trials with a cycle time of this very request (setting and motion)."""
        motion = getattr(setting, 'motion', '')
        return sum(
            1
            for t in self.search.trials
            if t['t_cy_s'] is not None
            and (t['velocity_mm_s'], t['acceleration_mm_s2']) == (setting[0], setting[1])
            and motion_json(t['velocity_mm_s'], t['acceleration_mm_s2'], t['shapers']) == motion
        )

    def best(self) -> Optional[Best]:
        """The recommendation once the search stopped (mean of its replicated trials), before
        that the search stage's current best; None before the search stage."""
        s = self.search
        if s.best is not None:
            t = s.best['t_cy_s']
            if not t:
                return None
            setting = (s.best['velocity_mm_s'], s.best['acceleration_mm_s2'])
            return Best(setting, float(np.mean(t)), len(t))
        return s.optimizer.best() if s.optimizer is not None else None

    # -- state ------------------------------------------------------------------------------
    def state_dict(self) -> dict:
        return {
            'space': SPACE,
            'format': STATE_FORMAT,
            'method': self.inner_method,
            'seed': self.seed,
            'domain': self.domain.to_dict(),
            'options': dict(self.options),
            'observations': [list(t) for t in self._told],
        }

    @classmethod
    def from_state(cls, state: dict) -> 'ExtendedCampaignOptimizer':
        if state.get('space') != SPACE or state.get('format') != STATE_FORMAT:
            raise ValueError(
                f'not an extended-space state (space {state.get("space")!r}, format '
                f'{state.get("format")!r}; this softbo reads format {STATE_FORMAT})'
            )
        opt = cls(Domain.from_dict(state['domain']), state['seed'], state['method'],
                  **state['options'])  # fmt: skip
        for t_cy, f, z, reason in state['observations']:
            opt.note_ringing(f, z)
            if t_cy is None:
                opt.tell_failed(None, reason)
            else:
                opt.tell(None, t_cy)
        return opt

    # -- the result -------------------------------------------------------------------------
    def result(self) -> dict:
        """result.json's extended part: the search's result and the chosen `motion` (a motion
        file's object, or None)."""
        r = self.search.result()
        r['space'] = SPACE
        r['motion'] = (
            None
            if r['best_velocity_mm_s'] is None
            else motion_dict(
                r['best_velocity_mm_s'], r['best_acceleration_mm_s2'], r['best_shapers'] or []
            )
        )
        return r
