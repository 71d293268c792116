"""The shape term of the object-centred criteria: a motion unlike the demonstration does not pass."""

from __future__ import annotations

import numpy as np
import pytest

from teleop.manip.success import SUCCESS_SHAPE, cosine, evaluate


def test_cosine_by_hand() -> None:
    assert cosine(np.array([1.0, 0.0]), np.array([2.0, 0.0])) == pytest.approx(1.0)
    assert cosine(np.array([1.0, 1.0]), np.array([1.0, -1.0])) == pytest.approx(0.0)
    assert cosine(np.zeros(3), np.ones(3)) == 0.0


def test_a_large_back_and_forth_turn_fails_though_its_gain_is_high() -> None:
    t = np.linspace(0.0, 1.0, 101)
    demo = np.deg2rad(20.0) * t
    noisy = 5.0 * np.deg2rad(20.0) * np.sin(40 * t) + demo  # gain ≈ 1, shape small
    pos = np.zeros((101, 3))
    ok = evaluate("rock", t, pos, demo.copy(), pos, demo, (0.0, 1.0), scale=1.0, failure=None,
                  max_penetration=0.0)  # fmt: skip
    bad = evaluate("rock", t, pos, noisy, pos, demo, (0.0, 1.0), scale=1.0, failure=None,
                   max_penetration=0.0)  # fmt: skip
    assert ok.success and ok.metrics["shape"] == pytest.approx(1.0)
    assert bad.metrics["gain"] > 0.5 and bad.metrics["shape"] < SUCCESS_SHAPE and not bad.success
