"""Distance and curvature features of a segmented hand (Eq. 20–25), the Kinect half of Eq. 26.

**Distance features** (Eq. 20–21). ``O`` is the largest external contour of the hand mask (every
boundary pixel, ``cv2.CHAIN_APPROX_NONE``). The angle of a contour point about the palm centre ``C`` is
measured counter-clockwise *as the image is displayed* (from the image +x axis towards image −y) and
the circle is cut into ``n_sectors`` equal sectors; ``H(θ_q)`` is the largest distance from ``C`` of
the contour points in sector ``q``, and the feature is ``H(θ_q) / L_max`` with ``L_max`` the largest
distance over the whole contour, so features lie in [0, 1] and their maximum is 1. A sector without a
contour point gives 0. Alignment (``alignment``): ``"image"`` (default) starts sector 0 at the image x
axis, which keeps the hand's orientation as information (the camera and the forearm are fixed while an
in-hand motion is performed); ``"max"`` rotates the sectors so that the direction of ``L_max`` lies at
the centre of sector 0, for rotation invariance. The paper's per-motion "aligned histogram" (alignment
to a template of each motion g, giving features ``f_{g,j}``) needs class templates from training data;
it is left to the classifier, which sees the unaligned histogram.

**Curvature features** (Eq. 22–24). For each of ``U`` disc radii (metric, ``radii_m``, the paper's 15
radii from 0.5 cm to 3 cm) the radius in pixels is ``r_px = r_m · fx / z`` with ``z`` the median depth
of the hand. ``V(x_i, u)`` is the fraction of the disc ``B_u(x_i)`` covered by the hand mask (Eq. 22
with ``M`` the binary hand mask: a straight edge gives 0.5, a convex tip less, a concave gap more). It
is the mask weighted by a normalised, anti-aliased disc kernel, summed at the contour points
(:mod:`him.depth.curvature`). Contour pixels lie half a pixel inside the true edge, which would bias a
straight edge to 0.5 + O(1/r); the disc sums are therefore sampled bilinearly half a pixel along
the outward normal (from the gradient of the lightly smoothed mask), where a straight edge gives 0.5.
``[0, 1]`` is cut into ``n_bins`` equal bins ``((b−1)/N, b/N]`` (Eq. 23; a value of exactly 0 goes to
the first bin) and ``f_{b,u}`` is the count of contour points in bin ``b`` for radius ``u`` divided by
``|O|`` (Eq. 24), so each radius row sums to 1. The default ``n_bins = 11`` is odd so that the value of
a straight edge, 0.5, lies in the middle of a bin rather than on the edge between two. The hand
may leave the crop (a forearm cut by the border): pixels outside the frame count as not-hand, so the
crop border is part of the contour and looks like a straight edge.

**Vector** (Eq. 25): ``[distance (n_sectors), curvature (U · n_bins, radius-major)]``. An invalid frame
gives ``valid=False`` and a zero vector (never NaN) so that a classifier pipeline can drop or flag it:
no hand (see :mod:`him.depth.segment`), a contour of fewer than 8 points, or a largest disc of more
than :data:`him.depth.curvature.MAX_DISC_RADIUS_PX` pixels (a hand nearer than any camera focuses).
"""

from __future__ import annotations

import functools
import logging
from dataclasses import dataclass, field
from typing import Literal, NamedTuple

import cv2
import numpy as np
import numpy.typing as npt

from him._validation import format_choices
from him.depth._checks import check_int
from him.depth.camera import CameraIntrinsics, check_intrinsics
from him.depth.curvature import (
    MAX_DISC_RADIUS_PX,
    MAX_N_BINS,
    contour_curvature_histogram,
    contour_disc_fractions,
    curvature_features,
    feature_kernels,
    metric_radius_px,
)
from him.depth.segment import HandSegmentation, SegmentationParams, segment_hand
from him.errors import InvalidInputError

__all__ = [
    "KinectFeatureBatch",
    "KinectFeatureParams",
    "KinectFeatures",
    "contour_disc_fractions",
    "curvature_features",
    "distance_features",
    "feature_names",
    "hand_contour",
    "kinect_features",
    "kinect_features_batch",
    "metric_radius_px",
]

logger = logging.getLogger(__name__)

_ALIGNMENTS = ("image", "max")
MAX_N_SECTORS = 360
"""Largest number of distance sectors (1° each)."""
MAX_N_RADII = 64
"""Largest number of curvature disc radii."""
MAX_RADIUS_M = 0.2
"""Largest curvature disc radius in metres, about a hand's length."""
_PAPER_RADII_M: tuple[float, ...] = tuple(float(r) for r in np.linspace(0.005, 0.03, 15))


@dataclass(frozen=True)
class KinectFeatureParams:
    """Parameters of :func:`kinect_features`.

    Attributes:
        segmentation: the hand segmentation's parameters (T, T_v, skin range, smoothing, …).
        n_sectors: number of angular sectors of the distance features, in [4, 360].
        alignment: ``"image"`` (sectors from the image x axis) or ``"max"`` (sector 0 centred on the
            direction of the largest distance).
        radii_m: the U disc radii of the curvature features in metres, in (0, 0.2] (a disc wider than
            a hand sees nothing of its shape), at most 64 of them (default: 15 from 0.5 to 3 cm, the
            paper's).
        n_bins: N, the number of bins of [0, 1] for the curvature, in [2, 1000].

    Raises:
        InvalidInputError: a value outside these ranges, naming it.
    """

    segmentation: SegmentationParams = field(default_factory=SegmentationParams)
    n_sectors: int = 36
    alignment: Literal["image", "max"] = "image"
    radii_m: tuple[float, ...] = _PAPER_RADII_M
    n_bins: int = 11

    def __post_init__(self) -> None:
        if not isinstance(self.segmentation, SegmentationParams):
            raise InvalidInputError(
                f"segmentation must be a SegmentationParams, got {type(self.segmentation).__name__}"
            )
        object.__setattr__(self, "n_sectors", check_int(self.n_sectors, "n_sectors", 4, MAX_N_SECTORS))
        _check_alignment(self.alignment)
        allowed = f"a non-empty sequence of at most {MAX_N_RADII} finite radii > 0 and <= {MAX_RADIUS_M:g} m"
        try:
            r = np.asarray(self.radii_m, dtype=np.float64)
        except (TypeError, ValueError):
            raise InvalidInputError(f"radii_m must be {allowed}, got {self.radii_m!r}") from None
        if (
            r.ndim != 1
            or not 0 < r.size <= MAX_N_RADII
            or not np.all(np.isfinite(r))
            or np.any(r <= 0)
            or np.any(r > MAX_RADIUS_M)
        ):
            raise InvalidInputError(f"radii_m must be {allowed}, got {self.radii_m!r}")
        object.__setattr__(self, "radii_m", tuple(float(v) for v in r))
        object.__setattr__(self, "n_bins", check_int(self.n_bins, "n_bins", 2, MAX_N_BINS))

    @property
    def n_features(self) -> int:
        """Length D of the feature vector, ``n_sectors + len(radii_m) * n_bins``."""
        return int(self.n_sectors) + len(self.radii_m) * int(self.n_bins)


class KinectFeatures(NamedTuple):
    """Result of :func:`kinect_features`: ``vector`` (D,) float64 (zeros when not valid)."""

    vector: np.ndarray
    valid: bool
    reason: str
    segmentation: HandSegmentation


class KinectFeatureBatch(NamedTuple):
    """Result of :func:`kinect_features_batch`: X (m, D) float64, valid (m,) bool, one reason per frame."""

    X: np.ndarray
    valid: np.ndarray
    reasons: tuple[str, ...]


def _check_alignment(alignment: object) -> str:
    if not isinstance(alignment, str) or alignment not in _ALIGNMENTS:
        raise InvalidInputError(
            f"unknown alignment {alignment!r}; expected one of: {format_choices(_ALIGNMENTS)}"
        )
    return alignment


@functools.lru_cache(maxsize=1)
def _default_params() -> KinectFeatureParams:
    return KinectFeatureParams()  # frozen: one instance serves every call


def _params(params: object) -> KinectFeatureParams:
    if params is None:
        return _default_params()
    if not isinstance(params, KinectFeatureParams):
        raise InvalidInputError(f"params must be a KinectFeatureParams or None, got {type(params).__name__}")
    return params


def feature_names(params: KinectFeatureParams | None = None) -> list[str]:
    """Names of the D features, in vector order: ``dist_s00`` …, then ``curv_u00_r0.50cm_b01`` …."""
    p = _params(params)
    names = [f"dist_s{q:02d}" for q in range(p.n_sectors)]
    for u, r in enumerate(p.radii_m):
        names += [f"curv_u{u:02d}_r{100 * r:.2f}cm_b{b + 1:02d}" for b in range(p.n_bins)]
    return names


def hand_contour(mask: npt.ArrayLike) -> np.ndarray:
    """The largest external contour of a (H, W) bool mask, (n, 2) int (u, v); (0, 2) if the mask is empty.

    Nonzero pixels of a numeric mask count as True.
    """
    m = np.asarray(mask)
    if m.ndim != 2:
        raise InvalidInputError(f"mask must be a 2-D (H, W) image, got shape {m.shape}")
    if m.dtype.kind not in "biuf":
        raise InvalidInputError(f"mask must be a bool or numeric image, got dtype {m.dtype}")
    return _largest_contour(np.ascontiguousarray(m if m.dtype == bool else m != 0).view(np.uint8))


def _largest_contour(mask_u8: np.ndarray) -> np.ndarray:
    """:func:`hand_contour` of a 0/1 (H, W) uint8 mask."""
    padded = cv2.copyMakeBorder(mask_u8, 1, 1, 1, 1, cv2.BORDER_CONSTANT, value=0)
    contours, _ = cv2.findContours(padded, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    if not contours:
        return np.zeros((0, 2), dtype=np.int64)
    best = max(contours, key=lambda c: (cv2.contourArea(c), len(c)))
    return best.reshape(-1, 2).astype(np.int64) - 1


def distance_features(
    contour: npt.ArrayLike, center: tuple[float, float], n_sectors: int = 36, alignment: str = "image"
) -> np.ndarray:
    """Eq. 20–21: per-sector maximum contour distance to ``center`` over ``L_max``, (n_sectors,) in [0, 1].

    Args:
        contour: (n, 2) finite contour points (u, v) in pixels.
        center: palm centre (u, v) in pixels, finite.
        n_sectors: number of equal angular sectors, in [4, 360].
        alignment: ``"image"`` or ``"max"`` (see the module docstring).
    """
    _check_alignment(alignment)
    n_sectors = check_int(n_sectors, "n_sectors", 4, MAX_N_SECTORS)
    pts = np.asarray(contour)
    if pts.size == 0:
        pts = np.zeros((0, 2))
    if pts.dtype.kind not in "iuf" or pts.ndim != 2 or pts.shape[1] != 2 or not np.all(np.isfinite(pts)):
        raise InvalidInputError(
            f"contour must be an (n, 2) array of finite (u, v) pixels, got shape {pts.shape}, "
            f"dtype {pts.dtype}"
        )
    pts = pts.astype(np.float64)
    try:
        cu, cv = (float(c) for c in center)
    except (TypeError, ValueError):
        raise InvalidInputError(f"center must be two numbers (u, v), got {center!r}") from None
    if not (np.isfinite(cu) and np.isfinite(cv)):
        raise InvalidInputError(f"center must be finite, got {center!r}")
    return _distance(pts, cu, cv, n_sectors, alignment, feature_kernels())


def _distance(
    pts: np.ndarray, cu: float, cv: float, n_sectors: int, alignment: str, kernels: object
) -> np.ndarray:
    """:func:`distance_features` of checked arguments: ``pts`` (n, 2) float64 or int64 (u, v)."""
    out = np.zeros(n_sectors)
    width = 2 * np.pi / n_sectors
    if kernels is not None and pts.dtype == np.int64 and pts.size and cu.is_integer() and cv.is_integer():
        reach = int(max(np.abs(pts[:, 0] - cu).max(), np.abs(pts[:, 1] - cv).max()))
        if _polar_matches(max(64, 1 << max(reach - 1, 0).bit_length())):
            kernels.distance_vector(pts, cu, cv, width, alignment == "max", out)
            return out
    du, dv = pts[:, 0] - cu, pts[:, 1] - cv
    d = np.hypot(du, dv)
    if d.size == 0 or d.max() <= 0:
        return out
    theta = np.arctan2(-dv, du)
    if alignment == "max":
        theta = theta - theta[int(np.argmax(d))] + width / 2
    if kernels is not None:
        kernels.sector_maxima(theta, d, width, out)
        return out
    q = np.floor(np.mod(theta, 2 * np.pi) / width).astype(np.int64) % n_sectors
    np.maximum.at(out, q, d)
    return out / d.max()


_polar_checked: dict[int, bool] = {}


def _polar_matches(reach: int) -> bool:
    """Whether the compiled polar coordinates of the distance features give numpy's bits at every
    integer offset of at most ``reach`` pixels from an integer centre (all a contour can have in a frame
    up to ``reach`` pixels wide or high); False without the compiled kernels. Checked once per ``reach``
    (a power of two: a few values)."""
    k = feature_kernels()
    if k is None:
        return False
    if reach not in _polar_checked:
        side = 2 * reach + 1
        pts = np.stack(np.meshgrid(np.arange(side), np.arange(side), indexing="ij"), -1).reshape(-1, 2)
        d, theta = np.empty(pts.shape[0]), np.empty(pts.shape[0])
        k.polar(pts, float(reach), float(reach), d, theta)
        du, dv = pts[:, 0] - float(reach), pts[:, 1] - float(reach)
        same = np.array_equal(d, np.hypot(du, dv)) and np.array_equal(theta, np.arctan2(-dv, du))
        if not same:
            logger.debug("compiled hypot or atan2 differs from numpy's; the distance features use numpy")
        _polar_checked[reach] = bool(same)
    return _polar_checked[reach]


def kinect_features(
    depth: npt.ArrayLike,
    rgb: npt.ArrayLike | None,
    intrinsics: CameraIntrinsics,
    params: KinectFeatureParams | None = None,
) -> KinectFeatures:
    """F_Kinect of Eq. 25 for one frame: segment the hand, then distance and curvature features.

    Args:
        depth: (H, W) uint16 millimetres (0 = no reading) or float metres.
        rgb: (H, W, 3) uint8 registered colour, or None for depth alone.
        intrinsics: the camera of this frame, shape (H, W).
        params: feature parameters; defaults to ``KinectFeatureParams()``.

    Returns:
        :class:`KinectFeatures` with ``vector`` (D,) float64, D = ``params.n_features``; zeros and
        ``valid=False`` with a reason when no hand was found.

    Raises:
        InvalidInputError: malformed depth, rgb, intrinsics or params (see :func:`segment_hand`).
    """
    p = _params(params)
    check_intrinsics(intrinsics)
    seg = segment_hand(depth, rgb, intrinsics, p.segmentation)
    zeros = np.zeros(p.n_features)
    if not seg.valid:
        return KinectFeatures(zeros, False, seg.reason, seg)
    contour = _largest_contour(seg.mask.view(np.uint8))
    if contour.shape[0] < 8:
        reason = f"hand contour has {contour.shape[0]} points, fewer than 8"
        logger.debug("kinect features failed: %s", reason)
        return KinectFeatures(zeros, False, reason, seg)
    # metric_radius_px of checked values: the params' radii, a positive depth and focal length.
    radii_px = np.array(p.radii_m) * float(intrinsics.fx) / float(seg.depth_hand_m)
    if radii_px.max() > MAX_DISC_RADIUS_PX:
        reason = (
            f"the largest curvature disc, {max(p.radii_m):g} m at {seg.depth_hand_m:.3f} m with fx = "
            f"{intrinsics.fx:g} px, is {radii_px.max():.0f} px, more than {MAX_DISC_RADIUS_PX:g} px"
        )
        logger.debug("kinect features failed: %s", reason)
        return KinectFeatures(zeros, False, reason, seg)
    k = feature_kernels()
    vector = np.empty(p.n_features)
    vector[: p.n_sectors] = _distance(contour, *seg.center, p.n_sectors, p.alignment, k)
    vector[p.n_sectors :] = contour_curvature_histogram(seg.mask, contour, radii_px, p.n_bins, k).ravel()
    return KinectFeatures(vector, True, "", seg)


def kinect_features_batch(
    depth: npt.ArrayLike,
    rgb: npt.ArrayLike | None,
    intrinsics: CameraIntrinsics,
    params: KinectFeatureParams | None = None,
) -> KinectFeatureBatch:
    """:func:`kinect_features` over frames: depth (m, H, W), rgb (m, H, W, 3) or None → X (m, D).

    Invalid frames are rows of zeros with ``valid[i] = False`` and their reason in ``reasons[i]``.

    Raises:
        InvalidInputError: as :func:`kinect_features`, checked for the whole stack before the first frame.
    """
    p = _params(params)
    check_intrinsics(intrinsics)
    if depth is None:
        raise InvalidInputError("depth must be a (m, H, W) stack of frames, got None")
    d = np.asarray(depth)
    if d.ndim != 3:
        raise InvalidInputError(f"depth must be a (m, H, W) stack of frames, got shape {d.shape}")
    if d.dtype != np.uint16 and d.dtype.kind != "f":
        raise InvalidInputError(
            f"depth must be uint16 millimetres or floating-point metres, got dtype {d.dtype}"
        )
    if d.shape[1:] != intrinsics.shape:
        raise InvalidInputError(
            f"intrinsics are for frames of shape {intrinsics.shape}, depth has {d.shape[1:]}"
        )
    c = None if rgb is None else np.asarray(rgb)
    if c is not None and c.shape != (*d.shape, 3):
        raise InvalidInputError(
            f"rgb must have shape {(*d.shape, 3)} to match depth {d.shape}, got {c.shape}"
        )
    if c is not None and c.dtype != np.uint8:
        raise InvalidInputError(f"rgb must be uint8, got dtype {c.dtype}")
    X = np.zeros((d.shape[0], p.n_features))
    valid = np.zeros(d.shape[0], dtype=bool)
    reasons: list[str] = []
    for i in range(d.shape[0]):
        r = kinect_features(d[i], None if c is None else c[i], intrinsics, p)
        X[i], valid[i] = r.vector, r.valid
        reasons.append(r.reason)
    return KinectFeatureBatch(X, valid, tuple(reasons))
