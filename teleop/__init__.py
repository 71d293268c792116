"""teleop: everything that runs MuJoCo — the human-like hand, mink IK, the ten motion primitives,
the synthetic Kinect, and the demonstrator that writes data sets.

Importing this package sets ``MUJOCO_GL=egl`` (headless rendering) unless the user chose a backend.
"""

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before the first import of mujoco; the user's choice wins

from typing import TYPE_CHECKING

from him._lazy import attach
from teleop.envs import ENV_IDS, register_envs

if TYPE_CHECKING:  # imported on first use at run time: see him._lazy
    from teleop.demo import run_demo
    from teleop.generate.protocol import PRESETS, Protocol, get_preset
    from teleop.hands import (
        HandDescription,
        Reachability,
        Retargeter,
        SimHand,
        builtin_hand,
        load_hand_description,
        resolve_hand,
    )
    from teleop.metrics import FIDELITY_THRESHOLD, TransferMetrics
    from teleop.overlay import MOTION_COLOURS, compose_frame
    from teleop.primitives import AMPLITUDE_RANGE, PRIMITIVES, SPEED_RANGE, Primitive, make_primitive, sample
    from teleop.session import SWITCH_MODES, TeleopSession
    from teleop.session_summary import SessionSummary
    from teleop.sim.hand import HAND_LENGTH_RANGE, REFERENCE_HAND_LENGTH, HandModel
    from teleop.sim.ik import FingertipIK, IKResult
    from teleop.sim.kinect import KinectCamera, KinectCrop, KinectFrame
    from teleop.sim.scene import OBJECT_NAMES, park_objects, place_object
    from teleop.video import VideoWriter, read_video_frames

register_envs()  # the gymnasium ids; nothing is built until an environment is made

__all__ = [
    "AMPLITUDE_RANGE",
    "ENV_IDS",
    "FIDELITY_THRESHOLD",
    "HAND_LENGTH_RANGE",
    "MOTION_COLOURS",
    "OBJECT_NAMES",
    "PRESETS",
    "PRIMITIVES",
    "REFERENCE_HAND_LENGTH",
    "SPEED_RANGE",
    "SWITCH_MODES",
    "FingertipIK",
    "HandDescription",
    "HandModel",
    "IKResult",
    "KinectCamera",
    "KinectCrop",
    "KinectFrame",
    "Primitive",
    "Protocol",
    "Reachability",
    "Retargeter",
    "SessionSummary",
    "SimHand",
    "TeleopSession",
    "TransferMetrics",
    "VideoWriter",
    "builtin_hand",
    "compose_frame",
    "get_preset",
    "load_hand_description",
    "make_primitive",
    "park_objects",
    "place_object",
    "read_video_frames",
    "resolve_hand",
    "run_demo",
    "sample",
]

__getattr__, __dir__ = attach(__name__, __file__)
