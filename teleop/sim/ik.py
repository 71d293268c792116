"""Fingertip inverse kinematics: mink's task QP for fingertip positions relative to the palm.

:class:`FingertipIK` solves differential IK on any MuJoCo hand that has fingertip sites and a palm
body: one ``mink.RelativeFrameTask`` per fingertip site with respect to the palm frame (position only),
a light ``mink.PostureTask`` towards the rest posture that settles the redundant joints, joint-range
limits (``mink.ConfigurationLimit``) and joint-speed limits (``mink.VelocityLimit``): one quadratic
program per control tick.

Targets are palm-frame positions (metres), so the palm may move in the world. A position-only target
is written into mink's SE(3) task with the fingertip's *current* orientation relative to the palm; the
task error is then exactly the position error (rotated into the fingertip frame) and the orientation
rows, which carry zero cost, never distort it.

Two backends solve this QP. ``"mink"`` builds it task by task with mink and solves it with ``daqp``.
``"fast"`` (the default) builds the same cost matrix, linear term and bounds from the model's arrays
(:mod:`teleop.sim._ik_fast`: position Jacobians of the hinges and slides, the posture rows, mink's
Levenberg–Marquardt term and global damping, the joint-range and joint-speed bounds on the velocity)
and solves it exactly with an active-set method on the bounds, compiled with numba when it imports;
its velocity equals mink's to rounding (~1e-13 relative, where ``daqp`` runs at tight tolerances: at its
default 1e-6 primal tolerance ``daqp`` leaves a bound violated by up to 1e-6 rad). A model with a ball
or free joint keeps mink (logged at INFO; :attr:`FingertipIK.backend` says which one runs).

:meth:`FingertipIK.step` is one control tick (solve + integrate over ``dt``: the 100 Hz real-time use);
:meth:`FingertipIK.solve` iterates ticks to convergence. Neither returns NaN: a failed QP or a
non-finite velocity keeps the previous ``q`` and is reported as not converged, with a logged warning.

The checks of the tip sites, palm body, configurations and targets, and the default rest posture, are in
:mod:`teleop.sim.ik_inputs`.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping, Sequence
from typing import NamedTuple

import mink
import mujoco
import numpy as np
import numpy.typing as npt
import qpsolvers

from him._validation import check_positive, format_choices
from him.errors import InvalidInputError
from him.joints import TIP_SITES
from teleop.sim import _ik_fast
from teleop.sim.ik_inputs import (
    LIMITED_TYPES,
    check_q,
    check_root,
    check_targets,
    check_tip_sites,
    default_rest,
)
from teleop.sim.validation import as_float_array, as_mj_model, check_count

__all__ = ["FingertipIK", "IKResult", "load_compiled_ik"]

logger = logging.getLogger(__name__)

_BACKENDS = ("fast", "mink")
_DAMPING = 1e-12
"""Global damping of the QP's diagonal: ``mink.solve_ik``'s default, given to both backends."""


def _fixed_in_world(model: mujoco.MjModel, body: int) -> bool:
    """True if nothing moves ``body`` relative to the world: no joint on it or above it, no mocap."""
    while body > 0:
        if model.body_jntnum[body] > 0 or model.body_mocapid[body] >= 0:
            return False
        body = int(model.body_parentid[body])
    return True


class IKResult(NamedTuple):
    """Outcome of one IK step or solve.

    Attributes:
        q: (nq,) float64, the configuration after the step(s), ``model.qpos`` layout (radians).
        error: (n_tips,) float64, metres: distance of each fingertip from its target after the step(s);
            0 for a tip that had no target.
        iterations: number of QP steps taken.
        converged: every targeted tip is within ``tol`` of its target (and no QP step failed).
    """

    q: np.ndarray
    error: np.ndarray
    iterations: int
    converged: bool

    @property
    def max_error(self) -> float:
        """Largest fingertip error in metres."""
        return float(self.error.max(initial=0.0))


def load_compiled_ik() -> bool:
    """Load the fast backend's compiled kernels now rather than at the first :class:`FingertipIK`.

    A real-time loop calls it before its stream starts, so that its first control tick does not wait
    for numba (about a second). Returns True when numba compiled them (False: the numpy path runs).
    """
    return _ik_fast.ik.compiled() is not None


class FingertipIK:
    """Differential IK that places fingertip sites at palm-frame positions.

    Args:
        model: any MuJoCo hand model (``mujoco.MjModel.from_xml_path(...)``), or a
            :class:`teleop.HandModel`, whose ``model`` is then used.
        tip_sites: names of the fingertip sites to control (a sequence of names, not one string);
            targets are given in this order.
        root: name of the palm body whose frame the targets are expressed in.
        dt: control period in seconds (one :meth:`step` integrates the velocity over ``dt``).
        position_cost: weight of the fingertip tasks per metre.
        posture_cost: weight of the rest-posture task per radian; small, so that it only settles the
            redundant directions (a ratio 1e-3 to ``position_cost`` biases tips by ~0.02 mm).
        velocity_limit: joint-speed limit in rad/s (m/s for slide joints) applied to every 1-dof joint;
            ``None`` disables it. It bounds each step (a trust region far from the target).
        lm_damping: Levenberg–Marquardt damping of the fingertip tasks (acts on infeasible targets).
        solver: a QP solver name known to qpsolvers (``"daqp"``).
        max_iters: default iteration budget of :meth:`solve`, a positive integer.
        tol: default convergence tolerance in metres per fingertip.
        rest_q: (nq,) posture of the posture task and of :meth:`reset` without argument; default the
            keyframe ``"rest"`` if the model has one, else ``model.qpos0`` clipped to the joint ranges.
        backend: ``"fast"`` (the model's arrays and an exact active-set solve, module docstring) or
            ``"mink"`` (mink's tasks and ``solver``). ``"fast"`` falls back to ``"mink"`` for a model
            with a ball or free joint; ``solver`` also solves the rare QP whose active-set iterations
            run out.

    Attributes:
        backend: the backend in use, ``"fast"`` or ``"mink"``.

    Raises:
        InvalidInputError: a ``model`` that is not a MuJoCo model, unknown site, body, solver or
            backend (the message lists the valid ones), a non-positive or non-finite ``dt``, cost,
            limit or ``tol``, a negative ``lm_damping``, a ``max_iters`` that is not a positive integer,
            or a bad ``rest_q``.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        tip_sites: Sequence[str] = TIP_SITES,
        root: str = "hand_root",
        *,
        dt: float = 0.01,
        position_cost: float = 1.0,
        posture_cost: float = 1e-3,
        velocity_limit: float | None = 10.0,
        lm_damping: float = 1.0,
        solver: str = "daqp",
        max_iters: int = 200,
        tol: float = 1e-4,
        rest_q: npt.ArrayLike | None = None,
        backend: str = "fast",
    ) -> None:
        self.model = model = as_mj_model(model)
        self.tip_sites = check_tip_sites(model, tip_sites)
        check_root(model, root)
        if solver not in qpsolvers.available_solvers:
            raise InvalidInputError(
                f"unknown QP solver {solver!r}; available: {format_choices(qpsolvers.available_solvers)}"
            )
        if backend not in _BACKENDS:
            raise InvalidInputError(
                f"unknown IK backend {backend!r}; expected one of: {format_choices(_BACKENDS)}"
            )
        self.root = root
        self.solver = solver
        self.dt = check_positive(dt, "dt")
        self.position_cost = check_positive(position_cost, "position_cost")
        self.posture_cost = check_positive(posture_cost, "posture_cost")
        self.velocity_limit = (
            None if velocity_limit is None else check_positive(velocity_limit, "velocity_limit")
        )
        damping = as_float_array(lm_damping, "lm_damping")
        if damping.shape != () or not (np.isfinite(damping) and damping >= 0):
            raise InvalidInputError(f"lm_damping must be a finite number >= 0, got {lm_damping!r}")
        lm_damping = float(damping)
        self.max_iters = check_count(max_iters, "max_iters")
        self.tol = check_positive(tol, "tol")

        self._site_ids = np.array([model.site(s).id for s in self.tip_sites])
        self._root_id = model.body(root).id
        self.rest_q = default_rest(model) if rest_q is None else check_q(rest_q, model.nq, "rest_q")
        self.configuration = mink.Configuration(model, self.rest_q)
        # A palm fixed in the world (no joint or mocap above it) lets each target be set in the world
        # frame once, which saves the palm's Jacobian in every task; a moving palm needs relative tasks.
        self._fixed_root = _fixed_in_world(model, self._root_id)
        self.tasks: list[mink.FrameTask] | list[mink.RelativeFrameTask] = [
            mink.FrameTask(
                s, "site", position_cost=self.position_cost, orientation_cost=0.0, lm_damping=lm_damping
            )
            if self._fixed_root
            else mink.RelativeFrameTask(
                s,
                "site",
                root,
                "body",
                position_cost=self.position_cost,
                orientation_cost=0.0,
                lm_damping=lm_damping,
            )
            for s in self.tip_sites
        ]
        self.posture_task = mink.PostureTask(model, cost=self.posture_cost)
        self.posture_task.set_target(self.rest_q)
        self.limits: list[mink.Limit] = [mink.ConfigurationLimit(model)]
        if self.velocity_limit is not None:
            joints = [
                model.joint(j).name for j in range(model.njnt) if int(model.jnt_type[j]) in LIMITED_TYPES
            ]
            self.limits.append(mink.VelocityLimit(model, dict.fromkeys(joints, self.velocity_limit)))
        self._fast: _ik_fast.FastFingertipQP | None = None
        gap = _ik_fast.fast_path_gap(model) if backend == "fast" else None
        if gap is not None:
            logger.info("IK: %s; the mink backend builds and solves the QP", gap)
        elif backend == "fast":
            self._fast = _ik_fast.FastFingertipQP(
                model,
                self._site_ids,
                self._root_id,
                position_cost=self.position_cost,
                posture_cost=self.posture_cost,
                lm_damping=lm_damping,
                damping=_DAMPING,
                limit_gain=self.limits[0].gain,
                velocity_limit=self.velocity_limit,
                dt=self.dt,
            )
        self.backend = "mink" if self._fast is None else "fast"
        self._all_tips = np.ones(len(self.tip_sites), dtype=bool)

    # -- state -------------------------------------------------------------------------------------
    @property
    def q(self) -> np.ndarray:
        """Current configuration, (nq,) copy."""
        return self.configuration.data.qpos.copy()

    def reset(self, q: npt.ArrayLike | None = None) -> None:
        """Set the configuration to ``q`` ((nq,), default the rest posture)."""
        self.configuration.update(self.rest_q if q is None else check_q(q, self.model.nq, "q"))

    def set_rest(self, q: npt.ArrayLike) -> None:
        """Change the posture the posture task pulls towards, (nq,) radians."""
        self.rest_q = check_q(q, self.model.nq, "rest_q")
        self.posture_task.set_target(self.rest_q)

    def tip_positions(self) -> np.ndarray:
        """Fingertip positions in the palm frame at the current configuration, (n_tips, 3) metres."""
        d = self.configuration.data
        r = d.xmat[self._root_id].reshape(3, 3)
        return (d.site_xpos[self._site_ids] - d.xpos[self._root_id]) @ r

    # -- IK ----------------------------------------------------------------------------------------
    def _set_targets(self, targets: np.ndarray, active: np.ndarray) -> list[mink.Task]:
        # The orientation costs nothing, so each target keeps its tip's current orientation.
        d = self.configuration.data
        r_root = d.xmat[self._root_id].reshape(3, 3)
        r_tip = d.site_xmat[self._site_ids].reshape(-1, 3, 3)
        tasks: list[mink.Task] = []
        for i in np.flatnonzero(active).tolist():
            pose = np.empty(7)
            task = self.tasks[i]
            if self._fixed_root:
                mujoco.mju_mat2Quat(pose[:4], r_tip[i].ravel())
                pose[4:] = d.xpos[self._root_id] + r_root @ targets[i]
                task.transform_target_to_world = mink.SE3(wxyz_xyz=pose)  # type: ignore[union-attr]
            else:
                mujoco.mju_mat2Quat(pose[:4], (r_root.T @ r_tip[i]).ravel())
                pose[4:] = targets[i]
                task.transform_target_to_root = mink.SE3(wxyz_xyz=pose)  # type: ignore[union-attr]
            tasks.append(task)
        tasks.append(self.posture_task)
        return tasks

    def _errors(self, targets: np.ndarray, active: np.ndarray) -> np.ndarray:
        if self._fast is not None:
            return self._fast.errors(self.configuration.data, targets, active)
        return np.where(active, np.linalg.norm(self.tip_positions() - targets, axis=1), 0.0)

    def _tick(self, targets: np.ndarray, active: np.ndarray) -> bool:
        """One solve + integrate; False (q unchanged) if the QP failed or its velocity was not finite."""
        if self._fast is not None:  # Δq = v·dt added to the hinges and slides, then the kinematics
            why = self._fast.advance(self.configuration.data, targets, active, self.rest_q, self.solver)
            if why:
                logger.warning("IK: %s; keeping the previous q", why)
                return False
            self.configuration.update()
            return True
        tasks = self._set_targets(targets, active)
        try:
            v = mink.solve_ik(
                self.configuration, tasks, self.dt, self.solver, damping=_DAMPING, limits=self.limits
            )
        except mink.NoSolutionFound:
            logger.warning("IK: the QP solver %r found no solution; keeping the previous q", self.solver)
            return False
        if not np.isfinite(v).all():
            logger.warning("IK: the QP returned a non-finite velocity; keeping the previous q")
            return False
        self.configuration.integrate_inplace(v, self.dt)
        return True

    def step(self, targets: npt.ArrayLike | Mapping[str, npt.ArrayLike]) -> IKResult:
        """One control tick: solve the QP at the current ``q`` and integrate the velocity over ``dt``.

        Args:
            targets: (n_tips, 3) palm-frame positions in metres, in ``tip_sites`` order, or a dict
                tip site → (3,) for a subset (the other tips are then left to the posture task).

        Returns:
            :class:`IKResult` with ``iterations = 1`` (0 if the QP failed).

        Raises:
            InvalidInputError: wrong shape, unknown tip name, or a non-finite target (named).
        """
        tgt, active = check_targets(targets, self.tip_sites)
        ok = self._tick(tgt, active)
        err = self._errors(tgt, active)
        return IKResult(self.q, err, int(ok), ok and bool(err.max() <= self.tol))

    def step_unchecked(self, targets: np.ndarray) -> np.ndarray:
        """:meth:`step` for a caller whose targets are known good, without its checks and errors.

        Args:
            targets: (n_tips, 3) C-ordered float64 palm-frame positions in metres, finite, in
                ``tip_sites`` order (every tip targeted); not checked.

        Returns:
            The configuration after the tick, (nq,) copy (unchanged, with :meth:`step`'s warning, if the
            QP failed).
        """
        self._tick(targets, self._all_tips)
        return self.configuration.data.qpos.copy()

    def solve(
        self,
        targets: npt.ArrayLike | Mapping[str, npt.ArrayLike],
        q0: npt.ArrayLike | None = None,
        *,
        max_iters: int | None = None,
        tol: float | None = None,
    ) -> IKResult:
        """Iterate control ticks from ``q0`` (default: the current ``q``) until every tip is within ``tol``.

        Stops early when the largest error has stopped improving (1 µm over 20 ticks), e.g. for an
        unreachable target, which is then tracked as closely as the limits allow and reported with
        ``converged = False``.

        Args:
            targets: as in :meth:`step`.
            q0: (nq,) start configuration.
            max_iters: iteration budget (default the constructor's).
            tol: tolerance in metres per tip (default the constructor's).

        Raises:
            InvalidInputError: as in :meth:`step`, or a bad ``q0``, ``max_iters`` or ``tol``.
        """
        tgt, active = check_targets(targets, self.tip_sites)
        n_max = self.max_iters if max_iters is None else check_count(max_iters, "max_iters")
        tol_ = self.tol if tol is None else check_positive(tol, "tol")
        if q0 is not None:
            self.reset(q0)
        err = self._errors(tgt, active)
        history = [float(err.max())]
        it, ok = 0, True
        while it < n_max and history[-1] > tol_:
            ok = self._tick(tgt, active)
            if not ok:
                break
            it += 1
            err = self._errors(tgt, active)
            history.append(float(err.max()))
            if it >= 20 and history[-21] - history[-1] < 1e-6:
                break
        return IKResult(self.q, err, it, ok and bool(np.all(err <= tol_)))
