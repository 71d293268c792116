"""The ten in-hand motions (HIMs) recognised and executed by this package.

The paper (Symmetry 2022, 14, 2093, Figure 5) shows ten customised in-hand motions without naming
them; it builds on Elliott & Connolly's classification of intrinsic hand movements (its ref. [8]).
These are their movements, in a fixed order. Ids are 0–9 in code and data files; people see them as
"Motion 1" … "Motion 10" (:attr:`Motion.display_name`). Rest is :data:`REST_LABEL` (-1) in per-sample
label tracks and is never a class of the classifiers.
"""

from __future__ import annotations

from dataclasses import dataclass

from him._validation import format_choices
from him.errors import InvalidInputError

__all__ = [
    "FINGERS",
    "MOTIONS",
    "MOTION_NAMES",
    "REST_LABEL",
    "Motion",
    "get_motion",
]

REST_LABEL = -1
"""Label of rest (no motion) in per-sample label tracks."""

FINGERS: tuple[str, ...] = ("thumb", "index", "middle", "ring", "little")
"""Finger names, thumb first; ``T, I, M, R, L`` in the motion table."""


@dataclass(frozen=True)
class Motion:
    """One in-hand motion.

    Attributes:
        id: 0–9, the class label.
        name: snake_case identifier (``"dynamic_tripod"``).
        definition: what the hand does, in one sentence.
        fingers: the fingers that move, from :data:`FINGERS`.
        object: the object the motion manipulates (a key of the scene's objects).
    """

    id: int
    name: str
    definition: str
    fingers: tuple[str, ...]
    object: str

    @property
    def display_name(self) -> str:
        """``"Motion 1"`` … ``"Motion 10"``, as in the paper's figures."""
        return f"Motion {self.id + 1}"


_T, _I, _M, _R, _L = FINGERS

MOTIONS: tuple[Motion, ...] = (
    Motion(0, "pinch", "thumb and index pads close on a small object and release", (_T, _I), "bead"),
    Motion(
        1,
        "dynamic_tripod",
        "thumb, index and middle move a pen tip in small loops, as in writing",
        (_T, _I, _M),
        "pen",
    ),
    Motion(
        2,
        "squeeze",
        "the thumb opposes the fingers and compresses a soft bulb",
        (_T, _I, _M, _R, _L),
        "bulb",
    ),
    Motion(
        3,
        "twiddle",
        "a small cylinder turns about its axis between alternating thumb and index",
        (_T, _I),
        "nut",
    ),
    Motion(4, "rock", "thumb and fingers rock a lid back and forth about the lid axis", (_T, _I, _M), "lid"),
    Motion(
        5,
        "radial_roll",
        "a thread rolls between the thumb pad and the radial side of the index",
        (_T, _I),
        "thread",
    ),
    Motion(6, "index_roll", "the thumb rolls a small object along the index finger", (_T, _I), "bead"),
    Motion(
        7,
        "full_roll",
        "the thumb rolls an object across the fingertips from index to little",
        (_T, _I, _M, _R, _L),
        "ball",
    ),
    Motion(
        8,
        "rotary_step",
        "a dial is turned in steps with alternating thumb and finger contacts",
        (_T, _I, _M),
        "dial",
    ),
    Motion(
        9,
        "linear_step",
        "an object walks along the fingers from the fingertips towards the palm",
        (_T, _I, _M),
        "pencil",
    ),
)

MOTION_NAMES: tuple[str, ...] = tuple(m.name for m in MOTIONS)


def get_motion(key: int | str | Motion) -> Motion:
    """Look a motion up by id (0–9), name (``"pinch"``) or display name (``"Motion 1"``).

    Raises:
        InvalidInputError: for an unknown id or name; the message lists the valid ones.
    """
    if isinstance(key, Motion):
        return key
    if isinstance(key, bool):  # bool is an int; True is not a motion
        raise InvalidInputError(
            f"unknown motion {key!r}; expected an id 0–9 or one of: {format_choices(MOTION_NAMES)}"
        )
    if isinstance(key, int) or (hasattr(key, "__index__") and not isinstance(key, str)):
        i = int(key)
        if 0 <= i < len(MOTIONS):
            return MOTIONS[i]
        raise InvalidInputError(
            f"unknown motion id {i}; expected 0–{len(MOTIONS) - 1} "
            f"({format_choices(f'{m.id}={m.name}' for m in MOTIONS)})"
        )
    if isinstance(key, str):
        k = key.strip()
        for m in MOTIONS:
            if k == m.name or k.lower() == m.display_name.lower():
                return m
        raise InvalidInputError(f"unknown motion {key!r}; expected one of: {format_choices(MOTION_NAMES)}")
    raise InvalidInputError(f"a motion is an id (int) or a name (str), got {type(key).__name__}")
