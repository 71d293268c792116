"""The lid and the dial are locked at their start angle until the grip closes, then turn freely; a
pad alone on the dial does not press it."""

from __future__ import annotations

import numpy as np
import pytest

from teleop.manip import GripExpert, ManipulationTask
from teleop.manip.contact import GRIP_DEADLINE
from teleop.manip.objects import FIXTURE_LOCK, LOCKED_OBJECTS


@pytest.mark.parametrize("motion", ["rock", "rotary_step"])
def test_the_robot_approach_does_not_turn_a_locked_object(motion: str) -> None:
    task = ManipulationTask("robot", motion)
    assert task.motion.object in LOCKED_OBJECTS
    lock = task.model.equality(FIXTURE_LOCK).id
    expert = GripExpert(task)
    angles = []
    while task.data.eq_active[lock]:
        task.step(expert.act())
        angles.append(float(task.data.qpos[task._obj_qadr]))
    # unlocked, the robot's index pushed the lid ~55° and its thumb turned the dial ~-45° by now
    assert np.abs(angles).max() < np.deg2rad(2.0)
    assert task.demo.t_grip - 1e-9 <= task.t <= task.demo.t_grip + GRIP_DEADLINE + 2 * task.control_dt
    while task.t < task.episode_s - 1e-9:
        task.step(expert.act())
    assert abs(task.data.qpos[task._obj_qadr]) > np.deg2rad(5.0)  # released: the grip turns it


def test_the_lock_holds_the_randomised_start_angle_and_rearms_at_reset() -> None:
    task = ManipulationTask("human", "rotary_step")
    lock = task.model.equality(FIXTURE_LOCK).id
    task.reset(np.random.default_rng(3))
    start = float(task.data.qpos[task._obj_qadr])
    assert start != 0.0 and task.model.eq_data[lock, 0] == start and task.data.eq_active[lock]
    hold = task.hand_state()[2]
    for _ in range(10):
        task.step(hold)
    assert task.data.qpos[task._obj_qadr] == pytest.approx(start, abs=np.deg2rad(1.0))  # a soft constraint
    task.data.eq_active[lock] = 0
    task.reset()
    assert task.data.eq_active[lock] and task.model.eq_data[lock, 0] == 0.0


@pytest.mark.parametrize("motion", ["twiddle", "radial_roll", "linear_step", "pinch"])
def test_only_the_lid_and_the_dial_are_locked(motion: str) -> None:
    task = ManipulationTask("human", motion)
    names = [task.model.equality(i).name for i in range(task.model.neq)]
    assert FIXTURE_LOCK not in names


def test_a_pad_pressing_the_dial_alone_only_keeps_its_place() -> None:
    dial, pencil = ManipulationTask("robot", "rotary_step"), ManipulationTask("robot", "linear_step")
    pressing = (dial.grip.force[:, dial.demo.active] > 0).sum(axis=1)
    assert pressing.max() >= 2 and not np.any(pressing == 1)  # both pads press between the re-grips
    # the pencil's slide is pushed by a lone pad
    assert np.any((pencil.grip.force[:, pencil.demo.active] > 0).sum(axis=1) == 1)
