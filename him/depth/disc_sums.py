"""Exact sums of the anti-aliased disc kernels of the curvature features over a mask, and the compiled
kernels of the features (:func:`feature_kernels`), checked against numpy before use.

The disc of radius ``r`` weighs a pixel at distance ``ρ`` from its centre ``clip(r + 0.5 − ρ, 0, 1)``,
normalised to sum 1 in float32 (Eq. 22 of :mod:`him.depth.curvature`). The sums are exact: every float32
disc weight is a whole multiple of ``2^-61``, so the weights are added as int64 integers and only the
total is rounded, once, to float32 (a filter response's type), whatever the order of the additions
(:mod:`him.depth._disc_kernels`). Compiled, a disc is summed along the rows (or the columns, whichever
cross fewer edges of the mask) as runs of the mask, each weighing the difference of two running sums of
the kernel row, for 16 radii at once, from row tables kept for the latest hand depths
(:func:`row_tables`); the numpy path counts each disc's weight-1 interior from row prefix sums and adds
its rim of fractional weights (about ``2πr`` pixels). Both give the same bits.

The compiled path needs numba and discs of at most :data:`TABLE_MAX_PX` = 64 px;
``HIM_DEPTH_BACKEND=numpy`` forces numpy.
"""

from __future__ import annotations

import functools
import logging
import threading
from collections import OrderedDict
from types import SimpleNamespace

import numpy as np

from him.depth._disc_kernels import FIXED_BITS
from him.depth._kernels import resolve_backend
from him.depth._numba import LANES, compile_kernels

__all__ = [
    "TABLE_MAX_PX",
    "compiled_kernels",
    "disc_sums",
    "feature_kernels",
    "row_tables",
]

log = logging.getLogger(__name__)

_CACHED_GRID_MAX = 128
"""Radius grids up to this half-size are cached (66 KB each at most); larger ones are rebuilt."""
TABLE_MAX_PX = 64
"""Largest disc half-size summed by the compiled row tables (1 MB per 16 radii); larger: numpy."""
_TABLE_CACHE_BYTES = 32 << 20
"""Memory of the row tables kept for the latest hand depths (at most 1 MB each, 0.2 MB for the paper's
radii at 0.7 m: about 150 hand depths, the least recently used dropped first)."""


@functools.lru_cache(maxsize=64)
def _cached_radius_grid(n: int) -> np.ndarray:
    y, x = np.mgrid[-n : n + 1, -n : n + 1]
    return np.hypot(x, y).astype(np.float32)


def _radius_grid(n: int) -> np.ndarray:
    """(2n + 1, 2n + 1) float32 distances of the pixel centres to the centre pixel."""
    if n <= _CACHED_GRID_MAX:
        return _cached_radius_grid(n)
    y, x = np.mgrid[-n : n + 1, -n : n + 1]
    return np.hypot(x, y).astype(np.float32)


def _disc_kernel(radius_px: float) -> np.ndarray:
    """Anti-aliased disc of radius ``radius_px`` (pixel coverage ≈ clip(r + 0.5 − ρ, 0, 1)), sum 1."""
    k = np.clip(np.float32(radius_px + 0.5) - _radius_grid(int(np.ceil(radius_px + 0.5))), 0.0, 1.0)
    return k / k.sum()


def _fixed_weights(radius_px: float) -> np.ndarray:
    """The disc of :func:`_disc_kernel` in int64 units of ``2^-FIXED_BITS`` (exact: see
    :mod:`him.depth._disc_kernels`)."""
    return np.rint(_disc_kernel(radius_px).astype(np.float64) * 2.0**FIXED_BITS).astype(np.int64)


def _disc_sums_numpy(mask_u8: np.ndarray, ys: np.ndarray, xs: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """:func:`disc_sums` with numpy: per disc, its weight-1 interior counted from row prefix sums (one
    run per row) and its rim of fractional weights summed directly, as integers."""
    h, w = mask_u8.shape
    prefix = np.zeros((h, w + 1), dtype=np.int64)
    np.cumsum(mask_u8, axis=1, dtype=np.int64, out=prefix[:, 1:])
    flat, pflat = mask_u8.ravel(), prefix.ravel()
    base, pbase = ys * w + xs, ys * (w + 1) + xs
    out = np.empty((radii.size, ys.size), dtype=np.float32)
    chunk = max(1, 2**22 // max(1, int(np.ceil(radii.max() + 0.5)) * 8))
    for u, r in enumerate(radii):
        fixed = _fixed_weights(float(r))
        n = fixed.shape[0] // 2
        raw = np.clip(np.float32(r + 0.5) - _radius_grid(n), 0.0, 1.0)
        inner = raw == 1.0  # a run per row: ρ grows with |dx|
        rows = np.flatnonzero(inner.any(axis=1))
        lo = np.argmax(inner[rows], axis=1)
        hi = lo + inner[rows].sum(axis=1) - 1
        w_inner = fixed[inner][0] if rows.size else 0
        run_a = (rows - n) * (w + 1) + lo - n
        run_b = (rows - n) * (w + 1) + hi - n + 1
        rim_dy, rim_dx = np.nonzero((raw > 0) & ~inner)
        rim_o = (rim_dy - n) * w + rim_dx - n
        rim_w = fixed[rim_dy, rim_dx]
        for j0 in range(0, ys.size, chunk):
            pb, b = pbase[j0 : j0 + chunk, None], base[j0 : j0 + chunk, None]
            count = (pflat[pb + run_b] - pflat[pb + run_a]).sum(axis=1)
            total = count * w_inner + (flat[b + rim_o] * rim_w).sum(axis=1)
            out[u, j0 : j0 + chunk] = total.astype(np.float32)
    out *= np.float32(2.0**-FIXED_BITS)
    return out


@functools.lru_cache(maxsize=1)
def compiled_kernels() -> SimpleNamespace | None:
    """The compiled disc sums, or None without numba or where their disc kernels differ from numpy's
    (whatever ``HIM_DEPTH_BACKEND`` says: :func:`feature_kernels` honours it)."""
    from him.depth import _contour_kernels as ck
    from him.depth import _disc_kernels as dk
    from him.depth import _histogram_kernels as hk

    k = compile_kernels(
        (
            dk.pairwise_sum32,
            dk.disc_tables,
            dk.row_transitions,
            dk.edge_counts,
            dk.disc_sums_table,
            dk.disc_fractions,
            ck.contour_samples,
            ck.window_fractions,
            hk.fraction_histogram,
            hk.sector_maxima,
            hk.polar,
            hk.distance_vector,
            ck.contour_window,
            ck.gradient_at,
            ck.contour_curvature,
        )
    )
    if k is None:
        return None
    probe = np.array([0.3, 0.7, 3.3, 7.9, 12.9, 25.2, 47.6, 63.4])
    m = int(np.ceil(probe.max() + 0.5))
    table = np.empty((m + 1, 2 * m + 2, LANES), np.int64)
    k.disc_tables(probe, _radius_grid(m), table, np.empty((2 * m + 1) ** 2, np.float32))
    for u, r in enumerate(probe):
        f = _fixed_weights(float(r))
        n = f.shape[0] // 2
        expect = np.zeros((2 * m + 1, 2 * m + 2), np.int64)
        np.cumsum(f, axis=1, out=expect[m - n : m + n + 1, m - n + 1 : m + n + 2])
        expect[m - n : m + n + 1, m + n + 2 :] = expect[m - n : m + n + 1, m + n + 1 : m + n + 2]
        if not np.array_equal(table[:, :, u], expect[m:]) or not np.array_equal(expect[m:], expect[m::-1]):
            log.debug("compiled disc kernels differ from numpy's at radius %g; using numpy", r)
            return None
    return k


def feature_kernels() -> SimpleNamespace | None:
    """The compiled disc sums and histograms of the features (:mod:`him.depth._disc_kernels`,
    :mod:`him.depth._histogram_kernels`), or None without numba, where their disc kernels differ from
    numpy's, or with ``HIM_DEPTH_BACKEND=numpy``."""
    return None if resolve_backend(None) == "numpy" else compiled_kernels()


_table_cache: OrderedDict[tuple[bytes, int], tuple[np.ndarray, np.ndarray]] = OrderedDict()
_table_lock = threading.Lock()


def row_tables(k: SimpleNamespace, radii: np.ndarray, m: int) -> tuple[np.ndarray, np.ndarray]:
    """The row tables of :func:`him.depth._disc_kernels.disc_tables` for discs up to ``m`` px and the
    running sums of their row totals (read-only, shared by the frames at the same hand depth; the latest
    are kept within :data:`_TABLE_CACHE_BYTES`)."""
    key = (np.ascontiguousarray(radii, np.float64).tobytes(), m)
    with _table_lock:
        hit = _table_cache.get(key)
        if hit is not None:
            _table_cache.move_to_end(key)
            return hit
    r = np.frombuffer(key[0], np.float64)
    table = np.empty((m + 1, 2 * m + 2, -(-r.size // LANES) * LANES), np.int64)
    k.disc_tables(r, _radius_grid(m), table, np.empty((2 * m + 1) ** 2, np.float32))
    totals = np.zeros((2 * m + 2, table.shape[2]), np.int64)
    np.cumsum(table[np.abs(np.arange(-m, m + 1)), -1], axis=0, out=totals[1:])
    table.flags.writeable = False
    totals.flags.writeable = False
    with _table_lock:
        _table_cache[key] = (table, totals)
        size = sum(t.nbytes + s.nbytes for t, s in _table_cache.values())
        while size > _TABLE_CACHE_BYTES and len(_table_cache) > 1:
            t, s = _table_cache.popitem(last=False)[1]
            size -= t.nbytes + s.nbytes
    return table, totals


def disc_sums(mask_u8: np.ndarray, ys: np.ndarray, xs: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """(U, n) float32 sums of the normalised disc kernels over ``mask_u8`` at pixels ``(ys, xs)``.

    The discs must lie inside ``mask_u8`` (the caller pads it). Exact sums rounded once to float32
    (:mod:`him.depth._disc_kernels`); compiled up to discs of :data:`TABLE_MAX_PX` px.
    """
    m = int(np.ceil(radii.max() + 0.5))
    k = feature_kernels() if m <= TABLE_MAX_PX else None
    if k is None:
        return _disc_sums_numpy(mask_u8, ys, xs, radii)
    table, totals = row_tables(k, radii, m)
    h, w = mask_u8.shape
    nxt = np.empty((h, w + 1), np.int32)
    k.row_transitions(mask_u8, nxt)
    out = np.empty((radii.size, ys.size), np.float32)
    below = np.full(ys.size, -1, np.int64)
    k.disc_sums_table(mask_u8, nxt, ys, xs, below, table, totals, np.empty((2, LANES), np.int64), out)
    return out
