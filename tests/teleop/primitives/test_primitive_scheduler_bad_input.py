"""PrimitiveScheduler: bad labels, times, parameters, primitives and rest poses are refused."""

from __future__ import annotations

import numpy as np
import pytest

from him.errors import InvalidInputError
from teleop.primitives.scheduler import PrimitiveScheduler


@pytest.mark.parametrize(
    ("label", "match"),
    [
        (10, r"unknown label 10; expected -1 \(rest\) or one of: 0, 1, 2, 3, 4, 5, 6, 7, 8, 9"),
        (-2, r"unknown label -2; expected -1 \(rest\) or one of: 0, 1"),
        ("pinch", r"label must be an integer motion id, got 'pinch' \(str\); expected -1 \(rest\)"),
        (True, r"label must be an integer motion id, got True"),
        (2.0, r"label must be an integer motion id, got 2\.0 \(float\)"),
    ],
)
def test_bad_labels_are_refused(prims, rest, label, match):
    with pytest.raises(InvalidInputError, match=match):
        PrimitiveScheduler(prims, rest).command(label, 0.0)


def test_unknown_label_lists_the_configured_ids(prims, rest):
    s = PrimitiveScheduler({0: prims[0], 3: prims[3]}, rest)
    with pytest.raises(InvalidInputError, match=r"unknown label 1; expected -1 \(rest\) or one of: 0, 3$"):
        s.command(1, 0.0)


@pytest.mark.parametrize("method", ["command", "offset", "data", "targets"])
def test_decreasing_time_is_refused(prims, rest, method):
    s = PrimitiveScheduler(prims, rest)
    s.targets(1.0)
    args = (0, 0.5) if method == "command" else (0.5,)
    with pytest.raises(
        InvalidInputError, match=r"t = 0\.5 s is before the latest time 1 s; .* non-decreasing"
    ):
        getattr(s, method)(*args)


@pytest.mark.parametrize(
    ("t", "match"),
    [
        (float("nan"), r"t must be finite \(seconds on the stream clock\), got nan"),
        (float("inf"), r"t must be finite .* got inf"),
        ("0.1", r"t must be a real number of seconds, got '0\.1' \(str\)"),
        (None, r"t must be a real number of seconds, got None"),
    ],
)
def test_bad_times_are_refused(prims, rest, t, match):
    s = PrimitiveScheduler(prims, rest)
    with pytest.raises(InvalidInputError, match=match):
        s.command(0, t)
    with pytest.raises(InvalidInputError, match=match):
        s.targets(t)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"blend_s": 0.0}, r"blend_s must be finite and > 0, got 0\.0"),
        ({"stall_s": -0.1}, r"stall_s must be finite and > 0"),
        ({"stall_hold_s": float("nan")}, r"stall_hold_s must be finite and ≥ 0 \(seconds\)"),
        ({"max_speed": float("inf")}, r"max_speed must be finite and > 0"),
        ({"max_accel": "fast"}, r"max_accel must be a number > 0"),
        ({"repeat": "yes"}, r"repeat must be True or False, got 'yes'"),
    ],
)
def test_bad_parameters_are_refused(prims, rest, kwargs, match):
    with pytest.raises(InvalidInputError, match=match):
        PrimitiveScheduler(prims, rest, **kwargs)


def test_bad_primitives_and_rest_are_refused(prims, rest):
    with pytest.raises(InvalidInputError, match=r"primitives is empty; give at least one"):
        PrimitiveScheduler({}, rest)
    with pytest.raises(InvalidInputError, match=r"primitives\[5\] performs motion 0 \(pinch\); key each"):
        PrimitiveScheduler({5: prims[0]}, rest)
    with pytest.raises(InvalidInputError, match=r"primitives\[0\] must be a Primitive, got str"):
        PrimitiveScheduler({0: "pinch"}, rest)
    with pytest.raises(InvalidInputError, match=r"two primitives for motion 0 \(pinch\)"):
        PrimitiveScheduler([prims[0], prims[0]], rest)
    with pytest.raises(InvalidInputError, match=r"mapping motion id → Primitive .* got int"):
        PrimitiveScheduler(3, rest)
    with pytest.raises(InvalidInputError, match=r"rest must be \(5, 3\) .* got shape \(3, 5\)"):
        PrimitiveScheduler(prims, rest.T)
    with pytest.raises(InvalidInputError, match=r"rest must be \(5, 3\) .* got non-finite values"):
        PrimitiveScheduler(prims, np.full((5, 3), np.nan))


def test_an_iterable_of_primitives_is_keyed_by_motion_id(prims, rest):
    s = PrimitiveScheduler(tuple(prims.values()), rest)
    assert s.labels == tuple(range(10))
