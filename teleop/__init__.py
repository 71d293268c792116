"""teleop: everything that runs MuJoCo — the human-like hand, mink IK, the ten motion primitives,
the synthetic Kinect, and the demonstrator that writes data sets.

Importing this package sets ``MUJOCO_GL=egl`` (headless rendering) unless the user chose a backend.
"""

from teleop.hand import HAND_LENGTH_RANGE, REFERENCE_HAND_LENGTH, HandModel

__all__ = ["HAND_LENGTH_RANGE", "REFERENCE_HAND_LENGTH", "HandModel"]
