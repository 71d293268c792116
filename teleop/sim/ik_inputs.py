"""The inputs of :class:`teleop.sim.ik.FingertipIK` checked: tip sites, palm body, configurations, targets.

Each check raises :class:`him.errors.InvalidInputError` naming what it received and what is allowed
(the model's sites or bodies, the tips), and returns the input in the form the IK uses: the tip sites
as a tuple, a configuration as a new (nq,) float64 array, targets as (n_tips, 3) C-ordered palm-frame
metres with a mask of the targeted tips. :func:`default_rest` is the rest posture of a model given none,
and :data:`LIMITED_TYPES` the joint types whose range the IK keeps and whose speed it bounds.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import mujoco
import numpy as np
import numpy.typing as npt

from him._validation import format_choices
from him.errors import InvalidInputError
from teleop.sim.validation import as_float_array

__all__ = ["LIMITED_TYPES", "check_q", "check_root", "check_targets", "check_tip_sites", "default_rest"]

LIMITED_TYPES = (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE))
"""The joint types with one degree of freedom and a range: hinges and slides."""


def _names(model: mujoco.MjModel, obj: mujoco.mjtObj, count: int) -> list[str]:
    return [mujoco.mj_id2name(model, obj, i) or f"#{i}" for i in range(count)]


def check_tip_sites(model: mujoco.MjModel, tip_sites: Sequence[str]) -> tuple[str, ...]:
    """``tip_sites`` as a tuple: one or more distinct names of sites of ``model`` (not one string)."""
    if isinstance(tip_sites, str):
        raise InvalidInputError(
            f"tip_sites must be a sequence of site names, got the string {tip_sites!r}; "
            f"write ({tip_sites!r},) for one site"
        )
    tips = tuple(tip_sites)
    if not tips:
        raise InvalidInputError("tip_sites is empty; give at least one fingertip site name")
    sites = _names(model, mujoco.mjtObj.mjOBJ_SITE, model.nsite)
    unknown = [s for s in tips if s not in sites]
    if unknown:
        raise InvalidInputError(
            f"unknown tip site(s) {format_choices(unknown)}; the model has sites: {format_choices(sites)}"
        )
    if len(set(tips)) != len(tips):
        raise InvalidInputError(f"tip_sites has duplicates: {format_choices(tips)}")
    return tips


def check_root(model: mujoco.MjModel, root: str) -> None:
    """Raise unless ``root`` names a body of ``model``."""
    bodies = _names(model, mujoco.mjtObj.mjOBJ_BODY, model.nbody)
    if root not in bodies:
        raise InvalidInputError(f"unknown root body {root!r}; the model has bodies: {format_choices(bodies)}")


def default_rest(model: mujoco.MjModel) -> np.ndarray:
    """(nq,): the keyframe ``"rest"`` if ``model`` has one, else ``model.qpos0`` clipped to the ranges."""
    key = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, "rest")
    if key >= 0:
        return model.key_qpos[key].copy()
    q = model.qpos0.copy()
    for j in range(model.njnt):
        if model.jnt_limited[j] and int(model.jnt_type[j]) in LIMITED_TYPES:
            a = model.jnt_qposadr[j]
            q[a] = np.clip(q[a], *model.jnt_range[j])
    return q


def check_q(q: npt.ArrayLike, nq: int, what: str) -> np.ndarray:
    """``q`` as a new (nq,) float64 array; raises, naming it ``what``, unless of shape (nq,) and finite."""
    a = as_float_array(q, what)
    if a.shape != (nq,):
        raise InvalidInputError(f"{what} must have shape ({nq},) (model.nq), got {a.shape}")
    if not np.all(np.isfinite(a)):
        i = int(np.flatnonzero(~np.isfinite(a))[0])
        raise InvalidInputError(f"{what} has {a[i]} at qpos index {i}; values must be finite")
    return a.copy()


def check_targets(
    targets: npt.ArrayLike | Mapping[str, npt.ArrayLike], tip_sites: tuple[str, ...]
) -> tuple[np.ndarray, np.ndarray]:
    """Targets → ((n_tips, 3) C-ordered palm-frame metres, (n_tips,) bool mask of targeted tips)."""
    n = len(tip_sites)
    if isinstance(targets, Mapping):
        unknown = [k for k in targets if k not in tip_sites]
        if unknown:
            raise InvalidInputError(
                f"unknown tip(s) {format_choices(unknown)} in targets; expected some of: "
                f"{format_choices(tip_sites)}"
            )
        if not targets:
            raise InvalidInputError(f"targets is empty; give some of: {format_choices(tip_sites)}")
        out = np.zeros((n, 3))
        active = np.zeros(n, dtype=bool)
        for name, p in targets.items():
            i = tip_sites.index(name)
            v = as_float_array(p, f"target of {name!r}")
            if v.shape != (3,):
                raise InvalidInputError(f"target of {name!r} must have shape (3,), got {v.shape}")
            out[i], active[i] = v, True
    else:
        out = as_float_array(targets, "targets")
        if out.shape != (n, 3):
            raise InvalidInputError(
                f"targets must have shape ({n}, 3) (one palm-frame point per tip of "
                f"{format_choices(tip_sites)}) or be a dict tip → (3,), got shape {out.shape}"
            )
        active = np.ones(n, dtype=bool)
    if np.isfinite(out).all():
        return np.ascontiguousarray(out), active
    bad = ~np.all(np.isfinite(out), axis=1) & active
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise InvalidInputError(f"target of {tip_sites[i]!r} is {out[i].tolist()}; targets must be finite")
    return np.ascontiguousarray(out), active
