"""The short paths of a task give the long ones' results exactly: a reset with a carried hand state is
``reset`` then ``set_hand_state``, a reset restores what ``mj_resetData`` does, and the report of a
history before the grasp is :func:`teleop.manip.success.evaluate`'s."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from him.errors import InvalidInputError
from teleop.manip import ManipulationTask
from teleop.manip.success import evaluate

# a hold, a carry, a turn and a step motion (free, free, hinge, hinge objects)
MOTIONS = ("pinch", "index_roll", "rock", "rotary_step")
# the arena, and scratch that mj_forward does not write: the implicit integrator's factor and velocity
# derivatives (written in mj_step) and the sparse Jacobian's index arrays of a model solved densely
_SKIP = {"buffer", "arena", "qDeriv", "qH", "qHDiagInv"} | {
    f"efc_J_{k}" for k in ("colind", "rowadr", "rowsuper", "rownnz")
}


@pytest.fixture(scope="module", params=MOTIONS)
def task(request) -> ManipulationTask:
    return ManipulationTask("robot", request.param)


def _arrays(d: mujoco.MjData) -> dict[str, np.ndarray]:
    """Every numpy array field of ``d`` (copies)."""
    out = {}
    for name in dir(d):
        if name.startswith("_") or name in _SKIP:
            continue
        try:
            v = getattr(d, name)
        except Exception:  # properties that need arguments or are unavailable
            continue
        if isinstance(v, np.ndarray):
            out[name] = v.copy()
    out["warning.number"] = d.warning.number.copy()
    out["warning.lastinfo"] = d.warning.lastinfo.copy()
    return out


def _wander(task: ManipulationTask, ticks: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    for _ in range(ticks):
        task.step(rng.uniform(task.ctrl_low, task.ctrl_high))


def _snapshot(task: ManipulationTask) -> dict[str, object]:
    return {
        **_arrays(task.data),
        "state": task.state_vector(),
        "history": task._history[: task._n_hist].copy(),
        "extremes": task._extremes.copy(),
        "failure": task._failure,
        "now": task.failed(),
        "success": task.success(),
    }


def _equal(a: dict, b: dict) -> None:
    assert a.keys() == b.keys()
    for k in a:
        if isinstance(a[k], np.ndarray):
            assert a[k].tobytes() == b[k].tobytes(), k
        else:
            assert a[k] == b[k], k


def test_a_reset_with_a_carried_hand_is_reset_then_set_hand_state(task: ManipulationTask) -> None:
    task.reset(np.random.default_rng(0))
    _wander(task, 12, 1)
    carried = task.hand_state()
    task.reset(np.random.default_rng(2))
    task.set_hand_state(*carried)
    long = _snapshot(task)
    _wander(task, 10, 3)
    long_after = _snapshot(task)
    _wander(task, 7, 4)  # leave other derived quantities and warnings behind
    task.reset(np.random.default_rng(2), hand_state=carried)
    _equal(_snapshot(task), long)
    _wander(task, 10, 3)
    _equal(_snapshot(task), long_after)


def test_a_reset_leaves_the_state_mj_reset_data_leaves(task: ManipulationTask) -> None:
    _wander(task, 15, 5)
    task.data.warning[0].number += 2
    task.reset(np.random.default_rng(6))
    short = _snapshot(task)
    mujoco.mj_resetData(task.model, task.data)
    task.reset(np.random.default_rng(6))
    _equal(short, _snapshot(task))


def test_the_report_before_the_grasp_is_the_full_evaluation(task: ManipulationTask) -> None:
    for seed, ticks in ((7, 1), (8, 5), (9, int(task.demo.t_grip / task.control_dt) - 1)):
        task.reset(np.random.default_rng(seed))
        _wander(task, ticks, seed)
        h = task._history[: task._n_hist]
        assert h[-1, 0] < task.demo.t_grip
        k = np.minimum(np.round(h[:, 0] / task.control_dt).astype(int), len(task._demo_t) - 1)
        full = evaluate(
            task.motion.name, h[:, 0].copy(), h[:, 1:4].copy(), h[:, 4].copy() if task._jointed else None,
            task._demo_pose[k, :3], None if task._demo_value is None else task._demo_value[k],
            (task.demo.t_grip, task.demo.t_release), scale=task.demo.scale, failure=task._failure,
            max_penetration=float(task._extremes[1]),
        )  # fmt: skip
        short = task.success()
        assert short == full and list(short.metrics) == list(full.metrics)
        assert [type(v) for v in short.metrics.values()] == [type(v) for v in full.metrics.values()]


def test_a_carried_hand_state_is_checked(task: ManipulationTask) -> None:
    q, v, c = task.hand_state()
    with pytest.raises(InvalidInputError, match=r"qvel must be \(\d+,\) finite numbers"):
        task.reset(None, hand_state=(q, v[:-1], c))


def test_a_carried_control_is_clipped_as_np_clip(task: ManipulationTask) -> None:
    """Targets beyond the ranges, at their ends and signed zeros at a zero end: np.clip's choices."""
    q, v, c = task.hand_state()
    lo, hi = task.ctrl_low, task.ctrl_high
    saved = lo.copy(), hi.copy()
    try:
        lo[3], hi[4] = 0.0, 0.0  # zero ends (the robot hand has none), each met by a -0.0
        c[0], c[1], c[2], c[3], c[4] = lo[0] - 1.0, hi[1] + 1.0, lo[2], -0.0, -0.0
        task.reset(np.random.default_rng(2))
        task.set_hand_state(q, v, c)  # through np.clip
        long = _snapshot(task)
        task.reset(np.random.default_rng(2), hand_state=(q, v, c))
        assert task.data.ctrl[task._act].tobytes() == np.clip(c, lo, hi).tobytes()
        _equal(_snapshot(task), long)
        reversed_view = np.ascontiguousarray(c[::-1])[::-1]  # not C-contiguous
        task.reset(np.random.default_rng(2), hand_state=(q.tolist(), v.tolist(), reversed_view))
        _equal(_snapshot(task), long)
    finally:
        lo[:], hi[:] = saved
