"""Window mode: the (C, γ) search sees every k-th window of each training trial (``search_stride``)."""

from __future__ import annotations

import dataclasses
import re

import numpy as np
import pytest
from recognition_fixtures import make_recording

import him.evaluation.experiment as experiment
from him.cli.app import main
from him.errors import InvalidInputError
from him.evaluation import ExperimentConfig, run_experiment
from him.evaluation.windows import search_stride, search_windows


def test_search_windows_keeps_every_kth_window_of_each_trial() -> None:
    stream = np.repeat([7, 3, 5], [9, 4, 1])  # trials of 9, 4 and 1 windows, contiguous
    keep = search_windows(stream, 4)
    assert keep.tolist() == [0, 4, 8, 9, 13]  # each trial from its own first window
    assert search_windows(stream, 1).tolist() == list(range(14))
    assert search_windows(np.array([], dtype=int), 3).size == 0
    # every trial keeps ceil(n / k) windows, at least one
    assert np.bincount(np.unique(stream, return_inverse=True)[1][keep]).tolist() == [1, 1, 3]


def test_search_stride_default_is_non_overlapping() -> None:
    assert search_stride(0.2, 0.05) == 4
    assert search_stride(0.2, 0.2) == 1
    assert search_stride(0.2, 0.5) == 1
    assert search_stride(0.2, 0.05, 2) == 2


@pytest.mark.parametrize("bad", [0, -1, 1.5, "2", True])
def test_bad_strides_are_refused(bad) -> None:
    message = r"search_stride must be None \(non-overlapping windows\) or an integer >= 1 .* got "
    with pytest.raises(InvalidInputError, match=message + re.escape(repr(bad))):
        ExperimentConfig(mode="window", search_stride=bad)
    with pytest.raises(InvalidInputError, match=message):
        search_windows(np.zeros(3), bad)


def test_stride_needs_window_mode() -> None:
    with pytest.raises(
        InvalidInputError,
        match=r"search_stride=2 subsamples the windows of the search; it needs mode='window' "
        r"\(--mode window\), got mode='trial'",
    ):
        ExperimentConfig(search_stride=2)


def _session(subject: int, number: int):
    rec = make_recording(subject + 10 * number, motions=3, reps=3, frames=False)
    return dataclasses.replace(rec, subject_id=subject, attrs={**rec.attrs, "session": number})


@pytest.mark.parametrize(("stride", "per_trial"), [(None, 3), (2, 5), (1, 9)])
def test_search_subsample_keeps_whole_trials_and_the_final_fit_every_window(
    monkeypatch, stride, per_trial
) -> None:
    seen, fits = [], []
    real_search, real_ovo = experiment.grid_search, experiment.make_ovo

    def spy(X, y, **kw):
        seen.append((X.shape[0], y, kw["groups"]))
        return real_search(X, y, **{**kw, "refine_rounds": 0}, C_exponents=[0], gamma_exponents=[-5])

    class Ovo:
        def __init__(self, **kw):
            self.svc = real_ovo(**kw)

        def fit(self, X, y):
            fits.append(X.shape[0])
            return self.svc.fit(X, y)

    monkeypatch.setattr(experiment, "grid_search", spy)
    monkeypatch.setattr(experiment, "make_ovo", Ovo)
    cfg = ExperimentConfig(
        protocols=("cross-session",),
        mode="window",
        grid_search=True,
        search_stride=stride,
        modalities=("semg",),
        classifiers=("ovo",),
        n_orders=0,
    )
    run_experiment([_session(0, k) for k in (1, 2)], cfg)
    # 9 training trials (3 motions × 3) of 9 windows (0.6 s, 0.2 s windows every 0.05 s)
    ((n, y, groups),) = seen
    assert n == 9 * per_trial and groups.shape == (n,)
    assert np.array_equal(np.bincount(groups), np.full(9, per_trial))  # every trial, whole
    assert all(np.unique(y[groups == g]).size == 1 for g in range(9))
    assert fits == [81]  # the final fit: every window


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--mode", "window", "--search-stride", "0"], r"argument --search-stride: expected an integer >= 1"),
        (["--mode", "window", "--search-stride", "x"], "argument --search-stride: expected an integer"),
        (["--search-stride", "2"], "search_stride=2 subsamples the windows of the search; it needs"),
    ],
)
def test_cli_refuses_bad_strides(tmp_path, monkeypatch, capsys, extra, message) -> None:
    def never(*args, **kwargs):
        raise AssertionError("the experiment ran before the arguments were checked")

    monkeypatch.setattr("him.evaluation.experiment.run_experiment", never)
    try:
        code = main(["experiment", str(tmp_path), "--out", str(tmp_path / "r"), *extra])
    except SystemExit as exc:
        code = exc.code
    err = capsys.readouterr().err
    assert code == 2 and re.search(message, err) and "Traceback" not in err, err
