"""Fixtures of the scheduler tests: the default hand, its ten primitives keyed by motion id, their rest pose.

(``test_primitives.py`` keys its own ``prims`` by name; its module fixtures override these.)
"""

from __future__ import annotations

import pytest

from teleop.primitives import make_primitives
from teleop.sim.hand import HandModel


@pytest.fixture(scope="module")
def hand() -> HandModel:
    return HandModel(scene=False)


@pytest.fixture(scope="module")
def prims(hand):
    return {p.motion.id: p for p in make_primitives(hand)}


@pytest.fixture(scope="module")
def rest(prims):
    return prims[0].rest.copy()
