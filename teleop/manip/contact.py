"""Contact and solver settings of the manipulation scene, and where they are applied.

The objects own every contact they take part in: their geoms have ``priority = 1`` (the hands' geoms
have the default 0), so MuJoCo uses the object's ``condim``, ``friction``, ``solref`` and ``solimp``
for each object–hand contact instead of mixing them with the hand's (the hand MJCF stays as written).

Chosen on the ten motions with the human-like and the robot hand at :data:`PHYSICS_HZ`:

- ``cone = "elliptic"`` with ``impratio`` :data:`IMPRATIO`: friction cones are round (no pyramid
  bias), and the frictional constraints are solved stiffer than the normal ones, so that a grasped
  object does not creep out of the pads. Higher values made small objects jitter at 2 ms.
- Sliding friction :data:`FRICTION` ``[0]`` (skin or rubber pads on plastic or metal: 0.5–2; 1.25
  keeps the pen in its tripod where 1.0 let it slide out: over the two built-in hands at the sizes
  0.9, 1.0 and 1.1 the expert's successes rose from 29 to 31 of 60, none lost), torsional
  ``[1]`` metres (resists spinning about the contact normal: a held object does not pivot between
  two pads) and rolling ``[2]`` metres (a small resistance, so that a ball or bead rolled under the
  thumb keeps its rolling but settles when released).
- ``condim``: 6 (sliding, torsional and rolling friction) for the free objects that roll between the
  pads (:data:`ROLLING_OBJECTS`: bead, ball, pen); 4 (sliding and torsional) for the others. The
  thread (r 0.5 mm) has no rolling friction: a rolling resistance of 0.2 mm × N is 40 % of the
  largest torque its 0.5 mm radius can take from the pads' sliding friction, so it slipped under the
  thumb and turned half the demonstrated angle; its hinge already keeps it in place.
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
import numpy as np

__all__ = [
    "CONDIM_HELD",
    "CONDIM_ROLLING",
    "FRICTION",
    "GRIP_BALANCE",
    "GRIP_DEADLINE",
    "GRIP_MIN_FORCE",
    "IMPRATIO",
    "PHYSICS_HZ",
    "ROLLING_OBJECTS",
    "SOLIMP",
    "SOLREF",
    "apply_options",
    "contact_settings",
    "grip_established",
    "release_due",
]

PHYSICS_HZ = 500.0
"""Default physics rate, Hz (2 ms time step, implicit-fast integration)."""
IMPRATIO = 5.0
"""Ratio of frictional to normal constraint impedance (elliptic cones)."""
FRICTION = (1.25, 0.005, 0.0002)
"""Object contact friction: sliding (-), torsional (m), rolling (m)."""
SOLREF = (0.006, 1.0)
"""Object contact solref: time constant (s), damping ratio."""
SOLIMP = (0.9, 0.98, 0.003, 0.5, 2.0)
"""Object contact solimp: dmin, dmax, width (m), midpoint, power."""
CONDIM_ROLLING = 6
CONDIM_HELD = 4
ROLLING_OBJECTS = ("bead", "ball", "pen")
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


GRIP_BALANCE = 0.5
"""Largest net hand force on a held free object, as a fraction of the sum of the contact forces, for
the grip to count as established (:func:`grip_established`)."""
GRIP_MIN_FORCE = 0.2
"""Least sum of the hand's normal contact forces on the object (N) for an established grip."""
GRIP_DEADLINE = 0.25
"""Seconds after the demonstrated grasp after which the start weld lets the object go regardless."""


def grip_established(model: mujoco.MjModel, data: mujoco.MjData, body: int) -> bool:
    """Whether the hand's contacts hold ``body``: at least two hand bodies touch it, with a normal
    force sum of at least :data:`GRIP_MIN_FORCE` N and a net force of at most :data:`GRIP_BALANCE`
    of that sum (opposing pads, balanced: letting the object go then does not fling it)."""
    total, net, touching = 0.0, np.zeros(3), set()
    f = np.zeros(6)
    for i in range(data.ncon):
        c = data.contact[i]
        b1, b2 = int(model.geom_bodyid[c.geom1]), int(model.geom_bodyid[c.geom2])
        if body not in (b1, b2):
            continue
        other = b2 if b1 == body else b1
        if other == 0:  # the box
            continue
        mujoco.mj_contactForce(model, data, i, f)
        sign = 1.0 if b2 == body else -1.0  # the normal points from geom1 to geom2
        net += sign * f[0] * c.frame[:3]
        total += f[0]
        touching.add(other)
    return len(touching) >= 2 and total >= GRIP_MIN_FORCE and np.linalg.norm(net) <= GRIP_BALANCE * total


def release_due(model: mujoco.MjModel, data: mujoco.MjData, body: int, t_grip: float) -> bool:
    """Whether the start holds of ``body`` (a free object's weld, a locked object's fixture lock,
    :mod:`teleop.manip.objects`) are to be released now: from the grasp time ``t_grip`` (s) once the
    grip is established (:func:`grip_established`), and :data:`GRIP_DEADLINE` later regardless."""
    t = float(data.time)
    if t < t_grip - 1e-9:
        return False
    return t >= t_grip + GRIP_DEADLINE - 1e-9 or grip_established(model, data, body)
