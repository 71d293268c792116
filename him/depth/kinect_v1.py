"""Kinect v1 sensor parameters and the pure formulas of its depth model (Nguyen, Izadi & Lovell 2012).

:class:`KinectV1Params` holds the sensor's constants; :func:`sigma_z`, :func:`depth_step` and
:func:`quantize_depth` are the formulas the simulator of :mod:`him.depth.noise` applies, exposed so
that they can be checked on their own (see that module for the whole model).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from him._validation import check_positive
from him.depth.shadow import ProjectorSide, check_projector_side
from him.errors import InvalidInputError

__all__ = ["KINECT_V1_PARAMS", "KinectV1Params", "depth_step", "quantize_depth", "sigma_z"]


@dataclass(frozen=True)
class KinectV1Params:
    """Parameters of the Kinect v1 depth sensor model; the defaults describe the Kinect v1.

    Attributes:
        baseline_m: projector–camera baseline, metres (7.5 cm).
        disparity_step_px: disparity resolution, pixels (1/8 px sub-pixel steps).
        sigma_base_m, sigma_quad_m, sigma_z0_m: Nguyen et al.'s axial term
            ``sigma_base_m + sigma_quad_m (z − sigma_z0_m)²`` (m, m/m², m).
        sigma_angle_m: coefficient of their angle term ``sigma_angle_m/√z · θ²/(π/2 − θ)²`` (m·√m).
        lateral_sigma_px: lateral noise, pixels per axis (0 disables it; at most 5).
        z_min_m, z_max_m: working range, metres (readings up to 65.535 m fit uint16 mm).
        max_incidence_deg: no reading above this angle between camera ray and normal, in (0, 90).
        projector_side: ``"right"`` (+x, the Kinect v1: shadows left of objects) or ``"left"``.
        window_px: side of the correlation window over which the sensor estimates disparity, pixels
            (odd, 3–31; about 9 on the Kinect v1): the noise is correlated over it and it decides
            which pixels read (:mod:`him.depth.disparity`).
        min_dot_fraction: least fraction of the window (its part inside the image) whose pixels carry
            a readable pattern (lit, in range, not grazing) for the pixel to read, in (0, 1].
        mixed_depth_ratio: relative spread of disparity in the window, σ_d / mean d, above which the
            window straddles depths and a pixel on the minority surface reads nothing, in (0, 1).

    The lateral jitter defaults to 0: the correlation window replaces it as the model of the edges
    (a jitter of independent pixels frays the silhouette, which a real Kinect v1 frame does not show).
    """

    baseline_m: float = 0.075
    disparity_step_px: float = 1 / 8
    sigma_base_m: float = 0.0012
    sigma_quad_m: float = 0.0019
    sigma_z0_m: float = 0.4
    sigma_angle_m: float = 0.0001
    lateral_sigma_px: float = 0.0
    z_min_m: float = 0.4
    z_max_m: float = 4.0
    max_incidence_deg: float = 80.0
    projector_side: ProjectorSide = "right"
    window_px: int = 9
    min_dot_fraction: float = 0.5
    mixed_depth_ratio: float = 0.02

    def __post_init__(self) -> None:
        k = self.window_px
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or not (3 <= k <= 31 and k % 2):
            raise InvalidInputError(
                f"window_px must be an odd integer from 3 to 31 pixels (the Kinect v1: about 9), got {k!r}"
            )
        f = self.min_dot_fraction
        if not (isinstance(f, (int, float)) and 0 < f <= 1):
            raise InvalidInputError(f"min_dot_fraction must be in (0, 1], got {f!r}")
        f = self.mixed_depth_ratio
        if not (isinstance(f, (int, float)) and 0 < f < 1):
            raise InvalidInputError(f"mixed_depth_ratio must be in (0, 1), got {f!r}")
        for name in ("baseline_m", "disparity_step_px", "z_min_m", "z_max_m"):
            check_positive(getattr(self, name), name)
        for name in ("sigma_base_m", "sigma_quad_m", "sigma_z0_m", "sigma_angle_m", "lateral_sigma_px"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise InvalidInputError(f"{name} must be a finite number ≥ 0, got {v!r}")
        if self.lateral_sigma_px > 5:
            raise InvalidInputError(f"lateral_sigma_px must be ≤ 5 px, got {self.lateral_sigma_px!r}")
        if not self.z_min_m < self.z_max_m <= 65.535:
            raise InvalidInputError(
                f"need z_min_m < z_max_m ≤ 65.535 m, got z_min_m={self.z_min_m!r}, z_max_m={self.z_max_m!r}"
            )
        a = self.max_incidence_deg
        if not (isinstance(a, (int, float)) and 0 < a < 90):
            raise InvalidInputError(f"max_incidence_deg must be in (0, 90), got {a!r}")
        check_projector_side(self.projector_side)


KINECT_V1_PARAMS = KinectV1Params()
"""The Kinect v1 (b = 7.5 cm, 1/8 px disparity, Nguyen et al.'s σz, 9 × 9 window, 0.4–4 m, 80°)."""


def _float_array(x: npt.ArrayLike, name: str) -> np.ndarray:
    try:
        a = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidInputError(f"{name} must be numbers, got {x!r}") from None
    return a


def _check_params(params: object) -> KinectV1Params:
    if not isinstance(params, KinectV1Params):
        raise InvalidInputError(f"params must be a KinectV1Params, got {type(params).__name__}")
    return params


def sigma_z(
    z_m: npt.ArrayLike, theta_rad: npt.ArrayLike = 0.0, params: KinectV1Params = KINECT_V1_PARAMS
) -> np.ndarray:
    """Nguyen et al.'s axial standard deviation σz(z, θ) in metres (float64, broadcast shape)."""
    _check_params(params)
    z = _float_array(z_m, "z_m")
    t = _float_array(theta_rad, "theta_rad")
    with np.errstate(divide="ignore"):
        angle = params.sigma_angle_m / np.sqrt(z) * t**2 / (np.pi / 2 - t) ** 2
    return params.sigma_base_m + params.sigma_quad_m * (z - params.sigma_z0_m) ** 2 + angle


def depth_step(z_m: npt.ArrayLike, focal_px: float, params: KinectV1Params = KINECT_V1_PARAMS) -> np.ndarray:
    """Local depth quantisation step ``Δ = z² · step / (f · b)`` in metres (z²/(8 f b) for the Kinect)."""
    _check_params(params)
    z = _float_array(z_m, "z_m")
    return z**2 * params.disparity_step_px / (check_positive(focal_px, "focal_px") * params.baseline_m)


def quantize_depth(
    z_m: npt.ArrayLike, focal_px: float, params: KinectV1Params = KINECT_V1_PARAMS
) -> np.ndarray:
    """Depth rounded on the disparity grid: ``f·b / (round(f·b / (z · step)) · step)``, metres, float64."""
    _check_params(params)
    z = _float_array(z_m, "z_m")
    fb = check_positive(focal_px, "focal_px") * params.baseline_m
    with np.errstate(divide="ignore"):
        return fb / (np.rint(fb / (z * params.disparity_step_px)) * params.disparity_step_px)
