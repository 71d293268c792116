"""Fixtures of the depth tests."""

from __future__ import annotations

import pytest

from him.depth import curvature


@pytest.fixture
def kernels(monkeypatch: pytest.MonkeyPatch):
    """The compiled feature kernels (the compiled backend chosen; the test needs numba)."""
    monkeypatch.setenv("HIM_DEPTH_BACKEND", "auto")
    k = curvature.feature_kernels()
    assert k is not None
    return k
