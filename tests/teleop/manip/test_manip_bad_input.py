"""Every documented error of the manipulation API, with its message."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

import sim_assets
from him.errors import InvalidInputError
from teleop.manip import GripExpert, ManipulationTask

HUMAN_DIR = sim_assets.ASSETS_DIR / "hands" / "human"


@pytest.fixture(scope="module")
def task() -> ManipulationTask:
    return ManipulationTask("human", "pinch")


def _hand_copy(tmp_path: Path, old: str = "", new: str = "") -> Path:
    folder = tmp_path / "hand"
    folder.mkdir(exist_ok=True)
    shutil.copy(HUMAN_DIR / "right_hand.xml", folder)
    (folder / "hand.toml").write_text((HUMAN_DIR / "hand.toml").read_text().replace(old, new))
    return folder / "hand.toml"


@pytest.mark.parametrize("motion", ["twirl", 10, -1])
def test_unknown_motion_lists_the_valid_ones(motion: object) -> None:
    with pytest.raises(InvalidInputError, match=r"pinch.*linear_step"):
        ManipulationTask("human", motion)  # type: ignore[arg-type]


@pytest.mark.parametrize("motion", [1.5, None, True])
def test_motion_of_the_wrong_type(motion: object) -> None:
    with pytest.raises(InvalidInputError, match="motion must be a motion id 0-9 or a name"):
        ManipulationTask("human", motion)  # type: ignore[arg-type]


def test_unknown_hand_lists_the_valid_ones() -> None:
    with pytest.raises(InvalidInputError, match="unknown hand 'lefty'; expected one of: human, robot"):
        ManipulationTask("lefty", 0)


@pytest.mark.parametrize(("kw", "match"), [
    ({"hand_scale": 1.3}, "hand_scale must be within 0.85–1.15"),
    ({"hand_scale": 0.0}, "hand_scale must be finite and > 0"),
    ({"physics_hz": 50.0}, "outside the supported range"),
    ({"physics_hz": 500.0, "control_hz": 300.0}, "must be a whole number"),
    ({"control_hz": -1.0}, "control_hz must be finite and > 0"),
    ({"settle_s": -0.1}, "settle_s must be a number of seconds >= 0"),
    ({"stiff_servos": "yes"}, "stiff_servos must be True or False, got 'yes'"),
])  # fmt: skip
def test_bad_construction_arguments(kw: dict, match: str) -> None:
    with pytest.raises(InvalidInputError, match=match):
        ManipulationTask("human", 0, **kw)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_ctrl_names_the_actuator(task: ManipulationTask, bad: float) -> None:
    ctrl = np.zeros(task.n_act)
    ctrl[2] = bad
    with pytest.raises(InvalidInputError, match=f"ctrl has {bad} for actuator 'thumb_mcp'; must be finite"):
        task.step(ctrl)


def test_ctrl_of_the_wrong_shape(task: ManipulationTask) -> None:
    with pytest.raises(
        InvalidInputError, match=r"ctrl must have shape \(20,\), one target per actuator; got \(3,\)"
    ):
        task.step(np.zeros(3))


def test_rng_of_the_wrong_type(task: ManipulationTask) -> None:
    with pytest.raises(InvalidInputError, match=r"rng must be a numpy\.random\.Generator or None, got int"):
        task.reset(7)  # type: ignore[arg-type]


def test_set_hand_state_of_the_wrong_shape(task: ManipulationTask) -> None:
    q, v, c = task.hand_state()
    with pytest.raises(InvalidInputError, match=r"qpos must be \(20,\) finite numbers"):
        task.set_hand_state(q[:-1], v, c)


def test_expert_needs_a_task() -> None:
    with pytest.raises(InvalidInputError, match="task must be a ManipulationTask, got str"):
        GripExpert("pinch")  # type: ignore[arg-type]


def test_hand_whose_fingertip_cannot_reach_the_object(tmp_path: Path) -> None:
    path = _hand_copy(
        tmp_path, 'index = "index_tip"', 'index = { body = "index_distal", offset = [0.06, 0, 0] }'
    )
    with pytest.raises(
        InvalidInputError, match=r"cannot reach the bead's grip in motion 'pinch': fingertip\(s\) index"
    ):
        ManipulationTask(path, "pinch")


def test_hand_described_with_a_wrong_length(tmp_path: Path) -> None:
    path = _hand_copy(tmp_path, "length_m = 0.19", "length_m = 0.6")
    with pytest.raises(
        InvalidInputError, match=r"fingertip\(s\) thumb, index stay away .* mm; allowed 20 mm"
    ):
        ManipulationTask(path, "pinch")
