"""Tests of the synthetic sEMG generator: him.emg.synth, him.emg.subject, him.emg.muscles."""

from __future__ import annotations

import importlib.util
import json
import logging
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.signal import welch

from him.emg.muscles import MUSCLE_NAMES, MUSCLES, action_matrices, ring_gains
from him.emg.subject import DIFFICULTY_PRESETS, SubjectModel
from him.emg.synth import SCALE_UV, EMGSignal, activation_dynamics, synthesize_emg
from him.errors import InvalidInputError
from him.joints import CANONICAL_JOINTS

_spec = importlib.util.spec_from_file_location(
    "emg_motion_fixtures", Path(__file__).parents[2] / "emg_motion_fixtures.py"
)
assert _spec is not None and _spec.loader is not None
fixtures = importlib.util.module_from_spec(_spec)
sys.modules.setdefault("emg_motion_fixtures", fixtures)
_spec.loader.exec_module(fixtures)

FS_J = fixtures.FS_JOINTS
NAMES = list(CANONICAL_JOINTS)


@pytest.fixture(scope="module")
def subject() -> SubjectModel:
    return SubjectModel.sample(0, 11)


def _rest(k: int = 300) -> np.ndarray:
    return np.tile(np.deg2rad([fixtures.REST_POSTURE_DEG[j] for j in CANONICAL_JOINTS]), (k, 1))


def _rms(x: np.ndarray) -> np.ndarray:
    return np.sqrt(np.mean(x.astype(np.float64) ** 2, axis=0))


def _synth(q: np.ndarray, subject: SubjectModel, seed: int = 0, **kw: object) -> EMGSignal:
    return synthesize_emg(q, NAMES, FS_J, subject, rng=np.random.default_rng(seed), **kw)


def test_shape_dtype_and_scale(subject: SubjectModel) -> None:
    q = fixtures.motion_trajectory(0, np.random.default_rng(1))
    sig = _synth(q, subject)
    assert sig.counts.dtype == np.int16
    assert sig.counts.shape == (round(q.shape[0] * 4000 / FS_J), 16)
    assert sig.scale_uV == pytest.approx(22_000 / 65_536) == SCALE_UV
    assert sig.fs == 4000.0 and sig.fs_activation == FS_J
    assert sig.activation.dtype == np.float32 and sig.activation.shape == (q.shape[0], len(MUSCLES))
    assert sig.activation.min() >= 0.0 and sig.activation.max() <= 1.0
    np.testing.assert_allclose(sig.uV, sig.counts * sig.scale_uV, rtol=1e-6)
    short = synthesize_emg(q[:37], NAMES, 100.0, subject, rng=np.random.default_rng(0), fs=2000.0)
    assert short.counts.shape == (740, 16)


def test_deterministic_for_a_seed_and_different_for_another(subject: SubjectModel) -> None:
    q = fixtures.motion_trajectory(3, np.random.default_rng(2))
    a, b, c = _synth(q, subject, 5), _synth(q, subject, 5), _synth(q, subject, 6)
    np.testing.assert_array_equal(a.counts, b.counts)
    np.testing.assert_array_equal(a.activation, b.activation)
    assert np.mean(a.counts != c.counts) > 0.5


def test_joint_column_order_does_not_matter(subject: SubjectModel) -> None:
    q = fixtures.motion_trajectory(1, np.random.default_rng(3))
    perm = np.random.default_rng(0).permutation(20)
    a = _synth(q, subject, 9)
    b = synthesize_emg(q[:, perm], [NAMES[i] for i in perm], FS_J, subject, rng=np.random.default_rng(9))
    np.testing.assert_array_equal(a.counts, b.counts)


def test_rest_rms_is_a_few_uV_and_activity_tens_to_hundreds(subject: SubjectModel) -> None:
    rest = _rms(_synth(_rest(), subject).uV)
    assert np.all((rest > 2.0) & (rest < 10.0)), rest
    active = np.array(
        [_rms(_synth(fixtures.motion_trajectory(m, np.random.default_rng(m)), subject).uV) for m in (0, 2, 7)]
    )
    assert active.max() > 100.0 and active.max() < 1000.0
    assert np.all(active.max(axis=0) > 15.0) and np.all(active.max(axis=0) > 5 * rest)


def test_median_frequency_of_activity_is_60_to_130_hz(subject: SubjectModel) -> None:
    uv = _synth(fixtures.motion_trajectory(2, np.random.default_rng(4)), subject).uV
    f, p = welch(uv, fs=4000.0, nperseg=1024, axis=0)
    c = np.cumsum(p, axis=0)
    mdf = f[np.argmax(c >= c[-1] / 2, axis=0)]
    assert np.all((mdf >= 60.0) & (mdf <= 130.0)), mdf


def test_torques_add_to_the_demand_of_the_muscles_that_produce_them(subject: SubjectModel) -> None:
    q = _rest(200)
    tau = np.zeros_like(q)
    tau[50:150, NAMES.index("index_pip")] = 0.6  # N·m, flexion
    base = _synth(q, subject, 1)
    zero = _synth(q, subject, 1, torques=np.zeros_like(q))
    np.testing.assert_array_equal(base.counts, zero.counts)
    loaded = _synth(q, subject, 1, torques=tau)
    fds, edc = MUSCLE_NAMES.index("FDS_index"), MUSCLE_NAMES.index("EDC_index")
    assert loaded.activation[100, fds] > 5 * base.activation[100, fds]
    assert loaded.activation[100, fds] > 3 * loaded.activation[100, edc]
    assert _rms(loaded.uV[4000:6000]).max() > 3 * _rms(base.uV[4000:6000]).max()


def test_activation_dynamics_rise_fast_and_fall_slowly() -> None:
    u = np.zeros((200, 1))
    u[1:100] = 1.0
    a = activation_dynamics(u, 1000.0, 0.015, 0.050)
    assert a[0, 0] == 0.0
    assert a[15, 0] == pytest.approx(1 - np.exp(-1.0), rel=1e-9)  # one τ_act after the step
    assert a[99 + 50, 0] == pytest.approx(a[99, 0] * np.exp(-1.0), rel=1e-9)  # one τ_deact after release


def test_ring_gains_decay_with_angular_distance_and_depth() -> None:
    g = ring_gains(16, 0.0, 3.0)
    edc, fdp = MUSCLE_NAMES.index("EDC_middle"), MUSCLE_NAMES.index("FDP_middle")
    nearest = int(np.argmax(g[:, edc]))
    assert nearest == 7  # 168° sits closest to the electrode at 157.5°
    assert g[nearest, edc] > g[(nearest + 1) % 16, edc] > g[(nearest + 4) % 16, edc]
    assert g[:, edc].max() > 2 * g[:, fdp].max()  # deep muscle, weaker and blurred
    rotated = ring_gains(16, 2 * np.pi / 16, 3.0)
    np.testing.assert_allclose(rotated, np.roll(g, -1, axis=0))
    flex, ext, stab = action_matrices()
    assert flex[MUSCLE_NAMES.index("FDP_index"), NAMES.index("index_dip")] == 1.0
    assert ext[MUSCLE_NAMES.index("EPL"), NAMES.index("thumb_ip")] == 1.0
    assert stab[MUSCLE_NAMES.index("ECRB"), 0] > stab[MUSCLE_NAMES.index("ECRB"), 1]


def test_subjects_differ_and_the_same_id_and_seed_repeat() -> None:
    a, b, c = SubjectModel.sample(0, 3), SubjectModel.sample(0, 3), SubjectModel.sample(1, 3)
    assert a == b and a != c
    assert a.ring_rotation_rad != c.ring_rotation_rad and a.muscle_gains != c.muscle_gains
    g = SubjectModel.sample(4, np.random.default_rng(0), "hard", n_channels=8)
    assert g.subject_id == 4 and g.difficulty == "hard" and len(g.channel_gains) == 8
    sig = synthesize_emg(_rest(50), NAMES, FS_J, g, rng=np.random.default_rng(0))
    assert sig.counts.shape == (2000, 8)
    easy = [SubjectModel.sample(i, 0, "easy").ring_rotation_rad for i in range(30)]
    hard = [SubjectModel.sample(i, 0, "hard").ring_rotation_rad for i in range(30)]
    assert np.std(hard) > 2 * np.std(easy)


def test_to_dict_from_dict_round_trip_through_json() -> None:
    s = SubjectModel.sample(2, 5, "easy")
    d = json.loads(json.dumps(s.to_dict()))
    assert SubjectModel.from_dict(d) == s
    d["channel_gains"] = np.asarray(d["channel_gains"])  # as read back from HDF5 attributes
    d["difficulty"] = b"easy"
    assert SubjectModel.from_dict(d) == s


def test_similar_motions_are_similar_and_the_set_is_separable_but_not_trivially() -> None:
    subjects = [SubjectModel.sample(i, 2) for i in range(3)]
    x, y, g = fixtures.trial_rms(subjects, 6, np.random.default_rng(2))
    patterns = np.array([np.log(x[(y == m) & (g == 0)]).mean(axis=0) for m in range(10)])
    corr = np.corrcoef(patterns - patterns.mean(axis=0))
    thumb_index = corr[0, [3, 5, 6]].mean()  # pinch vs twiddle, radial_roll, index_roll
    all_fingers = corr[0, [2, 7]].mean()  # pinch vs squeeze, full_roll
    assert thumb_index > 0.6 and thumb_index > all_fingers + 0.8
    within, cross = fixtures.svc_accuracies(x, y, g)
    assert 0.4 < within < 1.0
    assert cross < within - 0.1


def test_clipping_saturates_counts_and_logs(subject: SubjectModel, caplog: pytest.LogCaptureFixture) -> None:
    d = subject.to_dict()
    d["mains_amplitudes_uV"] = [20_000.0] * 16
    loud = SubjectModel.from_dict(d)
    with caplog.at_level(logging.WARNING, logger="him.emg.synth"):
        sig = _synth(_rest(10), loud)
    assert sig.counts.max() == 32767 and sig.counts.min() == -32768
    assert "clipped" in caplog.text


@pytest.mark.parametrize(
    ("mutate", "match"),
    [
        (lambda q, n: (q[:, :19], n[:19]), "missing joint"),
        (lambda q, n: (q, [*n[:19], "wrist_flex"]), "unknown joint name"),
        (lambda q, n: (q[:, 0], n), "must be 2-D"),
        (lambda q, n: (q[:, :5], n), "5 columns but 20 joint names"),
        (lambda q, n: (np.where(np.arange(20) == 3, np.nan, q), n), r"nan at sample 0, joint 'thumb_ip'"),
    ],
)
def test_bad_joint_trajectories_are_rejected(subject: SubjectModel, mutate, match: str) -> None:
    q, n = mutate(_rest(20), NAMES)
    with pytest.raises(InvalidInputError, match=match):
        synthesize_emg(q, n, FS_J, subject, rng=np.random.default_rng(0))


def test_bad_rates_rng_and_torques_are_rejected(subject: SubjectModel) -> None:
    q, rng = _rest(20), np.random.default_rng(0)
    with pytest.raises(InvalidInputError, match=r"fs_joints must be finite and > 0, got 0"):
        synthesize_emg(q, NAMES, 0, subject, rng=rng)
    with pytest.raises(InvalidInputError, match=r"fs must be finite and > 0, got -4000"):
        synthesize_emg(q, NAMES, FS_J, subject, rng=rng, fs=-4000)
    with pytest.raises(InvalidInputError, match=r"fs must be ≥ 1000 Hz .* got 500"):
        synthesize_emg(q, NAMES, FS_J, subject, rng=rng, fs=500)
    with pytest.raises(InvalidInputError, match=r"rng must be a numpy.random.Generator, got int"):
        synthesize_emg(q, NAMES, FS_J, subject, rng=0)  # type: ignore[arg-type]
    with pytest.raises(InvalidInputError, match=r"subject must be a SubjectModel, got dict"):
        synthesize_emg(q, NAMES, FS_J, subject.to_dict(), rng=rng)  # type: ignore[arg-type]
    with pytest.raises(InvalidInputError, match=r"torques: .*nan at sample 2, joint 'index_mcp'"):
        tau = np.zeros_like(q)
        tau[2, NAMES.index("index_mcp")] = np.nan
        synthesize_emg(q, NAMES, FS_J, subject, rng=rng, torques=tau)
    with pytest.raises(InvalidInputError, match=r"torques have 10 samples but joints have 20"):
        synthesize_emg(q, NAMES, FS_J, subject, rng=rng, torques=q[:10])
    with pytest.raises(InvalidInputError, match=r"shorter than one EMG sample"):
        synthesize_emg(q[:1], NAMES, 1e5, subject, rng=rng)


@pytest.mark.parametrize("n_channels", [0, -3, 2.5, True, "16"])
def test_n_channels_must_be_a_positive_int(n_channels: object) -> None:
    with pytest.raises(InvalidInputError, match=r"n_channels must be a positive int, got"):
        SubjectModel.sample(0, 0, n_channels=n_channels)  # type: ignore[arg-type]


def test_bad_subject_arguments_are_rejected(subject: SubjectModel) -> None:
    with pytest.raises(
        InvalidInputError, match=r"unknown difficulty 'brutal'; expected one of: easy, default, hard"
    ):
        SubjectModel.sample(0, 0, "brutal")
    assert tuple(DIFFICULTY_PRESETS) == ("easy", "default", "hard")
    with pytest.raises(InvalidInputError, match=r"subject_id must be an int ≥ 0, got -1"):
        SubjectModel.sample(-1, 0)
    with pytest.raises(InvalidInputError, match=r"seed must be an int ≥ 0 or a numpy Generator, got 'x'"):
        SubjectModel.sample(0, "x")  # type: ignore[arg-type]
    d = subject.to_dict()
    del d["fat_mm"]
    d["colour"] = "blue"
    with pytest.raises(InvalidInputError, match=r"missing key\(s\) \[fat_mm\], unknown key\(s\) \[colour\]"):
        SubjectModel.from_dict(d)
    d = subject.to_dict()
    d["channel_gains"] = d["channel_gains"][:3]
    with pytest.raises(InvalidInputError, match=r"channel_gains has 3 values, expected 16"):
        SubjectModel.from_dict(d)
    d = subject.to_dict()
    d["spectral_scale"] = 0.0
    with pytest.raises(InvalidInputError, match=r"spectral_scale must be > 0, got 0.0"):
        SubjectModel.from_dict(d)


@pytest.mark.parametrize("seed, fs", [(0, 4000.0), (3, 2000.0), (5, 1000.0)])
def test_compiled_synthesis_is_the_numpy_arithmetic_bit_for_bit(
    seed: int, fs: float, monkeypatch: pytest.MonkeyPatch
) -> None:
    from him.emg import synth_kernels

    if synth_kernels.compiled() is None:
        pytest.skip("numba is not installed")
    subject = SubjectModel.sample(seed, 11, difficulty="hard")
    q = fixtures.motion_trajectory(seed % 10, np.random.default_rng(seed))
    kw = {"rng": np.random.default_rng(seed), "fs": fs}
    fast = synthesize_emg(q, NAMES, FS_J, subject, **kw)
    monkeypatch.setattr(synth_kernels, "compiled", lambda: None)
    kw["rng"] = np.random.default_rng(seed)
    slow = synthesize_emg(q, NAMES, FS_J, subject, **kw)
    assert np.abs(fast.counts).max() > 100  # a signal, not silence
    assert fast.counts.tobytes() == slow.counts.tobytes()
    assert fast.activation.tobytes() == slow.activation.tobytes()
