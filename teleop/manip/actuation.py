"""The hand's servos in the manipulation scene: stiff, damped, force-limited, weight compensated.

A hand's MJCF is written for posing (the human-like hand's position servos have ``kp = 2`` N·m/rad:
a fingertip yields about 5 mm under 1 N), which is too soft to hold an object by contact: a pad
pressed against it sinks in instead of squeezing, and the finger's weight pulls it off its target.
In the *compiled scene only* (the user's MJCF and the description stay as written),
:func:`tune_servos` edits the spec:

- **Stiffness.** Each joint-driven position servo gets ``kp ≥ n · K · L²``, with ``L`` the largest
  distance (m) from its joint axis to a fingertip site below it at the rest posture, ``n`` the number
  of actuated joints on that fingertip's chain and ``K`` :data:`TIP_STIFFNESS`: the joints' compliances
  ``L² / kp`` then add up to at most ``1 / K`` at the fingertip, so a press of a few millimetres gives
  1–3 N. A servo already stiffer keeps its gain.
- **Damping.** ``dampratio`` :data:`DAMP_RATIO` (MuJoCo computes ``kv`` from the joint's reflected
  inertia), integrated implicitly (``implicitfast``): no ringing at the physics rate.
- **Force limit.** Each servo's ``forcerange`` becomes ``±`` :data:`TIP_FORCE_MAX` × ``L`` (N·m), or
  its own range where that is narrower (the robot hand's published torque limits): a finger pressed
  against an object cannot push more than about that force through it.
- **Weight.** Every body of the hand below the world gets ``gravcomp = 1``: its weight is carried as
  a passive force, so the servos spend their force on the object, not on the hand.
"""

from __future__ import annotations

import mujoco
import numpy as np

__all__ = ["DAMP_RATIO", "TIP_FORCE_MAX", "TIP_STIFFNESS", "tune_servos"]

TIP_STIFFNESS = 500.0
"""Least Cartesian stiffness (N/m) a fingertip's servos give it at the rest posture."""
DAMP_RATIO = 1.0
"""Damping ratio of the servos (critical)."""
TIP_FORCE_MAX = 6.0
"""Fingertip force (N) a servo without its own force range is limited to, at its lever."""


def _levers(m: mujoco.MjModel, d: mujoco.MjData, tips: list[int]) -> tuple[np.ndarray, np.ndarray]:
    """Per joint: the largest axis-to-fingertip distance (m) and the actuated joints on that chain."""
    lever = np.zeros(m.njnt)
    chain = np.ones(m.njnt)
    actuated = set(int(m.actuator_trnid[a, 0]) for a in range(m.nu) if int(m.actuator_trntype[a]) == 0)
    for s in tips:
        b = int(m.site_bodyid[s])
        joints = []
        while b > 0:
            joints += [j for j in range(m.body_jntadr[b], m.body_jntadr[b] + m.body_jntnum[b]) if j >= 0]
            b = int(m.body_parentid[b])
        n = max(1, sum(j in actuated for j in joints))
        for j in joints:
            r = d.site_xpos[s] - d.xanchor[j]
            axis = d.xaxis[j]
            dist = (
                float(np.linalg.norm(r - (r @ axis) * axis))
                if int(m.jnt_type[j]) == int(mujoco.mjtJoint.mjJNT_HINGE)
                else 1.0
            )
            if dist > lever[j]:
                lever[j], chain[j] = dist, n
    return lever, chain


def tune_servos(spec: mujoco.MjSpec, tip_sites: tuple[str, ...], rest_q: np.ndarray | None = None) -> None:
    """Stiffen, damp, force-limit the hand's position servos and compensate its weight (module docstring).

    Args:
        spec: the scene's spec, holding the hand (and nothing else with actuators or joints yet).
        tip_sites: the hand's fingertip sites.
        rest_q: (nq,) the rest posture (``None``: ``qpos0``).
    """
    m = spec.compile()
    d = mujoco.MjData(m)
    if rest_q is not None:
        d.qpos[: len(rest_q)] = rest_q
    mujoco.mj_kinematics(m, d)
    lever, chain = _levers(m, d, [m.site(s).id for s in tip_sites])
    for a, act in enumerate(spec.actuators):
        is_position = (
            int(m.actuator_trntype[a]) == int(mujoco.mjtTrn.mjTRN_JOINT)
            and int(m.actuator_gaintype[a]) == int(mujoco.mjtGain.mjGAIN_FIXED)
            and int(m.actuator_biastype[a]) == int(mujoco.mjtBias.mjBIAS_AFFINE)
            and m.actuator_gainprm[a, 0] > 0
            and m.actuator_biasprm[a, 1] == -m.actuator_gainprm[a, 0]
        )
        if not is_position:
            continue
        j = int(m.actuator_trnid[a, 0])
        gear = float(m.actuator_gear[a, 0]) or 1.0
        big_l = max(lever[j], 1e-3)
        kp = max(float(m.actuator_gainprm[a, 0]), chain[j] * TIP_STIFFNESS * big_l**2 / gear**2)
        gain, bias = np.array(act.gainprm), np.array(act.biasprm)
        gain[0], bias[1], bias[2] = kp, -kp, DAMP_RATIO
        act.gainprm, act.biasprm = gain, bias
        limit = TIP_FORCE_MAX * big_l / abs(gear)
        if m.actuator_forcelimited[a]:
            limit = min(limit, float(np.max(np.abs(m.actuator_forcerange[a]))))
        act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.forcerange = [-limit, limit]
    for body in spec.worldbody.find_all(mujoco.mjtObj.mjOBJ_BODY):
        body.gravcomp = 1.0
