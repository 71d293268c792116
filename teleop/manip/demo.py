"""The demonstration of one motion for one hand: retargeted fingertip path and object path.

The primitives are built on the human-like hand at the reference length (:class:`teleop.HandModel`,
as the teleoperation loop does, :mod:`teleop.session_control`) and mapped to the scene's hand by
:class:`teleop.hands.Retargeter` (``"opposition"``: the thumb–finger gaps are the human's × the length
ratio once the thumb engages). The object path (:meth:`teleop.Primitive.object_pose`, human palm frame)
is mapped *consistently* with the fingertips by one affine map of the palm frame, fixed per motion:

    p_hand = c_hand + scale · (p_human − c_human),   orientation unchanged,

where ``c_human`` is the centroid of the human fingertips that perform the motion at the grasp time
:data:`GRIP_TAU` and ``c_hand`` the centroid of their retargeted targets then: the object sits between
the hand's fingertips where the human's held it, and moves as far (× scale) as the human's did. The
hand's own pad depths and the object's real size are the grip's business (:mod:`teleop.manip.expert`).
On the human-like hand at its own size the map is the identity.
"""

from __future__ import annotations

import functools

import numpy as np
import numpy.typing as npt

from him.motions import FINGERS, Motion
from teleop.hands.retarget import Retargeter
from teleop.hands.sim_hand import SimHand
from teleop.primitives import Primitive, make_primitive
from teleop.sim.hand import HandModel

__all__ = ["GRIP_TAU", "RELEASE_TAU", "Demonstration", "reference_primitive"]

GRIP_TAU = {
    "pinch": 0.45,
    "dynamic_tripod": 0.2,
    "squeeze": 0.25,
    "twiddle": 0.2,
    "rock": 0.2,
    "radial_roll": 0.2,
    "index_roll": 0.2,
    "full_roll": 0.15,
    "rotary_step": 0.12,
    "linear_step": 0.15,
}
"""Normalised time at which each primitive's grasp envelope reaches the object (the grip closes)."""
RELEASE_TAU = {
    "pinch": 0.7,
    "dynamic_tripod": 0.8,
    "squeeze": 0.75,
    "twiddle": 0.8,
    "rock": 0.8,
    "radial_roll": 0.8,
    "index_roll": 0.8,
    "full_roll": 0.75,
    "rotary_step": 0.88,
    "linear_step": 0.85,
}
"""Normalised time at which each primitive starts to let the object go."""


@functools.lru_cache(maxsize=1)
def _human() -> HandModel:
    return HandModel(scene=False)


@functools.lru_cache(maxsize=16)
def reference_primitive(motion_id: int) -> Primitive:
    """The primitive of motion ``motion_id`` on the reference human-like hand (nominal amplitude, speed)."""
    return make_primitive(motion_id, _human())


class Demonstration:
    """What the hand is shown to do: fingertip targets and object poses in its palm frame.

    Args:
        hand: the scene's hand (its palm frame, rest fingertips and length).
        motion: the motion.

    Attributes:
        primitive: the human primitive.
        retargeter: human → hand fingertips.
        active: (n_tips,) bool, the hand's fingertips that perform the motion.
        scale: hand length / human length.
        t_grip, t_release, duration: seconds.
        offset: (3,) metres, ``c_hand − scale · c_human`` of the object map.
        human_size: the primitive's length unit ``S`` (m) on the human hand.
    """

    def __init__(self, hand: SimHand, motion: Motion) -> None:
        human = _human()
        self.motion = motion
        self.primitive = p = reference_primitive(motion.id)
        self.retargeter = Retargeter.from_human(hand, human, mode="opposition")
        self.active = self.retargeter.mask(p.finger_mask)
        self.scale = self.retargeter.scale
        self.duration = float(p.duration)
        self.t_grip = GRIP_TAU[motion.name] * self.duration
        self.t_release = RELEASE_TAU[motion.name] * self.duration
        human_tips = p.targets(self.t_grip)[0]
        hand_tips = self.retargeter.targets(human_tips, p.finger_mask)
        per_tip = self.retargeter.weights @ human_tips
        c_human = per_tip[self.active].mean(axis=0)
        c_hand = hand_tips[self.active].mean(axis=0)
        self.offset = c_hand - self.scale * c_human
        self.human_size = float(np.linalg.norm(human.tip_positions_palm()[FINGERS.index("middle")]))

    def human_tips(self, t: npt.ArrayLike) -> np.ndarray:
        """The human fingertip targets at ``t`` (n,) s, mapped per hand fingertip: (n, n_tips, 3) m."""
        return np.einsum("tf,nfk->ntk", self.retargeter.weights, self.primitive.targets(t))

    def tips(self, t: npt.ArrayLike) -> np.ndarray:
        """The retargeted fingertip targets at ``t`` (n,) s: (n, n_tips, 3) palm-frame metres."""
        return self.retargeter.targets(self.primitive.targets(t), self.primitive.finger_mask)

    def human_object(self, t: npt.ArrayLike) -> np.ndarray:
        """The human primitive's object poses at ``t`` (n,) s: (n, 7)."""
        pose = self.primitive.object_pose(t)
        if pose is None:  # pragma: no cover - every motion has an object
            raise RuntimeError(f"motion {self.motion.name!r} has no object")
        return pose

    def object(self, t: npt.ArrayLike) -> np.ndarray:
        """The object poses at ``t`` (n,) s, the hand's palm frame: (n, 7), position m + quat (w, x, y, z)."""
        pose = self.human_object(t).copy()
        pose[:, :3] = self.offset + self.scale * pose[:, :3]
        return pose
