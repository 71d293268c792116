"""Quantisation of sEMG in µV to the int16 counts of the recording format.

The recording format stores ``emg`` as int16 counts with one ``scale_uV`` (µV per count) for every
channel. :func:`quantise_uV` chooses that scale so that nothing clips and no precision worth having is
lost:

1. Data on a grid (integer ADC counts times a gain: EDF/BDF digital values, int16 LSL streams, CSV
   exports of integer samples) are stored at the grid step when their range fits int16: lossless.
   The step is the one the format states (EDF's gain) or, for floating-point data, one detected from
   the values (the common divisor of the gaps between distinct values, checked on every sample).
2. Otherwise the scale is the smallest that fits the peak into ±32767 (a multiple of the grid step
   when there is one): the rounding error is at most half a count, 1/65534 of the peak, far below
   the noise floor of any sEMG amplifier (about 1 µV RMS against peaks of 1–10 mV).
3. Before 2, a per-channel DC offset is removed (a whole number of grid steps) when it takes more
   than half of the range (24-bit BioSemi files carry tens of mV of electrode offset) or when
   removing it lets the data fit int16 at their grid step, so the counts spend their range on the
   signal.
   The offsets removed are returned and recorded, never silent.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from him.errors import InvalidInputError

__all__ = ["INT16_MAX", "Quantised", "detect_step", "quantise_uV"]

INT16_MAX = 32767
"""Largest count magnitude used (the symmetric int16 range, ±32767)."""

_GRID_TOL = 1e-4  # a value is on a grid if within 1e-4 of a step of a multiple of it
_SAMPLE_VALUES = 65536  # values drawn (evenly) to guess a grid step
_GAPS = 256  # distinct gaps between those values whose common divisor is the step
_DC_GAIN = 0.5  # remove offsets when they leave the signal less than half of the peak


class Quantised(NamedTuple):
    """What :func:`quantise_uV` returns.

    Attributes:
        counts: (n, C) int16.
        scale_uV: µV per count (> 0).
        offset_uV: (C,) float64 offsets removed per channel (zeros when none).
        max_error_uV: largest |counts * scale_uV + offset_uV - x| over all samples, µV.
        lossless: True when every sample is stored exactly (up to 1e-4 of a count).
    """

    counts: np.ndarray
    scale_uV: float
    offset_uV: np.ndarray
    max_error_uV: float
    lossless: bool


def detect_step(x: np.ndarray) -> float | None:
    """The grid step of ``x`` (every value a multiple of it), or None when the values are on no grid.

    Args:
        x: float64 values, any shape.

    Returns:
        The greatest common divisor (to float precision) of the gaps between the distinct values of
        an even sample of ``x``, if the range fits int16 at that step and every value of ``x`` lies
        within 1e-4 step of a multiple of it; else None.
    """
    flat = x.reshape(-1)
    peak = float(np.max(np.abs(flat))) if flat.size else 0.0
    if peak == 0.0:
        return None
    sample = np.unique(flat[:: max(1, flat.size // _SAMPLE_VALUES)])
    gaps = np.unique(np.diff(sample))
    tol = 1e-3 * peak / INT16_MAX  # a thousandth of the finest step int16 can hold
    gaps = gaps[gaps > tol]
    if gaps.size == 0:
        return None
    step = float(gaps[0])
    for g in gaps[1:_GAPS].tolist():
        step = _gcd(step, g, tol)
    if step <= tol or peak / step > INT16_MAX + 0.5:
        return None
    step = peak / float(np.rint(peak / step))  # the peak's count pins the step to float precision
    nice = float(f"{step:.10g}")  # 0.5 rather than 0.499999999998 when the grid is a round number
    return next((s for s in (nice, step) if _on_grid(flat, s)), None)


def _gcd(a: float, b: float, tol: float) -> float:
    """Greatest common divisor of two positive reals on a common grid (Euclid, nearest remainders)."""
    a, b = max(a, b), min(a, b)
    while b > tol:
        a, b = b, abs(a - b * round(a / b))
    return a


def _on_grid(x: np.ndarray, step: float) -> bool:
    r = x / step
    return bool(np.max(np.abs(r - np.rint(r)), initial=0.0) <= _GRID_TOL)


def quantise_uV(x: np.ndarray, *, step_uV: float | None = None, exact: bool = False) -> Quantised:
    """Quantise sEMG in µV to int16 counts (see the module docstring for the choice of scale).

    Args:
        x: (n, C) float64 sEMG, µV, finite.
        step_uV: the source's resolution, µV per count, when the format states it; None to detect it.
        exact: the scale must be ``step_uV`` and every sample on its grid (integer counts of unknown
            unit are stored as they are); raise instead of rescaling.

    Returns:
        A :class:`Quantised`.

    Raises:
        InvalidInputError: ``x`` is not 2-D or holds NaN or inf (the message counts them and names the
            first channel); with ``exact``, values off the grid or beyond ±32767 counts even after
            removing per-channel offsets.
    """
    if x.ndim != 2:
        raise InvalidInputError(f"EMG must be 2-D (n_samples, n_channels), got shape {x.shape}")
    finite = np.isfinite(x)
    if not finite.all():
        bad = int(x.size - np.count_nonzero(finite))
        channel = int(np.flatnonzero(~finite.all(axis=0))[0])
        raise InvalidInputError(
            f"EMG holds {bad} NaN or infinite sample(s) (first in channel {channel}); samples must be finite"
        )
    n_ch = x.shape[1]
    zero = np.zeros(n_ch)
    step = step_uV if step_uV is not None else (None if exact else detect_step(x))
    if exact and step is None:
        raise InvalidInputError("exact quantisation needs the step (µV per count)")
    if step is not None and exact and not _on_grid(x, step):
        worst = float(np.max(np.abs(x / step - np.rint(x / step))))
        raise InvalidInputError(
            f"EMG values are not integer multiples of {step:g} (off by up to {worst:.3g} of a count)"
        )
    peak = float(np.max(np.abs(x), initial=0.0))
    if peak == 0.0:
        return Quantised(np.zeros(x.shape, np.int16), float(step or 1.0), zero, 0.0, True)
    offset, removed = zero, False
    if step is None or peak / step > INT16_MAX + 0.5:
        centre = (x.max(axis=0) + x.min(axis=0)) / 2
        if step is not None:
            centre = np.rint(centre / step) * step  # keep the samples on the grid
        centred_peak = float(np.max(np.abs(x - centre)))
        fits = step is not None and centred_peak / step <= INT16_MAX + 0.5
        if fits or centred_peak < _DC_GAIN * peak:
            offset, peak, removed = centre, centred_peak, True
    if step is not None and peak / step <= INT16_MAX + 0.5:
        scale = step
    elif exact:
        raise InvalidInputError(
            f"EMG spans ±{peak / step:.0f} counts even after removing per-channel offsets; int16 holds "
            f"±{INT16_MAX}"
        )
    elif step is not None:
        scale = step * np.ceil(peak / (INT16_MAX * step))
    else:
        scale = peak / INT16_MAX
    shifted = x - offset if removed else x
    counts = np.clip(np.rint(shifted / scale), -INT16_MAX, INT16_MAX).astype(np.int16)
    err = float(np.max(np.abs(counts * scale - shifted)))
    lossless = bool(err <= _GRID_TOL * scale)
    return Quantised(counts, float(scale), np.asarray(offset, np.float64), err, lossless)
