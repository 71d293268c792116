"""Compiled kernels of the Kinect v1 sensor model (:mod:`him.depth.noise`), with numba.

numba is imported only by :func:`load_kernels`, on the first simulator that asks for the compiled path.
The kernels are single-threaded (``nogil``, so that threads of their own may run them side by side) and
compiled once per machine: the machine code is cached on disk (``cache=True``, numba's usual cache
directories or ``NUMBA_CACHE_DIR``); where no cache directory is writable they are compiled per process.

The passes over the image, the same arithmetic as the numpy path (float32; window sums in float64 prefix
sums of the same order) and the same random bits:

0. The noise field, correlated over the window: :func:`him.depth.disparity.correlated_noise`, the
   same code as the numpy path (one OpenCV separable filter, compiled).
1. :func:`quantise_frame`, row by row: ideal disparity of the whole frame, then per row the projector
   shadow scan, cos²θ from the one-sided disparity gradients, Nguyen's σz times the noise field,
   rounding to the disparity grid, the validity tests and the reading ``f·b / level`` (m, or whole
   mm). The shadow scan and the copy of the row's noise share one serial loop; the rest is
   branch-free and vectorised (numpy's error model: x/0 gives ±inf or NaN as in numpy, no exception).
2. :func:`window_filter`, one pass: the window's reading count and the mean and variance of its ideal
   disparity; no reading where it sees too few dots or the pixel is on its minority surface.
3. :func:`resample_frame`: each output pixel takes the reading at its jittered position (clamped to the
   image, i.e. borders replicate), into uint16 mm or float32 m.

The one difference from the numpy path: θ = arccos(cos θ) is a polynomial (Abramowitz & Stegun 4.4.46,
absolute error ≤ 2·10⁻⁸ rad, below float32 resolution), which the compiler vectorises; it moves σz by
about one float32 ulp, so a reading rarely lands on the neighbouring disparity level.
"""

from __future__ import annotations

import logging
import os
from functools import lru_cache
from types import SimpleNamespace
from typing import Literal

import numpy as np

from him._validation import format_choices
from him.depth.disparity import correlated_noise
from him.depth.incidence import IncidenceWorkspace
from him.errors import InvalidInputError

__all__ = [
    "BACKENDS",
    "BACKEND_ENV",
    "Backend",
    "CompiledFrame",
    "load_kernels",
    "quantise_frame",
    "resample_frame",
    "resolve_backend",
    "window_filter",
]

log = logging.getLogger(__name__)

Backend = Literal["auto", "numpy", "numba"]
BACKENDS: tuple[str, ...] = ("auto", "numpy", "numba")
"""Implementations of the sensor model: numba when it imports (``auto``), or the one named."""
BACKEND_ENV = "HIM_DEPTH_BACKEND"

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
    noise: np.ndarray,
    out: np.ndarray,
) -> None:
    """Each pixel's reading after noise and quantisation, before the lateral jitter (0 = no reading).

    Args:
        z: (H, W) float32 C-contiguous ideal depth, metres.
        field: (H, W) float32 unit noise, correlated over the window
            (:func:`him.depth.disparity.correlated_noise`).
        cols: (W,) float32 column index in disparity steps.
        uc, vc: (W,), (H,) float32 ``u − cx`` and ``v − cy``, pixels.
        q2: (H, W) float32 squared norm of the ray ``(x, y, 1)``.
        consts: (11,) float32: fx², fy² (px²), f·b/step (disparity in steps = that / z), z_min (m),
            cos²θ_max, step/(f·b), the lowest disparity level whose reading fits uint16 mm, then Nguyen's
            sigma_angle, sigma_z0, sigma_quad, sigma_base (m).
        far_eff: depths from here on are no hit (m); z_hi: no reading above (m).
        k_out: the reading is ``k_out / level`` (f·b/step for metres, 1000 times that for millimetres).
        right: True for a projector on the camera's right (+x), False for its left.
        mm: round the readings to integer millimetres.
        disp: (H, W) float32 scratch, receives the ideal disparity in steps (0 = no hit).
        lit: (W,) bool scratch; gu, noise: (W,) float32 scratch.
        out: (H, W) float32, receives the readings (m, or integer mm when ``mm``; 0 = no reading).
    """
    h, w = z.shape
    fx2, fy2, k_disp, z_min, cos2_min, sig_scale, dq_min = consts[:7]
    s_angle, s_z0, s_quad, s_base = consts[7:11]
    inf = np.float32(np.inf)
    for v in range(h):
        for u in range(w):
            zz = z[v, u]
            d = k_disp / zz
            disp[v, u] = d if (zz > _ZERO and zz < far_eff) else _ZERO
    for v in range(h):
        dr, zr, q2r, vcv = disp[v], z[v], q2[v], vc[v]
        up = disp[v - 1] if v > 0 else dr
        dn = disp[v + 1] if v + 1 < h else dr
        # Projector shadow: the projector column, rounded to the step, against its running extreme.
        # The same (serial) loop copies the row's noise.
        if right:
            run = np.int32(2**31 - 1)
            for u in range(w - 1, -1, -1):
                p = np.int32(np.rint(cols[u] - dr[u]))
                lit[u] = p <= run
                run = min(run, p)
                noise[u] = field[v, u]
        else:
            run = np.int32(-(2**31))
            for u in range(w):
                p = np.int32(np.rint(cols[u] + dr[u]))
                lit[u] = p >= run
                run = max(run, p)
                noise[u] = field[v, u]
        # Horizontal gradient: of the forward and backward difference the smaller (ties: forward).
        fwd = dr[1] - dr[0]
        gu[0] = fwd if abs(fwd) <= inf else inf
        for u in range(1, w - 1):
            fwd = dr[u + 1] - dr[u]
            bwd = dr[u] - dr[u - 1]
            gu[u] = fwd if abs(fwd) <= abs(bwd) else bwd
        bwd = dr[w - 1] - dr[w - 2]
        gu[w - 1] = inf if inf <= abs(bwd) else bwd
        # cos²θ, σ of the added noise in disparity steps, the reading (no branches, so that it vectorises).
        for u in range(w):
            d = dr[u]
            fwd = dn[u] - d if v + 1 < h else inf
            bwd = d - up[u] if v > 0 else inf
            gv = fwd if abs(fwd) <= abs(bwd) else bwd
            g = gu[u]
            t = d - g * uc[u] - gv * vcv
            c2 = (d * d) / ((t * t + fx2 * (g * g) + fy2 * (gv * gv)) * q2r[u])
            c2 = _ONE if c2 > _ONE else c2  # NaN (no surface around) stays NaN
            seen = c2 == c2  # a surface around the pixel
            grazing = c2 < cos2_min  # its dots are not decoded; its window may still read it
            c2 = cos2_min if grazing else c2  # the noise of the steepest angle the sensor decodes
            x = np.sqrt(c2)
            theta = np.sqrt(_ONE - x) * (
                _A0 + x * (_A1 + x * (_A2 + x * (_A3 + x * (_A4 + x * (_A5 + x * (_A6 + x * _A7))))))
            )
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
            out[v, u] = val if ok else _ZERO


def window_filter(
    reading: np.ndarray,
    disp: np.ndarray,
    k: int,
    min_count: np.ndarray,
    ratio: float,
    row: np.ndarray,
    cols: np.ndarray,
) -> None:
    """Zero the readings whose window has too few dots or puts them on its minority surface.

    A negative reading is a pixel seen at a grazing angle (its own dots are not decoded): it does not
    count as a dot, and it reads (made positive) when its window has enough dots.

    One pass for the three window sums of :func:`him.depth.disparity.window_keep` (the reading count
    ``n`` and the sums of the ideal disparity ``d`` and of ``d²`` over the pixels with a reading): per
    row the float64 prefix sums along the row, whose ``k``-px differences accumulate down the columns;
    then per row the ``k``-row differences of those and the test. The additions are those of
    :func:`him.depth.disparity.box_sum` in the same order, so the results are identical.

    Args:
        reading: (H, W) float32 readings, 0 = no reading; zeroed in place.
        disp: (H, W) float32 ideal disparity.
        k: window side, pixels (odd).
        min_count: (H, W) float64 least reading count per window.
        ratio: the mixed-depth ratio.
        row: (3, W + 1) float64 scratch; cols: (3, H + 1, W) float64 scratch.
    """
    h, w = reading.shape
    r = k // 2
    for u in range(w):
        cols[0, 0, u] = 0.0
        cols[1, 0, u] = 0.0
        cols[2, 0, u] = 0.0
    row[0, 0] = 0.0
    row[1, 0] = 0.0
    row[2, 0] = 0.0
    for v in range(h):
        a0 = 0.0
        a1 = 0.0
        a2 = 0.0
        for u in range(w):
            ok = reading[v, u] > 0
            x = np.float64(disp[v, u]) if ok else 0.0
            a0 += 1.0 if ok else 0.0
            a1 += x
            a2 += x * x
            row[0, u + 1] = a0
            row[1, u + 1] = a1
            row[2, u + 1] = a2
        for u in range(w):
            hi, lo = min(u + r + 1, w), max(u - r, 0)
            cols[0, v + 1, u] = cols[0, v, u] + (row[0, hi] - row[0, lo])
            cols[1, v + 1, u] = cols[1, v, u] + (row[1, hi] - row[1, lo])
            cols[2, v + 1, u] = cols[2, v, u] + (row[2, hi] - row[2, lo])
    for v in range(h):
        hi, lo = min(v + r + 1, h), max(v - r, 0)
        for u in range(w):
            if reading[v, u] != 0:
                nn = cols[0, hi, u] - cols[0, lo, u]
                m = (cols[1, hi, u] - cols[1, lo, u]) / nn
                var = (cols[2, hi, u] - cols[2, lo, u]) / nn - m * m
                e = m - np.float64(disp[v, u])
                minority = (var > (ratio * m) * (ratio * m)) and (e * e > var)
                if nn < min_count[v, u] or minority:
                    reading[v, u] = 0
                elif reading[v, u] < 0:
                    reading[v, u] = -reading[v, u]


def resample_frame(
    reading: np.ndarray,
    bits: np.ndarray,
    offsets: np.ndarray,
    dv: np.ndarray,
    du: np.ndarray,
    r: int,
    out: np.ndarray,
) -> None:
    """Lateral jitter: each output pixel takes the reading at its jittered position (borders replicate).

    Args:
        reading: (H, W) float32 C-contiguous readings before the jitter.
        bits: (H·W,) uint16 random draws, one per pixel in row-major order.
        offsets: (65536,) int32 ``dv·W + du`` of each draw, for pixels far enough from the border.
        dv, du: (65536,) int8 row and column offsets of each draw, for the others (clamped).
        r: the largest offset, ``max(|dv|, |du|)``.
        out: (H, W) uint16 or float32, receives the jittered readings.
    """
    h, w = reading.shape
    flat = reading.ravel()
    for v in range(h):
        row = v * w
        if r <= v < h - r and w > 2 * r:
            for u in range(r):
                b = bits[row + u]
                out[v, u] = reading[v + dv[b], min(max(u + du[b], 0), w - 1)]
            for u in range(r, w - r):
                out[v, u] = flat[row + u + offsets[bits[row + u]]]
            for u in range(w - r, w):
                b = bits[row + u]
                out[v, u] = reading[v + dv[b], min(max(u + du[b], 0), w - 1)]
        else:
            for u in range(w):
                b = bits[row + u]
                out[v, u] = reading[min(max(v + dv[b], 0), h - 1), min(max(u + du[b], 0), w - 1)]


class CompiledFrame:
    """Buffers and constants of the compiled path for one camera; one frame per call (not thread-safe).

    Args:
        kernels: from :func:`load_kernels`.
        incidence: the camera's incidence constants (``uc``, ``vc``, ``q2``, ``fx2``, ``fy2``).
        cols: (W,) float32 column index in disparity steps.
        consts: the 11 per-camera constants of :func:`quantise_frame`.
        right: projector on the camera's right.
        gauss: (65536,) float32 Gaussian table.
        lateral: (dv, du) rounded lateral offsets of each 16-bit draw, or None for no jitter.
        window: the correlation window's side (px), the shape of the white noise drawn, the least
            reading count per pixel (H, W) and the mixed-depth ratio (:mod:`him.depth.disparity`).
    """

    def __init__(
        self,
        kernels: SimpleNamespace,
        incidence: IncidenceWorkspace,
        cols: np.ndarray,
        consts: np.ndarray,
        right: bool,
        gauss: np.ndarray,
        lateral: tuple[np.ndarray, np.ndarray] | None,
        window: tuple[int, np.ndarray, np.ndarray, float],
    ) -> None:
        h, w = incidence.height, incidence.width
        self._k = kernels
        self._gauss = gauss
        self._window = window
        self._row = np.empty((3, w + 1), np.float64)
        self._cols = np.empty((3, h + 1, w), np.float64)
        self._field = np.empty((h, w), np.float32)
        self._args = (
            cols,
            incidence.uc,
            np.ascontiguousarray(incidence.vc.ravel()),
            np.ascontiguousarray(np.broadcast_to(incidence.q2, (h, w))),
            np.ascontiguousarray(consts, np.float32),
        )
        self._right = bool(right)
        self._z = np.empty((h, w), np.float32)
        self._disp = np.empty((h, w), np.float32)
        self._reading = np.empty((h, w), np.float32)
        self._rows = (np.empty(w, bool), np.empty(w, np.float32), np.empty(w, np.float32))
        self._lateral = None
        if lateral is not None:
            dv, du = lateral
            r = int(max(np.abs(dv).max(), np.abs(du).max()))
            self._lateral = ((dv * w + du).astype(np.int32), dv.astype(np.int8), du.astype(np.int8), r)

    def __call__(
        self, z: np.ndarray, bits: np.ndarray, far_eff: float, z_hi: float, k_out: float, out: np.ndarray
    ) -> np.ndarray:
        """One frame into ``out`` ((H, W) uint16 mm or float32 m) from ``z`` ((H, W) float metres)."""
        if not (z.dtype == np.float32 and z.flags.c_contiguous):
            np.copyto(self._z, z, casting="same_kind")
            z = self._z
        n = z.size
        scalars = (
            np.float32(far_eff),
            np.float32(z_hi),
            np.float32(k_out),
            self._right,
            out.dtype == np.uint16,
        )
        k, white_shape, min_count, ratio = self._window
        n_white = white_shape[0] * white_shape[1]
        white = np.take(self._gauss, bits[:n_white]).reshape(white_shape)
        correlated_noise(white, k, self._field)
        self._k.quantise_frame(z, self._field, *self._args, *scalars, self._disp, *self._rows, self._reading)
        self._k.window_filter(self._reading, self._disp, k, min_count, ratio, self._row, self._cols)
        if self._lateral is None:
            np.copyto(out, self._reading, casting="unsafe")
        else:
            self._k.resample_frame(self._reading, bits[n_white : n_white + n], *self._lateral, out)
        return out


@lru_cache(maxsize=1)
def load_kernels() -> SimpleNamespace | None:
    """The compiled kernels (``.quantise_frame``, ``.window_filter``, ``.resample_frame``), or None when
    numba is missing.

    Compilation happens on the first call of each kernel (about 2 s), or loads from the disk cache.
    """
    try:
        import numba
    except ImportError:
        return None
    kernels = {}
    for fn in (quantise_frame, window_filter, resample_frame):
        try:
            kernels[fn.__name__] = numba.njit(cache=True, nogil=True, error_model="numpy")(fn)
        except RuntimeError as exc:  # no writable cache directory: compile in every process
            log.debug("numba cache unavailable (%s); compiling %s without it", exc, fn.__name__)
            kernels[fn.__name__] = numba.njit(cache=False, nogil=True, error_model="numpy")(fn)
    return SimpleNamespace(**kernels)


def resolve_backend(backend: str | None) -> str:
    """``"numpy"`` or ``"numba"`` for a requested backend (None: ``$HIM_DEPTH_BACKEND``, else auto)."""
    source = "backend"
    if backend is None:
        backend, source = os.environ.get(BACKEND_ENV, "auto"), BACKEND_ENV
    if backend not in BACKENDS:
        raise InvalidInputError(f"unknown {source} {backend!r}; expected one of: {format_choices(BACKENDS)}")
    if backend != "numpy" and load_kernels() is None:
        if backend == "numba":
            raise InvalidInputError(
                "backend 'numba' needs numba, which is not installed; install it with `pip install numba` "
                "(a dependency of him-skill-transfer) or choose backend='auto' or 'numpy'"
            )
        backend = "numpy"
    return "numpy" if backend == "numpy" else "numba"
