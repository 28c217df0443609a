"""The search domain S: a discrete grid of (velocity, acceleration) settings (paper eq. 28).

Settings are always in physical units: TCP velocity in mm/s and acceleration (= deceleration,
eq. 7) in mm/s^2. The GP works on *scaled* coordinates (see `scaled()`), because the paper's
kernel width gamma = 0.7 only makes sense on a dimensionless scale (docs/optimizer.md).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Iterable, NamedTuple, Sequence, Union

import numpy as np

#: How `Domain.scaled()` maps settings to the GP's coordinates.
#:   "unit"  (default) each axis mapped linearly to [0, 1] over its range (min -> 0, max -> 1),
#:           so gamma = 0.7 is a length relative to the whole range, the same on both axes.
#:   "index" each axis in grid steps (0, 1, 2, ...): neighbouring settings are 1 apart.
#:   "max"   each axis divided by its largest value (v / v_max, a / a_max): the other common
#:           reading of "scaled"; ranges become 0.89 (v) and 0.59 (a) on eq. 28's grid.
#:   "none"  raw mm/s and mm/s^2 (kept for completeness; with gamma = 0.7 every pair of distinct
#:           settings is then uncorrelated).
SCALINGS = ('unit', 'index', 'max', 'none')


class Setting(NamedTuple):
    """One motion setting: maximum TCP velocity (mm/s) and acceleration/deceleration (mm/s^2)."""

    velocity_mm_s: float
    acceleration_mm_s2: float


def _axis_values(name: str, spec) -> np.ndarray:
    if isinstance(spec, dict):
        missing = [k for k in ('min', 'max', 'step') if k not in spec]
        if missing:
            raise ValueError(f'{name}: missing key(s) {missing}; expected {{min, max, step}}')
        try:
            lo, hi, step = (float(spec['min']), float(spec['max']), float(spec['step']))
        except (TypeError, ValueError):
            raise ValueError(f'{name}: min, max and step must be numbers, got {spec}') from None
        for key, val in (('min', lo), ('max', hi), ('step', step)):
            if not math.isfinite(val):
                raise ValueError(f'{name}.{key} must be finite, got {val}')
        if step <= 0:
            raise ValueError(f'{name}.step must be > 0, got {step}')
        if hi < lo:
            raise ValueError(f'{name}: empty range, max ({hi}) < min ({lo})')
        n = int(math.floor((hi - lo) / step + 1e-9)) + 1
        if n > 100000:
            raise ValueError(f'{name}: {n} grid values is too many (step {step} over [{lo}, {hi}])')
        values = lo + step * np.arange(n)
        if abs(values[-1] - hi) > 1e-6 * max(1.0, abs(hi)):
            raise ValueError(f'{name}: (max - min) = {hi - lo} is not a multiple of step = {step}')
        values[-1] = hi
        return values
    try:
        values = np.asarray([float(v) for v in spec], dtype=float)
    except (TypeError, ValueError):
        raise ValueError(
            f'{name}: expected {{min, max, step}} or a list of numbers, got {spec!r}'
        ) from None
    return values


def _check_axis(name: str, values: np.ndarray) -> np.ndarray:
    values = np.asarray(values, dtype=float).ravel()
    if values.size == 0:
        raise ValueError(f'{name}: no values (empty range)')
    if not np.all(np.isfinite(values)):
        raise ValueError(f'{name}: values must be finite, got {values.tolist()}')
    if np.any(values <= 0):
        raise ValueError(f'{name}: values must be > 0, got {values.tolist()}')
    if np.unique(values).size != values.size:
        raise ValueError(f'{name}: duplicate values {values.tolist()}')
    return np.sort(values)


class Domain:
    """The grid S = velocities x accelerations, in mm/s and mm/s^2.

    Settings are numbered velocity-major: index i = iv * n_acc + ia.
    """

    def __init__(
        self,
        velocities_mm_s: Sequence[float],
        accelerations_mm_s2: Sequence[float],
        scaling: str = 'unit',
    ):
        self.velocities_mm_s = _check_axis('velocity_mm_s', velocities_mm_s)
        self.accelerations_mm_s2 = _check_axis('acceleration_mm_s2', accelerations_mm_s2)
        if scaling not in SCALINGS:
            raise ValueError(f'scaling must be one of {SCALINGS}, got {scaling!r}')
        self.scaling = scaling
        vv, aa = np.meshgrid(self.velocities_mm_s, self.accelerations_mm_s2, indexing='ij')
        self.settings = np.column_stack([vv.ravel(), aa.ravel()])
        self.settings.flags.writeable = False
        self._list = [Setting(float(v), float(a)) for v, a in self.settings]
        self._index = {s: i for i, s in enumerate(self._list)}

    # --- construction -------------------------------------------------------------------
    @classmethod
    def eq28(cls) -> 'Domain':
        """The paper's domain (eq. 28): v = 100..900 mm/s step 100, a = 1500..3700 mm/s^2 step 200."""
        return cls(np.arange(100.0, 901.0, 100.0), np.arange(1500.0, 3701.0, 200.0))

    @classmethod
    def from_mapping(cls, cfg: dict, source: str = 'domain config') -> 'Domain':
        if not isinstance(cfg, dict):
            raise ValueError(
                f'{source}: expected a mapping with velocity_mm_s and acceleration_mm_s2'
            )
        if 'domain' in cfg and isinstance(cfg['domain'], dict):
            cfg = cfg['domain']
        missing = [k for k in ('velocity_mm_s', 'acceleration_mm_s2') if k not in cfg]
        if missing:
            raise ValueError(
                f'{source}: missing {missing}; expected velocity_mm_s: {{min, max, step}} '
                f'and acceleration_mm_s2: {{min, max, step}}'
            )
        try:
            return cls(
                _axis_values('velocity_mm_s', cfg['velocity_mm_s']),
                _axis_values('acceleration_mm_s2', cfg['acceleration_mm_s2']),
                scaling=cfg.get('scaling', 'unit'),
            )
        except ValueError as e:
            raise ValueError(f'{source}: {e}') from None

    @classmethod
    def from_config(cls, path: Union[str, Path]) -> 'Domain':
        """Read a YAML file `velocity_mm_s: {min, max, step}`, `acceleration_mm_s2: {min, max, step}`."""
        import yaml

        path = Path(path)
        try:
            text = path.read_text()
        except OSError as e:
            raise ValueError(f'cannot read domain config {path}: {e.strerror}') from None
        try:
            cfg = yaml.safe_load(text)
        except yaml.YAMLError as e:
            raise ValueError(f'{path}: not valid YAML: {e}') from None
        return cls.from_mapping(cfg, source=str(path))

    def to_dict(self) -> dict:
        return {
            'velocity_mm_s': [float(v) for v in self.velocities_mm_s],
            'acceleration_mm_s2': [float(a) for a in self.accelerations_mm_s2],
            'scaling': self.scaling,
        }

    @classmethod
    def from_dict(cls, d: dict) -> 'Domain':
        return cls(d['velocity_mm_s'], d['acceleration_mm_s2'], scaling=d.get('scaling', 'unit'))

    def with_scaling(self, scaling: str) -> 'Domain':
        return Domain(self.velocities_mm_s, self.accelerations_mm_s2, scaling=scaling)

    # --- queries ------------------------------------------------------------------------
    @property
    def size(self) -> int:
        return int(self.settings.shape[0])

    @property
    def shape(self):
        """(number of velocities, number of accelerations)."""
        return (self.velocities_mm_s.size, self.accelerations_mm_s2.size)

    def __len__(self) -> int:
        return self.size

    def __eq__(self, other) -> bool:
        return (
            isinstance(other, Domain)
            and self.scaling == other.scaling
            and np.array_equal(self.velocities_mm_s, other.velocities_mm_s)
            and np.array_equal(self.accelerations_mm_s2, other.accelerations_mm_s2)
        )

    def __repr__(self) -> str:
        v, a = self.velocities_mm_s, self.accelerations_mm_s2
        return (
            f'Domain(v={v[0]:g}..{v[-1]:g} mm/s x{v.size}, a={a[0]:g}..{a[-1]:g} mm/s^2 x{a.size}, '
            f'{self.size} settings)'
        )

    def setting(self, i: int) -> Setting:
        i = int(i)
        if not 0 <= i < self.size:
            raise IndexError(f'setting index {i} outside 0..{self.size - 1}')
        return self._list[i]

    def index_of(self, setting: Iterable[float]) -> int:
        """Index of an exact grid point; ValueError naming the allowed values otherwise."""
        if type(setting) is Setting:  # the hot path: a setting this domain handed out
            i = self._index.get(setting)
            if i is not None:
                return i
        try:
            v, a = (float(x) for x in setting)
        except (TypeError, ValueError):
            raise ValueError(
                f'a setting is (velocity_mm_s, acceleration_mm_s2), got {setting!r}'
            ) from None
        i = self._index.get((v, a))
        if i is None:
            # Tolerate float round-off from text formats, nothing more.
            iv = np.flatnonzero(np.isclose(self.velocities_mm_s, v, rtol=0, atol=1e-6))
            ia = np.flatnonzero(np.isclose(self.accelerations_mm_s2, a, rtol=0, atol=1e-6))
            if iv.size == 1 and ia.size == 1:
                return int(iv[0] * self.accelerations_mm_s2.size + ia[0])
            raise ValueError(
                f'setting (v={v:g} mm/s, a={a:g} mm/s^2) is not on the search grid; allowed '
                f'velocity_mm_s {_fmt(self.velocities_mm_s)}, acceleration_mm_s2 {_fmt(self.accelerations_mm_s2)}'
            )
        return i

    def contains(self, setting) -> bool:
        try:
            self.index_of(setting)
            return True
        except ValueError:
            return False

    def scaled(self) -> np.ndarray:
        """(N, 2) GP coordinates of every setting; see SCALINGS."""
        s = self.settings
        if self.scaling == 'none':
            return s.copy()
        v, a = self.velocities_mm_s, self.accelerations_mm_s2
        if self.scaling == 'max':
            return s / np.array([v[-1], a[-1]])
        if self.scaling == 'index':
            iv = np.searchsorted(v, s[:, 0]).astype(float)
            ia = np.searchsorted(a, s[:, 1]).astype(float)
            return np.column_stack([iv, ia])
        span = np.array([v[-1] - v[0], a[-1] - a[0]])
        span[span == 0] = 1.0  # a single-valued axis contributes nothing to distances
        return (s - np.array([v[0], a[0]])) / span

    def snap(self, point_scaled: np.ndarray) -> int:
        """Index of the grid point nearest to a point in [0,1]^2 unit coordinates (for PSO/SSA)."""
        v, a = self.velocities_mm_s, self.accelerations_mm_s2
        p = np.clip(np.asarray(point_scaled, dtype=float), 0.0, 1.0)
        iv = int(np.rint(p[0] * (v.size - 1)))
        ia = int(np.rint(p[1] * (a.size - 1)))
        return iv * a.size + ia

    def snap_many(self, points_scaled: np.ndarray) -> list:
        """snap() for each row of an (n, 2) array; a list of indices."""
        nv, na = self.shape
        p = np.clip(np.asarray(points_scaled, dtype=float), 0.0, 1.0)
        iv = np.rint(p[:, 0] * (nv - 1)).astype(int)
        ia = np.rint(p[:, 1] * (na - 1)).astype(int)
        return (iv * na + ia).tolist()

    def unit_coords(self, i: int) -> np.ndarray:
        """Grid point i in [0,1]^2 index-uniform coordinates (inverse of snap)."""
        nv, na = self.shape
        iv, ia = divmod(int(i), na)
        return np.array([iv / max(nv - 1, 1), ia / max(na - 1, 1)])


def _fmt(values: np.ndarray) -> str:
    if values.size > 3:
        d = np.diff(values)
        if np.allclose(d, d[0]):
            return f'{values[0]:g}..{values[-1]:g} step {d[0]:g}'
    return '[' + ', '.join(f'{x:g}' for x in values) + ']'
