"""The simulator: the hand model, fingertip IK (mink), the Kinect renderer, the scene and its objects."""

from typing import TYPE_CHECKING

from him._lazy import attach

if TYPE_CHECKING:  # imported on first use at run time: see him._lazy
    from teleop.sim.command import MAX_VELOCITY, ActuatorGuard, ctrl_from_qpos
    from teleop.sim.hand import HAND_LENGTH_RANGE, REFERENCE_HAND_LENGTH, HandModel
    from teleop.sim.ik import FingertipIK, IKResult
    from teleop.sim.kinect import KinectCamera
    from teleop.sim.kinect_frames import KinectCrop, KinectFrame
    from teleop.sim.mjcf_camera import FOVY_TOLERANCE_DEG
    from teleop.sim.physics import LIMIT_TOLERANCE, TIMESTEP_RANGE, limited_joints, step_checked
    from teleop.sim.scene import OBJECT_NAMES, object_names, park_objects, place_object

__all__ = [
    "FOVY_TOLERANCE_DEG",
    "HAND_LENGTH_RANGE",
    "LIMIT_TOLERANCE",
    "MAX_VELOCITY",
    "OBJECT_NAMES",
    "REFERENCE_HAND_LENGTH",
    "TIMESTEP_RANGE",
    "ActuatorGuard",
    "FingertipIK",
    "HandModel",
    "IKResult",
    "KinectCamera",
    "KinectCrop",
    "KinectFrame",
    "ctrl_from_qpos",
    "limited_joints",
    "object_names",
    "park_objects",
    "place_object",
    "step_checked",
]

__getattr__, __dir__ = attach(__name__, __file__)
