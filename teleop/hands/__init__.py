"""Hands described by a small TOML file: ours (``human``, ``robot``) or any MJCF hand a user brings.

``resolve_hand("robot")`` (or ``"human"``, or ``"path/to/hand.toml"``) reads a
:class:`HandDescription`; :class:`SimHand` loads its MJCF, unedited, as a simulated hand with
fingertip sites, a palm frame and position actuators; :class:`Retargeter` maps the human hand's
task-space primitives to its fingertips, for :class:`teleop.sim.ik.FingertipIK` to execute.
"""

from typing import TYPE_CHECKING

from him._lazy import attach

if TYPE_CHECKING:  # imported on first use at run time: see him._lazy
    from teleop.hands.description import (
        LENGTH_RANGE_M,
        Fingertip,
        HandDescription,
        builtin_hand,
        builtin_hand_names,
        load_hand_description,
        resolve_hand,
    )
    from teleop.hands.retarget import RETARGET_MODES, Reachability, Retargeter
    from teleop.hands.sim_hand import VIEW_CAMERA, SimHand

__all__ = [
    "LENGTH_RANGE_M",
    "RETARGET_MODES",
    "VIEW_CAMERA",
    "Fingertip",
    "HandDescription",
    "Reachability",
    "Retargeter",
    "SimHand",
    "builtin_hand",
    "builtin_hand_names",
    "load_hand_description",
    "resolve_hand",
]

__getattr__, __dir__ = attach(__name__, __file__)
