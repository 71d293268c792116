"""The experiment's reading, segmentation and features on threads (n_jobs): the serial results, bit for
bit; a worker's error raised in the caller."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import joblib
import numpy as np
import pytest
from recognition_fixtures import make_recording

import him.recognition.parallel as parallel
from him.data import manifest_entry, open_dataset, recording_filename, write_manifest, write_recording
from him.errors import DataFormatError
from him.evaluation import ExperimentConfig, run_experiment
from him.recognition.trials import read_trials

FAST = {"protocols": ("within",), "classifiers": ("adag",), "n_orders": 0, "n_splits": 2}


@pytest.fixture(scope="module")
def dataset(tmp_path_factory: pytest.TempPathFactory) -> Path:
    directory = tmp_path_factory.mktemp("data") / "threads"
    directory.mkdir()
    entries = []
    for s in range(3):
        rec = make_recording(s, motions=3, reps=4)
        rec = dataclasses.replace(rec, attrs={**rec.attrs, "session": 1 + s % 2})
        entries.append(manifest_entry(write_recording(directory / recording_filename(s), rec), rec))
    write_manifest(directory, entries, preset="tiny", seed=0, generator_version="test")
    return directory


def test_read_trials_on_threads_gives_the_serial_trials(dataset: Path) -> None:
    ds = open_dataset(dataset)
    serial = read_trials(ds, source="segmentation", n_jobs=1)
    threaded = read_trials(ds, source="segmentation", n_jobs=3, progress=True)
    assert [r.subject_id for r in threaded] == [0, 1, 2] and [r.attrs["session"] for r in threaded] == [
        1,
        2,
        1,
    ]
    for a, b in zip(serial, threaded, strict=True):
        assert a.trials.labels.tolist() == b.trials.labels.tolist() and len(a.trials.trials) == 12
        for x, y in zip(a.trials.trials, b.trials.trials, strict=True):
            assert x.emg_uV.tobytes() == y.emg_uV.tobytes() and x.depth.tobytes() == y.depth.tobytes()
        assert b.segmentation[0] < b.segmentation[1]
    assert all(r.segmentation is None for r in read_trials(ds, n_jobs=2))  # source="trials": not segmented


@pytest.mark.parametrize(
    "kw",
    [{}, {"mode": "window", "step_s": 0.1, "modalities": ("kinect",), "classifiers": ("adag",)}],
    ids=["trial", "window"],
)
def test_experiment_on_threads_is_the_serial_one(
    dataset: Path, kw: dict, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(parallel, "BLOCK_TRIALS", 5)  # 36 trials: blocks on both threads
    cfg = ExperimentConfig(n_jobs=1, **{**FAST, **kw})
    serial = run_experiment(dataset, cfg)
    with joblib.parallel_config(backend="threading"):  # the folds too on threads: no worker processes
        threaded = run_experiment(dataset, dataclasses.replace(cfg, n_jobs=2))
    assert len(serial.records) == len(threaded.records) > 0
    for a, b in zip(serial.records, threaded.records, strict=True):
        assert (a.protocol, a.modality, a.classifier, a.fold) == (
            b.protocol,
            b.modality,
            b.classifier,
            b.fold,
        )
        assert np.array_equal(a.test_index, b.test_index) and np.array_equal(a.y_pred, b.y_pred)
    assert np.array_equal(serial.trials.subject, threaded.trials.subject)
    assert threaded.timing.segmentation_s > 0 and threaded.timing.kinect_features_s > 0


def test_a_recording_that_fails_in_a_worker_raises_in_the_caller(dataset: Path) -> None:
    ds = open_dataset(dataset)

    class Broken:
        def __len__(self) -> int:
            return len(ds)

        def read(self, i: int, *, load_frames: bool = True):
            if i == 1:
                raise DataFormatError(f"subject_{i:02d}.h5: not a readable recording")
            return ds.read(i, load_frames=load_frames)

    with pytest.raises(DataFormatError, match=r"^subject_01\.h5: not a readable recording$"):
        read_trials(Broken(), n_jobs=2)
