"""Names the teleoperation session accepts: its switch policies.

A module without imports, so that the ``him`` command lists the choices without loading the simulator
or scikit-learn.
"""

__all__ = ["SWITCH_MODES"]

SWITCH_MODES: tuple[str, ...] = ("commit", "settle", "follow")
"""The switch policies (see :mod:`teleop.session_decisions`)."""
