"""The ten in-hand motions as task-space primitives: fingertip and object targets in the palm frame.

``make_primitive("pinch", hand)`` builds one from the hand's forward kinematics; ``sample`` turns it
into arrays at a control rate; :class:`teleop.sim.ik.FingertipIK` executes it on any hand.
"""

from typing import TYPE_CHECKING

from him._lazy import attach

if TYPE_CHECKING:  # imported on first use at run time: see him._lazy
    from teleop.primitives.anchors import OPPOSITION_POSTURE_DEG, HandAnchors, hand_anchors
    from teleop.primitives.base import AMPLITUDE_RANGE, SPEED_RANGE, Primitive
    from teleop.primitives.limiter import RateLimiter
    from teleop.primitives.registry import PRIMITIVES, make_primitive, make_primitives, sample
    from teleop.primitives.scheduler import (
        MAX_ACCEL,
        MAX_SPEED,
        PrimitiveScheduler,
        SchedulerOutput,
        peak_rates,
    )

__all__ = [
    "AMPLITUDE_RANGE",
    "MAX_ACCEL",
    "MAX_SPEED",
    "OPPOSITION_POSTURE_DEG",
    "PRIMITIVES",
    "SPEED_RANGE",
    "HandAnchors",
    "Primitive",
    "PrimitiveScheduler",
    "RateLimiter",
    "SchedulerOutput",
    "hand_anchors",
    "make_primitive",
    "make_primitives",
    "peak_rates",
    "sample",
]

__getattr__, __dir__ = attach(__name__, __file__)
