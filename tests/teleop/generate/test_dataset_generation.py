"""Data-set generation through the demonstrator: format, determinism, refusals, failures, Dask."""

from __future__ import annotations

import numpy as np
import pytest
import threadpoolctl

from him import InvalidInputError
from him.data import is_dataset, open_dataset, read_recording
from him.motions import REST_LABEL
from teleop.generate import dataset as dataset_mod
from teleop.generate.dataset import generate_dataset
from teleop.generate.demonstrator import plan_session, simulate_session
from teleop.generate.protocol import Protocol, get_preset

TINY = Protocol("tiny", n_subjects=2, repetitions=1, motions=(0, 7), rest_s=0.5, lead_in_s=0.5)


@pytest.fixture(scope="module")
def session():
    return simulate_session(TINY, 0, seed=3)


def test_session_ground_truth(session):
    rec = session
    assert rec.fs == 4000 and rec.n_channels == 16 and rec.emg.dtype == np.int16
    assert rec.n_trials == 2 and list(rec.trials["motion"]) == [0, 7]
    for k, tr in enumerate(rec.trials):
        assert np.all(rec.emg_label[tr["start"] : tr["stop"]] == tr["motion"])
        assert np.all(rec.emg_trial[tr["start"] : tr["stop"]] == k)
    assert rec.emg_label[: rec.trials["start"][0]].max() == REST_LABEL
    assert rec.depth.shape == (4, 200, 200) and rec.rgb.shape == (4, 200, 200, 3)
    assert list(rec.frame_trial) == [0, 0, 1, 1]
    # key frames lie inside their trials on the EMG clock
    for t, k in zip(rec.frame_t, rec.frame_trial, strict=True):
        tr = rec.trials[k]
        assert tr["start"] / rec.fs < t < tr["stop"] / rec.fs
    assert rec.joints.shape[1] == 20 and np.isfinite(rec.joints).all()
    assert rec.attrs["ik_tip_error_max_m"] < 0.005
    # the hand is seen: most of the crop centre has a reading
    centre = rec.depth[:, 80:120, 80:120]
    assert (centre > 0).mean() > 0.8 and 500 < np.median(centre[centre > 0]) < 1100


def test_emg_is_active_during_trials(session):
    u = session.emg_uV()
    rest = np.sqrt(np.mean(u[session.emg_label == REST_LABEL] ** 2))
    active = np.sqrt(np.mean(u[session.emg_label >= 0] ** 2))
    assert active > 3 * rest


def test_session_is_deterministic_and_seed_dependent(session):
    again = simulate_session(TINY, 0, seed=3)
    np.testing.assert_array_equal(again.emg, session.emg)
    np.testing.assert_array_equal(again.depth, session.depth)
    other = plan_session(TINY, 0, seed=4)
    assert other.hand_length != plan_session(TINY, 0, seed=3).hand_length


def test_subjects_differ_in_hand_style_and_wrist_pose():
    a, b = plan_session(TINY, 0, seed=3), plan_session(TINY, 1, seed=3)
    assert a.hand_length != b.hand_length and a.skin_rgb != b.skin_rgb
    assert (a.amplitude_bias, a.speed_bias) != (b.amplitude_bias, b.speed_bias)
    assert a.trials[0].wrist_rpy != b.trials[0].wrist_rpy
    # the per-trial wrist pose varies around the subject's own, much less than between subjects
    rpy = np.array(
        [[t.wrist_rpy for t in plan_session(TINY.replace(repetitions=20), s, 3).trials] for s in range(6)]
    )
    assert rpy.std(axis=1).mean() < rpy.mean(axis=1).std(axis=0).mean()


def test_generate_writes_a_dataset(tmp_path):
    out = tmp_path / "ds"
    res = generate_dataset(TINY, out, seed=1, n_jobs=2, progress=False)
    assert is_dataset(out) and len(res.files) == 2
    ds = open_dataset(out, verify=True)
    assert ds.subject_ids == (0, 1)
    rec = read_recording(out / res.files[1].file)
    assert rec.subject_id == 1 and rec.attrs["seed"] == 1
    assert not list(tmp_path.glob(".ds.partial-*")), "the staging directory must be removed"


def test_generate_refuses_foreign_directory(tmp_path):
    out = tmp_path / "notes"
    out.mkdir()
    (out / "thesis.txt").write_text("precious")
    with pytest.raises(InvalidInputError, match="is not empty and is not a data set; pass --overwrite"):
        generate_dataset(TINY, out, progress=False)
    assert (out / "thesis.txt").read_text() == "precious"


def test_generate_refuses_existing_dataset_without_overwrite(tmp_path):
    out = tmp_path / "ds"
    small = TINY.replace(n_subjects=1, motions=(0,))
    generate_dataset(small, out, progress=False)
    with pytest.raises(InvalidInputError, match="already holds a data set; pass --overwrite"):
        generate_dataset(small, out, progress=False)
    generate_dataset(small, out, seed=5, overwrite=True, progress=False)
    assert open_dataset(out).manifest.seed == 5


def test_interrupted_generation_leaves_no_files_and_keeps_the_old_dataset(tmp_path, monkeypatch):
    out = tmp_path / "ds"
    small = TINY.replace(n_subjects=1, motions=(0,))
    generate_dataset(small, out, progress=False)
    before = sorted(p.name for p in out.iterdir())

    def boom(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(dataset_mod, "generate_subject", boom)
    with pytest.raises(KeyboardInterrupt):
        generate_dataset(small.replace(n_subjects=2), out, overwrite=True, n_jobs=1, progress=False)
    assert sorted(p.name for p in out.iterdir()) == before
    assert is_dataset(out)
    assert not list(tmp_path.glob(".ds.partial-*"))


def test_presets_and_protocol_validation():
    assert get_preset("paper").n_subjects == 10 and get_preset("paper").rest_s == 5.0
    with pytest.raises(InvalidInputError, match="unknown preset 'huge'; expected one of: paper, mini"):
        get_preset("huge")
    with pytest.raises(InvalidInputError, match="repetitions must be a positive integer"):
        TINY.replace(repetitions=0)
    with pytest.raises(InvalidInputError, match="unknown frames mode 'some'"):
        TINY.replace(frames="some")
    with pytest.raises(InvalidInputError, match="unknown motion 'wave'"):
        TINY.replace(motions=("wave",))
    with pytest.raises(InvalidInputError, match="emg_fs must be finite and > 0"):
        TINY.replace(emg_fs=0)


def test_all_frames_mode_keeps_30_fps():
    p = TINY.replace(n_subjects=1, motions=(0,), frames="all", store_rgb=False)
    rec = simulate_session(p, 0, seed=0)
    duration = (rec.trials["stop"][0] - rec.trials["start"][0]) / rec.fs
    assert rec.rgb is None
    assert abs(rec.n_frames - duration * 30) <= 1
    np.testing.assert_allclose(np.diff(rec.frame_t), 1 / 30, atol=1e-9)


@pytest.mark.slow
def test_generate_on_a_local_dask_cluster(tmp_path):
    distributed = pytest.importorskip("distributed")
    small = TINY.replace(n_subjects=2, motions=(0,))
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, host="127.0.0.1", dashboard_address=None, processes=True
    ) as cluster:
        res = generate_dataset(small, tmp_path / "ds", scheduler=cluster.scheduler_address, progress=False)
    assert [e.subject_id for e in res.files] == [0, 1]
    # Dask's workers run BLAS on one thread (threads_per_worker=1); a multi-threaded BLAS sums in another
    # order, which moves a few samples across a rounding boundary. Same arithmetic, same data:
    with threadpoolctl.threadpool_limits(1):
        local = generate_dataset(small, tmp_path / "local", n_jobs=1, progress=False)
    a = read_recording(tmp_path / "ds" / res.files[0].file)
    b = read_recording(tmp_path / "local" / local.files[0].file)
    np.testing.assert_array_equal(a.emg, b.emg)


def test_unreachable_scheduler(tmp_path):
    pytest.importorskip("distributed")
    with pytest.raises(InvalidInputError, match="cannot reach the Dask scheduler"):
        generate_dataset(TINY, tmp_path / "ds", scheduler="tcp://127.0.0.1:1", progress=False)
