"""The :class:`Primitive` value and the smooth time profiles primitives are composed of.

A primitive maps time to palm-frame fingertip targets and, where the motion has an object, to an object
pose. Every path is a sum of terms ``w(τ) · vector`` (or a smooth function of such weights, e.g. a
rotation angle), where ``τ = t / duration`` and each weight is a minimum-jerk blend or an oscillation
under a minimum-jerk envelope. Minimum-jerk blends have zero velocity and acceleration at both ends, so
every primitive starts and ends at rest with zero velocity and acceleration.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from him.errors import InvalidInputError
from him.motions import FINGERS, Motion

__all__ = [
    "AMPLITUDE_RANGE",
    "SPEED_RANGE",
    "Primitive",
    "axis_angle_quat",
    "bump",
    "keyframes",
    "minjerk",
    "minjerk_weight",
    "ramp",
    "rotate",
]

AMPLITUDE_RANGE = (0.5, 1.5)
"""Allowed amplitude (scale of the in-hand part of a motion), 1.0 nominal."""
SPEED_RANGE = (0.5, 2.0)
"""Allowed speed factor, 1.0 nominal; duration = nominal duration / speed."""

PathFn = Callable[[np.ndarray], np.ndarray]


def minjerk(x: npt.ArrayLike) -> np.ndarray:
    """Minimum-jerk blend ``10x³ − 15x⁴ + 6x⁵`` of ``x`` clipped to [0, 1]; flat (C²) at 0 and 1."""
    s = np.clip(np.asarray(x, dtype=float), 0.0, 1.0)
    return s**3 * (10.0 + s * (-15.0 + 6.0 * s))


def minjerk_weight(x: float) -> float:
    """:func:`minjerk` of one number, as a float: the same value to the last bit, without numpy's calls."""
    s = float(x)
    s = 0.0 if s < 0.0 else (1.0 if s > 1.0 else s)  # np.clip's choices: -0.0 and NaN pass
    return s**3 * (10.0 + s * (-15.0 + 6.0 * s))


def ramp(tau: np.ndarray, a: float, b: float) -> np.ndarray:
    """0 before ``a``, minimum-jerk rise to 1 at ``b``, 1 after."""
    return minjerk((tau - a) / (b - a))


def bump(tau: np.ndarray, a: float, b: float, c: float, d: float) -> np.ndarray:
    """0 → 1 over [a, b], 1 until c, 1 → 0 over [c, d] (a smooth plateau / envelope)."""
    return ramp(tau, a, b) - ramp(tau, c, d)


def keyframes(tau: np.ndarray, times: Sequence[float], values: npt.ArrayLike) -> np.ndarray:
    """Stop-and-go minimum-jerk interpolation through ``values[k]`` at normalised ``times[k]``.

    Args:
        tau: (n,) normalised time.
        times: (K,) increasing.
        values: (K, ...) the keyframes.

    Returns:
        (n, ...) interpolated values; constant before the first and after the last keyframe.
    """
    v = np.asarray(values, dtype=float)
    out = np.broadcast_to(v[0], (len(tau), *v.shape[1:])).copy()
    for k in range(len(times) - 1):
        w = ramp(tau, times[k], times[k + 1]).reshape(-1, *([1] * (v.ndim - 1)))
        out += w * (v[k + 1] - v[k])
    return out


def rotate(points: np.ndarray, centre: np.ndarray, axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Rotate ``points`` (m, 3) about the line through ``centre`` along unit ``axis`` by ``angle`` (n,) rad.

    Returns:
        (n, m, 3) rotated points (Rodrigues' formula).
    """
    r = points - centre
    c, s = np.cos(angle)[:, None, None], np.sin(angle)[:, None, None]
    along = (r @ axis)[:, None] * axis
    return centre + along + c * (r - along) + s * np.cross(axis, r)


def axis_angle_quat(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Unit quaternions (n, 4), MuJoCo's (w, x, y, z) order, of rotations by ``angle`` (n,) about ``axis``."""
    h = 0.5 * np.asarray(angle, dtype=float)
    return np.column_stack([np.cos(h), np.sin(h)[:, None] * axis])


def _check_time(t: npt.ArrayLike) -> np.ndarray:
    a = np.atleast_1d(np.asarray(t, dtype=float))
    if a.ndim != 1:
        raise InvalidInputError(f"t must be a scalar or 1-D array of seconds, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise InvalidInputError(f"t contains {a[~np.isfinite(a)][0]}; times must be finite")
    return a


@dataclass(frozen=True, eq=False)
class Primitive:
    """One in-hand motion as time-parameterised fingertip (and object) targets in the palm frame.

    Attributes:
        motion: the :class:`him.motions.Motion` it performs.
        duration: seconds (nominal duration / speed).
        amplitude: scale of the in-hand part (loop radius, shear, rotation, squeeze depth, step length).
        speed: speed factor.
        rest: (5, 3) metres, rest fingertip positions; targets at t ≤ 0 and t ≥ duration.
        path: maps normalised time τ (n,) to fingertip offsets from ``rest`` (n, 5, 3) metres.
        object_path: maps τ (n,) to object poses (n, 7), or ``None`` if the motion has no object.
    """

    motion: Motion
    duration: float
    amplitude: float
    speed: float
    rest: np.ndarray
    path: PathFn
    object_path: PathFn | None

    @property
    def name(self) -> str:
        """The motion name, e.g. ``"pinch"``."""
        return self.motion.name

    @property
    def fingers(self) -> tuple[str, ...]:
        """The fingers that perform the motion (the others move only sympathetically)."""
        return self.motion.fingers

    @property
    def finger_mask(self) -> np.ndarray:
        """(5,) bool, True for the fingers of :attr:`fingers`, thumb first."""
        return np.array([f in self.motion.fingers for f in FINGERS])

    def targets(self, t: npt.ArrayLike) -> np.ndarray:
        """Fingertip targets at times ``t`` (n,) seconds: (n, 5, 3) palm-frame metres, thumb first."""
        tau = np.clip(_check_time(t) / self.duration, 0.0, 1.0)
        return self.rest + self.path(tau)

    def object_pose(self, t: npt.ArrayLike) -> np.ndarray | None:
        """Object pose at times ``t`` (n,): (n, 7) = palm-frame position (m) + unit quaternion (w, x, y, z).

        ``None`` for a motion without an object.
        """
        if self.object_path is None:
            return None
        tau = np.clip(_check_time(t) / self.duration, 0.0, 1.0)
        return self.object_path(tau)
