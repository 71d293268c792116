"""The manipulation API on both built-in hands: shapes, ranges, state round trips, determinism."""

from __future__ import annotations

import numpy as np
import pytest

from him.motions import MOTIONS
from teleop.manip import GripExpert, ManipulationTask, SuccessReport


@pytest.fixture(scope="module", params=["human", "robot"])
def task(request: pytest.FixtureRequest) -> ManipulationTask:
    return ManipulationTask(request.param, "twiddle")


def test_attributes(task: ManipulationTask) -> None:
    assert task.motion.name == "twiddle"
    assert task.n_act == len(task.ctrl_low) == len(task.ctrl_high) > 0
    assert task.ctrl_low.dtype == np.float64 and np.all(task.ctrl_low < task.ctrl_high)
    assert task.substeps == 5 and task.control_dt == pytest.approx(0.01)
    assert task.episode_s == pytest.approx(task.duration + 0.5)
    assert task.model.camera(task.camera).id >= 0
    assert len(task.tip_names) == (5 if task.hand_name == "human" else 4)
    assert task.model.opt.timestep == pytest.approx(0.002)


def test_observations_have_documented_shapes(task: ManipulationTask) -> None:
    task.reset()
    n = len(task.tip_names)
    assert task.t == 0.0 and task.phase() == 0.0
    assert task.joint_pos().shape == task.joint_vel().shape == (task.n_joints,)
    assert task.tips_palm().shape == (n, 3)
    pose = task.object_pose()
    assert pose.shape == (7,) and np.linalg.norm(pose[3:]) == pytest.approx(1.0)
    np.testing.assert_allclose(pose, task.target_object(0.0)[0], atol=1e-9)
    assert task.object_velocity().shape == (6,)
    t = np.linspace(0, task.duration, 7)
    assert task.target_tips(t).shape == (7, n, 3)
    assert task.target_object(t).shape == (7, 7)
    task.step(np.zeros(task.n_act))
    assert task.t == pytest.approx(task.control_dt)
    assert task.failed() is None
    rep = task.success()
    assert isinstance(rep, SuccessReport) and 0.0 <= rep.progress <= 1.0


def test_ctrl_is_clipped_to_the_ranges(task: ManipulationTask) -> None:
    task.reset()
    task.step(task.ctrl_high + 10.0)
    assert np.all(task.hand_state()[2] <= task.ctrl_high + 1e-12)


def test_hand_state_round_trip(task: ManipulationTask) -> None:
    task.reset()
    for _ in range(5):
        task.step(task.ctrl_low + 0.3 * (task.ctrl_high - task.ctrl_low))
    q, v, c = task.hand_state()
    other = ManipulationTask(task.hand_name, "rock")
    other.set_hand_state(q, v, c)
    np.testing.assert_allclose(other.hand_state()[0], q)
    np.testing.assert_allclose(other.joint_pos(), task.joint_pos())


def test_reset_randomises_from_the_rng_and_is_deterministic(task: ManipulationTask) -> None:
    def run(seed: int | None) -> tuple[np.ndarray, np.ndarray]:
        task.reset(None if seed is None else np.random.default_rng(seed))
        start = task.object_pose()
        ctrl_rng = np.random.default_rng(0)
        for _ in range(20):
            task.step(ctrl_rng.uniform(task.ctrl_low, task.ctrl_high))
        return start, np.concatenate([task.joint_pos(), task.object_pose()])

    a, b, c, plain = run(3), run(3), run(4), run(None)
    np.testing.assert_array_equal(a[1], b[1])
    assert not np.allclose(a[0], c[0])
    np.testing.assert_allclose(plain[0], task.target_object(0.0)[0], atol=1e-9)


@pytest.mark.parametrize("hand", ["human", "robot"])
def test_every_motion_builds_and_steps(hand: str) -> None:
    for m in MOTIONS:
        task = ManipulationTask(hand, m.id)
        expert = GripExpert(task)
        for _ in range(3):
            ctrl = expert.act()
            assert ctrl.shape == (task.n_act,)
            assert np.all(ctrl >= task.ctrl_low - 1e-12) and np.all(ctrl <= task.ctrl_high + 1e-12)
            task.step(ctrl)
        assert np.all(np.isfinite(task.data.qpos))
