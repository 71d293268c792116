"""Tests of him.recognition.parallel and of the features on threads: same results as the serial loop,
bit for bit and in order; errors raised in the caller; Ctrl-C stops without running the rest."""

from __future__ import annotations

import signal
import threading
import time

import numpy as np
import pytest
from recognition_fixtures import make_recording

import him.recognition.parallel as parallel
from him.errors import InvalidInputError
from him.recognition.features import (
    TrialData,
    emg_trial_features,
    kinect_trial_features,
    trials_from_recording,
    window_matrix,
)
from him.recognition.parallel import available_cores, block_slices, busy_seconds, n_workers, thread_map


@pytest.fixture(scope="module")
def trials() -> list[TrialData]:
    return trials_from_recording(make_recording(0, motions=3, reps=3)).trials  # 9 trials, 2 frames each


@pytest.fixture
def small_blocks(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(parallel, "BLOCK_TRIALS", 2)  # 9 trials → 5 blocks over the threads


def _worker_threads() -> list[threading.Thread]:
    return [t for t in threading.enumerate() if t.name.startswith("him-worker")]


def test_n_workers_and_blocks() -> None:
    assert n_workers(None) == n_workers(-1) == available_cores() >= 1
    assert n_workers(1) == 1 and n_workers(3) == 3
    for bad in (0, -2, 1.5, True, "2"):
        with pytest.raises(InvalidInputError, match=r"n_jobs must be None or -1 .* got"):
            n_workers(bad)
    assert block_slices(5, 2) == [slice(0, 2), slice(2, 4), slice(4, 5)] and block_slices(0, 2) == []
    assert busy_seconds([]) == 0.0
    # [0, 2] ∪ [1, 3] ∪ [5, 6] ∪ [5.5, 5.8] = 3 + 1
    assert busy_seconds([(5.0, 6.0), (0.0, 2.0), (1.0, 3.0), (5.5, 5.8)]) == pytest.approx(4.0)


def test_thread_map_keeps_order_whatever_finishes_first() -> None:
    def slow_first(i: int) -> int:
        time.sleep(0.02 if i % 3 == 0 else 0.0)
        return i * i

    items = list(range(23))
    for n_jobs in (1, 2, 4):
        assert thread_map(slow_first, items, n_jobs) == [i * i for i in items]
    assert thread_map(slow_first, [], 2) == []
    assert not _worker_threads()


def test_thread_map_raises_the_first_error_in_order_and_runs_no_later_item() -> None:
    started: list[int] = []

    def work(i: int) -> int:
        started.append(i)
        if i in (5, 3):  # 5 fails first in time, 3 first in order
            time.sleep(0.05 if i == 3 else 0.0)
            raise InvalidInputError(f"item {i} is bad")
        return i

    with pytest.raises(InvalidInputError, match=r"^item 3 is bad$"):
        thread_map(work, range(40), 2)
    assert max(started) < 3 + 2 * 2 + 2  # items handed out at most 2 × threads ahead
    assert not _worker_threads()


@pytest.mark.skipif(not hasattr(signal, "pthread_kill"), reason="needs POSIX signals")
def test_ctrl_c_stops_the_pool_after_the_running_items() -> None:
    started: list[int] = []
    main = threading.main_thread().ident

    def work(i: int) -> int:
        started.append(i)
        if i == 1:
            time.sleep(0.05)  # the pool is up
            signal.pthread_kill(main, signal.SIGINT)  # Ctrl-C while the caller waits for item 0
        time.sleep(0.2)
        return i

    t0 = time.perf_counter()
    with pytest.raises(KeyboardInterrupt):
        thread_map(work, range(100), 2)
    assert time.perf_counter() - t0 < 1.0  # not 100 × 0.2 s / 2: the queued items were dropped
    assert len(started) <= 4
    assert not _worker_threads()  # the threads finished their item and are gone


def test_kinect_features_on_threads_are_the_serial_ones(trials, small_blocks) -> None:
    serial = kinect_trial_features(trials)
    assert serial[:, -1].min() > 0  # every trial has a hand: the rows are not trivial zeros
    for n_jobs in (2, 3, None):
        got = kinect_trial_features(trials, n_jobs=n_jobs, progress=True)
        assert got.tobytes() == serial.tobytes()
    assert kinect_trial_features([], n_jobs=2).shape == (0, serial.shape[1])


def test_emg_and_window_features_on_threads_are_the_serial_ones(trials, small_blocks) -> None:
    serial = emg_trial_features(trials)
    assert emg_trial_features(trials, n_jobs=2).tobytes() == serial.tobytes()
    for modality in ("semg", "hybrid"):
        X, owner = window_matrix(trials, 0.2, 0.05, modality=modality)
        Y, own2 = window_matrix(trials, 0.2, 0.05, modality=modality, n_jobs=2, progress=True)
        assert Y.tobytes() == X.tobytes() and np.array_equal(own2, owner)
        assert owner[0] == 0 and owner[-1] == len(trials) - 1


def test_an_error_in_a_later_block_names_its_trial_in_the_whole_list(trials, small_blocks) -> None:
    bad = list(trials)
    bad[7] = bad[7]._replace(intrinsics=None)
    bad[8] = bad[8]._replace(emg_uV=np.full((600, 8), np.nan, np.float32))
    with pytest.raises(InvalidInputError, match=r"^trial 7 has 2 depth frames but no camera intrinsics$"):
        kinect_trial_features(bad, n_jobs=2)
    with pytest.raises(InvalidInputError, match=r"^trial 8: "):
        emg_trial_features(bad, n_jobs=2)
    with pytest.raises(InvalidInputError, match=r"^trial 7 has 2 depth frames but no camera intrinsics$"):
        window_matrix(bad[:8], 0.2, 0.05, modality="kinect", n_jobs=2)
    with pytest.raises(InvalidInputError, match="n_jobs must be"):
        kinect_trial_features(trials, n_jobs=0)
