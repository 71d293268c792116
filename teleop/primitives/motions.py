"""The ten in-hand motions of :mod:`him.motions` as task-space primitives.

Each builder takes the hand's :class:`~teleop.primitives.anchors.HandAnchors` and an amplitude and
returns ``(nominal duration s, path, object path)``. Shared structure: the involved fingertips blend from
rest to a grasp on the object (fingertip points from forward kinematics, the object between the finger
pads and the thumb, sizes as fractions of the hand size ``S``), perform the in-hand part, and blend back
to rest; the other fingers follow a small sympathetic flexion (15 % of the way to the opposition
posture). The object is shown where it is (in the palm frame): at its grasp pose before and after.
Grips leave the object's width (:data:`~teleop.primitives.grips.WIDTH`) plus both pad depths between the
thumb pad and the pads it opposes, so that no primitive asks the thumb into the finger geometry; motions
away from an object never close a finger sideways onto its neighbour. The builders live in
:mod:`~teleop.primitives.synergies`, :mod:`~teleop.primitives.rolls` and :mod:`~teleop.primitives.steps`.

========== ================================================================================== ======
motion      in-hand part (amplitude scales it)                                                 T (s)
========== ================================================================================== ======
pinch       T, I open wider than the bead (aperture 6 % S), close on it, hold, release          2.0
dyn. tripod T, I, M hold a pen and draw 4 elliptic loops (6 × 4 % S), pen tilting               3.0
squeeze     all five close around a bulb and press twice towards its centre (2 % S)             2.5
twiddle     T and I shear the nut in antiphase along the pad (3 % S, 3 cycles): it spins        3.0
rock        T, I, M rock a lid ±12° about its axis, 2 cycles                                     3.0
radial_roll T slides along the radial side of I (5 % S, 2 cycles), I counter-moves by 25 %      2.5
index_roll  T rolls a bead proximally along I (8 % S) and back, once                           3.0
full_roll   T carries a ball across the I, M, R, L pads in turn; each presses, then opens      4.0
rotary_step T, I, M turn a dial 20° twice; between turns the thumb, then the fingers, re-grip   4.0
linear_step fingers, then thumb, re-grip and push a pencil 3.5 % S towards the palm, twice       3.5
========== ================================================================================== ======
"""

from __future__ import annotations

from teleop.primitives.grips import Builder
from teleop.primitives.rolls import full_roll, index_roll, radial_roll
from teleop.primitives.steps import linear_step, rotary_step
from teleop.primitives.synergies import dynamic_tripod, pinch, rock, squeeze, twiddle

__all__ = ["BUILDERS"]

BUILDERS: dict[str, Builder] = {
    b.__name__: b
    for b in (
        pinch,
        dynamic_tripod,
        squeeze,
        twiddle,
        rock,
        radial_roll,
        index_roll,
        full_roll,
        rotary_step,
        linear_step,
    )
}
"""Motion name → builder ``(anchors, amplitude) -> (nominal duration, path, object path)``."""
