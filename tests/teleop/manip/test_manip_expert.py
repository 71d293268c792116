"""The grip expert moves the objects as demonstrated; doing nothing or acting at random does not; the
physics stays sound under random controls."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

import sim_assets
from him.motions import MOTIONS
from teleop.manip import GripExpert, ManipulationTask

HUMAN_SOLVED = (
    "pinch", "dynamic_tripod", "twiddle", "radial_roll", "index_roll", "rotary_step", "linear_step"
)  # fmt: skip
ROBOT_SOLVED = ("pinch", "dynamic_tripod", "rock", "radial_roll", "rotary_step", "linear_step")
SOLVED = [("human", m) for m in HUMAN_SOLVED] + [("robot", m) for m in ROBOT_SOLVED]


def _episode(task: ManipulationTask, policy: str, seed: int = 0) -> None:
    rng = np.random.default_rng(seed)
    task.reset(rng if policy == "random" else None)
    expert = GripExpert(task)
    hold = task.hand_state()[2]
    while task.t < task.episode_s - 1e-9:
        if policy == "expert":
            ctrl = expert.act()
        elif policy == "random":
            ctrl = rng.uniform(task.ctrl_low, task.ctrl_high)
        else:
            ctrl = hold
        task.step(ctrl)


@pytest.mark.parametrize(("hand", "motion"), SOLVED)
def test_expert_succeeds_and_doing_nothing_does_not(hand: str, motion: str) -> None:
    task = ManipulationTask(hand, motion)
    _episode(task, "expert")
    report = task.success()
    assert report.success, report
    assert report.progress >= 0.5 and report.failure is None
    _episode(task, "idle")
    assert not task.success().success, task.success()


@pytest.mark.parametrize("hand", ["human", "robot"])
@pytest.mark.parametrize("motion", [m.name for m in MOTIONS])
def test_random_controls_do_not_succeed(hand: str, motion: str) -> None:
    task = ManipulationTask(hand, motion)
    _episode(task, "random", 1)
    assert not task.success().success, task.success()


@pytest.mark.parametrize(("hand", "motion"), [("human", "twiddle"), ("robot", "radial_roll")])
def test_expert_on_a_user_hand_described_in_a_toml_file(tmp_path: Path, hand: str, motion: str) -> None:
    src = sim_assets.ASSETS_DIR / "hands" / hand
    folder = tmp_path / "mine"
    shutil.copytree(src, folder)
    text = (folder / "hand.toml").read_text().replace(f'name = "{hand}"', 'name = "mine"')
    (folder / "hand.toml").write_text(text)
    task = ManipulationTask(folder / "hand.toml", motion)
    assert task.hand_name == "mine"
    _episode(task, "expert")
    assert task.success().success, task.success()


@pytest.mark.parametrize(("hand", "motion"), [("human", "pinch"), ("robot", "full_roll"), ("human", "rock")])
def test_random_controls_keep_the_simulation_sound(hand: str, motion: str) -> None:
    task = ManipulationTask(hand, motion)
    for seed in range(2):
        _episode(task, "random", seed)  # a MuJoCo warning or a non-finite state raises SimulationError
        assert np.all(np.isfinite(task.data.qpos)) and np.all(np.isfinite(task.data.qvel))
        assert np.linalg.norm(task.object_pose()[:3]) < 1.5 * task.ik_hand.length_m


def test_hand_scale_resizes_the_hand_but_not_the_object() -> None:
    small, large = (
        ManipulationTask("human", "rock", hand_scale=0.9),
        ManipulationTask("human", "rock", hand_scale=1.1),
    )
    assert large.ik_hand.length_m / small.ik_hand.length_m == pytest.approx(1.1 / 0.9)
    ratio = np.linalg.norm(large.tips_palm(), axis=1) / np.linalg.norm(small.tips_palm(), axis=1)
    np.testing.assert_allclose(ratio, 1.1 / 0.9, rtol=1e-6)
    assert small.model.geom_size[small._obj_geoms[0]][0] == large.model.geom_size[large._obj_geoms[0]][0]


@pytest.mark.parametrize("hand", ["human", "robot"])
def test_stiff_servos_are_stiff_damped_and_stay_sound(hand: str) -> None:
    from teleop.manip.actuation import TIP_STIFFNESS
    from teleop.manip.grip import compliance

    soft, stiff = ManipulationTask(hand, "pinch"), ManipulationTask(hand, "pinch", stiff_servos=True)
    act = stiff.hand.actuator_ids
    assert np.all(stiff.model.actuator_gainprm[act, 0] >= soft.model.actuator_gainprm[act, 0])
    assert np.all(stiff.model.actuator_biasprm[act, 2] < 0)  # damped (kv from dampratio)
    assert np.all(stiff.model.body_gravcomp[1 : stiff.model.body(stiff.hand.palm_body).id + 2] == 1.0)
    comp = compliance(stiff.hand, stiff.hand.rest_q, stiff.tip_names)
    assert min(1.0 / np.linalg.eigvalsh(c).max() for c in comp) >= TIP_STIFFNESS
    _episode(stiff, "random", 0)  # a MuJoCo warning or a non-finite state raises SimulationError
    assert np.all(np.isfinite(stiff.data.qpos))
