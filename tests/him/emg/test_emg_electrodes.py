"""Tests of the bipolar electrode and volume-conductor model and of the electrode artefacts."""

from __future__ import annotations

import dataclasses
import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

from him.emg.artefacts import add_contact_spikes, contact_spikes, motion_artefact
from him.emg.electrodes import (
    INTER_ELECTRODE_MM,
    LENGTH_CONSTANT_MM,
    REFERENCE_DISTANCE_MM,
    REFERENCE_GAIN,
    bipolar_pickup,
)
from him.emg.muscles import MUSCLE_NAMES, MUSCLES, ring_gains
from him.emg.subject import SubjectModel
from him.emg.synth import synthesize_emg
from him.errors import InvalidInputError
from him.joints import CANONICAL_JOINTS

_spec = importlib.util.spec_from_file_location(
    "emg_motion_fixtures", Path(__file__).parents[2] / "emg_motion_fixtures.py"
)
assert _spec is not None and _spec.loader is not None
fixtures = importlib.util.module_from_spec(_spec)
sys.modules.setdefault("emg_motion_fixtures", fixtures)
_spec.loader.exec_module(fixtures)

NAMES = list(CANONICAL_JOINTS)


def _cosine(a: np.ndarray, b: np.ndarray) -> float:
    return float(a @ b / np.sqrt((a @ a) * (b @ b)))


def test_pickup_is_the_reference_gain_at_the_reference_distance_and_falls_with_distance() -> None:
    r = np.array([REFERENCE_DISTANCE_MM, 12.0, 20.0, 30.0, 50.0, 80.0])
    g = bipolar_pickup(r)
    assert g[0] == pytest.approx(REFERENCE_GAIN, rel=1e-12)
    assert np.all(np.diff(g) < 0) and g[-1] < 1e-3 * g[0]
    assert bipolar_pickup(np.zeros((2, 3))).shape == (2, 3)  # any shape; a zero distance is finite
    assert np.all(np.isfinite(bipolar_pickup(0.0)))


def test_a_shorter_inter_electrode_distance_rejects_distant_muscles_more() -> None:
    near, far = 8.0, 30.0
    ratio = {d: float(bipolar_pickup(far, d) / bipolar_pickup(near, d)) for d in (5.0, 10.0, 20.0)}
    assert ratio[5.0] < ratio[10.0] < ratio[20.0]
    # a longer length constant carries the potential further
    assert (
        bipolar_pickup(far, INTER_ELECTRODE_MM, 15.0) / bipolar_pickup(near, INTER_ELECTRODE_MM, 15.0)
        > (ratio[10.0])
    )


def test_crosstalk_follows_from_the_geometry() -> None:
    g = ring_gains(16, 0.0, 3.0)
    assert g.shape == (16, len(MUSCLES)) and np.all(g >= 0)
    # opposite electrodes share almost no muscle; neighbours two pairs apart share some
    opposite = np.median([_cosine(g[c], g[(c + 8) % 16]) for c in range(16)])
    adjacent = np.median([_cosine(g[c], g[(c + 2) % 16]) for c in range(16)])
    assert opposite < 0.05 < adjacent
    # the overlap of neighbours grows with the length constant and the inter-electrode distance
    wide = ring_gains(16, 0.0, 3.0, length_constant_mm=20.0)
    long_pair = ring_gains(16, 0.0, 3.0, inter_electrode_mm=30.0)
    for other in (wide, long_pair):
        assert np.median([_cosine(other[c], other[(c + 2) % 16]) for c in range(16)]) > adjacent
    # more fat blurs and attenuates
    fat = ring_gains(16, 0.0, 8.0)
    edc = MUSCLE_NAMES.index("EDC_middle")
    assert fat[:, edc].max() < 0.7 * g[:, edc].max()


def test_synthetic_ring_read_like_a_myo_has_nearly_independent_opposite_channels() -> None:
    subject = SubjectModel.sample(1, 4)
    rng = np.random.default_rng(3)
    segs = []
    for motion in range(10):
        q = fixtures.motion_trajectory(motion, rng)
        sig = synthesize_emg(q, NAMES, fixtures.FS_JOINTS, subject, rng=rng)
        active = np.repeat(sig.activation.max(axis=1) > 0.05, round(sig.fs / sig.fs_activation))
        segs.append(sig.uV[: active.size][active[: sig.uV.shape[0]], ::2])  # every 2nd channel
    x = np.concatenate(segs).astype(np.float64)
    c = np.corrcoef(x.T)
    adjacent = np.median([c[i, (i + 1) % 8] for i in range(8)])
    opposite = np.median([c[i, i + 4] for i in range(4)])
    assert 0.1 < adjacent < 0.6, adjacent
    assert abs(opposite) < 0.15, opposite


def test_subjects_differ_in_length_constant_and_share_the_electrodes() -> None:
    subjects = [SubjectModel.sample(i, 0) for i in range(40)]
    lam = np.array([s.length_constant_mm for s in subjects])
    assert np.all(lam > 0) and np.std(np.log(lam)) == pytest.approx(0.10, abs=0.04)
    assert np.median(lam) == pytest.approx(LENGTH_CONSTANT_MM, rel=0.1)
    assert {s.inter_electrode_mm for s in subjects} == {INTER_ELECTRODE_MM}
    hard = [SubjectModel.sample(i, 0, "hard").length_constant_mm for i in range(40)]
    assert np.std(np.log(hard)) > np.std(np.log(lam))


def test_contact_spikes_come_at_their_rate_and_show_in_the_signal() -> None:
    rng = np.random.default_rng(0)
    ev = contact_spikes(4000 * 100, 4000.0, 16, 0.5, 200.0, rng)
    assert abs(ev.onset.size - 800) < 5 * np.sqrt(800)
    assert np.all(np.diff(ev.onset) >= 0) and set(np.unique(ev.channel)) == set(range(16))
    assert np.median(np.abs(ev.amplitude_uV)) == pytest.approx(200.0, rel=0.15)
    assert contact_spikes(4000, 4000.0, 16, 0.0, 200.0, rng).onset.size == 0
    # blocks add exactly what one pass adds
    small = contact_spikes(3000, 4000.0, 2, 20.0, 100.0, np.random.default_rng(1))
    whole = np.zeros((2, 3000), np.float32)
    add_contact_spikes(whole, 0, small)
    parts = np.zeros((2, 3000), np.float32)
    for a in range(0, 3000, 700):
        block = parts[:, a : a + 700]
        add_contact_spikes(block, a, small)
    np.testing.assert_allclose(parts, whole, atol=1e-4)

    subject = SubjectModel.sample(0, 11)
    rest = np.tile(np.deg2rad([fixtures.REST_POSTURE_DEG[j] for j in CANONICAL_JOINTS]), (500, 1))
    quiet = synthesize_emg(rest, NAMES, 100.0, subject, rng=np.random.default_rng(2)).uV
    spiky = dataclasses.replace(subject, spike_rate_hz=1.0, spike_uV=300.0)
    loud = synthesize_emg(rest, NAMES, 100.0, spiky, rng=np.random.default_rng(2)).uV
    assert np.abs(loud).max() > 5 * np.abs(quiet).max()


def test_motion_artefact_follows_activation_changes_only() -> None:
    g = ring_gains(16, 0.0, 3.0)
    steady = np.full((300, len(MUSCLES)), 0.2, np.float32)
    assert not np.any(motion_artefact(steady, 100.0, g, REFERENCE_GAIN, 50.0, np.random.default_rng(0)))
    ramp = steady.copy()
    ramp[100:150] = np.linspace(0.2, 0.5, 50)[:, None]
    a = motion_artefact(ramp, 100.0, g, REFERENCE_GAIN, 50.0, np.random.default_rng(0))
    b = motion_artefact(ramp, 100.0, g, REFERENCE_GAIN, 100.0, np.random.default_rng(0))
    assert a.shape == (300, 16) and a.dtype == np.float32
    np.testing.assert_allclose(b, 2 * a, rtol=1e-5)
    assert np.abs(a[:95]).max() == 0 and np.abs(a[100:150]).max() > 0
    assert not np.any(motion_artefact(ramp, 100.0, g, REFERENCE_GAIN, 0.0, np.random.default_rng(0)))


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"inter_electrode_mm": 0.0}, r"inter_electrode_mm must be finite and > 0 \(mm\), got 0.0"),
        ({"inter_electrode_mm": -10.0}, r"inter_electrode_mm must be finite and > 0 \(mm\), got -10.0"),
        ({"inter_electrode_mm": float("nan")}, r"inter_electrode_mm must be finite and > 0 \(mm\), got nan"),
        ({"inter_electrode_mm": "ten"}, r"inter_electrode_mm must be a number > 0 \(mm\), got 'ten'"),
        ({"length_constant_mm": 0.0}, r"length_constant_mm must be finite and > 0 \(mm\), got 0.0"),
        ({"length_constant_mm": -5.0}, r"length_constant_mm must be finite and > 0 \(mm\), got -5.0"),
        ({"length_constant_mm": float("inf")}, r"length_constant_mm must be finite and > 0 \(mm\), got inf"),
    ],
)
def test_bad_electrode_constants_are_rejected(kwargs: dict[str, object], match: str) -> None:
    with pytest.raises(InvalidInputError, match=match):
        bipolar_pickup(10.0, **kwargs)  # type: ignore[arg-type]
    with pytest.raises(InvalidInputError, match=match):
        ring_gains(16, 0.0, 3.0, **kwargs)  # type: ignore[arg-type]


@pytest.mark.parametrize("distance", [-1.0, float("nan")])
def test_bad_distances_are_rejected(distance: float) -> None:
    with pytest.raises(InvalidInputError, match=r"distance_mm must be finite and ≥ 0 \(mm\), got"):
        bipolar_pickup([5.0, distance])


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: ring_gains(0, 0.0, 3.0), r"n_channels must be a positive int, got 0"),
        (lambda: ring_gains(16, 0.0, -1.0), r"fat_mm must be within 0–40 mm, got -1.0"),
        (
            lambda: ring_gains(16, 0.0, 3.0, np.zeros(5)),
            r"angle_offsets_rad has shape \(5,\), expected \(24,\)",
        ),
    ],
)
def test_bad_ring_arguments_are_rejected(call, match: str) -> None:
    with pytest.raises(InvalidInputError, match=match):
        call()


@pytest.mark.parametrize(
    ("field", "value", "match"),
    [
        ("inter_electrode_mm", 0.0, r"SubjectModel.inter_electrode_mm must be > 0, got 0.0"),
        ("inter_electrode_mm", -3.0, r"SubjectModel.inter_electrode_mm must be > 0, got -3.0"),
        ("length_constant_mm", 0.0, r"SubjectModel.length_constant_mm must be > 0, got 0.0"),
        ("length_constant_mm", float("inf"), r"SubjectModel.length_constant_mm must be finite, got inf"),
        ("spike_rate_hz", -0.1, r"SubjectModel.spike_rate_hz must be ≥ 0, got -0.1"),
        ("spike_uV", -1.0, r"SubjectModel.spike_uV must be ≥ 0, got -1.0"),
        ("motion_artefact_uV", -2.0, r"SubjectModel.motion_artefact_uV must be ≥ 0, got -2.0"),
        ("motion_artefact_uV", float("nan"), r"SubjectModel.motion_artefact_uV must be ≥ 0, got nan"),
    ],
)
def test_bad_electrode_and_artefact_parameters_of_a_subject_are_rejected(
    field: str, value: float, match: str
) -> None:
    d = SubjectModel.sample(0, 0).to_dict()
    d[field] = value
    with pytest.raises(InvalidInputError, match=match):
        SubjectModel.from_dict(d)
