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

from him.depth import _noise_kernels as nk
from him.depth import _window_kernels as wk
from him.depth._numba import fma32

__all__ = ["disparity_row", "frame_pipeline", "quantise_frame", "quantise_row"]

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
    q2u: np.ndarray,
    q2v: np.float32,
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
            q2u, q2v: the squared norm of the ray ``(x, y, 1)`` is ``q2u[u] + q2v`` (float32):
            ``1 + x²`` ((W,)) and the row's ``y²``.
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
        c2 = (d * d) / ((t * t + fx2 * (g * g) + fy2 * (gv * gv)) * (q2u[u] + q2v))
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


def quantise_frame(
    z: np.ndarray,
    field: np.ndarray,
    cols: np.ndarray,
    uc: np.ndarray,
    vc: np.ndarray,
    q2u: np.ndarray,
    q2v: np.ndarray,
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
    """:func:`quantise_row` over the frame: ``field`` (H, W) float32 noise
    (:func:`him.depth._noise_kernels.noise_field`), ``disp`` and ``out`` (H, W) float32 (see
    :func:`quantise_row` for the other arguments; ``vc``, ``q2v``: (H,) ``v − cy`` and ``y²``)."""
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
            q2u,
            q2v[v],
            consts,
            z_hi,
            k_out,
            right,
            mm,
            lit,
            gu,
            out[v],
        )


def frame_pipeline(
    z: np.ndarray,
    noise: tuple[np.ndarray, np.ndarray, tuple[np.float64, np.float32, np.float32]],
    rings: tuple[np.ndarray, np.ndarray, np.ndarray],
    cols: np.ndarray,
    uc: np.ndarray,
    vc: np.ndarray,
    q2u: np.ndarray,
    q2v: np.ndarray,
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
    """The frame in one pass: per row ``t`` its noise (:func:`him.depth._noise_kernels.noise_row`), the
    disparity of row ``t + 1``, the reading of row ``t`` (:func:`quantise_row`), its window sums, then the
    test of row ``t − k // 2``, whose window is complete (:func:`him.depth._window_kernels.tested_row`).

    Nothing of the frame's size is written but ``out``: the noise, disparities, readings and column sums
    live in rings of a few rows.

    Args:
        z: (H, W) float32 ideal depth (m).
        noise: the Gaussian table and the draws, ``(gauss, bits, scales)`` of
            :func:`him.depth._noise_kernels.noise_row`.
        rings: its ``(whites, tents, f)``: the white rows, the tent sums, and the (W,) float32 noise row.
        q2u, q2v: (W,), (H,) float32 terms of the squared ray norm ``q2u[u] + q2v[v]``.
        disp, rd: (R, W) float32 rings of disparities and readings, R >= k + 3.
        sums: (k + 1, 3, W) float64 ring of column sums; row: (3, W + 1) float64 scratch.
        out: (H, W) uint16 (whole mm, from whole-mm readings) or float32, the tested readings.
        Others: as :func:`quantise_row` (``vc``: (H,) ``v − cy``) and
            :func:`him.depth._window_kernels.window_filter`.
    """
    h = z.shape[0]
    r = k // 2
    nd = disp.shape[0]
    ns = sums.shape[0]
    gauss, bits, scales = noise
    whites, tents, f = rings
    nk.noise_start(gauss, bits, k, whites, tents)
    sums[0] = 0.0
    edge = np.full((2, z.shape[1]), _INF, np.float32)  # the rows beyond the frame's edges
    edge[0] = -_INF
    disparity_row(z[0], consts[2], far_eff, disp[0])
    for t in range(h):
        nk.noise_row(gauss, bits, k, t, scales, whites, tents, f)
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
            f,
            cols,
            uc,
            vc[t],
            q2u,
            q2v[t],
            consts,
            z_hi,
            k_out,
            right,
            mm,
            lit,
            gu,
            rd[t % nd],
        )
        wk.window_row_sums(rd[t % nd], dr, r, row, sums[t % ns], sums[(t + 1) % ns])
        if t >= r:
            wk.tested_row(t - r, h, r, rd, disp, sums, ny, nx, min_fraction, ratio, out)
    for v in range(max(h - r, 0), h):
        wk.tested_row(v, h, r, rd, disp, sums, ny, nx, min_fraction, ratio, out)
