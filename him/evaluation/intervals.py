"""95 % confidence intervals of an accuracy: Wilson's score interval and a cluster bootstrap.

* :func:`wilson_interval` — Wilson's score interval for a proportion of ``k`` successes in ``n``
  independent trials: ``(p̂ + z²/2n ± z·√(p̂(1−p̂)/n + z²/4n²)) / (1 + z²/n)``. Unlike the normal
  approximation it stays inside [0, 1] and is not empty at 0 % or 100 %. It is the interval for trial
  decisions, each trial tested once.
* :func:`cluster_bootstrap_interval` — the percentile interval of the accuracy over clusters drawn
  with replacement (``n_boot`` resamples, a fixed seed). The decisions of one cluster (the windows of a
  trial, the repeated tests of one trial) are correlated: Wilson's interval over them counts each
  window as independent evidence and is too narrow; resampling whole trials keeps their correlation.
  With one decision per cluster it is the ordinary bootstrap, close to Wilson's for large ``n``.
  When every decision is right (or every one wrong) no resample can differ and the percentile interval
  collapses to a point; then the interval is Wilson's over the clusters (as many trials as there are,
  all right or all wrong), method ``"wilson over clusters"``.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import numpy.typing as npt
from scipy.stats import norm

from him.errors import InvalidInputError

__all__ = ["CONFIDENCE", "N_BOOTSTRAP", "Interval", "cluster_bootstrap_interval", "wilson_interval"]

CONFIDENCE = 0.95
"""Confidence level of the report's intervals."""
N_BOOTSTRAP = 2000
"""Resamples of the cluster bootstrap."""


class Interval(NamedTuple):
    """A confidence interval ``[low, high]`` (fractions) and how it was computed (``"wilson"`` or
    ``"cluster bootstrap"``)."""

    low: float
    high: float
    method: str


def _check_confidence(confidence: float) -> float:
    if not (isinstance(confidence, float | int) and 0.0 < confidence < 1.0):
        raise InvalidInputError(f"confidence must be a number in (0, 1), got {confidence!r}")
    return float(confidence)


def wilson_interval(successes: int, n: int, confidence: float = CONFIDENCE) -> Interval:
    """Wilson's score interval of the proportion ``successes / n``.

    Args:
        successes: correct decisions k, 0 <= k <= n.
        n: decisions, >= 1.
        confidence: level, in (0, 1).

    Returns:
        The :class:`Interval`, method ``"wilson"``.

    Raises:
        InvalidInputError: n < 1, k outside [0, n], or a confidence outside (0, 1).
    """
    z = float(norm.ppf(0.5 + _check_confidence(confidence) / 2.0))
    if not (int(n) == n and n >= 1 and int(successes) == successes and 0 <= successes <= n):
        raise InvalidInputError(
            f"a Wilson interval needs n >= 1 decisions and 0 <= successes <= n, got {successes!r} of {n!r}"
        )
    p = successes / n
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    low = 0.0 if successes == 0 else float(centre - half)
    high = 1.0 if successes == n else float(centre + half)
    return Interval(low, high, "wilson")


def cluster_bootstrap_interval(
    correct: npt.ArrayLike,
    clusters: npt.ArrayLike,
    *,
    confidence: float = CONFIDENCE,
    n_boot: int = N_BOOTSTRAP,
    random_state: int | None = 0,
) -> Interval:
    """Percentile interval of the accuracy over resampled clusters (module docstring).

    Each resample draws as many clusters as there are, with replacement, and takes the accuracy over
    all their decisions (a cluster's weight is its number of decisions).

    Args:
        correct: (n,) bool, whether each decision was right.
        clusters: (n,) cluster of each decision (e.g. its trial index).
        confidence: level, in (0, 1).
        n_boot: resamples, >= 1.
        random_state: seed of the resampling.

    Returns:
        The :class:`Interval`, method ``"cluster bootstrap"`` (``"wilson over clusters"`` when every
        decision has the same outcome).

    Raises:
        InvalidInputError: no decisions, arrays of different lengths, or bad ``confidence``/``n_boot``.
    """
    level = _check_confidence(confidence)
    ok = np.asarray(correct, dtype=bool)
    cl = np.asarray(clusters)
    if ok.ndim != 1 or ok.size == 0 or cl.shape != ok.shape:
        raise InvalidInputError(
            f"correct and clusters must be two (n,) arrays with n >= 1, got shapes {ok.shape} and {cl.shape}"
        )
    if not (isinstance(n_boot, int | np.integer) and not isinstance(n_boot, bool) and n_boot >= 1):
        raise InvalidInputError(f"n_boot must be an integer >= 1, got {n_boot!r}")
    codes = np.unique(cl, return_inverse=True)[1]
    if ok.all() or not ok.any():
        n = int(codes.max()) + 1
        w = wilson_interval(n if ok.all() else 0, n, level)
        return Interval(w.low, w.high, "wilson over clusters")
    hits = np.bincount(codes, weights=ok.astype(float))
    sizes = np.bincount(codes).astype(float)
    rng = np.random.default_rng(random_state)
    draw = rng.integers(0, sizes.size, size=(int(n_boot), sizes.size))
    acc = hits[draw].sum(axis=1) / sizes[draw].sum(axis=1)
    lo, hi = np.quantile(acc, [(1 - level) / 2, (1 + level) / 2])
    return Interval(float(lo), float(hi), "cluster bootstrap")
