"""Compiled arithmetic of a control tick: the controls written, the state derived and judged, observed.

A :class:`~teleop.manip.task.ManipulationTask` tick and a ``him/HandPrimitive-v0`` step do a few dozen
small computations on arrays of 3 to 60 numbers; as numpy calls (about half a microsecond each) they
cost more than the physics they follow. Here each group is one loop, compiled with numba (``njit``,
single-threaded, its machine code cached on disk where numba finds a writable cache folder) and called
once per tick:

- :func:`clip_ctrl`, :func:`normalised_into`, :func:`normalised_ctrl`: actuator targets from targets
  in radians or from normalised ones, clipped, checked finite;
- :func:`tick_state`: the check of :func:`teleop.sim.physics.step_checked`, the palm-frame state
  vector, the object's penetration and failure now (:mod:`teleop.manip.success`), its history row;
- :func:`observe`: an observation of ``him/HandPrimitive-v0`` and its tracking errors.

The arithmetic is the numpy and MuJoCo code's, operation by operation (clipping keeps ``np.clip``'s
choice at ties, the quaternion product is ``mju_mulQuat``'s, the object's velocity
``mj_objectVelocity``'s, a product by ``(high - low) / 2`` is the product by ``high - low`` halved,
exactly), so that the controls, and the physics they drive, are the same to the last bit; a sum of
products may round differently in its last bit from a BLAS call's. Without numba the same functions
run as plain Python, with the same results. :func:`kernels` returns the compiled functions.
"""

from __future__ import annotations

import logging
import math
from types import SimpleNamespace

import numpy as np
import numpy.typing as npt

__all__ = [
    "FAILURES",
    "UNSOUND",
    "clip_ctrl",
    "jit_or_plain",
    "kernels",
    "normalised_ctrl",
    "normalised_into",
    "observe",
    "tick_ids",
    "tick_limits",
    "tick_state",
]

log = logging.getLogger(__name__)


def clip_ctrl(a: np.ndarray, low: np.ndarray, high: np.ndarray, ctrl: np.ndarray, ids: np.ndarray) -> int:
    """``ctrl[ids] = clip(a, low, high)``; returns the index of the first non-finite ``a`` (then nothing
    is written), else -1. ``a``, ``low``, ``high``: (n,) float64; ``ctrl`` the data's (nu,) controls."""
    n = a.shape[0]
    for i in range(n):
        if not math.isfinite(a[i]):
            return i
    for i in range(n):
        x = a[i]
        x = x if x >= low[i] else low[i]  # np.maximum then np.minimum, as np.clip
        ctrl[ids[i]] = x if x <= high[i] else high[i]
    return -1


def normalised_into(
    a: np.ndarray, low: np.ndarray, half_span: np.ndarray, high: np.ndarray, ctrl: np.ndarray, ids: np.ndarray
) -> int:
    """``ctrl[ids] = clip(low + (clip(a, -1, 1) + 1) · half_span, low, high)``: :func:`normalised_ctrl`
    then :func:`clip_ctrl`, in one pass; returns the index of the first non-finite ``a`` (then nothing is
    written), else -1."""
    n = a.shape[0]
    for i in range(n):
        if not math.isfinite(a[i]):
            return i
    for i in range(n):
        u = np.float64(a[i])
        u = u if u >= -1.0 else -1.0
        u = u if u <= 1.0 else 1.0
        x = (u + 1.0) * half_span[i] + low[i]
        x = x if x >= low[i] else low[i]
        ctrl[ids[i]] = x if x <= high[i] else high[i]
    return -1


def normalised_ctrl(a: np.ndarray, low: np.ndarray, half_span: np.ndarray, out: np.ndarray) -> int:
    """``out = low + (clip(a, -1, 1) + 1) · half_span`` (float64) of a normalised action ``a`` (n,); returns
    the index of its first non-finite entry (then nothing is written), else -1."""
    n = a.shape[0]
    for i in range(n):
        if not math.isfinite(a[i]):
            return i
    for i in range(n):
        u = np.float64(a[i])
        u = u if u >= -1.0 else -1.0
        u = u if u <= 1.0 else 1.0
        out[i] = (u + 1.0) * half_span[i] + low[i]
    return -1


FAILURES = (None, "ejected", "dropped", "penetration")
"""The failure of each code :func:`tick_state` returns (0 none, 1 ejected, 2 dropped, 3 penetration)."""
UNSOUND = -1
"""What :func:`tick_state` returns for a state that fails its check."""

# ids[...] and limits[...] of tick_state (built by tick_ids and tick_limits)
_PALM, _BODY, _ROOT, _OBJECT_QPOS, _JOINTS, _TIPS, _LIMITED, _FREE, _RUNS = range(9)
_TOLERANCE, _EJECT_SPEED, _EJECT_M, _LOW_Z, _DROP_M, _PENETRATION, _GRIP, _RELEASE, _DT, _RANGES = range(10)


def tick_ids(
    *, palm: int, body: int, root: int, object_qpos: int, free: bool, qpos: npt.ArrayLike,
    qvel: npt.ArrayLike, tips: npt.ArrayLike, limited: npt.ArrayLike,
) -> np.ndarray:  # fmt: skip
    """The ``ids`` of :func:`tick_state`: the palm and object bodies, the object's root body and its
    ``qpos`` index, whether it is free; the hand joints' ``qpos`` and ``qvel`` indices (n_joints,),
    the fingertip sites (n_tips,) and the limited joints' ``qpos`` indices (k,)."""
    qpos, qvel, tips, limited = (np.asarray(x, dtype=np.int64).ravel() for x in (qpos, qvel, tips, limited))
    head = [palm, body, root, object_qpos, qpos.size, tips.size, limited.size, int(free)]
    return np.concatenate([np.array(head, dtype=np.int64), qpos, qvel, tips, limited])


def tick_limits(
    *, tolerance: float, eject_speed: float, eject_m: float, low_z: float, drop_m: float,
    penetration: float, grip: float, release: float, dt: float, ranges: npt.ArrayLike,
) -> np.ndarray:  # fmt: skip
    """The ``limits`` of :func:`tick_state`: the joint tolerance (rad or m), the ejection speed (m/s)
    and distance (m), the drop height (world z, m) and distance (m), the penetration limit (m), the
    grasp and release times (s), the control step (s), and the limited joints' ranges (k, 2)."""
    head = [tolerance, eject_speed, eject_m, low_z, drop_m, penetration, grip, release, dt]
    return np.concatenate([np.array(head, dtype=np.float64), np.asarray(ranges, dtype=np.float64).ravel()])


def tick_state(
    check: bool,
    t: float,
    record: int,
    geom: np.ndarray,
    dist: np.ndarray,
    qpos: np.ndarray,
    qvel: np.ndarray,
    xpos: np.ndarray,
    xmat: np.ndarray,
    xquat: np.ndarray,
    xipos: np.ndarray,
    subtree_com: np.ndarray,
    cvel: np.ndarray,
    site_xpos: np.ndarray,
    ids: np.ndarray,
    limits: np.ndarray,
    mine: np.ndarray,
    demo: np.ndarray,
    state: np.ndarray,
    history: np.ndarray,
    extremes: np.ndarray,
) -> int:
    """A task's state after a reset, a step or a hand-state change: checked, in the palm frame, judged.

    Args:
        check: check the state first, as :func:`teleop.sim.physics.step_checked` does: ``qpos`` and
            ``qvel`` finite, every limited joint within the tolerance of its range.
        t: the data's time, s. ``record``: the history row to write, or -1 for none.
        geom, dist: the contacts' geom pairs (ncon, 2) and distances (ncon,) m, or empty outside the grip.
        qpos … site_xpos: the data's arrays (``xmat`` (nbody, 9), ``cvel`` (nbody, 6) rotation first).
        ids, limits: the task's indices and thresholds, from :func:`tick_ids` and :func:`tick_limits`.
        mine: (ngeom,) bool, the object's geoms. ``demo``: (n_ticks, ≥ 3) the demonstrated object
            positions at the control ticks, palm frame, m.
        state: (2 n_joints + 3 n_tips + 13,) filled with the joint positions and velocities, the
            fingertips, the object's pose (position, quaternion w x y z) and velocity (linear m/s at
            its centre of mass, angular rad/s, as ``mj_objectVelocity`` of the body), palm frame.
        history: (capacity, 5) row ``record`` set to (t, object position, object joint value).
        extremes: (2,) the deepest penetration now and, during the grip, the deepest so far (m).

    Returns:
        :data:`UNSOUND` for a state that fails its check (then nothing is written), else the index of
        the object's failure now in :data:`FAILURES`.
    """
    nj, nt, nl = ids[_JOINTS], ids[_TIPS], ids[_LIMITED]
    qadr, dadr, tips, limited = _RUNS, _RUNS + nj, _RUNS + 2 * nj, _RUNS + 2 * nj + nt
    if check:
        for x in (qpos, qvel):
            for i in range(x.shape[0]):
                if not math.isfinite(x[i]):
                    return UNSOUND
        tol = limits[_TOLERANCE]
        for i in range(nl):
            q = qpos[ids[limited + i]]
            if limits[_RANGES + 2 * i] - q > tol or q - limits[_RANGES + 2 * i + 1] > tol:
                return UNSOUND
    palm, body = ids[_PALM], ids[_BODY]
    for i in range(nj):
        state[i] = qpos[ids[qadr + i]]
        state[nj + i] = qvel[ids[dadr + i]]
    k = 2 * nj
    px, py, pz = xpos[palm, 0], xpos[palm, 1], xpos[palm, 2]
    r = xmat[palm]  # row-major: (x − p) @ R
    for s in range(nt):
        site = ids[tips + s]
        dx, dy, dz = site_xpos[site, 0] - px, site_xpos[site, 1] - py, site_xpos[site, 2] - pz
        for j in range(3):
            state[k + j] = dx * r[j] + dy * r[3 + j] + dz * r[6 + j]
        k += 3
    dx, dy, dz = xpos[body, 0] - px, xpos[body, 1] - py, xpos[body, 2] - pz
    for j in range(3):
        state[k + j] = dx * r[j] + dy * r[3 + j] + dz * r[6 + j]
    a0, a1, a2, a3 = xquat[palm, 0], -xquat[palm, 1], -xquat[palm, 2], -xquat[palm, 3]  # its inverse
    b0, b1, b2, b3 = xquat[body, 0], xquat[body, 1], xquat[body, 2], xquat[body, 3]
    state[k + 3] = a0 * b0 - a1 * b1 - a2 * b2 - a3 * b3  # as mju_mulQuat
    state[k + 4] = a0 * b1 + a1 * b0 + a2 * b3 - a3 * b2
    state[k + 5] = a0 * b2 - a1 * b3 + a2 * b0 + a3 * b1
    state[k + 6] = a0 * b3 + a1 * b2 - a2 * b1 + a3 * b0
    # the body's velocity at its centre of mass, world frame, as mj_objectVelocity (mju_transformSpatial)
    root = ids[_ROOT]
    cx = xipos[body, 0] - subtree_com[root, 0]
    cy = xipos[body, 1] - subtree_com[root, 1]
    cz = xipos[body, 2] - subtree_com[root, 2]
    w0, w1, w2 = cvel[body, 0], cvel[body, 1], cvel[body, 2]
    v0 = cvel[body, 3] - (cy * w2 - cz * w1)
    v1 = cvel[body, 4] - (cz * w0 - cx * w2)
    v2 = cvel[body, 5] - (cx * w1 - cy * w0)
    for j in range(3):
        state[k + 7 + j] = v0 * r[j] + v1 * r[3 + j] + v2 * r[6 + j]
        state[k + 10 + j] = w0 * r[j] + w1 * r[3 + j] + w2 * r[6 + j]
    # the failure checks (teleop.manip.success): ejected, dropped (free objects), penetration
    low = 0.0
    for c in range(geom.shape[0]):
        if (mine[geom[c, 0]] or mine[geom[c, 1]]) and dist[c] < low:
            low = dist[c]
    pen = -low if low < 0.0 else 0.0
    x, y, z = state[k], state[k + 1], state[k + 2]
    vx, vy, vz = state[k + 7], state[k + 8], state[k + 9]
    gripped = limits[_GRIP] <= t <= limits[_RELEASE]
    extremes[0] = pen
    if gripped and pen > extremes[1] and record >= 0:
        extremes[1] = pen
    if record >= 0:
        history[record, 0] = t
        history[record, 1], history[record, 2], history[record, 3] = x, y, z
        history[record, 4] = qpos[ids[_OBJECT_QPOS]]
    if math.sqrt(vx * vx + vy * vy + vz * vz) > limits[_EJECT_SPEED]:
        return 1
    if math.sqrt(x * x + y * y + z * z) > limits[_EJECT_M]:
        return 1
    if gripped and ids[_FREE]:
        tick = min(int(np.rint(t / limits[_DT])), demo.shape[0] - 1)
        ex, ey, ez = x - demo[tick, 0], y - demo[tick, 1], z - demo[tick, 2]
        if xpos[body, 2] < limits[_LOW_Z] or math.sqrt(ex * ex + ey * ey + ez * ez) > limits[_DROP_M]:
            return 2
    if gripped and pen > limits[_PENETRATION]:
        return 3
    return 0


def observe(
    state: np.ndarray,
    targets: np.ndarray,
    tick: int,
    at: int,
    phase: float,
    obs: np.ndarray,
    tips_at: int,
    pose_at: int,
    performing: np.ndarray,
    tips_table: np.ndarray,
    pose_table: np.ndarray,
) -> tuple[float, float, float]:
    """An observation of a :func:`tick_state` ``state`` at control tick ``tick``, and its errors against
    the demonstration then.

    Args:
        state: as :func:`tick_state`'s; ``tips_at``, ``pose_at`` where its fingertips and its object
            pose start.
        targets: (n_ticks, n) the observed targets of every tick; ``at`` where they go in ``obs``.
        phase: the observation's last entry.
        obs: filled: ``obs[:len(state)] = state``, ``obs[at:at + n] = targets[tick]``,
            ``obs[-1] = phase``, cast to its dtype (float32).
        performing: (k,) the indices of the fingertips scored.
        tips_table: (n_ticks, n_tips, 3) m; ``pose_table`` (n_ticks, 7) position m + unit quaternion,
            palm frame: the demonstration at the control ticks.

    Returns:
        The mean distance of the scored fingertips to their targets (m), the object's distance to its
        target (m) and its angle to the target orientation (rad, 0–π).
    """
    for i in range(state.shape[0]):
        obs[i] = state[i]
    for i in range(targets.shape[1]):
        obs[at + i] = targets[tick, i]
    obs[obs.shape[0] - 1] = phase
    target_tips, target_pose = tips_table[tick], pose_table[tick]
    total = 0.0
    for i in performing:
        dx = state[tips_at + 3 * i] - target_tips[i, 0]
        dy = state[tips_at + 3 * i + 1] - target_tips[i, 1]
        dz = state[tips_at + 3 * i + 2] - target_tips[i, 2]
        total += math.sqrt(dx * dx + dy * dy + dz * dz)
    p = pose_at
    dx, dy, dz = state[p] - target_pose[0], state[p + 1] - target_pose[1], state[p + 2] - target_pose[2]
    dot = nq = nr = 0.0
    for j in range(4):
        q, r = state[p + 3 + j], target_pose[3 + j]
        dot += q * r
        nq += q * q
        nr += r * r
    cos = abs(dot) / max(math.sqrt(nq) * math.sqrt(nr), 1e-12)
    return (
        total / performing.shape[0],
        math.sqrt(dx * dx + dy * dy + dz * dz),
        2.0 * math.acos(min(1.0, cos)),
    )


_FUNCTIONS = (clip_ctrl, normalised_ctrl, normalised_into, tick_state, observe)
_compiled: SimpleNamespace | None = None


def jit_or_plain(functions: tuple, what: str) -> SimpleNamespace:
    """``functions`` by name as ``numba.njit(cache=True, nogil=True)`` dispatchers, or the plain functions
    (with a warning naming ``what``) without numba. The module's own functions stay plain Python, so
    tests can compare the two."""
    try:
        import numba
    except ImportError:  # pragma: no cover - numba is a dependency; the plain functions still work
        log.warning("numba is not installed: %s runs as plain Python (slow)", what)
        return SimpleNamespace(**{f.__name__: f for f in functions})
    out = {}
    for f in functions:
        try:
            out[f.__name__] = numba.njit(cache=True, nogil=True)(f)
        except RuntimeError as exc:  # no writable cache folder
            log.debug("numba cache unavailable (%s); compiling %s without it", exc, f.__name__)
            out[f.__name__] = numba.njit(cache=False, nogil=True)(f)
    return SimpleNamespace(**out)


def kernels() -> SimpleNamespace:
    """The functions of this module by name, compiled with numba (plain Python without it).

    The first call imports numba and wraps them (each compiles at its first call with new argument
    types, or loads its machine code from numba's cache); later calls return the same namespace.
    """
    global _compiled
    if _compiled is None:
        _compiled = jit_or_plain(_FUNCTIONS, "the control-tick arithmetic")
    return _compiled
