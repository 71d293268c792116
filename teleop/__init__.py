"""teleop: everything that runs MuJoCo — the human-like hand, mink IK, the ten motion primitives,
the synthetic Kinect, and the demonstrator that writes data sets.

Importing this package sets ``MUJOCO_GL=egl`` (headless rendering) unless the user chose a backend.
"""

from teleop.hand import HAND_LENGTH_RANGE, REFERENCE_HAND_LENGTH, HandModel
from teleop.ik import FingertipIK, IKResult
from teleop.kinect import KinectCamera, KinectCrop, KinectFrame
from teleop.primitives import AMPLITUDE_RANGE, PRIMITIVES, SPEED_RANGE, Primitive, make_primitive, sample
from teleop.protocol import PRESETS, Protocol, get_preset
from teleop.scene import OBJECT_NAMES, park_objects, place_object

__all__ = [
    "AMPLITUDE_RANGE",
    "HAND_LENGTH_RANGE",
    "OBJECT_NAMES",
    "PRESETS",
    "PRIMITIVES",
    "REFERENCE_HAND_LENGTH",
    "SPEED_RANGE",
    "FingertipIK",
    "HandModel",
    "IKResult",
    "KinectCamera",
    "KinectCrop",
    "KinectFrame",
    "Primitive",
    "Protocol",
    "get_preset",
    "make_primitive",
    "park_objects",
    "place_object",
    "sample",
]
