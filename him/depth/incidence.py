"""Incidence angle between the camera ray and the surface normal, from a disparity (inverse depth) image.

In inverse depth a plane is affine in the pixel coordinates: for a plane ``n·P = c`` seen by a pinhole
camera, ``d = f·b/z = (f·b/c)(n_x x + n_y y + n_z)`` with ``x = (u − cx)/fx``, ``y = (v − cy)/fy``. So
the disparity gradient ``(g_u, g_v)`` (disparity per pixel) gives the normal up to scale,
``n ∝ (fx g_u, fy g_v, d − (u − cx) g_u − (v − cy) g_v)``, and with the ray ``q = (x, y, 1)``::

    cos²θ = d² / (|n|² · |q|²)

This is the normal of the back-projected points' finite differences, written without forming the
points. The gradient is one-sided: of the forward and backward difference the smaller in magnitude, so
a pixel beside a depth discontinuity takes its slope from its own surface and not from the jump.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from him.depth._checks import check_int
from him.depth.camera import CameraIntrinsics, check_intrinsics
from him.errors import InvalidInputError

__all__ = ["IncidenceWorkspace", "incidence_cos"]


class IncidenceWorkspace:
    """Preallocated buffers and per-camera constants for :meth:`cos2` on bands of ``rows`` rows.

    Args:
        intrinsics: camera of the full image the bands are cut from.
        rows: the largest band height that will be passed.
    """

    def __init__(self, intrinsics: CameraIntrinsics, rows: int) -> None:
        check_intrinsics(intrinsics)
        h, w = intrinsics.shape
        rows = check_int(rows, "rows", 1, h)
        self.fx2 = np.float32(intrinsics.fx**2)
        self.fy2 = np.float32(intrinsics.fy**2)
        self.uc = (np.arange(w) - intrinsics.cx).astype(np.float32)
        self.vc = (np.arange(h) - intrinsics.cy).astype(np.float32)[:, None]
        # |q|² = (1 + x²) + y² in float32, from its column and row terms (the compiled path adds them).
        self.q2u = (1.0 + (self.uc / np.float32(intrinsics.fx)) ** 2).astype(np.float32)
        self.q2v = ((self.vc[:, 0] / np.float32(intrinsics.fy)) ** 2).astype(np.float32)
        self.q2 = self.q2u + self.q2v[:, None]  # (H, W)
        self._dh = np.empty(rows * w, np.float32)
        self._dv = np.empty((rows + 1, w), np.float32)
        self._abs = np.empty((rows + 1) * w, np.float32)
        self._m = np.empty((rows + 1) * w, bool)
        self._gu = np.empty(rows * w, np.float32)
        self._gv = np.empty((rows, w), np.float32)
        self._t = np.empty((rows, w), np.float32)
        self.height, self.width = h, w

    def cos2(self, disp: np.ndarray, r0: int, r1: int, d2: np.ndarray, out: np.ndarray) -> np.ndarray:
        """cos²θ of rows ``r0:r1`` of the full disparity image ``disp``.

        Args:
            disp: (H, W) float32 C-contiguous disparity, any unit (0 where nothing was hit).
            r0, r1: the band of rows.
            d2: (r1 − r0, W) float32, receives ``disp[r0:r1]²``.
            out: (r1 − r0, W) float32, receives cos²θ in [0, 1] (NaN where the band and its
                neighbours are all empty).

        Returns:
            ``out``.
        """
        n, w, h = r1 - r0, self.width, self.height
        band = disp[r0:r1]
        flat = band.reshape(-1)
        # Horizontal: forward difference at k is dh[k], backward dh[k−1]; the last column has no forward.
        dh = self._dh[: n * w]
        np.subtract(flat[1:], flat[:-1], out=dh[:-1])
        dh.reshape(n, w)[:, -1] = np.inf
        a = self._abs[: n * w]
        np.abs(dh, out=a)
        m = self._m[: n * w]
        np.less_equal(a[1:], a[:-1], out=m[1:])
        gu = self._gu[: n * w]
        gu[0] = dh[0]
        gu[1:] = dh[:-1]
        np.copyto(gu[1:], dh[1:], where=m[1:])
        gu = gu.reshape(n, w)
        # Vertical: dv[j] = disp[r0 + j] − disp[r0 + j − 1], rows outside the image are inf.
        dv = self._dv[: n + 1]
        lo, hi = max(r0 - 1, 0), min(r1 + 1, h)
        j0 = lo - (r0 - 1)
        np.subtract(disp[lo + 1 : hi], disp[lo : hi - 1], out=dv[j0 : j0 + hi - lo - 1])
        dv[:j0] = np.inf
        dv[j0 + hi - lo - 1 :] = np.inf
        av = self._abs[: (n + 1) * w].reshape(n + 1, w)
        np.abs(dv, out=av)
        mv = self._m[: n * w].reshape(n, w)
        np.less_equal(av[1:], av[:-1], out=mv)
        gv = self._gv[:n]
        gv[...] = dv[:-1]
        np.copyto(gv, dv[1:], where=mv)
        # |n|² = fx² gu² + fy² gv² + (d − (u − cx) gu − (v − cy) gv)²
        t = self._t[:n]
        np.multiply(gu, self.uc, out=t)
        np.subtract(band, t, out=out)
        np.multiply(gv, self.vc[r0:r1], out=t)
        np.subtract(out, t, out=out)
        np.square(out, out=out)
        np.square(gu, out=t)
        t *= self.fx2
        out += t
        np.square(gv, out=t)
        t *= self.fy2
        out += t
        out *= self.q2[r0:r1]
        np.square(band, out=d2)
        np.divide(d2, out, out=out)
        np.minimum(out, 1.0, out=out)
        return out


def incidence_cos(depth_m: npt.ArrayLike, intrinsics: CameraIntrinsics) -> np.ndarray:
    """cos θ between each pixel's camera ray and its surface normal.

    Args:
        depth_m: (H, W) float, metres along the optical axis (at least 2 × 2); non-finite or ≤ 0 is no hit.
        intrinsics: camera of the image.

    Returns:
        (H, W) float32 in [0, 1]; 1 = surface facing the camera along the ray, 0 = grazing. Pixels
        without a hit read 0, or NaN when they and all their neighbours are empty.
    """
    check_intrinsics(intrinsics)
    z = np.asarray(depth_m)
    if z.ndim != 2 or z.shape != intrinsics.shape:
        raise InvalidInputError(f"depth_m has shape {z.shape}, the intrinsics expect {intrinsics.shape}")
    if z.dtype.kind != "f":
        raise InvalidInputError(f"depth_m must be a float array in metres, got dtype {z.dtype}")
    if min(z.shape) < 2:
        raise InvalidInputError(f"depth_m must be at least 2 × 2 to estimate normals, got {z.shape}")
    with np.errstate(divide="ignore", invalid="ignore"):
        disp = (1.0 / z).astype(np.float32)
    disp[~((z > 0) & np.isfinite(disp))] = 0.0
    ws = IncidenceWorkspace(intrinsics, z.shape[0])
    out = np.empty(z.shape, np.float32)
    with np.errstate(divide="ignore", invalid="ignore"):
        ws.cos2(disp, 0, z.shape[0], np.empty(z.shape, np.float32), out)
    return np.sqrt(out)
