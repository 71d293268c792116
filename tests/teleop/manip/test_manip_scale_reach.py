"""Every built-in hand at the extreme sizes the environments draw reaches every motion's grip."""

from __future__ import annotations

import pytest

from him.motions import MOTIONS
from teleop.manip import ManipulationTask
from teleop.manip.reach import OPPOSITION_STEPS


@pytest.mark.parametrize("scale", [0.9, 1.1])
@pytest.mark.parametrize("hand", ["human", "robot"])
def test_every_motion_constructs_at_the_extreme_scales(hand: str, scale: float) -> None:
    for motion in MOTIONS:
        task = ManipulationTask(hand, motion.name, hand_scale=scale)  # unreachable -> InvalidInputError
        assert task.grip_opposition in OPPOSITION_STEPS


def test_an_unreachable_opposition_is_relaxed_towards_the_demonstrated_grip() -> None:
    """The robot thumb cannot reach the opposition axis on the ball at 1.1 (22.7 mm off): relaxed."""
    full = ManipulationTask("robot", "full_roll")
    large = ManipulationTask("robot", "full_roll", hand_scale=1.1)
    assert full.grip_opposition == 1.0
    assert large.grip_opposition < 1.0
