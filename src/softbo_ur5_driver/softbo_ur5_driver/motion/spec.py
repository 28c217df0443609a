"""A motion = a family and its parameters, and its small JSON "motion file" (versioned).

Families (docs/motion.md):
- `trapezoid`: the paper's move, three stop-at-corner linear legs at (v, a); the default, and
  the (v, a) grid is exactly this family;
- `zv`, `zvd`, `zvdd`, `ei`: the same (v, a) move convolved with an input shaper tuned to the
  hand's ringing mode (`shaper_frequency_hz`, the damped frequency, and `shaper_damping_ratio`).

A motion file:

    {"schema": "softbo.motion", "version": 1, "family": "zvd",
     "velocity_mm_s": 900, "acceleration_mm_s2": 3700,
     "shaper_frequency_hz": 2.85, "shaper_damping_ratio": 0.011}

`trapezoid` takes no shaper fields. Unknown keys, a newer version and missing fields are
refused with what is allowed, never guessed.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Any, Dict, Mapping

from .shapers import SHAPERS, Shaper, make_shaper

SCHEMA = "softbo.motion"
SCHEMA_VERSION = 1
TRAPEZOID = "trapezoid"
FAMILIES = (TRAPEZOID,) + SHAPERS
_COMMON = ("velocity_mm_s", "acceleration_mm_s2")
_SHAPER_FIELDS = ("shaper_frequency_hz", "shaper_damping_ratio")


class MotionError(ValueError):
    """A motion (or motion file) is malformed; the message says what is allowed."""


@dataclass(frozen=True)
class MotionSpec:
    family: str = TRAPEZOID
    velocity_mm_s: float = 0.0
    acceleration_mm_s2: float = 0.0
    shaper_frequency_hz: float = 0.0      # damped frequency of the mode to cancel (shaped only)
    shaper_damping_ratio: float = 0.0     # its viscous damping ratio (shaped only)

    def __post_init__(self):
        if self.family not in FAMILIES:
            raise MotionError(f"unknown motion family {self.family!r}; allowed: {', '.join(FAMILIES)}")
        for name in _COMMON + _SHAPER_FIELDS:
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise MotionError(f"{name} must be a number, got {value!r}")
            if not math.isfinite(float(value)):
                raise MotionError(f"{name} must be finite, got {value!r}")
            object.__setattr__(self, name, float(value))
        if self.family == TRAPEZOID:
            if self.shaper_frequency_hz != 0.0 or self.shaper_damping_ratio != 0.0:
                raise MotionError("a trapezoid motion has no shaper: shaper_frequency_hz and "
                                  "shaper_damping_ratio must be 0 (or absent)")

    @property
    def shaped(self) -> bool:
        return self.family != TRAPEZOID

    @classmethod
    def plain(cls, velocity_mm_s: float, acceleration_mm_s2: float) -> "MotionSpec":
        return cls(TRAPEZOID, velocity_mm_s, acceleration_mm_s2)

    def shaper(self) -> Shaper:
        """The input shaper of a shaped family (ValueError, with the reason, if its tuning is bad)."""
        if not self.shaped:
            raise MotionError("a trapezoid motion has no shaper")
        return make_shaper(self.family, self.shaper_frequency_hz, self.shaper_damping_ratio)

    def to_dict(self) -> Dict[str, Any]:
        d: Dict[str, Any] = {"schema": SCHEMA, "version": SCHEMA_VERSION, "family": self.family,
                             "velocity_mm_s": self.velocity_mm_s,
                             "acceleration_mm_s2": self.acceleration_mm_s2}
        if self.shaped:
            d["shaper_frequency_hz"] = self.shaper_frequency_hz
            d["shaper_damping_ratio"] = self.shaper_damping_ratio
        return d

    def label(self) -> str:
        """Short text for logs: 'trapezoid v=700 a=2100' or 'zvd v=900 a=3700 f=2.85Hz z=0.011'."""
        text = f"{self.family} v={self.velocity_mm_s:g} a={self.acceleration_mm_s2:g}"
        if self.shaped:
            text += f" f={self.shaper_frequency_hz:.3f}Hz z={self.shaper_damping_ratio:.3f}"
        return text


def from_dict(d: Mapping[str, Any]) -> MotionSpec:
    """A MotionSpec from a motion file's object; MotionError says what is wrong."""
    if not isinstance(d, Mapping):
        raise MotionError(f"a motion must be a JSON object, got {type(d).__name__}")
    if d.get("schema") != SCHEMA:
        raise MotionError(f"not a motion file: 'schema' must be {SCHEMA!r}, got {d.get('schema')!r}")
    version = d.get("version")
    if isinstance(version, bool) or not isinstance(version, int) or not 1 <= version <= SCHEMA_VERSION:
        raise MotionError(f"motion file version {version!r} is not supported "
                          f"(this softbo reads versions 1..{SCHEMA_VERSION})")
    family = d.get("family")
    if family not in FAMILIES:
        raise MotionError(f"unknown motion family {family!r}; allowed: {', '.join(FAMILIES)}")
    allowed = {"schema", "version", "family", *_COMMON}
    if family != TRAPEZOID:
        allowed |= set(_SHAPER_FIELDS)
    unknown = sorted(set(d) - allowed)
    if unknown:
        raise MotionError(f"unknown key(s) {unknown} for family {family!r}; allowed: {sorted(allowed)}")
    missing = sorted(k for k in allowed - {"schema", "version", "family"} if k not in d)
    if missing:
        raise MotionError(f"motion file lacks {missing} (family {family!r})")
    return MotionSpec(family, *(d[k] for k in _COMMON),
                      *((d[k] for k in _SHAPER_FIELDS) if family != TRAPEZOID else ()))


def dumps(spec: MotionSpec) -> str:
    return json.dumps(spec.to_dict(), indent=2, sort_keys=False) + "\n"


def loads(text: str) -> MotionSpec:
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise MotionError(f"motion file is not valid JSON: {exc}") from None
    return from_dict(data)


def load(path: str) -> MotionSpec:
    with open(path, encoding="utf-8") as f:
        return loads(f.read())


def save(path: str, spec: MotionSpec) -> None:
    with open(path, "w", encoding="utf-8") as f:
        f.write(dumps(spec))
