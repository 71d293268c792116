"""The names a :class:`~teleop.hands.sim_hand.SimHand` relies on in a hand's MJCF, checked before it edits it.

:func:`check_mjcf_names` checks that every body, site, actuator and keyframe the description names
exists in the MJCF (a message lists what the model has), and that none of the names of what the hand
adds (all with the prefix :data:`PREFIX`: fingertip sites, the palm frame :data:`PALM_FRAME`, the
camera :data:`VIEW_CAMERA`, its light and backdrop) is taken already.
"""

from __future__ import annotations

from typing import Any

import mujoco

from him._validation import format_choices
from him.errors import DataFormatError, InvalidInputError
from teleop.hands.description import HandDescription

__all__ = ["PALM_FRAME", "PREFIX", "VIEW_CAMERA", "check_mjcf_names"]

PREFIX = "teleop_"
"""Prefix of the names of everything :class:`~teleop.hands.sim_hand.SimHand` adds to a model."""
VIEW_CAMERA = PREFIX + "view"
"""Name of the camera added with ``video=True``."""
PALM_FRAME = PREFIX + "palm"
"""Name of the palm frame body added when the model's palm axes differ from ours."""


def _names(items: Any) -> list[str]:
    return [x.name for x in items if x.name]


def _lacks(desc: HandDescription, key: str, kind: str, name: str, have: list[str]) -> DataFormatError:
    listed = format_choices(have) if have else "(none)"
    kinds = "bodies" if kind == "body" else f"{kind}s"
    return DataFormatError(
        f"{desc.source}: {key} = {name!r}: {desc.mjcf.name} has no {kind} {name!r}; its {kinds}: {listed}"
    )


def check_mjcf_names(desc: HandDescription, spec: mujoco.MjSpec, video: bool) -> None:
    """Check the names ``desc`` gives against its MJCF ``spec`` and those the hand adds (``video``: the view).

    Raises:
        DataFormatError: a body, site, actuator or keyframe of the description that the MJCF lacks (the
            message lists what the model has).
        InvalidInputError: a model that already has a name the hand would add.
    """
    bodies, sites = _names(spec.bodies), _names(spec.sites)
    if desc.palm_body not in bodies:
        raise _lacks(desc, "[hand] palm_body", "body", desc.palm_body, bodies)
    for t in desc.fingertips:
        if t.site is not None and t.site not in sites:
            raise _lacks(desc, f"[fingers] {t.finger}", "site", t.site, sites)
        if t.body is not None and t.body not in bodies:
            raise _lacks(desc, f"[fingers] {t.finger}.body", "body", t.body, bodies)
    actuators = _names(spec.actuators)
    for a in desc.actuators or ():
        if a not in actuators:
            raise _lacks(desc, "[hand] actuators", "actuator", a, actuators)
    keys = _names(spec.keys)
    if desc.rest_key is not None and desc.rest_key not in keys:
        raise _lacks(desc, "[hand] rest_key", "keyframe", desc.rest_key, keys)
    added = [f"{PREFIX}{t.finger}_tip" for t in desc.fingertips if t.body is not None]
    added += [PALM_FRAME] if desc.palm_pos is not None or desc.palm_quat is not None else []
    added += [VIEW_CAMERA, PREFIX + "light", PREFIX + "backdrop"] if video else []
    names = {*bodies, *sites, *_names(spec.cameras), *_names(spec.lights), *_names(spec.geoms)}
    taken = [n for n in added if n in names]
    if taken:
        raise InvalidInputError(
            f"{desc.mjcf.name} already has an element named {format_choices(taken)}, a name this class "
            f"gives to what it adds (prefix {PREFIX!r})"
        )
