"""Shared geometry of the primitives: object widths, pad depth, grips and the composition of a hand path.

Lengths are fractions of the hand size ``S`` (:attr:`~teleop.primitives.anchors.HandAnchors.size`), so
that every primitive scales with the hand. Finger indices are thumb first: ``T, I, M, R, L = 0 … 4``.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from teleop.primitives.anchors import HandAnchors
from teleop.primitives.base import PathFn, bump

__all__ = [
    "ID_QUAT",
    "PAD",
    "WIDTH",
    "Builder",
    "X",
    "Y",
    "Z",
    "blend_to",
    "compose",
    "disc_grip",
    "opposed",
    "oscillation",
    "perp",
    "static_pose",
    "unit",
]

Builder = Callable[[HandAnchors, float], tuple[float, PathFn, PathFn | None]]
X, Y, Z = np.eye(3)
ID_QUAT = np.array([1.0, 0.0, 0.0, 0.0])
_T, _I, _M = range(3)

PAD = 0.02
"""Depth of a fingertip pad, from its site to the skin surface it grips with, as a fraction of S."""
WIDTH = {
    "bead": 0.066,
    "pen": 0.049,
    "bulb": 0.192,
    "nut": 0.077,
    "lid": 0.16,
    "ball": 0.164,
    "pencil": 0.038,
    "thread": 0.0055,
    "dial": 0.192,
}
"""Object widths (fractions of S) between the thumb pad and the pads it opposes, after
sim_assets/objects.xml on the 0.19 m hand (S = 182.5 mm): bead 12 mm, pen 9 mm, bulb 35 mm, nut 14 mm
across flats, ball 30 mm, pencil 7 mm, thread 1 mm, dial 35 mm across; the 50 mm lid is held across a
29 mm chord near its rim, the widest grip the thumb reaches opposite index and middle."""


def unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def perp(v: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Unit component of ``v`` perpendicular to unit ``u``."""
    return unit(v - (v @ u) * u)


def compose(A: HandAnchors, g: np.ndarray, tips: dict[int, np.ndarray]) -> np.ndarray:
    """Offsets (n, 5, 3) from rest: the given fingers at ``tips[i]`` (n, 3), the others sympathetic.

    ``g`` (n,) is the grasp envelope (0 at rest, 1 grasping) that scales the sympathetic flexion.
    """
    out = 0.15 * g[:, None, None] * (A.flexed - A.rest)[None]
    for i, p in tips.items():
        out[:, i] = p - A.rest[i]
    return out


def blend_to(A: HandAnchors, i: int, g: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Rest → ``target`` ((3,) or (n, 3)) of finger ``i`` as ``g`` (n,) goes 0 → 1, (n, 3)."""
    return A.rest[i] + g[:, None] * (target - A.rest[i])


def opposed(A: HandAnchors, pads: np.ndarray, u: np.ndarray, width: float) -> tuple[np.ndarray, np.ndarray]:
    """Thumb-pad point and object centre (3,) facing ``pads`` (k, 3) along unit ``u``.

    The object (``width`` along ``u``, a fraction of S) touches the pad farthest along ``u``; the thumb
    pad lies beyond it, on the line through the pads' centroid along ``u``, so that neither the thumb nor
    the finger geometry is asked to enter the other.
    """
    pads = np.atleast_2d(pads)
    c = pads.mean(axis=0)
    reach = float(np.max((pads - c) @ u)) + PAD * A.size
    return c + (reach + (width + PAD) * A.size) * u, c + (reach + 0.5 * width * A.size) * u


def static_pose(pos: np.ndarray) -> PathFn:
    return lambda tau: np.tile(np.concatenate([pos, ID_QUAT]), (len(tau), 1))


def oscillation(
    tau: np.ndarray, cycles: float, a: float = 0.2, d: float = 0.8, edge: float = 0.1
) -> np.ndarray:
    """``sin`` of ``cycles`` periods over [a, d] under a smooth envelope with ``edge``-long ramps."""
    env = bump(tau, a, a + edge, d - edge, d)
    return env * np.sin(2 * np.pi * cycles * (tau - a) / (d - a))


def disc_grip(A: HandAnchors, width: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Thumb opposite index + middle on a disc: (grip points (3, 3) T, I, M; centre; radial u; axis k)."""
    gi, gm = A.blend(_I, 0.7), A.blend(_M, 0.7)
    u = A.towards_thumb(0.5 * (gi + gm))
    thumb, centre = opposed(A, np.array([gi, gm]), u, width)
    return np.array([thumb, gi, gm]), centre, u, perp(Z, u)
