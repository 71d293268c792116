"""Physical in-hand manipulation: each motion's object moved only through the hand's contacts.

:class:`ManipulationTask` builds the scene (a described hand, palm-up and fixed, plus the motion's
object, :mod:`teleop.manip.objects`, with the contact settings of :mod:`teleop.manip.contact`), steps
it with actuator targets and measures what happened to the object (:class:`SuccessReport`,
:mod:`teleop.manip.success`); :class:`GripExpert` is the reference policy (IK on the demonstrated
fingertip path with the grip strategy of :mod:`teleop.manip.grip`).
"""

from typing import TYPE_CHECKING

from him._lazy import attach

if TYPE_CHECKING:  # imported on first use at run time: see him._lazy
    from teleop.manip.contact import PHYSICS_HZ
    from teleop.manip.expert import GripExpert
    from teleop.manip.success import SuccessReport
    from teleop.manip.task import ManipulationTask

__all__ = ["PHYSICS_HZ", "GripExpert", "ManipulationTask", "SuccessReport"]

__getattr__, __dir__ = attach(__name__, __file__)
