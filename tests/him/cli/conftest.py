"""Small data sets on disk and a runner of ``him ARGV`` in-process, for the ``him experiment`` tests."""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable, Iterable
from pathlib import Path

import pytest
from recognition_fixtures import make_recording

from him.cli.app import main
from him.data import Recording, manifest_entry, recording_filename, write_manifest, write_recording

CLASS_NAMES = ["open", "close", "point"]
"""Names of the 3 motions of the :func:`two_sessions` data set."""


def _write_dataset(directory: Path, recordings: Iterable[tuple[str, Recording]]) -> Path:
    """``directory`` made, holding each ``(file name, recording)`` and their manifest."""
    directory.mkdir(parents=True)
    entries = []
    for name, rec in recordings:
        path = write_recording(directory / name, rec, compression=None)
        entries.append(manifest_entry(path, rec))
    write_manifest(directory, entries, preset="tiny", seed=0, generator_version="test")
    return directory


def _write_sessions(
    directory: Path, sessions: dict[int, tuple[int, ...]], class_names: list[str] | None = None, **kwargs
) -> Path:
    """One recording of 3 motions × 3 repetitions per subject and session number in ``sessions``.

    Args:
        directory: the data set's folder, made here.
        sessions: subject id → its session numbers.
        class_names: the motions' names, an attribute of every recording if given.
        **kwargs: more keywords of ``make_recording`` (``trial_s``, ``rest_s``).
    """

    def recordings() -> Iterable[tuple[str, Recording]]:
        for subject, numbers in sessions.items():
            for k in numbers:
                rec = make_recording(subject + 10 * k, motions=3, reps=3, frames=False, **kwargs)
                attrs = {**rec.attrs, "session": k}
                if class_names is not None:
                    attrs["class_names"] = class_names
                rec = dataclasses.replace(rec, subject_id=subject, attrs=attrs)
                yield f"subject_{subject:02d}_s{k}.h5", rec

    return _write_dataset(directory, recordings())


@pytest.fixture(scope="session")
def write_named_sessions() -> Callable[..., Path]:
    """``write_named_sessions(directory, sessions)``: a data set like :func:`two_sessions`, other sessions."""
    return functools.partial(_write_sessions, class_names=CLASS_NAMES)


@pytest.fixture(scope="module")
def two_reps(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """2 subjects × 3 motions × 2 repetitions, like the mini preset's 2 × 10 × 2."""
    recordings = (
        (recording_filename(s), make_recording(s, motions=3, reps=2, frames=False)) for s in range(2)
    )
    return _write_dataset(tmp_path_factory.mktemp("data") / "two_reps", recordings)


@pytest.fixture(scope="module")
def two_sessions(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """2 subjects × sessions 1 and 2, 3 named motions (:data:`CLASS_NAMES`) × 3 repetitions."""
    sessions = {0: (1, 2), 1: (1, 2)}
    return _write_sessions(tmp_path_factory.mktemp("data") / "two_sessions", sessions, CLASS_NAMES)


@pytest.fixture(scope="module")
def short_sessions(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """2 subjects × sessions 1 and 2, 3 motions × 3 repetitions of 0.3 s trials and 0.1 s rests."""
    sessions = {0: (1, 2), 1: (1, 2)}
    directory = tmp_path_factory.mktemp("data") / "two_sessions"
    return _write_sessions(directory, sessions, trial_s=0.3, rest_s=0.1)


@pytest.fixture
def run_cli(capsys: pytest.CaptureFixture[str]) -> Callable[[list[str]], tuple[int, str, str]]:
    """``run_cli(argv)``: exit code, stdout and stderr of ``him ARGV``, which never prints a traceback."""

    def run(argv: list[str]) -> tuple[int, str, str]:
        try:
            code = main(argv)
        except SystemExit as exc:  # argparse's own refusals
            code = exc.code
        captured = capsys.readouterr()
        assert "Traceback" not in captured.err
        return code, captured.out, captured.err

    return run
