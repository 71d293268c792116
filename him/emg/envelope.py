"""The envelope and the threshold of the paper's segmentation (Eq. 12–13); see :mod:`him.emg.segmentation`.

:func:`calibrate_threshold` is Eq. 12 on a rest sample; :func:`moving_rms` is the root of Eq. 13's moving
power of the across-channel sum, computed in exact integer arithmetic so that a stream cut into chunks
gives the same envelope as the whole signal. How the equations are read is documented in
:mod:`him.emg.segmentation`; how the threshold is clipped in µV and in counts of unknown unit, in
:mod:`him.emg.calibration`.
"""

from __future__ import annotations

import logging

import numpy as np
import numpy.typing as npt

from him._validation import check_emg, check_positive, check_real, check_sampling_rate
from him.errors import InvalidInputError

__all__ = [
    "CALIBRATION_S",
    "MAX_SUM_UV",
    "MAX_WINDOW_SAMPLES",
    "REST_CLIP",
    "REST_CLIP_QUANTILES",
    "STEPS_PER_UV",
    "THRESHOLD_RANGE_UV",
    "MovingPower",
    "calibrate_threshold",
    "check_clip_range",
    "check_sum_signal",
    "clip_threshold",
    "duration_samples",
    "eq12_threshold",
    "moving_rms",
    "rest_envelope",
    "sum_channels",
]

logger = logging.getLogger(__name__)

CALIBRATION_S = 3.0
"""Length of the rest sample from which Eq. 12 computes the threshold, s."""
THRESHOLD_RANGE_UV = (30.0, 100.0)
"""The paper's allowed range of the threshold T, µV of the sum-signal amplitude."""
REST_CLIP = "rest"
"""``clip_uV`` value that clips T to quantiles of the rest's own envelope (unit unknown, e.g. counts)."""
REST_CLIP_QUANTILES = (50.0, 80.0)
"""Percentiles of the rest envelope between which :data:`REST_CLIP` keeps T (see
:mod:`him.emg.calibration`)."""

STEPS_PER_UV = 4.0
"""Resolution of the sum signal in the exact envelope arithmetic: it is rounded to 1/4 µV."""
MAX_SUM_UV = 1e6
"""Largest |channel sum| accepted, µV: beyond 1 V the input cannot be sEMG in µV, and the bound keeps
the exact int64 window sums far from overflow."""
MAX_WINDOW_SAMPLES = 2**62 // int((MAX_SUM_UV * STEPS_PER_UV) ** 2)
"""Longest moving-power window, samples, whose int64 sums cannot overflow."""


def duration_samples(seconds: float, fs: float) -> int:
    """``seconds`` as a whole number of samples at ``fs`` (half up), at least 1 and at most 2**62."""
    return max(1, int(min(seconds * fs, 2.0**62) + 0.5))


def check_sum_signal(u: np.ndarray, offset: int = 0) -> None:
    """Raise unless every sample of the channel sum ``u`` (n,) µV is within ±:data:`MAX_SUM_UV`.

    ``offset`` is the stream sample of ``u[0]``, for the message.
    """
    if not u.size or (-MAX_SUM_UV <= u.min() and u.max() <= MAX_SUM_UV):
        return
    big = np.flatnonzero(np.abs(u) > MAX_SUM_UV)
    if big.size:
        i = int(big[0])
        raise InvalidInputError(
            f"the channel sum is {u[i]:.4g} µV at stream sample {offset + i}; "
            f"beyond ±{MAX_SUM_UV:.0e} µV the input cannot be sEMG in µV"
        )


def sum_channels(x: np.ndarray) -> np.ndarray:
    """Across-channel sum (n,) float64, added channel by channel in a fixed order."""
    u = x[:, 0].astype(np.float64)
    for j in range(1, x.shape[1]):
        u += x[:, j]
    return u


def eq12_threshold(a: np.ndarray) -> float:
    """Eq. 12 on one rest sample of the sum-signal amplitude ``a = |u|`` (n,) ≥ 0, before any clip.

    ``T = 3·mean(a)`` if ``max(a) > 30·mean(a)`` (a few spikes dominate), else ``T = max(a)/3``.
    """
    mean, peak = float(a.mean()), float(a.max())
    return 3.0 * mean if peak > 30.0 * mean else peak / 3.0


def clip_threshold(
    raw: float,
    n_channels: int,
    clip_uV: tuple[float, float] | str | None,
    rest_envelope: np.ndarray | None,
    *,
    peak: float,
    sample: str,
) -> float:
    """Eq. 12's ``raw`` threshold after the clip ``clip_uV``.

    Args:
        raw: the threshold of :func:`eq12_threshold`, µV (or counts).
        n_channels: channels summed into the sum signal.
        clip_uV: (low, high) per channel, µV: T is clipped to ``[low, high]·√C``; :data:`REST_CLIP`: T
            is clipped to the percentiles :data:`REST_CLIP_QUANTILES` of ``rest_envelope``; None: unclipped.
        rest_envelope: the moving RMS of the sum signal over rest (:data:`REST_CLIP` only).
        peak: the largest ``|u|`` of the rest sample, for the message about a flat one.
        sample: what the rest sample was (``"first 12000 samples"``), for that message.

    Raises:
        InvalidInputError: a flat rest sample with no clip, or with the rest clip (nothing can be
            calibrated: the threshold would be 0).
    """
    if clip_uV == REST_CLIP:
        low, high = (float(v) for v in np.percentile(rest_envelope, REST_CLIP_QUANTILES))
    else:
        k = float(np.sqrt(n_channels))
        low, high = (v * k for v in check_clip_range(clip_uV))
    threshold = min(max(raw, low), high)
    if not threshold > 0.0:
        raise InvalidInputError(
            f"the rest sample ({sample}, {n_channels} channel(s)) is flat: its largest |channel sum| is "
            f"{peak:.3g} µV, so Eq. 12 gives a threshold of 0 and nothing can be calibrated; calibrate on "
            "a recording of rest with its noise, pass threshold_uV, or keep clip_uV (e.g. the paper's "
            f"{THRESHOLD_RANGE_UV}) so that the threshold is clipped up to its lower bound"
        )
    if threshold != raw:
        logger.info("Eq. 12 threshold %.1f clipped to %.1f", raw, threshold)
    return threshold


def calibrate_threshold(
    rest_sample_uV: npt.ArrayLike,
    fs: float,
    *,
    duration_s: float = CALIBRATION_S,
    clip_uV: tuple[float, float] | str | None = THRESHOLD_RANGE_UV,
    window_s: float = 0.05,
) -> float:
    """Segmentation threshold T of Eq. 12 from the first ``duration_s`` of a rest sample.

    Args:
        rest_sample_uV: (n, C) sEMG at rest, µV (or counts); only the first ``duration_s`` seconds are
            used (all of it when shorter).
        fs: sampling rate, Hz.
        duration_s: length of the calibration sample, s (the paper's 3 s).
        clip_uV: allowed (low, high) range of T for one channel, µV: the threshold of the sum of ``C``
            channels is clipped to ``clip_uV · √C``; :data:`REST_CLIP` (``"rest"``) clips it to the
            50th–80th percentiles of the sample's own envelope, for signals of unknown unit such as raw
            counts (see :mod:`him.emg.calibration`); ``None`` leaves it unclipped.
        window_s: the envelope window of the rest clip, s (the segmenter's ``window_s``).

    Returns:
        T in µV (or counts) of the across-channel sum signal.

    Raises:
        InvalidInputError: bad shape or dtype, fewer than 2 samples, more channels than samples (a
            channels-first array), a non-finite sample (named by sample and channel), ``fs`` outside
            1 Hz – 1 MHz, a non-positive ``duration_s`` or one shorter than 2 samples, a malformed or
            empty clip range, or — with ``clip_uV=None`` or ``"rest"`` — a flat rest sample (a channel
            sum of 0 throughout, or too small for float64 to average), from which no threshold can be
            calibrated. The arguments are checked before the samples.
    """
    fs = check_sampling_rate(fs)
    duration_s = check_positive(duration_s, "duration_s")
    check_clip_range(clip_uV)
    window = duration_samples(check_positive(window_s, "window_s"), fs)
    n_calibration = int(min(duration_s * fs, 2.0**62) + 0.5)
    if n_calibration < 2:
        raise InvalidInputError(
            f"duration_s = {duration_s:g} s is {n_calibration} sample(s) at {fs:g} Hz; calibration needs at "
            "least 2"
        )
    x = check_emg(rest_sample_uV, "rest_sample_uV", min_samples=2, needs="calibration needs")
    n = min(x.shape[0], n_calibration)
    if n < duration_s * fs - 0.5:
        logger.info("calibrating on %.2f s of rest instead of %.2f s", n / fs, duration_s)
    u = sum_channels(x[:n])
    a = np.abs(u)
    envelope = rest_envelope(u, window) if clip_uV == REST_CLIP else None
    return clip_threshold(
        eq12_threshold(a), x.shape[1], clip_uV, envelope, peak=float(a.max()), sample=f"first {n} samples"
    )


def rest_envelope(u: np.ndarray, window: int) -> np.ndarray:
    """Moving RMS of a rest stretch ``u`` (n,) of the sum signal at its full windows (all of it when
    shorter than one window): the values the rest clip takes its percentiles of."""
    r = MovingPower(window).rms(u, 0)
    return r[window - 1 :] if u.shape[0] >= window else r


def check_clip_range(clip_uV: object) -> tuple[float, float]:
    """``clip_uV`` as (low, high) µV with 0 < low ≤ high < ∞; (0, ∞) for ``None`` and for ``"rest"``."""
    if clip_uV is None or (isinstance(clip_uV, str) and clip_uV == REST_CLIP):
        return 0.0, np.inf
    expected = (
        f"clip_uV must be (low, high) µV with 0 < low ≤ high < inf, {REST_CLIP!r} or None; got {clip_uV!r}"
    )
    if isinstance(clip_uV, (str, bytes)) or not hasattr(clip_uV, "__len__") or len(clip_uV) != 2:
        raise InvalidInputError(expected)
    try:
        low = check_real(clip_uV[0], "clip_uV low", low=0.0, low_open=True, unit="µV")
        high = check_real(clip_uV[1], "clip_uV high", low=0.0, low_open=True, unit="µV")
    except InvalidInputError:
        raise InvalidInputError(expected) from None
    if low > high:
        raise InvalidInputError(expected)
    return low, high


class MovingPower:
    """Moving power of Eq. 13 over ``window`` samples, exact across chunks (int64 window sums)."""

    def __init__(self, window: int) -> None:
        self.window = window
        self.reset()

    def reset(self) -> None:
        self._tail = np.zeros(self.window, dtype=np.int64)  # q of the last `window` samples
        self._sum = 0

    def sums(self, u: np.ndarray, offset: int, *, checked: bool = False) -> np.ndarray:
        """Window sums (n,) int64 of the squared, quantised samples for the next samples ``u`` (n,) µV.

        ``sqrt(sums / window) / STEPS_PER_UV`` is the moving RMS. Raises InvalidInputError for a sample
        beyond ±:data:`MAX_SUM_UV` (the state is then unchanged); ``checked``: the caller has checked.
        """
        if not checked:
            check_sum_signal(u, offset)
        n, w = u.shape[0], self.window
        scaled = np.multiply(u, STEPS_PER_UV)
        q = np.rint(scaled, out=scaled).astype(np.int64)
        q *= q
        d = np.empty_like(q)  # d[i] = q[i] − (q of the sample that leaves the window)
        if n <= w:
            np.subtract(q, self._tail[:n], out=d)
            self._tail = np.concatenate([self._tail[n:], q])
        else:
            np.subtract(q[:w], self._tail, out=d[:w])
            np.subtract(q[w:], q[:-w], out=d[w:])
            self._tail = q[-w:].copy()
        np.cumsum(d, out=d)
        if self._sum:
            d += self._sum
        self._sum = int(d[-1]) if n else self._sum
        return d

    def rms(self, u: np.ndarray, offset: int) -> np.ndarray:
        """Moving RMS ``sqrt(F_p)`` (n,) µV of the next samples ``u`` (n,) µV of the sum signal.

        Raises:
            InvalidInputError: a sample beyond ±:data:`MAX_SUM_UV` (the state is then unchanged).
        """
        return np.sqrt(self.sums(u, offset) / self.window) / STEPS_PER_UV


def moving_rms(emg_uV: npt.ArrayLike, fs: float, window_s: float = 0.05) -> np.ndarray:
    """The envelope the segmenter thresholds: moving RMS of the channel sum, (n,) µV (Eq. 13, rooted).

    Raises:
        InvalidInputError: as :func:`segment`: bad ``fs`` or ``window_s`` (checked first), a bad shape,
            dtype or sample, more channels than samples, or a channel sum beyond ±1e6 µV.
    """
    window = duration_samples(check_positive(window_s, "window_s"), check_sampling_rate(fs))
    if window > MAX_WINDOW_SAMPLES:
        raise InvalidInputError(f"window_s is {window} samples; at most {MAX_WINDOW_SAMPLES} are supported")
    x = check_emg(emg_uV, "emg_uV")
    if x.shape[0] == 0:
        return np.zeros(0)
    return MovingPower(window).rms(sum_channels(x), 0)
