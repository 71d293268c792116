"""The fingertip IK's quadratic program built and solved without mink's per-task assembly.

:class:`teleop.sim.ik.FingertipIK` asks mink, per control tick, for the velocity that minimises
``½ Δqᵀ H Δq + cᵀ Δq`` under box bounds on ``Δq``; this module builds the same ``H``, ``c`` and bounds
from the model's arrays and solves the QP exactly, for hands whose joints are all hinges or slides
(:func:`fast_path_gap` names what it does not cover; the IK then keeps mink).

The terms, as mink 1.x writes them (``tasks/task.py``, ``relative_frame_task.py``, ``posture_task.py``,
``solve_ik.py``, ``limits/``):

- Fingertip ``i`` (position cost ``w``, orientation cost 0, target orientation = the tip's current one,
  so that the SE(3) error is the position error with ``jlog = I``): mink's error is
  ``e_i = R_iᵀ (p_i − p*_i)`` and its Jacobian ``J_i = R_iᵀ J_rel`` (the position rows of the tip's body
  twist relative to the palm, in the tip frame ``R_i``). The cost weighs the three rows alike, so the
  rotation cancels from ``J_iᵀ J_i``, ``J_iᵀ e_i`` and ``‖e_i‖``: here both live in world axes,
  ``e_i = (x_i − x_palm) − R_palm p*_i`` and ``J_rel = J_tip − J_palm + [x_i − x_palm]× J^ω_palm``.
  Per dof ``k`` with axis ``a_k`` and anchor ``o_k`` this is ``s_ik · a_k × (x_i − o_k)`` for a hinge
  and ``s_ik · a_k`` for a slide, with ``s_ik = [k moves tip i] − [k moves the palm]`` (a dof that
  moves both moves the tip rigidly with the palm). A palm fixed in the world (mink's ``FrameTask``
  with a world target) is the case where no dof moves the palm.
- Their sum: ``H = w² Σ J_iᵀ J_i + (w_p² + damping + μ) I`` and ``c = w² Σ J_iᵀ e_i + w_p² (q − q_rest)``,
  with the posture task (cost ``w_p``, Jacobian ``I``), mink's global damping and the
  Levenberg–Marquardt term ``μ = λ_LM w² Σ ‖e_i‖²`` of the fingertip tasks.
- Bounds: ``gain (q_min − q) ≤ Δq ≤ gain (q_max − q)`` on limited joints (``ConfigurationLimit``,
  gain 0.95) and ``|Δq| ≤ v_max dt`` (``VelocityLimit``).

:func:`solve_box_qp` is a primal active-set method on the bounds: from the clipped unconstrained
minimiser it solves the face problem ``H_FF x_F = −(c + H x)_F`` on the free dofs, steps to the first
bound it meets or frees the bound with the most negative multiplier, and stops on a KKT point; on an
SPD ``H`` of some twenty dofs this takes a few iterations. The functions here are the numpy path; when
numba imports, :class:`FastFingertipQP` runs the same maths written as loops
(:mod:`teleop.sim._ik_kernels`, compiled by :func:`teleop.sim._ik_kernels.compiled`).
"""

from __future__ import annotations

import mujoco
import numpy as np
import qpsolvers

from teleop.sim import _ik_kernels as ik

__all__ = [
    "FAILED",
    "INFEASIBLE",
    "NONFINITE",
    "FastFingertipQP",
    "fast_path_gap",
    "ik_step",
    "qp_bounds",
    "qp_objective",
    "solve_box_qp",
    "tip_errors",
]

_HINGE = int(mujoco.mjtJoint.mjJNT_HINGE)
_SLIDE = int(mujoco.mjtJoint.mjJNT_SLIDE)
INFEASIBLE = -1
"""Status of :func:`solve_box_qp` when a lower bound exceeds its upper bound."""
FAILED = 0
"""Status of :func:`solve_box_qp` when the iteration budget ran out (or a face matrix was not SPD)."""
NONFINITE = -2
"""Status of :func:`ik_step` when the QP's solution is not finite."""
_BOUND = 1e20
"""Stand-in for an infinite bound when a QP goes to ``qpsolvers``."""


def fast_path_gap(model: mujoco.MjModel) -> str | None:
    """Why :class:`FastFingertipQP` does not cover ``model`` (a sentence), or None if it does."""
    kinds = {int(mujoco.mjtJoint.mjJNT_FREE): "free", int(mujoco.mjtJoint.mjJNT_BALL): "ball"}
    for j in range(model.njnt):
        t = int(model.jnt_type[j])
        if t not in (_HINGE, _SLIDE):
            name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) or f"#{j}"
            return (
                f"joint {name!r} is a {kinds.get(t, str(t))} joint (the compiled QP covers hinges and slides)"
            )
    if model.nv == 0:
        return "the model has no degrees of freedom"
    return None


# -- the numpy path ---------------------------------------------------------------------------------
def qp_objective(
    qpos: np.ndarray,
    site_xpos: np.ndarray,
    xpos: np.ndarray,
    xmat: np.ndarray,
    xanchor: np.ndarray,
    xaxis: np.ndarray,
    site_ids: np.ndarray,
    active: np.ndarray,
    targets: np.ndarray,
    root: int,
    dof_jnt: np.ndarray,
    hinge: np.ndarray,
    sign: np.ndarray,
    rest: np.ndarray,
    w_tip: float,
    w_post: float,
    lm_damping: float,
    damping: float,
) -> tuple[np.ndarray, np.ndarray]:
    """The QP's ``(H, c)`` (module docstring) at the kinematics in the data arrays.

    Args:
        qpos: (nv,) the configuration (hinge and slide joints: qpos and dof indices coincide).
        site_xpos, xpos, xmat, xanchor, xaxis: ``MjData`` arrays after ``mj_kinematics``.
        site_ids: (n_tips,) int64 fingertip site ids; ``active`` (n_tips,) bool those with a target.
        targets: (n_tips, 3) palm-frame targets, metres (rows of inactive tips are ignored).
        root: the palm body id.
        dof_jnt: (nv,) int64 joint of each dof; ``hinge`` (nv,) bool hinge (else slide).
        sign: (n_tips, nv) float64 ``s_ik`` of the module docstring.
        rest: (nv,) posture target; ``w_tip``, ``w_post`` the costs, ``lm_damping`` λ_LM, ``damping``
            mink's global damping.

    Returns:
        (nv, nv) H and (nv,) c, in the units of ``Δq`` (rad, m).
    """
    nv = qpos.shape[0]
    rot = xmat[root].reshape(3, 3)
    origin = xpos[root]
    anchor = xanchor[dof_jnt]
    axis = xaxis[dof_jnt]
    jtj = np.zeros((nv, nv))
    jte = np.zeros(nv)
    jac = np.empty((3, nv))
    err2 = 0.0
    for t in range(site_ids.shape[0]):
        if not active[t]:
            continue
        p = site_xpos[site_ids[t]]
        d = p - anchor
        s = sign[t]
        jac[0] = s * np.where(hinge, axis[:, 1] * d[:, 2] - axis[:, 2] * d[:, 1], axis[:, 0])
        jac[1] = s * np.where(hinge, axis[:, 2] * d[:, 0] - axis[:, 0] * d[:, 2], axis[:, 1])
        jac[2] = s * np.where(hinge, axis[:, 0] * d[:, 1] - axis[:, 1] * d[:, 0], axis[:, 2])
        e = p - origin - rot @ targets[t]
        jtj += jac.T @ jac
        jte += jac.T @ e
        err2 += e @ e
    w2, p2 = w_tip * w_tip, w_post * w_post
    h = w2 * jtj
    diag = p2 + damping + lm_damping * w2 * err2
    for k in range(nv):
        h[k, k] += diag
    c = w2 * jte + p2 * (qpos - rest)
    return h, c


def qp_bounds(
    qpos: np.ndarray, lower: np.ndarray, upper: np.ndarray, step: np.ndarray, gain: float
) -> tuple[np.ndarray, np.ndarray]:
    """Box bounds on ``Δq``: joint ranges (``lower``/``upper`` (nv,), ±inf where unlimited) approached
    with ``gain``, and ``|Δq| ≤ step`` ((nv,) v_max·dt, inf where unlimited). Returns (lb, ub)."""
    lb = np.maximum(gain * (lower - qpos), -step)
    ub = np.minimum(gain * (upper - qpos), step)
    return lb, ub


def solve_box_qp(
    h: np.ndarray, c: np.ndarray, lb: np.ndarray, ub: np.ndarray, max_iter: int
) -> tuple[np.ndarray, int]:
    """``argmin ½ xᵀ h x + cᵀ x`` subject to ``lb ≤ x ≤ ub``, by a primal active-set method.

    Args:
        h: (n, n) symmetric positive definite.
        c: (n,) linear term; ``lb``, ``ub`` (n,) bounds (±inf allowed).
        max_iter: budget of face solves after the first one.

    Returns:
        x (n,) and the status: the number of linear solves (> 0) at a KKT point, :data:`INFEASIBLE`
        if some ``lb > ub``, :data:`FAILED` if the budget ran out.
    """
    n = c.shape[0]
    if np.any(lb > ub):
        return np.zeros(n), INFEASIBLE
    x = np.linalg.solve(h, -c)
    low, high = x < lb, x > ub
    if not (np.any(low) or np.any(high)):
        return x, 1
    # state: 0 free, -1 at its lower bound, +1 at its upper bound, 2 fixed (lb == ub)
    state = np.where(low, -1, np.where(high, 1, 0))
    state = np.where(lb == ub, 2, state)
    x = np.minimum(np.maximum(x, lb), ub)
    scale = np.abs(c).max() + np.abs(h).max() * max(np.abs(x).max(), 1e-300)
    tol = 1e-12 * scale
    for it in range(max_iter):
        free = np.flatnonzero(state == 0)
        bound = np.flatnonzero(state != 0)
        y = x.copy()
        if free.shape[0] > 0:
            rhs = -(c[free] + h[free][:, bound] @ x[bound])
            y[free] = np.linalg.solve(h[free][:, free], rhs)
        step = y - x
        ratio = np.full(n, np.inf)
        out_low = (state == 0) & (y < lb)
        out_high = (state == 0) & (y > ub)
        ratio[out_low] = (lb[out_low] - x[out_low]) / step[out_low]
        ratio[out_high] = (ub[out_high] - x[out_high]) / step[out_high]
        k = int(np.argmin(ratio))
        if ratio[k] < 1.0:  # a bound blocks the step: take it up to there and hold that bound
            x = np.minimum(np.maximum(x + max(ratio[k], 0.0) * step, lb), ub)
            if out_low[k]:
                x[k], state[k] = lb[k], -1
            else:
                x[k], state[k] = ub[k], 1
            continue
        x = y
        g = h @ x + c
        mult = np.where(state == -1, g, np.where(state == 1, -g, np.inf))
        k = int(np.argmin(mult))
        if mult[k] >= -tol:
            return x, it + 2
        state[k] = 0
    return x, FAILED


def ik_step(
    qpos: np.ndarray,
    site_xpos: np.ndarray,
    xpos: np.ndarray,
    xmat: np.ndarray,
    xanchor: np.ndarray,
    xaxis: np.ndarray,
    site_ids: np.ndarray,
    active: np.ndarray,
    targets: np.ndarray,
    root: int,
    dof_jnt: np.ndarray,
    hinge: np.ndarray,
    sign: np.ndarray,
    rest: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    step: np.ndarray,
    costs: np.ndarray,
    max_iter: int,
    apply: bool,
) -> tuple[np.ndarray, int, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """One tick's QP, built and solved: :func:`qp_objective`, :func:`qp_bounds`, :func:`solve_box_qp`.

    ``costs`` is (5,) ``(w_tip, w_post, lm_damping, damping, limit gain)``; the other arguments are
    those of the three functions. With ``apply``, a solution is added to ``qpos`` (hinges and slides:
    the integration of ``Δq/dt`` over ``dt``). Returns ``(Δq, status, H, c, lb, ub)``, the status
    :data:`NONFINITE` (``qpos`` untouched) for a non-finite ``Δq``.
    """
    h, c = qp_objective(
        qpos, site_xpos, xpos, xmat, xanchor, xaxis, site_ids, active, targets, root, dof_jnt, hinge,
        sign, rest, costs[0], costs[1], costs[2], costs[3],
    )  # fmt: skip
    lb, ub = qp_bounds(qpos, lower, upper, step, costs[4])
    dq, status = solve_box_qp(h, c, lb, ub, max_iter)
    if status > 0 and not np.isfinite(dq).all():
        status = NONFINITE
    elif status > 0 and apply:
        qpos += dq
    return dq, status, h, c, lb, ub


def tip_errors(
    site_xpos: np.ndarray,
    xpos: np.ndarray,
    xmat: np.ndarray,
    site_ids: np.ndarray,
    root: int,
    targets: np.ndarray,
    active: np.ndarray,
) -> np.ndarray:
    """(n_tips,) distance in metres of each tip from its palm-frame target (0 where not ``active``)."""
    rot = xmat[root].reshape(3, 3)
    out = np.zeros(site_ids.shape[0])
    for t in range(site_ids.shape[0]):
        if active[t]:
            d = (site_xpos[site_ids[t]] - xpos[root]) @ rot - targets[t]
            out[t] = np.sqrt(d @ d)
    return out


class FastFingertipQP:
    """The model-derived tables of the QP for one hand, tips and palm; one solve per :meth:`step`.

    Args:
        model: a model that :func:`fast_path_gap` covers.
        site_ids: (n_tips,) fingertip site ids; ``root`` the palm body id.
        position_cost, posture_cost, lm_damping: as :class:`teleop.sim.ik.FingertipIK`'s.
        damping: mink's global damping (``solve_ik``'s ``damping``).
        limit_gain: ``mink.ConfigurationLimit``'s gain.
        velocity_limit: rad/s (m/s) on every dof, or None.
        dt: control period, s.
        max_iter: active-set budget per solve.
        compiled: run the numba kernels when numba imports (else, or with False, the numpy path).
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        site_ids: np.ndarray,
        root: int,
        *,
        position_cost: float,
        posture_cost: float,
        lm_damping: float,
        damping: float,
        limit_gain: float,
        velocity_limit: float | None,
        dt: float,
        max_iter: int = 100,
        compiled: bool = True,
    ) -> None:
        nv = model.nv
        self.site_ids = np.ascontiguousarray(site_ids, dtype=np.int64)
        self.root = int(root)
        self.dof_jnt = np.ascontiguousarray(model.dof_jntid, dtype=np.int64)
        self.hinge = np.asarray(model.jnt_type[self.dof_jnt] == _HINGE)
        limited = model.jnt_limited[self.dof_jnt].astype(bool)
        rng = model.jnt_range[self.dof_jnt]
        self.lower = np.where(limited, rng[:, 0], -np.inf)
        self.upper = np.where(limited, rng[:, 1], np.inf)
        self.step_bound = np.full(nv, np.inf if velocity_limit is None else velocity_limit * dt)
        moves_root = self._moves(model, self.root)
        self.sign = np.array(
            [self._moves(model, int(model.site_bodyid[s])) - moves_root for s in self.site_ids]
        ).reshape(len(self.site_ids), nv)
        self.costs = np.array([position_cost, posture_cost, lm_damping, damping, limit_gain], dtype=float)
        self.max_iter = int(max_iter)
        self.dt = float(dt)
        self._data: mujoco.MjData | None = None
        self._views: tuple[np.ndarray, ...] = ()
        k = ik.compiled() if compiled else None
        self._step = ik_step if k is None else k.ik_step
        self._step_into = None if k is None else k.ik_step_into
        self._out = (np.empty((nv, nv)), np.empty(nv), np.empty(nv), np.empty(nv), np.empty(nv))
        self._errors = tip_errors if k is None else k.tip_errors
        self.compiled = k is not None

    @staticmethod
    def _moves(model: mujoco.MjModel, body: int) -> np.ndarray:
        """(nv,) 1.0 for the dofs on ``body`` or above it."""
        out = np.zeros(model.nv)
        while body > 0:
            adr, num = int(model.body_dofadr[body]), int(model.body_dofnum[body])
            out[adr : adr + num] = 1.0
            body = int(model.body_parentid[body])
        return out

    def _arrays(self, data: mujoco.MjData) -> tuple[np.ndarray, ...]:
        """``data``'s qpos, site_xpos, xpos, xmat, xanchor, xaxis (views, kept for the same data)."""
        if data is not self._data:
            self._data = data
            self._views = (data.qpos, data.site_xpos, data.xpos, data.xmat, data.xanchor, data.xaxis)
        return self._views

    def step(
        self,
        data: mujoco.MjData,
        targets: np.ndarray,
        active: np.ndarray,
        rest: np.ndarray,
        apply: bool = False,
    ) -> tuple[np.ndarray, int, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The QP at ``data`` (after ``mj_kinematics``): see :func:`ik_step`, whose result it returns.

        Args:
            data: the IK's data (its ``qpos``, site, body and joint frames).
            targets: (n_tips, 3) palm-frame metres; ``active`` (n_tips,) bool; ``rest`` (nv,) posture.
            apply: add the solution to ``data.qpos`` (the caller then runs the kinematics).
        """
        if not (targets.flags.c_contiguous and targets.flags.writeable):  # the compiled signature
            targets = np.array(targets, order="C")
        return self._step(
            *self._arrays(data), self.site_ids, active, targets, self.root, self.dof_jnt, self.hinge,
            self.sign, rest, self.lower, self.upper, self.step_bound, self.costs, self.max_iter, apply,
        )  # fmt: skip

    def errors(self, data: mujoco.MjData, targets: np.ndarray, active: np.ndarray) -> np.ndarray:
        """(n_tips,) metres: see :func:`tip_errors`."""
        if not (targets.flags.c_contiguous and targets.flags.writeable):
            targets = np.array(targets, order="C")
        _, site_xpos, xpos, xmat, _, _ = self._arrays(data)
        return self._errors(site_xpos, xpos, xmat, self.site_ids, self.root, targets, active)

    def advance(
        self, data: mujoco.MjData, targets: np.ndarray, active: np.ndarray, rest: np.ndarray, solver: str
    ) -> str:
        """Solve the tick's QP and add its ``Δq`` to ``data.qpos``; returns "" or, with ``qpos``
        untouched, why there is no step (for the caller's warning). The caller runs the kinematics.

        A QP whose active-set budget ran out goes, unchanged, to the qpsolvers ``solver``.
        """
        try:
            if self._step_into is None:
                dq, status, h, c, lb, ub = self.step(data, targets, active, rest, apply=True)
            else:  # the compiled step into this solver's arrays (H, c, lb, ub, Δq)
                if not (targets.flags.c_contiguous and targets.flags.writeable):
                    targets = np.array(targets, order="C")
                h, c, lb, ub, dq = self._out
                status = self._step_into(
                    *self._arrays(data), self.site_ids, active, targets, self.root, self.dof_jnt, self.hinge,
                    self.sign, rest, self.lower, self.upper, self.step_bound, self.costs, self.max_iter, True,
                    h, c, lb, ub, dq,
                )  # fmt: skip
        except np.linalg.LinAlgError:  # the numpy path on a singular matrix (non-finite data)
            return "the QP's matrix is singular"
        if status > 0:
            return ""
        if status == INFEASIBLE:
            return "the QP has no solution (a joint's range and speed bounds exclude each other)"
        if status == FAILED:
            dq = qpsolvers.solve_qp(
                h, c, lb=np.maximum(lb, -_BOUND), ub=np.minimum(ub, _BOUND), solver=solver
            )
            if dq is None:
                return f"the QP solver {solver!r} found no solution"
            if np.isfinite(dq).all():
                self._arrays(data)[0][:] += dq
                return ""
        return "the QP returned a non-finite velocity"
