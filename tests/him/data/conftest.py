"""Fixtures of the tests of bounded-time reading: a short probe wait and a valid file's bytes."""

from __future__ import annotations

import pytest
from corrupt_fixtures import PROBE_S
from data_fixtures import make_recording

import him.data.hdf5_probe as probe_mod
from him.data import write_recording


@pytest.fixture
def short_probe(monkeypatch: pytest.MonkeyPatch) -> None:
    """The probe waits :data:`corrupt_fixtures.PROBE_S` instead of its default."""
    monkeypatch.setattr(probe_mod, "PROBE_TIMEOUT_S", PROBE_S)


@pytest.fixture(scope="module")
def valid_bytes(tmp_path_factory: pytest.TempPathFactory) -> bytes:
    """The bytes of a valid recording file of subject 0."""
    path = write_recording(tmp_path_factory.mktemp("valid") / "subject_00.h5", make_recording(subject_id=0))
    return path.read_bytes()
