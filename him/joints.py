"""Canonical hand joints: the contract between the simulator and :mod:`him.emg.synth`.

Twenty finger joints of a right hand, radians, flexion positive. Ranges follow clinical norms (MCP
0–90°, PIP 0–100°, DIP 0–80°, MCP abduction about ±20°, thumb CMC palmar abduction about 45°).

Sign conventions:
    * ``*_mcp``, ``*_pip``, ``*_dip``, ``thumb_mcp``, ``thumb_ip``: flexion positive.
    * ``f_mcp_abd``: abduction positive, i.e. away from the middle finger (radial for the index,
      ulnar for ring and little); for the middle finger radial deviation is positive.
    * ``thumb_cmc_abd``: palmar abduction positive (the thumb leaves the palm plane).
    * ``thumb_cmc_flex``: flexion positive (the thumb sweeps across the palm towards the little finger).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from him._validation import format_choices
from him.errors import InvalidInputError
from him.motions import FINGERS

__all__ = [
    "CANONICAL_JOINTS",
    "JOINT_RANGES",
    "PALM_SITE",
    "TIP_SITES",
    "validate_joint_trajectory",
]

CANONICAL_JOINTS: tuple[str, ...] = (
    "thumb_cmc_abd",
    "thumb_cmc_flex",
    "thumb_mcp",
    "thumb_ip",
    *(f"{f}_{j}" for f in FINGERS[1:] for j in ("mcp_abd", "mcp", "pip", "dip")),
)
"""The 20 joint names, thumb first, then index, middle, ring, little."""

_deg = np.deg2rad
JOINT_RANGES: dict[str, tuple[float, float]] = {
    "thumb_cmc_abd": (float(_deg(-10)), float(_deg(50))),
    "thumb_cmc_flex": (float(_deg(-20)), float(_deg(55))),
    "thumb_mcp": (float(_deg(-10)), float(_deg(60))),
    "thumb_ip": (float(_deg(-15)), float(_deg(80))),
    **{
        f"{f}_{j}": (float(_deg(lo)), float(_deg(hi)))
        for f in FINGERS[1:]
        for j, (lo, hi) in {"mcp_abd": (-20, 20), "mcp": (0, 90), "pip": (0, 100), "dip": (0, 80)}.items()
    },
}
"""Clinical range of motion per canonical joint, (lower, upper) in radians."""

TIP_SITES: tuple[str, ...] = tuple(f"{f}_tip" for f in FINGERS)
"""Fingertip site names, thumb first."""

PALM_SITE = "palm_center"


def validate_joint_trajectory(
    q: npt.ArrayLike, joint_names: Sequence[str], *, require_all: bool = True
) -> tuple[np.ndarray, tuple[str, ...]]:
    """Check a joint trajectory against the canonical joints and return it in canonical order.

    Args:
        q: (n_samples, n_joints) joint angles in radians, columns named by ``joint_names``.
        joint_names: one name per column, each a canonical joint.
        require_all: if true, every canonical joint must be present.

    Returns:
        ``(q_canonical, names)``: float64 (n_samples, n_present) in canonical order, and the names.

    Raises:
        InvalidInputError: wrong shape, unknown, duplicate or missing names, or a non-finite value
            (the message names the joint and sample).
    """
    a = np.asarray(q, dtype=np.float64)
    names = tuple(joint_names)
    if a.ndim != 2:
        raise InvalidInputError(f"a joint trajectory must be 2-D (n_samples, n_joints), got shape {a.shape}")
    if a.shape[1] != len(names):
        raise InvalidInputError(
            f"joint trajectory has {a.shape[1]} columns but {len(names)} joint names were given"
        )
    if a.shape[0] == 0:
        raise InvalidInputError("joint trajectory is empty (0 samples)")
    unknown = [n for n in names if n not in JOINT_RANGES]
    if unknown:
        raise InvalidInputError(
            f"unknown joint name(s) {format_choices(unknown)}; expected canonical joints: "
            f"{format_choices(CANONICAL_JOINTS)}"
        )
    if len(set(names)) != len(names):
        dup = sorted({n for n in names if names.count(n) > 1})
        raise InvalidInputError(f"duplicate joint name(s): {format_choices(dup)}")
    if require_all:
        missing = [n for n in CANONICAL_JOINTS if n not in names]
        if missing:
            raise InvalidInputError(f"joint trajectory is missing joint(s): {format_choices(missing)}")
    bad = ~np.isfinite(a)
    if bad.any():
        s, c = np.argwhere(bad)[0]
        raise InvalidInputError(
            f"joint trajectory has {a[s, c]} at sample {int(s)}, joint {names[c]!r}; values must be finite"
        )
    order = [names.index(n) for n in CANONICAL_JOINTS if n in names]
    return a[:, order], tuple(names[i] for i in order)
