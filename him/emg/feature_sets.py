"""Named sEMG feature sets for segments and sliding windows: the paper's six and five from the literature.

=========  =========================================  ==========================================  =======
set        columns per channel                        reference                                   min. L
=========  =========================================  ==========================================  =======
paper      MAV, WL, RMS, AAC, ZC, SSC                 the paper's Table 2 (:mod:`.features`)      2
hudgins    MAV, WL, ZC, SSC                           Hudgins, Parker & Scott 1993                2
logvar     LOGVAR                                     log-variance (:mod:`.spectral_moments`)     2
hjorth     ACT, MOB, CPX                              Hjorth 1970 (:mod:`.spectral_moments`)      3
tdpsd      M0, M0_M2, M0_M4, SPARS, IRF, WLR          Khushaba et al. 2012, Al-Timemy et al. 2016  3
ar4        AR1, AR2, AR3, AR4                         Yule–Walker AR(4) (:mod:`.autoregressive`)  5
=========  =========================================  ==========================================  =======

``hudgins`` is the time-domain set of B. Hudgins, P. Parker and R. N. Scott, "A new strategy for
multifunction myoelectric control", IEEE Trans. Biomed. Eng. 40(1):82–94, 1993: the paper's MAV, WL, ZC
and SSC with the same definitions and thresholds ε (:mod:`him.emg.features`), without RMS and AAC.
``min. L`` is the fewest samples a segment or window of the set needs (an AR model of order 4 needs 5).

Sets combine with ``+`` (``"hudgins+ar4"``, ``"tdpsd+logvar"``); a set given twice, or two sets that
share a column (``paper`` and ``hudgins``), are refused. Columns are feature-major within each set, as
in :mod:`him.emg.features`, and the sets follow in the order named: ``"hudgins+ar4"`` on C channels is
``MAV_ch0 … MAV_ch{C-1}, WL_ch0 …, ZC_ch0 …, SSC_ch0 …, AR1_ch0 …, AR4_ch{C-1}``
(:func:`feature_set_names`). ``paper`` is computed by :func:`him.emg.features.segment_features` and
:func:`~him.emg.features.window_features` themselves: the same vectors, column for column.

The ZC and SSC thresholds ``zc_eps_uV`` and ``ssc_eps_uV`` (µV) are one number for every channel, or a
(C,) array of one per channel (relative to each channel's rest noise, say); with arrays, ZC and SSC are
counted here with the comparisons of :mod:`him.emg.features` channel by channel, and the other columns
of ``paper`` and ``hudgins`` still come from its functions. The other sets need no threshold.

Windows are those of :func:`him.emg.features.window_starts` (``round(window_s · fs)`` samples every
``round(step_s · fs)``), computed for every window and channel at once in O(n · C) whatever the overlap
(:class:`him.emg.window_terms.Windows`). A segment is one window spanning all its samples, so row ``k``
of :func:`window_feature_set` equals :func:`segment_feature_set` of window ``k`` up to float64
rounding. Input is what :func:`him._validation.check_emg` accepts: (n_samples, n_channels) integers
(counts times a scale already applied, or not) or reals, every sample finite.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from functools import lru_cache
from types import MappingProxyType

import numpy as np
import numpy.typing as npt

from him._validation import check_emg, check_positive, check_sampling_rate, format_choices
from him.emg.autoregressive import AR_ORDER, ar_coefficients
from him.emg.features import (
    DEFAULT_FEATURES,
    SSC_EPS_UV,
    ZC_EPS_UV,
    check_feature_eps,
    segment_features,
    window_features,
    window_starts,
)
from him.emg.spectral_moments import hjorth, log_variance, tdpsd
from him.emg.window_terms import Windows
from him.errors import InvalidInputError

__all__ = [
    "FEATURE_SETS",
    "FEATURE_SET_COLUMNS",
    "feature_set_names",
    "parse_feature_set",
    "segment_feature_set",
    "window_feature_set",
]

FEATURE_SETS: tuple[str, ...] = ("paper", "hudgins", "logvar", "hjorth", "tdpsd", "ar4")
"""Names of the feature sets, each usable alone or joined with ``+``."""

HUDGINS_FEATURES: tuple[str, ...] = ("MAV", "WL", "ZC", "SSC")

FEATURE_SET_COLUMNS: Mapping[str, tuple[str, ...]] = MappingProxyType(
    {
        "paper": DEFAULT_FEATURES,
        "hudgins": HUDGINS_FEATURES,
        "logvar": ("LOGVAR",),
        "hjorth": ("ACT", "MOB", "CPX"),
        "tdpsd": ("M0", "M0_M2", "M0_M4", "SPARS", "IRF", "WLR"),
        "ar4": tuple(f"AR{k}" for k in range(1, AR_ORDER + 1)),
    }
)
"""Feature set → its per-channel columns, in output order."""

_MIN_SAMPLES = {"paper": 2, "hudgins": 2, "logvar": 2, "hjorth": 3, "tdpsd": 3, "ar4": AR_ORDER + 1}
_WHY = {"hjorth": "a second difference", "tdpsd": "a second difference", "ar4": f"AR order {AR_ORDER} + 1"}
_MATHS: Mapping[str, Callable[[Windows], tuple[np.ndarray, ...]]] = MappingProxyType(
    {"logvar": log_variance, "hjorth": hjorth, "tdpsd": tdpsd, "ar4": ar_coefficients}
)

_EXPECTED = f"expected one of: {format_choices(FEATURE_SETS)}, or several joined by '+'"

Eps = float | np.ndarray
"""A ZC or SSC threshold, µV: one number, or a (C,) float64 array of one per channel."""


def parse_feature_set(feature_set: str) -> tuple[str, ...]:
    """The sets named by ``feature_set`` (``"hudgins+ar4"`` → ``("hudgins", "ar4")``).

    Raises:
        InvalidInputError: not a string, an unknown or empty name, a set named twice, or two sets that
            share a column; the message lists the valid names.
    """
    if not isinstance(feature_set, str):
        raise InvalidInputError(
            f"feature_set must be a string such as 'hudgins+ar4', got {feature_set!r}; {_EXPECTED}"
        )
    return _parse(feature_set)


@lru_cache(maxsize=64)
def _parse(feature_set: str) -> tuple[str, ...]:
    expected = _EXPECTED
    parts = tuple(p.strip() for p in feature_set.split("+"))
    unknown = [p for p in parts if p not in FEATURE_SETS]
    if unknown:
        raise InvalidInputError(
            f"unknown feature set {format_choices(repr(p) for p in unknown)} in {feature_set!r}; {expected}"
        )
    repeated = sorted({p for p in parts if parts.count(p) > 1})
    if repeated:
        raise InvalidInputError(
            f"feature set {format_choices(repeated)} named more than once in {feature_set!r}"
        )
    for i, a in enumerate(parts):
        for b in parts[i + 1 :]:
            shared = [f for f in FEATURE_SET_COLUMNS[a] if f in FEATURE_SET_COLUMNS[b]]
            if shared:
                raise InvalidInputError(
                    f"feature sets {a!r} and {b!r} share {format_choices(shared)}; name only one of them "
                    f"in {feature_set!r}"
                )
    return parts


def feature_set_names(feature_set: str, n_channels: int) -> list[str]:
    """Column labels of ``feature_set`` on ``n_channels`` channels: ``["MAV_ch0", …]`` (see module docstring).

    Raises:
        InvalidInputError: as :func:`parse_feature_set`, or ``n_channels`` not an integer ≥ 1.
    """
    parts = parse_feature_set(feature_set)
    integral = isinstance(n_channels, (int, np.integer)) or (
        isinstance(n_channels, (float, np.floating)) and float(n_channels).is_integer()
    )
    if isinstance(n_channels, (bool, np.bool_)) or not integral or n_channels < 1:
        raise InvalidInputError(f"n_channels must be an integer ≥ 1, got {n_channels!r}")
    return [f"{f}_ch{j}" for part in parts for f in FEATURE_SET_COLUMNS[part] for j in range(int(n_channels))]


def _match_channels(eps: Eps, name: str, n_channels: int) -> None:
    if isinstance(eps, np.ndarray) and eps.size != n_channels:
        raise InvalidInputError(
            f"{name} has {eps.size} values; emg_uV has {n_channels} channels (one threshold per channel)"
        )


def _counts(w: Windows, zc_eps: Eps, ssc_eps: Eps) -> dict[str, np.ndarray]:
    """ZC and SSC of every window with per-channel thresholds, as :mod:`him.emg.features` counts them."""
    x, d = w.x, w.diff
    crossing = (x[:-1] * x[1:]) < 0
    crossing &= np.abs(d) >= zc_eps
    product = d[:-1] * d[1:]  # (x_i − x_{i−1})(x_i − x_{i+1}) = −Δ_{i−1} Δ_i
    eps2 = np.broadcast_to(np.asarray(ssc_eps) * np.asarray(ssc_eps), (x.shape[1],))
    slope = np.where(eps2 > 0, product <= -eps2, product < 0)
    return {"ZC": w.total(crossing, 1), "SSC": w.total(slope, 2)}


def _time_domain(
    part: str,
    w: Windows,
    zc_eps: Eps,
    ssc_eps: Eps,
    window: tuple[float, float, float] | None,
) -> np.ndarray:
    """``paper`` or ``hudgins`` of every window: (n_windows, k · C), by :mod:`him.emg.features`."""
    names = FEATURE_SET_COLUMNS[part]
    per_channel = isinstance(zc_eps, np.ndarray) or isinstance(ssc_eps, np.ndarray)
    if not per_channel:
        eps = {"zc_eps_uV": float(zc_eps), "ssc_eps_uV": float(ssc_eps)}
        if window is None:
            return segment_features(w.x, names, **eps)[None]
        return window_features(w.x, *window, names, **eps)
    computed = [n for n in names if n not in ("ZC", "SSC")]
    values = (
        segment_features(w.x, computed)[None] if window is None else window_features(w.x, *window, computed)
    )
    c = w.x.shape[1]
    columns = {n: values[:, i * c : (i + 1) * c] for i, n in enumerate(computed)}
    columns.update(_counts(w, zc_eps, ssc_eps))
    return np.concatenate([columns[n] for n in names], axis=1)


def _compute(
    parts: tuple[str, ...],
    w: Windows,
    zc_eps: Eps,
    ssc_eps: Eps,
    window: tuple[float, float, float] | None,
) -> np.ndarray:
    """Every column of ``parts`` for the windows ``w``: (n_windows, F) float64."""
    blocks = []
    for part in parts:
        if part in _MATHS:
            blocks.append(np.concatenate(_MATHS[part](w), axis=1))
        else:
            blocks.append(_time_domain(part, w, zc_eps, ssc_eps, window))
    return np.concatenate(blocks, axis=1)


def _needed(parts: tuple[str, ...]) -> tuple[int, str]:
    """The fewest samples the sets need, and the set that needs them."""
    part = max(parts, key=lambda p: _MIN_SAMPLES[p])
    return _MIN_SAMPLES[part], part


def segment_feature_set(
    emg_uV: npt.ArrayLike,
    feature_set: str = "paper",
    *,
    fs: float | None = None,
    zc_eps_uV: float | npt.ArrayLike = ZC_EPS_UV,
    ssc_eps_uV: float | npt.ArrayLike = SSC_EPS_UV,
) -> np.ndarray:
    """Features of one whole segment.

    Args:
        emg_uV: (N, C) sEMG of the segment, µV (or counts).
        feature_set: a name of :data:`FEATURE_SETS` or several joined by ``+``.
        fs: sampling rate, Hz, checked when given. No set depends on it: differences are per sample,
            as in the references, so the values are those of :func:`window_feature_set` at any rate.
        zc_eps_uV: ZC threshold ε_ZC, µV: a number or a (C,) array (module docstring).
        ssc_eps_uV: SSC threshold ε_SSC, µV: a number or a (C,) array.

    Returns:
        (F,) float64, the columns of :func:`feature_set_names`.

    Raises:
        InvalidInputError: a bad ``feature_set`` (:func:`parse_feature_set`), a threshold that is not a
            number ≥ 0 or a (C,) array of them, a segment shorter than the set needs (module docstring),
            or a segment :func:`him.emg.features.segment_features` refuses (NaN or infinite sample,
            wrong shape or dtype, channels-first array). The arguments are checked before the samples.
    """
    parts = parse_feature_set(feature_set)
    zc_eps, ssc_eps = check_feature_eps(zc_eps_uV, "zc_eps_uV"), check_feature_eps(ssc_eps_uV, "ssc_eps_uV")
    if fs is not None:
        check_sampling_rate(fs)
    need, part = _needed(parts)
    x = check_emg(emg_uV, "emg_uV", min_samples=need, needs=f"feature set {part!r} needs")
    x = np.asarray(x, dtype=np.float64)
    for eps, name in ((zc_eps, "zc_eps_uV"), (ssc_eps, "ssc_eps_uV")):
        _match_channels(eps, name, x.shape[1])
    return _compute(parts, Windows.whole(x), zc_eps, ssc_eps, None)[0]


def window_feature_set(
    emg_uV: npt.ArrayLike,
    fs: float,
    window_s: float = 0.2,
    step_s: float = 0.05,
    feature_set: str = "paper",
    *,
    zc_eps_uV: float | npt.ArrayLike = ZC_EPS_UV,
    ssc_eps_uV: float | npt.ArrayLike = SSC_EPS_UV,
) -> np.ndarray:
    """Features of sliding windows, vectorised over windows and channels.

    Args:
        emg_uV: (n, C) sEMG, µV (or counts).
        fs: sampling rate, Hz.
        window_s: window length, s (windows as in :func:`him.emg.features.window_starts`).
        step_s: hop between window starts, s.
        feature_set: as in :func:`segment_feature_set`.
        zc_eps_uV: as in :func:`segment_feature_set`.
        ssc_eps_uV: as in :func:`segment_feature_set`.

    Returns:
        (n_windows, F) float64; row ``k`` is :func:`segment_feature_set` of window ``k`` up to float64
        rounding (counts are exact).

    Raises:
        InvalidInputError: as :func:`segment_feature_set` (the window, not the signal, must be as long
            as the set needs), and as :func:`him.emg.features.window_features` for ``fs``, ``window_s``,
            ``step_s`` and a signal shorter than one window.
    """
    parts = parse_feature_set(feature_set)
    zc_eps, ssc_eps = check_feature_eps(zc_eps_uV, "zc_eps_uV"), check_feature_eps(ssc_eps_uV, "ssc_eps_uV")
    rate = check_sampling_rate(fs)
    size = int(min(check_positive(window_s, "window_s") * rate, 2.0**62) + 0.5)  # as window_starts
    need, part = _needed(parts)
    if size < need:
        why = f" ({_WHY[part]})" if part in _WHY else ""
        raise InvalidInputError(
            f"window_s={window_s} s at fs={fs} Hz is {size} sample(s); feature set {part!r} needs windows "
            f"of at least {need}{why}"
        )
    x = check_emg(emg_uV, "emg_uV", samples_per_window=size, needs=f"feature set {part!r} needs")
    x = np.asarray(x, dtype=np.float64)
    for eps, name in ((zc_eps, "zc_eps_uV"), (ssc_eps, "ssc_eps_uV")):
        _match_channels(eps, name, x.shape[1])
    starts = window_starts(x.shape[0], fs, window_s, step_s)
    return _compute(parts, Windows(x, starts, size), zc_eps, ssc_eps, (fs, window_s, step_s))
