"""Forearm muscle model: the extrinsic hand muscles, their joint actions and their place in the ring.

The ring of 16 bipolar electrode pairs of :mod:`him.emg.synth` (see :mod:`him.emg.electrodes`) sits
around the proximal third of the right forearm, where the bellies of the extrinsic finger and thumb
muscles and of the wrist muscles lie. Each
:class:`Muscle` has

* **joint actions**: signed weights on the canonical joints (:data:`him.joints.CANONICAL_JOINTS`) it
  crosses; positive means the muscle drives the joint angle up (flexion, abduction), negative down
  (extension, adduction). Weights are dimensionless shares of the joint's effort. FDP and EDC have
  compartments per finger with some coupling to the neighbours (the common muscle belly and the
  juncturae tendinum), so one finger's movement also activates its neighbours a little.
* **stabilisation**: wrist muscles (FCR, FCU, ECRL, ECRB, ECU) cross no finger joint; they co-contract
  with the summed finger effort to hold the wrist (wrist extensors mainly with finger flexion, wrist
  flexors mainly with finger extension). Brachioradialis (BR), the superficial muscle of the radial
  border in the proximal forearm, crosses no wrist or finger joint either; it steadies the forearm and
  joins in gripping, so it is modelled as a stabiliser too.
* **ring position**: the angle of the muscle belly in the forearm cross-section, degrees, measured from
  the volar midline towards the radial side (0 = volar, 90 = radial, 180 = dorsal, -90 = ulnar), and
  its depth below the skin in mm (skin and fat excluded; the subject's fat layer is added).

Effort (:func:`joint_effort`) is the share of maximal voluntary torque a joint needs: a posture term
(deviation from the relaxed posture :data:`NEUTRAL_POSTURE` beyond a small dead band held by passive
tissues), a velocity term and, when the simulator gives them, the joint torques divided by a per-joint
maximal torque (:data:`MVC_TORQUE_NM`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from him.emg.electrodes import INTER_ELECTRODE_MM, LENGTH_CONSTANT_MM, bipolar_pickup
from him.errors import InvalidInputError
from him.joints import CANONICAL_JOINTS
from him.motions import FINGERS

__all__ = [
    "FOREARM_RADIUS_MM",
    "MUSCLES",
    "MUSCLE_NAMES",
    "MVC_TORQUE_NM",
    "NEUTRAL_POSTURE",
    "Muscle",
    "action_matrices",
    "joint_effort",
    "ring_gains",
]

FOREARM_RADIUS_MM = 40.0
"""Radius of the forearm at the electrode ring (circumference about 25 cm), mm."""

_FINGERS4 = FINGERS[1:]
_deg = np.deg2rad


@dataclass(frozen=True)
class Muscle:
    """One forearm muscle (or muscle compartment).

    Attributes:
        name: short anatomical name, ``"FDS_index"``, ``"ECRB"``.
        actions: ``(joint, weight)`` pairs; weight > 0 acts towards flexion/abduction, < 0 towards
            extension/adduction (dimensionless share of the joint's effort).
        stabilise: ``(with_flexion, with_extension)`` coupling of a wrist stabiliser to the summed
            finger flexion and extension effort; ``(0, 0)`` for finger muscles.
        angle_deg: position in the forearm cross-section, degrees from the volar midline, radial
            positive.
        depth_mm: depth of the belly's centre below the fascia, mm.
    """

    name: str
    actions: tuple[tuple[str, float], ...]
    stabilise: tuple[float, float]
    angle_deg: float
    depth_mm: float


def _finger_muscles() -> list[Muscle]:
    """FDS, FDP and EDC compartments of the four fingers, plus EIP and EDM."""
    fds_pos = {"index": (15.0, 13.0), "middle": (5.0, 8.0), "ring": (-10.0, 8.0), "little": (-25.0, 13.0)}
    fdp_pos = {
        "index": (-35.0, 17.0),
        "middle": (-45.0, 17.0),
        "ring": (-55.0, 16.0),
        "little": (-62.0, 15.0),
    }
    edc_pos = {"index": (160.0, 6.0), "middle": (168.0, 6.0), "ring": (176.0, 6.0), "little": (184.0, 6.0)}
    out: list[Muscle] = []
    for f in _FINGERS4:
        out.append(
            Muscle(
                f"FDS_{f}",
                ((f"{f}_mcp", 0.6), (f"{f}_pip", 1.0), (f"{f}_mcp_abd", -0.15)),
                (0, 0),
                *fds_pos[f],
            )
        )
    for i, f in enumerate(_FINGERS4):
        acts = [(f"{f}_mcp", 0.5), (f"{f}_pip", 0.6), (f"{f}_dip", 1.0), (f"{f}_mcp_abd", -0.1)]
        for n in (i - 1, i + 1):  # common belly: the neighbours' DIP flexion recruits this compartment
            if 0 <= n < 4 and not (f == "index" or _FINGERS4[n] == "index"):
                acts.append((f"{_FINGERS4[n]}_dip", 0.3))
        out.append(Muscle(f"FDP_{f}", tuple(acts), (0, 0), *fdp_pos[f]))
    for i, f in enumerate(_FINGERS4):
        acts = [(f"{f}_mcp", -1.0), (f"{f}_pip", -0.4), (f"{f}_dip", -0.3), (f"{f}_mcp_abd", 0.3)]
        for n in (i - 1, i + 1):  # juncturae tendinum couple neighbouring extensor compartments
            if 0 <= n < 4:
                acts.append((f"{_FINGERS4[n]}_mcp", -0.2))
        out.append(Muscle(f"EDC_{f}", tuple(acts), (0, 0), *edc_pos[f]))
    out.append(
        Muscle(
            "EIP", (("index_mcp", -0.7), ("index_pip", -0.2), ("index_mcp_abd", -0.2)), (0, 0), 150.0, 14.0
        )
    )
    out.append(
        Muscle(
            "EDM", (("little_mcp", -0.7), ("little_pip", -0.2), ("little_mcp_abd", 0.3)), (0, 0), -150.0, 7.0
        )
    )
    return out


def _thumb_and_wrist_muscles() -> list[Muscle]:
    """Extrinsic thumb muscles (FPL, APL, EPL, EPB), the wrist stabilisers and brachioradialis."""
    return [
        Muscle("FPL", (("thumb_ip", 1.0), ("thumb_mcp", 0.8), ("thumb_cmc_flex", 0.4)), (0, 0), 45.0, 17.0),
        Muscle("APL", (("thumb_cmc_abd", 0.6), ("thumb_cmc_flex", -0.5)), (0, 0), 115.0, 11.0),
        Muscle(
            "EPL",
            (("thumb_ip", -1.0), ("thumb_mcp", -0.5), ("thumb_cmc_flex", -0.3), ("thumb_cmc_abd", -0.5)),
            (0, 0),
            140.0,
            14.0,
        ),
        Muscle(
            "EPB",
            (("thumb_mcp", -0.8), ("thumb_cmc_flex", -0.4), ("thumb_cmc_abd", 0.2)),
            (0, 0),
            125.0,
            12.0,
        ),
        Muscle("FCR", (), (0.15, 0.35), 35.0, 5.0),
        Muscle("FCU", (), (0.15, 0.30), -80.0, 5.0),
        Muscle("ECRL", (), (0.30, 0.10), 105.0, 5.0),
        Muscle("ECRB", (), (0.50, 0.15), 130.0, 6.0),
        Muscle("ECU", (), (0.35, 0.15), -130.0, 5.0),
        Muscle("BR", (), (0.25, 0.15), 80.0, 4.0),
    ]


MUSCLES: tuple[Muscle, ...] = (*_finger_muscles(), *_thumb_and_wrist_muscles())
"""The 24 modelled forearm muscles and compartments, finger muscles first, stabilisers last."""

MUSCLE_NAMES: tuple[str, ...] = tuple(m.name for m in MUSCLES)

NEUTRAL_POSTURE: dict[str, float] = {
    "thumb_cmc_abd": float(_deg(15)),
    "thumb_cmc_flex": float(_deg(5)),
    "thumb_mcp": float(_deg(10)),
    "thumb_ip": float(_deg(10)),
    **{f"{f}_mcp_abd": 0.0 for f in _FINGERS4},
    **{f"{f}_mcp": float(_deg(20)) for f in _FINGERS4},
    **{f"{f}_pip": float(_deg(20)) for f in _FINGERS4},
    **{f"{f}_dip": float(_deg(10)) for f in _FINGERS4},
}
"""Relaxed posture (radians, canonical joints): the hand at rest in slight flexion needs no effort."""

MVC_TORQUE_NM: dict[str, float] = {
    "thumb_cmc_abd": 3.0,
    "thumb_cmc_flex": 4.0,
    "thumb_mcp": 3.0,
    "thumb_ip": 1.5,
    **{f"{f}_mcp_abd": 1.0 for f in _FINGERS4},
    **{f"{f}_mcp": 4.0 for f in _FINGERS4},
    **{f"{f}_pip": 2.0 for f in _FINGERS4},
    **{f"{f}_dip": 1.0 for f in _FINGERS4},
}
"""Maximal voluntary joint torque, N·m, that divides simulator torques into a share of effort."""

DEAD_BAND_RAD = float(_deg(8))
"""Deviation from :data:`NEUTRAL_POSTURE` that passive tissues hold without muscle effort, rad."""

POSTURE_GAIN = 0.30
"""Effort per radian of deviation beyond the dead band, fraction of MVC per rad."""

VELOCITY_GAIN = 0.06
"""Effort per rad/s of joint velocity, fraction of MVC per (rad/s)."""


def action_matrices(muscles: Sequence[Muscle] = MUSCLES) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Matrices that turn per-joint flexion/extension effort into per-muscle demand.

    Returns:
        ``(towards_flexion, towards_extension, stabilise)``: the first two (n_muscles, 20) float64, the
        non-negative weights of each muscle on the flexion (positive) and extension (negative) effort
        of each canonical joint; ``stabilise`` (n_muscles, 2) the couplings to the summed finger
        flexion and extension effort.
    """
    col = {j: i for i, j in enumerate(CANONICAL_JOINTS)}
    flex = np.zeros((len(muscles), len(CANONICAL_JOINTS)))
    ext = np.zeros_like(flex)
    for m, muscle in enumerate(muscles):
        for joint, w in muscle.actions:
            (flex if w > 0 else ext)[m, col[joint]] += abs(w)
    stab = np.array([m.stabilise for m in muscles], dtype=np.float64).reshape(len(muscles), 2)
    return flex, ext, stab


def joint_effort(
    q: np.ndarray, fs_joints: float, torques: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Per-joint flexion and extension effort, fractions of maximal voluntary effort.

    Args:
        q: (k, 20) float64 joint angles in radians, canonical order.
        fs_joints: sampling rate of ``q``, Hz.
        torques: optional (k, 20) joint torques, N·m, canonical order; flexion positive.

    Returns:
        ``(flexion, extension)``: two (k, 20) float64 arrays ≥ 0.
    """
    neutral = np.array([NEUTRAL_POSTURE[j] for j in CANONICAL_JOINTS])
    dev = q - neutral
    dev = np.sign(dev) * np.maximum(np.abs(dev) - DEAD_BAND_RAD, 0.0)
    vel = np.gradient(q, 1.0 / fs_joints, axis=0) if q.shape[0] > 1 else np.zeros_like(q)
    drive = POSTURE_GAIN * dev + VELOCITY_GAIN * vel
    flexion = np.maximum(drive, 0.0)
    extension = np.maximum(-drive, 0.0)
    # A fast movement also recruits the antagonists to brake it: half the velocity effort shows on both.
    braking = 0.5 * VELOCITY_GAIN * np.abs(vel)
    flexion += braking
    extension += braking
    if torques is not None:
        mvc = np.array([MVC_TORQUE_NM[j] for j in CANONICAL_JOINTS])
        share = torques / mvc
        flexion += np.maximum(share, 0.0)
        extension += np.maximum(-share, 0.0)
    return flexion, extension


def ring_gains(
    n_channels: int,
    rotation_rad: float,
    fat_mm: float,
    angle_offsets_rad: np.ndarray | None = None,
    muscles: Sequence[Muscle] = MUSCLES,
    length_constant_mm: float = LENGTH_CONSTANT_MM,
    inter_electrode_mm: float = INTER_ELECTRODE_MM,
) -> np.ndarray:
    """Gains from muscle sources to the bipolar channels of an electrode ring.

    The pairs sit evenly around the forearm (radius :data:`FOREARM_RADIUS_MM`), channel 0 on the volar
    midline and the ring turned by ``rotation_rad`` (radial positive), each pair aligned with the
    fibres. Muscle ``m``'s gain on channel ``c`` is :func:`him.emg.electrodes.bipolar_pickup` of the
    straight-line distance through the cross-section between the pair and the belly centre (at depth
    ``depth_mm + fat_mm`` below the skin). With the nominal constants: 0.6 at 8 mm (a superficial muscle
    right under the pair), 0.14 at 15 mm, 0.012 at 3 cm (one Myo pod away), nothing across the forearm.

    Args:
        n_channels: number of bipolar channels in the ring (≥ 1).
        rotation_rad: ring rotation, radians.
        fat_mm: subcutaneous fat and skin thickness, mm (≥ 0).
        angle_offsets_rad: optional (n_muscles,) per-subject shifts of the muscle angles, radians.
        muscles: the muscle model.
        length_constant_mm: length constant λ of the volume conductor, mm (> 0).
        inter_electrode_mm: distance between the two electrodes of a pair, mm (> 0).

    Returns:
        (n_channels, n_muscles) float64 gains ≥ 0.

    Raises:
        InvalidInputError: ``n_channels`` < 1, a negative or non-finite ``fat_mm``, ``angle_offsets_rad``
            of the wrong length, or a constant ≤ 0.
    """
    if isinstance(n_channels, bool) or not isinstance(n_channels, (int, np.integer)) or n_channels < 1:
        raise InvalidInputError(f"n_channels must be a positive int, got {n_channels!r}")
    if not (np.isfinite(fat_mm) and 0.0 <= fat_mm < FOREARM_RADIUS_MM):
        raise InvalidInputError(f"fat_mm must be within 0–{FOREARM_RADIUS_MM:g} mm, got {fat_mm!r}")
    theta = np.deg2rad([m.angle_deg for m in muscles])
    if angle_offsets_rad is not None:
        offsets = np.asarray(angle_offsets_rad, dtype=np.float64)
        if offsets.shape != theta.shape:
            raise InvalidInputError(
                f"angle_offsets_rad has shape {offsets.shape}, expected ({len(theta)},): one per muscle"
            )
        theta = theta + offsets
    rho = np.maximum(FOREARM_RADIUS_MM - (np.array([m.depth_mm for m in muscles]) + fat_mm), 0.0)
    psi = 2.0 * np.pi * np.arange(n_channels) / n_channels + rotation_rad
    delta = psi[:, None] - theta[None, :]
    r2 = FOREARM_RADIUS_MM**2 + rho[None, :] ** 2 - 2.0 * FOREARM_RADIUS_MM * rho[None, :] * np.cos(delta)
    return bipolar_pickup(np.sqrt(np.maximum(r2, 0.0)), inter_electrode_mm, length_constant_mm)
