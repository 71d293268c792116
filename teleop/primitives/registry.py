"""Making primitives: the registry of the ten motions, :func:`make_primitive` and :func:`sample`."""

from __future__ import annotations

from types import MappingProxyType

import numpy as np

from him._validation import check_positive
from him.errors import InvalidInputError
from him.motions import MOTION_NAMES, Motion, get_motion
from teleop.primitives.anchors import hand_anchors
from teleop.primitives.base import AMPLITUDE_RANGE, SPEED_RANGE, Primitive
from teleop.primitives.motions import BUILDERS

__all__ = ["PRIMITIVES", "make_primitive", "make_primitives", "sample"]

PRIMITIVES = MappingProxyType({name: BUILDERS[name] for name in MOTION_NAMES})
"""Motion name → builder ``(anchors, amplitude) -> (nominal duration s, path, object path)``, in id order."""


def _check_range(value: float, name: str, bounds: tuple[float, float]) -> float:
    v = check_positive(value, name)
    lo, hi = bounds
    if not lo <= v <= hi:
        raise InvalidInputError(f"{name} must be within {lo}–{hi} (1.0 nominal), got {value!r}")
    return v


def make_primitive(
    motion: int | str | Motion, hand: object, amplitude: float = 1.0, speed: float = 1.0
) -> Primitive:
    """Build the primitive of one motion for one hand.

    Args:
        motion: id 0–9, name (``"pinch"``), display name (``"Motion 1"``) or :class:`him.motions.Motion`.
        hand: a :class:`teleop.HandModel`, a ``mujoco.MjModel`` of a hand with the canonical joints and
            sites, or precomputed :class:`~teleop.primitives.anchors.HandAnchors`. Every target derives
            from its forward kinematics, so the primitive scales with the hand.
        amplitude: scale of the in-hand part of the motion, within :data:`AMPLITUDE_RANGE`.
        speed: speed factor within :data:`SPEED_RANGE`; duration = nominal duration / speed.

    Raises:
        InvalidInputError: unknown motion (the message lists the valid names), amplitude or speed out of
            range (the message gives the range), or a hand that is not one of the above.
    """
    m = get_motion(motion)
    a = _check_range(amplitude, "amplitude", AMPLITUDE_RANGE)
    sp = _check_range(speed, "speed", SPEED_RANGE)
    anchors = hand_anchors(hand)
    nominal, path, object_path = PRIMITIVES[m.name](anchors, a)
    return Primitive(
        motion=m,
        duration=nominal / sp,
        amplitude=a,
        speed=sp,
        rest=anchors.rest.copy(),
        path=path,
        object_path=object_path,
    )


def make_primitives(hand: object, amplitude: float = 1.0, speed: float = 1.0) -> tuple[Primitive, ...]:
    """The ten primitives in motion-id order for one hand (see :func:`make_primitive`)."""
    anchors = hand_anchors(hand)
    return tuple(make_primitive(name, anchors, amplitude, speed) for name in MOTION_NAMES)


def sample(primitive: Primitive, rate_hz: float) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """Sample a primitive at ``rate_hz`` from t = 0 to the first sample at or after its end.

    Returns:
        ``(t, targets, object_pose)``: (n,) seconds, (n, 5, 3) palm-frame metres, (n, 7) or ``None``.

    Raises:
        InvalidInputError: if ``rate_hz`` is not a positive number.
    """
    rate = check_positive(rate_hz, "rate_hz")
    n = int(np.ceil(primitive.duration * rate - 1e-9)) + 1
    t = np.arange(n) / rate
    return t, primitive.targets(t), primitive.object_pose(t)
