"""The ringing's dominant frequency and damping, estimated from one trial's E_t series.

E_t is the L2 norm of the difference of consecutive frames (energy.py). For a small motion
d(t) of the scene, M_t - M_{t-1} is about grad(M) . d'(t) / fps, so E_t is about proportional to
the speed |d'(t)|: a swing d = A e^{-sigma t} sin(w t) gives E_t ~ A w e^{-sigma t} |cos(w t)|,
which oscillates at TWICE the swing's frequency and whose peaks decay as the amplitude does.
So:

- frequency: the strongest peak of the E_t spectrum (after removing its slow envelope) is
  2 f; the estimate is half of it. Nyquist of the E_t rate limits which swing it can see:
  f < fps / 4 (7.5 Hz at 30 fps). A faster mode (the simulated hand's 15 Hz axial one) aliases
  and is not reported; it needs a faster camera.
- damping: the peaks of E_t (one per half swing) are fitted with log(peak) = c - sigma t, and
  zeta = sigma / sqrt(sigma^2 + w^2): the equivalent viscous ratio over the window fitted.
  Dry friction makes the decay more linear than exponential, so this ratio depends on the
  window; `linear_decay_per_s` (the straight-line fit of the peaks, in E_t per s) says how
  far from exponential it is.

Plain numpy; no rclpy. Times in s (frame stamps), frequency in Hz.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional, Sequence

import numpy as np

MIN_FRAMES = 12  # at least ~two swing periods at 30 fps
MIN_PEAKS = 6  # three swing periods: a shorter ringing gives no trustworthy mode


@dataclass(frozen=True)
class RingingEstimate:
    ok: bool
    frequency_hz: float = math.nan  # the swing's (damped) frequency: half E_t's
    damping_ratio: float = math.nan  # equivalent viscous damping ratio
    decay_rate_per_s: float = math.nan  # sigma, of the amplitude envelope
    linear_decay_per_s: float = math.nan  # slope of a straight-line fit of E_t's peaks (E_t / s)
    peaks: int = 0
    frames: int = 0
    reason: str = ''

    def as_dict(self) -> dict:
        return {
            k: (None if isinstance(v, float) and math.isnan(v) else v)
            for k, v in self.__dict__.items()
        }


def _fail(reason: str, frames: int) -> RingingEstimate:
    return RingingEstimate(False, frames=frames, reason=reason)


def estimate_ringing(
    stamps_s: Sequence[float],
    energies: Sequence[Optional[float]],
    arrival_s: Optional[float] = None,
    min_frequency_hz: float = 1.0,
    floor: float = 0.0,
    energy_exponent: float = 1.0,
) -> RingingEstimate:
    """The dominant swing mode from E_t (frames after arrival_s; None energies are skipped).

    floor: E_t peaks at or below it (the camera's E_th, say) are left out of the damping fit,
    since sensor noise and the creep at the end are not the mode's decay. energy_exponent: p
    in E_t ~ amplitude^p (1 for small motions; where whole edges move between frames E_t grows
    more slowly, and a p below 1 corrects the damping for it, docs/camera.md).
    """
    if not (math.isfinite(energy_exponent) and energy_exponent > 0):
        raise ValueError(f'energy_exponent must be > 0, got {energy_exponent!r}')
    t = np.asarray(
        [s for s, e in zip(stamps_s, energies, strict=False) if e is not None], dtype=float
    )
    e = np.asarray([e for e in energies if e is not None], dtype=float)
    if arrival_s is not None:
        keep = t >= arrival_s
        t, e = t[keep], e[keep]
    above = np.flatnonzero(e > floor)
    if len(above):  # the ringing's frames: up to the last one above the floor
        t, e = t[: above[-1] + 2], e[: above[-1] + 2]
    n = len(t)
    if n < MIN_FRAMES:
        return _fail(f'{n} frames of E_t after the arrival; need at least {MIN_FRAMES}', n)
    dt = np.diff(t)
    if np.any(dt <= 0):
        return _fail('frame stamps must increase', n)
    period = float(np.median(dt))
    if np.max(np.abs(dt - period)) > 0.25 * period:
        return _fail(f'frames are not evenly spaced (gaps {dt.min():.4f}..{dt.max():.4f} s)', n)
    fps = 1.0 / period
    # remove the slow envelope: a centred moving average over the slowest E_t period searched
    w = max(3, int(round(fps / (2.0 * min_frequency_hz))) | 1)
    pad = np.pad(e, w // 2, mode='edge')
    slow = np.convolve(pad, np.ones(w) / w, mode='valid')
    x = (e - slow) * np.hanning(n)
    nfft = 1 << int(math.ceil(math.log2(n * 16)))
    spec = np.abs(np.fft.rfft(x, nfft))
    freqs = np.fft.rfftfreq(nfft, period)
    band = freqs >= 2.0 * min_frequency_hz
    if not np.any(band) or spec[band].max() <= 0:
        return _fail('E_t has no oscillation', n)
    i = int(np.flatnonzero(band)[np.argmax(spec[band])])
    if 0 < i < len(spec) - 1:  # parabolic refinement of the peak
        a, b, c = spec[i - 1], spec[i], spec[i + 1]
        denom = a - 2 * b + c
        shift = 0.5 * (a - c) / denom if denom != 0 else 0.0
    else:
        shift = 0.0
    f_e = (i + shift) * (freqs[1] - freqs[0])
    f = 0.5 * float(f_e)
    # damping from E_t's peaks, at least 0.6 of an E_t period apart
    min_gap = max(1, int(0.6 * fps / f_e))
    peaks = []
    for k in range(1, n - 1):
        if e[k] >= e[k - 1] and e[k] > e[k + 1] and e[k] > floor:
            if peaks and k - peaks[-1] < min_gap:
                if e[k] > e[peaks[-1]]:
                    peaks[-1] = k
                continue
            peaks.append(k)
    if len(peaks) < MIN_PEAKS:
        return RingingEstimate(
            False,
            f,
            frames=n,
            peaks=len(peaks),
            reason=f'{len(peaks)} peaks of E_t above {floor:g}; need {MIN_PEAKS} for the damping',
        )
    tp, ep = t[peaks], e[peaks]
    spacing = float(np.median(np.diff(tp)))
    if abs(spacing * f_e - 1.0) > 0.25:
        return RingingEstimate(
            False,
            f,
            frames=n,
            peaks=len(peaks),
            reason=f"E_t's peaks come every {spacing:.3f} s, not every 1/(2f) = "
            f'{1 / f_e:.3f} s: no single dominant mode',
        )
    slope, _ = np.polyfit(tp, np.log(ep), 1)
    sigma = max(0.0, -float(slope)) / energy_exponent
    omega = 2.0 * math.pi * f
    zeta = sigma / math.sqrt(sigma * sigma + omega * omega)
    lin = float(np.polyfit(tp, ep, 1)[0])
    return RingingEstimate(True, f, zeta, sigma, lin, len(peaks), n)
