"""ExperimentConfig refuses bad numbers on construction, and the report target is checked before a run."""

from __future__ import annotations

from pathlib import Path

import pytest

from him.errors import InvalidInputError
from him.evaluation.report import check_report_target
from him.evaluation.results import ExperimentConfig


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"n_jobs": 0}, r"n_jobs must be None \(one worker\), -1 \(one per core\) or an integer >= 1, got 0"),
        ({"n_jobs": -2}, "n_jobs must be None .* got -2"),
        ({"n_jobs": 1.5}, "n_jobs must be None .* got 1.5"),
        ({"n_jobs": "2"}, "n_jobs must be None .* got '2'"),
        ({"n_jobs": True}, "n_jobs must be None .* got True"),
        ({"random_state": -1}, r"random_state must be None or an integer in \[0, 2\*\*32 - 1\], got -1"),
        ({"random_state": 2**32}, r"random_state must be .* got 4294967296"),
        ({"random_state": 0.5}, r"random_state must be .* got 0.5"),
        ({"random_state": "0"}, r"random_state must be .* got '0'"),
        ({"n_splits": 5.0}, "n_splits must be None or an integer >= 2, got 5.0"),
        ({"n_splits": "5"}, "n_splits must be None or an integer >= 2, got '5'"),
        ({"n_orders": "3"}, "n_orders must be an integer >= 0, got '3'"),
        ({"C": 0.0}, "C must be finite and > 0, got 0.0"),
        ({"C": float("inf")}, "C must be finite and > 0, got inf"),
        ({"gamma": "big"}, "gamma must be a number > 0, 'scale' or 'auto', got 'big'"),
        ({"gamma": -1.0}, "gamma must be finite and > 0, got -1.0"),
        ({"zc_eps_uV": -0.5}, "zc_eps_uV must be finite and >= 0, got -0.5"),
        ({"ssc_eps_uV": None}, "ssc_eps_uV must be a number >= 0, got None"),
        ({"emg_features": "MAV"}, "'MAV' is a Table 2 name: pass"),
        ({"emg_features": ("MAV", "IEMG")}, r"unknown feature name\(s\) 'IEMG'"),
        ({"kinect_params": "default"}, "kinect_params must be a KinectFeatureParams or None, got str"),
    ],
)
def test_config_refuses_bad_numbers(kwargs: dict, message: str) -> None:
    with pytest.raises(InvalidInputError, match=message):
        ExperimentConfig(**kwargs)


@pytest.mark.parametrize(
    "kwargs",
    [{"n_jobs": None}, {"n_jobs": -1}, {"n_jobs": 2}, {"random_state": None}, {"random_state": 2**32 - 1}],
)
def test_config_accepts_the_documented_values(kwargs: dict) -> None:
    ExperimentConfig(**kwargs)


def test_report_target_is_checked(tmp_path: Path) -> None:
    (tmp_path / "file.txt").write_text("x")
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "notes.txt").write_text("keep")
    previous = tmp_path / "previous"
    previous.mkdir()
    (previous / "report.md").write_text("# old")
    (previous / "results.json").write_text("{}")
    with pytest.raises(
        InvalidInputError, match=r"cannot write .*file\.txt/rep: .*file\.txt is a file, not a directory"
    ):
        check_report_target(tmp_path / "file.txt" / "rep")
    with pytest.raises(
        InvalidInputError, match=r"cannot write .*absent/rep: directory .*absent does not exist"
    ):
        check_report_target(tmp_path / "absent" / "rep")
    with pytest.raises(InvalidInputError, match="other exists and is not a previous report"):
        check_report_target(tmp_path / "other", overwrite=True)
    with pytest.raises(
        InvalidInputError, match=r"previous holds a previous report; pass overwrite=True \(--overwrite\)"
    ):
        check_report_target(previous)
    assert check_report_target(previous, overwrite=True) == previous
    assert check_report_target(tmp_path / "new") == tmp_path / "new"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file.txt", "other", "previous"]
