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
step; the paper does not state its ε. WL, ZC and SSC are sums, so for segments of different lengths
they grow with duration, as in the paper.

For a fixed window AAC = WL/(N−1): the two columns are collinear. Both are kept because the paper keeps
both; a linear model sees one redundant direction, the RBF SVM of the paper is unaffected.

Column order is feature-major: all channels of the first feature, then all channels of the next
(``MAV_ch0 … MAV_ch15, WL_ch0 …``); :func:`feature_names` gives the labels.

Every feature is a sum over one per-sample *term* (``|x|``, ``x²``, ``|Δx|``, a crossing indicator, a
slope-change indicator) followed by a normalisation. A segment sums the terms once; sliding windows take
differences of the terms' cumulative sums (float64 for amplitudes, exact int64 for counts), so the cost
is O(n_samples · n_channels) whatever the overlap, and no Python loop runs per window.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from functools import cached_property
from types import MappingProxyType

import numpy as np
import numpy.typing as npt

from him._validation import check_finite, check_positive, format_choices
from him.errors import InvalidInputError

__all__ = [
    "DEFAULT_FEATURES",
    "FEATURES",
    "SSC_EPS_UV",
    "ZC_EPS_UV",
    "Feature",
    "feature_names",
    "segment_features",
    "window_features",
    "window_starts",
]

ZC_EPS_UV = 2.0
"""Default ZC threshold ε_ZC on the step ``|x_i − x_{i+1}|``, µV."""
SSC_EPS_UV = 2.0
"""Default SSC threshold ε_SSC, µV; the slope product (µV²) is compared with its square."""

DEFAULT_FEATURES: tuple[str, ...] = ("MAV", "WL", "RMS", "AAC", "ZC", "SSC")
"""The paper's six features (Table 2), in the order of its table."""

_LAG = {"abs": 0, "square": 0, "abs_diff": 1, "zero_cross": 1, "slope_change": 2}
"""Samples a term loses at the start of a segment: per sample, per pair, per triple."""


class _Terms:
    """Per-sample terms of one (n, C) float64 array, each computed at most once."""

    def __init__(self, x: np.ndarray, zc_eps_uV: float, ssc_eps_uV: float) -> None:
        self.x = x
        self.zc_eps = zc_eps_uV
        self.ssc_eps2 = ssc_eps_uV * ssc_eps_uV

    @cached_property
    def diff(self) -> np.ndarray:
        """``x_{i+1} − x_i``: (n−1, C) µV."""
        return self.x[1:] - self.x[:-1]

    @cached_property
    def abs_diff(self) -> np.ndarray:
        """``|x_{i+1} − x_i|``: (n−1, C) µV."""
        return np.abs(self.diff)

    def term(self, key: str) -> np.ndarray:
        """Term ``key`` per sample: (n − lag, C); float64 for amplitudes, bool for indicators."""
        x = self.x
        if key == "abs":
            return np.abs(x)
        if key == "square":
            return x * x
        if key == "abs_diff":
            return self.abs_diff
        if key == "zero_cross":
            crossing = (x[:-1] * x[1:]) < 0
            if self.zc_eps > 0:
                crossing &= self.abs_diff >= self.zc_eps
            return crossing
        if key == "slope_change":
            # (x_i − x_{i−1})(x_i − x_{i+1}) = −Δ_{i−1} Δ_i
            product = self.diff[:-1] * self.diff[1:]
            if self.ssc_eps2 > 0:
                return product <= -self.ssc_eps2
            return product < 0
        raise KeyError(key)


_BLOCK_ELEMENTS = 16384
"""Rows × channels per block of :func:`_segment_totals`: 128 KB float64 buffers that stay in L2 cache."""


def _segment_totals(x: np.ndarray, keys: set[str], zc_eps: float, ssc_eps: float) -> dict[str, np.ndarray]:
    """Sums over all samples of the terms in ``keys`` for one (n, C) float64 segment: key → (C,).

    The same terms as :meth:`_Terms.term`, computed block by block of rows into reused buffers: the
    temporaries stay in cache, which halves the time against whole-array temporaries. Column sums are
    matrix-vector products with ones, which count bool terms exactly (counts far below 2**53).
    """
    n, c = x.shape
    rows = min(n, max(64, _BLOCK_ELEMENTS // c))
    ones = np.ones(rows + 2)
    f = np.empty((rows + 2, c))
    d = np.empty((rows + 1, c))
    mask = np.empty((rows + 1, c), dtype=np.bool_)
    mask2 = np.empty((rows + 1, c), dtype=np.bool_)
    totals = {k: np.zeros(c) for k in keys}
    need_diff = bool(keys & {"abs_diff", "zero_cross", "slope_change"})
    for s in range(0, n, rows):
        m = min(rows, n - s)  # rows whose terms this block owns
        xb = x[s : min(n, s + m + 2)]  # plus the two rows that pairs and triples look ahead
        if "abs" in keys:
            totals["abs"] += ones[:m] @ np.abs(xb[:m], out=f[:m])
        if "square" in keys:
            totals["square"] += np.einsum("ij,ij->j", xb[:m], xb[:m])
        nd = xb.shape[0] - 1
        if not need_diff or nd < 1:
            continue
        db = np.subtract(xb[1:], xb[:-1], out=d[:nd])
        pairs, triples = min(m, nd), min(m, nd - 1)
        if "slope_change" in keys and triples > 0:
            # (x_i − x_{i−1})(x_i − x_{i+1}) = −Δ_{i−1} Δ_i
            product = np.multiply(db[:triples], db[1 : triples + 1], out=f[:triples])
            if ssc_eps > 0:
                hits = np.less_equal(product, -ssc_eps * ssc_eps, out=mask[:triples])
            else:
                hits = np.less(product, 0.0, out=mask[:triples])
            totals["slope_change"] += ones[:triples] @ hits
        ad = np.abs(db[:pairs], out=db[:pairs])
        if "abs_diff" in keys:
            totals["abs_diff"] += ones[:pairs] @ ad
        if "zero_cross" in keys:
            product = np.multiply(xb[:pairs], xb[1 : pairs + 1], out=f[:pairs])
            crossing = np.less(product, 0.0, out=mask[:pairs])
            if zc_eps > 0:
                crossing &= np.greater_equal(ad, zc_eps, out=mask2[:pairs])
            totals["zero_cross"] += ones[:pairs] @ crossing
    return totals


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
        self, emg_uV: npt.ArrayLike, *, zc_eps_uV: float = ZC_EPS_UV, ssc_eps_uV: float = SSC_EPS_UV
    ) -> np.ndarray:
        """Feature per channel of a segment ``emg_uV`` (n, C) µV → (C,) float64."""
        x = _as_emg(emg_uV, min_samples=2)
        totals = _segment_totals(
            x, {self.term}, _check_eps(zc_eps_uV, "zc_eps_uV"), _check_eps(ssc_eps_uV, "ssc_eps_uV")
        )
        return self.finish(totals[self.term], x.shape[0])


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
    """The features called ``names``; raise on unknown, repeated or no names."""
    listed = (names,) if isinstance(names, str) else tuple(names)
    if not listed:
        raise InvalidInputError(f"names is empty; expected some of: {format_choices(FEATURES)}")
    unknown = [n for n in listed if n not in FEATURES]
    if unknown:
        raise InvalidInputError(
            f"unknown feature name(s) {format_choices(repr(n) for n in unknown)}; "
            f"expected some of: {format_choices(FEATURES)}"
        )
    repeated = sorted({n for n in listed if listed.count(n) > 1})
    if repeated:
        raise InvalidInputError(f"feature name(s) {format_choices(repeated)} given more than once")
    return tuple(FEATURES[n] for n in listed)


def _check_eps(value: float, name: str) -> float:
    v = float(value)
    if not np.isfinite(v) or v < 0:
        raise InvalidInputError(f"{name} must be finite and ≥ 0 µV, got {value!r}")
    return v


def _as_emg(emg_uV: npt.ArrayLike, min_samples: int) -> np.ndarray:
    """``emg_uV`` as (n, C) float64 after checking shape, length and finiteness."""
    x = np.asarray(emg_uV)
    if x.ndim != 2 or x.shape[1] == 0:
        raise InvalidInputError(
            f"emg_uV must be (n_samples, n_channels) with ≥ 1 channel, got shape {x.shape}"
        )
    if x.shape[0] < min_samples:
        raise InvalidInputError(f"emg_uV has {x.shape[0]} samples; the features need at least {min_samples}")
    check_finite(x, "emg_uV", columns=[f"ch{j}" for j in range(x.shape[1])])
    return np.asarray(x, dtype=np.float64)


def feature_names(names: str | Iterable[str] = DEFAULT_FEATURES, n_channels: int = 16) -> list[str]:
    """Column labels in feature-major order: ``["MAV_ch0", …, "MAV_ch{C-1}", "WL_ch0", …]``."""
    feats = _resolve(names)
    if int(n_channels) != n_channels or n_channels < 1:
        raise InvalidInputError(f"n_channels must be an integer ≥ 1, got {n_channels!r}")
    return [f"{f.name}_ch{j}" for f in feats for j in range(int(n_channels))]


def segment_features(
    emg_uV: npt.ArrayLike,
    names: str | Iterable[str] = DEFAULT_FEATURES,
    *,
    zc_eps_uV: float = ZC_EPS_UV,
    ssc_eps_uV: float = SSC_EPS_UV,
) -> np.ndarray:
    """Features of one whole segment.

    Args:
        emg_uV: (N, C) sEMG of the segment, µV, N ≥ 2.
        names: feature names from :data:`FEATURES`, in output order.
        zc_eps_uV, ssc_eps_uV: thresholds ε of ZC and SSC, µV (see the module docstring).

    Returns:
        (C · len(names),) float64, feature-major (labels from :func:`feature_names`).

    Raises:
        InvalidInputError: unknown names, a segment shorter than 2 samples, a non-finite sample (the
            message names its sample and channel), a wrong shape or a negative ε.
    """
    feats = _resolve(names)
    x = _as_emg(emg_uV, min_samples=2)
    totals = _segment_totals(
        x, {f.term for f in feats}, _check_eps(zc_eps_uV, "zc_eps_uV"), _check_eps(ssc_eps_uV, "ssc_eps_uV")
    )
    out = [f.finish(totals[f.term], x.shape[0]) for f in feats]
    return np.concatenate(out)


def _window_samples(fs: float, window_s: float, step_s: float) -> tuple[int, int]:
    fs = check_positive(fs, "fs")
    size = int(check_positive(window_s, "window_s") * fs + 0.5)
    step = max(1, int(check_positive(step_s, "step_s") * fs + 0.5))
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
    if n_samples < size:
        raise InvalidInputError(
            f"signal has {n_samples} samples, shorter than one window of {size} samples "
            f"({window_s} s at {fs} Hz)"
        )
    return np.arange(0, n_samples - size + 1, step, dtype=np.int64)


def window_features(
    emg_uV: npt.ArrayLike,
    fs: float,
    window_s: float = 0.2,
    step_s: float = 0.05,
    names: str | Iterable[str] = DEFAULT_FEATURES,
    *,
    zc_eps_uV: float = ZC_EPS_UV,
    ssc_eps_uV: float = SSC_EPS_UV,
) -> np.ndarray:
    """Features of sliding windows, vectorised over windows and channels.

    Args:
        emg_uV: (n, C) sEMG, µV.
        fs: sampling rate, Hz.
        window_s, step_s: window length and hop, s (windows as in :func:`window_starts`).
        names, zc_eps_uV, ssc_eps_uV: as in :func:`segment_features`.

    Returns:
        (n_windows, C · len(names)) float64; row ``k`` equals ``segment_features`` of window ``k`` up to
        float64 rounding of the cumulative sums (counts are exact).

    Raises:
        InvalidInputError: as :func:`segment_features`, and when the signal is shorter than one window
            or the window is shorter than 2 samples.
    """
    feats = _resolve(names)
    size, _ = _window_samples(fs, window_s, step_s)
    x = _as_emg(emg_uV, min_samples=1)
    starts = window_starts(x.shape[0], fs, window_s, step_s)
    terms = _Terms(x, _check_eps(zc_eps_uV, "zc_eps_uV"), _check_eps(ssc_eps_uV, "ssc_eps_uV"))
    sums: dict[str, np.ndarray] = {}
    out = np.empty((starts.size, len(feats) * x.shape[1]), dtype=np.float64)
    for k, f in enumerate(feats):
        if f.term not in sums:
            t = terms.term(f.term)
            acc = np.zeros(
                (t.shape[0] + 1, t.shape[1]), dtype=np.int64 if t.dtype == np.bool_ else np.float64
            )
            np.cumsum(t, axis=0, out=acc[1:])
            sums[f.term] = acc[starts + size - _LAG[f.term]] - acc[starts]
        out[:, k * x.shape[1] : (k + 1) * x.shape[1]] = f.finish(sums[f.term], size)
    return out
