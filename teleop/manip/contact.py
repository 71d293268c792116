"""Contact and solver settings of the manipulation scene, and where they are applied.

The objects own every contact they take part in: their geoms have ``priority = 1`` (the hands' geoms
have the default 0), so MuJoCo uses the object's ``condim``, ``friction``, ``solref`` and ``solimp``
for each object–hand contact instead of mixing them with the hand's (the hand MJCF stays as written).

Chosen on the ten motions with the human-like and the robot hand at :data:`PHYSICS_HZ`:

- ``cone = "elliptic"`` with ``impratio`` :data:`IMPRATIO`: friction cones are round (no pyramid
  bias), and the frictional constraints are solved stiffer than the normal ones, so that a grasped
  object does not creep out of the pads. Higher values made small objects jitter at 2 ms.
- Sliding friction :data:`FRICTION` ``[0]`` (skin or rubber pads on plastic or metal), torsional
  ``[1]`` metres (resists spinning about the contact normal: a held object does not pivot between
  two pads) and rolling ``[2]`` metres (a small resistance, so that a ball or bead rolled under the
  thumb keeps its rolling but settles when released).
- ``condim``: 6 (sliding, torsional and rolling friction) for the objects that roll between the pads
  (:data:`ROLLING_OBJECTS`: bead, ball, thread, pen); 4 (sliding and torsional) for the others.
- Soft fingertip pads: :data:`SOLREF` (time constant 6 ms, three physics steps, critically damped) and
  :data:`SOLIMP` (impedance 0.9 at contact rising to 0.98 over 3 mm of penetration): a pad yields a
  few millimetres under the grip force, spreading it over time, as skin does, and keeping the
  contact force smooth when a pad pressed inside the object's surface meets it.
- Jointed objects: joint damping and friction loss per object
  (:mod:`teleop.manip.objects`), so that a dial or a pencil stays where the fingers leave it and
  gravity alone does not move it.
"""

from __future__ import annotations

import mujoco

__all__ = [
    "CONDIM_HELD",
    "CONDIM_ROLLING",
    "FRICTION",
    "IMPRATIO",
    "PHYSICS_HZ",
    "ROLLING_OBJECTS",
    "SOLIMP",
    "SOLREF",
    "apply_options",
    "contact_settings",
]

PHYSICS_HZ = 500.0
"""Default physics rate, Hz (2 ms time step, implicit-fast integration)."""
IMPRATIO = 5.0
"""Ratio of frictional to normal constraint impedance (elliptic cones)."""
FRICTION = (1.0, 0.005, 0.0002)
"""Object contact friction: sliding (-), torsional (m), rolling (m)."""
SOLREF = (0.006, 1.0)
"""Object contact solref: time constant (s), damping ratio."""
SOLIMP = (0.9, 0.98, 0.003, 0.5, 2.0)
"""Object contact solimp: dmin, dmax, width (m), midpoint, power."""
CONDIM_ROLLING = 6
CONDIM_HELD = 4
ROLLING_OBJECTS = ("bead", "ball", "thread", "pen")
"""Objects whose contacts have rolling friction (condim 6)."""


def contact_settings(obj: str) -> dict[str, object]:
    """Geom attributes of object ``obj``'s collision geoms (``priority``, ``condim``, ``friction``, …)."""
    return {
        "priority": 1,
        "condim": CONDIM_ROLLING if obj in ROLLING_OBJECTS else CONDIM_HELD,
        "friction": list(FRICTION),
        "solref": list(SOLREF),
        "solimp": list(SOLIMP),
    }


def apply_options(spec: mujoco.MjSpec, timestep: float) -> None:
    """Solver options of the scene: time step (s), elliptic cones, :data:`IMPRATIO`, gravity along −z."""
    o = spec.option
    o.timestep = timestep
    o.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    o.impratio = IMPRATIO
    o.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    o.gravity = [0.0, 0.0, -9.81]
