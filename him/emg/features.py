"""The six time-domain sEMG features of the paper's Table 2, per channel, for segments and sliding windows.

Definitions (``x_i`` is one channel in µV, ``N`` the number of samples in the segment or window):

===== ======================================================================== =========
name  definition                                                               unit
===== ======================================================================== =========
MAV   ``(1/N) Σ_{i=1..N} |x_i|``                                               µV
WL    ``Σ_{i=1..N-1} |x_{i+1} − x_i|``                                         µV
RMS   ``sqrt((1/N) Σ_{i=1..N} x_i²)``                                           µV
AAC   ``(1/(N−1)) Σ_{i=1..N-1} |x_{i+1} − x_i|``                                µV
ZC    ``#{i ≤ N−1 : x_i · x_{i+1} < 0  and  |x_i − x_{i+1}| ≥ ε_ZC}``           count
SSC   ``#{2 ≤ i ≤ N−1 : (x_i − x_{i−1})(x_i − x_{i+1}) > 0  and  ≥ ε_SSC²}``   count
===== ======================================================================== =========

The paper's ZC and SSC rows are garbled in print; these are the standard definitions of Hudgins et al.
(1993), as collected by Phinyomark et al. (2012). ZC counts strict sign changes (a sample that is
exactly 0 never makes a crossing) whose step is at least ``ε_ZC`` µV. SSC counts local maxima and
minima: the product of the two slopes is in µV², so it is compared with ``ε_SSC²`` (``ε_SSC`` in µV):
a slope sign change counts when the geometric mean of its two slope magnitudes reaches ``ε_SSC``.
With ``ε = 0`` both features count every strict sign change. Defaults: :data:`ZC_EPS_UV` and
:data:`SSC_EPS_UV` = 2 µV, below the few-µV rest noise of surface electrodes and above the usual ADC
step; the paper does not state its ε. Either threshold may also be a (C,) array of one per channel:
for sEMG of unknown unit (raw counts), :func:`eps_from_rest` sets them relative to each channel's rest
noise, ``ε = EPS_REST_FACTOR · σ_rest`` with :data:`EPS_REST_FACTOR` = 0.5: as 2 µV is about half the
few-µV rest noise of surface electrodes, half of the rest RMS, whatever the unit. On the real Myo
recordings (8-bit counts, rest RMS 2–17 counts per channel; cross-session windows of the five
participants with three sessions, as in ``benchmarks/bench_recognition.py``) the ADAG window accuracy
is 83.4 % with ε = 2 counts and 83.4–83.7 % with ε = 0.25, 0.5 or 1 × σ_rest (LDA 81.2 % and
81.3–82.5 %): near the noise, the counts of sEMG in motion depend little on ε. What the relative ε
buys is that the thresholds follow the scale of the counts (for a 16-bit converter 2 counts lie far
below the noise, and ε = 0 counts the noise's own crossings). WL, ZC
and SSC are sums, so for segments of different lengths they grow with duration, as in the paper.

For a fixed window AAC = WL/(N−1): the two columns are collinear. Both are kept because the paper keeps
both; a linear model sees one redundant direction, the RBF SVM of the paper is unaffected.

Column order is feature-major: all channels of the first feature, then all channels of the next
(``MAV_ch0 … MAV_ch15, WL_ch0 …``); :func:`feature_names` gives the labels.

Every feature is a sum over one per-sample *term* (``|x|``, ``x²``, ``|Δx|``, a crossing indicator, a
slope-change indicator) followed by a normalisation. A segment sums the terms once. Sliding windows cut
the terms into blocks of one window's length ``L``: a window starting at offset ``r`` of block ``b`` is
the tail of block ``b`` from ``r`` plus the head of block ``b + 1`` up to ``r``, and both are sums of
the window's own terms only (the blocks are summed between the offsets at which windows start, then
accumulated within each block). No sum ever holds a sample outside its window, so a window's value
does not depend on what came before it — a spike of 1e12 µV leaves the later windows exact, where a
running sum over the whole signal would absorb them — and the cost is still O(n_samples · n_channels)
whatever the overlap, with no Python loop per window. Counts are summed in exact int64.

Every sEMG input passes :func:`him._validation.check_emg`: (n_samples, n_channels) of integers or
reals, at most 256 channels and at least as many samples per segment (or window) as channels — a
channels-first array is refused with a message saying so — and every sample finite with
``|x| ≤ 1e100`` (in any unit), below which all sums stay finite.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np
import numpy.typing as npt

from him._validation import (
    MAX_EMG_ABS,
    check_emg,
    check_emg_shape,
    check_emg_values,
    check_positive,
    check_real,
    check_sampling_rate,
    format_choices,
)
from him.emg.feature_sums import TERM_LAG, FeatureTerms, fused_totals, segment_totals, window_sums
from him.errors import InvalidInputError

__all__ = [
    "DEFAULT_FEATURES",
    "EPS_REST_FACTOR",
    "FEATURES",
    "SSC_EPS_UV",
    "ZC_EPS_UV",
    "Feature",
    "check_feature_eps",
    "eps_from_rest",
    "feature_names",
    "segment_features",
    "window_features",
    "window_starts",
]

ZC_EPS_UV = 2.0
"""Default ZC threshold ε_ZC on the step ``|x_i − x_{i+1}|``, µV."""
SSC_EPS_UV = 2.0
"""Default SSC threshold ε_SSC, µV; the slope product (µV²) is compared with its square."""
EPS_REST_FACTOR = 0.5
"""ZC/SSC threshold relative to the rest noise, ``ε = EPS_REST_FACTOR · σ_rest`` (:func:`eps_from_rest`)."""

Eps = float | np.ndarray
"""A ZC or SSC threshold: one number (µV) for every channel, or a (C,) array of one per channel."""

DEFAULT_FEATURES: tuple[str, ...] = ("MAV", "WL", "RMS", "AAC", "ZC", "SSC")
"""The paper's six features (Table 2), in the order of its table."""


def _mean(total: np.ndarray, n: int) -> np.ndarray:
    return total / n


def _root_mean(total: np.ndarray, n: int) -> np.ndarray:
    return np.sqrt(np.maximum(total, 0.0) / n)


def _mean_of_pairs(total: np.ndarray, n: int) -> np.ndarray:
    return total / (n - 1)


def _as_is(total: np.ndarray, n: int) -> np.ndarray:
    return total.astype(np.float64, copy=False)


@dataclass(frozen=True)
class Feature:
    """One time-domain feature: a per-sample term summed over the segment, then normalised.

    Attributes:
        name: the paper's abbreviation (``"MAV"``).
        term: which per-sample term is summed (``"abs"``, ``"square"``, ``"abs_diff"``,
            ``"zero_cross"``, ``"slope_change"``).
        finish: ``finish(total, n_samples) -> value``, from the (…, C) sums to the feature.
        unit: ``"µV"`` or ``"count"``.
        description: the definition in one line.

    Calling a feature on ``emg_uV`` (n, C) returns its (C,) values.
    """

    name: str
    term: str
    finish: Callable[[np.ndarray, int], np.ndarray]
    unit: str
    description: str

    def __call__(
        self, emg_uV: npt.ArrayLike, *, zc_eps_uV: Eps = ZC_EPS_UV, ssc_eps_uV: Eps = SSC_EPS_UV
    ) -> np.ndarray:
        """Feature per channel of a segment ``emg_uV`` (n, C) µV → (C,) float64."""
        zc_eps, ssc_eps = (
            check_feature_eps(zc_eps_uV, "zc_eps_uV"),
            check_feature_eps(ssc_eps_uV, "ssc_eps_uV"),
        )
        totals, n = _totals(emg_uV, {self.term}, zc_eps, ssc_eps, MAX_EMG_ABS)
        return self.finish(totals[self.term], n)


FEATURES: Mapping[str, Feature] = MappingProxyType(
    {
        f.name: f
        for f in (
            Feature("MAV", "abs", _mean, "µV", "mean absolute value"),
            Feature("WL", "abs_diff", _as_is, "µV", "waveform length, sum of |x_{i+1} − x_i|"),
            Feature("RMS", "square", _root_mean, "µV", "root mean square"),
            Feature("AAC", "abs_diff", _mean_of_pairs, "µV", "average amplitude change, WL/(N−1)"),
            Feature("ZC", "zero_cross", _as_is, "count", "zero crossings with step ≥ ε_ZC"),
            Feature("SSC", "slope_change", _as_is, "count", "slope sign changes, slope product ≥ ε_SSC²"),
        )
    }
)
"""Feature name → :class:`Feature`; the valid names for ``names`` arguments."""


def _resolve(names: str | Iterable[str]) -> tuple[Feature, ...]:
    """The features called ``names``; raise on unknown, repeated or no names, or names not strings."""
    if isinstance(names, str):
        listed: tuple[object, ...] = (names,)
    else:
        try:
            listed = tuple(names)
        except TypeError:
            raise InvalidInputError(
                f"names must be a feature name or an iterable of them, got {names!r}; "
                f"expected some of: {format_choices(FEATURES)}"
            ) from None
    if not listed:
        raise InvalidInputError(f"names is empty; expected some of: {format_choices(FEATURES)}")
    unknown = [n for n in listed if not isinstance(n, str) or n not in FEATURES]
    if unknown:
        raise InvalidInputError(
            f"unknown feature name(s) {format_choices(repr(n) for n in unknown)}; "
            f"expected some of: {format_choices(FEATURES)}"
        )
    repeated = sorted({str(n) for n in listed if listed.count(n) > 1})
    if repeated:
        raise InvalidInputError(f"feature name(s) {format_choices(repeated)} given more than once")
    return tuple(FEATURES[str(n)] for n in listed)


def check_feature_eps(value: object, name: str) -> Eps:
    """A ZC or SSC threshold: a finite real number ≥ 0 µV, or a (C,) array of them."""
    if type(value) is float and 0.0 <= value < np.inf:
        return value  # the common case, without the general checks
    if np.ndim(value) == 0:
        return check_real(value, name, low=0.0, unit="µV")
    a = np.asarray(value)
    if a.ndim != 1 or a.dtype.kind not in "iuf":
        raise InvalidInputError(
            f"{name} must be a number ≥ 0 µV or a (n_channels,) array of them, got an array of shape "
            f"{a.shape} and dtype {a.dtype}"
        )
    if not np.isfinite(a).all() or (a < 0).any():
        bad = int(np.flatnonzero(~np.isfinite(a) | (a < 0))[0])
        raise InvalidInputError(f"{name}[{bad}] = {a[bad]}; every threshold must be finite and ≥ 0 µV")
    return a.astype(np.float64)


def _match_channels(x: np.ndarray, *eps: tuple[Eps, str]) -> None:
    for value, name in eps:
        if isinstance(value, np.ndarray) and value.size != x.shape[1]:
            raise InvalidInputError(
                f"{name} has {value.size} values; emg_uV has {x.shape[1]} channels "
                "(one threshold per channel)"
            )


def eps_from_rest(rest_rms_uV: npt.ArrayLike, factor: float = EPS_REST_FACTOR) -> np.ndarray:
    """ZC/SSC thresholds relative to the rest noise: ``factor · rest_rms_uV``, (C,) float64.

    Args:
        rest_rms_uV: (C,) RMS of each channel at rest (high-passed), in the unit of the sEMG.
        factor: ε in units of the rest RMS (:data:`EPS_REST_FACTOR`).
    """
    r = np.asarray(rest_rms_uV, dtype=np.float64)
    if r.ndim != 1 or not np.isfinite(r).all() or (r < 0).any():
        raise InvalidInputError(f"rest_rms_uV must be (C,) finite values ≥ 0, got {r!r:.80}")
    return check_real(factor, "factor", low=0.0) * r


def _totals(
    emg_uV: npt.ArrayLike, keys: set[str], zc_eps: Eps, ssc_eps: Eps, max_abs: float
) -> tuple[dict[str, np.ndarray], int]:
    """Term totals of one segment (≥ 2 samples) and its length: one compiled pass when it can, else
    the checked numpy path (which raises on bad samples)."""
    x = check_emg_shape(emg_uV, "emg_uV", min_samples=2, needs="the features need")
    _match_channels(x, (zc_eps, "zc_eps_uV"), (ssc_eps, "ssc_eps_uV"))
    totals = fused_totals(x, zc_eps, ssc_eps, max_abs)
    if totals is None:
        x = np.asarray(check_emg_values(x, "emg_uV", max_abs=max_abs), dtype=np.float64)
        totals = segment_totals(x, keys, zc_eps, ssc_eps)
    return totals, x.shape[0]


def _as_emg(emg_uV: npt.ArrayLike, min_samples: int, samples_per_window: int | None = None) -> np.ndarray:
    """``emg_uV`` as (n, C) float64 after :func:`him._validation.check_emg`."""
    x = check_emg(
        emg_uV,
        "emg_uV",
        min_samples=min_samples,
        samples_per_window=samples_per_window,
        needs="the features need",
    )
    return np.asarray(x, dtype=np.float64)


def feature_names(names: str | Iterable[str] = DEFAULT_FEATURES, n_channels: int = 16) -> list[str]:
    """Column labels in feature-major order: ``["MAV_ch0", …, "MAV_ch{C-1}", "WL_ch0", …]``."""
    feats = _resolve(names)
    integral = isinstance(n_channels, (int, np.integer)) or (
        isinstance(n_channels, (float, np.floating)) and float(n_channels).is_integer()
    )
    if isinstance(n_channels, (bool, np.bool_)) or not integral or n_channels < 1:
        raise InvalidInputError(f"n_channels must be an integer ≥ 1, got {n_channels!r}")
    return [f"{f.name}_ch{j}" for f in feats for j in range(int(n_channels))]


def segment_features(
    emg_uV: npt.ArrayLike,
    names: str | Iterable[str] = DEFAULT_FEATURES,
    *,
    zc_eps_uV: Eps = ZC_EPS_UV,
    ssc_eps_uV: Eps = SSC_EPS_UV,
    max_abs: float = MAX_EMG_ABS,
) -> np.ndarray:
    """Features of one whole segment.

    Args:
        emg_uV: (N, C) sEMG of the segment, µV, N ≥ 2, in any integer or real dtype (int16 counts and
            float32 are read as stored, in one compiled pass: :func:`him.emg.feature_sums.fused_totals`).
        names: feature names from :data:`FEATURES`, in output order.
        zc_eps_uV, ssc_eps_uV: thresholds ε of ZC and SSC, µV, one for all channels or a (C,) array
            (see the module docstring).
        max_abs: samples beyond ±``max_abs`` are refused (1e100 by default).

    Returns:
        (C · len(names),) float64, feature-major (labels from :func:`feature_names`).

    Raises:
        InvalidInputError: unknown names, a segment shorter than 2 samples, a non-finite sample or one
            beyond ±1e100 (the message names its sample and channel), a wrong shape or dtype, more
            channels than samples or than 256 (a channels-first array), or an ε that is not a number
            ≥ 0. The arguments are checked before the samples.
    """
    feats = _resolve(names)
    zc_eps, ssc_eps = check_feature_eps(zc_eps_uV, "zc_eps_uV"), check_feature_eps(ssc_eps_uV, "ssc_eps_uV")
    if not (type(max_abs) is float and 0.0 < max_abs <= MAX_EMG_ABS):
        max_abs = check_real(max_abs, "max_abs", low=0.0, low_open=True, high=MAX_EMG_ABS)
    totals, n = _totals(emg_uV, {f.term for f in feats}, zc_eps, ssc_eps, max_abs)
    return np.concatenate([f.finish(totals[f.term], n) for f in feats])


def _window_samples(fs: float, window_s: float, step_s: float) -> tuple[int, int]:
    fs = check_sampling_rate(fs)
    size = int(min(check_positive(window_s, "window_s") * fs, 2.0**62) + 0.5)
    step = max(1, int(min(check_positive(step_s, "step_s") * fs, 2.0**62) + 0.5))
    if size < 2:
        raise InvalidInputError(
            f"window_s={window_s} s at fs={fs} Hz is {size} sample(s); a window needs at least 2"
        )
    return size, step


def window_starts(n_samples: int, fs: float, window_s: float = 0.2, step_s: float = 0.05) -> np.ndarray:
    """First sample of each full window that :func:`window_features` uses: (n_windows,) int64.

    A window is ``round(window_s · fs)`` samples (≥ 2) and windows start every ``round(step_s · fs)``
    samples (≥ 1) from sample 0; a trailing partial window is not used. Window ``k`` covers samples
    ``[starts[k], starts[k] + size)``.
    """
    size, step = _window_samples(fs, window_s, step_s)
    if isinstance(n_samples, bool) or not isinstance(n_samples, (int, np.integer)) or n_samples < 0:
        raise InvalidInputError(f"n_samples must be an integer ≥ 0, got {n_samples!r}")
    if n_samples < size:
        raise InvalidInputError(
            f"signal has {n_samples} samples, shorter than one window of {size} samples "
            f"({window_s} s at {fs} Hz)"
        )
    return np.arange(0, int(n_samples) - size + 1, min(step, int(n_samples)), dtype=np.int64)


def window_features(
    emg_uV: npt.ArrayLike,
    fs: float,
    window_s: float = 0.2,
    step_s: float = 0.05,
    names: str | Iterable[str] = DEFAULT_FEATURES,
    *,
    zc_eps_uV: Eps = ZC_EPS_UV,
    ssc_eps_uV: Eps = SSC_EPS_UV,
) -> np.ndarray:
    """Features of sliding windows, vectorised over windows and channels.

    Args:
        emg_uV: (n, C) sEMG, µV.
        fs: sampling rate, Hz.
        window_s, step_s: window length and hop, s (windows as in :func:`window_starts`).
        names, zc_eps_uV, ssc_eps_uV: as in :func:`segment_features`.

    Returns:
        (n_windows, C · len(names)) float64; row ``k`` equals ``segment_features`` of window ``k`` up to
        float64 rounding of sums over that window alone (counts are exact), for any accepted input.

    Raises:
        InvalidInputError: as :func:`segment_features` (with more channels than samples per window
            refused), and when ``fs`` is outside 1 Hz – 1 MHz, the signal is shorter than one window
            or the window is shorter than 2 samples.
    """
    feats = _resolve(names)
    zc_eps, ssc_eps = check_feature_eps(zc_eps_uV, "zc_eps_uV"), check_feature_eps(ssc_eps_uV, "ssc_eps_uV")
    size, _ = _window_samples(fs, window_s, step_s)
    x = _as_emg(emg_uV, min_samples=1, samples_per_window=size)
    _match_channels(x, (zc_eps, "zc_eps_uV"), (ssc_eps, "ssc_eps_uV"))
    starts = window_starts(x.shape[0], fs, window_s, step_s)
    terms = FeatureTerms(x, zc_eps, ssc_eps)
    sums: dict[str, np.ndarray] = {}
    out = np.empty((starts.size, len(feats) * x.shape[1]), dtype=np.float64)
    for k, f in enumerate(feats):
        if f.term not in sums:
            sums[f.term] = window_sums(terms.term(f.term), starts, size - TERM_LAG[f.term])
        out[:, k * x.shape[1] : (k + 1) * x.shape[1]] = f.finish(sums[f.term], size)
    return out
