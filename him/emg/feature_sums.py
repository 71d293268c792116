"""Sums of the per-sample terms of the sEMG features over whole segments and over sliding windows.

A feature of :mod:`him.emg.features` is a sum of one per-sample *term* followed by a normalisation.
:class:`FeatureTerms` computes the terms of a signal, :func:`segment_totals` sums them over a whole
segment (block by block in cache-sized buffers) and :func:`window_sums` over sliding windows, where
every window's sum is formed of that window's terms alone (see :mod:`him.emg.features`).

:func:`fused_totals` computes every term total of a segment in one pass over its samples as stored
(int16 counts, float32 or float64), compiled with numba, the samples' range checked from the sums: the
trial features of a data set then cost little more than reading the trials once. Blocks of 128 rows are
transposed into a float64 buffer so that each channel's terms run along contiguous memory, where the
compiler vectorises them; the counts (ZC, SSC) are integers, exact, and the same as
:func:`segment_totals` counts; the amplitude sums are float64 added in another order (numba's
``reassoc``), so they agree with it to float64 rounding. Without numba, :func:`fused_totals` returns
None and the numpy path serves.
"""

from __future__ import annotations

import logging
from functools import cached_property, lru_cache
from typing import Any

import numpy as np

__all__ = ["TERM_LAG", "FeatureTerms", "fused_totals", "segment_totals", "squared", "window_sums"]

logger = logging.getLogger(__name__)

TERM_LAG = {"abs": 0, "square": 0, "abs_diff": 1, "zero_cross": 1, "slope_change": 2}
"""Samples a term loses at the start of a segment: per sample, per pair, per triple."""


class FeatureTerms:
    """Per-sample terms of one (n, C) float64 array, each computed at most once."""

    def __init__(self, x: np.ndarray, zc_eps_uV: float | np.ndarray, ssc_eps_uV: float | np.ndarray) -> None:
        self.x = x
        self.zc_eps = zc_eps_uV
        self.ssc_eps2 = squared(ssc_eps_uV)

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
            if np.any(np.greater(self.zc_eps, 0)):
                crossing &= self.abs_diff >= self.zc_eps
            return crossing
        if key == "slope_change":
            # (x_i − x_{i−1})(x_i − x_{i+1}) = −Δ_{i−1} Δ_i
            product = self.diff[:-1] * self.diff[1:]
            return _slope_hits(product, self.ssc_eps2)
        raise KeyError(key)


def squared(eps: float | np.ndarray) -> np.ndarray:
    """``ε²`` as float64 (an ε beyond 1e154 squares to inf: no slope product reaches it)."""
    with np.errstate(over="ignore"):
        return np.multiply(eps, eps, dtype=np.float64)


def _slope_hits(product: np.ndarray, eps2: float | np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """SSC indicator of the slope products (m, C): ``product ≤ −ε²`` where ε > 0, else ``product < 0``."""
    if np.ndim(eps2) == 0:
        if eps2 > 0:
            return np.less_equal(product, -eps2, out=out)
        return np.less(product, 0.0, out=out)
    hits = np.less_equal(product, -eps2, out=out)
    flat = eps2 == 0
    if flat.any():
        hits[:, flat] = product[:, flat] < 0.0
    return hits


_BLOCK_ELEMENTS = 16384
"""Rows × channels per block of :func:`segment_totals`: 128 KB float64 buffers that stay in L2 cache."""


def segment_totals(
    x: np.ndarray, keys: set[str], zc_eps: float | np.ndarray, ssc_eps: float | np.ndarray
) -> dict[str, np.ndarray]:
    """Sums over all samples of the terms in ``keys`` for one (n, C) float64 segment: key → (C,).

    ``zc_eps`` and ``ssc_eps`` are one threshold (µV) or a (C,) array of one per channel.

    The same terms as :meth:`FeatureTerms.term`, computed block by block of rows into reused buffers: the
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
            hits = _slope_hits(product, squared(ssc_eps), out=mask[:triples])
            totals["slope_change"] += ones[:triples] @ hits
        ad = np.abs(db[:pairs], out=db[:pairs])
        if "abs_diff" in keys:
            totals["abs_diff"] += ones[:pairs] @ ad
        if "zero_cross" in keys:
            product = np.multiply(xb[:pairs], xb[1 : pairs + 1], out=f[:pairs])
            crossing = np.less(product, 0.0, out=mask[:pairs])
            if np.any(np.greater(zc_eps, 0)):
                crossing &= np.greater_equal(ad, zc_eps, out=mask2[:pairs])
            totals["zero_cross"] += ones[:pairs] @ crossing
    return totals


_FUSED_DTYPES = frozenset(np.dtype(t) for t in ("f4", "f8", "i1", "i2", "i4", "i8", "u1", "u2", "u4"))
_FUSED_BLOCK = 128  # rows per transposed block: 16 channels × 130 float64 = 16 KB, within L1
_TINY = float(np.nextafter(0.0, 1.0))  # p ≤ −_TINY is p < 0 for every float64 p


def _fused_loop(x: Any, zc: Any, neg: Any, amp: Any, cnt: Any) -> None:  # pragma: no cover
    """The compiled body of :func:`fused_totals` (plain Python that numba compiles; see there).

    ``amp`` (3, C) float64 gets Σ|x|, Σx², Σ|Δx|; ``cnt`` (2, C) int64 the ZC and SSC counts.
    ``neg[j]`` is ``−ε_SSC²``, or minus the smallest subnormal for ε = 0, so ``p ≤ neg[j]`` is SSC's
    test in both cases.
    """
    n, c = x.shape
    for j in range(c):  # rows 0 and 1: their amplitude terms and the pair (0, 1)
        v0 = np.float64(x[0, j])
        amp[0, j] += abs(v0)
        amp[1, j] += v0 * v0
        if n > 1:
            v1 = np.float64(x[1, j])
            d = v1 - v0
            amp[0, j] += abs(v1)
            amp[1, j] += v1 * v1
            amp[2, j] += abs(d)
            cnt[0, j] += (v0 * v1 < 0.0) & (abs(d) >= zc[j])
    t = np.empty((c, _FUSED_BLOCK + 2))
    for s in range(2, n, _FUSED_BLOCK):
        m = min(n, s + _FUSED_BLOCK) - s + 2
        for i in range(m):
            for j in range(c):
                t[j, i] = x[s - 2 + i, j]
        for j in range(c):
            z, ng = zc[j], neg[j]
            a0 = a1 = a2 = 0.0
            zero_cross = slope_change = 0
            row = t[j]
            for i in range(2, m):
                v, u, w = row[i], row[i - 1], row[i - 2]
                d = v - u
                ad = abs(d)
                a0 += abs(v)
                a1 += v * v
                a2 += ad
                zero_cross += (u * v < 0.0) & (ad >= z)
                slope_change += (u - w) * d <= ng
            amp[0, j] += a0
            amp[1, j] += a1
            amp[2, j] += a2
            cnt[0, j] += zero_cross
            cnt[1, j] += slope_change


@lru_cache(maxsize=1)
def _fused_kernel() -> Any:
    """:func:`_fused_loop` compiled by numba (cached on disk where possible), or None without numba."""
    try:
        import numba
    except ImportError:
        logger.debug("numba is not installed: segment features take the numpy path")
        return None
    flags = {"nogil": True, "error_model": "numpy", "fastmath": {"reassoc", "nsz"}}
    try:
        return numba.njit(cache=True, **flags)(_fused_loop)
    except (OSError, RuntimeError) as exc:  # no writable cache directory
        logger.debug("numba cache unavailable (%s); compiling the feature sums without it", exc)
        return numba.njit(cache=False, **flags)(_fused_loop)


def fused_totals(
    x: np.ndarray, zc_eps: float | np.ndarray, ssc_eps: float | np.ndarray, max_abs: float
) -> dict[str, np.ndarray] | None:
    """Every term total of one (n ≥ 1, C) segment in one compiled pass: key → (C,), as
    :func:`segment_totals` gives them for all keys; or None when numba is missing or the dtype is not
    one it takes, and None unless every sample is surely finite and within ``±max_abs``: the range is
    read from the sums themselves (``Σx² ≤ max_abs²`` per channel bounds every ``|x|``), so a segment
    that fails it goes to the caller's checks, which raise for a bad sample (or find none, when the
    energy alone was large, and compute the features by the numpy path)."""
    kernel = _fused_kernel()
    if kernel is None or x.dtype not in _FUSED_DTYPES or x.ndim != 2 or x.shape[0] == 0:
        return None
    c = x.shape[1]
    zc = np.full(c, zc_eps) if np.ndim(zc_eps) == 0 else np.asarray(zc_eps, dtype=np.float64)
    eps2 = squared(ssc_eps)
    neg = np.full(c, -eps2 if eps2 > 0 else -_TINY) if eps2.ndim == 0 else np.where(eps2 > 0, -eps2, -_TINY)
    amp = np.zeros((3, c))
    cnt = np.zeros((2, c), dtype=np.int64)
    kernel(x, zc, neg, amp, cnt)
    if not (np.isfinite(amp).all() and (amp[1] <= float(max_abs) ** 2).all()):
        return None
    return {"abs": amp[0], "square": amp[1], "abs_diff": amp[2], "zero_cross": cnt[0], "slope_change": cnt[1]}


def window_sums(t: np.ndarray, starts: np.ndarray, length: int) -> np.ndarray:
    """``t[s : s + length].sum(axis=0)`` for every ``s`` in ``starts``: (n_windows, C).

    ``t`` is (m, C), float64 or bool (summed in int64); every ``s + length ≤ m``. Blocks of ``length``
    rows are summed between the offsets at which windows start (``np.add.reduceat``, one pass), then
    accumulated forwards and backwards within each block: a window is the backward sum of its first
    block from its offset plus the forward sum of the next block up to it, so it adds only its own
    terms (see :mod:`him.emg.features`).
    """
    m, c = t.shape
    dtype = np.int64 if t.dtype == np.bool_ else np.float64
    if length == 0 or starts.size == 0:
        return np.zeros((starts.size, c), dtype=dtype)
    offsets = np.unique(np.concatenate([[0], starts % length]))
    n_blocks = m // length + 2
    pos = (np.arange(n_blocks)[:, None] * length + offsets[None, :]).ravel()
    inside = int(np.searchsorted(pos, m))  # positions are increasing; those at or past m hold nothing
    parts = np.zeros((pos.size, c), dtype=dtype)
    parts[:inside] = np.add.reduceat(t, pos[:inside], axis=0, dtype=dtype)
    parts = parts.reshape(n_blocks, offsets.size, c)
    tail = np.cumsum(parts[:, ::-1], axis=1)[:, ::-1]  # tail[b, i]: block b from offsets[i] to its end
    head = np.zeros_like(parts)  # head[b, i]: block b before offsets[i]
    np.cumsum(parts[:, :-1], axis=1, out=head[:, 1:])
    b, i = starts // length, np.searchsorted(offsets, starts % length)
    return tail[b, i] + head[b + 1, i]
