"""Compiled kernels of the Kinect v1 sensor model (:mod:`him.depth.noise`), compiled with numba by
:func:`him.depth._kernels.load_kernels`.

The per-row steps, the same arithmetic as the numpy path (float32; window sums in float64 prefix sums of
the same order) on the same random bits:

The noise field correlated over the window comes first (:mod:`him.depth._noise_kernels`). Then:

* :func:`disparity_row`: the ideal disparity ``f·b / (step · z)`` of a row (0 where nothing is hit).
* :func:`quantise_row`: the projector shadow scan, cos²θ from the one-sided disparity gradients,
  Nguyen's σz times the row's noise, rounding to the disparity grid, the validity tests and the reading
  ``f·b / level`` (m, or whole mm). The shadow scan is serial; the rest is branch-free and vectorised
  (numpy's error model: x/0 gives ±inf or NaN as in numpy, no exception).
* :func:`window_row_sums` and :func:`window_row_test`: the window's reading count and the sums of the
  ideal disparity and of its square (row prefix sums whose ``k``-px differences accumulate down the
  columns, as :func:`him.depth.disparity.box_sum` adds them), then no reading where the window sees
  too few dots or the pixel is on its minority surface.

:func:`frame_pipeline` runs them interleaved down the frame: the disparity of row ``t + 1``, the
reading of row ``t``, its window sums, and the test of row ``t − k // 2``, whose window is then
complete, so that the disparities, readings and column sums live in rings of a few rows (in cache)
instead of whole frames. :func:`quantise_frame` and :func:`window_filter` are the same steps frame after
frame.

The one difference from the numpy path: θ = arccos(cos θ) is a polynomial (Abramowitz & Stegun 4.4.46,
absolute error ≤ 2·10⁻⁸ rad, below float32 resolution, evaluated with fused multiply-adds), which the
compiler vectorises; it moves σz by about one float32 ulp, so a reading rarely lands on the neighbouring
disparity level.
"""

from __future__ import annotations

import numpy as np

from him.depth._numba import fma32

__all__ = [
    "disparity_row",
    "frame_pipeline",
    "quantise_frame",
    "quantise_row",
    "window_filter",
    "window_row_sums",
    "window_row_test",
]

# arccos(x) ≈ √(1 − x) · Σ a_k x^k on [0, 1] (Abramowitz & Stegun 4.4.46).
_A0 = np.float32(1.5707963050)
_A1 = np.float32(-0.2145988016)
_A2 = np.float32(0.0889789874)
_A3 = np.float32(-0.0501743046)
_A4 = np.float32(0.0308918810)
_A5 = np.float32(-0.0170881256)
_A6 = np.float32(0.0066700901)
_A7 = np.float32(-0.0012624911)
_ONE = np.float32(1.0)
_ZERO = np.float32(0.0)
_HALF_PI = np.float32(np.pi / 2)
_TWELFTH = np.float32(1 / 12)
_INF = np.float32(np.inf)


def disparity_row(zr: np.ndarray, k_disp: np.float32, far_eff: np.float32, dst: np.ndarray) -> None:
    """``dst = k_disp / z`` where ``0 < z < far_eff``, else 0 ((W,) float32 rows)."""
    for u in range(zr.size):
        zz = zr[u]
        d = k_disp / zz
        dst[u] = d if (zz > _ZERO and zz < far_eff) else _ZERO


def quantise_row(
    zr: np.ndarray,
    dr: np.ndarray,
    up: np.ndarray,
    dn: np.ndarray,
    noise: np.ndarray,
    cols: np.ndarray,
    uc: np.ndarray,
    vcv: np.float32,
    q2r: np.ndarray,
    consts: np.ndarray,
    z_hi: np.float32,
    k_out: np.float32,
    right: bool,
    mm: bool,
    lit: np.ndarray,
    gu: np.ndarray,
    out: np.ndarray,
) -> None:
    """A row's readings after noise and quantisation (0 = no reading; negative: seen beyond the incidence
    cut-off, for the window test to decide).

    Args:
        zr, dr: (W,) float32 ideal depth (m) and disparity (steps) of the row; up, dn: the disparity of
            the rows above and below (a row of −inf above the first row, of +inf below the last).
        noise: (W,) float32 unit noise of the row, correlated over the window (:func:`noise_field`).
        cols: (W,) float32 column index in disparity steps; uc: (W,) ``u − cx``; vcv: ``v − cy`` (px);
            q2r: (W,) squared norm of the ray ``(x, y, 1)``.
        consts: (11,) float32: fx², fy² (px²), f·b/step, z_min (m), cos²θ_max, step/(f·b), the lowest
            disparity level whose reading fits uint16 mm, then Nguyen's sigma_angle, sigma_z0,
            sigma_quad, sigma_base (m).
        z_hi: no reading above (m); k_out: the reading is ``k_out / level``; right: projector on the
            camera's right; mm: round the readings to whole millimetres.
        lit: (W,) bool scratch; gu: (W,) float32 scratch; out: (W,) float32, the readings.
    """
    w = zr.size
    fx2, fy2, z_min, cos2_min = consts[0], consts[1], consts[3], consts[4]
    sig_scale, dq_min = consts[5], consts[6]
    s_angle, s_z0, s_quad, s_base = consts[7], consts[8], consts[9], consts[10]
    # Projector shadow: the projector column, rounded to the step, against its running extreme.
    if right:
        run = np.int32(2**31 - 1)
        for u in range(w - 1, -1, -1):
            p = np.int32(np.rint(cols[u] - dr[u]))
            lit[u] = p <= run
            run = min(run, p)
    else:
        run = np.int32(-(2**31))
        for u in range(w):
            p = np.int32(np.rint(cols[u] + dr[u]))
            lit[u] = p >= run
            run = max(run, p)
    # Horizontal gradient: of the forward and backward difference the smaller (ties: forward).
    fwd = dr[1] - dr[0]
    gu[0] = fwd if abs(fwd) <= _INF else _INF
    for u in range(1, w - 1):
        fwd = dr[u + 1] - dr[u]
        bwd = dr[u] - dr[u - 1]
        gu[u] = fwd if abs(fwd) <= abs(bwd) else bwd
    bwd = dr[w - 1] - dr[w - 2]
    gu[w - 1] = _INF if _INF <= abs(bwd) else bwd
    # cos²θ, σ of the added noise in disparity steps, the reading (no branches, so that it vectorises).
    for u in range(w):
        d = dr[u]
        fwd = dn[u] - d  # +inf at the frame's edges
        bwd = d - up[u]
        gv = fwd if abs(fwd) <= abs(bwd) else bwd
        g = gu[u]
        t = d - g * uc[u] - gv * vcv
        c2 = (d * d) / ((t * t + fx2 * (g * g) + fy2 * (gv * gv)) * q2r[u])
        c2 = _ONE if c2 > _ONE else c2  # NaN (no surface around) stays NaN
        seen = c2 == c2  # a surface around the pixel
        grazing = c2 < cos2_min  # its dots are not decoded; its window may still read it
        c2 = cos2_min if grazing else c2  # the noise of the steepest angle the sensor decodes
        x = np.sqrt(c2)
        p = fma32(x, _A7, _A6)
        p = fma32(x, p, _A5)
        p = fma32(x, p, _A4)
        p = fma32(x, p, _A3)
        p = fma32(x, p, _A2)
        p = fma32(x, p, _A1)
        p = fma32(x, p, _A0)
        theta = np.sqrt(_ONE - x) * p
        a = theta / (_HALF_PI - theta)
        zz = zr[u]
        sz = (s_quad * ((zz - s_z0) * (zz - s_z0)) + s_base) + (a * a) / np.sqrt(zz) * s_angle
        sd = sz * (d * d) * sig_scale
        var = sd * sd - _TWELFTH
        q = np.rint(d + np.sqrt(var if var > _ZERO else _ZERO) * noise[u])
        val = k_out / q
        val = np.rint(val) if mm else val
        ok = (zz >= z_min) & (zz <= z_hi) & seen & (q >= dq_min) & lit[u]
        val = -val if grazing else val  # marked for the window pass, which decides and unmarks
        out[u] = val if ok else _ZERO


def window_row_sums(
    rd: np.ndarray, dv: np.ndarray, r: int, row: np.ndarray, prev: np.ndarray, cur: np.ndarray
) -> None:
    """One row into the window's column sums: ``cur = prev +`` the ``2r + 1``-px row sums of the reading
    count, the ideal disparity and its square over the pixels with a reading (``rd > 0``).

    Args:
        rd, dv: (W,) float32 readings and ideal disparity of the row.
        r: half the window's side; row: (3, W + 1) float64 scratch; prev, cur: (3, W) float64.
    """
    w = rd.size
    a0 = 0.0
    a1 = 0.0
    a2 = 0.0
    row[0, 0] = 0.0
    row[1, 0] = 0.0
    row[2, 0] = 0.0
    for u in range(w):
        ok = rd[u] > 0
        x = np.float64(dv[u]) if ok else 0.0
        a0 += 1.0 if ok else 0.0
        a1 += x
        a2 += x * x
        row[0, u + 1] = a0
        row[1, u + 1] = a1
        row[2, u + 1] = a2
    for c in range(3):
        rc, pc, cc = row[c], prev[c], cur[c]
        for u in range(min(r, w)):
            cc[u] = pc[u] + (rc[min(u + r + 1, w)] - rc[0])
        n_mid = w - 2 * r
        if n_mid > 0:
            a, b, pm, cm = rc[2 * r + 1 : w + 1], rc[0:n_mid], pc[r : w - r], cc[r : w - r]
            for u in range(n_mid):
                cm[u] = pm[u] + (a[u] - b[u])
        for u in range(max(w - r, min(r, w)), w):
            cc[u] = pc[u] + (rc[w] - rc[max(u - r, 0)])


def window_row_test(
    rd: np.ndarray,
    dv: np.ndarray,
    hi: np.ndarray,
    lo: np.ndarray,
    n_v: float,
    nx: np.ndarray,
    min_fraction: float,
    ratio: float,
) -> None:
    """The window test of a row, in place: 0 where the window (column sums ``hi − lo``) has fewer than
    ``min_fraction · n_v · nx`` readings (``n_v`` rows and ``nx`` columns of it inside the image) or the
    pixel is on its minority surface, else the reading made positive.

    The tests of :func:`him.depth.disparity.window_keep`, times n² (no division), branch-free so that it
    vectorises.
    """
    for u in range(rd.size):
        nn = hi[0, u] - lo[0, u]
        s1 = hi[1, u] - lo[1, u]
        nv = nn * (hi[2, u] - lo[2, u]) - s1 * s1  # n² var
        e = s1 - nn * np.float64(dv[u])  # n (m − d)
        minority = (nv > (ratio * s1) * (ratio * s1)) & (e * e > nv)
        rd[u] = _ZERO if (nn < min_fraction * (n_v * nx[u])) | minority else abs(rd[u])


def quantise_frame(
    z: np.ndarray,
    field: np.ndarray,
    cols: np.ndarray,
    uc: np.ndarray,
    vc: np.ndarray,
    q2: np.ndarray,
    consts: np.ndarray,
    far_eff: np.float32,
    z_hi: np.float32,
    k_out: np.float32,
    right: bool,
    mm: bool,
    disp: np.ndarray,
    lit: np.ndarray,
    gu: np.ndarray,
    out: np.ndarray,
) -> None:
    """:func:`quantise_row` over the frame: ``field`` (H, W) float32 noise (:func:`noise_field`),
    ``disp`` and ``out`` (H, W) float32 (see :func:`quantise_row` for the other arguments; ``vc``: (H,)
    ``v − cy``; ``q2``: (H, W))."""
    h = z.shape[0]
    edge = np.full((2, z.shape[1]), _INF, np.float32)  # the rows beyond the frame's edges
    edge[0] = -_INF
    for v in range(h):
        disparity_row(z[v], consts[2], far_eff, disp[v])
    for v in range(h):
        up = disp[v - 1] if v > 0 else edge[0]
        dn = disp[v + 1] if v + 1 < h else edge[1]
        quantise_row(
            z[v],
            disp[v],
            up,
            dn,
            field[v],
            cols,
            uc,
            vc[v],
            q2[v],
            consts,
            z_hi,
            k_out,
            right,
            mm,
            lit,
            gu,
            out[v],
        )


def window_filter(
    reading: np.ndarray,
    disp: np.ndarray,
    k: int,
    ny: np.ndarray,
    nx: np.ndarray,
    min_fraction: float,
    ratio: float,
    row: np.ndarray,
    cols: np.ndarray,
) -> None:
    """The window test of :func:`window_row_test` over a frame of readings, in place.

    Args:
        reading, disp: (H, W) float32 readings and ideal disparity.
        k: window side (odd); ny, nx: (H,), (W,) float64 rows and columns of each window in the image.
        min_fraction, ratio: the least fraction of the window with a reading, the mixed-depth ratio.
        row: (3, W + 1) float64 scratch; cols: (k + 1, 3, W) float64 scratch (a ring of column sums).
    """
    h = reading.shape[0]
    r = k // 2
    ring = cols.shape[0]
    cols[0] = 0.0
    for t in range(h + r):
        if t < h:
            window_row_sums(reading[t], disp[t], r, row, cols[t % ring], cols[(t + 1) % ring])
        v = t - r
        if v >= 0:
            hi, lo = cols[min(v + r + 1, h) % ring], cols[max(v - r, 0) % ring]
            window_row_test(reading[v], disp[v], hi, lo, ny[v], nx, min_fraction, ratio)


def frame_pipeline(
    z: np.ndarray,
    field: np.ndarray,
    cols: np.ndarray,
    uc: np.ndarray,
    vc: np.ndarray,
    q2: np.ndarray,
    consts: np.ndarray,
    far_eff: np.float32,
    z_hi: np.float32,
    k_out: np.float32,
    right: bool,
    mm: bool,
    k: int,
    ny: np.ndarray,
    nx: np.ndarray,
    min_fraction: float,
    ratio: float,
    disp: np.ndarray,
    rd: np.ndarray,
    row: np.ndarray,
    sums: np.ndarray,
    lit: np.ndarray,
    gu: np.ndarray,
    out: np.ndarray,
) -> None:
    """:func:`quantise_frame` and :func:`window_filter` interleaved row by row: the reading of row ``t``,
    its window sums, then the test of row ``t − k // 2``, whose window is complete.

    Args:
        disp, rd: (R, W) float32 rings of disparities and readings, R >= k + 3.
        sums: (k + 1, 3, W) float64 ring of column sums; row: (3, W + 1) float64 scratch.
        out: (H, W) uint16 (whole mm, from whole-mm readings) or float32, the tested readings.
        Others: as :func:`quantise_frame` and :func:`window_filter`.
    """
    h = z.shape[0]
    r = k // 2
    nd = disp.shape[0]
    ns = sums.shape[0]
    sums[0] = 0.0
    edge = np.full((2, z.shape[1]), _INF, np.float32)  # the rows beyond the frame's edges
    edge[0] = -_INF
    disparity_row(z[0], consts[2], far_eff, disp[0])
    for t in range(h):
        if t + 1 < h:
            disparity_row(z[t + 1], consts[2], far_eff, disp[(t + 1) % nd])
        dr = disp[t % nd]
        up = disp[(t - 1) % nd] if t > 0 else edge[0]
        dn = disp[(t + 1) % nd] if t + 1 < h else edge[1]
        quantise_row(
            z[t],
            dr,
            up,
            dn,
            field[t],
            cols,
            uc,
            vc[t],
            q2[t],
            consts,
            z_hi,
            k_out,
            right,
            mm,
            lit,
            gu,
            rd[t % nd],
        )
        window_row_sums(rd[t % nd], dr, r, row, sums[t % ns], sums[(t + 1) % ns])
        if t >= r:
            _tested_row(t - r, h, r, rd, disp, sums, ny, nx, min_fraction, ratio, out)
    for v in range(max(h - r, 0), h):
        _tested_row(v, h, r, rd, disp, sums, ny, nx, min_fraction, ratio, out)


def _tested_row(
    v: int,
    h: int,
    r: int,
    rd: np.ndarray,
    disp: np.ndarray,
    sums: np.ndarray,
    ny: np.ndarray,
    nx: np.ndarray,
    min_fraction: float,
    ratio: float,
    out: np.ndarray,
) -> None:
    """:func:`window_row_test` of row ``v`` (its readings and column sums in their rings) into ``out``."""
    nd, ns = rd.shape[0], sums.shape[0]
    hi, lo = sums[min(v + r + 1, h) % ns], sums[max(v - r, 0) % ns]
    x = rd[v % nd]
    window_row_test(x, disp[v % nd], hi, lo, ny[v], nx, min_fraction, ratio)
    o = out[v]
    for u in range(o.size):
        o[u] = x[u]
