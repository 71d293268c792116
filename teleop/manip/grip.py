"""The grip strategy: the demonstrated fingertip path bent onto the real object's surface.

The retargeted fingertip targets (:class:`teleop.manip.demo.Demonstration`) place the hand's
fingertip *sites* where the human's were, but the hand's pads are not the human's (a robot's fingertip
sphere, a thicker or thinner finger) and the object keeps its real size when the hand is resized. So,
for each fingertip that performs the motion and at each control tick:

1. the demonstration's own gap ``g`` between the human pad (:data:`teleop.primitives.grips.PAD` × S
   from the site) and the object's surface is measured along the line from the object's centre to the
   human fingertip (rays on the object's geoms at its demonstrated pose);
2. the target of the fingertip's *pad centre* (:mod:`teleop.manip.pads`: the centre of curvature
   under the site, so that the contact normal passes through the object's centre) is put on the line
   from the (mapped) object centre to the retargeted fingertip, at the object's surface + the pad's
   radius + ``scale · g`` − press · w(g): the demonstrated gap is kept, and where the demonstration
   touches the object (``g`` ≤ 1 mm, w = 1, fading to 0 at 3 mm) the pad is aimed inside the surface,
   so that the position servos squeeze the object with a force set by their gains and bounded by
   their ``forcerange``. The press depths of the touching pads are balanced: non-negative least
   squares on the pads' servo forces (each pad's stiffness along its line from the fingertip's
   Cartesian compliance, :func:`compliance`) so that they carry the object's weight with no net
   push, scaled to a mean of :data:`PRESS` and capped at :data:`PRESS_MAX`;
3. far from the object (``g`` ≥ 25 mm; blended from 10 mm) the plain retargeted target is used.

The fingers that do not perform the motion follow their retargeted targets.
"""

from __future__ import annotations

import mujoco
import numpy as np
from scipy.optimize import nnls

from teleop.hands.sim_hand import SimHand
from teleop.manip.demo import Demonstration
from teleop.manip.objects import ObjectPlan
from teleop.primitives.base import minjerk
from teleop.primitives.grips import PAD

__all__ = [
    "GRIP_FORCE",
    "NEAR_MM",
    "PRESS",
    "PRESS_MAX",
    "compliance",
    "grip_targets",
    "surface_distance",
]

PRESS = 0.004
"""How far inside the object's surface a touching pad is aimed without a compliance model, metres."""
PRESS_MAX = 0.010
"""Deepest a touching pad is aimed inside the object's surface, metres."""
GRIP_FORCE = 1.0
"""Mean normal force per touching pad the grip aims at, N."""
NEAR_MM = (10.0, 25.0)
"""Demonstrated gaps (mm) over which the targets blend from the grip to the plain retargeted ones."""
_CONTACT_MM = (1.0, 3.0)
_FAR = 0.2


def _geom_world(
    plan: ObjectPlan, pos: np.ndarray, quat: np.ndarray
) -> list[tuple[np.ndarray, np.ndarray, np.ndarray, int]]:
    out = []
    rb = np.empty(9)
    mujoco.mju_quat2Mat(rb, quat)
    rb = rb.reshape(3, 3)
    for g in plan.geoms:
        if not g.collide:
            continue
        rg = np.empty(9)
        mujoco.mju_quat2Mat(rg, g.quat)
        mat = rb @ rg.reshape(3, 3)
        if g.mesh:  # the hex nut, as its inscribed cylinder
            size, typ = np.array([plan.radius, 0.004, 0.0]), int(mujoco.mjtGeom.mjGEOM_CYLINDER)
        else:
            size, typ = np.array([*g.size, *[0.0] * (3 - len(g.size))]), g.type
        out.append((pos + rb @ g.pos, mat.ravel(), size, typ))
    return out


def surface_distance(plan: ObjectPlan, pose: np.ndarray, directions: np.ndarray) -> np.ndarray:
    """Distance (m) from the object's reference point to its surface along unit ``directions`` (k, 3).

    Args:
        plan: the object.
        pose: (7,) the object's pose (position m, quaternion), palm frame.
        directions: (k, 3) unit vectors, palm frame.

    Returns:
        (k,) metres; 0 where a ray misses the object.
    """
    geoms = _geom_world(plan, pose[:3], pose[3:])
    out = np.zeros(len(directions))
    for i, d in enumerate(directions):
        start = pose[:3] + _FAR * d
        hits = [mujoco.mju_rayGeom(p, m, s, start, -d, t) for p, m, s, t in geoms]
        hits = [h for h in hits if h >= 0]
        out[i] = _FAR - min(hits) if hits else 0.0
    return out


def _unit(v: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.where(n > 0, n, 1.0)


def compliance(hand: SimHand, q: np.ndarray, sites: tuple[str, ...] | None = None) -> np.ndarray:
    """Each fingertip's Cartesian compliance under the position servos at posture ``q``: (n_tips, 3, 3) m/N.

    ``C = J K⁻¹ Jᵀ`` with ``J`` the site's position Jacobian (palm frame) and ``K`` the diagonal joint
    stiffness of the joint-driven position actuators (gain × gear²); a joint no actuator drives gets
    the median stiffness.
    """
    m = hand.model
    d = mujoco.MjData(m)
    d.qpos[:] = q
    mujoco.mj_kinematics(m, d)
    mujoco.mj_comPos(m, d)
    k = np.zeros(m.nv)
    for a in hand.actuator_ids:
        if int(m.actuator_trntype[a]) == int(mujoco.mjtTrn.mjTRN_JOINT):
            dof = int(m.jnt_dofadr[m.actuator_trnid[a, 0]])
            k[dof] += m.actuator_gainprm[a, 0] * m.actuator_gear[a, 0] ** 2
    k[k <= 0] = np.median(k[k > 0]) if np.any(k > 0) else 1.0
    r = d.xmat[m.body(hand.palm_body).id].reshape(3, 3)
    out = np.empty((len(hand.tip_sites), 3, 3))
    jac = np.empty((3, m.nv))
    for i, s in enumerate(hand.tip_sites if sites is None else sites):
        mujoco.mj_jacSite(m, d, jac, None, m.site(s).id)
        jp = r.T @ jac
        out[i] = (jp / k) @ jp.T
    return out


def _balance(dirs: np.ndarray, stiff: np.ndarray, load: np.ndarray, force: float) -> np.ndarray:
    """Pad depths (k,) m whose servo forces ``K·δ`` along ``−dirs`` (k, 3) carry ``load`` (3,) N.

    Least squares with ``δ ≥ 0``: ``Σ wᵢ dᵢ ≈ load`` and a mean normal force ``force`` per pad.
    """
    n = len(dirs)
    lam = 0.3
    a = np.vstack([dirs.T, lam * np.ones((1, n))])
    b = np.concatenate([load, [lam * force * n]])
    w, _ = nnls(a, b)
    return w / stiff


def grip_targets(
    demo: Demonstration,
    plan: ObjectPlan,
    radii: np.ndarray,
    t: np.ndarray,
    *,
    comp: np.ndarray | None = None,
    load: np.ndarray | None = None,
    force: float = GRIP_FORCE,
) -> tuple[np.ndarray, np.ndarray]:
    """The expert's fingertip targets at times ``t`` (n,) s and how much each follows the object.

    Args:
        demo, plan: the demonstration and its object.
        radii: (n_tips,) m, the pads' radii (:class:`teleop.manip.pads.Pad`).
        t: (n,) s.
        comp: (n_tips, 3, 3) m/N, the fingertips' compliance (:func:`compliance`); ``None``: every
            touching pad is aimed :data:`PRESS` inside.
        load: (3,) N, the force the pads are to carry (the object's weight, palm frame) or ``None``.
        force: mean normal force per touching pad, N.

    Returns:
        ``(targets, weights)``: (n, n_tips, 3) palm-frame metres, the targets of the pad centres, and
        (n, n_tips) in [0, 1], the weight of the grip in each target (0: the plain retargeted target,
        which the caller moves from the site to the pad centre at the current posture).
    """
    x = demo.tips(t)
    human, hobj, obj = demo.human_tips(t), demo.human_object(t), demo.object(t)
    pad_h = PAD * demo.human_size
    out = x.copy()
    active = np.flatnonzero(demo.active)
    n, na = len(t), len(active)
    gap = np.full((n, na), np.inf)
    rad = np.zeros((n, na))
    dirs = _unit(x[:, active] - obj[:, None, :3])
    for j, i in enumerate(active):
        dh = _unit(human[:, i] - hobj[:, :3])
        for k in range(n):
            r_h = surface_distance(plan, hobj[k], dh[k : k + 1])[0]
            gap[k, j] = (np.linalg.norm(human[k, i] - hobj[k, :3]) - r_h - pad_h) * 1e3  # mm
            if gap[k, j] < NEAR_MM[1]:
                rad[k, j] = surface_distance(plan, obj[k], dirs[k, j : j + 1])[0]
    w_c = 1.0 - minjerk((gap - _CONTACT_MM[0]) / (_CONTACT_MM[1] - _CONTACT_MM[0]))
    w_n = 1.0 - minjerk((gap - NEAR_MM[0]) / (NEAR_MM[1] - NEAR_MM[0]))
    g = np.zeros(3) if load is None else np.asarray(load, float)
    for k in range(n):
        touching = w_c[k] > 1e-3
        press = np.zeros(na)
        if comp is not None and touching.sum() >= 2:
            dk = dirs[k, touching]
            stiff = 1.0 / np.einsum("ki,kij,kj->k", dk, comp[active[touching]], dk)
            delta = _balance(dk, stiff, g, force)
            mean = float(delta.mean())
            press[touching] = np.minimum(delta * (PRESS / mean), PRESS_MAX) if mean > 0 else PRESS
        elif touching.any():
            press[touching] = PRESS
        for j, i in enumerate(active):
            if w_n[k, j] <= 0:
                continue
            rho = rad[k, j] + radii[i] + demo.scale * max(gap[k, j], 0.0) * 1e-3 - press[j] * w_c[k, j]
            out[k, i] = obj[k, :3] + dirs[k, j] * rho
    weights = np.zeros(x.shape[:2])
    weights[:, active] = np.clip(w_n, 0.0, 1.0)
    return out, weights
