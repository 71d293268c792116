"""Hand anchors: the fingertip points a primitive is built from, by forward kinematics of the hand.

Primitives never guess coordinates. Every target is a rest fingertip position, a fingertip position
in the *opposition posture* (fingers flexed MCP 60°, PIP 60°, DIP 30°, where the thumb pad reaches
every fingertip pad) or a blend of the two, offset by distances that are fractions of the hand's
size. A hand 10 % longer therefore gives primitives 10 % larger.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
import numpy.typing as npt

from him.errors import InvalidInputError
from him.joints import CANONICAL_JOINTS, PALM_SITE, TIP_SITES
from him.motions import FINGERS

__all__ = ["OPPOSITION_POSTURE_DEG", "HandAnchors", "hand_anchors"]

OPPOSITION_POSTURE_DEG: dict[str, float] = {"mcp_abd": 0.0, "mcp": 60.0, "pip": 60.0, "dip": 30.0}
"""Finger joint angles (degrees) of the opposition posture, the same for index, middle, ring, little."""


@dataclass(frozen=True, eq=False)
class HandAnchors:
    """Fingertip points of one hand in its palm frame (``hand_root``: x distal, y radial, z dorsal).

    Attributes:
        rest: (5, 3) metres, fingertip-pad sites at the rest posture, thumb first.
        flexed: (5, 3) metres, the same at the opposition posture (the thumb stays at rest).
        distal: (5, 3) unit vectors, each fingertip's distal axis (site x axis) at the opposition posture.
        radial: (5, 3) unit vectors, each fingertip's radial side (site y axis) at the opposition posture.
        palm: (3,) metres, the palm-centre site.
        size: metres, palm-frame distance from the wrist to the middle fingertip pad with all joints at
            zero; the length unit of every primitive offset.
    """

    rest: np.ndarray
    flexed: np.ndarray
    distal: np.ndarray
    radial: np.ndarray
    palm: np.ndarray
    size: float

    def blend(self, finger: int, lam: float) -> np.ndarray:
        """Point ``rest + lam · (flexed − rest)`` of fingertip ``finger`` (0 = thumb), (3,) metres."""
        return self.rest[finger] + lam * (self.flexed[finger] - self.rest[finger])

    def towards_thumb(self, point: npt.ArrayLike) -> np.ndarray:
        """Unit vector from ``point`` (3,) towards the thumb tip at rest: the opposition direction."""
        d = self.rest[0] - np.asarray(point, dtype=float)
        return d / np.linalg.norm(d)


def _rest_qpos(model: mujoco.MjModel) -> np.ndarray:
    key = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, "rest")
    return model.key_qpos[key].copy() if key >= 0 else model.qpos0.copy()


def hand_anchors(hand: object, root: str = "hand_root") -> HandAnchors:
    """Compute the :class:`HandAnchors` of a hand by forward kinematics.

    Args:
        hand: a :class:`teleop.HandModel` (its ``model`` and ``rest_q()`` are used), a ``mujoco.MjModel``
            with the canonical joints and sites (rest = keyframe ``"rest"``), or a :class:`HandAnchors`
            (returned as is).
        root: the palm body.

    Raises:
        InvalidInputError: if ``hand`` is none of these, or the model lacks a canonical joint or site.
    """
    if isinstance(hand, HandAnchors):
        return hand
    model = hand if isinstance(hand, mujoco.MjModel) else getattr(hand, "model", None)
    if not isinstance(model, mujoco.MjModel):
        raise InvalidInputError(
            f"hand must be a HandModel, a mujoco.MjModel or HandAnchors, got {type(hand).__name__}"
        )
    missing = [
        n
        for n, obj in [(j, mujoco.mjtObj.mjOBJ_JOINT) for j in CANONICAL_JOINTS]
        + [(s, mujoco.mjtObj.mjOBJ_SITE) for s in (*TIP_SITES, PALM_SITE)]
        + [(root, mujoco.mjtObj.mjOBJ_BODY)]
        if mujoco.mj_name2id(model, obj, n) < 0
    ]
    if missing:
        raise InvalidInputError(
            f"the hand model lacks {', '.join(missing)}; primitives need the canonical joints, "
            f"the sites {', '.join((*TIP_SITES, PALM_SITE))} and the body {root!r}"
        )
    adr = {n: model.jnt_qposadr[model.joint(n).id] for n in CANONICAL_JOINTS}
    rest = _rest_qpos(model)
    if not isinstance(hand, mujoco.MjModel) and callable(getattr(hand, "rest_q", None)):
        rest[[adr[n] for n in CANONICAL_JOINTS]] = np.asarray(hand.rest_q(), dtype=float)
    flexed = rest.copy()
    for f in FINGERS[1:]:
        for j, deg in OPPOSITION_POSTURE_DEG.items():
            flexed[adr[f"{f}_{j}"]] = np.deg2rad(deg)
    zero = rest.copy()
    zero[list(adr.values())] = 0.0

    data = mujoco.MjData(model)
    tips = np.array([model.site(s).id for s in TIP_SITES])
    b = model.body(root).id

    def fk(q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        r = data.xmat[b].reshape(3, 3)
        p = (data.site_xpos[tips] - data.xpos[b]) @ r
        mats = np.einsum("ji,njk->nik", r, data.site_xmat[tips].reshape(-1, 3, 3))
        palm = (data.site(PALM_SITE).xpos - data.xpos[b]) @ r
        return p, mats, palm

    p_rest, _, palm = fk(rest)
    p_flex, mats, _ = fk(flexed)
    p_zero, _, _ = fk(zero)
    return HandAnchors(
        rest=p_rest,
        flexed=p_flex,
        distal=mats[:, :, 0].copy(),
        radial=mats[:, :, 1].copy(),
        palm=palm.copy(),
        size=float(np.linalg.norm(p_zero[2])),
    )
