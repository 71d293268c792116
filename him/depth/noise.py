"""Kinect v1 depth sensor model: ideal metric depth (as MuJoCo renders it) → what the sensor reports.

The model, applied to an ideal depth image ``z`` (metres along the optical axis):

1. **Projector shadow** (:mod:`him.depth.shadow`): no reading where the projector, a baseline
   ``b = 7.5 cm`` beside the camera, cannot light the point.
2. **Working range and incidence**: no reading outside ``[z_min, z_max]`` (0.4–4 m) or where nothing
   was hit. Where the angle θ between camera ray and surface normal (:mod:`him.depth.incidence`)
   exceeds ``max_incidence_deg`` (80°) the projected dots are too stretched to decode: such a pixel
   is no dot of any correlation window, but it reads when its own window holds enough dots (step 4),
   with the noise of that steepest decodable angle — so a grazing silhouette loses its pixels
   together, as the sensor's window does, not one by one.
3. **Axial noise and disparity quantisation**: the sensor measures disparity ``d = f·b/z`` in steps of
   1/8 px and reports ``f·b/d``, so its depth step is ``Δ ≈ z²/(8 f b)`` (2.9 mm at 1 m, 26 mm at
   3 m). Nguyen, Izadi & Lovell (2012, "Modeling Kinect sensor noise for improved 3D reconstruction
   and tracking") measured, on such quantised readings, ``σz(z, θ) = 0.0012 + 0.0019 (z − 0.4)² +
   0.0001/√z · θ²/(π/2 − θ)²`` m. Their fit gives the angle term only above 60°; it is applied at
   every angle here so that σz is continuous (below 60° it is at most 0.4 mm/√z). Gaussian noise of
   variance ``max(σz² − Δ²/12, 0)`` (in the disparity domain) is added before quantisation, so the
   total spread of the readings matches σz (Sheppard's correction; the added noise is ≥ 0.44 Δ in
   0.4–4 m, where that correction holds).
   The noise is not drawn per pixel: the sensor estimates disparity by correlating a window of
   ``window_px`` × ``window_px`` pixels (9 × 9), so the unit deviates are summed over that window
   (:mod:`him.depth.disparity`): a smooth field that keeps each pixel's spread at σz but turns the
   quantisation into the plateaus and staircases of a real frame.
4. **Correlation window** (:mod:`him.depth.disparity`): no reading where fewer than
   ``min_dot_fraction`` of the window's pixels see the pattern, or where the window straddles two
   depths and the pixel's own surface is its minority.
5. **Lateral noise** (off by default; the window models the edges): each output pixel reads the
   quantised depth at a position jittered by a Gaussian of ``lateral_sigma_px`` per axis (Nguyen et
   al. measured 0.8 px below 60°, which includes the window's own edge error), rounded to the nearest
   pixel. Image borders replicate.

Output: (H, W) uint16 millimetres, 0 = no reading (the Kinect/OpenNI convention).

Input policy: float depth only (an integer array is most likely millimetres already); NaN, ±inf,
values ≤ 0 and, when ``far`` is given, values ≥ ``far·(1 − 1e-3)`` (MuJoCo's far plane) are *no hit*.

Speed: Gaussian deviates are drawn by inverse-CDF lookup of 16-bit uniform draws (variance scaled to
exactly 1, tails truncated at ±4.3σ, values whole multiples of ``2^-21`` so that the noise field is
summed exactly: :mod:`him.depth.disparity`), and lateral offsets from a 16-bit table of the rounded 2-D
Gaussian; both take their bits from ``rng.bit_generator``, several times faster than
``rng.standard_normal``. The arithmetic runs in float32 over bands of rows small enough to stay in
cache. :class:`KinectDepthSimulator` keeps its buffers between frames (one instance per thread).

Backends: with numba installed the model runs compiled (:mod:`him.depth._kernels`): the noise field, then
one pass down the frame that quantises each row and applies the correlation window to the row whose
window is complete (rings of a few rows, in cache): ~4 ms of CPU per 640 × 480 frame and ~0.6 ms per
208 × 208 crop on one loaded core of the development machine, against ~57 and ~4.4 ms for numpy. It has
the same noise field and the same arithmetic on the same random bits; it differs from the numpy path
only in the last float32 bit of arccos, so a reading rarely moves to the neighbouring disparity level
(none did in the test scenes). ``backend="auto"`` (the default, or the environment variable
``HIM_DEPTH_BACKEND``) takes it when numba imports and the numpy path otherwise; ``"numpy"`` and
``"numba"`` force one.

Crops: pass the crop with ``intrinsics.cropped(origin, size)``. Within ``window_px // 2`` pixels of a
crop's edge the window sees only the crop (pass a crop that much larger and cut it for exact edges);
and an occluder outside the crop's edge facing the projector casts no shadow into it. Bands of full
rows are exact.
"""

from __future__ import annotations

import logging
import math
from functools import lru_cache

import numpy as np
import numpy.typing as npt
from scipy.special import ndtr, ndtri

from him._validation import check_positive
from him.depth._checks import check_int
from him.depth._kernels import BACKENDS, Backend, CompiledFrame, load_kernels, resolve_backend
from him.depth.camera import MAX_IMAGE_SIZE_PX, CameraIntrinsics
from him.depth.disparity import WHITE_BITS, correlated_noise_int, in_image_counts, noise_margin, window_keep
from him.depth.incidence import IncidenceWorkspace
from him.depth.kinect_v1 import KINECT_V1_PARAMS, KinectV1Params, depth_step, quantize_depth, sigma_z
from him.depth.shadow import shadow_from_disparity
from him.errors import InvalidInputError

__all__ = [
    "BACKENDS",
    "KINECT_V1_PARAMS",
    "KinectDepthSimulator",
    "KinectV1Params",
    "depth_step",
    "quantize_depth",
    "sigma_z",
    "simulate_kinect_depth",
]

log = logging.getLogger(__name__)

_FAR_TOLERANCE = 1e-3
_N_LUT = 65536


@lru_cache(maxsize=1)
def _gauss_lut() -> np.ndarray:
    """(65536,) int32 unit Gaussian deviates by inverse CDF, in units of ``2^-WHITE_BITS``."""
    g = ndtri((np.arange(_N_LUT) + 0.5) / _N_LUT)
    g /= np.sqrt(np.mean(g**2))
    g = np.rint(g * 2.0**WHITE_BITS).astype(np.int32)
    g.flags.writeable = False
    return g


@lru_cache(maxsize=8)
def _lateral_offsets(sigma_px: float) -> tuple[np.ndarray, np.ndarray]:
    """The rounded 2-D Gaussian as 65536 equiprobable ``(dv, du)`` cells (largest-remainder rounding)."""
    r = math.ceil(5 * sigma_px + 0.5)
    k = np.arange(-r, r + 1)
    p1 = ndtr((k + 0.5) / sigma_px) - ndtr((k - 0.5) / sigma_px)
    p = np.outer(p1, p1).ravel()
    p /= p.sum()
    counts = np.floor(p * _N_LUT).astype(np.int64)
    rest = _N_LUT - counts.sum()
    counts[np.argsort(counts - p * _N_LUT)[:rest]] += 1
    dv, du = np.meshgrid(k, k, indexing="ij")
    return np.repeat(dv.ravel(), counts), np.repeat(du.ravel(), counts)


class KinectDepthSimulator:
    """The sensor model for one camera, with its buffers kept between frames (not thread-safe).

    Args:
        intrinsics: camera of the images that will be passed (a crop's intrinsics for crops).
        params: sensor parameters.
        band_rows: rows processed together by the numpy path; by default bands of about 40 000 pixels,
            which keep the work buffers in cache.
        backend: ``"auto"`` (compiled with numba when it imports, else numpy), ``"numpy"`` or ``"numba"``;
            None reads the environment variable ``HIM_DEPTH_BACKEND`` (default ``"auto"``).

    Attributes:
        backend: the implementation in use, ``"numpy"`` or ``"numba"``.

    Call with ``(depth_m, rng, far=None)``; see :func:`simulate_kinect_depth`.
    """

    def __init__(
        self,
        intrinsics: CameraIntrinsics,
        params: KinectV1Params = KINECT_V1_PARAMS,
        band_rows: int | None = None,
        backend: Backend | None = None,
    ) -> None:
        if not isinstance(intrinsics, CameraIntrinsics):
            raise InvalidInputError(f"intrinsics must be a CameraIntrinsics, got {type(intrinsics).__name__}")
        if not isinstance(params, KinectV1Params):
            raise InvalidInputError(f"params must be a KinectV1Params, got {type(params).__name__}")
        if band_rows is not None:
            try:
                band_rows = check_int(band_rows, "band_rows", 1, MAX_IMAGE_SIZE_PX)
            except InvalidInputError:
                raise InvalidInputError(f"band_rows must be a positive integer, got {band_rows!r}") from None
        h, w = intrinsics.shape
        band_rows = max(2, 40_000 // w) if band_rows is None else band_rows
        if min(h, w) < 2:
            raise InvalidInputError(f"the image must be at least 2 × 2 pixels, got {h} × {w}")
        self.intrinsics, self.params = intrinsics, params
        s, fb = params.disparity_step_px, intrinsics.fx * params.baseline_m
        self._k_disp = np.float32(fb / s)  # disparity in steps = k_disp / z
        self._k_mm = np.float32(1000 * fb / s)  # millimetres = k_mm / disparity in steps
        self._k_m = np.float32(fb / s)
        self._sig_scale = np.float32(s / fb)  # σ in steps = σz · (disparity in steps)² · s / (f b)
        self._dq_min = np.float32(1000 * fb / s / 65535)  # below: the reading overflows uint16
        self._cos2_min = np.float32(math.cos(math.radians(params.max_incidence_deg)) ** 2)
        self._cols = (np.arange(w) / s).astype(np.float32)
        self._gauss = _gauss_lut()
        lateral = _lateral_offsets(float(params.lateral_sigma_px)) if params.lateral_sigma_px > 0 else None
        if lateral is not None and not (lateral[0].any() or lateral[1].any()):
            lateral = None  # jitter too small to move a pixel
        e = noise_margin(params.window_px)
        self._white_shape = (h + 2 * e, w + 2 * e)
        self._n_white = self._white_shape[0] * self._white_shape[1]
        self._n_bits = self._n_white + (h * w if lateral is not None else 0)
        self._min_count = params.min_dot_fraction * in_image_counts((h, w), params.window_px)
        self.backend = resolve_backend(backend)
        log.debug("Kinect sensor model for %d × %d px: %s backend", w, h, self.backend)
        if self.backend == "numba":
            consts = (
                *(intrinsics.fx**2, intrinsics.fy**2, self._k_disp, params.z_min_m, self._cos2_min),
                *(self._sig_scale, self._dq_min, params.sigma_angle_m, params.sigma_z0_m),
                *(params.sigma_quad_m, params.sigma_base_m),
            )
            ws = IncidenceWorkspace(intrinsics, 1)
            right = params.projector_side == "right"
            window = (params.window_px, self._white_shape, params.min_dot_fraction, params.mixed_depth_ratio)
            self._fast = CompiledFrame(
                load_kernels(), ws, self._cols, consts, right, self._gauss, lateral, window
            )
            return
        self._rows = rows = min(int(band_rows), h)
        self._inc = IncidenceWorkspace(intrinsics, rows)
        self._z = np.empty((h, w), np.float32)
        self._disp = np.empty((h, w), np.float32)
        self._hit = np.empty((h, w), bool)
        self._field = np.empty((h, w), np.float32)
        self._f = [np.empty((rows, w), np.float32) for _ in range(4)]
        self._i = [np.empty((rows, w), np.int32) for _ in range(2)]
        self._b = [np.empty((rows, w), bool) for _ in range(2)]
        self._grazing = np.zeros((h, w), bool)
        r = 0
        if lateral is not None:
            dv, du = lateral
            r = int(max(np.abs(dv).max(), np.abs(du).max()))
            wp = w + 2 * r
            self._lateral = (dv * wp + du).astype(np.intp)
            v, u = np.indices((h, w))
            self._base = ((v + r) * wp + (u + r)).astype(np.intp).ravel()
            self._idx = np.empty(h * w, np.intp)
        self._r = r
        self._pads = {np.uint16: np.zeros((h + 2 * r, w + 2 * r), np.uint16)}

    def __call__(
        self, depth_m: npt.ArrayLike, rng: np.random.Generator, far: float | None = None
    ) -> np.ndarray:
        """One frame: (H, W) float metres → (H, W) uint16 millimetres, 0 = no reading."""
        return self._frame(depth_m, rng, far, np.uint16)

    def measure_m(
        self, depth_m: npt.ArrayLike, rng: np.random.Generator, far: float | None = None
    ) -> np.ndarray:
        """As a call, but (H, W) float32 metres on the disparity grid, before the rounding to 1 mm.

        The same seed gives the same frame as a call, up to that rounding (0 = no reading).
        """
        return self._frame(depth_m, rng, far, np.float32)

    def _frame(
        self, depth_m: npt.ArrayLike, rng: np.random.Generator, far: float | None, dtype: type
    ) -> np.ndarray:
        if not isinstance(rng, np.random.Generator):
            raise InvalidInputError(
                "rng must be a numpy.random.Generator (np.random.default_rng(seed)), "
                f"got {type(rng).__name__}"
            )
        far_eff = np.inf if far is None else check_positive(far, "far") * (1 - _FAR_TOLERANCE)
        if depth_m is None:
            raise InvalidInputError("depth_m must be an (H, W) float array in metres, got None")
        z_in = np.asarray(depth_m)
        h, w = self.intrinsics.shape
        if z_in.shape != (h, w):
            raise InvalidInputError(
                f"depth_m has shape {z_in.shape}, the intrinsics expect {(h, w)} (height, width)"
            )
        if z_in.dtype.kind != "f":
            raise InvalidInputError(f"depth_m must be a float array in metres, got dtype {z_in.dtype}")
        bits = rng.bit_generator.random_raw((self._n_bits + 3) // 4).view(np.uint16)
        p = self.params
        z_hi = min(p.z_max_m, far_eff)
        if self.backend == "numba":
            k = self._k_mm if dtype is np.uint16 else self._k_m
            return self._fast(z_in, bits, far_eff, z_hi, k, np.empty((h, w), dtype))
        if z_in.dtype == np.float32 and z_in.flags.c_contiguous:
            z = z_in
        else:
            z = self._z
            np.copyto(z, z_in, casting="same_kind")
        n = h * w
        if dtype not in self._pads:
            self._pads[dtype] = np.zeros(self._pads[np.uint16].shape, dtype)
        pad = self._pads[dtype]
        interior = pad[self._r : self._r + h, self._r : self._r + w]
        with np.errstate(all="ignore"):
            disp, hit = self._disp, self._hit
            np.divide(self._k_disp, z, out=disp)
            np.greater(z, 0, out=hit)
            hit &= z < far_eff
            np.logical_not(hit, out=hit)
            np.copyto(disp, 0, where=hit)
            white = np.take(self._gauss, bits[: self._n_white]).reshape(self._white_shape)
            field = correlated_noise_int(white, p.window_px, self._field)
            for r0 in range(0, h, self._rows):
                r1 = min(r0 + self._rows, h)
                self._band(z, r0, r1, field[r0:r1], z_hi, interior[r0:r1])
            keep = window_keep(
                interior, disp, p.window_px, self._min_count, p.mixed_depth_ratio, grazing=self._grazing
            )
            np.copyto(interior, 0, where=~keep)
        out = np.empty((h, w), dtype)
        if not self._r:
            out[...] = interior
            return out
        r = self._r
        pad[:r, r : r + w] = pad[r, r : r + w]
        pad[r + h :, r : r + w] = pad[r + h - 1, r : r + w]
        pad[:, :r] = pad[:, r : r + 1]
        pad[:, r + w :] = pad[:, r + w - 1 : r + w]
        np.take(self._lateral, bits[self._n_white : self._n_white + n], out=self._idx, mode="clip")
        self._idx += self._base
        np.take(pad.reshape(-1), self._idx, out=out.reshape(-1), mode="clip")
        return out

    def _band(self, z: np.ndarray, r0: int, r1: int, noise: np.ndarray, z_hi: float, out: np.ndarray) -> None:
        """Rows ``r0:r1``: validity, noise and quantisation into ``out`` (uint16 mm or float32 m)."""
        p, n = self.params, r1 - r0
        zb, db = z[r0:r1], self._disp[r0:r1]
        f1, f2, f3, f4 = (f[:n] for f in self._f)
        valid, tmp = (b[:n] for b in self._b)
        np.greater_equal(zb, p.z_min_m, out=valid)
        np.less_equal(zb, z_hi, out=tmp)
        valid &= tmp
        shadow_from_disparity(db, self._cols, p.projector_side, f1, self._i[0][:n], self._i[1][:n], tmp)
        np.greater(valid, tmp, out=valid)  # valid and not shadowed
        d2, cos2 = f3, f2
        self._inc.cos2(self._disp, r0, r1, d2, cos2)
        np.equal(cos2, cos2, out=tmp)  # a surface around the pixel (NaN: none)
        valid &= tmp
        # Seen at a grazing angle, a pixel's own dots are not decoded: its window decides whether it
        # reads (window_keep), with the noise of the steepest angle the sensor decodes.
        np.less(cos2, self._cos2_min, out=self._grazing[r0:r1])
        np.maximum(cos2, self._cos2_min, out=cos2)
        # σz(z, θ) of Nguyen et al., then σ of the added noise in disparity steps.
        np.sqrt(cos2, out=f1)
        np.arccos(f1, out=f1)
        np.subtract(np.float32(np.pi / 2), f1, out=f4)
        np.divide(f1, f4, out=f1)
        np.square(f1, out=f1)
        np.sqrt(zb, out=f4)
        np.divide(f1, f4, out=f1)
        f1 *= np.float32(p.sigma_angle_m)
        np.subtract(zb, np.float32(p.sigma_z0_m), out=f4)
        np.square(f4, out=f4)
        f4 *= np.float32(p.sigma_quad_m)
        f4 += np.float32(p.sigma_base_m)
        f4 += f1
        f4 *= d2
        f4 *= self._sig_scale
        np.square(f4, out=f4)
        f4 -= np.float32(1 / 12)  # the quantiser's own variance, in steps²
        np.maximum(f4, 0, out=f4)
        np.sqrt(f4, out=f4)
        f4 *= noise
        f4 += db
        np.rint(f4, out=f4)
        np.greater_equal(f4, self._dq_min, out=tmp)
        valid &= tmp
        mm = out.dtype == np.uint16
        np.divide(self._k_mm if mm else self._k_m, f4, out=f4 if mm else out)
        np.logical_not(valid, out=tmp)
        if mm:
            np.copyto(f4, 0, where=tmp)
            np.rint(f4, out=out, casting="unsafe")
        else:
            np.copyto(out, 0, where=tmp)


def simulate_kinect_depth(
    depth_m: npt.ArrayLike,
    intrinsics: CameraIntrinsics,
    rng: np.random.Generator,
    params: KinectV1Params = KINECT_V1_PARAMS,
    far: float | None = None,
    backend: Backend | None = None,
) -> np.ndarray:
    """What a Kinect v1 reports for an ideal depth image.

    Args:
        depth_m: (H, W) float, metres along the optical axis; NaN, inf and ≤ 0 are no hit.
        intrinsics: camera of the image; ``intrinsics.shape`` must equal ``depth_m.shape`` (use
            ``KINECT_V1.cropped(origin, size)`` for a crop).
        rng: the only source of randomness; the same seed gives the same frame.
        params: sensor parameters, :data:`KINECT_V1_PARAMS` by default.
        far: the renderer's far plane in metres (MuJoCo: ``model.vis.map.zfar * model.stat.extent``);
            depths within 0.1 % of it are no hit.
        backend: ``"auto"``, ``"numpy"`` or ``"numba"`` (see :class:`KinectDepthSimulator`).

    Returns:
        (H, W) uint16 depth in millimetres, 0 = no reading.

    For a stream of frames, build one :class:`KinectDepthSimulator` and call it: this function builds
    one per call.
    """
    return KinectDepthSimulator(intrinsics, params, backend=backend)(depth_m, rng, far=far)
