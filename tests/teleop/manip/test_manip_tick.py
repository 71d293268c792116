"""A control tick's compiled arithmetic gives what the plain computations give: the palm-frame state,
the controls, the safety checks and their messages; a reset expert acts as a new one."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from him.errors import InvalidInputError, SimulationError
from teleop.manip import GripExpert, ManipulationTask
from teleop.manip import kernels as kn
from teleop.manip.objects import OBJECT_BODY
from teleop.sim.physics import limited_joints, step_checked


@pytest.fixture(scope="module")
def bead() -> ManipulationTask:
    return ManipulationTask("robot", "pinch")


def _wander(task: ManipulationTask, ticks: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    task.reset(rng)
    for _ in range(ticks):
        task.step(rng.uniform(task.ctrl_low, task.ctrl_high))


def _plain_state(task: ManipulationTask) -> np.ndarray:
    """The state vector computed with numpy and MuJoCo's own functions."""
    m, d = task.model, task.data
    palm, body = m.body(task.hand.palm_body).id, m.body(OBJECT_BODY).id
    r = d.xmat[palm].reshape(3, 3)
    pos = (d.xpos[body] - d.xpos[palm]) @ r
    inv, quat = np.empty(4), np.empty(4)
    mujoco.mju_negQuat(inv, d.xquat[palm])
    mujoco.mju_mulQuat(quat, inv, d.xquat[body])
    v = np.empty(6)
    mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_BODY, body, v, 0)
    return np.concatenate(
        [task.joint_pos(), task.joint_vel(), task.tips_palm().ravel(), pos, quat, v[3:] @ r, v[:3] @ r]
    )


@pytest.mark.parametrize("seed", [0, 1])
def test_the_state_vector_is_the_plain_computation(bead: ManipulationTask, seed: int) -> None:
    _wander(bead, 40, seed)
    np.testing.assert_allclose(bead.state_vector(), _plain_state(bead), rtol=0, atol=1e-15)
    assert not bead.state.flags.writeable
    np.testing.assert_array_equal(bead.object_pose(), bead.state[-13:-6])
    np.testing.assert_array_equal(bead.object_velocity(), bead.state[-6:])
    with pytest.raises(InvalidInputError, match=r"out must have shape \(57,\), got \(3,\)"):
        bead.state_vector(out=np.zeros(3))


def test_compiled_and_plain_kernels_agree(bead: ManipulationTask) -> None:
    _wander(bead, 30, 2)
    compiled = kn.kernels()
    args = (True, bead.data.time, 0, np.zeros((0, 2), np.int32), np.zeros(0), *bead._views_now[:-1])
    outs = []
    for fn in (compiled.tick_state, kn.tick_state):
        state, history, extremes = np.zeros_like(bead.state), np.zeros((1, 5)), np.zeros(2)
        code = fn(*args, state, history, extremes)
        outs.append((code, state, history, extremes))
    assert outs[0][0] == outs[1][0]
    for a, b in zip(outs[0][1:], outs[1][1:], strict=True):
        np.testing.assert_array_equal(a, b)


def test_normalised_targets_are_the_env_mapping_then_the_clip(bead: ManipulationTask) -> None:
    rng = np.random.default_rng(3)
    a = rng.uniform(-1.3, 1.3, bead.n_act).astype(np.float32)
    bead.reset()
    bead.step_normalised(a)
    got = bead.data.ctrl[bead.hand.actuator_ids].copy()
    u = (np.clip(a.astype(np.float64), -1.0, 1.0) + 1.0) / 2.0
    want = np.clip(bead.ctrl_low + u * (bead.ctrl_high - bead.ctrl_low), bead.ctrl_low, bead.ctrl_high)
    np.testing.assert_array_equal(got, want)
    with pytest.raises(InvalidInputError, match=r"action\[2\] is nan"):
        bead.step_normalised(np.where(np.arange(bead.n_act) == 2, np.nan, 0.0))
    with pytest.raises(InvalidInputError, match=r"shape \(16,\).*got \(4,\)"):
        bead.step_normalised(np.zeros(4))


def _unstable(task: ManipulationTask, how: str) -> None:
    task.reset()
    if how == "qvel":
        task.data.qvel[0] = np.nan  # MuJoCo warns of a bad velocity and resets the state
    else:
        j = int(limited_joints(task.model)[0])
        task.data.qpos[task.model.jnt_qposadr[j]] = task.model.jnt_range[j, 1] + 1.0
        task.data.qvel[:] = 0.0


@pytest.mark.parametrize("how", ["qvel", "joint"])
def test_an_unstable_step_raises_what_step_checked_raises(bead: ManipulationTask, how: str) -> None:
    _unstable(bead, how)
    twin = mujoco.MjData(bead.model)
    mujoco.mj_copyData(twin, bead.model, bead.data)
    with pytest.raises(SimulationError) as want:
        step_checked(bead.model, twin, bead.substeps)
    pose = bead.object_pose()
    with pytest.raises(SimulationError) as got:
        bead.step(bead.hand_state()[2])
    assert str(got.value) == str(want.value)
    assert ("warning mjWARN_BADQVEL" if how == "qvel" else "outside its range") in str(got.value)
    np.testing.assert_array_equal(bead.object_pose(), pose)  # the failed state is not taken up


def test_a_reset_expert_acts_as_a_new_one(bead: ManipulationTask) -> None:
    def run(expert: GripExpert) -> np.ndarray:
        bead.reset(np.random.default_rng(4))
        expert.reset()
        out = []
        for _ in range(60):
            ctrl = expert.act()
            out.append(ctrl)
            bead.step(ctrl)
        return np.array(out)

    used = GripExpert(bead)
    first = run(used)
    np.testing.assert_array_equal(run(used), first)
    np.testing.assert_array_equal(run(GripExpert(bead)), first)


def test_the_history_grows_past_the_episode(bead: ManipulationTask) -> None:
    bead.reset()
    hold = bead.hand_state()[2]
    n = round(bead.episode_s / bead.control_dt) + 20  # beyond the history's first capacity
    for _ in range(n):
        bead.step(hold)
    report = bead.success()
    assert bead.t == pytest.approx(n * bead.control_dt)
    assert not report.success and np.isfinite(report.progress)
