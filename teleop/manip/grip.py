"""The grip strategy: where each pad goes relative to the object, and how hard it presses.

The retargeted fingertip targets (:class:`teleop.manip.demo.Demonstration`) place the hand's
fingertip *sites* where the human's were, but the hand's pads are not the human's and the object
keeps its real size when the hand is resized. :func:`grip_plan` turns the demonstration into, per
control tick and per fingertip that performs the motion, a target *relative to the object*:

1. **Direction.** ``u``: the unit vector from the demonstrated object centre to the retargeted
   fingertip (palm frame). For a free object held by the thumb against other fingers, the
   directions are made to oppose (force closure without relying on friction): the opposition axis
   ``a = unit(u_thumb − mean(u_fingers))`` becomes the thumb's direction and each finger's direction
   loses the mean of the fingers' components across ``a`` (the fingers keep their spread around
   ``−a``, their mean lies on it).
2. **Distance.** ``ρ``: the object's surface along ``u`` (a ray on its geoms at the demonstrated
   pose) + the pad's radius (:mod:`teleop.manip.pads`: the pad's *centre of curvature* is placed, so
   that the contact normal runs through the object's centre) + the demonstration's own gap ``g``
   between the human pad and the object, × scale: a pad that touched the object in the
   demonstration is placed *on* its surface.
3. **Press.** A touching pad (``g`` ≤ 1 mm, weight fading to 0 at 3 mm) pushes the object along
   ``−u`` with a force ``F`` (N), commanded as a joint-torque offset of the position servos
   (:class:`teleop.manip.expert.GripExpert`: ``Δctrl = K⁻¹ Jᵀ F``): in contact the pad stands at
   the surface and presses with ``F`` whatever its Cartesian compliance, so a soft direction of the
   finger does not turn the push sideways. For a free object the pads' forces are balanced (least
   squares with ``F ≥ 0``) so that they carry the object's weight with no net push, at a mean of
   :data:`GRIP_FORCE`; a jointed object's fixture takes any net push. A free object's pads that touch
   it at the grasp keep touching and pressing until the release (``hold``): the demonstrated human
   pads part from the bead by a few millimetres while it rolls, and a pad that stopped pressing there
   let the bead fall (index roll: 1 success of 2 hands' free motions more). On the dial, a pad that
   presses alone (the other lifted to re-grip) only keeps its place (``lone_press=False``): with no
   opposing pad, the tangential part of its push turned the dial (robot hand: the index took it from
   20° to 64° while the thumb re-gripped, the returning thumb pushed it back; shape 0.36 against
   0.51 without the lone press). The pencil's slide needs that press (its pad pushes it along).
4. **Blend.** Far from the object (``g`` ≥ 25 mm; blended from 10 mm) the plain retargeted target is
   used (``near`` weight 0).

The fingers that do not perform the motion follow their retargeted targets. The anchor of the
targets (where "the object" is at run time) is the expert's business.
"""

from __future__ import annotations

from dataclasses import dataclass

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
    "GripPlan",
    "balance_forces",
    "compliance",
    "grip_plan",
    "oppose",
    "surface_distance",
]

GRIP_FORCE = 0.75
"""Mean normal force per touching pad the grip aims at, N."""
LIFT = 0.004
"""How far a re-gripping pad is lifted off the object's surface, metres."""
SLIP_SPEED = 0.02
"""Demonstrated speed (m/s) of a pad across the object's surface from which it is lifted."""
LIFT_HOLD_S = 0.05
"""Seconds a lift starts before and ends after the demonstrated slide."""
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


def balance_forces(dirs: np.ndarray, load: np.ndarray, force: float) -> np.ndarray:
    """Pad forces (k,) N along ``−dirs`` (k, 3) that carry ``load`` (3,) N with a mean of ``force``.

    Non-negative least squares on ``Σ Fᵢ (−dᵢ) ≈ −load`` and ``mean(F) ≈ force``.
    """
    n = len(dirs)
    lam = 0.3
    a = np.vstack([-dirs.T, lam * np.ones((1, n))])
    b = np.concatenate([-np.asarray(load, float), [lam * force * n]])
    f, _ = nnls(a, b)
    return f


def oppose(dirs: np.ndarray, amount: float = 1.0) -> np.ndarray:
    """Directions (k, 3) with the first (the thumb) opposing the mean of the others (module docstring).

    ``amount`` in [0, 1] blends each direction from the demonstrated one (0) to the opposed one (1).
    """
    if len(dirs) < 2 or amount <= 0:
        return dirs
    others = dirs[1:]
    a = _unit(dirs[0] - others.mean(axis=0))
    perp = others - np.outer(others @ a, a)
    out = np.empty_like(dirs)
    out[0] = a
    out[1:] = _unit(others - perp.mean(axis=0))
    # a finger whose direction turned towards the thumb's side is put on the opposition axis
    out[1:][out[1:] @ a > -0.2] = -a
    return out if amount >= 1 else _unit(dirs + amount * (out - dirs))


@dataclass(frozen=True)
class GripPlan:
    """The grip of each control tick, relative to the object (module docstring).

    Attributes:
        dirs: (n, n_tips, 3) unit, palm frame: from the object's centre towards the pad.
        rho: (n, n_tips) m: distance of the pad's centre of curvature from the object's centre.
        near: (n, n_tips) in [0, 1]: weight of the grip target against the plain retargeted one.
        force: (n, n_tips) N: the normal force a pad presses the object with.
    """

    dirs: np.ndarray
    rho: np.ndarray
    near: np.ndarray
    force: np.ndarray


def grip_plan(
    demo: Demonstration,
    plan: ObjectPlan,
    radii: np.ndarray,
    t: np.ndarray,
    *,
    load: np.ndarray | None = None,
    force: float = GRIP_FORCE,
    lift_off: bool = False,
    opposition: float = 1.0,
    hold: bool = False,
    lone_press: bool = True,
) -> GripPlan:
    """The grip at times ``t`` (n,) s (module docstring).

    Args:
        demo, plan: the demonstration and its object.
        radii: (n_tips,) m, the pads' radii (:class:`teleop.manip.pads.Pad`).
        t: (n,) s.
        load: (3,) N, the force the pads are to carry (a free object's weight, palm frame) or ``None``.
        force: mean normal force per touching pad, N.
        lift_off: lift a pad off the object (by :data:`LIFT`, no press) where it slides over the object
            in the demonstration (:func:`_lift`), as a finger re-gripping a dial or a pencil does.
        opposition: how far the directions of a free object's thumb grip are turned onto the
            opposition axis (:func:`oppose`): 1 fully, 0 the demonstrated directions.
        hold: keep the pads that touch the object at the grasp (``demo.t_grip``) on its surface and
            pressing until ``demo.t_release`` (module docstring, step 3; used for free objects).
        lone_press: ``False``: a pad that is the only one of the motion's pads pressing (the others
            lifted or away) keeps its place on the surface without pressing (module docstring, step 3).
    """
    x = demo.tips(t)
    human, hobj, obj = demo.human_tips(t), demo.human_object(t), demo.object(t)
    pad_h = PAD * demo.human_size
    active = np.flatnonzero(demo.active)
    n, na, nt = len(t), len(active), x.shape[1]
    gap = np.full((n, na), np.inf)
    dirs = np.zeros((n, nt, 3))
    dirs[:, active] = _unit(x[:, active] - obj[:, None, :3])
    for j, i in enumerate(active):
        dh = _unit(human[:, i] - hobj[:, :3])
        for k in range(n):
            r_h = surface_distance(plan, hobj[k], dh[k : k + 1])[0]
            gap[k, j] = (np.linalg.norm(human[k, i] - hobj[k, :3]) - r_h - pad_h) * 1e3  # mm
    if hold:
        k_grip = int(np.argmin(np.abs(t - demo.t_grip)))
        held = gap[k_grip] <= _CONTACT_MM[0]
        window = (t >= demo.t_grip - 1e-9) & (t <= demo.t_release + 1e-9)
        gap[np.ix_(window, held)] = np.minimum(gap[np.ix_(window, held)], 0.0)
    w_c = 1.0 - minjerk((gap - _CONTACT_MM[0]) / (_CONTACT_MM[1] - _CONTACT_MM[0]))
    w_n = 1.0 - minjerk((gap - NEAR_MM[0]) / (NEAR_MM[1] - NEAR_MM[0]))
    g = np.zeros(3) if load is None else np.asarray(load, float)
    free = plan.kind == "free"
    thumb_first = bool(demo.active[0])
    rho = np.zeros((n, nt))
    f_out = np.zeros((n, nt))
    for k in range(n):
        touching = w_c[k] > 1e-3
        idx = active[touching]
        if free and thumb_first and touching[0] and touching.sum() >= 2:
            dirs[k, idx] = oppose(dirs[k, idx], opposition)
        if free and touching.sum() >= 2:
            f_out[k, idx] = balance_forces(dirs[k, idx], g, force) * w_c[k, touching]
        else:
            f_out[k, idx] = force * w_c[k, touching]
        for j, i in enumerate(active):
            if w_n[k, j] <= 0:
                continue
            r_s = surface_distance(plan, obj[k], dirs[k, i : i + 1])[0]
            rho[k, i] = r_s + radii[i] + demo.scale * max(gap[k, j], 0.0) * 1e-3
    if lift_off and n > 2:
        lift = _lift(human[:, active], hobj, t)
        rho[:, active] += LIFT * lift
        f_out[:, active] *= 1.0 - lift
    if not lone_press:
        f_out[(f_out[:, active] > 0).sum(axis=1) == 1] = 0.0
    near = np.zeros((n, nt))
    near[:, active] = np.clip(w_n, 0.0, 1.0)
    return GripPlan(dirs, rho, near, f_out)


def _lift(tips: np.ndarray, obj: np.ndarray, t: np.ndarray) -> np.ndarray:
    """(n, k) in [0, 1]: how far each pad is lifted for sliding over the object in the demonstration.

    The *human* pad's demonstrated position in the demonstrated object's frame (the intent of the
    demonstration: a retargeted fingertip can slide over the object where the human's rolled with it,
    and lifting it then left the robot hand's dial untouched while it was to turn); its speed across
    the line to the object's centre above :data:`SLIP_SPEED` lifts it fully (from half that speed),
    and the lift is held for :data:`LIFT_HOLD_S` on either side, so the pad leaves before it slides
    and lands after.
    """
    n = tips.shape[0]
    local = np.empty_like(tips)
    for j in range(n):
        r = np.empty(9)
        mujoco.mju_quat2Mat(r, obj[j, 3:])
        local[j] = (tips[j] - obj[j, :3]) @ r.reshape(3, 3)
    v = np.gradient(local, t, axis=0)
    u = _unit(local)
    v -= np.sum(v * u, axis=2, keepdims=True) * u
    speed = np.linalg.norm(v, axis=2)
    lift = np.clip(2.0 * speed / SLIP_SPEED - 1.0, 0.0, 1.0)
    hold = max(1, round(LIFT_HOLD_S / max(float(np.median(np.diff(t))), 1e-9)))
    out = lift.copy()
    for s in range(1, hold + 1):
        out[s:] = np.maximum(out[s:], lift[:-s])
        out[:-s] = np.maximum(out[:-s], lift[s:])
    return out
