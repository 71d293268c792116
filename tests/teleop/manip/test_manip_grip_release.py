"""The start weld lets a free object go only once the hand holds it; the box never touches the hand."""

from __future__ import annotations

import numpy as np
import pytest

from teleop.manip import GripExpert, ManipulationTask
from teleop.manip.contact import GRIP_DEADLINE, grip_established


def _release_time(task: ManipulationTask, expert: GripExpert | None) -> float:
    task.reset()
    hold = task.hand_state()[2]
    while task.data.eq_active[task._weld]:
        task.step(hold if expert is None else expert.act())
    return task.t


def test_weld_waits_for_an_established_grip_up_to_the_deadline() -> None:
    task = ManipulationTask("human", "squeeze")
    idle = _release_time(task, None)  # the resting hand never grips: let go at the deadline
    assert idle == pytest.approx(task.demo.t_grip + GRIP_DEADLINE, abs=2.5 * task.control_dt)
    expert = GripExpert(task)
    gripped = _release_time(task, expert)
    assert task.demo.t_grip - 1e-9 <= gripped < idle
    assert grip_established(task.model, task.data, task._body)


def test_an_untouched_object_has_no_established_grip() -> None:
    task = ManipulationTask("human", "pinch")
    assert not grip_established(task.model, task.data, task._body)


@pytest.mark.parametrize(("hand", "motion"), [("robot", "dynamic_tripod"), ("robot", "linear_step")])
def test_the_box_touches_neither_the_hand_nor_a_starting_object(hand: str, motion: str) -> None:
    task = ManipulationTask(hand, motion, hand_scale=1.1)
    m, d = task.model, task.data
    box = [m.geom(n).id for n in ("manip_floor", "manip_lid", "manip_wall_0", "manip_wall_1")]
    hand_geoms = np.flatnonzero((m.geom_bodyid != 0) & (m.geom_bodyid != task._body))
    for g in box:
        assert not np.any((m.geom_contype[g] & m.geom_conaffinity[hand_geoms]) != 0)
        assert not np.any((m.geom_contype[hand_geoms] & m.geom_conaffinity[g]) != 0)
    bodies = [(m.geom_bodyid[c.geom1], m.geom_bodyid[c.geom2]) for c in d.contact[: d.ncon]]
    assert not [b for b in bodies if 0 in b]


def test_the_thread_rolls_without_rolling_friction() -> None:
    task = ManipulationTask("human", "radial_roll")
    assert set(task.model.geom_condim[task._obj_geoms]) == {4}
