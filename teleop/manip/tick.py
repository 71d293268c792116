"""A task's control tick: the controls written, the physics stepped and checked, the new state derived.

:class:`Tick` is the part of :class:`~teleop.manip.task.ManipulationTask` that runs a tick: it writes
the actuator targets, releases the object's start holds when due (:func:`~teleop.manip.contact.release_due`),
steps the physics and checks it as :func:`teleop.sim.physics.step_checked` does, then derives the new
state with one call of the compiled arithmetic of :mod:`teleop.manip.kernels`: the palm-frame state
vector, the object's penetration and failure now (:mod:`teleop.manip.success`), and its row of the
episode's history. It expects the task's model, data, hand, demonstration, object plan and the
indices its ``_layout`` sets.
"""

from __future__ import annotations

import mujoco
import numpy as np
import numpy.typing as npt

from him.errors import InvalidInputError, SimulationError
from teleop.manip import kernels as kn
from teleop.manip.contact import release_due
from teleop.manip.scene import PALM_POS
from teleop.manip.success import DROP_DIST, EJECT_DIST, EJECT_SPEED, PENETRATION_MAX
from teleop.sim.physics import LIMIT_TOLERANCE, check_step
from teleop.sim.validation import as_float_array

__all__ = ["Tick"]

_FLOAT32, _FLOAT64 = np.dtype(np.float32), np.dtype(np.float64)


def _as_slice(index: np.ndarray) -> slice | np.ndarray:
    """``index`` (n,) int as the slice it spans when it is a run of consecutive ids, else itself."""
    if index.size and np.array_equal(index, np.arange(index[0], index[0] + index.size)):
        return slice(int(index[0]), int(index[0]) + index.size)
    return index


class Tick:
    """The control tick of a task (see the module docstring)."""

    def _views(self) -> None:
        """The arrays and constants of a tick's compiled arithmetic (:mod:`teleop.manip.kernels`).

        The data's arrays are views, valid for the data's life; the history holds rows (t, object
        position, object joint value) and doubles when full.
        """
        m, d = self.model, self.data
        compiled = kn.kernels()
        self._clip_ctrl, self._tick_state = compiled.clip_ctrl, compiled.tick_state
        self._normalised_into = compiled.normalised_into
        self._half_span = (self.ctrl_high - self.ctrl_low) / 2.0
        self._data_ctrl, self._eq_active, self._warnings = d.ctrl, d.eq_active, d.warning.number
        self._warning_info = d.warning.lastinfo
        self._act_ids = np.array(self._act, dtype=np.int64)
        self._hold_ids = [int(e) for e in self._holds]
        self._qpos_at, self._qvel_at = _as_slice(self._qadr), _as_slice(self._dadr)
        self._jointed = self.object_plan.kind != "free"
        tips = [m.site(s).id for s in self.tip_names]
        ids = kn.tick_ids(
            palm=self._palm, body=self._body, root=int(m.body_rootid[self._body]), object_qpos=self._obj_qadr,
            free=not self._jointed, qpos=self._qadr, qvel=self._dadr, tips=tips,
            limited=m.jnt_qposadr[self._limited],
        )  # fmt: skip
        limits = kn.tick_limits(
            tolerance=LIMIT_TOLERANCE, eject_speed=EJECT_SPEED, eject_m=EJECT_DIST * self.ik_hand.length_m,
            low_z=PALM_POS[2] - DROP_DIST, drop_m=DROP_DIST * self.demo.scale, penetration=PENETRATION_MAX,
            grip=self.demo.t_grip, release=self.demo.t_release, dt=self.control_dt,
            ranges=m.jnt_range[self._limited],
        )  # fmt: skip
        mine = np.zeros(m.ngeom, dtype=np.bool_)
        mine[self._obj_geoms] = True
        n = 2 * self.n_joints + 3 * len(tips)
        self._state = np.zeros(n + 13)  # state_vector(), refreshed with every state
        self._pose, self._object_vel = self._state[n : n + 7], self._state[n + 7 :]
        self._state_view = self._state.view()
        self._state_view.flags.writeable = False
        demo = np.ascontiguousarray(self._demo_pose[:, :3])
        self._views_now = (
            d.qpos, d.qvel, d.xpos, d.xmat, d.xquat, d.xipos, d.subtree_com, d.cvel, d.site_xpos,
            ids, limits, mine, demo, self._state,
        )  # fmt: skip
        self._no_contacts = (np.zeros((0, 2), np.int32), np.zeros(0))
        self._history = np.zeros((len(self._demo_t) + 1, 5))
        self._n_hist, self._extremes, self._failure = 0, np.zeros(2), None

    def step(self, ctrl: npt.ArrayLike) -> None:
        """Advance one control tick with actuator targets ``ctrl`` (n_act,) rad, clipped to the ranges.

        A free object's start weld and a locked object's fixture lock are let go from the grasp time
        once the grip is established (:mod:`teleop.manip.objects`, :func:`~teleop.manip.contact.release_due`).

        Raises:
            InvalidInputError: ``ctrl`` of the wrong shape or not finite (the message names the actuator).
            SimulationError: the physics became unstable (:func:`teleop.sim.physics.step_checked`).
        """
        a = ctrl if type(ctrl) is np.ndarray and ctrl.dtype is _FLOAT64 else as_float_array(ctrl, "ctrl")
        if a.shape != (self.n_act,):
            raise InvalidInputError(
                f"ctrl must have shape ({self.n_act},), one target per actuator; got {a.shape}"
            )
        if not a.flags.c_contiguous:
            a = np.ascontiguousarray(a)
        bad = self._clip_ctrl(a, self.ctrl_low, self.ctrl_high, self._data_ctrl, self._act_ids)
        if bad >= 0:
            raise InvalidInputError(
                f"ctrl has {a[bad]} for actuator {self.hand.actuators[bad]!r}; must be finite"
            )
        self._advance()

    def step_normalised(self, action: npt.ArrayLike) -> None:
        """Advance one control tick with normalised targets ``action`` (n_act,): −1 the low end and +1
        the high end of each actuator's control range, linearly between (clipped to [−1, 1]).

        The targets are ``ctrl_low + (action + 1) / 2 · (ctrl_high − ctrl_low)``, as ``him/HandPrimitive-v0``
        maps its actions; otherwise as :meth:`step`.

        Raises:
            InvalidInputError: ``action`` of the wrong shape or not finite (the message names the entry).
            SimulationError: the physics became unstable (:func:`teleop.sim.physics.step_checked`).
        """
        a = action if type(action) is np.ndarray else as_float_array(action, "action")
        if a.shape != (self.n_act,):
            raise InvalidInputError(
                f"action must have shape ({self.n_act},), one normalised target per actuator; got {a.shape}"
            )
        if a.dtype is not _FLOAT32:
            a = np.ascontiguousarray(a, dtype=np.float64)
        low, high = self.ctrl_low, self.ctrl_high
        bad = self._normalised_into(a, low, self._half_span, high, self._data_ctrl, self._act_ids)
        if bad >= 0:
            raise InvalidInputError(f"action[{bad}] is {a[bad]}; actions must be finite numbers in [-1, 1]")
        self._advance()

    def _advance(self) -> None:
        """The tick after the controls are written: the start holds' release, the physics, the new state."""
        eq = self._eq_active
        for e in self._hold_ids:
            if eq[e]:
                if release_due(self.model, self.data, self._body, self.demo.t_grip):
                    eq[self._hold_ids] = 0
                break
        before = self._warnings.tolist()
        mujoco.mj_step(self.model, self.data, self.substeps)
        self._refresh(before, record=True)

    def _refresh(self, warnings_before: list[int] | None = None, record: bool = False) -> None:
        """Derive the new state (after a reset, a step or a hand-state change): the palm-frame state
        vector, the object's penetration and failure now, and (``record``) its row of the history.

        Args:
            warnings_before: after physics steps, the data's warning counts before them: the state is
                then checked as :func:`teleop.sim.physics.step_checked` does (and left unread when
                the check fails).
            record: append the state to the history.

        Raises:
            SimulationError: the check failed (:func:`teleop.sim.physics.check_step`).
        """
        m, d = self.model, self.data
        check = warnings_before is not None
        if check and self._warnings.tolist() != warnings_before:
            check_step(m, d, warnings_before, self._limited)
        t = d.time
        geom, dist = self._no_contacts
        if d.ncon and self.demo.t_grip <= t <= self.demo.t_release:
            con = d.contact
            geom, dist = con.geom, con.dist
        if record and self._n_hist == len(self._history):
            self._history = np.concatenate([self._history, np.zeros_like(self._history)])
        row = self._n_hist if record else -1
        code = self._tick_state(check, t, row, geom, dist, *self._views_now, self._history, self._extremes)
        if code == kn.UNSOUND:
            check_step(m, d, warnings_before, self._limited)  # raises, naming what is wrong
            raise SimulationError(f"simulation unstable at t = {t:.4f} s")
        self._now_failed = kn.FAILURES[code]
        if record:
            self._n_hist += 1
            if self._failure is None:
                self._failure = self._now_failed

    def state_vector(self, out: np.ndarray | None = None) -> np.ndarray:
        """Joint positions and velocities, fingertips, object pose and velocity, as one vector.

        Args:
            out: (n_state,) array to fill (cast to its dtype), or None for a new float64 one.

        Returns:
            ``out``: (n_state,) = :meth:`joint_pos`, :meth:`joint_vel`, :meth:`tips_palm` (row by row),
            :meth:`object_pose`, :meth:`object_velocity`, of the state after the last reset, step or
            :meth:`set_hand_state`; ``n_state = 2 n_joints + 3 n_tips + 13``.

        Raises:
            InvalidInputError: ``out`` of another shape.
        """
        if out is None:
            return self._state.copy()
        if out.shape != self._state.shape:
            raise InvalidInputError(f"out must have shape {self._state.shape}, got {out.shape}")
        out[:] = self._state
        return out

    @property
    def state(self) -> np.ndarray:
        """:meth:`state_vector` as a read-only view, updated in place by every reset, step and
        :meth:`set_hand_state` (copy it to keep a state)."""
        return self._state_view
